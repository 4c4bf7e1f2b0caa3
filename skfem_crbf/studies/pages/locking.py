"""``docs/locking.md``: full against selective integration on the roll-up, the 45-degree bend, the cantilever
and the thin pendulum, every element.

    python -m skfem_crbf.studies.pages.locking --docs docs [--work DIR] [--render-only]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from ...elements.registry import element_spec
from ...output.charts import pyplot, save_chart
from ...output.tables import markdown_table
from ...scenes.locking import BEND, BEND_PUBLISHED, ROLLUP
from ...scenes.paper import CANTILEVER, PENDULUM
from .. import locking as study
from .common import fill, fmt, machine_stamp, make_page, number_range, sci, stamp

SCENES = ("rollup", "bend", "cantilever", "pendulum")
CHARTS = tuple(f"locking_{s}_{x}.png" for s in SCENES for x in ("elements", "time"))
#: the y-axis of each scene's charts
#: a median selective / full evaluation-time ratio up to this counts as "the same" (timing on a shared machine)
COST_NOISE = 1.1
_ERROR_LABEL = {"rollup": "|tip - Euler-Bernoulli| / L", "bend": "distance to selective ANCF24 finest / arc",
                "cantilever": "|tip / reference - 1|", "pendulum": "NRMSE tip X"}


def collect(work: Path, **options) -> dict:
    """Run (or load from ``work/cases``) the study and draw its charts into ``work``.

    ``options`` go to :func:`skfem_crbf.studies.locking.run_locking_study` (a subset, for tests).
    """
    res = study.run_locking_study(Path(work) / "cases", **options)
    res.update(info=machine_stamp(), rollup_scene=dict(ROLLUP),
               bend_scene={**BEND, "angle_deg": math.degrees(BEND["angle"])}, bend_published=BEND_PUBLISHED,
               cantilever_scene=dict(CANTILEVER),
               cantilever_references={str(k): v for k, v in study.CANTILEVER_REFERENCES.items()},
               pendulum_scene=dict(PENDULUM["thin"]), cost_repeats=study.COST_REPEATS)
    charts(res, work)
    return res


# ---------------------------------------------------------------- charts

def _name(el: str) -> str:
    return element_spec(el).display_name


def _lines(ax, rows, elements, x: str, label: bool) -> None:
    """One line per element and option: full dashed, selective solid, one colour per element."""
    for i, el in enumerate(elements):
        for integ, style in (("full", "--"), ("selective", "-")):
            rs = sorted((r for r in rows if r["element"] == el and r["integration"] == integ),
                        key=lambda r: r["elements"])
            if not rs:
                continue
            err = [r["error"] if r["completed"] and np.isfinite(r["error"]) and r["error"] > 0 else np.nan
                   for r in rs]
            # one marker per element, earlier elements drawn wider: lines that coincide stay visible
            ax.plot([r[x] for r in rs], err, style, marker="osD^v"[i % 5], ms=5 - 0.5 * (i % 5), mfc="none",
                    lw=2.4 - 0.4 * (i % 5), color=f"C{i}", label=f"{_name(el)} {integ}" if label else None)
    ax.set_xscale("log")
    ax.set_yscale("log")


def _panels(results: dict, scene: str):
    """``[(title, rows), ...]``: the sub-cases of a scene, one axes each."""
    rows = results[scene]["rows"] if scene == "pendulum" else results[scene]
    if scene == "rollup":
        p = results["parameters"]
        return [(f"h = {h:g}, f = {f:g}", [r for r in rows if r["h"] == h and r["f"] == f])
                for h in p["rollup_h"] for f in p["rollup_f"]]
    if scene == "bend":
        return [(f"side {s:g}", [r for r in rows if r["side"] == s]) for s in results["parameters"]["bend_sides"]]
    if scene == "cantilever":
        return [(f"load {sci(load)} N", [r for r in rows if r["load"] == load])
                for load in dict.fromkeys(r["load"] for r in rows)]
    return [("thin pendulum, ECM", rows)]


def charts(results: dict, work: Path) -> list[Path]:
    """The eight charts of :data:`CHARTS` in ``work``: per scene, error against elements and wall time."""
    plt, out = pyplot(), []
    for scene in SCENES:
        panels = _panels(results, scene)
        ncol = len(results["parameters"]["rollup_f"]) if scene == "rollup" else len(panels)
        nrow = -(-len(panels) // ncol)
        for x, xlabel in (("elements", "elements"), ("wall_time_s", "wall time (s)")):
            fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol + 1, 3.4 * nrow + 0.6), squeeze=False)
            used = list(axes.flat[:len(panels)])
            for ax in axes.flat[len(panels):]:
                fig.delaxes(ax)
            for k, (ax, (title, rows)) in enumerate(zip(used, panels)):
                _lines(ax, rows, results["parameters"]["elements"], x, label=k == 0)
                ax.set_title(title, fontsize=9)
                ax.set_xlabel(xlabel)
                ax.set_ylabel(_ERROR_LABEL[scene], fontsize=8)
                if x == "elements":  # the meshes themselves as ticks, not powers of ten
                    meshes = sorted({r["elements"] for r in rows})
                    ax.set_xticks(meshes, [str(n) for n in meshes])
                    ax.tick_params(axis="x", which="minor", bottom=False, labelbottom=False)
            name = f"locking_{scene}_{'elements' if x == 'elements' else 'time'}.png"
            out.append(save_chart(fig, used, Path(work) / name, legend_size=6))
    return out


# ---------------------------------------------------------------- tables

def _err(r, spec: str = ".1e") -> str:
    if r["completed"]:
        return fmt(r["error"], spec)
    return f"limit {r['load_factor']:.3g}" if r.get("limit_point") is not None else "failed"


def _config(r) -> str:
    return f"{_name(r['element'])} {r['integration']}, {r['elements']} el."


def _pivot(rows, meshes, cell, keys, extra=None) -> list[list[str]]:
    """One table row per ``keys(r)`` group, one column per mesh (``cell(r)``), then ``extra(group)``."""
    groups = {}
    for r in rows:
        groups.setdefault(keys(r), {})[r["elements"]] = r
    return [list(k) + [cell(g[n]) if n in g else "" for n in meshes] + (extra(g) if extra else [])
            for k, g in groups.items()]


def _kappa_h2(h: float, f: float, L: float) -> float:
    return (2 * np.pi * f * h / L) ** 2


def _rollup(results: dict) -> dict:
    p, sc, rows = results["parameters"], results["rollup_scene"], results["rollup"]
    L, meshes, finest = sc["length"], p["static_meshes"], max(p["static_meshes"])
    tables = []
    for h in p["rollup_h"]:
        sub = [r for r in rows if r["h"] == h]
        body = _pivot(sub, meshes, _err, lambda r: (f"{r['f']:g}", f"{_kappa_h2(h, r['f'], L):.1e}",
                                                    _name(r["element"]), r["integration"]),
                      lambda g: [f"{g[finest]['wall_time_s']:.2f}" if finest in g else ""])
        tables.append(f"h = {h:g} (L/h = {L / h:g}):\n\n" + markdown_table(
            ["f", "(kappa h)^2", "element", "option"] + [f"{n} el." for n in meshes] + [f"time at {finest} (s)"],
            body, "rrll" + "r" * (len(meshes) + 1)))
    hmax, fmax, hmin = max(p["rollup_h"]), max(p["rollup_f"]), min(p["rollup_h"])
    radius = L / (2 * np.pi * fmax)
    thick = [r["error"] for r in rows if r["h"] == hmax and r["f"] == fmax and r["elements"] == finest
             and r["completed"]]
    stopped = [r for r in rows if r["h"] == hmax and r["f"] == fmax and not r["completed"]]
    failed, limits = len(stopped), sum(r.get("limit_point") is not None for r in stopped)
    slender = [r["error"] for r in rows if r["h"] == hmin and r["f"] == fmax and r["elements"] == finest
               and r["completed"] and r["integration"] == "selective"]
    note = (f"*The thick rows.* At h = {hmax:g} and f = {fmax:g} the ring radius L / (2 pi f) = {radius:.2g} is "
            f"only {radius / hmax:.2g} times the thickness. Euler-Bernoulli is a thin-beam theory, so it is not "
            f"the continuum's answer there. The h = {hmax:g} rows are shown; at f = {fmax:g} they measure the "
            f"distance to a thin-beam theory rather than an error. At {finest} elements every completed "
            f"configuration ends {number_range(thick, '.2f') if thick else 'nan'} L from it"
            + (f", and {failed} of its {len(p['elements']) * len(p['integrations']) * len(meshes)} runs on all "
               f"meshes {'fails' if failed == 1 else 'fail'}" if failed else "")
            + (f" ({'it stops' if limits == failed == 1 else f'{limits} of them stop'}, `limit` with the load "
               "factor reached, at a limit point of the discrete "
               "model: its tangent's smallest eigenvalue falls to zero below the full load, so no load stepping "
               "can carry it further, `StaticSolveError.limit_point`)" if limits else "")
            + f". The slender beam (h = {hmin:g}) ends {number_range(slender, '.1e') if slender else 'nan'} L "
            "from it with `selective`. The ECM's Saint Venant-Kirchhoff material is also nonlinear in bending "
            "at O((kappa h)^2), kappa = 2 pi f / L (column 2). Where that term is not small against the "
            "tolerance, Euler-Bernoulli is only an approximate reference: [the roll-up reference page]"
            "(rollup_reference.md) measures every element against that continuum's own plane-section answer "
            "(`rollup_continuum`), to which each converges.")
    scene = (f"Straight beam, L = {L:g}, square section h x h, EI = {sc['EI']:g} (E = 12 EI / h^4), nu = 0, "
             f"clamped at x = 0. An end moment f 2 pi EI / L about z acts on the cross-section, and f = 1 closes "
             f"a full circle. Newton goes from the straight beam, with cut-backs. The error is |tip - tip_EB| / "
             f"L, where tip_EB = (rho sin(L/rho), rho (1 - cos(L/rho)), 0) and rho = L / (2 pi f) is the "
             f"Euler-Bernoulli tip (`rollup_exact`). h = {', '.join(f'{h:g}' for h in p['rollup_h'])}; "
             f"f = {', '.join(f'{f:g}' for f in p['rollup_f'])}.")
    return {"rollup_scene": scene, "rollup_note": note, "rollup_tables": "\n\n".join(tables)}


def _bend(results: dict) -> dict:
    p, sc, rows = results["parameters"], results["bend_scene"], results["bend"]
    finest = max(p["static_meshes"])
    tables = []
    for side in p["bend_sides"]:
        sub = [r for r in rows if r["side"] == side]
        body = [[_name(r["element"]), r["integration"], r["elements"]]
                + ([fmt(v, ".3f") for v in r["tip"]] + [fmt(r["dist_own_finest"], ".2e"),
                                                         fmt(r["dist_reference"], ".2e")]
                   if r["completed"] else ["failed"] * 5) + [f"{r['wall_time_s']:.2f}"] for r in sub]
        tables.append(f"Side {side:g} (R / side = {sc['radius'] / side:g}):\n\n" + markdown_table(
            ["element", "option", "elements", "tip x", "tip y", "tip z", f"to own {finest}",
             f"to selective ANCF24 {finest}", "time (s)"], body, "llrrrrrrr"))
    ref = next((r["tip"] for r in rows if r["side"] == max(p["bend_sides"]) and r["element"] == "ancf24"
                and r["integration"] == "selective" and r["elements"] == finest), None)
    ours = [r["tip"] for r in rows if r["side"] == max(p["bend_sides"]) and r["elements"] == finest
            and r["integration"] == "selective" and r["completed"]]
    pub = [[src, *(f"{v:g}" for v in tip),
            fmt(float(np.linalg.norm(np.subtract(tip, ref))) if ref else np.nan, ".2f"),
            number_range([float(np.linalg.norm(np.subtract(tip, t))) for t in ours], ".2f") if ours else "nan"]
           for src, tip in results["bend_published"].items()]
    tips = list(results["bend_published"].values())
    apart = max(float(np.linalg.norm(np.subtract(a, b))) for a in tips for b in tips)
    published = (f"Published tips of the {max(p['bend_sides']):g} x {max(p['bend_sides']):g} case, with their "
                 f"distance to our selective ANCF24 at {finest} elements and to the selective finest of every "
                 f"element. The published values are {apart:.2f} apart from each other.\n\n"
                 + markdown_table(["source", "x", "y", "z", f"to selective ANCF24 {finest}",
                                   f"to every selective {finest}"], pub, "lrrrrr"))
    scene = (f"Bathe & Bolourchi's 45-degree bend: R = {sc['radius']:g}, a {sc['angle_deg']:g}-degree arc in "
             f"the x-y plane, square section of side s, E = {sci(sc['E'])}, nu = 0, clamped. A dead tip force "
             f"{sc['force']:g} s^4 acts out of the plane, so every side has the same thin-beam answer. Sides "
             f"{', '.join(f'{s:g}' for s in p['bend_sides'])}. The distances are absolute (length units). The "
             f"chart and the conclusion divide the distance to the selective ANCF24 finest by the arc length "
             f"R pi / 4 = {sc['radius'] * np.pi / 4:.1f}.")
    return {"bend_scene": scene, "bend_published": published, "bend_tables": "\n\n".join(tables)}


def _cantilever(results: dict) -> dict:
    p, c, rows = results["parameters"], results["cantilever_scene"], results["cantilever"]
    tables = []
    for load, (source, ref) in results["cantilever_references"].items():
        sub = [r for r in rows if r["load"] == float(load)]
        body = _pivot(sub, p["cantilever_meshes"],
                      lambda r: f"{r['tip']:.5e} ({_err(r)})" if r["completed"] else "failed",
                      lambda r: (_name(r["element"]), r["integration"]))
        fine = [r["error"] for r in sub if r["elements"] == max(p["cantilever_meshes"]) and r["completed"]]
        tables.append(f"Load {sci(float(load))} N, against {source} {ref:g} m. At "
                      f"{max(p['cantilever_meshes'])} elements every completed configuration is "
                      f"{number_range(fine, '.1e') if fine else 'nan'} from it:\n\n" + markdown_table(
            ["element", "option"] + [f"{n} el.: tip (rel. diff.)" for n in p["cantilever_meshes"]], body,
            "ll" + "r" * len(p["cantilever_meshes"])))
    scene = (f"Section 7.1's cantilever (`solve_cantilever`), with E = {sci(c['E'])} Pa, nu = {c['nu']:g}, "
             f"L = {c['length']:g} m and a {c['width']:g} m x {c['height']:g} m section, loaded at the tip "
             f"along -y, with the {p['model'].upper()}. Each cell gives the tip deflection in m and, in brackets, "
             f"its relative difference to the reference.")
    return {"cantilever_scene": scene, "cantilever_tables": "\n\n".join(tables)}


def _pendulum(results: dict) -> dict:
    pend, pr, tol = results["pendulum"], results["pendulum_scene"], results["parameters"]["dynamic_tol"]
    ref = pend["reference"]
    body = [[_name(r["element"]), r["integration"], r["elements"], _err(r, ".2e"), f"{r['wall_time_s']:.2f}",
             r["steps"], r["force_evaluations"]] for r in pend["rows"]]
    first = study.first_within(pend["rows"], tol)
    firsts = "; ".join(f"{_name(k.split('/')[0])} {k.split('/')[1]}: "
                       + (f"{n} elements" if n else f"none up to {max(results['parameters']['pendulum_meshes'])}")
                       for k, n in first.items())
    scene = (f"The thin pendulum of section 7.2: E = {sci(pr['E'])} Pa, nu = {pr['nu']:g}, rho = {pr['rho']:g}, "
             f"L = {pr['length']:g} m, a {pr['width']:g} x {pr['height']:g} m section, released horizontal, "
             f"{ref['t_end']:g} s. It runs with the {results['parameters']['model'].upper()} (the paper's preset "
             f"is the {pr['model'].upper()}) and generalized-alpha with the default step. The error is the "
             f"NRMSE of tip X against {_name(ref['element'])} with {ref['elements']} elements "
             f"({1e3 * ref['options']['h']:g} ms, `full`, {ref['wall_time_s']:.1f} s). The same reference "
             f"mesh with `selective` differs from it by {ref['selective_nrmse']:.1e}.")
    return {"pendulum_scene": scene,
            "pendulum_first": f"Smallest mesh with NRMSE <= {100 * tol:g} %: {firsts}.",
            "pendulum_table": markdown_table(["element", "option", "elements", "NRMSE tip X", "time (s)", "steps",
                                              "force evaluations"], body, "llrrrrr")}


def _cost(results: dict) -> dict:
    rows = results["cost"]
    body = [[_name(r["element"]), f"{1e3 * r['full_s']:.2f}", f"{1e3 * r['selective_s']:.2f}",
             f"{r['ratio']:.2f}", "x".join(map(str, r["full_form"] or [])),
             "x".join(map(str, r["selective_form"] or [])), f"{r['full_rules']} / {r['selective_rules']}"]
            for r in rows]
    same = [r["element"] for r in rows if r["full_form"] == r["selective_form"]]
    ratios = [r["ratio"] for r in rows]
    n = rows[0]["elements"] if rows else 0
    verdict = ("costs the same with either option, to timing noise" if max(ratios) <= COST_NOISE
               else f"costs up to {max(ratios):.2f} times as much with `selective`")
    sentence = (("The Gram form of every element has the same size with both options"
                 if len(same) == len(rows) else
                 f"The Gram form has the same size with both options for {', '.join(map(_name, same)) or 'none'}")
                + f". `selective` only adds rules, which are integrated once into that form. An evaluation of "
                f"the internal force and tangent {verdict}: the measured ratio selective / full is "
                f"{number_range(ratios, '.2f')}. The options are evaluated in turn, {results['cost_repeats']} "
                f"times each, on a straight beam of {n} elements; the times are the best ones, the ratio the "
                "median of neighbouring pairs.")
    return {"cost_sentence": sentence, "cost_table": markdown_table(
        ["element", "full (ms)", "selective (ms)", "median ratio", "form (full)", "form (selective)",
         "rules full / sel."],
        body, "lrrrllr")}


def _conclusion(results: dict) -> dict:
    p, L = results["parameters"], results["rollup_scene"]["length"]
    tol_s, tol_d, finest = p["static_tol"], p["dynamic_tol"], max(p["static_meshes"])
    scenes = [(f"roll-up h = {h:g}, f = {f:g} ((kappa h)^2 = {_kappa_h2(h, f, L):.0e})", tol_s,
               [r for r in results["rollup"] if r["h"] == h and r["f"] == f], ())
              for h in p["rollup_h"] for f in p["rollup_f"]]
    scenes += [(f"bend, side {s:g}", tol_s, [r for r in results["bend"] if r["side"] == s],
                {("ancf24", "selective", finest)}) for s in p["bend_sides"]]
    # the cantilever against its own limit: the published references are not the ECM's converged tip
    limit = {r["load"]: r for r in results["cantilever"] if r["element"] == "ancf24"
             and r["integration"] == "selective" and r["elements"] == max(p["cantilever_meshes"])}
    scenes += [(f"cantilever, {sci(load)} N (to the selective ANCF24 finest)", tol_s,
                [{**r, "error": r["dist_limit"]} for r in results["cantilever"] if r["load"] == load],
                {("ancf24", "selective", max(p["cantilever_meshes"]))}) for load in limit]
    scenes.append(("thin pendulum (NRMSE)", tol_d, results["pendulum"]["rows"], ()))
    body, count = [], {"full": 0, "selective": 0, "cheapest_selective": 0}
    same_cost = all(r["ratio"] <= COST_NOISE for r in results["cost"])
    for label, tol, rows, exclude in scenes:
        best = study.cheapest(rows, tol, exclude)
        full = study.cheapest([r for r in rows if r["integration"] == "full"], tol, exclude)
        count["full"] += full is not None
        count["selective"] += study.cheapest([r for r in rows if r["integration"] == "selective"], tol,
                                             exclude) is not None
        count["cheapest_selective"] += best is not None and best["integration"] == "selective"
        ok = [r for r in rows if r["completed"] and np.isfinite(r["error"])
              and (r["element"], r["integration"], r["elements"]) not in exclude]
        closest = min(ok, key=lambda r: r["error"]) if ok else None
        cell = (lambda r: f"{_config(r)} ({_err(r)}, {r['wall_time_s']:.2f} s)" if r else "none")
        body.append([label, f"{tol:g}", cell(best), cell(full), "" if best else cell(closest)])
    off = ", ".join(f"{fmt(r['error'], '.1e')} at {sci(k)} N" for k, r in limit.items())
    crossing = (f", so a {tol_s:g} test against those would only pick the meshes whose tip happens to cross them"
                if limit and all(r["error"] > tol_s for r in limit.values()) else "")
    sentence = (f"The cheapest configuration by wall time that reaches the tolerance: {tol_s:g} for the statics "
                f"(error / L, or the relative tip difference) and {100 * tol_d:g} % NRMSE for the pendulum. The "
                f"bend and the cantilever are measured against the selective ANCF24 finest, which is left out. "
                f"That cantilever tip differs from the published references by {off}{crossing}. `selective` "
                f"reaches the tolerance in {count['selective']} of the {len(scenes)} scenes, and `full` in "
                f"{count['full']}. The cheapest configuration is `selective` in {count['cheapest_selective']} "
                "of them. Where nothing reaches the tolerance, the last column gives the closest configuration."
                + (" `selective` costs no more per evaluation (section 5), so any difference in time comes from "
                   "the mesh and the Newton iterations it needs." if same_cost else ""))
    return {"conclusion_sentence": sentence, "conclusion_table": markdown_table(
        ["scene", "tolerance", "cheapest reaching it", "cheapest with full", "closest (if none reaches)"],
        body, "lrlll")}


def render(results: dict) -> str:
    """The page's Markdown from :func:`collect`'s results."""
    p = results["parameters"]
    solve = sum(r["wall_time_s"] for s in ("rollup", "bend", "cantilever") for r in results[s])
    solve += sum(r["wall_time_s"] for r in results["pendulum"]["rows"]) + results["pendulum"]["reference"][
        "wall_time_s"]
    return fill("locking", {
        "stamp": stamp(results["info"]), "model": p["model"].upper(), "solve_time": f"{solve:.0f}",
        "element_names": ", ".join(_name(el) for el in p["elements"]),
        **_rollup(results), **_bend(results), **_cantilever(results), **_pendulum(results), **_cost(results),
        **_conclusion(results)})


def make(docs: Path, work: Path, render_only: bool = False) -> Path:
    """Collect (unless ``render_only``), copy the charts and render ``docs/locking.md``."""
    return make_page(sys.modules[__name__], "locking", docs, work, render_only)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--docs", default="docs")
    p.add_argument("--work", default=".skfem-crbf-docs")
    p.add_argument("--render-only", action="store_true", help="render from <work>/locking.json")
    args = p.parse_args(argv)
    Path(args.docs).mkdir(parents=True, exist_ok=True)
    print(f"wrote {make(Path(args.docs), Path(args.work), args.render_only)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
