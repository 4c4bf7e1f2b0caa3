"""``docs/stability.md``: where methods fail (the X-Z pendulum, stable steps, energy drift, locking)."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np

from ...elements.registry import element_spec
from ...kinematics.rotations import EulerXYZ
from ...scenes.arch import ARCH
from ...scenes.paper import CANTILEVER
from ...solvers.genalpha import GeneralizedAlpha
from .. import stability as study
from ..dynamics import REFERENCE
from .common import defaults, fill, machine_stamp, rows_table, stamp

CHARTS = ("stability_z_pendulum.png", "stability_steps.png", "stability_energy.png", "stability_locking.png",
          "stability_buckling.png", "stability_snap.png")
#: the failure messages are cut to this length in the table
MESSAGE_CHARS = 90
#: the locking table shows these meshes (the chart has them all)
LOCKING_TABLE_COUNTS = (1, 16)


def collect(work: Path) -> dict:
    """Run (or load from ``work/cases``) parts a-f of :mod:`skfem_crbf.studies.stability`."""
    res = study.run_stability_study(work)
    return {"info": machine_stamp(), "parts": res, "reference": REFERENCE,
            "euler_threshold": EulerXYZ.singularity_threshold,
            "steps": {"t_end": defaults(study.stable_steps)["t_end"], "genalpha_steps": study.GENALPHA_STEPS},
            "drift": {k: defaults(study.energy_drift)[k] for k in ("t_end", "n")},
            "locking": {**study.LOCKING_BEAM, "slenderness": defaults(study.locking)["slenderness"]},
            "rho_inf": defaults(GeneralizedAlpha)["rho_inf"], "arch": ARCH, "snap_loads": study.SNAP_LOADS}


def _arch_text(arch: dict) -> str:
    E = f"{arch['E']:.3g}".replace("e+0", "e")
    return (f"radius {arch['radius']:g} over 2 x {arch['half_angle']:g} rad, square section {arch['side']:g}, "
            f"E = {E}, nu = 0, ECM")


def _short(message: str) -> str:
    return message[:MESSAGE_CHARS] + "..." if len(message) > MESSAGE_CHARS else message


def render(results: dict) -> str:
    """The page's Markdown from :func:`collect`'s results."""
    parts, ref = results["parts"], results["reference"]
    z = [{**r, "message": _short(r["message"])} for r in parts["a"]]
    finest = max(r["elements"] for r in parts["d"])
    gcm = [r["ratio_to_timoshenko"] for r in parts["d"]
           if r["element"] == "ancf24" and r["model"] == "gcm" and r["elements"] == finest]
    step = {p: np.nanmean([np.nan if r["adams_mean_step_s"] is None else r["adams_mean_step_s"]
                           for r in parts["b"] if r["preset"] == p]) for p in ("thin", "thick")}
    lock = results["locking"]
    return fill("stability", {
        "stamp": stamp(results["info"]),
        "euler_threshold": f"{results['euler_threshold']:g}",
        "reference": f"{element_spec(ref['element']).display_name} with {ref['elements']} elements",
        "z_table": rows_table(z, ["element", "elements", "rotation", "completed", "t_reached", "nrmse_tip_x",
                                  "message"], {"t_reached": ".3f", "nrmse_tip_x": ".2e"}),
        "steps_t_end": f"{results['steps']['t_end']:g}",
        "step_ratio": f"{step['thick'] / step['thin']:.0f}",
        "genalpha_steps": ", ".join(f"{1e3 * h:g}" for h in results["steps"]["genalpha_steps"]),
        "steps_table": rows_table(parts["b"], ["preset", "element", "elements", "adams_mean_step_s",
                                               "adams_force_evaluations_per_s", "genalpha_step_s",
                                               "genalpha_force_evaluations_per_s"],
                                  {"adams_mean_step_s": ".2e", "adams_force_evaluations_per_s": ".0f",
                                   "genalpha_step_s": ".3g", "genalpha_force_evaluations_per_s": ".0f"}),
        "drift_t_end": f"{results['drift']['t_end']:g}", "drift_elements": results["drift"]["n"],
        "drift_table": rows_table(parts["c"], ["integrator", "completed", "final_drift", "max_abs_drift",
                                               "wall_time_s"],
                                  {"final_drift": ".2e", "max_abs_drift": ".2e", "wall_time_s": ".1f"}),
        "locking_H": f"{lock['H']:g}",
        "slenderness_range": f"{min(lock['slenderness']):g} to {max(lock['slenderness']):g}",
        "shear_factor": str(Fraction(lock["shear_factor"]).limit_denominator(100)),
        "locking_table": rows_table([r for r in parts["d"] if r["elements"] in LOCKING_TABLE_COUNTS],
                                    ["slenderness", "element", "model", "elements", "ratio_to_timoshenko"],
                                    {"ratio_to_timoshenko": ".4f"}),
        "rho_inf": f"{results['rho_inf']:g}",
        "gcm_stiffer": f"{100 * (1 - float(np.mean(gcm))):.0f}",
        "finest": finest,
        "aspect": f"{CANTILEVER['width'] / CANTILEVER['height']:g}",
        "buckling_load": f"{parts['e'][0]['load_N']:.3g}", "buckling_elements": parts["e"][0]["elements"],
        "buckling_table": rows_table(
            [{**r, "element": element_spec(r["element"]).display_name, "model": r["model"].upper()}
             for r in parts["e"]],
            ["element", "model", "critical_load_N", "mode", "primary_stable", "primary_tip_y", "buckled_stable",
             "buckled_tip_x", "buckled_tip_y", "buckled_tip_z"],
            {"critical_load_N": ".4g", "primary_tip_y": ".4f", "buckled_tip_x": ".4f", "buckled_tip_y": ".4f",
             "buckled_tip_z": ".4f"}),
        "snap_scene": _arch_text(results["arch"]),
        "snap_elements": parts["f"][0]["elements"], "snap_asked": f"{results['snap_loads'][1]:g}",
        "snap_table": rows_table(
            [{**r, "element": element_spec(r["element"]).display_name} for r in parts["f"]],
            ["element", "limit_load", "minimum_load", "first_unstable_between", "load_control_deflection",
             "load_control_stable", "path_deflection_snapped"],
            {"limit_load": ".1f", "minimum_load": ".1f", "load_control_deflection": ".4f",
             "path_deflection_snapped": ".4f"}),
    })
