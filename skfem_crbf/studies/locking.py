"""Locking study: ``integration="full"`` against ``"selective"`` on four scenes, every element.

* the roll-up of a straight beam by an end moment (tip error against
  Euler-Bernoulli, :func:`skfem_crbf.scenes.locking.rollup`);
* the 45-degree bend (tip against each element's finest mesh and the
  selective ANCF24 finest, :func:`skfem_crbf.scenes.locking.bend_45`);
* the paper's cantilever, both loads (against the analytic small-load tip
  and the commercial large-load tip);
* the thin pendulum of section 7.2 with the ECM (NRMSE of tip X against a
  converged ANCF24 run).

Every configuration is element x option x mesh; a Newton or integrator
failure is a result (``completed`` False, NaN or infinite error).  Each
row has its scene's error under ``error`` and the wall time of model
set-up plus solve under ``wall_time_s``, so :func:`cheapest` compares the
configurations of any scene.  Results are cached in
``<cache>/locking-*.json``, keyed by the code version and the parameters,
so a rerun only recomputes what is missing.
"""
from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from ..elements.registry import ELEMENTS
from ..forces.integration import INTEGRATIONS
from ..forces.material import Material
from ..kinematics.geometry import straight_beam
from ..model.beam import BeamModel
from ..scenes.locking import BEND, ROLLUP, bend_45, rollup
from ..scenes.paper import ANALYTIC_SMALL_TIP, COMMERCIAL_TIP, LARGE_LOAD, SMALL_LOAD, run_pendulum, solve_cantilever
from ..solvers.errors import IntegrationError, StaticSolveError
from .cases import nrmse
from .dynamics import REFERENCE
from .versioning import cached_json, code_version

MODEL = "ecm"
ROLLUP_H = (1.0, 0.1, 0.01)
ROLLUP_F = (0.05, 0.25, 1.0)
STATIC_MESHES = (8, 16, 32, 64)
BEND_SIDES = (1.0, 0.1)
CANTILEVER_MESHES = (4, 8, 16, 32)
#: the paper's two tip loads and the values their tips are compared with
CANTILEVER_REFERENCES = {SMALL_LOAD: ("Eq. 27 (analytic)", ANALYTIC_SMALL_TIP),
                         LARGE_LOAD: ("commercial code", COMMERCIAL_TIP[LARGE_LOAD])}
PENDULUM_ELEMENTS = ("linbeam18", "crbf12")
PENDULUM_MESHES = (5, 15, 35, 65, 95)
#: converged pendulum: ANCF24 with the ECM, 55 elements, generalized-alpha with 2 ms
PENDULUM_REFERENCE = {**REFERENCE, "model": MODEL}
#: tolerances of "reaching" a scene's answer: statics (error / L, relative tip) and pendulum (NRMSE)
STATIC_TOL, DYNAMIC_TOL = 1e-3, 1e-2
#: static solves faster than this (s) are timed twice, the better time kept
RETIME_BELOW = 0.5
#: mesh and repeats of the per-evaluation cost of the internal forces
COST_ELEMENTS, COST_REPEATS = 128, 100


def _cached(cache, name: str, params: dict, compute):
    """``compute()`` (JSON data), stored in ``cache`` under a key of the parameters and the code."""
    if cache is None:
        return compute()
    blob = json.dumps({**params, "code": code_version()}, sort_keys=True, default=str)
    return cached_json(Path(cache) / f"locking-{name}-{hashlib.sha1(blob.encode()).hexdigest()[:10]}.json", compute)


_WARM = set()


def _warm_up(element: str, integration: str) -> None:
    # numba compiles on first use: a tiny solve per configuration, so no timed run pays for it
    if (element, integration) not in _WARM:
        rollup(element, 2, 0.1, 0.05, MODEL, integration=integration)
        _WARM.add((element, integration))


def _static(solve, element: str, integration: str) -> dict:
    """Time ``solve()`` (set-up and solve); a Newton failure is a row with ``completed`` False.

    A solve faster than :data:`RETIME_BELOW` is timed again and the better time kept: other
    processes on the machine would otherwise decide which of two tiny solves looks cheaper.
    """
    _warm_up(element, integration)
    t0 = time.perf_counter()
    try:
        r = solve()
    except StaticSolveError as exc:
        # a limit point of the discrete model below the full load is no solver failure: the page says so
        return {"completed": False, "message": str(exc), "wall_time_s": time.perf_counter() - t0,
                "newton_iterations": None, "load_factor": exc.load_factor, "limit_point": exc.limit_point}
    wall = time.perf_counter() - t0
    if wall < RETIME_BELOW:
        t0 = time.perf_counter()
        solve()
        wall = min(wall, time.perf_counter() - t0)
    return {"completed": True, "message": "", "wall_time_s": wall,
            "newton_iterations": r["_result"].newton_iterations, "_r": r}


def _configs(elements, integrations, meshes):
    return [(el, integ, n) for el in elements for integ in integrations for n in meshes]


def rollup_study(cache=None, h_values=ROLLUP_H, f_values=ROLLUP_F, elements=None,
                 integrations=INTEGRATIONS, meshes=STATIC_MESHES) -> list[dict]:
    """Roll-up rows: ``h``, ``f``, ``element``, ``integration``, ``elements``, ``tip``, ``exact``,
    ``error`` (|tip - Euler-Bernoulli| / L, NaN on failure), ``wall_time_s``, ``completed``."""
    elements = list(elements or ELEMENTS)
    rows = []
    for h in h_values:
        for f in f_values:
            def compute(h=h, f=f):
                out = []
                for el, integ, n in _configs(elements, integrations, meshes):
                    s = _static(lambda: rollup(el, n, h, f, MODEL, integration=integ), el, integ)
                    r = s.pop("_r", None)
                    out.append({"h": h, "f": f, "element": el, "integration": integ, "elements": n, **s,
                                "tip": r["tip"].tolist() if r else [np.nan] * 3,
                                "exact": r["exact"].tolist() if r else None,
                                "error": r["error"] if r else np.nan})
                return out
            rows += _cached(cache, "rollup", {"h": h, "f": f, "elements": elements, "integrations": integrations,
                                              "meshes": meshes}, compute)
    return rows


def bend_study(cache=None, sides=BEND_SIDES, elements=None, integrations=INTEGRATIONS,
               meshes=STATIC_MESHES) -> list[dict]:
    """45-degree bend rows: ``side``, ``element``, ``integration``, ``elements``, ``tip``,
    ``dist_own_finest`` (to the same element and option on the finest mesh), ``dist_reference``
    (to the selective ANCF24 finest, if run), ``error`` (``dist_reference`` over the arc length)."""
    elements = list(elements or ELEMENTS)
    arc = BEND["radius"] * BEND["angle"]
    rows = []
    for side in sides:
        def compute(side=side):
            out = []
            for el, integ, n in _configs(elements, integrations, meshes):
                s = _static(lambda: bend_45(el, n, side, MODEL, integration=integ), el, integ)
                r = s.pop("_r", None)
                out.append({"side": side, "element": el, "integration": integ, "elements": n, **s,
                            "tip": r["tip"].tolist() if r else [np.nan] * 3})
            return out
        part = _cached(cache, "bend", {"side": side, "elements": elements, "integrations": integrations,
                                       "meshes": meshes}, compute)
        tip = {(r["element"], r["integration"], r["elements"]): np.array(r["tip"], float) for r in part}
        ref = tip.get(("ancf24", "selective", max(meshes)))
        for r in part:
            own = tip[(r["element"], r["integration"], max(meshes))]
            r["dist_own_finest"] = float(np.linalg.norm(tip[(r["element"], r["integration"], r["elements"])] - own))
            r["dist_reference"] = (float(np.linalg.norm(np.array(r["tip"], float) - ref)) if ref is not None
                                   else np.nan)
            r["error"] = r["dist_reference"] / arc
        rows += part
    return rows


def cantilever_study(cache=None, loads=(SMALL_LOAD, LARGE_LOAD), elements=None, integrations=INTEGRATIONS,
                     meshes=CANTILEVER_MESHES) -> list[dict]:
    """Cantilever rows: ``load``, ``element``, ``integration``, ``elements``, ``tip`` (deflection along y,
    m), ``reference``, ``error`` (|tip / reference - 1|), ``dist_limit`` (|tip / tip of the selective
    ANCF24 finest - 1|, the formulation's own limit), ``wall_time_s``, ``completed``."""
    elements = list(elements or ELEMENTS)
    rows = []
    for load in loads:
        ref = CANTILEVER_REFERENCES[load][1]

        def compute(load=load, ref=ref):
            out = []
            for el, integ, n in _configs(elements, integrations, meshes):
                s = _static(lambda: solve_cantilever(el, n, load, MODEL, integration=integ), el, integ)
                r = s.pop("_r", None)
                tip = r["tip_displacement"][1] if r else np.nan
                out.append({"load": load, "element": el, "integration": integ, "elements": n, **s,
                            "tip": tip, "reference": ref, "error": abs(tip / ref - 1)})
            return out
        part = _cached(cache, "cantilever", {"load": load, "elements": elements, "integrations": integrations,
                                             "meshes": meshes}, compute)
        limit = next((r["tip"] for r in part if (r["element"], r["integration"], r["elements"])
                      == ("ancf24", "selective", max(meshes))), np.nan)
        for r in part:
            r["dist_limit"] = abs(r["tip"] / limit - 1)
        rows += part
    return rows


def _pendulum_run(cache, element: str, n: int, integration: str, t_end: float, options: dict) -> dict:
    def compute():
        run_pendulum(element, 1, "thin", 0.02, model=MODEL, model_options={"integration": integration},
                     rotation_warning=False)  # warm-up
        t0 = time.perf_counter()
        try:
            _, res = run_pendulum(element, n, "thin", t_end, model=MODEL, rotation_warning=False,
                                  model_options={"integration": integration}, **options)
        except IntegrationError as exc:
            res = exc.result
        return {"tip_x": res.history["tip_x"].tolist(), "wall_time_s": time.perf_counter() - t0,
                "completed": bool(res.completed), "message": res.message, "stats": res.stats}
    return _cached(cache, "pendulum", {"element": element, "elements": n, "integration": integration,
                                       "t_end": t_end, "options": options}, compute)


def pendulum_study(cache=None, elements=PENDULUM_ELEMENTS, integrations=INTEGRATIONS, meshes=PENDULUM_MESHES,
                   t_end: float = 2.0, reference: dict = PENDULUM_REFERENCE) -> dict:
    """Thin pendulum (ECM): ``rows`` (``element``, ``integration``, ``elements``, ``error`` = NRMSE of tip X
    against the reference, infinite for a run that stopped; ``wall_time_s``, ``steps``,
    ``force_evaluations``) and the ``reference`` case with its wall time and ``selective_nrmse``, the
    NRMSE between the reference and the same mesh with ``integration="selective"``."""
    if reference.get("integrator", "genalpha") != "genalpha" or reference.get("model") != MODEL:
        raise ValueError("the pendulum reference must be a generalized-alpha ECM run")
    ref = _pendulum_run(cache, reference["element"], reference["elements"], "full", t_end, reference["options"])
    if not ref["completed"]:
        raise RuntimeError(f"pendulum reference failed: {ref['message']}")
    # the same mesh with the other option: how far the reference itself is from its limit
    other = _pendulum_run(cache, reference["element"], reference["elements"], "selective", t_end,
                          reference["options"])
    spread = nrmse(other["tip_x"], ref["tip_x"]) if other["completed"] else float("inf")
    rows = []
    for el, integ, n in _configs(elements, integrations, meshes):
        r = _pendulum_run(cache, el, n, integ, t_end, {})
        rows.append({"element": el, "integration": integ, "elements": n, "completed": r["completed"],
                     "error": nrmse(r["tip_x"], ref["tip_x"]) if r["completed"] else float("inf"),
                     "wall_time_s": r["wall_time_s"], "steps": r["stats"].get("steps"),
                     "force_evaluations": r["stats"].get("force_evaluations"), "message": r["message"]})
    return {"reference": {**reference, "t_end": t_end, "wall_time_s": ref["wall_time_s"],
                          "selective_nrmse": spread}, "rows": rows}


def evaluation_cost(elements=None, integrations=INTEGRATIONS, n: int = COST_ELEMENTS,
                    repeats: int = COST_REPEATS) -> list[dict]:
    """Best time of one internal force and tangent evaluation per element and option (straight beam,
    ``n`` elements, a perturbed state), the median ``ratio`` selective / full of evaluations taken in
    turn, and the size of the Gram form each option builds."""
    elements = list(elements or ELEMENTS)
    rng = np.random.default_rng(0)
    rows = []
    for el in elements:
        models = {i: BeamModel(straight_beam(ROLLUP["length"], n, 0.1, 0.1), el, Material(1e6, 0.3), MODEL,
                               integration=i) for i in integrations}
        e = models[integrations[0]].e0 + 1e-3 * rng.standard_normal(models[integrations[0]].n_e)
        times = {i: [] for i in integrations}
        for m in models.values():
            m.internal_force(e)  # compile and cache before timing
        for k in range(repeats):  # the options in turn, in alternating order: load changes hit both alike
            for integ in (integrations if k % 2 == 0 else integrations[::-1]):
                t0 = time.perf_counter()
                models[integ].internal_force(e)
                times[integ].append(time.perf_counter() - t0)
        row = {"element": el, "elements": n}
        if "full" in times and "selective" in times:  # median of neighbouring pairs: robust to load spikes
            row["ratio"] = float(np.median(np.divide(times["selective"], times["full"])))
        for integ, m in models.items():
            row[f"{integ}_s"] = min(times[integ])
            row[f"{integ}_form"] = list(m.form.H.shape) if m.form is not None else None
            row[f"{integ}_rules"] = len(m.rules)
        rows.append(row)
    return rows


def cheapest(rows, tol: float, exclude=()):
    """The row of least wall time with ``error <= tol`` (None if there is none); ``exclude`` holds
    ``(element, integration, elements)`` triples left out (a scene's own reference)."""
    ok = [r for r in rows if r["completed"] and r["error"] <= tol
          and (r["element"], r["integration"], r["elements"]) not in exclude]
    return min(ok, key=lambda r: r["wall_time_s"]) if ok else None


def first_within(rows, tol: float) -> dict:
    """``{"element/integration": smallest mesh with error <= tol, or None}``."""
    out = {}
    for r in sorted(rows, key=lambda r: r["elements"]):
        key = f"{r['element']}/{r['integration']}"
        out.setdefault(key, None)
        if out[key] is None and r["completed"] and r["error"] <= tol:
            out[key] = r["elements"]
    return out


def run_locking_study(cache=None, elements=None, integrations=INTEGRATIONS, rollup_h=ROLLUP_H,
                      rollup_f=ROLLUP_F, static_meshes=STATIC_MESHES, bend_sides=BEND_SIDES,
                      cantilever_meshes=CANTILEVER_MESHES, pendulum_elements=PENDULUM_ELEMENTS,
                      pendulum_meshes=PENDULUM_MESHES, pendulum_t_end: float = 2.0,
                      pendulum_reference: dict = PENDULUM_REFERENCE, cost_repeats: int = COST_REPEATS) -> dict:
    """All four scenes and the evaluation cost (defaults: the full study of ``docs/locking.md``).

    Returns plain JSON data: ``parameters``, ``rollup``, ``bend``, ``cantilever`` (rows),
    ``pendulum`` (``reference``, ``rows``), ``cost`` and ``wall_time_s`` per part.
    """
    elements = list(elements or ELEMENTS)
    integrations = list(integrations)
    times, out = {}, {}
    parts = {
        "rollup": lambda: rollup_study(cache, rollup_h, rollup_f, elements, integrations, static_meshes),
        "bend": lambda: bend_study(cache, bend_sides, elements, integrations, static_meshes),
        "cantilever": lambda: cantilever_study(cache, elements=elements, integrations=integrations,
                                               meshes=cantilever_meshes),
        "pendulum": lambda: pendulum_study(cache, pendulum_elements, integrations, pendulum_meshes,
                                           pendulum_t_end, pendulum_reference),
        "cost": lambda: evaluation_cost(elements, integrations, repeats=cost_repeats),
    }
    for name, part in parts.items():
        t0 = time.perf_counter()
        out[name] = part()
        times[name] = time.perf_counter() - t0
    out["parameters"] = {"model": MODEL, "elements": elements, "integrations": integrations,
                         "rollup_h": list(rollup_h), "rollup_f": list(rollup_f),
                         "static_meshes": list(static_meshes), "bend_sides": list(bend_sides),
                         "cantilever_meshes": list(cantilever_meshes),
                         "pendulum_elements": list(pendulum_elements), "pendulum_meshes": list(pendulum_meshes),
                         "static_tol": STATIC_TOL, "dynamic_tol": DYNAMIC_TOL}
    out["wall_time_s"] = times
    return out
