"""Implicit generalized-alpha integrator (Chung & Hulbert 1993; Arnold & Bruls 2007 form).

For ``r(q, q', q'') = 0`` the step from t_n to t_n + h solves for the true
acceleration ``q''_{n+1}`` with

    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n
    q_{n+1}  = q_n + h q'_n + h^2 (1/2 - beta) a_n + h^2 beta a_{n+1}
    q'_{n+1} = q'_n + h (1 - gamma) a_n + h gamma a_{n+1}

(``a`` is the acceleration-like auxiliary variable of Arnold & Bruls).  The
parameters follow from the spectral radius at infinity ``rho_inf``:
``alpha_m = (2 rho - 1)/(rho + 1)``, ``alpha_f = rho/(rho + 1)``,
``gamma = 1/2 + alpha_f - alpha_m``, ``beta = (gamma + 1/2)^2 / 4``
(second order; rho_inf = 1 is the trapezoidal rule, no numerical damping).

Newton iterations are *modified*: the banded LU of the iteration matrix is
kept across iterations and steps and rebuilt only when convergence slows
(contraction rate above ``rebuild_rate``), a step needed many iterations,
or the step size changed.  A step whose iterations fail with a fresh
matrix is halved (cut-back); after a few good steps the size grows back,
though not, for a while, to a size that failed (``step_control.regrow``).

By default each step attempt (or a whole output interval, where nothing
changes in time) runs in compiled code with the same rules
(:mod:`~skfem_crbf.solvers.genalpha_compiled`); ``_step`` below is the
readable NumPy reference, which ``compiled=False`` selects.
"""
from __future__ import annotations

import numpy as np

from ..kinematics.checks import check_count, check_positive, check_real
from ..model.linalg import BandedLU, SingularMatrixError
from ..model.step_data import compiled_support
from .errors import StepFailure, newton_failure, nonfinite_forces
from .monitors import check_state
from .rotated_matrix import keep_translation, kept_translation, node_rotations, translation_arrays, turn, vector_groups
from .step_control import (attempt_size, check_step_control, error_coefficient, local_error, local_error_message,
                           newton_memory, next_step, note_newton_failure, on_ladder, position_coordinates,
                           regrow, step_factor)


#: step (s) below which the Newton test tightens with h^2 (see ``GeneralizedAlpha``'s ``tol``)
TOL_STEP = 2e-3

#: the kept factors serve a step whose size differs from theirs by at most this fraction: the last step of
#: an output interval, ``t_out - t``, differs from h by round-off, and an exact comparison refactorised
#: there (half the factorisations of the thin pendulum)
H_SAME = 1e-9


def genalpha_coefficients(rho_inf: float):
    """(alpha_m, alpha_f, beta, gamma) of the Chung-Hulbert method."""
    check_real(rho_inf, "rho_inf")
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf!r}")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 + af - am
    beta = 0.25 * (gamma + 0.5) ** 2
    return am, af, beta, gamma


class GeneralizedAlpha:
    """Generalized-alpha time stepping of a :class:`~skfem_crbf.model.system.BeamSystem`.

    Parameters
    ----------
    system
        The equations of motion.
    q0, v0
        Initial free coordinates and velocities.
    h
        Nominal step size (s); it is adjusted down to divide the output
        interval.
    rho_inf
        Spectral radius at infinity, in [0, 1] (default 0.8: mild damping
        of the unresolved axial and cross-section modes).
    tol
        Convergence when the coordinate correction of a Newton iteration
        (estimated to the limit with the contraction rate) is below
        ``tol * L * min(1, (h / TOL_STEP)^2)`` (L the beam length); in
        [1e-15, 1e-2]: below, round-off never lets it pass, above, iterates
        far from a solution would.  The factor keeps the acceleration error
        the test lets through (``tol L / (beta h^2)``) from growing as the
        step shrinks below ``TOL_STEP`` = 2 ms (with ``tol * L`` alone a
        finer step carried a larger Newton error, so refining the step
        stopped reducing the error; ``tests/test_integrators.py`` measures
        it), and never below ``1e-15 L``.
        Steps of 2 ms and more are unchanged.
    max_iter
        Newton iterations per attempt (1 to 1000).
    h_min
        Smallest step before giving up (default ``h / 2**12``), in (0, h].
    rebuild_rate
        Contraction rate above which the iteration matrix is rebuilt, in (0, 1].
    compiled
        Run each step attempt in compiled code
        (:mod:`~skfem_crbf.solvers.genalpha_compiled`): ``None`` (default)
        where the system allows it (:func:`~skfem_crbf.model.step_data.compiled_support`;
        :attr:`compiled_reason` says why not), ``True`` to require it (a
        ``ValueError`` names what prevents it), ``False`` for the NumPy
        path.  Both give the same trajectories to round-off.
    turn_matrix
        Turn the kept iteration matrix with the nodes' rotations since it
        was factorised (:mod:`~skfem_crbf.solvers.rotated_matrix`; ANCF24
        and LINBEAM18 meshes): a beam that turns as a whole then keeps one
        factorisation for many steps (the thin pendulum: 0.35 instead of
        0.8 factorisations per step; a hub or a free flight: one for the
        run).  Its iterations converge linearly, so a step ends nearer its
        tolerance than with a matrix refreshed every step or two: a
        spin-up's Newton error grew from 1.5e-7 to 2.5e-6 of the history
        at 2 ms (``tests/test_integrators.py``; a smaller ``tol`` buys it
        back).  ``False`` keeps the matrix as it was factorised, which is
        faster where the mass dominates the matrix (a stiff beam at a
        short step; see ``docs/compiled_step.md``).
    step_tol
        Error-controlled steps (:mod:`~skfem_crbf.solvers.step_control`):
        the estimated local error of the nodes' positions stays below
        ``step_tol * L`` per step (L as for ``tol``, at least 1 m), and
        ``h`` is only the first step.
        ``None`` (default): fixed steps of ``h`` (shortened to divide the
        output interval; halved only where Newton fails).  In
        [1e-12, 1e-1].  Steps still land on every output time.
    h_max
        Largest step with ``step_tol`` (default: no bound but the output
        times), at least ``h``.
    """

    name = "genalpha"

    def __init__(self, system, q0, v0, h: float = 2e-3, rho_inf: float = 0.8, tol: float = 1e-9,
                 max_iter: int = 12, h_min: float | None = None, rebuild_rate: float = 0.3,
                 compiled: bool | None = None, turn_matrix: bool = True, step_tol: float | None = None,
                 h_max: float | None = None):
        h = check_positive(h, "step size h")
        step_tol, h_max = check_step_control(step_tol, h_max, h)
        tol = check_real(tol, "Newton tolerance tol", 1e-15, 1e-2)
        max_iter = check_count(max_iter, "max_iter", 1, 1000)
        if h_min is not None and check_positive(h_min, "smallest step h_min") > h:
            raise ValueError(f"smallest step h_min must not exceed the step h = {h:g}, got {h_min!r}")
        rebuild_rate = check_real(rebuild_rate, "rebuild_rate", 0.0, 1.0, low_open=True)
        if not isinstance(turn_matrix, (bool, np.bool_)):
            raise ValueError(f"turn_matrix must be True or False, got {turn_matrix!r}")
        self.system = system
        self.am, self.af, self.beta, self.gamma = genalpha_coefficients(rho_inf)
        self.rho_inf = rho_inf
        self.h_nominal = float(h)
        self.h = float(h)
        self._h_min_given = h_min
        self.h_min = self.h_nominal / 2 ** 12 if h_min is None else float(h_min)
        self.tol = tol * max(system.length, 1.0)
        self._tol_floor = 1e-15 * max(system.length, 1.0)
        self.max_iter = int(max_iter)
        self.rebuild_rate = rebuild_rate
        self.step_tol, self.h_max = step_tol, h_max
        #: err = _err_scale h^2 max |a_{n+1} - a_n| over the position coordinates (0: fixed steps)
        self._err_scale = (0.0 if step_tol is None else
                           error_coefficient(self.am, self.af, self.beta) / (step_tol * max(system.length, 1.0)))
        self._positions = position_coordinates(system, step_tol is not None)
        self._dt_out = np.inf  # the output interval (align): error-controlled sizes are its divisors
        self.t = 0.0
        self.q = np.array(q0, dtype=float)
        self.v = np.array(v0, dtype=float)
        self.qdd = system.acceleration(self.q, self.v, 0.0)  # consistent initial acceleration
        self.a = self.qdd.copy()
        self.steps = self.rejected_steps = self.newton_iterations = self.factorizations = 0
        self.error_rejections = 0  # rejected steps (included in rejected_steps) whose Newton iterations converged
        self._lu, self._lu_h, self._rebuild = None, None, True
        #: the nodal vectors by which the kept matrix is turned with the nodes (None: used as it is)
        self._groups = vector_groups(system.model.layout, system.reduced) if turn_matrix else None
        self._p_ref, self._R = None, np.zeros((system.model.layout.nnodes, 3, 3))
        if self._groups is not None:
            self._translation = (self._groups[3], *translation_arrays(self._groups[3], system.free.size))
        self._good, self._failed = 0, newton_memory()  # (the Newton memory: step_control.next_step)
        if compiled not in (None, True, False):
            raise ValueError(f"compiled must be None, True or False, got {compiled!r}")
        self.compiled_reason = compiled_support(system) if compiled is not False else "compiled=False"
        if compiled is True and self.compiled_reason is not None:
            raise ValueError(f"compiled=True: {self.compiled_reason}")
        self._compiled = None
        if self.compiled_reason is None:
            from .genalpha_compiled import CompiledStep
            self._compiled = CompiledStep(system, (self.am, self.af, self.beta, self.gamma), self._groups)

    @property
    def compiled(self) -> bool:
        """Whether steps run in compiled code (else :attr:`compiled_reason` says why not)."""
        return self._compiled is not None

    def align(self, dt_out: float) -> None:
        """Make the nominal step divide the output interval so samples fall on steps.

        With ``step_tol`` the steps land on the output times anyway: the
        first step is at most the interval.
        """
        if self.step_tol is not None:
            self._dt_out = float(dt_out)
            self.h = on_ladder(self.h, self._dt_out)
            return
        n = max(1, int(np.ceil(dt_out / self.h_nominal - 1e-9)))
        self.h_nominal = self.h = dt_out / n
        if self._h_min_given is None:
            self.h_min = self.h_nominal / 2 ** 12

    @property
    def stats(self) -> dict:
        return {"steps": self.steps, "rejected_steps": self.rejected_steps,
                "newton_iterations": self.newton_iterations, "factorizations": self.factorizations,
                "compiled_step": self.compiled, **({} if self.step_tol is None else
                                                   {"error_rejections": self.error_rejections})}

    def advance(self, t_target: float) -> None:
        """Step to ``t_target`` (raises :class:`StepFailure`, keeping the last good state)."""
        if self._compiled is not None and self._compiled.multistep:
            return self._advance_compiled(t_target)
        while t_target - self.t > 1e-9 * self.h_nominal:
            h = min(self.h, t_target - self.t) if self.step_tol is None else attempt_size(self.h, t_target - self.t)
            before = self.q, self.v, self.a, self.qdd  # _step replaces, never edits, these arrays
            if self._step(h):
                if self.step_tol is not None:
                    accepted, factor = step_factor(local_error(self.a, before[2], self._positions,
                                                               self._err_scale * h * h))
                    if not accepted:
                        self.q, self.v, self.a, self.qdd = before
                        self.rejected_steps += 1
                        self.error_rejections += 1
                        self._good = 0
                        self.h = on_ladder(factor * h, self._dt_out)
                        if self.h < self.h_min:
                            raise StepFailure(local_error_message(self.t, h, self.h_min))
                        continue
                    self.h = on_ladder(next_step(h, self.h, factor, self.h_max, self._good, self._failed,
                                                 self.steps + 1), self._dt_out)
                self.t = t_target if abs(t_target - self.t - h) <= 1e-9 * self.h_nominal else self.t + h
                check_state(self.system, self.q, self.t)
                self.steps += 1
                self._good += 1
                h_new = self.h if self.step_tol is not None else \
                    regrow(self.h, self.h_nominal, self._good, self._failed, self.steps)
                if h_new > self.h:
                    self.h, self._good = h_new, 0
            else:
                self.rejected_steps += 1
                self._good = 0
                self._rebuild = True
                self.h = 0.5 * h
                note_newton_failure(self._failed, h, self.steps)  # no growth back to h for a while
                if self.h < self.h_min:
                    raise newton_failure(self.t, h, self.h_min)

    def _tolerance(self, h: float) -> float:
        # never below the 1e-15 L that round-off lets pass (a small h with a small tol would reject every step)
        return max(self.tol * min(1.0, (h / TOL_STEP) ** 2), self._tol_floor)

    def _step(self, h: float) -> bool:
        if self._compiled is not None:
            return self._compiled_step(h)
        s, am, af, beta, gamma = self.system, self.am, self.af, self.beta, self.gamma
        c = (1.0 - af) / (1.0 - am)
        t1 = self.t + h
        bp, gp = h * h * beta * c, h * gamma * c
        a_base = (af * self.qdd - am * self.a) / (1.0 - am)
        q_base = self.q + h * self.v + h * h * (0.5 - beta) * self.a
        v_base = self.v + h * (1.0 - gamma) * self.a
        # constant-acceleration predictor: extrapolating q'' does not help, the
        # acceleration carries the (damped) high-frequency axial content
        qdd = self.qdd.copy()
        if self._lu_h is None or not abs(self._lu_h - h) <= H_SAME * h:
            self._rebuild = True
        fresh, turning, prev, it_used = False, False, None, 0
        tol = self._tolerance(h)
        for it in range(1, self.max_iter + 1):
            it_used = it
            a = a_base + c * qdd
            q = q_base + h * h * beta * a
            v = v_base + h * gamma * a
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                break
            try:
                if self._rebuild:
                    r, ab = s.residual(q, v, qdd, t1, tangent=True, beta_p=bp, gamma_p=gp)
                    if self._groups is not None:  # before dgbtrf overwrites ab (non-finite: BandedLU refuses it)
                        kept_translation(ab.T, s.assembler.kl, s.assembler.ku, *self._translation)
                    self._lu = BandedLU(ab, s.assembler.kl, s.assembler.ku)
                    self._lu_h, self._rebuild, fresh, prev, turning = h, False, True, None, False
                    self.factorizations += 1
                    if self._groups is not None:
                        self._p_ref = s.full(q, v, t1)[0]
                else:
                    r = s.residual(q, v, qdd, t1)
                    if it == 1 and self._groups is not None:
                        node_rotations(self._groups[0], self._p_ref, s.full(q, v, t1)[0], self._R)
                        turning = True
            except SingularMatrixError:
                break
            if not np.isfinite(r).all():
                # St. Venant-Kirchhoff forces are polynomial: a finite state never
                # gives NaN, so this is corrupted input, not a step that is too long
                raise nonfinite_forces(self.t + h)
            if turning:  # the kept matrix turned with the nodes: T S^-1 T^T (rotated_matrix)
                _, free, node, _ = self._groups
                d = -r
                turn(free, node, self._R, d, True)
                d = self._lu.solve(d)
                turn(free, node, self._R, d, False)
                keep_translation(*self._translation, r, d)
            else:
                d = self._lu.solve(-r)
            qdd = qdd + d
            dq = bp * float(np.max(np.abs(d)))
            if not np.isfinite(dq):
                break
            rate = None if prev is None or prev == 0.0 else dq / prev
            if dq <= tol or (rate is not None and rate < 1.0 and rate / (1.0 - rate) * dq <= tol):
                self.newton_iterations += it
                a = a_base + c * qdd
                self.q = q_base + h * h * beta * a
                self.v = v_base + h * gamma * a
                self.a, self.qdd = a, qdd
                if it > 4:
                    self._rebuild = True
                return True
            if rate is not None and rate > self.rebuild_rate:
                if fresh and rate >= 1.0:
                    break  # diverging even with a current matrix
                if not fresh:
                    self._rebuild = True
            prev = dq
        self.newton_iterations += it_used
        return False

    def _advance_compiled(self, t_target: float) -> None:
        """:meth:`advance` in one compiled call (motions and time-scaled loads, if any, compiled too)."""
        from .genalpha_compiled import advance_steps, failure_of
        failure = failure_of(self, self._run_compiled(advance_steps, float(t_target)))
        if failure is not None:
            raise failure

    @property
    def blockable(self) -> bool:
        """Whether :meth:`advance_block` can run a block of output samples in one compiled call."""
        return self._compiled is not None and self._compiled.multistep

    def advance_block(self, times, Q: np.ndarray, V: np.ndarray, limit: float, step_limit: int):
        """Step to every time of ``times`` in turn (:attr:`blockable` only), the state there into rows of Q, V.

        The same steps as :meth:`advance` to each time, with the checks
        :func:`~skfem_crbf.solvers.dynamic.simulate` makes at each sample,
        in one compiled call (:func:`~skfem_crbf.solvers.genalpha_compiled.advance_samples`).
        Returns ``(k, failure)``: rows ``0..k-1`` are done; ``failure`` is
        None if all are, ``'step_limit'`` (more than ``step_limit`` steps),
        ``'blowup'`` (a coordinate beyond ``limit`` at ``times[k]``; the
        state is that sample's) or the :class:`StepFailure` of a step.
        """
        from .genalpha_compiled import BLOWUP, STEP_LIMIT, advance_samples, failure_of
        targets = np.ascontiguousarray(times, dtype=float)
        # the compiled loop counts in int64: a larger limit is no limit
        cap = min(int(step_limit), int(np.iinfo(np.int64).max))
        k, code = self._run_compiled(advance_samples, targets, extra=(float(limit), cap, Q, V))
        reason = {STEP_LIMIT: "step_limit", BLOWUP: "blowup"}.get(code)
        return int(k), (reason if reason is not None else failure_of(self, code))

    def _run_compiled(self, kernel, target, extra=()):
        """Call ``kernel`` (advance_steps or advance_samples) on this state and take its state and counters back."""
        c, s = self._compiled, self.system
        state = np.array([self.q, self.v, self.a, self.qdd])
        p, pd = s.full(self.q, self.v, self.t)  # driven entries: set at every step's time by the motions' arrays
        pdd = np.zeros(p.size)
        clock = np.array([self.t, self.h, self.h_nominal, self.h_min, self.h, *self._failed])
        counts = np.array([self.steps, self.rejected_steps, self.newton_iterations, self.factorizations, self._good,
                           s.force_evaluations, s.tangent_evaluations, self.error_rejections], dtype=np.int64)
        c.flags[0] = int(self._rebuild)
        out = kernel(c.data, c.free, state, p, pd, pdd, c.force(0.0), c.scales(0.0), clock, target,
                     np.array([self.tol, self._tol_floor, TOL_STEP, self._err_scale, self.h_max, self._dt_out]),
                     self._positions, counts, c.coef, self.max_iter, self.rebuild_rate, c.abT, c.piv, c.Lc,
                     c.flags, c.lu_h, c.turned, c.motion, c.timed, *extra)
        self.q, self.v, self.a, self.qdd = (x.copy() for x in state)
        self.t, self.h, self._clock, self._failed = float(clock[0]), float(clock[1]), clock, clock[5:]
        (self.steps, self.rejected_steps, self.newton_iterations, self.factorizations, self._good,
         s.force_evaluations, s.tangent_evaluations, self.error_rejections) = (int(x) for x in counts)
        self._rebuild = c.rebuild
        return out

    def _compiled_step(self, h: float) -> bool:
        from .genalpha_compiled import CONVERGED, NONFINITE
        c = self._compiled
        code, its, state = c.attempt(self.q, self.v, self.a, self.qdd, self.t + h, h, self._tolerance(h),
                                     self.max_iter, self.rebuild_rate, self._rebuild)
        self._rebuild = c.rebuild
        self.factorizations += c.factorizations
        if code != NONFINITE:  # the NumPy path raises before it counts the iterations
            self.newton_iterations += its
        if code == NONFINITE:
            raise nonfinite_forces(self.t + h)
        if code != CONVERGED:
            return False
        self.q, self.v, self.a, self.qdd = state
        return True
