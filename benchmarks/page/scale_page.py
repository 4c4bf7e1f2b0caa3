"""Assemble docs/scale.md from the JSON file of one benchmarks.setup_and_scale run.

    python -m benchmarks.setup_and_scale --json scale.json
    python -m benchmarks.page.scale_page scale.json [--out docs/scale.md]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.kernels import report_section
from skfem_crbf.studies.pages.common import fill_file, page_main

HERE = Path(__file__).resolve().parent
SETUP_TARGET_MS = 1.0


def _setup_text(setup: dict, mesh: int) -> str:
    met = [el for el, s in setup.items() if s["best_ms"] < SETUP_TARGET_MS]
    missed = {el: s["best_ms"] for el, s in setup.items() if el not in met}
    text = (f"Target: under {SETUP_TARGET_MS:g} ms at {mesh} elements once the caches are warm (the 'best' "
            "column). ")
    if not missed:
        return text + "Met for every element."
    return text + ("Met for " + ", ".join(met) + "; " if met else "") + "**not met** for " + ", ".join(
        f"{el} ({ms:.2f} ms)" for el, ms in missed.items()) + "."


def _scale_text(d: dict) -> str:
    rows, slopes, target = d["scale"], d["slopes"], d["slope_target"]
    first, last = rows[0], rows[-1]
    met = slopes["step_s"] <= target
    return (f"From {first['elements']} to {last['elements']} elements the time per step grows with slope "
            f"{slopes['step_s']:.3f} (target at most {target:g}: {'met' if met else '**not met**'}) and the time "
            f"per Newton iteration with slope {slopes['iteration_s']:.3f}; the Newton iterations per step go "
            f"{first['newton_per_step']:.2f} -> {last['newton_per_step']:.2f}. Model and system take "
            f"{last['system_B_per_el'] / 1e3:.1f} kB per element at {last['elements']} elements (the model alone "
            f"{last['model_B_per_el'] / 1e3:.1f} kB), and one run needs {last['run_peak_B_per_el'] / 1e3:.1f} kB "
            f"per element more at its peak; memory grows with slope {slopes['system_B']:.3f}.")


def build(source: Path) -> str:
    d = json.loads(Path(source).read_text())
    m = d["machine"]
    load = m.get("load_average_at_start", m.get("load_average", [float("nan")]))
    scene = {"cable": "cable pendulum (the thin pendulum's material and section, 1 cm elements: 10,000 "
                      "elements are a 100 m cable, every mesh has the same element shape)",
             "thin": "the paper's 1 m thin pendulum (ever shorter elements)"}[d["scene"]]
    return fill_file(HERE / "scale_template.md", {
        "COMMAND": f"`{d['command']}`",
        "MACHINE": f"{m['cpu']}, {m['cores']} cores, load average {load[0]:.2f} at the start",
        "COMMIT": str(d["git"]["commit"])[:7] + (" with uncommitted changes" if d["git"]["dirty"] else ""),
        "TARGET": f"{d['slope_target']:g}",
        "SETUP_TABLE": report_section(d, "setup").split("\n", 2)[-1].strip(),
        "SETUP_TEXT": _setup_text(d["setup_40"], d["setup_mesh"]),
        "SCENE_TEXT": scene, "ELEMENT": d["element"], "H_MS": f"{1e3 * d['h']:g}", "STEPS": d["steps"],
        "SCALE_TABLE": report_section(d, "scale").strip(),
        "SLOPES_TABLE": report_section(d, "slopes").strip(),
        "SCALE_TEXT": _scale_text(d),
    })


if __name__ == "__main__":
    sys.exit(page_main(None, __doc__.splitlines()[0], "JSON file of benchmarks.setup_and_scale",
                       "docs/scale.md", build))
