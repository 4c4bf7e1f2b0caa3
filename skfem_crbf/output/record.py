"""Run a system and keep everything on disk: history.csv, frames.pvd, summary.json, renders."""
from __future__ import annotations

import json
from pathlib import Path

from ..solvers import IntegrationError, simulate
from .history import HistoryWriter


def record_run(system, out, t_end: float, dt_out: float, integrator: str, sensors: list,
               options: dict | None = None, frame_every: int = 5, vtk: bool = True, gif: bool = False,
               png: bool = False, field: str = "eps_xx", progress: bool = True,
               summary: dict | None = None, title: str = "", bodies=()):
    """Simulate ``system`` and write its results into the folder ``out`` as they are produced.

    Writes ``history.csv`` (one row per sample, the sensors' columns with
    units), ``frames.pvd`` (every ``frame_every``-th sample, unless ``vtk``
    is False), ``summary.json`` (``summary`` plus the run's outcome and
    counters; ``bodies`` are drawn in the frames) and optionally ``pendulum.gif`` / ``pendulum.png`` renders.
    A failed run keeps what it computed.

    Returns
    -------
    result : DynamicResult
    failure : str or None
        The integration error's message if the run stopped early.
    """
    if int(frame_every) != frame_every or frame_every < 1:
        raise ValueError(f"frame_every must be a positive integer, got {frame_every!r}")
    out = Path(out)
    options = dict(options or {})
    units = {k: u for s in sensors for k, u in s.columns().items()}
    frames, gif_states, gif_times = None, [], []
    if vtk:
        from .vtk import FrameWriter
        frames = FrameWriter(out, system.model, "frames", bodies=bodies)
    count = [0]
    failure = None
    with HistoryWriter(out / "history.csv", units) as history:
        def on_sample(t, row, q, v):
            history.write(t, row)
            if count[0] % frame_every == 0:
                e = system.ancf(q, t)
                if frames is not None:
                    frames.write(t, e)
                if gif:
                    gif_states.append(e)
                    gif_times.append(t)
            count[0] += 1

        try:
            result = simulate(system, t_end, dt_out, integrator, callback=on_sample, progress=progress,
                              sensors=sensors, **options)
        except IntegrationError as exc:
            failure, result = str(exc), exc.result
    if frames is not None:
        frames.close()
    t_reached = float(result.times[-1]) if result.times.size else 0.0
    info = {**(summary or {}), "model": system.model.describe(), "integrator": integrator, "t_end": t_end, "dt_out": dt_out,
            "completed": result.completed, "message": result.message, "t_reached": t_reached,
            "wall_time_s": result.wall_time_s, **result.stats, "options": options, "units": result.units}
    (out / "summary.json").write_text(json.dumps(info, indent=2))
    if gif and gif_states:
        from .render import render_animation
        render_animation(out / "pendulum.gif", system.model, gif_states, gif_times, field=field)
    if png:
        from .render import render_static_png
        render_static_png(out / "pendulum.png", system.model, system.ancf(result.q, t_reached), field=field,
                          title=f"{title}, t = {t_reached:.3g} s" if title else f"t = {t_reached:.3g} s")
    return result, failure
