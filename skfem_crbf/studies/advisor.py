"""Model no more than a scene needs: recommend element type, mesh and integrator for a tolerance.

The paper's finding (section 7.3) is that no element wins everywhere.
:func:`advise` measures instead of guessing:

1. *Probes*: every element type on coarse meshes (pendulum ``n, 2n, 3n``;
   cantilever 8 and 16), timed one at a time (pendulum probes with 5 ms
   steps, half the cost; the recommendation runs at 2 ms).
2. *Error model*: each element type's limit is extrapolated from its
   probes (Richardson: observed order p from three meshes, at least 2 -
   coarse probes are pre-asymptotic and understate it, which would send
   the advice to needlessly fine meshes; p = 2 with two probes - then
   ``u_inf = u_3 + (u_3 - u_2)/((n_3/n_2)^p - 1)``; for a time history the
   same formula is applied sample by sample with p from the norms of the
   differences between successive probes).  The predicted error of n
   elements is ``floor + err_3 (n_3/n)^p``: ``err_3`` the finest probe's
   distance to its own limit, ``floor`` the distance of that limit to the
   ANCF24 limit (the CRBF elements converge to a slightly different
   answer: their cross-sections are rigid at the nodes).
3. *Cost model*: ``time(n) = a + b n`` fitted to each type's probe timings
   (per-step cost is linear in the mesh, see the benchmarks).
4. The cheapest (element, n) whose predicted error is below ``tol`` (with
   a safety factor) wins; the best configuration of another element type
   is the runner-up.

Tip quantity: the tip deflection (cantilever) or the tip-X history
(pendulum); strain: eps_xx at mid-span (top fibre for the cantilever,
centroid for the pendulum).  Static errors are relative, dynamic ones NRMSE.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..elements.registry import ELEMENTS, element_spec
from .static_tables import observed_order, richardson_extrapolate

SCENES = ("cantilever-small", "cantilever-large", "pendulum-thin", "pendulum-thick")
PROBE_STEP = 5e-3
SAFETY = 0.7  # aim below the tolerance: the error model is an estimate
Q_MIN = 2.0  # coarse probes are pre-asymptotic and understate the order (both parents converge at >= 2)


@dataclass
class Advice:
    """A recommendation and the evidence behind it."""

    scene: str
    quantity: str
    tol: float
    element: str
    elements: int
    integrator: str
    predicted_error: float
    predicted_time_s: float
    probe_time_s: float
    runner_up: dict
    probes: list = field(default_factory=list)
    verified_error: float | None = None
    verified_time_s: float | None = None

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("scene", "quantity", "tol", "element", "elements", "integrator",
                                           "predicted_error", "predicted_time_s", "probe_time_s", "runner_up")}
        if self.verified_error is not None:
            d.update(verified_error=self.verified_error, verified_time_s=self.verified_time_s)
        return d


# ------------------------------------------------------------------ scenes
def _scene(scene):
    """(kind, parameters) of a named scene or a JSON scene file."""
    if not isinstance(scene, (str, Path)):
        raise ValueError(f"scene must be one of {', '.join(SCENES)} or a JSON scene file, got {scene!r}")
    scene = str(scene)
    if scene in ("cantilever-small", "cantilever-large"):
        from ..scenes.paper import LARGE_LOAD, SMALL_LOAD
        return "static", {"load": SMALL_LOAD if scene.endswith("small") else LARGE_LOAD, "model": "gcm"}
    if scene in ("pendulum-thin", "pendulum-thick"):
        return "dynamic", {"preset": scene.split("-")[1]}
    path = Path(scene)
    if not path.is_file():
        raise ValueError(f"unknown scene {scene!r}: choose from {', '.join(SCENES)} or give a JSON scene file")
    try:
        spec = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"scene file {scene}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"scene file {scene}: cannot be read ({exc})") from None
    if not isinstance(spec, dict):
        raise ValueError(f"scene file {scene}: must hold one JSON object (keys kind, E, nu, rho, length, "
                         f"width, height, model), got {json.dumps(spec)[:40]}")
    kind = spec.pop("kind", "pendulum")
    if kind != "pendulum":
        raise ValueError(f"scene file {scene}: only kind 'pendulum' is supported, got {kind!r}")
    from ..forces.material import Material
    from ..kinematics.geometry import straight_beam
    from .cases import normalize
    try:
        normalize({"preset": spec})
        Material(spec["E"], spec["nu"], spec["rho"])
        straight_beam(spec["length"], 1, spec["width"], spec["height"])
        if not spec["rho"] > 0:
            raise ValueError(f"rho: a pendulum needs a positive density, got {spec['rho']!r}")
    except ValueError as exc:
        raise ValueError(f"scene file {scene}: {str(exc).removeprefix('preset: ')}") from None
    return "dynamic", {"preset": spec}


def _evaluate(kind, params, element, n, quantity, cache, options=None):
    """(value, wall time) of one configuration: a float (static) or a history (dynamic)."""
    if kind == "static":
        from ..output.sensors import StrainProbe
        from ..scenes.paper import solve_cantilever
        t0 = time.perf_counter()
        r = solve_cantilever(element, n, params["load"], params["model"])
        wall = time.perf_counter() - t0
        if quantity == "tip":
            return r["tip_displacement"][1], wall
        m = r["_model"]
        eps = StrainProbe(m, 0.5 * float(np.ptp(m.beam.mesh.p[0])), y=m.beam.width / 2).strain(r["_result"].e)[0]
        return eps, wall
    from .cases import run_case
    r = run_case({"preset": params["preset"], "element": element, "elements": n, "options": options or {}}, cache)
    if not r["completed"]:
        return None, r["wall_time_s"]
    return r["history"]["tip_x" if quantity == "tip" else "eps_xx"], r["wall_time_s"]


def _error(kind, value, ref):
    if value is None:
        return float("inf")
    if kind == "static":
        return abs(value - ref) / abs(ref)
    from .cases import nrmse
    return nrmse(value, ref)


def _extrapolate(kind, ns, values):
    """Richardson limit of two or three probe values (scalars or histories).

    With two probes the order is taken as :data:`Q_MIN`.
    """
    if len(ns) == 2:
        return richardson_extrapolate(ns[0], ns[1], np.asarray(values[0], float),
                                      np.asarray(values[1], float), Q_MIN), Q_MIN
    v1, v2, v3 = (np.asarray(v, float) for v in values)
    d1, d2 = np.linalg.norm(v2 - v1), np.linalg.norm(v3 - v2)
    ratio = d1 / d2 if d2 > 0 else np.inf
    p = observed_order(ns, ratio, lo=0.3, default=Q_MIN) if np.isfinite(ratio) and ratio > 1.0 else Q_MIN
    p = max(p, Q_MIN)
    return richardson_extrapolate(ns[1], ns[2], v2, v3, p), p


# ------------------------------------------------------------------ advice
def advise(scene: str, quantity: str = "tip", tol: float = 0.01, verify: bool = False,
           cache_dir=None, max_elements: int = 200, chart=None) -> Advice:
    """Recommend the cheapest element type, element count and integrator for ``tol``.

    Parameters
    ----------
    scene
        ``'cantilever-small'``, ``'cantilever-large'``, ``'pendulum-thin'``,
        ``'pendulum-thick'`` or a JSON scene file (pendulum parameters E,
        nu, rho, length, width, height, model).
    quantity
        ``'tip'`` or ``'strain'``.
    tol
        Target error (relative for statics, NRMSE for dynamics).
    verify
        Run the recommendation against a fine ANCF24 reference.
    cache_dir
        Folder for dynamic run results (default: a temporary folder).
    chart
        Optional PNG path for the speed-against-accuracy chart of the probes.
    """
    if not isinstance(quantity, str) or quantity not in ("tip", "strain"):
        raise ValueError(f"quantity must be 'tip' or 'strain', got {quantity!r}")
    if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and 0 < tol < 1):
        raise ValueError(f"tolerance must lie in (0, 1), got {tol!r}")
    if isinstance(max_elements, bool) or not isinstance(max_elements, int) or max_elements < 1:
        raise ValueError(f"max_elements must be an integer >= 1, got {max_elements!r}")
    kind, params = _scene(scene)
    if cache_dir is None:
        import tempfile
        cache_dir = tempfile.mkdtemp(prefix="skfem-crbf-advise-")
    cache = Path(cache_dir)
    integrator = "newton" if kind == "static" else "genalpha"
    # Dynamic probes run with 5 ms steps: their time error (about 0.2 % NRMSE on the
    # thin pendulum) largely cancels in the differences between probes that drive the
    # error model, and they cost half as much; the recommendation runs at 2 ms.
    probe_options = None if kind == "static" else {"h": PROBE_STEP}
    if kind == "static":  # first-call costs (imports, compiled kernels) would bias the cost model
        for el in ELEMENTS:
            _evaluate(kind, params, el, 2, quantity, cache)
    t_start = time.perf_counter()
    probes = {}
    for el in ELEMENTS:
        probes[el] = [(n, *_evaluate(kind, params, el, n, quantity, cache, probe_options))
                      for n in (element_spec(el).static_probes if kind == "static" else element_spec(el).probes)]
    probe_time = time.perf_counter() - t_start

    a = probes["ancf24"]
    ref, _ = _extrapolate(kind, [x[0] for x in a], [x[1] for x in a])
    candidates = []
    for el, pr in probes.items():
        if any(x[1] is None for x in pr):
            continue  # a probe failed: this element type is not advised
        ns = [x[0] for x in pr]
        own, q = _extrapolate(kind, ns, [x[1] for x in pr])
        # error = model difference to the ANCF24 limit (a floor: e.g. the CRBF
        # elements' rigid nodal sections) + own discretisation error ~ n^-q
        floor = 0.0 if el == "ancf24" else _error(kind, own, ref)
        e3 = _error(kind, pr[-1][1], own)
        times = np.array([x[2] for x in pr])
        b, a0 = np.polyfit(np.array(ns, float), times, 1)
        b, a0 = max(b, 1e-6), max(a0, 0.0)
        budget = SAFETY * tol - floor
        if budget <= 0 or not np.isfinite(e3):
            continue
        q = max(q, Q_MIN)
        # err(n) = floor + e3 (n3 / n)^q <= SAFETY tol  <=>  n >= n3 (e3 / budget)^(1/q)
        n_need = max(1, int(np.ceil(ns[-1] * (e3 / budget) ** (1.0 / q))))
        if n_need > max_elements:
            continue
        err_n = floor + e3 * (ns[-1] / n_need) ** q
        candidates.append({"element": el, "elements": n_need, "integrator": integrator,
                           "predicted_error": float(err_n), "predicted_time_s": float(a0 + b * n_need),
                           "order": float(q), "model_floor": float(floor)})
    if not candidates:
        raise RuntimeError(f"no element type reaches {tol:g} within {max_elements} elements on the probes' trend")
    candidates.sort(key=lambda c: c["predicted_time_s"])
    best = candidates[0]
    runner = next((c for c in candidates[1:] if c["element"] != best["element"]), {})
    probe_rows = [{"element": el, "elements": n, "error": _error(kind, v, ref), "time_s": t}
                  for el, pr in probes.items() for n, v, t in pr]
    adv = Advice(scene, quantity, tol, best["element"], best["elements"], best["integrator"],
                 best["predicted_error"], best["predicted_time_s"], probe_time, runner, probe_rows)
    if chart is not None:
        _chart(chart, adv, candidates)
    if verify:
        value, wall = _evaluate(kind, params, adv.element, adv.elements, quantity, cache)
        adv.verified_error = _error(kind, value, reference_value(kind, params, quantity, cache))
        adv.verified_time_s = wall
    return adv


def reference_value(kind, params, quantity, cache):
    """Fine ANCF24 reference: 80 elements (static), 55 elements with 2 ms steps (dynamic)."""
    if kind == "static":
        return _evaluate(kind, params, "ancf24", 80, quantity, cache)[0]
    from .cases import run_case
    from .dynamics import REFERENCE
    r = run_case({**REFERENCE, "preset": params["preset"]}, cache)
    return r["history"]["tip_x" if quantity == "tip" else "eps_xx"]


def _chart(path, adv, candidates):
    from ..output.charts import pyplot, save_chart
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for el in ELEMENTS:
        pts = sorted((r["error"], r["time_s"]) for r in adv.probes if r["element"] == el and np.isfinite(r["error"]))
        if pts:
            ax.loglog(*zip(*pts), "o-", label=f"{element_spec(el).display_name} probes")
    for c in candidates:
        ax.loglog(c["predicted_error"], c["predicted_time_s"], "x", color="k")
    ax.loglog(adv.predicted_error, adv.predicted_time_s, "*", ms=14, color="tab:red", label="recommended")
    ax.axvline(adv.tol, color="grey", ls="--", lw=0.8)
    ax.set(xlabel=f"estimated error of {adv.quantity}", ylabel="wall time (s)",
           title=f"{adv.scene}: probes and predictions (x) for tol {adv.tol:g}")
    save_chart(fig, ax, path, legend_size=7)
