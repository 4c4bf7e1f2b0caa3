"""The generalized-alpha step compiled: predictor, Newton iterations, residual, banded solve, test.

:class:`~skfem_crbf.solvers.genalpha.GeneralizedAlpha` takes this path by
default where the system allows it
(:func:`~skfem_crbf.model.step_data.compiled_support`: the Gram-form
kernel, dead loads, rotation parametrisations with a compiled kernel).
One call of :func:`newton_step` is one step attempt, with the same
iteration, matrix reuse and convergence rules as the NumPy ``_step``
(which stays the readable reference; ``compiled=False`` selects it, and
``tests/test_compiled_step.py`` compares the trajectories).  Python runs
once per step attempt only: the motions' values at the new time and the
dead loads' force, which do not change during the iterations.
"""
from __future__ import annotations

import sys

import numpy as np
from numba import njit

from ..model.band_lu import band_cholesky, band_lu, band_solve, cholesky_solve, cholesky_storage
from ..model.step_data import split_loads, step_data
from ..kinematics.rotations_numba import singularity_of_kind
from ..model.load_time_numba import load_time_arrays, loads_at
from ..model.motion_numba import drive, motion_arrays
from ..model.step_kernels import system_residual
from .genalpha import H_SAME
from .errors import StepFailure, newton_failure, nonfinite_forces
from .monitors import check_state
from .step_control import (attempt_size, local_error, local_error_message, next_step, note_newton_failure, on_ladder,
                           regrow, step_factor)
from .rotated_matrix import (keep_translation, kept_translation, no_groups, node_rotations,
                             translation_arrays, turn)

#: return codes of :func:`newton_step` (and :func:`advance_steps`: SINGULAR, TOO_SMALL, LOCAL_ERROR;
#: :func:`advance_samples`: BLOWUP, STEP_LIMIT)
CONVERGED, FAILED, NONFINITE, SINGULAR, TOO_SMALL, BLOWUP, STEP_LIMIT, LOCAL_ERROR = 0, 1, 2, 3, 4, 5, 6, 7


@njit(cache=True)
def all_finite(X) -> bool:
    """No NaN or inf in X; one pass without the temporary of ``np.isfinite`` (a third of its time on a band)."""
    flat = X.ravel()
    bad = 0
    for i in range(flat.size):
        x = flat[i]
        bad += (x - x) != 0.0  # NaN for inf and NaN; an integer sum, which vectorises
    return bad == 0


@njit(cache=True)
def newton_step(d, free, q0, v0, a0, qdd0, p, pd, pdd, F, nl_scale, h, coef, tol, max_iter, rebuild_rate,
                abT, piv, Lc, flags, lu_h, turned, out):
    """One generalized-alpha step attempt of size h (see ``GeneralizedAlpha._step``).

    ``coef`` = (alpha_m, alpha_f, beta, gamma); ``p, pd, pdd`` hold the
    driven coordinates' values at the new time (their free entries are
    overwritten); ``abT, piv`` the kept LU factors, ``Lc`` the kept Cholesky
    factor, ``flags[0]`` the rebuild flag, ``flags[1]`` 1 where the factor is
    Cholesky's (ANCF meshes: a symmetric matrix, a quarter of the work) and
    ``lu_h[0]`` the step size of the factors, all updated.  On
    success ``out`` rows 0-3 get q, q', a, q''.  Returns ``(code,
    iterations, residuals, tangents, factorisations)``.
    """
    am, af, beta, gamma = coef[0], coef[1], coef[2], coef[3]
    n = q0.size
    c = (1.0 - af) / (1.0 - am)
    bp, gp = h * h * beta * c, h * gamma * c
    a_base = (af * qdd0 - am * a0) / (1.0 - am)
    q_base = q0 + h * v0 + h * h * (0.5 - beta) * a0
    v_base = v0 + h * (1.0 - gamma) * a0
    qdd = qdd0.copy()
    if not abs(lu_h[0] - h) <= H_SAME * h:  # (NaN: no factors yet)
        flags[0] = 1
    gradients, gfree, gnode, translation, MU, Ginv, p_ref, R = turned
    fresh = turning = False
    prev = -1.0  # no previous correction
    nres = ntan = nfac = 0
    r = np.empty(n)
    d_ = np.empty(n)
    it_used = 0
    for it in range(1, max_iter + 1):
        it_used = it
        a = a_base + c * qdd
        q = q_base + h * h * beta * a
        v = v_base + h * gamma * a
        if not (all_finite(q) and all_finite(v)):
            break
        for i in range(n):
            p[free[i]], pd[free[i]], pdd[free[i]] = q[i], v[i], qdd[i]
        if flags[0]:
            system_residual(d, p, pd, pdd, F, nl_scale, True, bp, gp, r, abT)
            ntan += 1
            if not all_finite(abT):
                break  # as a singular matrix: halve the step
            kept_translation(abT, d.kl, d.ku, translation, MU, Ginv)  # before band_lu overwrites abT
            lu_h[0] = h
            flags[0] = 0
            flags[1] = 1 if d.symmetric and band_cholesky(abT, d.kl, d.ku, Lc) else 0
            if flags[1] == 0 and band_lu(abT, d.kl, d.ku, piv) != 0:
                flags[0] = 1
                break  # a singular matrix is not counted (as BandedLU, which raises)
            nfac += 1
            fresh, prev, turning = True, -1.0, False
            if gfree.shape[0]:
                p_ref[:] = p
        else:
            system_residual(d, p, pd, pdd, F, nl_scale, False, bp, gp, r, abT)
            nres += 1
            if it == 1 and gfree.shape[0]:
                node_rotations(gradients, p_ref, p, R)
                turning = True
        if not all_finite(r):
            return NONFINITE, it, nres, ntan, nfac
        for i in range(n):
            d_[i] = -r[i]
        if turning:
            turn(gfree, gnode, R, d_, True)
        if flags[1]:
            cholesky_solve(Lc, d_)
        else:
            band_solve(abT, d.kl, d.ku, piv, d_)
        if turning:
            turn(gfree, gnode, R, d_, False)
            keep_translation(translation, MU, Ginv, r, d_)
        qdd = qdd + d_
        dq = bp * np.max(np.abs(d_))
        if not np.isfinite(dq):
            break
        rate = -1.0 if prev <= 0.0 else dq / prev
        if dq <= tol or (0.0 <= rate < 1.0 and rate / (1.0 - rate) * dq <= tol):
            a = a_base + c * qdd
            out[0] = q_base + h * h * beta * a
            out[1] = v_base + h * gamma * a
            out[2] = a
            out[3] = qdd
            if it > 4:
                flags[0] = 1
            return CONVERGED, it, nres, ntan, nfac
        if rate > rebuild_rate:
            if fresh and rate >= 1.0:
                break  # diverging even with a current matrix
            if not fresh:
                flags[0] = 1
        prev = dq
    return FAILED, it_used, nres, ntan, nfac


@njit(cache=True)
def _needs_check(d, q, p, free):
    """True if the accepted state is not finite or a node passed its rotation singularity threshold."""
    if not all_finite(q):
        return True
    for i in range(free.size):
        p[free[i]] = q[i]
    theta = np.empty(3)
    for k in range(d.kind.size):
        if d.kind[k] < 0 or d.threshold[k] == -np.inf:
            continue
        for i in range(3):
            j = d.padded[k, d.th[k] + i]
            theta[i] = p[j]
        if singularity_of_kind(d.kind[k], theta) < d.threshold[k]:
            return True
    return False


@njit(cache=True)
def advance_steps(d, free, state, p, pd, pdd, F, nl_scale, clock, t_target, tols, positions, counts, coef, max_iter,
                  rebuild_rate, abT, piv, Lc, flags, lu_h, turned, motion, timed):
    """Steps to ``t_target`` with a constant force, as ``GeneralizedAlpha.advance`` does.

    ``motion`` holds the prescribed motions' arrays
    (:func:`~skfem_crbf.model.motion_numba.motion_arrays`, empty without
    motions): their driven coordinates are set at each step's new time.
    ``timed`` those of the time-scaled loads
    (:func:`~skfem_crbf.model.load_time_numba.load_time_arrays`, no time
    functions for steady loads): ``F`` and ``nl_scale`` are set there too.

    ``state`` rows q, q', a, q'' (updated in place), ``clock`` = (t, h, h_nominal, h_min, the step size tried
    last on NONFINITE, the Newton memory of ``step_control.next_step``), ``tols`` = (tol, floor, TOL_STEP, the
    error scale of :mod:`~skfem_crbf.solvers.step_control` (0: fixed steps), h_max, the output interval),
    ``positions`` the free coordinates that the error estimate measures, ``counts`` =
    (steps, rejected, iterations, factorisations, good steps since the last
    cut, residuals, tangents, rejected by the error estimate), all updated.  Returns CONVERGED at the
    target, NONFINITE, SINGULAR (the accepted state needs
    ``check_state``'s verdict), TOO_SMALL (half the failed step is below
    h_min) or LOCAL_ERROR (the step the error estimate asks for is below
    h_min).
    """
    out = np.empty_like(state)
    m_aoff, m_angles, m_K, m_K2, m_X, m_shift, m_rows, m_pick, m_dofs, m_off, m_lin, m_const = motion
    t_F, t_part, t_node, t_fn, t_numbers = timed
    while t_target - clock[0] > 1e-9 * clock[2]:
        h = min(clock[1], t_target - clock[0]) if tols[3] == 0.0 else attempt_size(clock[1], t_target - clock[0])
        tol = max(tols[0] * min(1.0, (h / tols[2]) ** 2), tols[1])
        if m_aoff.size > 1:
            drive(m_aoff, m_angles, m_K, m_K2, m_X, m_shift, m_rows, m_pick, m_dofs, m_off, m_lin, m_const,
                  clock[0] + h, p, pd, pdd)
        if t_fn.size:
            loads_at(t_F, t_part, t_node, t_fn, t_numbers, clock[0] + h, F, nl_scale)
        code, its, nres, ntan, nfac = newton_step(d, free, state[0], state[1], state[2], state[3], p, pd, pdd, F,
                                                  nl_scale, h, coef, tol, max_iter, rebuild_rate, abT, piv, Lc, flags,
                                                  lu_h, turned, out)
        counts[3] += nfac
        counts[5] += nres
        counts[6] += ntan
        if code == NONFINITE:  # raised before the iterations are counted, as in GeneralizedAlpha._step
            clock[4] = h
            return NONFINITE
        counts[2] += its
        if code == CONVERGED and tols[3] > 0.0:  # error control (GeneralizedAlpha.advance)
            accepted, factor = step_factor(local_error(out[2], state[2], positions, tols[3] * h * h))
            if not accepted:
                counts[1] += 1
                counts[7] += 1
                counts[4] = 0
                clock[1] = on_ladder(factor * h, tols[5])
                if clock[1] < clock[3]:
                    clock[4] = h
                    return LOCAL_ERROR
                continue
            clock[1] = on_ladder(next_step(h, clock[1], factor, tols[4], counts[4], clock[5:], counts[0] + 1), tols[5])
        if code == CONVERGED:
            state[:] = out
            clock[0] = t_target if abs(t_target - clock[0] - h) <= 1e-9 * clock[2] else clock[0] + h
            if _needs_check(d, state[0], p, free):  # check_state raises before the step is counted
                return SINGULAR
            counts[0] += 1
            counts[4] += 1
            h_new = regrow(clock[1], clock[2], counts[4], clock[5:], counts[0]) if tols[3] == 0.0 else clock[1]
            if h_new > clock[1]:
                clock[1], counts[4] = h_new, 0
        else:
            counts[1] += 1
            counts[4] = 0
            flags[0] = 1
            clock[1] = 0.5 * h
            note_newton_failure(clock[5:], h, counts[0])
            if clock[1] < clock[3]:
                return TOO_SMALL
    return CONVERGED


@njit(cache=True)
def advance_samples(d, free, state, p, pd, pdd, F, nl_scale, clock, targets, tols, positions, counts, coef, max_iter,
                    rebuild_rate, abT, piv, Lc, flags, lu_h, turned, motion, timed, limit, step_limit, Q, V):
    """:func:`advance_steps` to every time of ``targets`` in turn; the state there into rows of ``Q``, ``V``.

    One call for a block of output samples, with the checks ``simulate``
    makes at each sample in this order: more than ``step_limit`` steps
    (accepted and rejected) so far (STEP_LIMIT), a coordinate beyond
    ``limit`` (BLOWUP); the state is finite and away from its rotation
    singularities after every step (:func:`advance_steps`).  Returns
    ``(k, code)``: rows ``0..k-1`` are done; ``code`` is CONVERGED if all
    are, else the failure at target ``k`` (the state is where it stopped).
    """
    for k in range(targets.size):
        code = advance_steps(d, free, state, p, pd, pdd, F, nl_scale, clock, targets[k], tols, positions, counts,
                             coef, max_iter, rebuild_rate, abT, piv, Lc, flags, lu_h, turned, motion, timed)
        if code != CONVERGED:
            return k, code
        if counts[0] + counts[1] > step_limit:
            return k, STEP_LIMIT
        big = 0.0
        for i in range(state.shape[1]):
            big = max(big, abs(state[0, i]))
        if big > limit:
            return k, BLOWUP
        Q[k] = state[0]
        V[k] = state[1]
    return targets.size, CONVERGED


_FOUND_CACHED: set = set()


def compile_notice(dispatcher=None, what: str = "the time step", takes: str = "about a minute") -> str | None:
    """A line for stderr if ``dispatcher`` (default :func:`newton_step`) is about to be compiled.

    That is: not loaded in this process nor cached on disk.  The first
    compilation after an install takes ``takes`` (numba then caches it next
    to the package, or in its user-wide cache); a silent minute would look
    like a hang.  None when it is cached or the cache cannot be inspected
    (numba internals).
    """
    dispatcher = newton_step if dispatcher is None else dispatcher
    if dispatcher.signatures or dispatcher in _FOUND_CACHED:
        return None
    try:
        if dispatcher._cache._cache_file._load_index():
            # a kernel called only from other kernels never gains signatures here: remember it, since
            # reading the index again costs half a millisecond per integrator
            _FOUND_CACHED.add(dispatcher)
            return None
    except Exception:  # pragma: no cover - another numba version: say nothing rather than guess
        return None
    return f"skfem-crbf: compiling {what} for this machine (once after an install, {takes}; numba caches it)"


class CompiledStep:
    """The arrays and kept factors of one integrator's compiled path.

    ``groups``: the system's :func:`~skfem_crbf.solvers.rotated_matrix.vector_groups`, by which the kept
    matrix is turned with the nodes, or None (it is used as it was factorised).
    """

    def __init__(self, system, coefficients, groups=None):
        note = compile_notice()
        if note:
            print(note, file=sys.stderr, flush=True)
        self.system = system
        self.data = step_data(system)
        n, kl, ku = self.data.n, self.data.kl, self.data.ku
        self.abT = np.zeros((n, 2 * kl + ku + 1))
        self.piv = np.zeros(n, dtype=np.int64)
        self.Lc = cholesky_storage(n, kl)
        self.flags = np.array([1, 0], dtype=np.int64)
        self.lu_h = np.full(1, np.nan)
        self.coef = np.array(coefficients, dtype=float)
        gradients, gfree, gnode, translation = groups if groups is not None else no_groups()
        #: the kept matrix turned with the nodes (:mod:`~skfem_crbf.solvers.rotated_matrix`): the nodal vectors,
        #: the translations with their masses, the configuration of the factors and the last fitted rotation
        #: of every node
        on = groups is not None
        MU, Ginv = translation_arrays(translation, system.free.size)
        self.turned = (gradients, gfree, gnode, translation, MU, Ginv, np.zeros(system.model.e0.size if on else 0),
                       np.zeros((gradients.shape[0], 3, 3)))
        self.free = np.ascontiguousarray(system.free, dtype=np.int64)
        self._e0 = system.model.e0
        self._dead, self._node, _ = split_loads(system.loads)
        self._F_steady = None
        if all(getattr(x, "steady", False) and not fs for x, fs in self._dead):
            self._F_steady = self.force(0.0)
        #: the motions' arrays (empty without motions; None if one has no compiled form)
        self.motion = motion_arrays(system)
        #: the time-scaled loads' arrays (None if a time function or a load's force has no compiled form)
        timed = load_time_arrays(self._dead, self._node, self._e0)
        #: compiled motions and loads (steady, or scaled by compiled time functions): whole intervals run in
        #: one call (:func:`advance_steps`)
        self.multistep = self.motion is not None and timed is not None
        self.timed = timed if timed is not None else load_time_arrays([], [], self._e0)

    def attempt(self, q, v, a, qdd, t1, h, tol, max_iter, rebuild_rate, rebuild):
        """``(code, iterations, (q, v, a, qdd) or None)`` of one step attempt to time t1."""
        s = self.system
        p, pd = s.full(q, v, t1)  # driven values at t1 (free entries are replaced)
        pdd = s._driven_accelerations(t1)
        pdd = np.zeros(p.size) if pdd is None else pdd
        F, nl_scale = self.force(t1), self.scales(t1)
        if rebuild:
            self.flags[0] = 1
        out = np.empty((4, q.size))
        code, its, nres, ntan, nfac = newton_step(self.data, self.free, q, v, a, qdd, p, pd, pdd, F, nl_scale, h,
                                                  self.coef, tol, max_iter, rebuild_rate, self.abT, self.piv,
                                                  self.Lc, self.flags, self.lu_h, self.turned, out)
        s.force_evaluations += nres
        s.tangent_evaluations += ntan
        self.factorizations = nfac
        return code, its, (tuple(out) if code == CONVERGED else None)

    def force(self, t: float) -> np.ndarray:
        """The dead loads' ANCF force at time t (it does not depend on the configuration)."""
        if self._F_steady is not None:
            return self._F_steady
        F = np.zeros(self._e0.size)
        for load, factors in self._dead:
            F += np.prod([f(t) for f in factors]) * load.force(self._e0, t)
        return F

    def scales(self, t: float) -> np.ndarray:
        """The time factors of the node-local loads at time t."""
        return np.array([np.prod([f(t) for f in factors]) for _, factors in self._node], dtype=float)

    @property
    def rebuild(self) -> bool:
        return bool(self.flags[0])


def failure_of(integ, code):
    """The :class:`StepFailure` of a return code of the compiled loop for integrator ``integ`` (None: CONVERGED).

    The same failures, and messages, as the NumPy path of ``GeneralizedAlpha.advance`` raises.
    """
    if code == NONFINITE:
        return nonfinite_forces(integ.t + integ._clock[4])
    if code == SINGULAR:
        try:
            check_state(integ.system, integ.q, integ.t)  # raises with the node and the remedy
        except StepFailure as exc:
            return exc
        raise AssertionError("compiled and NumPy singularity checks disagree")  # pragma: no cover
    if code == TOO_SMALL:
        return newton_failure(integ.t, 2.0 * integ.h, integ.h_min)
    if code == LOCAL_ERROR:
        return StepFailure(local_error_message(integ.t, integ._clock[4], integ.h_min))
    if code != CONVERGED:  # pragma: no cover - a code the compiled loop does not return
        raise AssertionError(f"unexpected return code {code} of the compiled step")
    return None
