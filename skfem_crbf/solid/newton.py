"""Solving the block: the linear solve and Newton with load steps for the SVK problem."""
from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .svk import SolidModel

__all__ = ["SolidSolveError", "factor_solve", "newton", "solve_linear", "solve_load_path"]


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


def factor_solve(K: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    """Sparse LU solve of ``K x = rhs``."""
    # Symmetric-structure ordering is much cheaper in fill than the default
    # COLAMD for these SPD-like matrices.
    lu = spla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    return lu.solve(rhs)


def newton(model: SolidModel, u0: np.ndarray, load: float, fnorm: float,
           tol: float, max_iter: int, solve: Callable) -> tuple[np.ndarray, int, bool, float]:
    """Newton with a backtracking line search.

    A trial step ``u + alpha du`` (alpha = 1, 1/2, ..., 1/64) is accepted if
    it lowers the residual norm, or if it satisfies the Armijo condition on
    the potential energy (dead loads are conservative).  The energy test is
    needed because the first full step of every increment raises ``||R||``
    by one to two orders of magnitude (membrane forces from the rotation
    mismatch) although Newton then converges quadratically; a pure
    residual-norm search cuts those good steps and stalls.

    Returns
    -------
    tuple
        ``(u, iterations, converged, ||R|| / fnorm)``.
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


def solve_linear(model: SolidModel, load: float) -> tuple[np.ndarray, float]:
    """Linear elasticity under ``load``: ``(u_free, relative residual)``."""
    # the tangent at u = 0 is the linear-elasticity stiffness
    K = model.tangent(np.zeros(model.nfree))
    u = factor_solve(K, load * model.fext)
    rel = float(np.linalg.norm(K @ u - load * model.fext)
                / max(np.linalg.norm(load * model.fext), 1e-300))
    if not np.all(np.isfinite(u)):
        raise SolidSolveError("linear solve produced non-finite values", 0.0)
    return u, rel


def solve_load_path(model: SolidModel, load: float, load_steps: int, tol: float,
                    max_iter: int, min_increment: float) -> dict:
    """The SVK equilibrium under the dead load ``load``, reached in load increments.

    Starts with ``load_steps`` equal increments, halves an increment whose
    Newton solve fails, and screens the final state for inverted elements.

    Returns
    -------
    dict
        ``u`` (free DOFs), ``newton_iterations`` (total, including rejected
        attempts), ``load_steps_taken`` (accepted increments), ``cutbacks``
        and ``relative_residual`` of the last increment.

    Raises
    ------
    SolidSolveError
        If an increment below ``min_increment`` still fails, or the
        converged state has ``det F <= 0`` somewhere.
    """
    iters = steps = cutbacks = 0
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
        u_new, it, ok, rel_try = newton(model, guess, target * load, fnorm, tol,
                                        max_iter, factor_solve)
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
    return dict(u=u, newton_iterations=iters, load_steps_taken=steps, cutbacks=cutbacks,
                relative_residual=rel)
