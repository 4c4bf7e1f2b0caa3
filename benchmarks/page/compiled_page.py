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
        "MACHINE": f"{m['cpu']}, {m['cores']} cores, load average {m['load_average_at_start']} at the start",
        "COMMIT": str(d["git"]["commit"])[:7] + (" with uncommitted changes" if d["git"]["dirty"] else ""),
        "TABLE": report_section(d, "compiled"),
        "SAME": (f"Both paths made the same number of steps, Newton iterations and factorisations in every scene, "
                 f"and their recorded histories differ by at most {worst:.1e} (round-off)." if same else
                 "In some scenes the two paths made different step or iteration counts (see the table): "
                 "round-off decided a convergence test differently."),
        "RANGE": f"{min(x):.1f}-{max(x):.1f}",
        "THIN_S": f"{thin['compiled_s']:.3f}", "THIN_NP": f"{thin['numpy_s']:.3f}", "THIN_X": f"{thin['speedup']:.2f}",
    })


if __name__ == "__main__":
    sys.exit(page_main(None, __doc__.splitlines()[0], "JSON file of benchmarks.compiled_step",
                       "docs/compiled_step.md", build))
