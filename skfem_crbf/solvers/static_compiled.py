"""The Newton iterations of statics compiled: residual, tangent, banded factorisation and tests in one call.

:func:`~skfem_crbf.solvers.static.solve_static` takes this path by default
where the model allows it (:func:`~skfem_crbf.model.step_data.model_support`:
the Gram form, dead loads, nodal moments and follower forces, rotations with
a compiled kernel).  It is the compiled time step's residual
(:func:`~skfem_crbf.model.step_kernels.system_residual`) with no mass and
``beta_p = 1``: ``B^T (f_int - F_ext)`` and the tangent ``B^T (K - dQ/de) B +
sum_i R_i d2e_i/dp2``, the same equations as the NumPy ``newton_increment``, which
stays the readable reference (``compiled=False``; ``tests/test_static_compiled.py``
compares the two).  Load stepping, the rotation-singularity check and the
inertia stay in Python: they run once per increment.

Where the tangent is symmetric (no node-local loads: the Hessian of the
elastic energy and a dead load's potential) it is factorised by the banded
Cholesky, a quarter of the banded LU's work; a tangent that is not positive
definite (past a limit point) falls back to the LU.  A successful Cholesky
factor also gives the inertia of a stable equilibrium (no negative pivots)
without the LDL^T of :mod:`skfem_crbf.solvers.stability`.
"""
from __future__ import annotations

import sys

import numpy as np
from numba import njit

from ..model.band_lu import band_cholesky, band_lu, band_solve, cholesky_solve, cholesky_storage
from ..model.reduced import ReducedMap
from ..model.step_data import model_data, split_loads
from ..model.step_kernels import system_residual
from .genalpha_compiled import all_finite, compile_notice
from .stability import band_inertia


@njit(cache=True)
def newton(d, free, p, F, nl_scale, symmetric, tol_abs, max_iter, abT, abF, piv, Lc, flags):
    """Newton iterations in place on ``p`` (all reduced coordinates) as ``static.newton_increment``.

    ``F`` is the dead loads' ANCF force at the load factor, ``nl_scale`` the
    node-local loads' factors, ``tol_abs`` the residual norm to reach.
    ``abT`` keeps the tangent of the last iterate (for the inertia); ``abF``,
    ``piv`` and ``Lc`` hold the factors; ``flags[0]`` is set once a symmetric
    tangent was not positive definite (an unstable branch: the rest of the
    solve goes straight to the LU).  Returns ``(converged, iterations)``.
    """
    n = free.size
    zeros = np.zeros(p.size)
    r = np.empty(n)
    dp = np.empty(n)
    r0 = -1.0
    for it in range(1, max_iter + 1):
        system_residual(d, p, zeros, zeros, F, nl_scale, True, 1.0, 0.0, r, abT)
        rn = np.sqrt(np.sum(r * r))
        if not np.isfinite(rn):
            return False, it
        if r0 < 0.0:
            r0 = rn
        if rn <= tol_abs:
            return True, it - 1
        if it > 3 and rn > 1e6 * max(r0, tol_abs):
            return False, it
        if not all_finite(abT):
            return False, it  # as BandedLU, which refuses a non-finite matrix
        for i in range(n):
            dp[i] = -r[i]
        if symmetric and flags[0] == 0 and band_cholesky(abT, d.kl, d.ku, Lc):
            cholesky_solve(Lc, dp)
        else:
            if symmetric:
                flags[0] = 1
            abF[:, :] = abT  # factorised in place: abT keeps the tangent
            if band_lu(abF, d.kl, d.ku, piv) != 0:
                return False, it
            band_solve(abF, d.kl, d.ku, piv, dp)
        if not all_finite(dp):
            return False, it
        pn = 0.0
        dn = 0.0
        for i in range(n):
            p[free[i]] += dp[i]
            pn += p[free[i]] ** 2
            dn += dp[i] ** 2
        # a correction at round-off level (as static.newton_increment)
        if np.sqrt(dn) <= 1e-12 * max(np.sqrt(pn), 1.0):
            return True, it
    return False, max_iter


@njit(cache=True)
def _cholesky_inertia(abT, kl, ku, Lc):
    """``(ok, zero pivots)``: a Cholesky factor exists (no negative eigenvalue), and its tiny pivots."""
    if not band_cholesky(abT, kl, ku, Lc):
        return False, 0
    scale = 0.0
    for j in range(abT.shape[0]):
        scale = max(scale, abs(abT[j, kl + ku]))
    zero = 0
    for j in range(abT.shape[0]):
        if Lc[j, 0] * Lc[j, 0] <= 1e-14 * scale:  # a nearly zero LDL^T pivot: band_inertia recounts
            zero += 1
    return True, zero


class CompiledNewton:
    """The arrays and factors of one static solve's compiled Newton iterations.

    Parameters
    ----------
    model
        :class:`~skfem_crbf.model.beam.BeamModel` (checked by
        :func:`~skfem_crbf.model.step_data.model_support` beforehand).
    loads
        :class:`~skfem_crbf.forces.loads.LoadSum` of the solve.
    free
        Free reduced coordinates.
    t
        Time at which time-dependent loads are evaluated.
    """

    def __init__(self, model, loads, free: np.ndarray, t: float):
        note = compile_notice(newton, "the static Newton iterations", "about half a minute")
        if note:
            print(note, file=sys.stderr, flush=True)
        red = ReducedMap(model, free)
        npairs, nd = model.pair_dofs.shape  # the elements and the free bodies' pseudo-elements
        self.data = model_data(model, red, loads, np.zeros((npairs, nd, nd)))
        self.free = np.ascontiguousarray(free, dtype=np.int64)
        dead, node, _ = split_loads(loads)
        F = np.zeros(model.n_e)
        for load, factors in dead:
            F += np.prod([f(t) for f in factors]) * load.force(model.e0, t)
        self.F = F
        self.scales = np.array([np.prod([f(t) for f in factors]) for _, factors in node], dtype=float)
        #: the tangent is the Hessian of a potential (no node-local loads): Cholesky
        self.symmetric = not node
        n, kl, ku = red.free.size, self.data.kl, self.data.ku
        self.abT = np.zeros((n, 2 * kl + ku + 1))
        self.abF = np.zeros_like(self.abT)
        self.piv = np.zeros(n, dtype=np.int64)
        self.Lc = cholesky_storage(n, kl)
        self.flags = np.zeros(1, dtype=np.int64)

    def __call__(self, p: np.ndarray, lam: float, tol_abs: float, max_iter: int) -> tuple[bool, int]:
        """Newton iterations at load factor ``lam`` in place on ``p``; ``(converged, iterations)``."""
        ok, it = newton(self.data, self.free, p, lam * self.F, lam * self.scales, self.symmetric, tol_abs,
                        max_iter, self.abT, self.abF, self.piv, self.Lc, self.flags)
        return bool(ok), int(it)

    def inertia(self) -> tuple[int, int]:
        """Negative and zero eigenvalue counts of the last iterate's tangent (its symmetric part)."""
        d = self.data
        if self.symmetric:
            ok, zero = _cholesky_inertia(self.abT, d.kl, d.ku, self.Lc)
            if ok and zero == 0:
                return 0, 0
        # a nearly singular or indefinite tangent: the shifted factorisations count it
        return band_inertia(np.ascontiguousarray(self.abT.T), d.kl, d.ku)
