"""``docs/dynamics.md``: the pendulum's convergence, Adams against generalized-alpha, Tables 6-7."""
from __future__ import annotations

from pathlib import Path

from ...elements.registry import element_spec
from ...model.beam import BeamModel
from ...scenes.paper import GRAVITY, PENDULUM
from ...solvers.dynamic import INTEGRATORS
from ...solvers.genalpha import GeneralizedAlpha
from ...solvers.step_control import CALM, NEWTON_CALM
from ..cases import DEFAULTS, nrmse, run_case
from ..dynamics import PAPER_COUNTS, REFERENCE, convergence_study, cpu_time_markdown, cpu_time_study
from ..report import quick_counts
from ...output.tables import markdown_table
from .common import TemplateError, defaults, fill, machine_stamp, number_range, rows_table, sci, stamp

CHARTS = ("speed_accuracy_thin.png", "convergence_thin_tip_x.png", "convergence_thin_eps_xx.png",
          "convergence_thin_eps_xy.png", "history_thin_tip_x.png", "history_thin_eps_xx.png",
          "cpu_times_thin.png", "cpu_times_thick.png")
#: the meshes on which explicit Adams is run beside generalized-alpha
PAIRS = (("thin", "ancf24", 5), ("thin", "crbf18", 5), ("thick", "ancf24", 15))
#: Adams tight enough that its history is a reference for the generalized-alpha one
PAIR_ADAMS_OPTIONS = {"rtol": 1e-7, "atol": 1e-9}
#: the mesh that shows how converged the reference is
FINER_ELEMENTS = 85
#: the step that shows how converged the reference's 2 ms steps are (on its own mesh)
FINE_H = 2.5e-4
#: the tolerance series of the speed-accuracy chart (generalized-alpha with error-controlled steps)
STEP_TOLS = (1e-5, 1e-7)
#: the integrators the template describes, one bullet each
DESCRIBED_INTEGRATORS = ("genalpha", "adams")
_NUMBERS = {1: "One", 2: "Two", 3: "Three", 4: "Four"}


def collect(work: Path) -> dict:
    """Run (or load from ``work/cases``) every case of the page."""
    cache = Path(work) / "cases"
    conv = convergence_study(work, "thin", quick_counts(), step_tols=STEP_TOLS)
    pairs = []
    for preset, el, n in PAIRS:
        base = {"preset": preset, "element": el, "elements": n}
        ad = run_case({**base, "integrator": "adams", "options": PAIR_ADAMS_OPTIONS}, cache)
        ga = run_case({**base, "integrator": "genalpha"}, cache)
        pairs.append({"scene": preset, "element": el, "elements": n,
                      "nrmse_tip_x": nrmse(ga["history"]["tip_x"], ad["history"]["tip_x"]),
                      "adams_time_s": ad["wall_time_s"], "adams_steps": ad["stats"]["steps"],
                      "genalpha_time_s": ga["wall_time_s"], "genalpha_steps": ga["stats"]["steps"]})
    cpu = cpu_time_study(work, counts=PAPER_COUNTS)
    ref = run_case({**REFERENCE, "preset": "thin"}, cache)
    finer = run_case({**REFERENCE, "preset": "thin", "elements": FINER_ELEMENTS}, cache)
    fine_h = run_case({**REFERENCE, "preset": "thin", "options": {**REFERENCE["options"], "h": FINE_H}}, cache)
    ga = defaults(GeneralizedAlpha)
    return {"info": machine_stamp(), "presets": PENDULUM, "gravity": GRAVITY, "case_defaults": DEFAULTS,
            "genalpha_defaults": {k: ga[k] for k in ("h", "rho_inf", "rebuild_rate")},
            "kernel": defaults(BeamModel)["kernel"], "reference": REFERENCE, "finer_elements": FINER_ELEMENTS,
            "reference_error": nrmse(ref["history"]["tip_x"], finer["history"]["tip_x"]),
            "fine_h": FINE_H, "reference_time_error": nrmse(ref["history"]["tip_x"], fine_h["history"]["tip_x"]),
            "step_tols": list(STEP_TOLS),
            "adams_options": PAIR_ADAMS_OPTIONS, "convergence": conv, "pairs": pairs, "cpu_times": cpu,
            "integrators": list(INTEGRATORS)}


def _preset(name: str, p: dict) -> str:
    return (f"*{name}* (E = {sci(p['E'])} Pa, nu = {p['nu']:g}, rho = {p['rho']:g}, L = {p['length']:g} m, "
            f"{p['width']:g} x {p['height']:g} m, {p['model'].upper()})")


def render(results: dict) -> str:
    """The page's Markdown from :func:`collect`'s results."""
    d, ga, ref = results["case_defaults"], results["genalpha_defaults"], results["reference"]
    if sorted(results["integrators"]) != sorted(DESCRIBED_INTEGRATORS):
        raise TemplateError(f"templates/dynamics.md describes the integrators {DESCRIBED_INTEGRATORS}, the "
                            f"package has {results['integrators']}: describe the new one in the template")
    reference = (f"{element_spec(ref['element']).display_name} with {ref['elements']} elements "
                 f"({ref['integrator'].replace('genalpha', 'generalized-alpha')}, "
                 f"{1e3 * ref['options']['h']:g} ms)")
    conv = rows_table(results["convergence"],
                      ["element", "elements", "series", "nrmse_tip_x", "nrmse_eps_xx", "nrmse_eps_xy", "steps",
                       "wall_time_s"],
                      {"nrmse_tip_x": ".2e", "nrmse_eps_xx": ".2e", "nrmse_eps_xy": ".2e", "wall_time_s": ".3f"},
                      "lrlrrrrr", ["element", "elements", "series", "NRMSE tip_x", "NRMSE eps_xx", "NRMSE eps_xy",
                                   "steps", "wall time (s)"])
    pairs = rows_table(results["pairs"], ["scene", "element", "elements", "nrmse_tip_x", "adams_time_s", "adams_steps",
                                          "genalpha_time_s", "genalpha_steps"],
                       {"nrmse_tip_x": ".2e", "adams_time_s": ".2f", "genalpha_time_s": ".2f"}, "llrrrrrr",
                       ["scene", "element", "elements", "NRMSE tip_x (genalpha vs adams)", "adams time (s)",
                        "adams steps", "genalpha time (s)", "genalpha steps"])
    return fill("dynamics", {
        "stamp": stamp(results["info"]),
        "gravity": f"{results['gravity']:g}", "gravity_axis": d["gravity_axis"].upper(), "t_end": f"{d['t_end']:g}",
        "presets": " and ".join(_preset(k, v) for k, v in results["presets"].items()),
        "rho_inf": f"{ga['rho_inf']:g}", "rebuild_rate": f"{ga['rebuild_rate']:g}", "h_ms": f"{1e3 * ga['h']:g}",
        "kernel": f"`{results['kernel']}`",
        "integrator_count": _NUMBERS.get(len(results["integrators"]), str(len(results["integrators"]))),
        "dt_out_ms": f"{1e3 * d['dt_out']:g}", "reference": reference, "reference_elements": ref["elements"],
        "finer_elements": results["finer_elements"], "reference_error": f"{results['reference_error']:.1e}",
        "reference_h_ms": f"{1e3 * ref['options']['h']:g}", "fine_h_ms": f"{1e3 * results['fine_h']:g}",
        "reference_time_error": f"{results['reference_time_error']:.1e}",
        "step_tols": " ".join(f"{t:g}" for t in results["step_tols"]),
        "step_tols_text": " and ".join(f"{t:g}" for t in results["step_tols"]),
        "tolerance_table": tolerance_table(results["convergence"], results["step_tols"]),
        "calm": CALM, "newton_calm": NEWTON_CALM,
        "convergence_table": conv,
        "adams_options": ", ".join(f"{k} = {sci(v)}" for k, v in results["adams_options"].items()),
        "pairs_table": pairs,
        "cpu_tables": cpu_time_markdown(results["cpu_times"]),
    })


def tolerance_table(rows: list[dict], step_tols) -> str:
    """Each tolerance series against the fixed steps on the same meshes: time and tip-X NRMSE ratios."""
    fixed = {(r["element"], r["elements"]): r for r in rows
             if r["integrator"] == "genalpha" and r["step_tol"] is None and r["completed"]}
    body = []
    for tol in step_tols:
        pairs = [(r, fixed[(r["element"], r["elements"])]) for r in rows
                 if r["step_tol"] == tol and r["completed"] and (r["element"], r["elements"]) in fixed]
        if not pairs:
            body.append([f"{tol:g}", 0, "-", "-", "-"])
            continue
        time_ratio = [a["wall_time_s"] / b["wall_time_s"] for a, b in pairs]
        error_ratio = [a["nrmse_tip_x"] / b["nrmse_tip_x"] for a, b in pairs]
        steps = [a["steps"] for a, _ in pairs]
        body.append([f"{tol:g}", len(pairs), number_range(steps, "d"), number_range(time_ratio, ".2f") + "x",
                     number_range(error_ratio, ".2f") + "x"])
    return markdown_table(["step_tol", "meshes", "steps", "time / fixed steps' time", "NRMSE tip_x / fixed steps'"],
                          body, "rrrrr")
