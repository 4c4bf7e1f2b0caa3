"""Pendulum studies of sections 7.2-7.3: convergence, CPU time (Tables 6-7), speed against accuracy.

Every run is a cached case (:mod:`skfem_crbf.studies.cases`); the studies
only choose cases, compare them with a converged ANCF24 reference and
write CSV tables, markdown and PNG charts.  Timed cases run one at a time
in this process, so no two timed runs share a core.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..elements.registry import ELEMENTS, element_spec
from ..kinematics.checks import check_real
from ..output.charts import pyplot, save_chart
from ..output.tables import markdown_table, write_csv
from ..scenes.paper import paper_units
from ..solvers.step_control import STEP_TOL_RANGE
from .cases import nrmse, run_case
from .paper_data import paper_tables

QUANTITIES = ("tip_x", "eps_xx", "eps_xy")
#: converged reference: ANCF24, 55 elements, generalized-alpha with a 2 ms step
REFERENCE = {"element": "ancf24", "elements": 55, "integrator": "genalpha", "options": {"h": 2e-3}}
PAPER_COUNTS = (1, 5, 15, 25, 35, 45, 55)


def _bar(total, desc):
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, file=sys.stderr, leave=False)


def reference(preset: str, cache_dir, t_end: float = 2.0, reference_case: dict | None = None) -> dict:
    """The converged ANCF24 history of a preset (computed once, then cached)."""
    case = {**(reference_case or REFERENCE), "preset": preset, "t_end": t_end}
    ref = run_case(case, cache_dir)
    if not ref["completed"]:
        raise RuntimeError(f"reference run failed: {ref['message']}")
    return ref


def convergence_study(out, preset: str = "thin", counts: dict | None = None,
                      integrators=("genalpha",), t_end: float = 2.0, options: dict | None = None,
                      reference_case: dict | None = None, step_tols=()) -> list[dict]:
    """NRMSE of tip-X and centre strains against the ANCF24 reference, per element and mesh.

    Writes ``convergence_<preset>.csv``, ``convergence_<preset>_<q>.png``
    (NRMSE against elements, the paper's Figs. 5, 8, 11, 13, 15, 17),
    ``history_<preset>_<q>.png`` (overlays of the finest meshes, Figs. 4, 6,
    7, 9, 10, 12, 14, 16) and ``speed_accuracy_<preset>.png``.

    Parameters
    ----------
    counts
        ``{element: [n, ...]}`` (default: each element's ``convergence_meshes``).
    integrators
        Integrators to run each case with.
    options
        ``{integrator: options}`` (e.g. ``{'adams': {'rtol': 1e-6}}``).
    step_tols
        Tolerances of generalized-alpha's error-controlled steps
        (``step_tol``, :mod:`~skfem_crbf.solvers.step_control`): each is one
        more series, every element on the same meshes, beside the fixed
        steps of ``integrators`` (the charts draw it dashed).  A row's
        ``series`` names its integrator and tolerance.
    """
    out = Path(out)
    cache = out / "cases"
    counts = counts or {el: list(spec.convergence_meshes) for el, spec in ELEMENTS.items()}
    options = options or {}
    step_tols = [check_real(t, "step_tols:", *STEP_TOL_RANGE) for t in step_tols]
    series = [(integ, options.get(integ, {}), None) for integ in integrators]
    series += [("genalpha", {**options.get("genalpha", {}), "step_tol": t}, t) for t in step_tols]
    ref = reference(preset, cache, t_end, reference_case)
    cases = [(el, n, *s) for el, ns in counts.items() for n in ns for s in series]
    bar = _bar(len(cases), f"{preset} convergence")
    rows, finest = [], {}
    for el, n, integ, opts, tol in cases:
        r = run_case({"preset": preset, "element": el, "elements": n, "integrator": integ,
                      "t_end": t_end, "options": opts}, cache)
        row = {"preset": preset, "element": el, "elements": n, "integrator": integ, "step_tol": tol,
               "series": series_name(integ, tol), "completed": r["completed"], "wall_time_s": r["wall_time_s"],
               "steps": r["stats"].get("steps"), "force_evaluations": r["stats"].get("force_evaluations")}
        for q in QUANTITIES:
            row[f"nrmse_{q}"] = nrmse(r["history"][q], ref["history"][q]) if r["completed"] else float("inf")
        rows.append(row)
        if r["completed"] and tol is None and n >= finest.get((el, integ), (0, None))[0]:
            finest[(el, integ)] = (n, r)
        bar.update(1)
    bar.close()
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / f"convergence_{preset}.csv", rows)
    _convergence_charts(out, preset, rows)
    _overlay_charts(out, preset, ref, finest)
    speed_accuracy_chart(out / f"speed_accuracy_{preset}.png", rows, preset)
    return rows


def series_name(integrator: str, step_tol: float | None) -> str:
    """A row's series: its integrator, and its tolerance for error-controlled steps."""
    return integrator if step_tol is None else f"{integrator}, step_tol {step_tol:g}"


def _curves(rows, quantity):
    """``(rows, style, colour, label)`` of every curve (element and series) with finite errors, in the rows'
    order: a colour per element, a line style per series."""
    keys = dict.fromkeys((r["element"], r["series"]) for r in rows)
    styles = {s: ("o-", "s--", "^:", "v-.")[i % 4] for i, s in enumerate(dict.fromkeys(r["series"] for r in rows))}
    colours = {el: f"C{i % 10}" for i, el in enumerate(dict.fromkeys(r["element"] for r in rows))}
    for el, ser in keys:
        sel = [r for r in rows if r["element"] == el and r["series"] == ser and np.isfinite(r[f"nrmse_{quantity}"])]
        if sel:
            yield sel, styles[ser], colours[el], f"{element_spec(el).display_name} ({ser})"


def _crowded(rows) -> bool:
    """More curves than a legend inside the axes leaves room for."""
    return len({(r["element"], r.get("series", r["integrator"])) for r in rows}) > 6


def _convergence_charts(out, preset, rows):
    plt = pyplot()
    for q in QUANTITIES:
        fig, ax = plt.subplots(figsize=(9.5 if _crowded(rows) else 6.5, 4.2))
        for sel, style, colour, label in _curves(rows, q):
            ax.semilogy([r["elements"] for r in sel], [r[f"nrmse_{q}"] for r in sel], style, color=colour,
                        label=label)
        ax.axhline(0.01, color="grey", lw=0.8, ls="--")
        ax.set(xlabel="number of elements", ylabel=f"NRMSE of {q}", title=f"{preset} pendulum: {q} convergence")
        save_chart(fig, ax, out / f"convergence_{preset}_{q}.png", outside=_crowded(rows))


def _overlay_charts(out, preset, ref, finest):
    plt = pyplot()
    for q in QUANTITIES:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        ax.plot(ref["times"], ref["history"][q], "k-", lw=2.5, alpha=0.5,
                label=f"reference ANCF24 n={ref['case']['elements']}")
        for (el, integ), (n, r) in finest.items():
            ax.plot(r["times"], r["history"][q], lw=1, label=f"{element_spec(el).display_name} n={n} ({integ})")
        ax.set(xlabel="time (s)", ylabel=f"{q} ({paper_units()[q]})", title=f"{preset} pendulum: {q} at the finest meshes")
        save_chart(fig, ax, out / f"history_{preset}_{q}.png")


def speed_accuracy_chart(path, rows: list[dict], preset: str, quantity: str = "tip_x") -> Path:
    """Wall time against NRMSE, one curve per element and series (the chart to choose a model by).

    A series is an integrator with fixed steps, or generalized-alpha with
    error-controlled steps at one ``step_tol`` (dashed): rows with a
    ``series`` key (:func:`convergence_study`), else their integrator.
    """
    plt = pyplot()
    rows = [{**r, "series": r.get("series", r["integrator"])} for r in rows if r[f"nrmse_{quantity}"] > 0]
    fig, ax = plt.subplots(figsize=(9.5 if _crowded(rows) else 6.5, 4.5))
    for sel, style, colour, label in _curves(rows, quantity):
        pts = sorted((r[f"nrmse_{quantity}"], r["wall_time_s"], r["elements"]) for r in sel)
        e, t, n = zip(*pts)
        ax.loglog(e, t, style, color=colour, label=label)
        for xi, yi, ni in pts:
            ax.annotate(str(ni), (xi, yi), fontsize=6, xytext=(2, 2), textcoords="offset points")
    ax.axvline(0.01, color="grey", lw=0.8, ls="--")
    ax.set(xlabel=f"NRMSE of {quantity} against the converged ANCF24", ylabel="wall time (s)",
           title=f"{preset} pendulum, 2 s: speed against accuracy (labels: elements)")
    return save_chart(fig, ax, path, legend_size=7, outside=_crowded(rows))


def cpu_time_study(out, presets=("thick", "thin"), counts=PAPER_COUNTS, integrator: str = "genalpha",
                   options: dict | None = None) -> list[dict]:
    """Tables 6 (thick) and 7 (thin): our wall time of the 2 s pendulum next to the paper's CPU time.

    Writes ``cpu_times.csv``, ``cpu_times.md`` and ``cpu_times_<preset>.png``.
    """
    out = Path(out)
    cache = out / "cases"
    paper = paper_tables()["cpu_time_s"]
    tables = {"thick": "table6_thick", "thin": "table7_thin"}
    cases = [(p, el, n) for p in presets for n in counts for el in ELEMENTS]
    bar = _bar(len(cases), "CPU-time cases")
    rows = []
    for preset, el, n in cases:
        r = run_case({"preset": preset, "element": el, "elements": n, "integrator": integrator,
                      "options": options or {}}, cache)
        theirs = paper[tables[preset]].get(str(n), {}).get(element_spec(el).paper_label)
        rows.append({"preset": preset, "element": el, "elements": n, "integrator": integrator,
                     "completed": r["completed"], "wall_time_s": r["wall_time_s"],
                     "steps": r["stats"].get("steps"), "paper_cpu_s": theirs,
                     "speedup": (theirs / r["wall_time_s"]) if theirs and r["wall_time_s"] > 0 else None})
        bar.update(1)
    bar.close()
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "cpu_times.csv", rows)
    (out / "cpu_times.md").write_text(cpu_time_markdown(rows))
    plt = pyplot()
    for preset in presets:
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        for el in ELEMENTS:
            pts = [(r["elements"], r["wall_time_s"], r["paper_cpu_s"]) for r in rows
                   if r["preset"] == preset and r["element"] == el]
            n, ours, theirs = zip(*pts)
            line, = ax.semilogy(n, ours, "o-", label=f"{element_spec(el).display_name} (ours)")
            ax.semilogy(n, [t if t else np.nan for t in theirs], "s--", color=line.get_color(), alpha=0.6,
                        label=f"{element_spec(el).display_name} (paper)")
        ax.set(xlabel="number of elements", ylabel="time for 2 s of motion (s)",
               title=f"{preset} pendulum: CPU time, ours ({integrator}) vs the paper")
        ax.legend(fontsize=7, ncol=2)  # two columns: ours and the paper's of each element side by side
        save_chart(fig, ax, out / f"cpu_times_{preset}.png", legend=False)
    return rows


def cpu_time_markdown(rows: list[dict]) -> str:
    """Markdown tables in the layout of Tables 6-7: ours / paper (speed-up)."""
    lines = []
    for preset, title in (("thick", "Table 6 (thick beam)"), ("thin", "Table 7 (thin beam)")):
        sel = [r for r in rows if r["preset"] == preset]
        if not sel:
            continue
        els = list(dict.fromkeys(r["element"] for r in sel))
        body = []
        for n in sorted({r["elements"] for r in sel}):
            cells = []
            for e in els:
                r = next(x for x in sel if x["element"] == e and x["elements"] == n)
                mark = "" if r["completed"] else " (failed)"
                paper = f" / {r['paper_cpu_s']:.0f} s (x{r['speedup']:.0f})" if r["paper_cpu_s"] else ""
                cells.append(f"{r['wall_time_s']:.2f} s{paper}{mark}")
            body.append([n, *cells])
        lines += [f"### {title}: wall time of 2 s of motion, ours ({sel[0]['integrator']}) / paper CPU time", "",
                  markdown_table(["elements", *(element_spec(e).display_name for e in els)], body,
                                 "r" * (len(els) + 1)), ""]
    return "\n".join(lines)
