"""Assemble docs/performance.md from the template and the benchmarks' JSON files (no number typed by hand).

    bash benchmarks/page/run_all.sh RESULTS_DIR          # runs every benchmark (about 7 min)
    python -m benchmarks.page.performance_page RESULTS_DIR [--out docs/performance.md]

Every table is a section of a benchmark's JSON ``report`` (what it
printed, kept by ``benchmarks.kernels.emit``), every number in the prose
is computed from the JSON results.
"""
from __future__ import annotations

import datetime
import json
from pathlib import Path

from skfem_crbf.elements.registry import ELEMENTS, element_spec

from benchmarks.kernels import report_section
from skfem_crbf.studies.pages.common import fill_file, sci, page_main

HERE = Path(__file__).resolve().parent
BENCHMARKS = ("kernels", "static", "quadrature", "pendulum", "profile_ancf24", "profile_crbf12")


def rng(vals, fmt="{:.2f}"):
    """``lo-hi`` of the formatted values (one value if both print the same)."""
    lo, hi = min(vals), max(vals)
    a, b = fmt.format(lo), fmt.format(hi)
    return a if a == b else f"{a}-{b}"


def yes(ok: bool) -> str:
    return "yes" if ok else "**no**"


def met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def load_results(results: Path) -> dict:
    """The benchmarks' JSON files of ``results`` (run_all.sh), by benchmark name."""
    out = {}
    for name in BENCHMARKS:
        path = Path(results) / f"{name}.json"
        if not path.exists():
            raise FileNotFoundError(f"{path}: missing; run benchmarks/page/run_all.sh {results} first")
        out[name] = json.loads(path.read_text())
    return out


def durations(results: Path) -> dict:
    """Seconds of each benchmark from run_all.sh's log (the last start/end pair of each)."""
    out, start = {}, {}
    log = Path(results) / "log"
    if not log.exists():
        return out
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[1] in ("start", "end"):
            t = datetime.datetime.strptime(parts[2], "%H:%M:%S")
            if parts[1] == "start":
                start[parts[0]] = t
            elif parts[0] in start:
                out[parts[0]] = (t - start[parts[0]]).total_seconds() % 86400
    return out


def _table_fields(J: dict) -> dict:
    """The tables: sections of the benchmarks' JSON reports."""
    return {
        "pendulum_accuracy": report_section(J["pendulum"], "accuracy"),
        "pendulum_adams": report_section(J["pendulum"], "adams"),
        "pendulum_scaling": report_section(J["pendulum"], "scaling"),
        "pendulum_targets": report_section(J["pendulum"], "targets"),
        "kernels": report_section(J["kernels"], "kernels"),
        "static": report_section(J["static"], "static"),
        "quadrature_cost": report_section(J["quadrature"], "cost"),
        "quadrature_cells": report_section(J["quadrature"], "cells"),
        "profile_ancf24": report_section(J["profile_ancf24"], "profile"),
        "profile_crbf12": report_section(J["profile_crbf12"], "profile"),
    }


def _header_fields(J: dict, dur: dict) -> dict:
    """Machine, commits, load averages and durations of the run."""
    F = {}
    M = J["kernels"]["machine"]
    F["machine"] = (f"{M['cpu']}, {M['cores']} cores; Python {M['python']}, numpy {M['numpy']}, numba {M['numba']}, "
                    f"scipy {M['scipy']}, scikit-fem {M['scikit-fem']}")
    gits = {k: J[k]["git"] for k in J}
    commits = sorted({g["commit"][:7] for g in gits.values() if g.get("commit")})
    dirty = any(g.get("dirty") for g in gits.values())
    F["commits"] = ("commit " if len(commits) == 1 else "commits ") + ", ".join(f"`{c}`" for c in commits) + (
        " (with uncommitted changes in the tree)" if dirty else "")
    loads = [x for k in J for x in (J[k]["machine"]["load_average_at_start"], J[k]["machine"]["load_average_at_end"])
             if x]
    F["loads"] = f"{min(x[0] for x in loads):.2f}-{max(x[0] for x in loads):.2f}"
    for name in ("kernels", "static", "quadrature", "pendulum"):
        d = dur.get(name)
        F["dur_" + name] = ("took " + (f"{d:.0f} s" if d < 120 else f"{d / 60:.1f} min") + " in this run") \
            if d is not None else "see benchmarks/README.md for its duration"
    return F


def _target_fields(J: dict) -> dict:
    """The issue's targets and the pendulum/static numbers of the targets table."""
    F = {}
    P = J["pendulum"]
    cells = {(r["preset"], r["element"], r["elements"]): r for r in P["time_to_accuracy"]}
    t55 = cells[("thin", "ancf24", 55)]
    F["t_thin55"] = f"{t55['wall_time_s']:.2f} s (median) at h = {t55['h_ms']:g} ms, NRMSE {100 * t55['nrmse_tip_x']:.3f} %"
    target, wall = P["nrmse_target"], P["wall_targets_s"]
    ok55 = t55["wall_time_s"] < wall["ancf24"] and t55["nrmse_tip_x"] < target
    F["t_thin55_met"], F["t_thin55_met2"] = yes(ok55), met(ok55)
    F["thin55_screen"] = "; ".join(
        f"h = {c['h_ms']:g} ms: {c['wall_time_s']:.2f} s, NRMSE {100 * c['nrmse_tip_x']:.3f} %, "
        f"{c['stats']['newton_iterations'] / c['stats']['steps']:.1f} Newton iterations per step, "
        f"{c['stats']['rejected_steps']} rejected steps" for c in t55["candidates"])
    F["thin55_runs"] = ", ".join(f"{x:.2f}" for x in t55["wall_time_runs_s"])
    thin55 = [r for r in P["time_to_accuracy"] if r["preset"] == "thin" and r["elements"] == 55]
    worst = max(thin55, key=lambda r: r["wall_time_s"])
    F["t_all55"] = (f"slowest {worst['element'].upper()} {worst['wall_time_s']:.2f} s; "
                    + ", ".join(f"{r['element'].upper()} {r['wall_time_s']:.2f} s" for r in thin55 if r is not worst))
    ok_all = all(r["wall_time_s"] < wall["all"] for r in thin55)
    F["t_all55_met"], F["t_all55_met2"] = yes(ok_all), met(ok_all)
    reach = lambda r, h: any(c["h_ms"] == h and c["nrmse_tip_x"] < target for c in r["candidates"])
    F["reach10"] = ", ".join(f"{r['preset']} {r['element'].upper()} {r['elements']}" for r in P["time_to_accuracy"]
                             if reach(r, max(P["steps_ms"]))) or "none"
    F["no_reach"] = ", ".join(f"{r['preset']} {r['element'].upper()} {r['elements']}" for r in P["time_to_accuracy"]
                              if not any(c["nrmse_tip_x"] < target for c in r["candidates"])) or "none"
    sl = P["slopes"]
    ws = max(sl, key=lambda s: s["slope_per_step"])
    F["t_slope"] = f"largest {ws['element'].upper()} {ws['slope_per_step']:.3f} (all: " + ", ".join(
        f"{s['element'].upper()} {s['slope_per_step']:.3f}" for s in sl) + ")"
    F["slope_range"] = rng([s["slope_per_step"] for s in sl], "{:.3f}")
    F["t_slope_met"] = yes(all(s["slope_per_step"] <= P["slope_target"] for s in sl))
    F["slope_it_range"] = rng([s["slope_per_iteration"] for s in sl], "{:.3f}")
    F["slope_diff"] = rng([s["slope_per_step"] - s["slope_per_iteration"] for s in sl], "{:.2f}")
    sc = {(r["element"], r["elements"]): r for r in P["scaling"]}
    ns = sorted({r["elements"] for r in P["scaling"]})
    F["its_growth"] = "; ".join(f"{e.upper()} {sc[(e, ns[0])]['iterations_per_step']:.2f} -> {sc[(e, ns[-1])]['iterations_per_step']:.2f}"
                                for e in ("ancf24", "crbf18", "linbeam18", "crbf12"))
    F["fact_growth"] = "; ".join(f"{e.upper()} {sc[(e, ns[0])]['stats']['factorizations']} -> {sc[(e, ns[-1])]['stats']['factorizations']}"
                                 for e in ("ancf24", "crbf18", "linbeam18", "crbf12"))
    S = J["static"]
    srow = {(r["element"], r["model"], r["elements"]): r for r in S["results"]}
    c = srow[("ancf24", "ecm", 40)]
    F["t_cantilever"] = f"{1e3 * c['wall_time_s']:.1f} ms median, {1e3 * c['wall_time_min_s']:.1f} ms best of {c['repeats']}"
    F["t_cantilever_met"] = yes(c["wall_time_s"] < S["target_s"])
    F["setup_share"] = f"{100 * c['setup_time_s'] / c['wall_time_s']:.0f}"
    its = {}
    for r in S["results"]:
        its.setdefault(r["model"], set()).add(r["newton_iterations"])
    F["static_its"] = "; ".join(f"{m.upper()} " + "/".join(str(i) for i in sorted(v)) for m, v in sorted(its.items()))
    return F


def _setting_fields(J: dict) -> dict:
    """The pendulum benchmark's settings and the issue's targets, as the prose quotes them."""
    from skfem_crbf.elements.registry import element_spec
    from skfem_crbf.studies.paper_data import paper_tables
    P, S = J["pendulum"], J["static"]
    ref = P["reference_case"]
    steps = [f"{h:g}" for h in P["steps_ms"]]
    thin = paper_tables()["cpu_time_s"]["table7_thin"]
    return {
        "t_end": f"{P['t_end']:g}", "dt_out_ms": f"{1e3 * P['dt_out']:g}", "rho_inf": f"{P['rho_inf']:g}",
        "steps_list": ", ".join(steps[:-1]) + " and " + steps[-1] if len(steps) > 1 else steps[0],
        "step_max_ms": steps[0] if steps else "-",
        "reference_case": (f"{element_spec(ref['element']).display_name}, {ref['elements']}\nelements, "
                           f"generalized-alpha, h = {1e3 * ref['options']['h']:g} ms"),
        "reference_step_ms": f"{1e3 * ref['options']['h']:g}",
        "nrmse_pct": f"{100 * P['nrmse_target']:g}", "repeats": P["repeats"],
        "fallback_ms": f"{P['fallback_step_ms']:g}",
        "wall_ancf24": f"{P['wall_targets_s']['ancf24']:g}", "wall_all": f"{P['wall_targets_s']['all']:g}",
        "slope_target": f"{P['slope_target']:g}", "cantilever_target": f"{S['target_s']:g}",
        "paper_thin55": f"{thin['55'][element_spec('ancf24').paper_label]:.0f}",
        "adams_rtol": sci(P["adams_options"]["rtol"]), "adams_mesh": P["adams_mesh"],
        "scaling_t_end": f"{P['scaling_t_end']:g}", "scaling_step_ms": f"{P['scaling_step_ms']:g}",
        "scaling_steps": f"{P['scaling_t_end'] / (1e-3 * P['scaling_step_ms']):.0f}",
        "slope_from": P["slopes"][0]["from"], "slope_to": P["slopes"][0]["to"],
        "slope_span": f"{P['slopes'][0]['from']} -> {P['slopes'][0]['to']}",
        "kernel_rounds": {1: "one", 2: "two", 3: "three"}.get(J["kernels"]["rounds"], J["kernels"]["rounds"]),
        "static_load_mn": f"{S['load_N'] / 1e6:g}",
    }


def _kernel_fields(J: dict) -> dict:
    """Ranges quoted from the kernel benchmark."""
    F = {}
    K = J["kernels"]["results"]
    anc = [r for r in K if element_spec(r["element"]).parent == "ancf24"]
    lin = [r for r in K if element_spec(r["element"]).parent == "linbeam18"]
    F["k_f_ancf"] = rng([r["kernel_force_us_per_element"] for r in anc], "{:.1f}")
    F["k_f_lin"] = rng([r["kernel_force_us_per_element"] for r in lin], "{:.1f}")
    F["k_fk_ancf"] = rng([r["kernel_tangent_us_per_element"] for r in anc], "{:.1f}")
    F["k_fk_lin"] = rng([r["kernel_tangent_us_per_element"] for r in lin], "{:.1f}")
    F["k_ratio"] = rng([r["kernel_tangent_s"] / r["kernel_force_s"] for r in K if r["elements"] == 55], "{:.1f}")
    F["k_pf_ancf"] = rng([r["points_force_us_per_element"] for r in anc], "{:.1f}")
    F["k_pf_lin"] = rng([r["points_force_us_per_element"] for r in lin], "{:.1f}")
    F["k_pfk_ancf"] = rng([r["points_tangent_us_per_element"] for r in anc], "{:.1f}")
    F["k_pfk_lin"] = rng([r["points_tangent_us_per_element"] for r in lin], "{:.1f}")
    k55 = [r for r in K if r["elements"] == 55]
    F["k_speed_f"] = rng([r["points_force_s"] / r["kernel_force_s"] for r in k55], "{:.1f}")
    F["k_speed_fk"] = rng([r["points_tangent_s"] / r["kernel_tangent_s"] for r in k55], "{:.1f}")
    G = J["kernels"]["growth"]
    F["k_slope_range"] = rng([g[c] for g in G for c in ("kernel_force", "kernel_tangent", "points_force",
                                                        "points_tangent")], "{:.3f}")
    ident = [r for r in K if r["element"] in ("ancf24", "linbeam18") and r["elements"] >= 55]
    F["k_ident_extra"] = rng([100 * (r["mapped_tangent_s"] / r["kernel_tangent_s"] - 1) for r in ident], "{:.0f}")
    crbf = [r for r in K if r["element"].startswith("crbf")]
    F["k_map_extra"] = rng([r["mapped_tangent_us_per_element"] - r["kernel_tangent_us_per_element"]
                            for r in crbf if r["elements"] == 55], "{:.0f}")
    F["k_map_ratio5"] = rng([r["mapped_tangent_s"] / r["kernel_tangent_s"] for r in crbf if r["elements"] == 5], "{:.1f}")
    F["k_map_share"] = rng([100 * (1 - r["kernel_tangent_s"] / r["mapped_tangent_s"]) for r in crbf if r["elements"] == 55],
                           "{:.0f}")
    return F


def _quadrature_fields(J: dict) -> dict:
    """Ranges quoted from the quadrature benchmark."""
    F = {}
    Q = J["quadrature"]["results"]
    qr = {(r["element"], r["model"], r["rule"]): r for r in Q}
    F["q_322_kernel"] = f"{qr[('ancf24', 'ecm', '3x2x2+3')]['kernel_speedup']:.1f}"
    F["q_gram_ancf"] = rng([r["gram_tangent_us_per_element"] for r in Q if element_spec(r["element"]).parent == "ancf24"],
                           "{:.1f}")
    F["q_gram_lin"] = rng([r["gram_tangent_us_per_element"] for r in Q if element_spec(r["element"]).parent == "linbeam18"],
                          "{:.1f}")
    F["q_solve_range"] = rng([r["cantilever_speedup"] for r in Q if r["rule"] != r["default_rule"]])
    F["q_setup_range"] = rng([r["gram_setup_us_per_element"] for r in Q], "{:.0f}")
    ANC = tuple(e for e, spec in ELEMENTS.items() if spec.parent == "ancf24")
    LIN = tuple(e for e, spec in ELEMENTS.items() if spec.parent == "linbeam18")
    def chg(elements, rules, tables=("table4", "table5"), n=None, key="change_vs_default"):
        return max(abs(c[key]) for r in Q if r["element"] in elements and r["rule"] in rules
                   for c in r["cells"] if c["table"] in tables and (n is None or c["elements"] == n))
    F["q_2x2_gcm"] = f"{max(chg(ANC, ('5x2x2',)), chg(LIN, ('3x2x2',))):.1e}"
    F["q_2x2_ecm"] = f"{max(chg(ANC, ('5x2x2+5',)), chg(LIN, ('3x2x2+3',))):.1e}"
    exact_p = [abs(c["diff_vs_paper"]) for r in Q if r["element"] in ("ancf24", "linbeam18") and r["rule"] == r["default_rule"]
               for c in r["cells"] if c["table"] in ("table4", "table5") and c["diff_vs_paper"] is not None]
    sec2_p = [abs(c["diff_vs_paper"]) for r in Q if (r["element"], r["rule"]) in
              [(e, x) for e in ("ancf24",) for x in ("5x2x2", "5x2x2+5")] + [("linbeam18", x) for x in ("3x2x2", "3x2x2+3")]
              for c in r["cells"] if c["table"] in ("table4", "table5") and c["diff_vs_paper"] is not None]
    F["q_paper_exact"] = f"{max(exact_p):.0e}"
    F["q_paper_2x2"] = f"{min(sec2_p):.1e}-{max(sec2_p):.1e}"
    F["q_4ax_anc"] = f"{chg(('ancf24', 'crbf18'), ('4x3x3', '4x3x3+4'), ('table4',)):.0e}"
    F["q_4ax_c14"] = f"{chg(('crbf14',), ('4x3x3', '4x3x3+4'), ('table4',)):.0e}"
    F["q_3ax_anc"] = f"{chg(('ancf24', 'crbf18'), ('3x3x3', '3x3x3+3'), ('table4',)):.0e}"
    F["q_3ax_c14"] = f"{chg(('crbf14',), ('3x3x3', '3x3x3+3'), ('table4',)):.1e}"
    F["q_lin2"] = "; ".join(f"{m.upper()} {chg(LIN, (rule,), ('table5',), 20):.1e} at 20 elements, "
                            f"{chg(LIN, (rule,), ('table5',), 40):.1e} at 40"
                            for m, rule in (("gcm", "2x3x3"), ("ecm", "2x3x3+2")))
    F["q_small_max"] = f"{max(abs(c['change_vs_default']) for r in Q for c in r['cells'] if c['table'] in ('table2', 'table3')):.1e}"
    return F


def _pendulum_fields(J: dict) -> dict:
    """The pendulum section's reading."""
    F = {}
    P = J["pendulum"]
    cells = {(r["preset"], r["element"], r["elements"]): r for r in P["time_to_accuracy"]}
    cand = lambda key, h: next(c for c in cells[key]["candidates"] if c["h_ms"] == h)
    F["ref_dt_thin"] = f"{100 * cand(('thin', 'ancf24', 55), 1.0)['nrmse_tip_x']:.3f}"
    F["ref_dt_thick"] = f"{100 * cand(('thick', 'ancf24', 55), 1.0)['nrmse_tip_x']:.3f}"
    F["ref_dx_thin"] = f"{100 * cand(('thin', 'ancf24', 25), 2.0)['nrmse_tip_x']:.3f}"
    F["ref_dx_thick"] = f"{100 * cand(('thick', 'ancf24', 25), 2.0)['nrmse_tip_x']:.3f}"
    F["lin55_best"] = " / ".join(f"{100 * cells[('thin', e, 55)]['best_nrmse_tip_x']:.2f} %" for e in ("linbeam18", "crbf12"))
    A = P["adams"]
    ad = {(r["preset"], r["element"]): r for r in A}
    ratio = lambda pr: [ad[(pr, e)]["wall_time_s"] / cells[(pr, e, 5)]["wall_time_s"] for e in {e for _, e in ad}]
    F["adams_thin"] = rng(ratio("thin"), "{:.1f}")
    F["adams_thick"] = rng(ratio("thick"), "{:.1f}")
    F["adams_steps_thin"] = rng([r["stats"]["steps"] for r in A if r["preset"] == "thin"], "{:d}")
    return F


def _profile_fields(J: dict) -> dict:
    """Shares of the profiled runs (own time over the run's total own time)."""
    F = {}
    fa = J["profile_ancf24"]["profile"]["functions"]
    def pct(name, keys):
        prof = J[name]["profile"]
        own = sum(x["own_s"] for x in prof["functions"] if any(k in x["function"] for k in keys))
        return f"{100 * own / prof['total_own_s']:.0f}"
    F["pa_forces"] = pct("profile_ancf24", ["(_forces)"])
    F["pa_tangent"] = pct("profile_ancf24", ["(_forces_and_tangent)"])
    F["pa_lu"] = pct("profile_ancf24", ["linalg.py"])
    F["pa_energy"] = pct("profile_ancf24", ["(_energy)"])
    F["pa_energy"] = f"{F['pa_energy']} %" if F["pa_energy"] != "0" else "too small to be among the listed functions"
    st = J["profile_ancf24"]["profile"]["stats"]
    F["pa_its"] = f"{st['newton_iterations'] / st['steps']:.1f}"
    F["pa_tans"] = f"{st['tangent_evaluations'] / st['steps']:.2f}"
    fo = next(f for f in fa if "(_forces)" in f["function"])
    F["pa_force_ms"] = f"{1e3 * fo['own_s'] / fo['calls']:.2f}"
    n = int(J["profile_ancf24"]["profile"]["case"].split(":")[1])
    F["pa_force_us_el"] = f"{1e6 * fo['own_s'] / fo['calls'] / n:.1f}"
    F["pc_forces"] = pct("profile_crbf12", ["(_forces)"])
    F["pc_rot"] = pct("profile_crbf12", ["euler_xyz_derivatives"])
    F["pc_map"] = pct("profile_crbf12", ["c_einsum", "maps.py", "layout.py", "reduced.py", "numpy.zeros"])
    return F


def _energy_fields(results: Path) -> dict:
    """The energy snippet (shown as code) and what it printed (shown as its output)."""
    snippet = (HERE / "energy_cmd.py").read_text().rstrip()
    printed = (Path(results) / "energy.txt").read_text().strip()
    return {"energy_out": "\n    ".join(printed.splitlines()),
            "energy_snippet": "\n".join("    " + line for line in snippet.splitlines())}


def page(results: Path) -> str:
    """docs/performance.md from the files of ``results``."""
    J = load_results(results)
    fields = {**_table_fields(J), **_header_fields(J, durations(results)), **_target_fields(J), **_setting_fields(J),
              **_kernel_fields(J), **_quadrature_fields(J), **_pendulum_fields(J), **_profile_fields(J),
              **_energy_fields(results)}
    return fill_file(HERE / "performance_template.md", fields)


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "folder with the benchmarks' JSON files (run_all.sh)",
                     "docs/performance.md", page)


if __name__ == "__main__":
    raise SystemExit(main())
