"""Time integration driver: one interface for every integrator, sampled outputs, kept results.

``simulate`` advances an integrator from one output time to the next,
records :meth:`BeamSystem.outputs` there and hands every sample to an
optional callback (CSV writers, VTK frame writers) as it is produced, so
an interrupted or failed run keeps everything computed so far.  Failure
(Newton divergence at the smallest step, a VODE error, NaN or blow-up)
raises :class:`IntegrationError`, whose ``result`` holds the samples up to
the last good time.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .adams import Adams
from .genalpha import GeneralizedAlpha, StepFailure

INTEGRATORS = {"genalpha": GeneralizedAlpha, "adams": Adams}


@dataclass
class DynamicResult:
    """Sampled history of a run.

    Attributes
    ----------
    times : ndarray
        Output times (s).
    history : dict of ndarray
        One array per output (``tip_x``, ``eps_xx``, ``energy_total``, ...).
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


class IntegrationError(RuntimeError):
    """The integration stopped; ``result`` holds the samples up to the failure."""

    def __init__(self, message: str, result: DynamicResult):
        super().__init__(message)
        self.result = result


def make_integrator(name: str, system, q0, v0, **options):
    """Construct integrator ``name`` (``'genalpha'`` or ``'adams'``)."""
    try:
        cls = INTEGRATORS[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; choose from {', '.join(INTEGRATORS)}") from None
    return cls(system, q0, v0, **options)


def simulate(system, t_end: float, dt_out: float = 0.01, integrator: str = "genalpha", v0=None,
             p_start=None, callback=None, keep_states: bool = False, progress: bool = False,
             blowup: float = 1e3, **options) -> DynamicResult:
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
    callback
        ``callback(t, row, q, v)`` after every sample (``row`` the outputs dict).
    keep_states
        Also keep the free coordinates of every sample in ``result.states``.
    progress
        Show a progress bar (simulated time) on stderr.
    blowup
        Stop when a coordinate exceeds ``blowup`` times the beam length.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be positive, got {t_end!r}")
    if not (np.isfinite(dt_out) and 0 < dt_out <= t_end):
        raise ValueError(f"output interval must lie in (0, t_end], got {dt_out!r}")
    q0, v = system.initial_state(v0, p_start)
    integ = make_integrator(integrator, system, q0, v, **options)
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
        row = system.outputs(q, vel)
        rows.append(row)
        done.append(t)
        if keep_states:
            states.append(q.copy())
        if callback is not None:
            callback(t, row, q, vel)

    def result(completed, message, wall):
        history = {k: np.array([r[k] for r in rows]) for k in (rows[0] if rows else {})}
        stats = dict(integ.stats)
        stats.update(force_evaluations=system.force_evaluations,
                     tangent_evaluations=system.tangent_evaluations)
        return DynamicResult(integrator, np.array(done), history, integ.q.copy(), integ.v.copy(),
                             stats, wall, completed, message, states)

    t0 = time.perf_counter()
    try:
        system.check(integ.q, 0.0)
        record(0.0, integ.q, integ.v)
        for t in times[1:]:
            integ.advance(t)
            if not (np.all(np.isfinite(integ.q)) and np.all(np.isfinite(integ.v))):
                raise StepFailure(f"{integrator}: non-finite state at t = {t:.6g} s")
            if np.max(np.abs(integ.q)) > limit:
                raise StepFailure(f"{integrator}: solution blew up at t = {t:.6g} s "
                                  f"(a coordinate exceeds {limit:g})")
            system.check(integ.q, t)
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
