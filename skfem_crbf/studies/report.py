"""The ``paper`` command: reproduce the paper's numerical results into one report.

Each part writes its own files into the output folder as soon as it is
finished, so an interrupted run keeps the finished parts; ``report.md``
is rewritten after every part and links what exists.
"""
from __future__ import annotations

import json
import platform
import sys
import time
from pathlib import Path

from tqdm import tqdm

from .static_tables import run_static_tables, write_static_tables, static_tables_markdown


def _part_static(out: Path, full: bool) -> str:
    tables = ("table2", "table3", "table4", "table5")
    from ..paper_data import static_cells
    total = sum(len(static_cells(t)) for t in tables)
    with tqdm(total=total, desc="Tables 2-5 (cantilever)", file=sys.stderr) as bar:
        rows = run_static_tables(tables, progress=lambda r: bar.update(1))
    write_static_tables(rows, out)
    return ("## Static cantilever: Tables 2-5\n\n"
            "Tip vertical displacement of the clamped cantilever (section 7.1), every cell of the "
            "paper's tables. The large-load CRBF cells of Tables 4-5 differ from the paper by about "
            "c/n (see the column summary and docs/validation.md).\n\n"
            + static_tables_markdown(rows))


PARTS = [("static", _part_static)]


def write_report(out: Path, full: bool = False) -> Path:
    """Run every part, writing ``out/report.md`` after each. Returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    report = out / "report.md"
    header = ["# skfem-crbf: reproduction of Kulkarni & Shabana, spatial ANCF/CRBF beam elements", "",
              f"Mode: {'full' if full else 'quick'}; python {platform.python_version()} on "
              f"{platform.machine()}; started {time.strftime('%Y-%m-%d %H:%M:%S')}.", ""]
    sections = []
    timings = {}
    for name, part in PARTS:
        t0 = time.perf_counter()
        sections.append(part(out, full))
        timings[name] = time.perf_counter() - t0
        report.write_text("\n".join(header + sections + [_timing_table(timings)]))
    (out / "timings.json").write_text(json.dumps(timings, indent=2))
    return report


def _timing_table(timings) -> str:
    lines = ["## Run time of the parts", "", "| part | wall time (s) |", "|---|---:|"]
    lines += [f"| {k} | {v:.1f} |" for k, v in timings.items()]
    return "\n".join(lines) + "\n"
