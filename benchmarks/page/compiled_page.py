"""Assemble docs/compiled_step.md from the JSON file of one benchmarks.compiled_step run.

    python -m benchmarks.compiled_step --json compiled.json
    python -m benchmarks.page.compiled_page compiled.json [--out docs/compiled_step.md]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.kernels import report_section
from skfem_crbf.studies.pages.common import fill_file, page_main

HERE = Path(__file__).resolve().parent
THIN = "thin pendulum, 55 ancf24, 5 ms, 2 s"


def _load(x) -> str:
    """The 1-minute load average (the JSON keeps all three)."""
    return f"{(x[0] if isinstance(x, (list, tuple)) else x):.2f}"


def _same_text(cases: dict, same: bool, worst: float) -> str:
    if same:
        return (f"Both paths made the same number of steps, Newton iterations and factorisations in every scene, "
                f"and their recorded histories differ by at most {worst:.1e} (round-off).")
    agree = [c["history_difference"] for c in cases.values() if c["same_counts"]]
    odd = [k for k, c in cases.items() if not c["same_counts"]]
    diffs = "; ".join(f"*{k}*: {cases[k]['history_difference']:.1e}" for k in odd)
    return (f"Where both paths made the same counts ({len(agree)} of {len(cases)} scenes) their histories differ "
            f"by at most {max(agree):.1e} (round-off). In the other scenes a convergence test or a cut-back fell "
            "the other way somewhere in the run: the residuals of the two paths differ by round-off (1e-16 "
            "relative), which decides a test that sits on its threshold, and from there the runs make different "
            "iterations or steps. Their histories then differ by the Newton tolerance accumulated over the run "
            "or by the time discretisation error of a different step sequence, not by a fault (largest "
            f"difference of any recorded column: {diffs}). `tests/test_compiled_step.py` compares residuals "
            "and matrices to 1e-13, and trajectories of scenes that do not sit on such a threshold.")


def build(source: Path) -> str:
    d = json.loads(Path(source).read_text())
    cases = d["cases"]
    x = [c["speedup"] for c in cases.values()]
    same = all(c["same_counts"] for c in cases.values())
    worst = max(c["history_difference"] for c in cases.values())
    m = d["machine"]
    thin = cases[THIN]
    return fill_file(HERE / "compiled_template.md", {
        "COMMAND": f"`{d['command']}`",
        "MACHINE": f"{m['cpu']}, {m['cores']} cores, load average {_load(m['load_average_at_start'])} at the start",
        "COMMIT": str(d["git"]["commit"])[:7] + (" with uncommitted changes" if d["git"]["dirty"] else ""),
        "TABLE": report_section(d, "compiled"),
        "TURNED": report_section(d, "turned"),
        "RADII": report_section(d, "radii"),
        "SAME": _same_text(cases, same, worst),
        "RANGE": f"{min(x):.1f}-{max(x):.1f}",
        "FAC_PER_STEP": f"{thin['counts']['factorizations'][1] / thin['counts']['steps'][1]:.2f}",
        "ITS_PER_STEP": f"{thin['counts']['newton_iterations'][1] / thin['counts']['steps'][1]:.1f}",
        "THIN_S": f"{thin['compiled_s']:.3f}", "THIN_NP": f"{thin['numpy_s']:.3f}", "THIN_X": f"{thin['speedup']:.2f}",
    })


if __name__ == "__main__":
    sys.exit(page_main(None, __doc__.splitlines()[0], "JSON file of benchmarks.compiled_step",
                       "docs/compiled_step.md", build))
