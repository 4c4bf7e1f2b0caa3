"""Equations of motion of a beam model on its free reduced coordinates (paper section 6).

ANCF nodes (identity maps) give ``M e'' = Q`` with the constant mass matrix,
factorised once.  CRBF nodes give

    (B^T M B) p'' = B^T (Q - M gamma),    gamma = (dB/dt) p'        (Eq. 14-15)

with the nonlinear mass ``B^T M B`` formed element by element from the
nodal B blocks (B is block diagonal per node) and assembled straight into
band storage on the free unknowns.  Both cases run through the same code:
the identity map is a map whose B is the unit matrix.

Constraints (clamp, spherical joint) are eliminated: the listed reduced
coordinates keep their reference values and zero velocity.  External loads
follow the load protocol of :mod:`skfem_crbf.forces.loads` (gravity is one
of them); what a run records is chosen by the sensors passed to
:func:`~skfem_crbf.solvers.dynamic.simulate`, and the run's monitors
(:mod:`skfem_crbf.solvers.monitors`) read :meth:`BeamSystem.rotation_singularity`
and :meth:`BeamSystem.element_rotation_angles`.
"""
from __future__ import annotations

import numpy as np

from ..forces.loads import total_load
from ..kinematics.checks import check_dofs
from .assembly import assembler
from .bodies import body_mass_blocks
from .reduced import ReducedMap, node_blocks_of
from .linalg import BandedLU, CSRProduct, element_quadratic, element_quadratics, factor_keyed


#: the columns of :meth:`BeamSystem.energies` and their unit
ENERGY_COLUMNS = {"energy_kinetic": "J", "energy_strain": "J", "energy_potential": "J", "energy_total": "J"}


class BeamSystem:
    """Second-order dynamics ``r(q, q', q'', t) = 0`` of a :class:`~skfem_crbf.model.beam.BeamModel`.

    Parameters
    ----------
    model
        The beam model.
    fixed
        Reduced DOF indices held at their reference values (e.g.
        ``model.spherical_joint(0)`` or ``model.clamp(...)``).
    loads
        A load or a list of loads (:mod:`skfem_crbf.forces.loads`), e.g.
        ``gravity(model, (0, -9.81, 0))``; time-dependent and node-local
        configuration-dependent loads (nodal moments) are allowed.
    motions
        Prescribed motions (:mod:`skfem_crbf.model.motion`, e.g. a clamp on
        a rotating hub): their coordinates follow the motion's values,
        velocities and accelerations instead of staying at the reference.
    bodies
        Rigid bodies fixed to nodes (:func:`~skfem_crbf.model.bodies.tip_body`):
        their constant mass blocks join the beam's mass (their weight is a
        load: ``body.gravity(model.n_e, g)``).  The model's free bodies
        (``model.free_bodies``) join by themselves, on their pseudo-elements.
    """

    def __init__(self, model, fixed=(), loads=None, motions=(), bodies=()):
        if not model.material.rho > 0:
            raise ValueError("dynamics needs a positive density: give Material(..., rho=...)")
        self.model = model
        layout = model.layout
        n_p = model.n_p
        fixed = check_dofs(fixed, n_p)
        self.motions = list(motions)
        driven = [np.asarray(m.dofs, dtype=np.int64) for m in self.motions]
        if driven:
            all_driven = np.concatenate(driven)
            if np.unique(all_driven).size != all_driven.size:
                raise ValueError("two prescribed motions drive the same coordinates")
            fixed = np.union1d(fixed, all_driven)
        self._driven = driven
        self._motion_states = {}  # time -> the motions' states, for the last few times asked
        self.fixed = fixed
        keep = np.ones(n_p, dtype=bool)
        keep[fixed] = False
        self.free = np.flatnonzero(keep)  # = setdiff1d(arange(n_p), fixed), without its sort
        self.n = self.free.size
        if self.n == 0:
            raise ValueError("every coordinate is fixed: nothing moves")
        self.p_ref = model.p0.copy()
        self.identity = layout.is_identity
        self.layout = layout

        self.loads = total_load(loads)
        # a dead, steady load is one constant vector: evaluate it once
        self._F_steady = self.loads.force(model.e0, 0.0) if self.loads.dead and self.loads.steady else None

        self.reduced = ReducedMap(model, self.free)
        self.assembler = self.reduced.assembler
        bodies = list(bodies)
        if any(b is f for b in bodies for f in model.free_bodies):
            raise ValueError("bodies: the model's free bodies join its systems by themselves; pass tip bodies only")
        self.bodies = list(model.free_bodies) + list(bodies)
        self.M_el = model.element_mass()  # with the section mass rule (rho A and rho I set apart)
        if self.bodies:  # free bodies: zero element blocks of their pseudo-elements to carry their mass
            self.M_el = self.reduced.pad(self.M_el).copy()
            for el, block in zip(*body_mass_blocks(self.bodies, *self.M_el.shape[:2])):
                self.M_el[el] += block
        # the sparse masses only where the NumPy path asks (the compiled step works element by element)
        self._M = self._M_free_product = None
        self._mass_lu = None
        if self.identity:
            a = self.assembler
            # the model's element masses (their cache key) on this scatter determine the band: the factors
            # of a system seen before are found without assembling and hashing it
            mass_key = getattr(model, "_mass_key", None)
            key = None if self.bodies or mass_key is None or a.key is None else ("mass", mass_key, a.key)
            self._mass_lu = factor_keyed(key, lambda: a.band(self.M_el), a.kl, a.ku)
        s = model.beam.mesh.p[0]
        self.length = float(s.max() - s.min())  # np.ptp's arithmetic without its dispatch
        self.reset_counters()
        self._has_rotations = any(m.rotation is not None for m, *_ in layout.groups)

    @property
    def M(self):
        """The ANCF mass matrix (sparse), with the bodies' blocks."""
        if self._M is None:
            model = self.model
            self._M = assembler(model.pair_dofs, model.n_e).csr(self.M_el) if self.bodies else model.mass_matrix()
        return self._M

    @property
    def _M_free(self):
        # ANCF: the residual lives on the free coordinates only (fixed ones do not accelerate);
        # the free scatter sums the same element entries in the same order as M[free][:, free]
        if self._M_free_product is None:
            self._M_free_product = CSRProduct(self.assembler.csr(self.M_el))
        return self._M_free_product

    def reset_counters(self) -> None:
        """Zero the force and tangent evaluation counters (``simulate`` does at the start of a run)."""
        self.force_evaluations = 0
        self.tangent_evaluations = 0

    # ------------------------------------------------------------ kinematics
    def _motion(self, t):
        """Values, velocities and accelerations of every driven coordinate at t (cached for the last few t).

        A step asks for its new time while the monitors ask for the
        accepted one: one entry would evaluate the motions twice per step.
        """
        out = self._motion_states.get(t)
        if out is None:
            if len(self._motion_states) >= 4:
                self._motion_states.pop(next(iter(self._motion_states)))
            # copies: a motion may refill the same arrays on every call
            out = self._motion_states[t] = [tuple(np.array(x, dtype=float) for x in m.state(t))
                                            for m in self.motions]
        return out

    def full(self, q: np.ndarray, v: np.ndarray | None = None, t: float = 0.0):
        """Reduced coordinates (and velocities) of the whole mesh from the free ones at time t."""
        p = self.p_ref.copy()
        p[self.free] = q
        states = self._motion(t) if self.motions else ()
        for dofs, (x, _, _) in zip(self._driven, states):
            p[dofs] = x
        if v is None:
            return p
        pd = np.zeros_like(p)
        pd[self.free] = v
        for dofs, (_, xd, _) in zip(self._driven, states):
            pd[dofs] = xd
        return p, pd

    def _driven_accelerations(self, t):
        """All reduced accelerations with the driven ones set (zeros elsewhere), or None without motions."""
        if not self.motions:
            return None
        a = np.zeros(self.model.n_p)
        for dofs, (_, _, xdd) in zip(self._driven, self._motion(t)):
            a[dofs] = xdd
        return a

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

    def _kinematics(self, q, v, t=0.0):
        p, pd = self.full(q, v, t)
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

    def external_force(self, e: np.ndarray, t: float) -> np.ndarray:
        """Generalized ANCF force of the loads at ``e`` and time ``t``."""
        return self._F_steady if self._F_steady is not None else self.loads.force(e, t)

    def _load_blocks(self, e, t, scale):
        """``-scale dF/de`` as node blocks (None for dead loads)."""
        if self.loads.dead:
            return None
        K = self.loads.stiffness(e, t)
        return None if K is None else -scale * node_blocks_of(K, self.layout.nnodes, self.layout.ne)

    # ------------------------------------------------------------ equations
    def acceleration(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """q'' from ``M_p q'' = B^T (F_ext - f_int - M gamma)`` (explicit integrators)."""
        e, Bn, Hn, pdn, gamma = self._kinematics(q, v, t)
        f = self.model._assemble_vector(self._elastic(e, False))
        F = self.external_force(e, t)
        a_d = self._driven_accelerations(t)
        if self.identity:
            rhs = F - f if a_d is None else F - f - self.M @ a_d
            return self._mass_lu.solve(rhs[self.free])
        R = f - F
        if gamma is not None:
            R = R + self.M @ gamma
        if a_d is not None:  # the driven coordinates' own acceleration, B p''_driven
            R = R + self.M @ np.einsum("kam,km->ka", Bn, self.layout.padded(a_d)).ravel()
        Mp = self.reduced.tangent(Bn, None, self.M_el)
        lu = BandedLU(self.assembler.band(Mp), self.assembler.kl, self.assembler.ku)
        return lu.solve(-self.reduced.reduce(Bn, R))

    def residual(self, q, v, qdd, t: float = 0.0, tangent: bool = False, beta_p: float = 0.0,
                 gamma_p: float = 0.0):
        """Dynamic residual ``r = B^T (M e'' + f_int - F_ext(e, t))`` with ``e'' = B q'' + gamma``.

        With ``tangent`` also the band-stored iteration matrix
        ``S = dr/dq'' + beta_p dr/dq + gamma_p dr/dq'`` of Newmark-type
        integrators (``q`` and ``q'`` depending linearly on ``q''`` with
        slopes beta_p and gamma_p):

            S = B^T M B + beta_p (B^T (K - K_ext) B + sum_i R_i d2e_i/dp2 + B^T M H[q''])
                + gamma_p 2 B^T M H[q'],

        ``H[x] = (d2e/dp2)[., x]``, ``K_ext = dF_ext/de`` (nodal moments);
        the derivative of gamma with respect to q (third derivatives of the
        map) is left out (modified Newton).
        """
        if self.identity:
            e = self.full(q, None, t)
            out = self._elastic(e, tangent)
            fel, Kel = out if tangent else (out, None)
            r = self._M_free @ qdd + self.assembler.vector(fel) - self.external_force(e, t)[self.free]
            a_d = self._driven_accelerations(t)
            if a_d is not None:
                r = r + (self.M @ a_d)[self.free]
            if not tangent:
                return r
            nb = self._load_blocks(e, t, beta_p)
            return r, self.assembler.band(self.reduced.tangent(None, None, self.M_el + beta_p * Kel, None, nb))
        e, Bn, Hn, pdn, gamma = self._kinematics(q, v, t)
        out = self._elastic(e, tangent)
        fel, Kel = out if tangent else (out, None)
        f = self.model._assemble_vector(fel)
        pddn, edd = self._ancf_accelerations(qdd, t, Bn, gamma)
        R = self.M @ edd + f - self.external_force(e, t)
        red = self.reduced
        r = red.reduce(Bn, R)
        if not tangent:
            return r
        S = red.tangent(Bn, Hn, self.M_el + beta_p * red.pad(Kel), beta_p * R, self._load_blocks(e, t, beta_p))
        if Hn is not None:
            # mass times the derivative of e'' = B q'' + gamma with respect to q and q'
            Bel = red.blockdiag(Bn)
            Hx = np.einsum("kamn,kn->kam", Hn, beta_p * pddn + 2.0 * gamma_p * pdn)
            S += np.matmul(Bel.transpose(0, 2, 1), self.M_el @ red.blockdiag(Hx))
        return r, self.assembler.band(S)

    # ------------------------------------------------------------ monitors
    def rotation_singularity(self, q: np.ndarray):
        """``(node, measure, threshold, name)`` of the node nearest its rotation singularity, if past the threshold.

        None while every node's ``singularity_measure`` is above its
        parametrisation's ``singularity_threshold`` (and for ANCF meshes).
        """
        return self.layout.rotation_singularity(self.full(q), self.free) if self._has_rotations else None

    def element_rotation_angles(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Angle (degrees) between the cross-section frames of each element's two nodes.

        The reference form; the run's monitor evaluates the same formula
        compiled (:func:`skfem_crbf.solvers.monitors.section_turns`).
        """
        e = self.ancf(q, t)
        names = self.model.elem.dofnames
        E = e.reshape(self.layout.nnodes, -1, 3)
        a2, a3 = E[:, names.index("r_y")], E[:, names.index("r_z")]
        a2 = a2 / np.linalg.norm(a2, axis=1)[:, None]
        a3 = a3 - np.einsum("ki,ki->k", a3, a2)[:, None] * a2
        a3 = a3 / np.linalg.norm(a3, axis=1)[:, None]
        A = np.stack([np.cross(a2, a3), a2, a3], axis=2)
        t0, t1 = self.model.beam.mesh.t
        c = (np.einsum("kij,kij->k", A[t0], A[t1]) - 1.0) / 2.0
        return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))

    # ------------------------------------------------------------ outputs
    def velocities(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """ANCF coordinates and velocities ``e, e' = B p'`` of the whole mesh."""
        e = self.ancf(q, t)  # evaluates the nodal maps (and their B) of this state, or finds them
        pd = self.full(q, v, t)[1]
        if self.identity:
            return e, pd
        return e, np.einsum("kam,km->ka", self._last_ancf[3], self.layout.padded(pd)).ravel()

    def ancf_residual(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``M e'' + f_int(e) - F_ext(e, t)`` on all ANCF coordinates, with the accelerations of the motion.

        On the position rows (every row of an ANCF node) it is zero where the
        node owns the coordinate alone and, where a joint or a support
        eliminates it, the force the constraint exerts on that node (the
        joint reaction sensor reads it there).  On the section rows of CRBF
        nodes only ``B^T`` of it vanishes.
        """
        e, Bn, Hn, pdn, gamma = self._kinematics(q, v, t)
        _, edd = self._ancf_accelerations(self.acceleration(q, v, t), t, Bn, gamma)
        return self.M @ edd + self.model._assemble_vector(self._elastic(e, False)) - self.external_force(e, t)

    def _ancf_accelerations(self, qdd, t, Bn=None, gamma=None):
        """``(p'' padded per node, e'')``: all reduced accelerations (driven ones set) mapped, ``e'' = B p'' + gamma``."""
        pdd = self._driven_accelerations(t)
        pdd = np.zeros(self.model.n_p) if pdd is None else pdd
        pdd[self.free] = qdd
        if Bn is None:  # ANCF nodes: p is e
            return None, pdd
        pddn = self.layout.padded(pdd)
        edd = np.einsum("kam,km->ka", Bn, pddn).ravel()
        return pddn, (edd if gamma is None else edd + gamma)

    def energies(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> dict:
        """Kinetic, strain and load potential energy (gravity, dead forces) and their sum (J)."""
        return self.energy_terms(*self.velocities(q, v, t), t)

    def energy_terms(self, e: np.ndarray, ed: np.ndarray, t: float = 0.0) -> dict:
        """:meth:`energies` from the ANCF coordinates and velocities of the whole mesh."""
        # element by element, the free bodies' pseudo-elements too (M is their assembly)
        T = element_quadratic(ed, self.M_el, self.model.pair_dofs.T)
        U = self.model.strain_energy(e)
        V = self.loads.potential(e, t)
        return {"energy_kinetic": T, "energy_strain": U, "energy_potential": V, "energy_total": T + U + V}

    def block_energy_terms(self, e: np.ndarray, ed: np.ndarray, t: np.ndarray) -> dict:
        """:meth:`energy_terms` of k samples at once (rows of e, ed; times t): arrays (k,), equal to the bit."""
        T = element_quadratics(ed, self.M_el, self.model.pair_dofs.T)
        U = self.model.strain_energies(e)
        V = self.loads.potentials(e, t)
        return {"energy_kinetic": T, "energy_strain": U, "energy_potential": V, "energy_total": T + U + V}

    def ancf(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """ANCF coordinates of the whole mesh from the free coordinates (at time t, for driven nodes).

        The last state's coordinates and nodal B are kept (a copy is
        returned): the monitor and the sensors of one output sample ask for
        them in turn, and :meth:`velocities` maps the velocities with that B.
        """
        q = np.asarray(q, dtype=float)
        last = self.__dict__.get("_last_ancf")
        if not (last is not None and last[0] == t and last[1].shape == q.shape and (last[1] == q).all()):
            p = self.full(q, None, t)
            e, Bn = (p, None) if self.identity else self.layout.evaluate_nodes(p, second=False)[:2]
            last = self._last_ancf = (t, q.copy(), e, Bn)
        return last[2].copy()
