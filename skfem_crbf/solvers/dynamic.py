"""Time integration driver: one interface for every integrator, sensors, kept results.

``simulate`` advances an integrator from one output time to the next,
records what its sensors measure there (:mod:`skfem_crbf.output.sensors`)
and hands every sample to an optional callback (CSV writers, VTK frame
writers) as it is produced, so an interrupted or failed run keeps
everything computed so far.  Failure
(Newton divergence at the smallest step, a VODE error, NaN or blow-up)
raises :class:`IntegrationError`, whose ``result`` holds the samples up to
the last good time.
"""
from __future__ import annotations

import inspect
import sys
import time
from dataclasses import dataclass, field
from typing import Protocol, Sequence

import numpy as np

from ..model.system import ENERGY_COLUMNS
from .adams import Adams
from .errors import IntegrationError, StepFailure
from .genalpha import GeneralizedAlpha
from .monitors import ElementRotationMonitor, check_state


class Integrator(Protocol):
    """What :func:`simulate` needs of a time integrator (register it in :data:`INTEGRATORS`).

    Constructed as ``cls(system, q0, v0, **options)``; raises
    :class:`~skfem_crbf.solvers.errors.StepFailure` (keeping its last good
    state) when it cannot go on.
    """

    #: name in :data:`INTEGRATORS` and on the command line
    name: str
    #: current time and free coordinates and velocities
    t: float
    q: np.ndarray
    v: np.ndarray

    def align(self, dt_out: float) -> None:
        """Adapt to the output interval (e.g. a step that divides it)."""

    def advance(self, t_target: float) -> None:
        """Integrate up to ``t_target``."""

    @property
    def stats(self) -> dict:
        """Counters: ``steps``, ``rejected_steps`` and integrator-specific ones."""


#: name -> integrator class
INTEGRATORS = {"genalpha": GeneralizedAlpha, "adams": Adams}


def integrator_options(name: str) -> list[str]:
    """The keyword options an integrator accepts (its constructor's, after the state)."""
    params = list(inspect.signature(_integrator_class(name)).parameters)
    return [p for p in params if p not in ("system", "q0", "v0")]


def _integrator_class(name):
    try:
        return INTEGRATORS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown integrator {name!r}; choose from {', '.join(INTEGRATORS)}") from None


@dataclass
class DynamicResult:
    """Sampled history of a run.

    Attributes
    ----------
    times : ndarray
        Output times (s).
    history : dict of ndarray
        One array per sensor column (``tip_x``, ``eps_xx``, ``energy_total``, ...).
    units : dict
        Unit of every column of ``history``.
    q, v : ndarray
        Free coordinates and velocities at the last sample.
    stats : dict
        ``steps``, ``rejected_steps``, ``force_evaluations``, ``tangent_evaluations``
        and integrator-specific counters.
    wall_time_s : float
        Time spent integrating (excluding the model setup).
    completed : bool
        False if the run stopped early (see ``message``).
    """

    integrator: str
    times: np.ndarray
    history: dict
    q: np.ndarray
    v: np.ndarray
    stats: dict
    wall_time_s: float
    completed: bool = True
    message: str = ""
    states: list = field(default_factory=list, repr=False)
    units: dict = field(default_factory=dict)


def make_integrator(name: str, system, q0, v0, **options) -> Integrator:
    """Construct integrator ``name`` (a key of :data:`INTEGRATORS`), checking its options."""
    cls = _integrator_class(name)
    unknown = sorted(set(options) - set(integrator_options(name)))
    if unknown:
        raise ValueError(f"integrator {name!r} has no option {', '.join(unknown)}; "
                         f"it takes {', '.join(integrator_options(name))}")
    return cls(system, q0, v0, **options)


class _SystemEnergies:
    """The default sensor: the system's energies (J)."""

    def columns(self) -> dict:
        return dict(ENERGY_COLUMNS)

    def measure(self, system, q, v, t) -> dict:
        return system.energies(q, v, t)


def simulate(system, t_end: float, dt_out: float = 0.01, integrator: str = "genalpha", v0=None,
             p_start=None, callback=None, keep_states: bool = False, progress: bool = False,
             blowup: float = 1e3, sensors: Sequence | None = None, rotation_warning: bool = True,
             **options) -> DynamicResult:
    """Integrate ``system`` from rest (or ``v0``) over [0, t_end].

    Parameters
    ----------
    system
        :class:`~skfem_crbf.model.system.BeamSystem`.
    t_end, dt_out
        End time and output interval (s).
    v0, p_start
        Initial free velocities and all reduced coordinates (default: the
        reference configuration at rest).
    integrator
        ``'genalpha'`` (implicit; options ``h``, ``rho_inf``, ``tol``, ...) or
        ``'adams'`` (explicit VODE Adams; options ``rtol``, ``atol``, ``max_step``).
    sensors
        What to record at every sample: objects with ``columns() -> {name:
        unit}`` and ``measure(system, q, v, t) -> {name: value}``
        (:mod:`skfem_crbf.output.sensors`).  Default: the energies.
    callback
        ``callback(t, row, q, v)`` after every sample (``row`` the sensors' values).
    keep_states
        Also keep the free coordinates of every sample in ``result.states``.
    progress
        Show a progress bar (simulated time) on stderr.
    blowup
        Stop when a coordinate exceeds ``blowup`` times the beam length.
    rotation_warning
        Warn (once) where an element turns its cross-section by more than
        30 degrees; the worst element is in ``result.stats`` either way.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be positive, got {t_end!r}")
    if not (np.isfinite(dt_out) and 0 < dt_out <= t_end):
        raise ValueError(f"output interval must lie in (0, t_end], got {dt_out!r}")
    sensors = [_SystemEnergies()] if sensors is None else list(sensors)
    units = {}
    for sensor in sensors:
        units.update(sensor.columns())
    q0, v = system.initial_state(v0, p_start)
    system.reset_counters()
    integ = make_integrator(integrator, system, q0, v, **options)
    rotation_monitor = ElementRotationMonitor(system, warn=rotation_warning)
    integ.align(dt_out)
    nout = int(round(t_end / dt_out))
    times = [min(k * dt_out, t_end) for k in range(nout + 1)]
    if times[-1] < t_end - 1e-12:
        times.append(t_end)
    rows, states, done = [], [], []
    limit = blowup * max(system.length, 1.0)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(times) - 1, desc=f"{integrator} t", unit="sample", file=sys.stderr, leave=False)

    def record(t, q, vel):
        row = {}
        for sensor in sensors:
            row.update(sensor.measure(system, q, vel, t))
        rows.append(row)
        done.append(t)
        if keep_states:
            states.append(q.copy())
        if callback is not None:
            callback(t, row, q, vel)

    def result(completed, message, wall):
        history = {k: np.array([r[k] for r in rows]) for k in units}
        stats = dict(integ.stats)
        stats.update(force_evaluations=system.force_evaluations,
                     tangent_evaluations=system.tangent_evaluations, **rotation_monitor.summary())
        return DynamicResult(integrator, np.array(done), history, integ.q.copy(), integ.v.copy(),
                             stats, wall, completed, message, states, units)

    t0 = time.perf_counter()
    try:
        check_state(system, integ.q, 0.0)
        rotation_monitor(integ.q, 0.0)
        record(0.0, integ.q, integ.v)
        for t in times[1:]:
            integ.advance(t)
            if not (np.all(np.isfinite(integ.q)) and np.all(np.isfinite(integ.v))):
                raise StepFailure(f"{integrator}: non-finite state at t = {t:.6g} s")
            if np.max(np.abs(integ.q)) > limit:
                raise StepFailure(f"{integrator}: solution blew up at t = {t:.6g} s "
                                  f"(a coordinate exceeds {limit:g})")
            check_state(system, integ.q, t)
            rotation_monitor(integ.q, t)
            record(t, integ.q, integ.v)
            if bar is not None:
                bar.update(1)
    except StepFailure as exc:
        wall = time.perf_counter() - t0
        raise IntegrationError(str(exc), result(False, str(exc), wall)) from None
    finally:
        if bar is not None:
            bar.close()
    return result(True, "", time.perf_counter() - t0)
