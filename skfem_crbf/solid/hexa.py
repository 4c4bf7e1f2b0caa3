"""3D solid cross-check of the static cantilever with triquadratic hexahedra.

A block ``[0, L] x [-H/2, H/2] x [-B/2, B/2]`` (``L = 2``, ``H = 0.5``,
``B = 0.1`` m) is clamped at ``x = 0`` and loaded by a uniform dead traction
on ``x = L`` whose resultant is ``load`` in ``-y``.  The material is
St. Venant-Kirchhoff (``S = lambda tr(E) I + 2 mu E``, Green-Lagrange ``E``),
so the linear problem is ordinary linear elasticity and the nonlinear one is
the total-Lagrangian large-deflection problem.

The finite element space is ``ElementVector(ElementHex2())`` on
``MeshHex.init_tensor`` (27-node hexahedra; default ``intorder=4``, the
3x3x3 Gauss rule, exact for the linear stiffness of these box elements).
The vector DOF numbering of skfem is ``3 * scalar_dof + component``, so the
operators are built from the *scalar* ``ElementHex2`` basis: its gradients
are evaluated once and the element matrices are formed component block by
component block with batched matrix products.  This is the same discrete
operator as the plain vector ``BilinearForm`` (checked in the tests) but
needs about a tenth of the memory and is orders of magnitude faster than the
per-basis-pair Python loop of ``BilinearForm.assemble``.
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementHex2, ElementVector, FacetBasis, LinearForm, MeshHex
from skfem.assembly import Dofs

__all__ = ["solid_cantilever", "SolidSolveError", "LENGTH", "HEIGHT", "WIDTH",
           "YOUNG", "POISSON", "graded_nodes"]

LENGTH = 2.0
HEIGHT = 0.5
WIDTH = 0.1
YOUNG = 2.07e11
POISSON = 0.3
#: Loads up to this magnitude are solved linearly when ``nonlinear=None``.
LINEAR_LOAD_LIMIT = 1e6


class SolidSolveError(RuntimeError):
    """The nonlinear solid solve failed or produced an implausible state.

    Attributes
    ----------
    last_converged_load_factor : float
        Load factor (0..1 of the requested load) of the last accepted
        equilibrium state.
    """

    def __init__(self, message: str, last_converged_load_factor: float):
        super().__init__(f"{message} (last converged load factor "
                         f"{last_converged_load_factor:.6g})")
        self.last_converged_load_factor = float(last_converged_load_factor)


def graded_nodes(n: int, length: float, grading: float) -> np.ndarray:
    """Node coordinates on ``[0, length]`` graded geometrically toward 0.

    ``x(s) = length * (g**s - 1) / (g - 1)`` at ``s = k / n``, so consecutive
    element sizes grow by ``g**(1/n)`` and the element size at the free end
    is about ``g`` times the one at the clamp.  Doubling ``n`` with the same
    ``g`` nests the meshes exactly, which Richardson extrapolation needs.

    Parameters
    ----------
    n : int
        Number of elements.
    length : float
        Interval length.
    grading : float
        Size ratio ``g`` (free end / clamp); 1.0 gives a uniform mesh.

    Returns
    -------
    numpy.ndarray
        ``n + 1`` increasing coordinates, the ends exactly 0 and ``length``.
    """
    s = np.linspace(0.0, 1.0, n + 1)
    if abs(grading - 1.0) < 1e-12:
        x = length * s
    else:
        x = length * np.expm1(s * math.log(grading)) / math.expm1(math.log(grading))
    x[0], x[-1] = 0.0, length
    return x


class _SolidModel:
    """Discretised clamped block; DOF vectors hold the free DOFs only."""

    def __init__(self, mesh: tuple[int, int, int], grading: float, intorder: int = 4,
                 poisson: float = POISSON, chunk_entries: int = 20_000_000):
        nx, ny, nz = mesh
        self.mesh = MeshHex.init_tensor(
            graded_nodes(nx, LENGTH, grading),
            np.linspace(-HEIGHT / 2, HEIGHT / 2, ny + 1),
            np.linspace(-WIDTH / 2, WIDTH / 2, nz + 1),
        )
        self.lam = YOUNG * poisson / ((1 + poisson) * (1 - 2 * poisson))
        self.mu = YOUNG / (2 * (1 + poisson))

        self.sbasis = Basis(self.mesh, ElementHex2(), intorder=intorder)
        nsc = self.sbasis.N
        self.ndofs = 3 * nsc
        edofs = self.sbasis.element_dofs                       # (27, nel)
        # The vector space's own numbering must be the interleaved one the
        # block assembly assumes; Dofs() is pure numbering (no basis values).
        vdofs_skfem = Dofs(self.mesh, ElementVector(ElementHex2())).element_dofs
        vdofs = (3 * edofs[:, None, :] + np.arange(3)[None, :, None])
        if not np.array_equal(vdofs_skfem, vdofs.reshape(81, -1)):
            raise RuntimeError("unexpected ElementVector DOF numbering")
        self.vdofs = vdofs                                     # (27, 3, nel)
        self.nel = edofs.shape[1]

        # (27, 3, nel, nqp) reference-configuration gradients and weights.
        self.B = np.stack([self.sbasis.basis[i][0].grad for i in range(27)])
        self.dx = self.sbasis.dx

        clamp = self.sbasis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
        fixed = (3 * clamp[:, None] + np.arange(3)).ravel()
        self.free = np.setdiff1d(np.arange(self.ndofs), fixed)
        self.nfree = self.free.size
        # Constrained DOFs map to a dump slot ``nfree`` that is discarded.
        self.g2f = np.full(self.ndofs, self.nfree, dtype=np.int64)
        self.g2f[self.free] = np.arange(self.nfree)

        # Unit dead traction (resultant 1 N in -y) on the end face.
        end = self.mesh.facets_satisfying(lambda x: np.isclose(x[0], LENGTH))
        fb = FacetBasis(self.mesh, ElementHex2(), facets=end, intorder=intorder)
        fy = LinearForm(lambda v, w: -v / (HEIGHT * WIDTH)).assemble(fb)
        fext = np.zeros(self.ndofs)
        fext[1::3] = fy
        self.fext = fext[self.free]

        self._build_pattern(chunk_entries)

    # -- sparsity -----------------------------------------------------------
    def _build_pattern(self, chunk_entries: int) -> None:
        # Element-major COO order (e, ia, jb); each entry is mapped once to its
        # CSR slot so every later assembly is a single bincount.
        ld = self.g2f[self.vdofs.reshape(81, -1)].T            # (nel, 81)
        n = self.nfree
        rows = np.repeat(ld, 81, axis=1).ravel()
        cols = np.tile(ld, (1, 81)).ravel()
        keep = (rows < n) & (cols < n)
        key = rows.astype(np.int64) * n + cols
        ukey, inv = np.unique(key[keep], return_inverse=True)
        self.coo2csr = np.full(key.size, ukey.size, dtype=np.int64)
        self.coo2csr[keep] = inv
        self.nnz = ukey.size
        r = ukey // n
        self.indices = (ukey % n).astype(np.int32)
        self.indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(r, minlength=n))]).astype(np.int64)
        self.chunk = max(1, chunk_entries // 6561)

    # -- kinematics and material --------------------------------------------
    def _element_values(self, u_free: np.ndarray) -> np.ndarray:
        u = np.zeros(self.ndofs)
        u[self.free] = u_free
        return u[self.vdofs]                                   # (27, 3, nel)

    def _def_grad(self, ue: np.ndarray, sl: slice) -> np.ndarray:
        H = np.einsum("iae,iJeq->aJeq", ue[:, :, sl], self.B[:, :, sl])
        return H + np.eye(3)[:, :, None, None]

    def _stress(self, F: np.ndarray) -> np.ndarray:
        """Second Piola-Kirchhoff stress, shape (3, 3, ne, nq)."""
        C = np.einsum("kIeq,kJeq->IJeq", F, F)
        E = 0.5 * (C - np.eye(3)[:, :, None, None])
        trE = E[0, 0] + E[1, 1] + E[2, 2]
        return self.lam * trE * np.eye(3)[:, :, None, None] + 2 * self.mu * E

    def _chunks(self):
        for s in range(0, self.nel, self.chunk):
            yield slice(s, min(s + self.chunk, self.nel))

    # -- residual and tangent -------------------------------------------------
    def internal_force(self, u_free: np.ndarray) -> np.ndarray:
        """Internal nodal forces ``int P : grad v dX`` on the free DOFs."""
        ue = self._element_values(u_free)
        out = np.zeros(self.nfree + 1)
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            P = np.einsum("aIeq,IJeq->aJeq", F, self._stress(F))
            fe = np.einsum("aJeq,iJeq,eq->iae", P, self.B[:, :, sl], self.dx[sl])
            out += np.bincount(self.g2f[self.vdofs[:, :, sl]].ravel(),
                               weights=fe.ravel(), minlength=self.nfree + 1)
        return out[:-1]

    def energy(self, u_free: np.ndarray, load: float) -> float:
        """Total potential energy ``int W(E) dX - load * f_ext . u``."""
        ue = self._element_values(u_free)
        w = 0.0
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            C = np.einsum("kIeq,kJeq->IJeq", F, F)
            E = 0.5 * (C - np.eye(3)[:, :, None, None])
            trE = E[0, 0] + E[1, 1] + E[2, 2]
            W = 0.5 * self.lam * trE**2 + self.mu * np.einsum("IJeq,IJeq->eq", E, E)
            w += float(np.sum(W * self.dx[sl]))
        return w - load * float(self.fext @ u_free)

    def residual(self, u_free: np.ndarray, load: float) -> np.ndarray:
        """Out-of-balance force ``f_int(u) - load * f_ext`` (free DOFs)."""
        return self.internal_force(u_free) - load * self.fext

    def tangent(self, u_free: np.ndarray) -> sp.csr_matrix:
        """Consistent tangent ``dR/du`` on the free DOFs (CSR, symmetric)."""
        ue = self._element_values(u_free)
        data = np.zeros(self.nnz + 1)
        I3 = np.eye(3)
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            S = self._stress(F)
            FFt = np.einsum("aIeq,bIeq->abeq", F, F)
            B = self.B[:, :, sl]
            ne, nq = B.shape[2], B.shape[3]
            Bt = B.transpose(2, 0, 1, 3).reshape(ne, 27, 3 * nq)   # (e, j, Lq)
            ke = np.empty((ne, 27, 3, 27, 3))
            for a in range(3):
                for b in range(a, 3):
                    # A[a,J,b,L] = d_ab S_JL + lam F_aJ F_bL + mu (FF^T)_ab d_JL
                    #              + mu F_aL F_bJ  (SVK material + geometric)
                    A = (self.lam * F[a][:, None] * F[b][None, :]
                         + self.mu * F[b][:, None] * F[a][None, :]
                         + self.mu * FFt[a, b] * I3[:, :, None, None])
                    if a == b:
                        A += S
                    X = np.einsum("iJeq,JLeq,eq->eiLq", B, A, self.dx[sl])
                    kab = np.matmul(X.reshape(ne, 27, 3 * nq), Bt.transpose(0, 2, 1))
                    ke[:, :, a, :, b] = kab
                    if b != a:
                        ke[:, :, b, :, a] = kab.transpose(0, 2, 1)
            s0, s1 = sl.start * 6561, sl.stop * 6561
            data += np.bincount(self.coo2csr[s0:s1], weights=ke.ravel(),
                                minlength=self.nnz + 1)
        return sp.csr_matrix((data[:-1], self.indices, self.indptr),
                             shape=(self.nfree, self.nfree))

    def min_det_F(self, u_free: np.ndarray) -> float:
        """Smallest ``det F`` over all quadrature points (inversion check)."""
        ue = self._element_values(u_free)
        return min(float(np.min(np.linalg.det(
            self._def_grad(ue, sl).transpose(2, 3, 0, 1)))) for sl in self._chunks())

    # -- point evaluation -----------------------------------------------------
    def point_value(self, u_free: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Displacement at physical point ``x`` evaluated element-locally.

        ``CellBasis.probes`` is avoided on purpose: on hexahedral meshes it
        allocates (3, npts, nelems) arrays.
        """
        p = self.mesh.p[:, self.mesh.t]                        # (3, 8, nel)
        tol = 1e-10 * LENGTH
        inside = np.all((p.min(axis=1) - tol <= x[:, None])
                        & (x[:, None] <= p.max(axis=1) + tol), axis=0)
        cand = np.flatnonzero(inside)
        if cand.size == 0:
            raise ValueError(f"point {x} is outside the mesh")
        k = int(cand[0])
        X = self.sbasis.mapping.invF(x[:, None, None], tind=np.array([k]))
        phi = np.array([float(np.ravel(ElementHex2().lbasis(X[:, 0, :], i)[0])[0])
                        for i in range(27)])
        ue = self._element_values(u_free)[:, :, k]             # (27, 3)
        return phi @ ue


def _factor_solve(K: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    # Symmetric-structure ordering is much cheaper in fill than the default
    # COLAMD for these SPD-like matrices.
    lu = spla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    return lu.solve(rhs)


def _newton(model: _SolidModel, u0: np.ndarray, load: float, fnorm: float,
            tol: float, max_iter: int, solve: Callable) -> tuple[np.ndarray, int, bool, float]:
    """Newton with a backtracking line search.

    A trial step ``u + alpha du`` (alpha = 1, 1/2, ..., 1/64) is accepted if
    it lowers the residual norm, or if it satisfies the Armijo condition on
    the potential energy (dead loads are conservative).  The energy test is
    needed because the first full step of every increment raises ``||R||``
    by one to two orders of magnitude (membrane forces from the rotation
    mismatch) although Newton then converges quadratically; a pure
    residual-norm search cuts those good steps and stalls.
    """
    u = u0.copy()
    R = model.residual(u, load)
    rn = np.linalg.norm(R)
    Pi = model.energy(u, load)
    for it in range(1, max_iter + 1):
        du = solve(model.tangent(u), -R)
        if not np.all(np.isfinite(du)):
            return u, it, False, rn / fnorm
        slope = float(du @ R)              # dPi/dalpha at alpha = 0
        alpha = 1.0
        while True:
            u_try = u + alpha * du
            R_try = model.residual(u_try, load)
            rn_try = np.linalg.norm(R_try)
            if np.isfinite(rn_try):
                if rn_try <= (1 - 1e-4 * alpha) * rn:
                    break
                if slope < 0:
                    Pi_try = model.energy(u_try, load)
                    if Pi_try <= Pi + 1e-4 * alpha * slope:
                        break
            alpha *= 0.5
            if alpha < 1.0 / 64:
                # Leave hopeless steps to the load cut-back.
                return u, it, False, rn / fnorm
        u, R, rn = u_try, R_try, rn_try
        Pi = model.energy(u, load)
        if rn <= tol * fnorm:
            return u, it, True, rn / fnorm
    return u, max_iter, False, rn / fnorm


def solid_cantilever(load: float, mesh: tuple[int, int, int] = (16, 4, 2),
                     grading: float = 1.0, load_steps: int = 5, tol: float = 1e-9,
                     max_iter: int = 30, nonlinear: bool | None = None,
                     min_increment: float = 1e-3, intorder: int = 4,
                     poisson: float = POISSON) -> dict:
    """Solve the clamped block under an end shear load.

    Parameters
    ----------
    load : float
        Resultant ``P`` [N] of the uniform dead end traction, acting in -y
        (traction ``-P / (H B) e_y`` on ``x = L``).
    mesh : tuple of int
        Element counts ``(nx, ny, nz)`` of the tensor hexahedral mesh.
    grading : float
        Element size ratio free end / clamp in x (see :func:`graded_nodes`);
        1.0 is uniform, > 1 refines toward the clamp.
    load_steps : int
        Number of equal dead-load increments for the nonlinear solve.
    tol : float
        Newton stops when ``||R|| <= tol * ||f_ext(load factor)||``.
    max_iter : int
        Newton iterations allowed per increment before cutting it back.
    nonlinear : bool or None
        Geometrically nonlinear (St. Venant-Kirchhoff) if True, linear
        elasticity if False; None means linear iff ``|load| <= 1e6``.
    min_increment : float
        Smallest load-factor increment the cut-back may use before giving up.
    intorder : int
        scikit-fem integration order of the cell and face rules (4: 3x3x3
        Gauss points; 6: 4x4x4).
    poisson : float
        Poisson's ratio (default the paper's 0.3; ``0`` separates the Poisson
        effects in the comparison with the beams, see docs/solid.md).

    Returns
    -------
    dict
        ``load``, ``mesh`` (list), ``grading``, ``intorder``, ``poisson``,
        ``nonlinear``, ``dofs`` (all DOFs incl. clamped), ``tip_displacement``
        ([ux, uy, uz] at the end-face centroid (L, 0, 0)), ``newton_iterations`` (total, including
        rejected attempts), ``load_steps_taken`` (accepted increments),
        ``wall_time_s``, plus ``relative_residual`` and ``cutbacks``.

    Raises
    ------
    ValueError
        On non-finite load, element counts < 1, non-positive grading or bad
        solver settings.
    SolidSolveError
        If the nonlinear solve does not converge down to ``min_increment`` or
        the converged state is implausible (inverted elements, tip not
        deflected in -y, or deflection larger than the beam length).
    """
    t0 = time.perf_counter()
    if not (isinstance(load, (int, float, np.floating, np.integer)) and math.isfinite(load)):
        raise ValueError(f"load must be a finite number, got {load!r}")
    try:
        mesh_t = tuple(int(n) for n in mesh)
    except TypeError:
        raise ValueError(f"mesh must be three element counts, got {mesh!r}") from None
    if len(mesh_t) != 3 or any(n < 1 for n in mesh_t) or any(
            int(n) != n for n in mesh):
        raise ValueError(f"mesh must be three integer element counts >= 1, got {mesh!r}")
    if not (math.isfinite(grading) and grading > 0):
        raise ValueError(f"grading must be a finite ratio > 0, got {grading!r}")
    if int(load_steps) != load_steps or load_steps < 1:
        raise ValueError(f"load_steps must be an integer >= 1, got {load_steps!r}")
    if not (tol > 0 and max_iter >= 1 and 0 < min_increment <= 1):
        raise ValueError("tol must be > 0, max_iter >= 1 and 0 < min_increment <= 1")
    if nonlinear is None:
        nonlinear = abs(load) > LINEAR_LOAD_LIMIT

    if int(intorder) != intorder or intorder < 2:
        raise ValueError(f"intorder must be an integer >= 2, got {intorder!r}")
    if not -1.0 < poisson < 0.5:
        raise ValueError(f"poisson must lie in (-1, 0.5), got {poisson!r}")
    model = _SolidModel(mesh_t, float(grading), int(intorder), float(poisson))
    tip_point = np.array([LENGTH, 0.0, 0.0])
    iters = steps = cutbacks = 0

    if not nonlinear:
        # the tangent at u = 0 is the linear-elasticity stiffness
        K = model.tangent(np.zeros(model.nfree))
        u = _factor_solve(K, load * model.fext)
        rel = float(np.linalg.norm(K @ u - load * model.fext)
                    / max(np.linalg.norm(load * model.fext), 1e-300))
        steps = 1
        if not np.all(np.isfinite(u)):
            raise SolidSolveError("linear solve produced non-finite values", 0.0)
    else:
        u = np.zeros(model.nfree)
        u_prev, done_prev = u, 0.0
        done, dlam, rel = 0.0, 1.0 / load_steps, 0.0
        fnorm_unit = np.linalg.norm(model.fext) * abs(load)
        while done < 1.0 - 1e-12:
            target = min(1.0, done + dlam)
            if 1.0 - target < 1e-9:
                target = 1.0
            fnorm = max(fnorm_unit * target, 1e-300)
            # secant predictor from the last two equilibria saves Newton steps
            guess = u if done == 0.0 else u + (target - done) / (done - done_prev) * (u - u_prev)
            u_new, it, ok, rel_try = _newton(model, guess, target * load, fnorm, tol,
                                             max_iter, _factor_solve)
            iters += it
            if ok:
                u_prev, done_prev = u, done
                u, done, rel = u_new, target, rel_try
                steps += 1
            else:
                dlam *= 0.5
                cutbacks += 1
                if dlam < min_increment:
                    raise SolidSolveError(
                        f"Newton failed at load factor {target:.6g} with the increment "
                        f"cut back below {min_increment:g}", done)
        # Converged is not the same as right: SVK admits spurious collapsed
        # equilibria, so screen the state before reporting it.
        if model.min_det_F(u) <= 0:
            raise SolidSolveError("converged state has inverted elements (det F <= 0)", done)

    tip = model.point_value(u, tip_point)
    if nonlinear or load != 0:
        bad = (not np.all(np.isfinite(tip))
               or abs(tip[1]) >= LENGTH
               or (load != 0 and np.sign(tip[1]) != -np.sign(load)))
        if bad:
            raise SolidSolveError(f"implausible tip displacement {tip.tolist()}",
                                  1.0 if not nonlinear else done)
    return {
        "load": float(load),
        "mesh": list(mesh_t),
        "grading": float(grading),
        "intorder": int(intorder),
        "poisson": float(poisson),
        "nonlinear": bool(nonlinear),
        "dofs": int(model.ndofs),
        "tip_displacement": [float(v) for v in tip],
        "newton_iterations": int(iters),
        "load_steps_taken": int(steps),
        "wall_time_s": time.perf_counter() - t0,
        "relative_residual": float(rel),
        "cutbacks": int(cutbacks),
    }
