"""Model no more than a scene needs: recommend element, mesh, integration option and integrator for a tolerance.

The paper's finding (section 7.3) is that no element wins everywhere, and
the locking study (``docs/locking.md``) that the integration option can
matter as much as the element.  :func:`advise` measures instead of
guessing, over every *configuration* (element type, integration option
``'full'`` or ``'selective'``):

1. *Probes*: every configuration on coarse meshes (pendulum ``n, 2n, 3n``,
   see :func:`~.advisor_models.probe_meshes`; cantilever 8 and 16), timed one
   at a time (pendulum probes with 5 ms steps, half the cost; the
   recommendation runs at 2 ms).  The ``full`` configurations go first;
   a ``selective`` one is skipped when its element's full-rule cost
   model says that even one element takes longer than 1.5 times the best
   candidate so far (both options cost the same per evaluation), or when
   (pendulum) its probes would take the selective ones past the time the
   full ones took.
2. *Error model*: each configuration's limit is extrapolated from its
   probes (Richardson: observed order p from three meshes, at least 2 -
   coarse probes are pre-asymptotic and understate it, which would send
   the advice to needlessly fine meshes; p = 2 with two probes - then
   ``u_inf = u_3 + (u_3 - u_2)/((n_3/n_2)^p - 1)``; for a time history the
   same formula is applied sample by sample with p from the norms of the
   differences between successive probes).  The predicted error of n
   elements is ``floor + err_3 (n_3/n)^p``: ``err_3`` the finest probe's
   distance to its own limit, ``floor`` the distance of that limit to the
   limit of ANCF24 with ``full`` rules (the CRBF elements converge to a
   slightly different answer: their cross-sections are rigid at the nodes;
   zero for ANCF24 with either option, whose limits are the same).
3. *Cost model*: ``time(n) = a + b n`` fitted to each configuration's probe
   timings (per-step cost is linear in the mesh, see the benchmarks).
4. The cheapest (element, integration, n) whose predicted error is below
   ``tol`` (with a safety factor) wins; the next cheapest configuration
   (another element, or the same element with the other option) is the
   runner-up.

Tip quantity: the tip deflection (cantilever) or the tip-X history
(pendulum); strain: eps_xx at mid-span (top fibre for the cantilever,
centroid for the pendulum).  Static errors are relative, dynamic ones NRMSE.

Scene files (the format of ``skfem-crbf run``, :mod:`.advisor_scene`) go
the same way with the scene's own integrator and options, a sensor column
(or a sensor's prefix) as the quantity, and two additions: an element
that cannot run the scene (a revolute joint on ANCF nodes) is skipped with
the reason, and if that is ANCF24, the first element that can run it is
the reference instead (its own limit, so its floor is zero).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..elements.registry import ELEMENTS, element_spec
from ..forces.integration import INTEGRATIONS
from .advisor_models import (SCENES, error as _error, evaluate as _evaluate, extrapolate as _extrapolate,
                             probe_meshes, reference_value, scene_spec as _scene)

__all__ = ["SCENES", "Advice", "advise", "reference_value"]

PROBE_STEP = 5e-3
SAFETY = 0.7  # aim below the tolerance: the error model is an estimate
PRUNE_MARGIN = 1.5  # a configuration is skipped only well clear of the best: probe timings are noisy
#: pendulum: the selective probes may take this times as long as the full ones (the advisor's time
#: at most doubles; the static probes take milliseconds, and a budget would only add timing noise)
PROBE_BUDGET = 1.0
#: the ``integration`` argument of :func:`advise`: one option, or both
INTEGRATION_CHOICES = (*INTEGRATIONS, "both")


@dataclass
class Advice:
    """A recommendation and the evidence behind it.

    ``candidates`` holds every configuration that reaches the tolerance on
    the probes' trend, cheapest first; ``probes`` every probe run;
    ``skipped`` the configurations not probed (``element``, ``integration``,
    ``reason``: ``'cannot be cheaper'`` than a candidate, ``'probe budget'``,
    ``'cannot run the scene: ...'`` or ``'a probe run failed: ...'``).
    ``mesh`` is the element count of every member (scene files), and
    ``reference`` the element the errors are measured against.
    """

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
    integration: str = "full"
    probes: list = field(default_factory=list)
    candidates: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    verified_error: float | None = None
    verified_time_s: float | None = None
    mesh: list | None = None
    reference: str = "ancf24"

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("scene", "quantity", "tol", "element", "elements", "integration",
                                           "integrator", "predicted_error", "predicted_time_s", "probe_time_s",
                                           "runner_up", "skipped", "reference")}
        if self.mesh is not None:
            d["mesh"] = self.mesh
        if self.verified_error is not None:
            d.update(verified_error=self.verified_error, verified_time_s=self.verified_time_s)
        return d


def _check(tol, max_elements, integration, element_types) -> tuple:
    """The arguments of :func:`advise` checked (the quantity with its scene); returns the element types."""
    if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and 0 < tol < 1):
        raise ValueError(f"tolerance must lie in (0, 1), got {tol!r}")
    if isinstance(max_elements, bool) or not isinstance(max_elements, int) or max_elements < 1:
        raise ValueError(f"max_elements must be an integer >= 1, got {max_elements!r}")
    if not isinstance(integration, str) or integration not in INTEGRATION_CHOICES:
        raise ValueError(f"integration must be one of {', '.join(INTEGRATION_CHOICES)}, got {integration!r}")
    types = tuple(ELEMENTS) if element_types is None else tuple(element_types)
    bad = [t for t in types if not isinstance(t, str) or t not in ELEMENTS]
    if not types or bad:
        raise ValueError(f"element_types must be names from {', '.join(ELEMENTS)}, got {element_types!r}")
    return types


def _cost_model(pr) -> tuple[float, float]:
    """``(a, b)`` of ``time(n) = a + b n`` fitted to probe runs ``(n, value, time)``."""
    b, a0 = np.polyfit(np.array([x[0] for x in pr], float), np.array([x[2] for x in pr]), 1)
    return max(a0, 0.0), max(b, 1e-6)


def _candidate(kind, el, integ, pr, ref, tol, max_elements, integrator, ref_element="ancf24", mesh_up=None):
    """The cheapest mesh of one configuration predicted to reach ``tol``, or None.

    ``ref_element`` has no model floor; ``mesh_up(n)`` is the coarsest mesh
    ``>= n`` the scene allows (scene files).
    """
    if any(x[1] is None for x in pr):
        return None  # a probe failed: this configuration is not advised
    ns = [x[0] for x in pr]
    own, q = _extrapolate(kind, ns, [x[1] for x in pr])
    # error = model difference to the reference limit (a floor: e.g. the CRBF
    # elements' rigid nodal sections) + own discretisation error ~ n^-q.  ANCF24 is the
    # reference's model with either option (the selective rules are consistent: one limit),
    # so its floor is zero; from coarse probes the two limits' distance is mostly extrapolation error.
    floor = 0.0 if el == ref_element else _error(kind, own, ref)
    e3 = _error(kind, pr[-1][1], own)
    a0, b = _cost_model(pr)
    budget = SAFETY * tol - floor
    if budget <= 0 or not np.isfinite(e3):
        return None
    # err(n) = floor + e3 (n3 / n)^q <= SAFETY tol  <=>  n >= n3 (e3 / budget)^(1/q)
    n_need = max(1, int(np.ceil(ns[-1] * (e3 / budget) ** (1.0 / q))))
    if n_need <= max_elements and mesh_up is not None:
        n_need = mesh_up(n_need)
    if n_need > max_elements:
        return None
    return {"element": el, "integration": integ, "elements": n_need, "integrator": integrator,
            "predicted_error": float(floor + e3 * (ns[-1] / n_need) ** q),
            "predicted_time_s": float(a0 + b * n_need), "order": float(q), "model_floor": float(floor)}


def _probe_selective(kind, configs, probes, candidates, probe, budget, candidate) -> list[dict]:
    """Probe the selective configurations that can win, within ``budget`` seconds; returns the skipped ones.

    Both options cost the same per evaluation (docs/locking.md, section 5), so a
    selective configuration whose element takes longer with full rules on one
    element (``a + b`` of its cost model) than :data:`PRUNE_MARGIN` times the best
    candidate so far cannot win.  The rest go cheapest bound first, so that each
    new candidate prunes more, and one whose probes the full-rule cost model puts
    past the budget is skipped as well.  ``probes`` and ``candidates`` grow in place.
    """
    models = {el: _cost_model(pr) for (el, integ), pr in probes.items() if integ == "full"}
    bound = {c: sum(models.get(c[0], (0.0, 0.0))) for c in configs if c[1] != "full"}
    skipped, spent = [], 0.0
    for el, integ in sorted(bound, key=bound.get):
        a0, b = models.get(el, (0.0, 0.0))
        cost = sum(a0 + b * n for n in probe_meshes(kind, el, integ))
        best = min((c["predicted_time_s"] for c in candidates), default=np.inf)
        reason = ("cannot be cheaper" if bound[(el, integ)] > PRUNE_MARGIN * best else
                  "probe budget" if spent + cost > budget else None)
        if reason:
            skipped.append({"element": el, "integration": integ, "reason": reason})
            continue
        probes[(el, integ)] = probe(el, integ)
        spent += sum(x[2] for x in probes[(el, integ)])
        c = candidate(el, integ, probes[(el, integ)])
        candidates += [c] if c else []
    return skipped


def advise(scene: str | Path | dict, quantity: str = "tip", tol: float = 0.01, verify: bool = False,
           cache_dir=None, max_elements: int = 200, chart=None, integration: str = "both",
           element_types=None, t_end: float | None = None) -> Advice:
    """Recommend the cheapest element type, element count, integration option and integrator for ``tol``.

    Parameters
    ----------
    scene
        ``'cantilever-small'``, ``'cantilever-large'``, ``'pendulum-thin'``,
        ``'pendulum-thick'``, a JSON file with pendulum parameters (E, nu,
        rho, length, width, height, model) or a scene file (a path or dict of
        the format of ``skfem-crbf run``, docs/multibody.md).
    quantity
        ``'tip'`` or ``'strain'``; for a scene file a sensor column
        (``'tip_y'``) or a sensor's prefix (``'tip'``: all its columns).
    tol
        Target error (relative for statics, NRMSE for dynamics).
    verify
        Run the recommendation against a fine ANCF24 reference.
    cache_dir
        Folder for dynamic run results (default: a temporary folder).
    max_elements
        No configuration needing more elements is advised.
    chart
        Optional PNG path for the speed-against-accuracy chart of the probes.
    integration
        ``'full'``, ``'selective'`` or ``'both'`` (the options considered).
    element_types
        Element names to consider (default: every registered element).
        ANCF24 with ``full`` rules is probed for the reference either way.
    t_end
        Scene files only: the end time of every run (default: the scene's).
    """
    types = _check(tol, max_elements, integration, element_types)
    kind, params = _scene(scene, quantity, t_end)
    if kind != "scene" and (not isinstance(quantity, str) or quantity not in ("tip", "strain")):
        raise ValueError(f"quantity must be 'tip' or 'strain', got {quantity!r}")
    if cache_dir is None:
        import tempfile
        cache_dir = tempfile.mkdtemp(prefix="skfem-crbf-advise-")
    cache = Path(cache_dir)
    integrator = {"static": "newton", "dynamic": "genalpha"}.get(kind) or params.integrator
    configs = [(el, integ) for el in types for integ in (INTEGRATIONS if integration == "both" else (integration,))]
    probed = configs + ([("ancf24", "full")] if ("ancf24", "full") not in configs else [])
    skipped = []
    if kind == "scene":  # elements that cannot run the scene; the short run also compiles their kernels
        why = {c: params.check(*c, probe_meshes(kind, *c, params)[0]) for c in probed}
        skipped = [{"element": el, "integration": integ, "reason": f"cannot run the scene: {why[(el, integ)]}"}
                   for el, integ in configs if why[(el, integ)]]
        configs, probed = ([c for c in cs if not why[c]] for cs in (configs, probed))
    # Dynamic probes run with 5 ms steps: their time error (about 0.2 % NRMSE on the
    # thin pendulum) largely cancels in the differences between probes that drive the
    # error model, and they cost half as much; the recommendation runs at 2 ms.
    # Scene files keep their own step: it is the user's choice for the whole run.
    probe_options = {"h": PROBE_STEP} if kind == "dynamic" else None
    if kind == "static":  # first-call costs (imports, compiled kernels) would bias the cost model
        for el, integ in probed:
            _evaluate(kind, params, el, 2, quantity, cache, integration=integ)

    def probe(el, integ):
        return [(n, *_evaluate(kind, params, el, n, quantity, cache, probe_options, integ))
                for n in probe_meshes(kind, el, integ, params)]

    t_start = time.perf_counter()
    probes = {c: probe(*c) for c in probed if c[1] == "full"}
    ref_el = _reference_element(probes, skipped)
    a = probes[(ref_el, "full")]
    ref, _ = _extrapolate(kind, [x[0] for x in a], [x[1] for x in a])

    def candidate(el, integ, pr):
        return _candidate(kind, el, integ, pr, ref, tol, max_elements, integrator, ref_el,
                          params.valid if kind == "scene" else None)
    candidates = [c for el, integ in configs if integ == "full" if (c := candidate(el, integ, probes[(el, integ)]))]
    # the probes' own times, not the clock: a cached probe costs what it cost when it ran
    budget = PROBE_BUDGET * sum(x[2] for pr in probes.values() for x in pr) \
        if kind != "static" and integration == "both" else np.inf
    skipped += _probe_selective(kind, configs, probes, candidates, probe, budget, candidate)
    failures = params.failures if kind == "scene" else {}
    skipped += [{"element": el, "integration": integ,
                 "reason": "a probe run failed" + (f": {failures[(el, integ)]}" if (el, integ) in failures else "")}
                for (el, integ), pr in probes.items() if (el, integ) in configs and any(x[1] is None for x in pr)]
    probe_time = time.perf_counter() - t_start
    if not candidates:
        hint = "; integration 'both' adds the locking-free option" if integration == "full" else ""
        raise RuntimeError(f"no element type reaches {tol:g} within {max_elements} elements on the probes' trend "
                           f"(integration: {integration}{hint})")
    candidates.sort(key=lambda c: c["predicted_time_s"])
    for c in candidates if kind == "scene" else ():
        c["mesh"] = params.mesh(c["elements"])
    best = candidates[0]
    probe_rows = [{"element": el, "integration": integ, "elements": n, "error": _error(kind, v, ref), "time_s": t}
                  for (el, integ), pr in probes.items() for n, v, t in pr]
    adv = Advice(params.name if kind == "scene" else str(scene), quantity, tol, best["element"], best["elements"],
                 best["integrator"], best["predicted_error"], best["predicted_time_s"], probe_time,
                 candidates[1] if len(candidates) > 1 else {}, best["integration"], probe_rows, candidates,
                 skipped, mesh=best.get("mesh"), reference=ref_el)
    if chart is not None:
        _chart(chart, adv)
    if verify:
        value, wall = _evaluate(kind, params, adv.element, adv.elements, quantity, cache,
                                integration=adv.integration)
        adv.verified_error = _error(kind, value, reference_value(kind, params, quantity, cache, ref_el,
                                                                 adv.elements))
        adv.verified_time_s = wall
    return adv


def _reference_element(probes: dict, skipped: list) -> str:
    """ANCF24, or (a scene it cannot run) the first element whose ``full`` probes all ran."""
    ran = [el for (el, integ), pr in probes.items() if integ == "full" and all(x[1] is not None for x in pr)]
    if not ran:
        why = "; ".join(f"{s['element']} {s['integration']}: {s['reason']}" for s in skipped[:2])
        raise RuntimeError(f"no element type runs the scene with full integration ({why or 'every probe failed'})")
    return "ancf24" if "ancf24" in ran else next(el for el in ELEMENTS if el in ran)


# ------------------------------------------------------------------ chart
def _readable_log_axis(axis, values) -> None:
    """Plain-number labels on a log axis, at 1, 2, 5 (or finer) per decade when it spans few decades.

    Matplotlib labels the minor ticks of a log axis that spans less than a
    decade or so, and those labels run into each other.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0], float)
    decades = np.log10(v.max() / v.min()) if v.size else 3.0
    subs = (1.0,) if decades > 3 else (1.0, 2.0, 5.0) if decades > 0.8 else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
    axis.set_major_locator(LogLocator(base=10, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def _chart(path, adv: Advice) -> None:
    from ..output.charts import pyplot, save_chart
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.8))
    colours = {el: f"C{k}" for k, el in enumerate(ELEMENTS)}
    styles = {"full": ("o", "-"), "selective": ("s", "--")}
    xs, ys = [adv.tol], []
    probed = {(r["element"], r["integration"]) for r in adv.probes}
    for el, integ in [(el, integ) for el in ELEMENTS for integ in INTEGRATIONS if (el, integ) in probed]:
        pts = sorted((r["error"], r["time_s"]) for r in adv.probes
                     if (r["element"], r["integration"]) == (el, integ) and np.isfinite(r["error"]) and r["error"] > 0)
        if pts:
            marker, line = styles[integ]
            ax.loglog(*zip(*pts), marker=marker, ls=line, color=colours[el],
                      label=f"{element_spec(el).display_name} {integ} probes")
            xs += [p[0] for p in pts]
            ys += [p[1] for p in pts]
    marks = {"full": "x", "selective": "+"}
    for c in adv.candidates:
        ax.loglog(c["predicted_error"], c["predicted_time_s"], marks[c["integration"]], color=colours[c["element"]],
                  ms=9, mew=1.5)
    for integ in sorted({c["integration"] for c in adv.candidates}):
        ax.loglog([], [], marks[integ], color="k", ms=9, mew=1.5, label=f"prediction at the advised mesh, {integ}")
    ax.loglog(adv.predicted_error, adv.predicted_time_s, "*", ms=15, color="tab:red",
              label=f"recommended: {element_spec(adv.element).display_name} {adv.integration}, n={adv.elements}")
    xs += [c["predicted_error"] for c in adv.candidates]
    ys += [c["predicted_time_s"] for c in adv.candidates]
    ax.axvline(adv.tol, color="grey", ls=":", lw=1.0, label=f"tolerance {adv.tol:g}")
    _readable_log_axis(ax.xaxis, xs)
    _readable_log_axis(ax.yaxis, ys)
    ax.set(xlabel=f"estimated error of {adv.quantity}", ylabel="wall time (s)",
           title=f"{adv.scene}: probes and predictions for tol {adv.tol:g}")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    save_chart(fig, ax, path, legend=False)
