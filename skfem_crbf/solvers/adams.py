"""Explicit variable-step, variable-order Adams integrator (the paper's choice, section 7.2).

The paper integrates with a variable-step, variable-order Adams-Bashforth-
Moulton PECE method (Shampine & Gordon).  Here it is ODEPACK's VODE in its
non-stiff Adams mode with functional iteration (``mf = 10``, no Jacobian)
through :class:`scipy.integrate.ode`, on the first-order form
``y = [q, q']``, ``y' = [q', q''(q, q')]``.  Being explicit, its step is
bounded by the stiffest mode of the mesh (axial and cross-section modes),
which is what makes the paper's CPU times grow so fast with the mesh.
"""
from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import ode

from ..kinematics.checks import check_count, check_real
from .errors import StepFailure
from .monitors import check_state

_VODE_MESSAGES = {
    -1: "too many steps (excess work)", -2: "tolerances too small for machine precision",
    -3: "illegal input", -4: "repeated error test failures (an unstable or non-smooth problem)",
    -5: "repeated convergence failures of the corrector (stiff problem: use genalpha)",
    -6: "a solution component vanished with pure relative tolerance",
}


class Adams:
    """Adams-Moulton PECE (VODE, non-stiff) stepping of a :class:`~skfem_crbf.model.system.BeamSystem`.

    Parameters
    ----------
    system, q0, v0
        The equations of motion and the initial state.
    rtol, atol
        VODE's relative and absolute local error tolerances: rtol in
        [1e-15, 0.1], atol in [1e-30, 0.01 max(L, 1)] (L the beam length).
        Below, the error test fails on round-off and the run crawls; above,
        VODE steps over the motion (measured: atol = 0.01 L breaks the energy
        balance of a pendulum by 2 %, 1e6 by a factor 2000).
    max_step
        Largest step (0: unbounded).
    max_steps
        Internal steps allowed between two output samples before giving up.
    min_step
        Smallest step VODE may take (0: none); forcing it above the stable
        step of the mesh makes the run fail (reported) instead of crawling.
    """

    name = "adams"

    def __init__(self, system, q0, v0, rtol: float = 1e-6, atol: float = 1e-8, max_step: float = 0.0,
                 max_steps: int = 2_000_000, min_step: float = 0.0):
        rtol = check_real(rtol, "relative tolerance rtol", 1e-15, 0.1)
        atol = check_real(atol, "absolute tolerance atol", 1e-30, 1e-2 * max(system.length, 1.0))
        max_step = check_real(max_step, "max_step", 0.0)
        min_step = check_real(min_step, "min_step", 0.0)
        if max_step and min_step > max_step:
            raise ValueError(f"min_step must not exceed max_step = {max_step:g}, got {min_step!r}")
        max_steps = check_count(max_steps, "max_steps")
        self.system = system
        self.n = q0.size
        self._error = None
        self._error_type = StepFailure
        self._ode = ode(self._rhs).set_integrator("vode", method="adams", with_jacobian=False,
                                                  rtol=rtol, atol=atol, max_step=max_step, min_step=min_step,
                                                  nsteps=int(max_steps))
        self._ode.set_initial_value(np.concatenate([q0, v0]), 0.0)
        self.t = 0.0
        self.q, self.v = np.array(q0, float), np.array(v0, float)

    def align(self, dt_out: float) -> None:
        """Nothing to align: VODE interpolates to the output times."""

    def _rhs(self, t, y):
        if self._error is not None:
            return np.zeros_like(y)
        q, v = y[:self.n], y[self.n:]
        try:
            check_state(self.system, q, t)
        except StepFailure as exc:
            self._error = str(exc)
            self._error_type = type(exc)
            return np.zeros_like(y)
        try:
            a = self.system.acceleration(q, v, t)
        except np.linalg.LinAlgError as exc:
            self._error = f"singular mass matrix at t = {t:.6g} s ({exc})"
            return np.zeros_like(y)
        if not np.all(np.isfinite(a)):
            self._error = f"non-finite acceleration at t = {t:.6g} s"
            return np.zeros_like(y)
        return np.concatenate([v, a])

    @property
    def stats(self) -> dict:
        iw = self._ode._integrator.iwork
        return {"steps": int(iw[10]), "rejected_steps": int(iw[20] + iw[21]),
                "right_hand_sides": int(iw[11])}

    def advance(self, t_target: float) -> None:
        with warnings.catch_warnings():
            # VODE's own warning repeats what StepFailure reports below
            warnings.simplefilter("ignore", UserWarning)
            y = self._ode.integrate(t_target)
        if self._error is not None:
            raise self._error_type(f"adams: {self._error}")
        if not self._ode.successful():
            code = self._ode.get_return_code()
            raise StepFailure(f"adams: VODE stopped at t = {self._ode.t:.6g} s: "
                              f"{_VODE_MESSAGES.get(code, f'return code {code}')}")
        if not np.all(np.isfinite(y)):
            raise StepFailure(f"adams: non-finite state at t = {t_target:.6g} s")
        self.t = t_target
        self.q, self.v = y[:self.n].copy(), y[self.n:].copy()
