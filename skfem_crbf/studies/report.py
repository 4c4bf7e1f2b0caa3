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

from ..elements.registry import ELEMENTS
from ..output.tables import markdown_table
from .static_tables import run_static_tables, write_static_tables, static_tables_markdown


def _part_static(out: Path, full: bool) -> str:
    tables = ("table2", "table3", "table4", "table5")
    from .paper_data import static_cells
    total = sum(len(static_cells(t)) for t in tables)
    with tqdm(total=total, desc="Tables 2-5 (cantilever)", file=sys.stderr) as bar:
        rows = run_static_tables(tables, progress=lambda r: bar.update(1))
    write_static_tables(rows, out)
    return ("## Static cantilever: Tables 2-5\n\n"
            "Tip vertical displacement of the clamped cantilever (section 7.1), every cell of the "
            "paper's tables. The large-load CRBF cells of Tables 4-5 differ from the paper by about "
            "c/n (see the column summary and docs/validation.md).\n\n"
            + static_tables_markdown(rows))


def quick_counts() -> dict:
    """The quick convergence study's meshes of every registered element."""
    return {el: list(spec.quick_meshes) for el, spec in ELEMENTS.items()}


def _part_convergence(out: Path, full: bool) -> str:
    from .dynamics import convergence_study
    presets = ("thin", "thick") if full else ("thin",)
    integrators = ("genalpha", "adams") if full else ("genalpha",)
    text = ["## Pendulum: convergence (Figs. 4-17)", "",
            "Normalized RMS error NRMSE = sqrt(mean((x - x_ref)^2)) / (max x_ref - min x_ref) of the "
            "tip X displacement and of the centre strains over 2 s, against ANCF24 with 55 elements "
            "(generalized-alpha, 2 ms). Paper: 25 ANCF24/ANCF-CRBF elements and 95 linear elements give "
            "the converged tip history.", ""]
    for preset in presets:
        rows = convergence_study(out / "dynamics", preset, None if full else quick_counts(), integrators)
        body = [[r["element"], r["elements"], r["integrator"], f"{r['nrmse_tip_x']:.2e}", f"{r['nrmse_eps_xx']:.2e}",
                 f"{r['nrmse_eps_xy']:.2e}", f"{r['wall_time_s']:.2f}"] for r in rows]
        text += [f"### {preset} pendulum", "",
                 markdown_table(["element", "elements", "integrator", "NRMSE tip_x", "NRMSE eps_xx", "NRMSE eps_xy",
                                 "wall time (s)"], body, "lrlrrrr")]
        text += ["", f"![speed against accuracy](dynamics/speed_accuracy_{preset}.png)",
                 f"![tip X convergence](dynamics/convergence_{preset}_tip_x.png)",
                 f"![tip X histories](dynamics/history_{preset}_tip_x.png)",
                 f"![eps_xx histories](dynamics/history_{preset}_eps_xx.png)", ""]
    return "\n".join(text)


def _part_cpu_times(out: Path, full: bool) -> str:
    from .dynamics import PAPER_COUNTS, cpu_time_study, cpu_time_markdown
    rows = cpu_time_study(out / "dynamics", counts=PAPER_COUNTS if full else (1, 5, 25, 55))
    return ("## Pendulum: CPU time, Tables 6-7\n\nWall time of 2 s of motion on this machine "
            "(generalized-alpha, 2 ms steps; the solve only) next to the paper's CPU time.\n\n"
            + cpu_time_markdown(rows)
            + "\n![thin](dynamics/cpu_times_thin.png) ![thick](dynamics/cpu_times_thick.png)\n")


def _part_solid(out: Path, full: bool) -> str:
    from .solid_study import DEFAULT_MESHES, run_solid_study
    meshes = DEFAULT_MESHES if full else ((4, 1, 1), (8, 2, 2), (16, 4, 4))
    res = run_solid_study(out / "solid", meshes=meshes)
    return ("## 3D solid cross-check (scikit-fem quadratic hexahedra)\n\n"
            "End-face centroid displacement of the clamped block, St. Venant-Kirchhoff, against the "
            "analytic small-load value and the ANCF24 ECM beam (see docs/solid.md).\n\n"
            + Path(res["markdown"]).read_text() + "\n")


def _part_stability(out: Path, full: bool) -> str:
    from .stability import run_stability_study
    res = run_stability_study(out / "stability", quick=not full)
    lines = ["## Stability: where methods fail", "",
             "The X-Z pendulum (gravity along -Z) for every element and rotation parametrisation:", "",
             markdown_table(["element", "elements", "rotation", "finished", "t reached (s)", "NRMSE tip_x"],
                            [[r["element"], r["elements"], r["rotation"], r["completed"], f"{r['t_reached']:.3f}",
                              f"{r['nrmse_tip_x']:.2e}"] for r in res["a"]], "lrllrr")]
    lines += ["", "![X-Z pendulum](stability/stability_z_pendulum.png) ![steps](stability/stability_steps.png)",
              "![energy](stability/stability_energy.png) ![locking](stability/stability_locking.png)", ""]
    return "\n".join(lines)


PARTS = [("static", _part_static), ("convergence", _part_convergence), ("cpu_times", _part_cpu_times),
         ("solid", _part_solid), ("stability", _part_stability)]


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
    table = markdown_table(["part", "wall time (s)"], [[k, f"{v:.1f}"] for k, v in timings.items()], "lr")
    return "## Run time of the parts\n\n" + table + "\n"
