"""Error-controlled step size for generalized-alpha: the local error estimate and the controller.

With ``step_tol`` :class:`~skfem_crbf.solvers.genalpha.GeneralizedAlpha`
chooses its steps so that the estimated local error of the nodes'
positions stays below ``step_tol * L`` per step (L the beam length, at
least 1 m, as for the Newton tolerance), and a user gives that tolerance
instead of h.  Both the NumPy path and the
compiled loop (:mod:`~skfem_crbf.solvers.genalpha_compiled`) call the
compiled functions here, so they take the same steps.

**Estimate.**  Expanding the position update of the Arnold & Bruls form,
``q_{n+1} = q_n + h q'_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}``, with
``a_n ~ q''(t_n + (alpha_m - alpha_f) h)`` (their Eq. 13) against the
Taylor series of the exact solution leaves the local error

    e_{n+1} = (beta - 1/6 + (alpha_m - alpha_f) / 2) h^3 q''' + O(h^4)
           ~ (beta - 1/6 + (alpha_m - alpha_f) / 2) h^2 (a_{n+1} - a_n),

the estimate of Zienkiewicz & Xie (Earthquake Eng. Struct. Dyn. 20, 1991)
for the Newmark rule (``alpha_m = alpha_f``, where the coefficient is
``beta - 1/6``), here with the shift of ``a``.  For rho_inf = 0.8 the
coefficient is 0.0864; for the trapezoidal rule (rho_inf = 1) 1/12.

Only the nodes' positions ``r`` enter the norm (largest component): the
gradient and rotation coordinates carry the cross-section and axial modes
that generalized-alpha damps on purpose, without resolving them, and
whose error is not what a user asks about (an earlier estimate over all
coordinates took steps the positions did not need).  A motion that moves
no node (the cross-sections turning about a held centreline) is
therefore not controlled, and a system without a free node position is
refused.  The first step's estimate is a little low (about 17 % at
rho_inf = 0.8): the initial ``a`` is the acceleration itself, not its
shifted value; so is each step after a change of h.

**Controller.**  The error is O(h^3), so ``h_new = h * 0.9 (1 / err)^(1/3)``
with ``err = |e| / (step_tol L)``.  A step with ``err > 1`` is rejected
and retried with that size (at least a fifth of it).  After an accepted
step the size grows only where the controller's factor is at least
``GROW_MIN`` (to at most ``GROW_MAX`` times, and then down to the ladder
below), and otherwise stays: every change of h changes the
iteration matrix ``M + beta h^2 K``, and a new factorisation costs several
Newton iterations, so small adjustments would cost more than they save.
Nor does it grow in the first ``CALM`` steps after a rejected one (by the
estimate or by Newton, whose failures halve the step as with fixed steps):
a size that just failed is not tried again at once.  A size at which Newton
failed is not grown back to for ``NEWTON_CALM`` accepted steps
(:func:`note_newton_failure`): where the estimate allows steps that
Newton cannot take (a stiff beam at a loose tolerance), growing back after
``CALM`` steps failed again every few steps (the thin pendulum at
step_tol 1e-4: 60 Newton failures in 478 steps).  Sizes are taken from
the ladder ``dt_out / k`` (:func:`on_ladder`) and the steps to an output
time are equal (:func:`attempt_size`; after a rejection inside an
interval, those of its rest): a step shortened to land on a sample, and
the next one back to the full size, would need two factorisations per
sample.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..kinematics.checks import check_positive, check_real

#: the controller's safety factor on the optimal step
SAFETY = 0.9
#: the controller's factor an accepted step needs for the size to grow (then to the ladder at or below
#: GROW_MAX times it: 1.5 or 1.67 times from an odd divisor); below it the size, and the matrix, stay
GROW_MIN = 2.0
#: the most an accepted step grows the size
GROW_MAX = 2.0
#: the most a rejected step shrinks it
SHRINK_MAX = 0.2
#: accepted steps after a rejected one before the size may grow again (as after a Newton cut-back)
CALM = 4
#: accepted steps after a Newton failure before the size may grow back to the size that failed
NEWTON_CALM = 50
#: the range of step_tol (relative to L): below, round-off in the accelerations dominates the estimate
STEP_TOL_RANGE = (1e-12, 1e-1)


def error_coefficient(am: float, af: float, beta: float) -> float:
    """The factor ``beta - 1/6 + (alpha_m - alpha_f)/2`` of the local error estimate (module docstring)."""
    return beta - 1.0 / 6.0 + 0.5 * (am - af)


@njit(cache=True)
def local_error(a_new, a_old, positions, scale):
    """``max_i |a_new - a_old|`` over the position coordinates ``positions`` times ``scale``.

    ``scale`` = ``error_coefficient * h^2 / (step_tol L)``: the result is the
    error ratio ``err`` of the controller (1 = on the tolerance).
    """
    big = 0.0
    for k in range(positions.size):
        i = positions[k]
        big = max(big, abs(a_new[i] - a_old[i]))
    return big * scale


@njit(cache=True)
def step_factor(err):
    """``(accepted, factor)``: whether a step with error ratio ``err`` stands, and its successor's size over its own."""
    if not err <= 1.0:  # NaN too
        f = SAFETY * err ** (-1.0 / 3.0) if np.isfinite(err) else SHRINK_MAX
        return False, max(SHRINK_MAX, f)
    f = GROW_MAX if err <= 0.0 else SAFETY * err ** (-1.0 / 3.0)
    if f < GROW_MIN:
        return True, 1.0
    return True, min(GROW_MAX, f)


@njit(cache=True)
def on_ladder(h, dt_out):
    """The largest ``dt_out / k`` (k = 1, 2, ...) not above h: steps of that size land on every output time."""
    if not np.isfinite(dt_out):
        return h
    return dt_out / max(1.0, np.ceil(dt_out / h - 1e-9))


@njit(cache=True)
def attempt_size(h, remaining):
    """The step to try: ``remaining`` (to the next output time) in equal parts of at most h (one matrix for all)."""
    return remaining / max(1.0, np.ceil(remaining / h - 1e-9))  # (a sliver of an interval: one step)


@njit(cache=True)
def next_step(h_used, h, factor, h_max, good, failed, steps):
    """The step size after an accepted step of ``h_used``.

    ``h`` is the size before it (larger where the step was shortened to land
    on an output time), ``good`` the accepted steps since the last rejected
    one (this one not counted): the size grows only after ``CALM`` of them,
    so that a step that failed (Newton or the estimate) is not tried again
    at once.  ``failed`` is the Newton memory (:func:`newton_memory`) and
    ``steps`` the accepted steps so far, this one included (as for
    :func:`regrow`): within ``NEWTON_CALM`` steps of a Newton failure the
    size stays below the size that failed.
    """
    if factor > 1.0 and good < CALM:
        factor = 1.0
    new = min(factor * h_used, h_max)
    if new > h_used:
        new = max(h_used, min(new, held_below(failed, steps)))  # the ladder (on_ladder) then takes it below
    return max(h, new) if h_used < h else new


@njit(cache=True)
def regrow(h, h_nominal, good, failed, steps):
    """Fixed steps cut back by Newton: the size after an accepted step, doubled towards ``h_nominal`` once
    ``CALM`` steps have passed since the cut (``good``), but not to a size that failed within ``NEWTON_CALM``
    steps (``failed``, ``steps``: as for :func:`next_step`)."""
    if h >= h_nominal or good < CALM:
        return h
    new = min(2.0 * h, h_nominal)
    return h if new >= held_below(failed, steps) else new


@njit(cache=True)
def _within_calm(failed, steps):
    """Fewer than ``NEWTON_CALM`` accepted steps since the Newton failure in ``failed``."""
    return steps - failed[1] < NEWTON_CALM


@njit(cache=True)
def held_below(failed, steps):
    """The bound a size must stay under after ``steps`` accepted steps: just below the failed size within
    ``NEWTON_CALM`` steps of the Newton failure in ``failed`` (:func:`newton_memory`), else none (inf)."""
    return failed[0] * (1.0 - 1e-6) if _within_calm(failed, steps) else np.inf


def newton_memory() -> np.ndarray:
    """``[size, steps]`` of the last Newton failure: none yet (``next_step``, ``note_newton_failure``)."""
    return np.array([np.inf, -np.inf])


@njit(cache=True)
def note_newton_failure(failed, h, steps):
    """Remember that Newton failed at step size h after ``steps`` accepted steps (the smallest such size
    within ``NEWTON_CALM`` steps of the last failure: after a cascade, 10 ms failing and then 5 ms, the
    bound is 5 ms, and 50 steps on the size may grow back to 10 ms, which is then tried again)."""
    failed[0] = min(failed[0], h) if _within_calm(failed, steps) else h
    failed[1] = steps


def local_error_message(t: float, h: float, h_min: float) -> str:
    return (f"generalized-alpha: the local error estimate stays above step_tol at t = {t:.6g} s even with step "
            f"{h:.3g} s (smallest allowed {h_min:.3g} s): raise step_tol or lower h_min, or look for a "
            "discontinuity in the loads or motions there")


def check_step_control(step_tol, h_max, h: float):
    """``(step_tol, h_max)`` of :class:`~skfem_crbf.solvers.genalpha.GeneralizedAlpha` checked (h_max: inf if None)."""
    if step_tol is not None:
        step_tol = check_real(step_tol, "step_tol", *STEP_TOL_RANGE)
    if h_max is None:
        return step_tol, np.inf
    if step_tol is None:
        raise ValueError("h_max bounds error-controlled steps: give step_tol too (fixed steps are h)")
    if check_positive(h_max, "largest step h_max") < h:
        raise ValueError(f"largest step h_max must not be below the first step h = {h:g}, got {h_max!r}")
    return step_tol, float(h_max)


def position_coordinates(system, needed: bool = True) -> np.ndarray:
    """Indices, among the free coordinates, of the nodes' positions ``r`` (what the error estimate measures).

    ``needed``: refuse a system without one (the estimate would see nothing); False: empty, not computed.
    """
    if not needed:
        return np.zeros(0, dtype=np.int64)
    layout = system.model.layout
    names = ("r^1", "r^2", "r^3")
    dofs = [layout.node_dofs(k)[[i for i, x in enumerate(layout.names(k)) if x in names]]
            for k in range(layout.nnodes)]
    dofs = np.concatenate(dofs) if dofs else np.zeros(0, dtype=np.int64)
    out = np.flatnonzero(np.isin(system.free, dofs)).astype(np.int64)
    if out.size == 0:
        raise ValueError("step_tol: the error estimate measures the nodes' positions, and no node position "
                         "is free here; use fixed steps (h)")
    return out
