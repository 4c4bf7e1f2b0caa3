"""Wall time of the large-load cantilever (section 7.1, 62.5 MN) at 10 and 40 elements.

For all five elements and GCM/ECM: the median (and smallest) wall time of
``solve_cantilever`` (model set-up + Newton with load stepping, what a
user waits for), its split into set-up and solve, the Newton iteration
count, and the tip deflection beside the paper's Table 4/5 value where the
paper has that cell.  The timed solves run in sweeps over all cells (one
solve per cell and sweep, after a warm-up sweep), so that load from other
processes spreads over the cells instead of spoiling one.

The static Newton maps the tangent element by element straight into band
storage on the free unknowns (``skfem_crbf.model.reduced``), the code path the
dynamics uses.

Run from the repository root::

    python -m benchmarks.static [--json FILE] [--quick] [--elements 10 40] [--repeats 7]
"""
from __future__ import annotations

import sys

import numpy as np

from skfem_crbf.elements.registry import element_spec

from .kernels import ELEMENTS, MODELS, common_arguments, emit, number_table, warm_up_jit, write_json


#: the issue's target for the large cantilever, 40 ANCF24 elements, ECM (s)
CANTILEVER_TARGET_S = 0.1


def paper_value(table: str, element: str, model: str, n: int):
    """The paper's tip u_y of a static cell, or None where the paper has no such cell."""
    from skfem_crbf.studies.paper_data import static_cells
    for t, el, mod, nn, _, uy in static_cells(table):
        if (el, mod, nn) == (element, model, n):
            return uy
    return None


def large_load_table(element: str) -> str:
    """The paper's large-load table of an element: Table 4 for the ANCF24 parent, Table 5 for LINBEAM18."""
    return "table4" if element_spec(element).parent == "ancf24" else "table5"


def cantilever_samples(cells, load: float, rounds: int, **options) -> list:
    """``rounds`` sweeps of one solve per cell (after a warm-up sweep); the solves of each cell."""
    from skfem_crbf.scenes.paper import solve_cantilever
    runs = [[] for _ in cells]
    for r in range(rounds + 1):
        for (element, model, n), out in zip(cells, runs):
            res = solve_cantilever(element, n, load, model, **options)
            if r:
                out.append(res)
            print(".", end="", flush=True, file=sys.stderr)
    print(file=sys.stderr)
    return runs


def summarise(element: str, model: str, n: int, load: float, runs: list) -> dict:
    """Median (and smallest) timings of the solves of one cell."""
    r = runs[0]
    walls = [x["wall_time_s"] for x in runs]
    return {
        "element": element, "model": model, "elements": n, "load": load,
        "wall_time_s": float(np.median(walls)), "wall_time_min_s": float(np.min(walls)),
        "setup_time_s": float(np.median([x["setup_time_s"] for x in runs])),
        "solve_time_s": float(np.median([x["solve_time_s"] for x in runs])),
        "newton_iterations": r["newton_iterations"], "load_steps": r["load_steps"],
        "tip_uy": r["tip_displacement"][1], "repeats": len(runs),
    }


def main(argv=None):
    from skfem_crbf.scenes.paper import LARGE_LOAD
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[10, 40])
    parser.add_argument("--repeats", type=int, default=None, help="timed solves per cell (default 7, --quick 2)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 7)
    warm_up_jit()
    cells = [(element, model, n) for element in ELEMENTS for model in MODELS for n in args.elements]
    rows = []
    samples = cantilever_samples(cells, LARGE_LOAD, repeats)
    for (element, model, n), runs in zip(cells, samples):
        r = summarise(element, model, n, LARGE_LOAD, runs)
        table = large_load_table(element)
        r["paper_table"], r["paper_tip_uy"] = table, paper_value(table, element, model, n)
        rows.append(r)
    headers = ["element", "model", "n", "wall [ms]", "best [ms]", "setup [ms]", "solve [ms]", "Newton it.",
               "ms / it.", "tip u_y [m]", "paper [m]"]
    emit("static", f"large cantilever ({LARGE_LOAD:g} N), median and best of {repeats} solves (one per sweep "
         "over all cells, so that load from other processes spreads over the cells):\n")
    emit("static", number_table(headers, [
        [r["element"], r["model"], r["elements"], 1e3 * r["wall_time_s"], 1e3 * r["wall_time_min_s"],
         1e3 * r["setup_time_s"],
         1e3 * r["solve_time_s"], r["newton_iterations"], 1e3 * r["solve_time_s"] / r["newton_iterations"],
         f"{r['tip_uy']:.6f}", "-" if r["paper_tip_uy"] is None else f"{r['paper_tip_uy']:.6f}"]
        for r in rows]))
    write_json(args.json, {"load_N": LARGE_LOAD, "repeats": repeats, "target_s": CANTILEVER_TARGET_S,
                           "results": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
