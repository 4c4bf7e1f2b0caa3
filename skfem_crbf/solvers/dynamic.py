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

import functools
import inspect
import sys
import time
import typing
from dataclasses import dataclass, field
from typing import Protocol, Sequence

import numpy as np

from ..kinematics.checks import check_count, check_positive
from ..model.system import ENERGY_COLUMNS
from .adams import Adams
from .errors import IntegrationError, StepFailure
from .genalpha import GeneralizedAlpha
from .monitors import ElementRotationMonitor, check_state
from .recorder import Recorder
from .samples import SampleBlock, block_energies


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

#: default limit on integration steps (and on output samples) of one run: 2 s of the
#: paper's pendulum take 1000 generalized-alpha steps, explicit Adams on 55 elements 2e5
STEP_LIMIT = 5_000_000


def integrator_options(name: str) -> list[str]:
    """The keyword options an integrator accepts (its constructor's, after the state)."""
    return [p for p, _ in _parameters(_integrator_class(name)) if p not in ("system", "q0", "v0")]


@functools.lru_cache(maxsize=None)
def _parameters(cls) -> tuple:
    # inspect.signature takes a tenth of a millisecond, and simulate asks twice per run
    return tuple(inspect.signature(cls).parameters.items())


def integrator_switches(name: str) -> list[str]:
    """The options of an integrator that are on/off switches (annotated ``bool`` or ``bool | None``).

    None, where allowed, is the integrator's automatic choice (genalpha's ``compiled``).
    """
    hints = typing.get_type_hints(_integrator_class(name).__init__)
    return [p for p in integrator_options(name) if hints.get(p) in (bool, bool | None)]


def switch_allows_none(name: str, option: str) -> bool:
    """Whether the switch ``option`` of integrator ``name`` takes None (its automatic choice)."""
    return typing.get_type_hints(_integrator_class(name).__init__).get(option) == bool | None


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

    def measure_block(self, system, block) -> dict:
        return block_energies(system, block)


def simulate(system, t_end: float, dt_out: float = 0.01, integrator: str = "genalpha", v0=None,
             p_start=None, callback=None, keep_states: bool = False, progress: bool = False,
             blowup: float = 1e3, sensors: Sequence | None = None, rotation_warning: bool = True,
             step_limit: int = STEP_LIMIT, **options) -> DynamicResult:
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
        ``'genalpha'`` (implicit; options ``h``, ``rho_inf``, ``tol``, ``step_tol``
        for error-controlled steps, ...) or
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
    step_limit
        Most integration steps (accepted and rejected) and output samples
        of the run (default :data:`STEP_LIMIT`).  A run whose ``t_end /
        dt_out`` or ``t_end / h`` exceeds it is refused before it starts
        (instead of running for days); one that needs more steps on the way
        stops with an :class:`IntegrationError`.
    """
    t_end = check_positive(t_end, "t_end")
    dt_out = check_positive(dt_out, "output interval dt_out")
    if dt_out > t_end:
        raise ValueError(f"output interval must lie in (0, t_end], got {dt_out!r} > t_end = {t_end!r}")
    check_positive(blowup, "blowup")
    step_limit = check_count(step_limit, "step_limit")
    _check_count_estimate(t_end / dt_out, "output samples (t_end / dt_out)", step_limit)
    if callback is not None and not callable(callback):
        raise ValueError(f"callback must be callable, got {callback!r}")
    sensors = [_SystemEnergies()] if sensors is None else _check_sensors(sensors)
    units = {}
    for sensor in sensors:
        units.update(sensor.columns())
    q0, v = system.initial_state(_numbers(v0, "v0"), _numbers(p_start, "p_start"))
    system.reset_counters()
    integ = make_integrator(integrator, system, q0, v, **_capped(integrator, options, step_limit))
    rotation_monitor = ElementRotationMonitor(system, warn=rotation_warning)
    # a fixed step (or a bound on it, Adams' max_step) gives at least t_end / h steps; checked before
    # aligning, which only shortens the step and would overflow for one far below the output interval
    # (error-controlled steps choose their own number: the step limit stops them on the way)
    controlled = getattr(integ, "step_tol", None) is not None
    fixed_step = None if controlled else getattr(integ, "h_nominal", None) or _positive_option(options, "max_step")
    if fixed_step:
        _check_count_estimate(t_end / fixed_step, "integration steps (t_end / step)", step_limit)
    integ.align(dt_out)
    if getattr(integ, "h_nominal", None) and not controlled:
        _check_count_estimate(t_end / integ.h_nominal, "integration steps (t_end / h)", step_limit)
    nout = int(round(t_end / dt_out))
    times = [min(k * dt_out, t_end) for k in range(nout + 1)]
    if times[-1] < t_end - 1e-12:
        times.append(t_end)
    limit = blowup * max(system.length, 1.0)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(times) - 1, desc=f"{integrator} t", unit="sample", file=sys.stderr, leave=False)
    recorder = Recorder(system, sensors, units, keep_states, callback)
    record = recorder.sample

    def result(completed, message, wall):
        stats = dict(integ.stats)
        stats.update(force_evaluations=system.force_evaluations,
                     tangent_evaluations=system.tangent_evaluations, **rotation_monitor.summary())
        return DynamicResult(integrator, np.array(recorder.times), recorder.history(), integ.q.copy(),
                             integ.v.copy(), stats, wall, completed, message, recorder.states, units)

    def record_block(block):
        recorder.block(block, rotation_monitor)
        if bar is not None:
            bar.update(len(block))

    t0 = time.perf_counter()
    try:
        check_state(system, integ.q, 0.0)
        rotation_monitor(integ.q, 0.0)
        record(0.0, integ.q, integ.v)
        if getattr(integ, "blockable", False):
            _advance_blocks(integ, system, times[1:], limit, step_limit, integrator, record_block)
        else:
            for t in times[1:]:
                integ.advance(t)
                stats = integ.stats
                if stats["steps"] + stats["rejected_steps"] > step_limit:
                    raise StepFailure(_too_many_steps(integrator, step_limit, t))
                if not (np.all(np.isfinite(integ.q)) and np.all(np.isfinite(integ.v))):
                    raise StepFailure(f"{integrator}: non-finite state at t = {t:.6g} s")
                if np.max(np.abs(integ.q)) > limit:
                    raise StepFailure(_blew_up(integrator, t, limit))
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


def _advance_blocks(integ, system, times, limit: float, step_limit: int, integrator: str, record_block) -> None:
    """Advance through ``times`` in blocks of samples, each one compiled call, and record each block.

    Blocks grow from 4 samples (doubling while one takes under 50 ms, up to
    512, halving when one takes over 0.2 s), so that a progress bar and the
    callbacks still follow the run.
    The checks of the sample-by-sample loop run inside the compiled call,
    at every step (finite state, rotation singularity) and every sample
    (step limit, blow-up); the samples before a failure are recorded first.
    """
    n, i, size = integ.q.size, 0, 4
    times = np.asarray(times, dtype=float)
    while i < times.size:
        ts = times[i:i + size]
        Q, V = np.empty((ts.size, n)), np.empty((ts.size, n))
        start = time.perf_counter()
        k, failure = integ.advance_block(ts, Q, V, limit, step_limit)
        if k:
            record_block(SampleBlock(system, ts[:k], Q[:k], V[:k]))
        if failure == "step_limit":
            raise StepFailure(_too_many_steps(integrator, step_limit, ts[k]))
        if failure == "blowup":
            raise StepFailure(_blew_up(integrator, ts[k], limit))
        if failure is not None:
            raise failure
        i += k
        took = time.perf_counter() - start
        if took < 0.05:
            size = min(2 * size, 512)
        elif took > 0.2:  # the run got slower (step cuts): keep the progress bar and callbacks following it
            size = max(size // 2, 1)


def _too_many_steps(integrator: str, step_limit: int, t: float) -> str:
    return (f"{integrator}: more than step_limit = {step_limit} steps by t = {t:.6g} s; "
            "raise step_limit (CLI: --max-steps) or use a larger step")


def _blew_up(integrator: str, t: float, limit: float) -> str:
    return f"{integrator}: solution blew up at t = {t:.6g} s (a coordinate exceeds {limit:g})"


def _check_count_estimate(count: float, what: str, limit: int) -> None:
    if not count <= limit:  # also catches an overflow to inf
        raise ValueError(f"{count:.3g} {what} exceed the limit of {limit} steps of one run: shorten t_end, "
                         "take larger steps or raise step_limit (CLI: --max-steps)")


def _positive_option(options: dict, name: str) -> float | None:
    """An integrator option that bounds the step (e.g. Adams' ``max_step``), if given and positive."""
    value = options.get(name)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 else None


def _numbers(values, name: str):
    """``values`` as a float array (None stays None), or a ValueError naming ``name``."""
    if values is None:
        return None
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {values!r}"[:200]) from None


def _check_sensors(sensors) -> list:
    try:
        sensors = list(sensors)
    except TypeError:
        raise ValueError(f"sensors must be a list of sensors, got {sensors!r}") from None
    for s in sensors:
        if not (callable(getattr(s, "columns", None)) and callable(getattr(s, "measure", None))):
            raise ValueError(f"{s!r} is not a sensor: it needs columns() and measure(system, q, v, t)")
    return sensors


def _capped(integrator: str, options: dict, step_limit: int) -> dict:
    """The options with an integrator's own per-interval step limit (``max_steps``) at most ``step_limit``."""
    if "max_steps" not in integrator_options(integrator):
        return options
    default = dict(_parameters(_integrator_class(integrator)))["max_steps"].default
    given = options.get("max_steps", default)
    if isinstance(given, (int, np.integer)) and not isinstance(given, bool) and given > step_limit:
        return {**options, "max_steps": step_limit}
    return options
