"""The paper's scenes: the static cantilever of section 7.1.

The pendulum scenes follow with the dynamics.
"""
from __future__ import annotations

import time

import numpy as np

from .geometry import straight_beam
from .loads import point_load
from .material import Material
from .model import BeamModel
from .solvers.static import solve_static

#: Section 7.1: E, nu, L, section 0.5 m along the load direction y, 0.1 m along z.
CANTILEVER = dict(E=2.07e11, nu=0.3, length=2.0, width=0.5, height=0.1)
SMALL_LOAD = 6.25e4
LARGE_LOAD = 6.25e7
#: Eq. 27 (Timoshenko & Goodier) and the commercial code's values quoted in the paper.
ANALYTIC_SMALL_TIP = -8.06159e-4
COMMERCIAL_TIP = {SMALL_LOAD: -8.1024e-4, LARGE_LOAD: -0.71131}


def cantilever_model(element: str = "ancf24", elements: int = 10, model: str = "gcm",
                     direction=(1.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), **model_options) -> BeamModel:
    """The paper's cantilever beam (section 7.1) as a :class:`BeamModel`."""
    beam = straight_beam(CANTILEVER["length"], elements, CANTILEVER["width"], CANTILEVER["height"],
                         direction=direction, normal=normal)
    material = Material(CANTILEVER["E"], CANTILEVER["nu"])
    return BeamModel(beam, element, material, model, **model_options)


def solve_cantilever(element: str = "ancf24", elements: int = 10, load: float = SMALL_LOAD,
                     model: str = "gcm", direction=(1.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0),
                     load_steps: int | None = None, **model_options) -> dict:
    """Clamp at x = 0, dead tip load ``load`` in N along -y (the section's d2 axis).

    Returns a dict with ``element``, ``elements``, ``model``, ``load``,
    ``tip_displacement`` ([ux, uy, uz] in m, in the beam's own frame
    [axis, y, z]), ``newton_iterations``, ``load_steps``, ``wall_time_s``
    (model setup and solve), ``setup_time_s`` and ``solve_time_s``; the
    solved :class:`BeamModel` and the state are under ``_model``, ``_result``.
    """
    if not np.isfinite(load):
        raise ValueError(f"load must be a finite number, got {load!r}")
    t0 = time.perf_counter()
    m = cantilever_model(element, elements, model, direction, normal, **model_options)
    frame = m.beam.frames[0]
    tip = m.beam.nnodes - 1
    loads = point_load(m, tip, -load * frame[:, 1])
    if load_steps is None:
        # the large load needs increments; a few keep Newton in its basin
        load_steps = 1 if abs(load) <= 1e6 else 4
    t1 = time.perf_counter()
    res = solve_static(m, loads, m.clamp(lambda x: np.isclose(x[0], 0.0)), load_steps=load_steps)
    t2 = time.perf_counter()
    u = m.node_position(res.e, tip) - m.node_position(m.e0, tip)
    return {
        "element": element,
        "elements": int(elements),
        "model": model,
        "load": float(load),
        "tip_displacement": (frame.T @ u).tolist(),
        "newton_iterations": res.newton_iterations,
        "load_steps": res.load_steps,
        "wall_time_s": t2 - t0,
        "setup_time_s": t1 - t0,
        "solve_time_s": t2 - t1,
        "_model": m,
        "_result": res,
    }
