"""Equations of motion of a beam model on its free reduced coordinates (paper section 6).

ANCF nodes (identity maps) give ``M e'' = Q`` with the constant mass matrix,
factorised once.  CRBF nodes give

    (B^T M B) p'' = B^T (Q - M gamma),    gamma = (dB/dt) p'        (Eq. 14-15)

with the nonlinear mass ``B^T M B`` formed element by element from the
nodal B blocks (B is block diagonal per node) and assembled straight into
band storage on the free unknowns.  Both cases run through the same code:
the identity map is a map whose B is the unit matrix.

Constraints (clamp, spherical joint) are eliminated: the listed reduced
coordinates keep their reference values and zero velocity.
"""
from __future__ import annotations

import numpy as np

from ..forces.kernels import consistent_mass
from ..output.sensors import StrainProbe
from .reduced import ReducedMap
from .linalg import BandedLU, CSRProduct


class BeamSystem:
    """Second-order dynamics ``r(q, q', q'') = 0`` of a :class:`~skfem_crbf.model.beam.BeamModel`.

    Parameters
    ----------
    model
        The beam model.
    fixed
        Reduced DOF indices held at their reference values (e.g.
        ``model.spherical_joint(0)`` or ``model.clamp(...)``).
    gravity
        Gravitational acceleration vector (3,) in m/s^2.
    loads
        Optional dead :class:`~skfem_crbf.forces.loads.Loads` (constant ANCF forces).
    probe_s
        Arc length of the strain probe (default: mid-length) on the centreline.
    """

    def __init__(self, model, fixed=(), gravity=(0.0, 0.0, 0.0), loads=None, probe_s: float | None = None):
        if not model.material.rho > 0:
            raise ValueError("dynamics needs a positive density: give Material(..., rho=...)")
        self.model = model
        layout = model.layout
        n_p = model.n_p
        fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        if fixed.size and (fixed.min() < 0 or fixed.max() >= n_p):
            raise ValueError(f"fixed DOF indices must lie in [0, {n_p - 1}]")
        self.fixed = fixed
        self.free = np.setdiff1d(np.arange(n_p), fixed)
        self.n = self.free.size
        if self.n == 0:
            raise ValueError("every coordinate is fixed: nothing moves")
        self.p_ref = model.p0.copy()
        self.identity = layout.is_identity
        self.layout = layout

        g = np.asarray(gravity, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity must be three finite numbers, got {gravity!r}")
        self.F_gravity = model.gravity_force(g)
        self.F_ext = self.F_gravity.copy()
        if loads is not None:
            if loads.linear is not None:
                raise ValueError("dynamics supports dead loads only (no configuration-dependent moments)")
            self.F_ext += loads.constant

        self.reduced = ReducedMap(model, self.free)
        self.assembler = self.reduced.assembler
        self.M = model.mass_matrix()
        self.M_el = consistent_mass(model.volume_rule, model.material.rho)
        self._mass_lu = None
        if self.identity:
            self._mass_lu = BandedLU(self.assembler.band(self.M_el), self.assembler.kl, self.assembler.ku)
            # ANCF: the residual lives on the free coordinates only (fixed ones do not accelerate)
            self._M_free = CSRProduct(self.M[self.free][:, self.free])

        self.tip = int(np.argmax(model.beam.mesh.p[0]))
        self.tip_ref = model.node_position(model.e0, self.tip)
        length = float(np.ptp(model.beam.mesh.p[0]))
        self.length = length
        self.probe = StrainProbe(model, 0.5 * length if probe_s is None else probe_s)
        self.force_evaluations = 0
        self.tangent_evaluations = 0
        # rotation parameters per map group, for the singularity monitor
        self._rotations = [(m.rotation, nodes, pidx[:, m.slices["theta"]])
                           for m, nodes, pidx, _ in layout.groups if m.rotation is not None]
        self._warned = set()
        self.max_element_rotation_deg = 30.0

    # ------------------------------------------------------------ kinematics
    def full(self, q: np.ndarray, v: np.ndarray | None = None):
        """Reduced coordinates (and velocities) of the whole mesh from the free ones."""
        p = self.p_ref.copy()
        p[self.free] = q
        if v is None:
            return p
        pd = np.zeros_like(p)
        pd[self.free] = v
        return p, pd

    def initial_state(self, v0=None, p_start=None):
        """Free coordinates and velocities of the start state.

        By default the reference configuration at rest; ``p_start`` (all
        reduced coordinates, e.g. a static solution, whose fixed entries
        must equal the reference) and ``v0`` (free velocities) override it.
        """
        q0 = self.p_ref[self.free].copy()
        if p_start is not None:
            p_start = np.asarray(p_start, dtype=float)
            if p_start.shape != self.p_ref.shape:
                raise ValueError(f"start state must have {self.p_ref.size} reduced coordinates, got {p_start.shape}")
            if not np.allclose(p_start[self.fixed], self.p_ref[self.fixed], rtol=0, atol=1e-12):
                raise ValueError("start state violates the constraints (fixed coordinates moved)")
            q0 = p_start[self.free].copy()
        v = np.zeros(self.n) if v0 is None else np.asarray(v0, dtype=float)
        if v.shape != (self.n,):
            raise ValueError(f"initial velocity must have {self.n} entries (free coordinates), got {v.shape}")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v))):
            raise ValueError("initial state contains NaN or inf")
        return q0, v

    def _kinematics(self, q, v):
        p, pd = self.full(q, v)
        e, Bn, Hn = self.reduced.kinematics(p)
        if self.identity:
            return e, None, None, pd, None
        pdn = self.layout.padded(pd)
        gamma = None if Hn is None else self.layout.gamma(Hn, pd)
        return e, Bn, Hn, pdn, gamma

    def _elastic(self, e, tangent):
        E = self.model.element_coordinates(e)
        if tangent:
            self.tangent_evaluations += 1
        else:
            self.force_evaluations += 1
        return self.model.element_forces(E, tangent=tangent)

    # ------------------------------------------------------------ equations
    def acceleration(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """q'' from ``M_p q'' = B^T (F_ext - f_int - M gamma)`` (explicit integrators)."""
        e, Bn, Hn, pdn, gamma = self._kinematics(q, v)
        f = self.model._assemble_vector(self._elastic(e, False))
        if self.identity:
            return self._mass_lu.solve((self.F_ext - f)[self.free])
        R = f - self.F_ext
        if gamma is not None:
            R = R + self.M @ gamma
        Mp = self.reduced.tangent(Bn, None, self.M_el)
        lu = BandedLU(self.assembler.band(Mp), self.assembler.kl, self.assembler.ku)
        return lu.solve(-self.reduced.reduce(Bn, R))

    def residual(self, q, v, qdd, tangent: bool = False, beta_p: float = 0.0, gamma_p: float = 0.0):
        """Dynamic residual ``r = B^T (M e'' + f_int - F_ext)`` with ``e'' = B q'' + gamma``.

        With ``tangent`` also the band-stored iteration matrix
        ``S = dr/dq'' + beta_p dr/dq + gamma_p dr/dq'`` of Newmark-type
        integrators (``q`` and ``q'`` depending linearly on ``q''`` with
        slopes beta_p and gamma_p):

            S = B^T M B + beta_p (B^T K B + sum_i R_i d2e_i/dp2 + B^T M H[q''])
                + gamma_p 2 B^T M H[q'],

        ``H[x] = (d2e/dp2)[., x]``; the derivative of gamma with respect to
        q (third derivatives of the map) is left out (modified Newton).
        """
        if self.identity:
            out = self._elastic(self.full(q), tangent)
            fel, Kel = out if tangent else (out, None)
            r = self._M_free @ qdd + self.assembler.vector(fel) - self.F_ext[self.free]
            if not tangent:
                return r
            return r, self.assembler.band(self.M_el + beta_p * Kel)
        e, Bn, Hn, pdn, gamma = self._kinematics(q, v)
        out = self._elastic(e, tangent)
        fel, Kel = out if tangent else (out, None)
        f = self.model._assemble_vector(fel)
        pdd = np.zeros(self.model.n_p)
        pdd[self.free] = qdd
        pddn = self.layout.padded(pdd)
        edd = np.einsum("kam,km->ka", Bn, pddn).ravel()
        if gamma is not None:
            edd += gamma
        R = self.M @ edd + f - self.F_ext
        red = self.reduced
        r = red.reduce(Bn, R)
        if not tangent:
            return r
        S = red.tangent(Bn, Hn, self.M_el + beta_p * Kel, beta_p * R)
        if Hn is not None:
            # mass times the derivative of e'' = B q'' + gamma with respect to q and q'
            Bel = red.blockdiag(Bn)
            Hx = np.einsum("kamn,kn->kam", Hn, beta_p * pddn + 2.0 * gamma_p * pdn)
            S += np.matmul(Bel.transpose(0, 2, 1), self.M_el @ red.blockdiag(Hx))
        return r, self.assembler.band(S)

    # ------------------------------------------------------------ monitors
    def check(self, q: np.ndarray, t: float, element_rotation: bool = True) -> None:
        """Stop near a rotation singularity; warn where one element turns by more than 30 degrees.

        Integrators call it after every step with ``element_rotation=False``
        (the cheap singularity monitor); the driver adds the element-rotation
        warning at every output sample.

        Raises :class:`~skfem_crbf.solvers.genalpha.RotationSingularityError`
        naming the node, the time and the remedy.
        """
        if not np.isfinite(q).all():
            from ..solvers.genalpha import StepFailure
            raise StepFailure(f"non-finite state at t = {t:.6g} s")
        if not self._rotations and not element_rotation:
            return
        p = self.full(q)
        for rot, nodes, idx in self._rotations:
            measure = rot.singularity_measure(p[idx])
            k = int(np.argmin(measure))
            if measure[k] < rot.singularity_threshold:
                from ..solvers.genalpha import RotationSingularityError
                raise RotationSingularityError(
                    f"node {int(nodes[k])}: the {rot.name} rotation parameters are close to their "
                    f"singularity at t = {t:.6g} s (measure {measure[k]:.3g} < {rot.singularity_threshold}); "
                    "rerun with rotation='rotation_vector' (CLI: --rotation rotation_vector) or an ANCF element")
        if element_rotation:
            self._check_element_rotation(p, t)

    def _check_element_rotation(self, p, t):
        # the linear interpolation of nodal unit vectors (paper section 2.1) degrades
        # when neighbouring nodal frames differ by more than about 30 degrees
        e = p if self.identity else self.layout.to_ancf(p)
        names = self.model.elem.dofnames
        nk = e.size // self.layout.nnodes // 3
        E = e.reshape(self.layout.nnodes, nk, 3)
        a2, a3 = E[:, names.index("r_y")], E[:, names.index("r_z")]
        a2 = a2 / np.linalg.norm(a2, axis=1)[:, None]
        a3 = a3 - np.einsum("ki,ki->k", a3, a2)[:, None] * a2
        a3 = a3 / np.linalg.norm(a3, axis=1)[:, None]
        A = np.stack([np.cross(a2, a3), a2, a3], axis=2)
        t0, t1 = self.model.beam.mesh.t
        c = (np.einsum("kij,kij->k", A[t0], A[t1]) - 1.0) / 2.0
        ang = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
        for el in np.nonzero(ang > self.max_element_rotation_deg)[0]:
            if el not in self._warned:
                import warnings
                self._warned.add(int(el))
                warnings.warn(f"element {int(el)} turns its cross-section by {ang[el]:.0f} degrees between its "
                              f"nodes at t = {t:.4g} s (> {self.max_element_rotation_deg:.0f}): the interpolated "
                              "section vectors lose accuracy, refine the mesh", RuntimeWarning, stacklevel=3)

    # ------------------------------------------------------------ outputs
    def energies(self, q: np.ndarray, v: np.ndarray) -> dict:
        """Kinetic, strain and gravitational energy and their sum (J)."""
        p, pd = self.full(q, v)
        if self.identity:
            e, ed = p, pd
        else:
            e, Bn, _ = self.layout.evaluate_nodes(p, second=False)
            ed = np.einsum("kam,km->ka", Bn, self.layout.padded(pd)).ravel()
        T = 0.5 * float(ed @ (self.M @ ed))
        U = self.model.strain_energy(e)
        V = -float(self.F_gravity @ e)
        return {"energy_kinetic": T, "energy_strain": U, "energy_gravity": V, "energy_total": T + U + V}

    def outputs(self, q: np.ndarray, v: np.ndarray) -> dict:
        """Sampled outputs: tip displacement, centre strains, energies."""
        p = self.full(q)
        e = p if self.identity else self.layout.to_ancf(p)
        tip = self.model.node_position(e, self.tip) - self.tip_ref
        eps = self.probe.strain(e)
        row = {"tip_x": tip[0], "tip_y": tip[1], "tip_z": tip[2],
               "eps_xx": eps[0], "eps_xy": 0.5 * eps[3], "eps_xz": 0.5 * eps[4]}
        row.update(self.energies(q, v))
        return row

    def ancf(self, q: np.ndarray) -> np.ndarray:
        """ANCF coordinates of the whole mesh from the free coordinates."""
        p = self.full(q)
        return p if self.identity else self.layout.to_ancf(p)
