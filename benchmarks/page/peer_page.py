"""Assemble docs/peer.md (and its charts in docs/img) from the JSON file of one benchmarks.exudyn_peer run.

    python -m benchmarks.exudyn_peer --json peer.json
    python -m benchmarks.page.peer_page peer.json [--out docs/peer.md]

The tables are sections of the run's JSON ``report`` (what it printed,
kept by ``benchmarks.kernels.emit``); every number of the prose and of the
summary is computed from the JSON results.
"""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np

from benchmarks.kernels import report_section
from benchmarks.peer_analysis import KINDS, TARGETS, scale_times, winner_text
from skfem_crbf.studies.pages.common import fill_file, page_main, sci

HERE = Path(__file__).resolve().parent
TITLES = {"thin": "thin pendulum", "thick": "thick pendulum", "cantilever": "large cantilever"}
KEYS = {"thin": "THIN", "thick": "THICK", "cantilever": "CANT"}
UNITS = {"thin": ("s", 1.0), "thick": ("s", 1.0), "cantilever": ("ms", 1e3)}


def fence(text: str) -> str:
    return "```text\n" + text + "\n```"


def table_fields(d: dict) -> dict:
    """The tables and head lines of every scene (sections of the report), its winner sentences, the checks."""
    out = {}
    for scene, key in KEYS.items():
        out[key + "_HEAD"] = fence(report_section(d, f"{scene}_head"))
        out[key + "_RUNS"] = report_section(d, f"{scene}_runs")
        out[key + "_RATIO"] = report_section(d, f"{scene}_ratio")
        out[key + "_CONFIGS_1"] = report_section(d, f"{scene}_configs_1")
        out[key + "_CONFIGS_01"] = report_section(d, f"{scene}_configs_0.1")
        unit, scale = UNITS[scene]
        out[key + "_WINNER"] = "\n\n".join(winner_text(TITLES[scene], rec, unit)
                                            for rec in scale_times(d["scenes"][scene]["configurations"], scale))
        if scene != "cantilever":
            out[key + "_TOL"] = _optional(d, f"{scene}_tol")
    out["CHECK"] = _optional(d, "check")
    return out


def _optional(d: dict, section: str) -> str:
    """The tolerance and modelling checks are skipped by ``--quick`` runs (a smoke test of the page)."""
    if section not in d.get("report", {}) and "--quick" in d["command"]:
        return "(not part of a `--quick` run)"
    return report_section(d, section)


def _scene(p: dict, t_end: float) -> str:
    return (f"E = {p['E'] / 1e6:g} MPa, nu = {p['nu']:g}, {p['length']:g} m, {p['width']:g} x {p['height']:g} m, "
            f"{t_end:g} s")


def _pct(x: float) -> str:
    return f"{100 * x:g} %"


def run_fields(d: dict) -> dict:
    """Machine, code, settings, references and the run counts."""
    from skfem_crbf.elements.registry import ELEMENTS, element_spec
    m, sc = d["machine"], d["scenes"]
    pend_runs = [r for k in ("thin", "thick") if k in sc for r in sc[k]["runs"]]
    res = sorted({f"{r['element']} n={r['elements']}, h {1e3 * r['h']:g} ms" for r in pend_runs
                  if r["code"] == "exudyn" and r.get("resampled")})
    ref = d["reference_case"]
    exu_ref = sc["thin"]["exudyn_reference"]["job"]
    cant = sc["cantilever"]
    tol_ours, tol_exu = d["tolerances"][0]
    ours = [r for s in sc.values() for r in s["runs"] if r["code"] == "ours"]
    elements = [e for e in ELEMENTS if any(r["element"] == e for r in ours)]
    options = sorted({r["integration"] for r in ours})
    models = sorted({r["model"] for r in ours})
    configs = {(r["element"], r["model"], r["integration"]) for r in ours}
    counts = "; ".join(
        f"{TITLES[k]}: {sum(r['code'] == 'ours' for r in s['runs'])} runs of ours and "
        f"{sum(r['code'] == 'exudyn' for r in s['runs'])} of Exudyn per sweep" for k, s in sc.items())
    adv = [a for s in sc.values() for a in s.get("advisor", [])]
    first = {}
    for a in adv:  # the first call of each scene and model probes; the second threshold reuses its probes
        first.setdefault((a["scene"], a["model"]), a)
    return {
        "MACHINE": (f"{m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, "
                    f"scipy {m['scipy']}, scikit-fem {m['scikit-fem']}"),
        "EXUDYN": d["exudyn_version"],
        "COMMIT": d["git"]["commit"][:7],
        "COMMAND_LINE": d["command"],
        "DIRTY": " (with uncommitted changes)" if d["git"].get("dirty") else "",
        "LOAD": f"{m['load_average_at_start'][0]:.2f} / {m['load_average_at_end'][0]:.2f}",
        "DURATION": f"{d['wall_time_s'] / 60:.0f} min on this machine",
        "STEPS": ", ".join(f"{1e3 * h:g}" for h in sorted({r["h"] for r in pend_runs})) + " ms",
        "RESAMPLED": ("runs resampled: " + "; ".join(res)) if res else "no run needed it",
        "PENDULUM_REPEATS": d["pendulum_repeats"], "CANTILEVER_REPEATS": d["cantilever_repeats"],
        "RHO_INF": f"{d['spectral_radius']:g}", "TOL_OURS": sci(tol_ours), "TOL_EXUDYN": sci(tol_exu),
        "DT_OUT_MS": f"{1e3 * d['dt_out_s']:g}",
        "REFERENCE_CASE": (f"{element_spec(ref['element']).display_name}, {ref['elements']} elements, "
                           f"h = {1e3 * ref['options']['h']:g} ms"),
        "EXU_REF": f"{exu_ref[2]} elements, h = {1e3 * exu_ref[3]:g} ms",
        "CANT_REF_OURS": cant["reference_elements"]["ours"], "CANT_REF_EXUDYN": cant["reference_elements"]["exudyn"],
        "THIN_SCENE": _scene(d["presets"]["thin"], d["t_end_s"]),
        "THICK_SCENE": _scene(d["presets"]["thick"], d["t_end_s"]),
        "LOAD_N": sci(cant["load_N"]), "LOAD_MN": f"{cant['load_N'] / 1e6:g}",
        "THRESHOLDS": ", ".join(_pct(t) for t in d["thresholds"]),
        "THRESHOLD_MIN": _pct(min(d["thresholds"])), "THRESHOLD_MAX": _pct(max(d["thresholds"])),
        "FLOOR_GAIN": f"{d['floor_gain']:g}",
        "TARGET_3D": f"{d['targets']['ge3d']:g}", "TARGET_2D": f"{d['targets']['ge2d']:g}",
        "SHEAR_FACTOR": str(Fraction(d["shear_factor"]).limit_denominator(100)),
        "CANT_SLENDERNESS": f"{d['cantilever']['length'] / d['cantilever']['width']:g}",
        "THICK_E_MPA": f"{d['presets']['thick']['E'] / 1e6:g}",
        "OUR_CONFIGS": (", ".join(f"`{e}`" for e in elements) + ", each with the integration options "
                        + " and ".join(f"`{o}`" for o in options) + " and the elastic models "
                        + " and ".join(m.upper() for m in models) + f": {len(configs)} configurations"),
        "RUN_COUNTS": counts + ".",
        "ADVISOR_COST": ("Its calls took " + "; ".join(
            f"{a['scene']}: {a['wall_s']:.0f} s" for a in first.values()) + " (the first threshold; the second "
            "reuses the probe runs)." if first else "This run asked no advisor."),
        **_check_fields(d),
    }


def _check_fields(d: dict) -> dict:
    cross = d["scenes"]["thick"]["reference_differences"]["exudyn vs ours-ecm"]
    check = d.get("modelling_check")
    if not check:
        return {"THICK_STRAIN": "(the modelling check is not part of this run)", "THICK_CROSS": f"{100 * cross:.3g} %",
                "CHECK_TEXT": "not part of this run."}
    base, stiff = check[0], check[-1]
    return {"THICK_STRAIN": f"{100 * base['max_centre_strain']:.3g} %", "THICK_CROSS": f"{100 * cross:.3g} %",
            "CHECK_TEXT": (f"at {stiff['E_factor']:g}x the largest centre strain is "
                           f"{100 * stiff['max_centre_strain']:.2g} % and ours and `ge2d` are "
                           f"{100 * stiff['ours_vs_ge2d']:.2g} % apart (against {100 * base['ours_vs_ge2d']:.3g} % "
                           "at 1x), so the difference is the material law, not the discretisation or the "
                           "integrator.")}


# ------------------------------------------------------------------ summary
def _records(d: dict):
    """(scene, threshold record) of every scene and threshold, in the page's order."""
    return [(s, rec) for s in KEYS if s in d["scenes"] for rec in d["scenes"][s]["configurations"]]


def _cell(d, kind, ratio) -> str:
    if ratio is None:
        return "n/r"
    return f"{ratio:.2f}x " + ("met" if ratio <= d["targets"][kind] else "**not met**")


def summary_table(d: dict) -> str:
    """Scene x threshold: our winner, its ratio to every Exudyn element with the target verdict, the advisor."""
    from skfem_crbf.output.tables import markdown_table
    rows = []
    for scene, rec in _records(d):
        unit, scale = UNITS[scene]
        b = rec["best"]
        adv = []
        for a in rec["advisor"]:
            if a["failed"]:
                adv.append(f"{a['model'].upper()}: no pick")
            else:
                r = a["run"]
                adv.append(f"{a['model'].upper()}: `{r['label']}`, {100 * r['error']:.2g} % "
                           f"({'met' if a['met'] else '**missed**'}), {r['time_s'] / b['time_s']:.2f}x the winner"
                           if b else f"{a['model'].upper()}: `{r['label']}`")
        rows.append([TITLES[scene], _pct(rec["threshold"]),
                     f"`{b['label']}`, {scale * b['time_s']:.3g} {unit}" if b else "none below it",
                     *[_cell(d, k, rec["best_ratios"][k]) if b else "-" for k in KINDS], "; ".join(adv) or "-"])
    return markdown_table(["scene", "threshold", "winner of ours", *KINDS, "advisor's pick (own error)"], rows)


def summary_text(d: dict) -> str:
    """How many comparisons meet the targets, and which do not."""
    parts = []
    for group, kinds in (("3D", ("ge3d", "cable3d")), ("planar", ("ge2d", "cable2d"))):
        met, missed, nr = [], [], []
        for scene, rec in _records(d):
            for k in kinds:
                v = rec["best_ratios"][k] if rec["best"] else None
                tag = f"{TITLES[scene]} {_pct(rec['threshold'])} `{k}`"
                (nr if v is None else met if v <= d["targets"][k] else missed).append((tag, v))
        target = d["targets"][kinds[0]]
        parts.append(f"Against the {group} elements (target at most {target:g}x) our winner meets the target in "
                     f"{len(met)} of {len(met) + len(missed)} comparisons with a ratio"
                     + ("; not met: " + ", ".join(f"{t} {v:.2f}x" for t, v in missed) if missed else "")
                     + (f"; {len(nr)} without one (`n/r`: no run of that Exudyn element below the threshold)"
                        if nr else "") + ".")
    recs = [rec for _, rec in _records(d) if rec["best"]]
    sel = sum(rec["best"]["job"][5] == "selective" for rec in recs)
    parts.append(f"The winner uses `selective` integration in {sel} of the {len(recs)} scene-thresholds.")
    nexts = []
    for rec in recs:
        mine = rec["best"]["label"].rsplit(" n=", 1)[0]
        times = [c["run"]["time_s"] for c in rec["configurations"] if c["run"] and c["configuration"] != mine]
        if times:
            nexts.append(min(times) / rec["best"]["time_s"])
    if nexts:
        parts.append(f"The next configuration of ours takes {min(nexts):.2f}-{max(nexts):.2f}x the winner's time "
                     "(the winner sentences below name it): where that is close to 1 the winner is one of several "
                     "near-equal configurations, and another run may name another one, with ratios to Exudyn that "
                     f"differ by at most {100 * (max(nexts) - 1):.0f} %.")
    picks = [a for _, rec in _records(d) for a in rec["advisor"] if not a["failed"]]
    if picks:
        ok = sum(a["met"] for a in picks)
        rel = [a["run"]["time_s"] / rec["best"]["time_s"] for _, rec in _records(d) for a in rec["advisor"]
               if not a["failed"] and rec["best"]]
        missed = [f"{TITLES[s]} {_pct(rec['threshold'])} ({a['model'].upper()}: `{a['run']['label']}`, "
                  f"{100 * a['run']['error']:.3g} %)" for s, rec in _records(d) for a in rec["advisor"]
                  if not a["failed"] and not a["met"]]
        parts.append(f"The advisor's picks met their tolerance in {ok} of {len(picks)} cases"
                     + (" (missed: " + "; ".join(missed) + ")" if missed else "")
                     + f"; they took {min(rel):.2f}-{max(rel):.2f}x the winner's time (median {np.median(rel):.2f}x).")
    failed = [f"{TITLES[s]} {_pct(rec['threshold'])} {a['model'].upper()}" for s, rec in _records(d)
              for a in rec["advisor"] if a["failed"]]
    if failed:
        parts.append("The advisor gave no pick for " + ", ".join(failed) + ".")
    return "\n\n".join(parts)


def meaning(d: dict) -> str:
    """Selective against full, what never converges, the tolerance check and the cross-code rows."""
    from skfem_crbf.output.tables import markdown_table
    rows, missing = [], []
    for scene, rec in _records(d):
        unit, scale = UNITS[scene]
        best = {}
        for c in rec["configurations"]:
            if c["run"] is not None:
                o = c["configuration"].rsplit(" ", 1)[1]
                if o not in best or c["run"]["time_s"] < best[o]["time_s"]:
                    best[o] = c["run"]
        cells = [f"`{best[o]['label']}`, {scale * best[o]['time_s']:.3g} {unit}" if o in best else "none"
                 for o in ("full", "selective")]
        ratio = (f"{best['selective']['time_s'] / best['full']['time_s']:.2f}x" if len(best) == 2 else "-")
        rows.append([TITLES[scene], _pct(rec["threshold"]), *cells, ratio])
        never = [c["configuration"] for c in rec["configurations"] if c["run"] is None]
        if never:
            missing.append(f"{TITLES[scene]} {_pct(rec['threshold'])}: {len(never)} of {len(rec['configurations'])}")
    text = ["* **`selective` against `full`**, the fastest run of each option below the threshold:", "",
            markdown_table(["scene", "threshold", "fastest `full`", "fastest `selective`", "selective / full"], rows),
            ""]
    if missing:
        text.append("* **Configurations that never get below a threshold** (against ANCF24's converged solution; "
                    "their rows say how close they came): " + "; ".join(missing) + ".  The CRBF elements converge "
                    "to a slightly different answer from ANCF24's (their cross-sections are rigid at the nodes, "
                    "`skfem_crbf.studies.advisor`), and the streams stop at their finest mesh or at a floor.")
    cuts = []
    for scene in ("thin", "thick"):
        for code, name in (("ours", "our"), ("exudyn", "Exudyn's")):
            for h in sorted({r["h"] for r in d["scenes"].get(scene, {}).get("runs", [])}, reverse=True):
                rs = [r for r in d["scenes"][scene]["runs"] if r["code"] == code and r["h"] == h]
                cut = [r for r in rs if r["steps"] > round(d["t_end_s"] / h) + 1]
                if cut:
                    cuts.append(f"{TITLES[scene]}, h {1e3 * h:g} ms: {len(cut)} of {len(rs)} of {name} runs")
    text.append("* **Step cuts.**  Where Newton fails, both codes reduce the step and make more steps than "
                "t_end / h: " + ("; ".join(cuts) if cuts else "no run did") + ".  A run that cuts its step "
                "costs more than its h suggests, so a larger step is not always the cheaper one.")
    tol = {s: [x["ratio"] for x in d["scenes"][s].get("tolerances", []) if x["exudyn_element"] == "ge3d"]
           for s in ("thin", "thick") if s in d["scenes"]}
    changes = [max(x["ours_change"], x["exudyn_change"]) for s in ("thin", "thick") if s in d["scenes"]
               for x in d["scenes"][s].get("tolerances", [])]
    if any(tol.values()):
        text.append("* **Newton tolerances.**  Loosening both codes' tolerances by 100x and 10^4x (the tolerance "
                    f"tables) changes the histories by at most {100 * max(changes):.2g} % (NRMSE); the winner's "
                    "ratio against `ge3d` goes " + ", ".join(f"{TITLES[s]} " + " -> ".join(f"{v:.2f}x" for v in vals)
                                                            for s, vals in tol.items() if vals)
                    + ".  The targets are judged at the default tolerances, as each code ships.")
    cross = []
    for s in ("thin", "thick", "cantilever"):
        for r in d["scenes"][s]["equal_accuracy"]:
            if r["yardstick"] == "exudyn" and r["ratios"]["ge3d"] and r["ratios"]["ge3d"]["ratio"] is not None:
                cross.append(f"{TITLES[s]} {_pct(r['threshold'])} {r['ratios']['ge3d']['ratio']:.2f}x")
    text.append("* **Across codes.**  The cross rows (the tables 'against every yardstick') measure both codes "
                "against one reference; where the converged models differ by more than the threshold (GCM with "
                "nu = 0.3, the thick pendulum's large strains, the cantilever's Poisson and shear effects) a code "
                "cannot reach the other's reference, and a run that does lands there by a cancelling "
                "discretisation error.  Against Exudyn's `ge3d` reference our winner takes "
                + (", ".join(cross) if cross else "no comparable time (no run of ours reaches it)") + ".")
    setup = []
    for rec in d["scenes"].get("cantilever", {}).get("configurations", []):
        b = rec["best"]
        run = b and next((r for r in d["scenes"]["cantilever"]["runs"] if r["code"] == "ours"
                          and [r["code"], r["element"], r["elements"], r.get("h"), r["model"], r["integration"]]
                          == b["job"]), None)
        if run is not None and "setup_s" in run:
            setup.append(f"{_pct(rec['threshold'])}: `{b['label']}` {1e3 * run['setup_s']:.3g} ms of set-up beside "
                         f"{1e3 * run['time_s']:.3g} ms of solve")
    text.append("* **Timing.**  Ours is timed without the model set-up and Exudyn without `mbs.Assemble`.  Issue "
                "15's cantilever acceptance counts our set-up too; it is left out here for both codes"
                + (" (the cantilever winners: " + "; ".join(setup) + ")" if setup else "") + ".")
    cant = d["scenes"].get("cantilever", {})
    with_setup = [_setup_sentence(rec, cant["runs"]) for rec in cant.get("configurations_setup", [])]
    if with_setup:
        text.append("* **Set-up included** (the cantilever, each code's set-up added to its solve: ours the model and "
                    "its Gram form, Exudyn the system, its items and `mbs.Assemble`; the cheapest run below the "
                    "threshold chosen again on that time). The sweeps repeat every job in one process, so our "
                    "set-up there finds its caches warm (a model of the same geometry was built before), as in a "
                    "parameter study; Exudyn builds everything again. With cold caches (every set-up cache "
                    "emptied before each solve: the first model of a process, numba already loaded) the same "
                    "run's set-up is given too: " + "; ".join(with_setup) + ".")
    return "\n".join(text)


def _setup_sentence(rec: dict, runs: list) -> str:
    b, peer = rec["best"], rec["exudyn"].get("ge3d")
    if b is None or peer is None:
        return f"{_pct(rec['threshold'])}: no pair below it"
    ratio = b["time_s"] / peer["time_s"]
    met = lambda x: "met" if x <= TARGETS["ge3d"] else "**not met**"  # noqa: E731
    text = (f"{_pct(rec['threshold'])}: ours `{b['label']}` {1e3 * b['time_s']:.3g} ms, `ge3d` "
            f"n={peer['job'][2]} {1e3 * peer['time_s']:.3g} ms, {ratio:.2f}x (target {TARGETS['ge3d']:g}x: "
            f"{met(ratio)})")
    cold = rec.get("cold_setup_s")
    run = next((r for r in runs if [r["code"], r["element"], r["elements"], r.get("h"), r.get("model"),
                                    r.get("integration")] == b["job"]), None)
    if cold is not None and run is not None:
        total = run["time_s"] + cold
        text += (f", cold: {1e3 * cold:.3g} ms of set-up, {1e3 * total:.3g} ms in all, "
                 f"{total / peer['time_s']:.2f}x ({met(total / peer['time_s'])})")
    return text


# ------------------------------------------------------------------- charts
def pareto(runs):
    """The runs that no cheaper run beats on error, cheapest first."""
    out, best = [], np.inf
    for r in sorted(runs, key=lambda r: r["time_s"]):
        if r["errors"]["own"] < best:
            out.append(r)
            best = r["errors"]["own"]
    return out


def charts(d: dict, img: Path) -> None:
    """One chart per scene: time against own error, the best runs of every configuration and Exudyn element."""
    from skfem_crbf.elements.registry import ELEMENTS
    from skfem_crbf.output.charts import pyplot, save_chart
    plt = pyplot()
    colours = {el: f"C{k}" for k, el in enumerate(ELEMENTS)}
    grey = {"ge3d": ("k", "o"), "cable3d": ("k", "^"), "ge2d": ("0.55", "o"), "cable2d": ("0.55", "^")}
    for scene, s in d["scenes"].items():
        unit, scale = UNITS[scene]
        fig, ax = plt.subplots(figsize=(9, 5))
        runs = [r for r in s["runs"] if np.isfinite(r["errors"]["own"]) and r["errors"]["own"] > 0]
        groups = {}
        for r in runs:
            key = r["element"] if r["code"] == "exudyn" else (r["element"], r["model"], r["integration"])
            groups.setdefault(key, []).append(r)
        for key, rs in groups.items():
            front = pareto(rs)
            x = [100 * r["errors"]["own"] for r in front]
            y = [scale * r["time_s"] for r in front]
            if isinstance(key, str):
                colour, marker = grey[key]
                ax.loglog(x, y, marker=marker, color=colour, lw=2, ms=6, label=f"Exudyn {key}")
            else:
                el, model, option = key
                ax.loglog(x, y, marker="o" if model == "gcm" else "s", ls="-" if option == "full" else "--",
                          color=colours[el], lw=1, ms=4, alpha=0.85, label=f"{el} {model.upper()} {option}")
        for t in d["thresholds"]:
            ax.axvline(100 * t, color="tab:red", ls=":", lw=1)
        ax.set(xlabel="own error [%] (" + ("relative error of the tip u_y" if scene == "cantilever"
                                           else "NRMSE of tip X") + ")",
               ylabel=f"time [{unit}]", title=f"{TITLES[scene]}: each configuration's fastest runs per error")
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        save_chart(fig, ax, img / f"peer_{scene}.png", legend=False)


def page(d: dict, img: Path | None = None) -> str:
    """docs/peer.md from one run's JSON results (and, given ``img``, its charts there)."""
    if img is not None:
        charts(d, img)
    fields = {**table_fields(d), **run_fields(d), "SUMMARY": summary_table(d), "SUMMARY_TEXT": summary_text(d),
              "MEANING": meaning(d)}
    return fill_file(HERE / "peer_template.md", fields)


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "the --json file of benchmarks.exudyn_peer", "docs/peer.md",
                     lambda path, img: page(json.loads(path.read_text()), img), charts=True)


if __name__ == "__main__":
    raise SystemExit(main())
