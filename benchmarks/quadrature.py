"""Cost against accuracy of the quadrature rule, on the paper's static Tables 2-5.

For each element, elastic model and quadrature rule (axial points x
section points [+ ECM centreline points]) this reports

* the raw force + tangent kernel time per element at 55 elements and its
  speed-up against the default rule (smallest of the timing sweeps'
  medians),
* the median wall time of the large-load cantilever at the largest mesh and
  its speed-up (median of one solve per sweep),
* the tip deflection u_y of the Table 2/3 (62.5 kN) and Table 4/5
  (62.5 MN) cells: relative change against the default rule and relative
  difference to the paper's value.

Defaults: ANCF24 parent (ANCF24, CRBF18, CRBF14) 5 x 3 x 3 (+5 centreline),
LINBEAM18 parent (LINBEAM18, CRBF12) 3 x 3 x 3 (+3 centreline).  See
``docs/performance.md`` for which reduced rules are still exact.

Run from the repository root::

    python -m benchmarks.quadrature [--json FILE] [--quick] [--element ancf24 ...] [--sweeps 5]
"""
from __future__ import annotations

import sys
import time

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS, element_spec

from .kernels import (MODELS, common_arguments, deformed_state, emit, median_time, number_table,
                      warm_up_jit, write_json)
from .static import paper_value

# (axial, (ny, nz), centreline) -- centreline is used by the ECM only; the first rule is the default
ANCF_RULES = {
    "gcm": [(5, (3, 3), None), (4, (3, 3), None), (3, (3, 3), None), (5, (2, 2), None),
            (4, (2, 2), None), (3, (2, 2), None)],
    "ecm": [(5, (3, 3), 5), (4, (3, 3), 4), (3, (3, 3), 3), (5, (2, 2), 5), (3, (2, 2), 5),
            (3, (2, 2), 3)],
}
LINBEAM_RULES = {
    "gcm": [(3, (3, 3), None), (2, (3, 3), None), (3, (2, 2), None), (2, (2, 2), None)],
    "ecm": [(3, (3, 3), 3), (2, (3, 3), 2), (3, (2, 2), 3), (2, (2, 2), 2)],
}
#: (parent) -> rules, small-load table, large-load table, mesh sizes present in both
PARENTS = {
    "ancf24": (ANCF_RULES, "table2", "table4", (10, 40)),
    "linbeam18": (LINBEAM_RULES, "table3", "table5", (20, 40)),
}


def parent_of(element: str) -> tuple:
    """The rules, tables and meshes of an element's parent basis (the element registry's ``parent``)."""
    return PARENTS[element_spec(element).parent]


def rule_name(model: str, rule) -> str:
    axial, (ny, nz), cl = rule
    return f"{axial}x{ny}x{nz}" + (f"+{cl}" if model == "ecm" else "")


def rule_options(rule) -> dict:
    axial, section, cl = rule
    opts = dict(axial_points=axial, section_points=section)
    if cl is not None:
        opts["centerline_points"] = cl
    return opts


def kernel_call(element: str, model: str, rule, n: int = 55, kernel: str = "points"):
    """The force + tangent kernel call at ``n`` elements (a generic state), for timing.

    ``kernel='points'``: point-by-point integration, whose cost grows with
    the rule; ``'gram'``: the precomputed quadratic form (the models'
    default), whose cost does not.
    """
    from skfem_crbf.forces.kernels import internal_forces
    from skfem_crbf.scenes.paper import cantilever_model
    m = cantilever_model(element, n, model, **rule_options(rule))
    E = m.element_coordinates(m.to_ancf(deformed_state(m)))
    if kernel == "gram":
        return lambda: m.element_forces(E, tangent=True)
    return lambda: internal_forces(E, m.rules, tangent=True)


def gram_setup_time(element: str, model: str, rule, n: int = 55) -> float:
    """Seconds to integrate the Gram form of ``n`` elements (once per model, before any solve)."""
    from skfem_crbf.forces import gram
    from skfem_crbf.scenes.paper import cantilever_model
    m = cantilever_model(element, n, model, **rule_options(rule))
    E0 = m.element_coordinates(m.e0)
    t0 = time.perf_counter()
    gram.gram_form(m.rules, E0, m.form.translation)
    return time.perf_counter() - t0


def study(element: str, model: str, rule) -> dict:
    """The Table 2-5 tip deflections of one element, model and rule."""
    from skfem_crbf.scenes.paper import LARGE_LOAD, SMALL_LOAD, solve_cantilever
    _, small_table, large_table, ns = parent_of(element)
    opts = rule_options(rule)
    cells = []
    for table, load in ((small_table, SMALL_LOAD), (large_table, LARGE_LOAD)):
        for n in ns:
            r = solve_cantilever(element, n, load, model, **opts)
            cells.append({"table": table, "elements": n, "load": load, "tip_uy": r["tip_displacement"][1],
                          "paper_tip_uy": paper_value(table, element, model, n),
                          "newton_iterations": r["newton_iterations"]})
    return {"element": element, "model": model, "rule": rule_name(model, rule),
            "axial_points": rule[0], "section_points": list(rule[1]),
            "centerline_points": rule[2] if model == "ecm" else None,
            "large_cantilever_elements": ns[-1], "cells": cells, "_rule": rule}


def time_rules(rows, sweeps: int, repeats: int, n_kernel: int = 55) -> None:
    """Kernel time (smallest of the sweeps' medians) and cantilever wall time (median of one solve per sweep).

    One kernel timing and one solve per rule and sweep, so that load from
    other processes spreads over the rules instead of spoiling one.
    """
    from skfem_crbf.scenes.paper import LARGE_LOAD, solve_cantilever
    calls = [kernel_call(r["element"], r["model"], r["_rule"], n_kernel) for r in rows]
    gcalls = [kernel_call(r["element"], r["model"], r["_rule"], n_kernel, "gram") for r in rows]
    kernel, gk, setup, walls = ([[] for _ in rows] for _ in range(4))
    for _ in range(sweeps):
        for r, call, gcall, k, g, su, w in zip(rows, calls, gcalls, kernel, gk, setup, walls):
            k.append(median_time(call, repeats=repeats)["median"] / n_kernel)
            g.append(median_time(gcall, repeats=repeats)["median"] / n_kernel)
            su.append(gram_setup_time(r["element"], r["model"], r["_rule"], n_kernel))
            w.append(solve_cantilever(r["element"], r["large_cantilever_elements"], LARGE_LOAD, r["model"],
                                      **rule_options(r["_rule"]))["wall_time_s"])
        print(".", end="", flush=True, file=sys.stderr)
    for r, k, g, su, w in zip(rows, kernel, gk, setup, walls):
        r.pop("_rule")
        r.update(kernel_tangent_us_per_element=1e6 * min(k), kernel_sweep_medians_s=k,
                 gram_tangent_us_per_element=1e6 * min(g), gram_sweep_medians_s=g,
                 gram_setup_us_per_element=1e6 * min(su) / n_kernel,
                 large_cantilever_wall_s=float(np.median(w)), large_cantilever_walls_s=w)


def relative(a, b):
    return None if a is None or b is None else a / b - 1.0


def main(argv=None):
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--element", nargs="+", default=list(ELEMENTS), choices=list(ELEMENTS))
    parser.add_argument("--sweeps", type=int, default=None,
                        help="timing sweeps over all rules (default 5, --quick 1): the kernel time is the "
                             "smallest sweep median, the cantilever time the median over the sweeps")
    args = parser.parse_args(argv)
    sweeps = args.sweeps or (1 if args.quick else 5)
    repeats = 3 if args.quick else 15
    warm_up_jit()
    rows = [study(element, model, rule) for element in args.element for model in MODELS
            for rule in parent_of(element)[0][model]]
    time_rules(rows, sweeps, repeats)
    print(file=sys.stderr)
    groups = {}
    for r in rows:
        groups.setdefault((r["element"], r["model"]), []).append(r)
    for group in groups.values():
        ref = group[0]  # the default rule comes first
        for r in group:
            r["default_rule"] = ref["rule"]
            r["kernel_speedup"] = ref["kernel_tangent_us_per_element"] / r["kernel_tangent_us_per_element"]
            r["cantilever_speedup"] = ref["large_cantilever_wall_s"] / r["large_cantilever_wall_s"]
            for c, c0 in zip(r["cells"], ref["cells"]):
                c["change_vs_default"] = relative(c["tip_uy"], c0["tip_uy"])
                c["diff_vs_paper"] = relative(c["tip_uy"], c["paper_tip_uy"])

    def rel(v):
        return "-" if v is None else f"{v:+.2e}"

    emit("cost", "cost: force+tangent kernel at 55 elements, point by point ('points') and from the Gram form "
         "(the default kernel; its set-up once per model); wall time of the large cantilever at the "
         "largest mesh (median, default kernel):\n")
    emit("cost", number_table(
        ["element", "model", "rule", "us/el f+K points", "points speed-up", "us/el f+K gram",
         "gram set-up us/el", "cantilever [ms]", "solve speed-up", "max |change| small", "max |change| large"],
        [[r["element"], r["model"], r["rule"] + (" (default)" if r["rule"] == r["default_rule"] else ""),
          r["kernel_tangent_us_per_element"], r["kernel_speedup"], r["gram_tangent_us_per_element"],
          r["gram_setup_us_per_element"], 1e3 * r["large_cantilever_wall_s"], r["cantilever_speedup"],
          f"{max(abs(c['change_vs_default']) for c in r['cells'][:2]):.1e}",
          f"{max(abs(c['change_vs_default']) for c in r['cells'][2:]):.1e}"] for r in rows]))
    emit("cells", "\ntip u_y per cell: relative change against the default rule / relative difference "
         "to the paper (cell = table:elements; tables 2, 3 small load, 4, 5 large load):\n")
    groups = {}
    for r in rows:
        groups.setdefault(element_spec(r["element"]).parent, []).append(r)
    for parent, rs in groups.items():
        labels = [f"{c['table'][-1]}:{c['elements']}" for c in rs[0]["cells"]]
        emit("cells", number_table(["element", "model", "rule"] + [f"{lab} vs default / vs paper" for lab in labels],
                                   [[r["element"], r["model"], r["rule"]]
                                    + [f"{rel(c['change_vs_default'])} / {rel(c['diff_vs_paper'])}"
                                       for c in r["cells"]] for r in rs]) + "\n")
    write_json(args.json, {"repeats": repeats, "sweeps": sweeps, "results": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
