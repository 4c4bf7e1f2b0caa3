"""Wall time of the large-load cantilever (section 7.1, 62.5 MN) at 10 and 40 elements.

For all five elements and GCM/ECM: the median (and smallest) wall time of
``solve_cantilever`` (model set-up + Newton with load stepping, what a
user waits for), its split into set-up and solve, the Newton iteration
count, and the tip deflection beside the paper's Table 4/5 value where the
paper has that cell.  The timed solves run in sweeps over all cells (one
solve per cell and sweep, after a warm-up sweep), so that load from other
processes spreads over the cells instead of spoiling one.

A second table measures a proposed change to the static solver: the same
Newton iteration with the tangent mapped element by element into band
storage (the dynamics' code path, ``BeamSystem.residual``), against
``BeamModel.reduced_residual`` + ``banded_lu_of`` of today
(``--no-element-level`` skips it).

Run from the repository root::

    python -m benchmarks.static [--json FILE] [--quick] [--elements 10 40] [--repeats 7] [--no-element-level]
"""
from __future__ import annotations

import sys
import time

import numpy as np

from .kernels import ELEMENTS, MODELS, common_arguments, format_table, warm_up_jit, write_json


def paper_value(table: str, element: str, model: str, n: int):
    """The paper's tip u_y of a static cell, or None where the paper has no such cell."""
    from skfem_crbf.paper_data import static_cells
    for t, el, mod, nn, _, uy in static_cells(table):
        if (el, mod, nn) == (element, model, n):
            return uy
    return None


def large_load_table(element: str) -> str:
    from skfem_crbf.maps import ELEMENTS as MAPS
    return "table4" if MAPS[element][1] == "ancf24" else "table5"


#: scale of the stiffness in BeamSystem's iteration matrix S = B^T M B + BETA (B^T K B + ...); see below
ELEMENT_LEVEL_BETA = 1e8


def element_level_solve(element: str, n: int, load: float, model: str, tol: float = 1e-10,
                        max_iter: int = 25) -> dict:
    """The large cantilever with the tangent mapped element by element (``B_e^T K_e B_e``) into band storage.

    A measurement of a proposed change to the static solver, not a solver:
    the Newton iteration of ``solve_static`` (one load increment, same
    convergence test) on the residual and iteration matrix of
    :class:`~skfem_crbf.system.BeamSystem` at rest (v = q'' = 0), i.e.
    ``r = B^T (f_int - F)`` and ``S = B^T M B + BETA (B^T K B + sum_i R_i
    d2e_i/dp2)``, solved with ``BandedLU`` as ``dq = -BETA S^-1 r``; with
    BETA = 1e8 the mass term is 1e-8 of round-off size against the
    stiffness (a density is given only because ``BeamSystem`` factorises
    the mass).  Only the Newton loop is timed.
    """
    from skfem_crbf.geometry import straight_beam
    from skfem_crbf.loads import point_load
    from skfem_crbf.material import Material
    from skfem_crbf.model import BeamModel
    from skfem_crbf.scenes import CANTILEVER as C
    from skfem_crbf.solvers.linalg import BandedLU
    from skfem_crbf.system import BeamSystem
    m = BeamModel(straight_beam(C["length"], n, C["width"], C["height"]), element,
                  Material(C["E"], C["nu"], 7850.0), model)
    frame, tip = m.beam.frames[0], m.beam.nnodes - 1
    loads = point_load(m, tip, -load * frame[:, 1])
    system = BeamSystem(m, m.clamp(lambda x: np.isclose(x[0], 0.0)), loads=loads, tangent_points=None)
    fscale = max(np.linalg.norm(loads.constant), 1.0)
    q, zero = system.p_ref[system.free].copy(), np.zeros(system.n)
    t0 = time.perf_counter()
    iterations = 0
    for it in range(1, max_iter + 1):
        r, S = system.residual(q, zero, zero, tangent=True, beta_p=ELEMENT_LEVEL_BETA)
        if np.linalg.norm(r) <= tol * fscale:
            break
        dq = ELEMENT_LEVEL_BETA * BandedLU(S, system.assembler.kl, system.assembler.ku).solve(-r)
        q += dq
        iterations = it
        if np.linalg.norm(dq) <= 1e-14 * max(np.linalg.norm(q), 1.0):
            break
    solve = time.perf_counter() - t0
    u = m.node_position(system.ancf(q), tip) - m.node_position(m.e0, tip)
    return {"solve_time_s": solve, "newton_iterations": iterations, "tip_displacement": (frame.T @ u).tolist()}


def cantilever_samples(cells, load: float, rounds: int, element_level: bool = False, **options) -> list:
    """``rounds`` sweeps of one solve per cell (after a warm-up sweep); the solves of each cell.

    With ``element_level`` each sweep also runs :func:`element_level_solve`
    right after the cell's solve; its results are under ``"element_level"``.
    """
    from skfem_crbf.scenes import solve_cantilever
    runs = [[] for _ in cells]
    for r in range(rounds + 1):
        for (element, model, n), out in zip(cells, runs):
            res = solve_cantilever(element, n, load, model, **options)
            if element_level:
                res["element_level"] = element_level_solve(element, n, load, model)
            if r:
                out.append(res)
            print(".", end="", flush=True, file=sys.stderr)
    print(file=sys.stderr)
    return runs


def summarise(element: str, model: str, n: int, load: float, runs: list) -> dict:
    """Median (and smallest) timings of the solves of one cell."""
    r = runs[0]
    walls = [x["wall_time_s"] for x in runs]
    extra = {}
    if "element_level" in r:
        el = r["element_level"]
        extra = {"element_level": {
            "solve_time_s": float(np.median([x["element_level"]["solve_time_s"] for x in runs])),
            "newton_iterations": el["newton_iterations"], "tip_uy": el["tip_displacement"][1]}}
    return {**extra,
        "element": element, "model": model, "elements": n, "load": load,
        "wall_time_s": float(np.median(walls)), "wall_time_min_s": float(np.min(walls)),
        "setup_time_s": float(np.median([x["setup_time_s"] for x in runs])),
        "solve_time_s": float(np.median([x["solve_time_s"] for x in runs])),
        "newton_iterations": r["newton_iterations"], "load_steps": r["load_steps"],
        "tip_uy": r["tip_displacement"][1], "repeats": len(runs),
    }


def main(argv=None):
    from skfem_crbf.scenes import LARGE_LOAD
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[10, 40])
    parser.add_argument("--repeats", type=int, default=None, help="timed solves per cell (default 7, --quick 2)")
    parser.add_argument("--no-element-level", action="store_true",
                        help="skip the measurement of the element-level tangent mapping (second table)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 7)
    warm_up_jit()
    cells = [(element, model, n) for element in ELEMENTS for model in MODELS for n in args.elements]
    rows = []
    samples = cantilever_samples(cells, LARGE_LOAD, repeats, element_level=not args.no_element_level)
    for (element, model, n), runs in zip(cells, samples):
        r = summarise(element, model, n, LARGE_LOAD, runs)
        table = large_load_table(element)
        r["paper_table"], r["paper_tip_uy"] = table, paper_value(table, element, model, n)
        rows.append(r)
    headers = ["element", "model", "n", "wall [ms]", "best [ms]", "setup [ms]", "solve [ms]", "Newton it.",
               "ms / it.", "tip u_y [m]", "paper [m]"]
    print(f"large cantilever ({LARGE_LOAD:g} N), median and best of {repeats} solves (one per sweep "
          "over all cells, so that load from other processes spreads over the cells):\n")
    print(format_table(headers, [
        [r["element"], r["model"], r["elements"], 1e3 * r["wall_time_s"], 1e3 * r["wall_time_min_s"],
         1e3 * r["setup_time_s"],
         1e3 * r["solve_time_s"], r["newton_iterations"], 1e3 * r["solve_time_s"] / r["newton_iterations"],
         f"{r['tip_uy']:.6f}", "-" if r["paper_tip_uy"] is None else f"{r['paper_tip_uy']:.6f}"]
        for r in rows]))
    if not args.no_element_level:
        print("\nmeasured potential of mapping the tangent element by element (B_e^T K_e B_e straight into "
              "band storage, BeamSystem's code path) instead of BeamModel.reduced_residual's sparse B^T K B, "
              "CSR slicing and band conversion; Newton loop only, median of the same sweeps:\n")
        print(format_table(
            ["element", "model", "n", "Newton it. now / el.-level", "solve now [ms]", "el.-level [ms]",
             "speed-up", "tip u_y rel. diff"],
            [[r["element"], r["model"], r["elements"],
              f"{r['newton_iterations']} / {r['element_level']['newton_iterations']}", 1e3 * r["solve_time_s"],
              1e3 * r["element_level"]["solve_time_s"], r["solve_time_s"] / r["element_level"]["solve_time_s"],
              f"{abs(r['element_level']['tip_uy'] / r['tip_uy'] - 1):.1e}"] for r in rows]))
    write_json(args.json, {"load_N": LARGE_LOAD, "repeats": repeats, "element_level_beta": ELEMENT_LEVEL_BETA,
                           "results": rows})
    return rows


if __name__ == "__main__":
    main()
