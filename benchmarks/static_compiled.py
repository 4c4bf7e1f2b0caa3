"""The compiled static Newton iterations against the NumPy path, printed, not tested.

    python -m benchmarks.static_compiled [--json FILE] [--repeats 15] [--elements 8 40]

The paper's cantilever (``solve_cantilever``'s model, clamped at x = 0, the
tip load along -y) for every element, GCM and ECM, the small and the large
load: the time of ``solve_static`` with ``compiled=False`` and with the
default compiled path, each the best of ``--repeats`` solves taken
alternately (CPU time of this process, ``time.process_time``, so that load
from other processes counts less), the Newton iterations of both (they must
agree) and the largest difference of the solutions.  The model set-up is
not timed (``setup_time_s`` of ``solve_cantilever`` is the same for both).
"""
from __future__ import annotations

import time

import numpy as np

from benchmarks.kernels import common_arguments, emit, number_table, write_json


def cases(elements):
    from skfem_crbf.elements.registry import ELEMENTS
    from skfem_crbf.scenes.paper import LARGE_LOAD, SMALL_LOAD
    for n in elements:
        for element in ELEMENTS:
            for model in ("gcm", "ecm"):
                for name, load in (("small", SMALL_LOAD), ("large", LARGE_LOAD)):
                    yield element, model, n, name, load


def measure(element, model, n, load, repeats):
    from skfem_crbf.forces.loads import point_load
    from skfem_crbf.scenes.paper import cantilever_model
    from skfem_crbf.solvers.static import solve_static
    m = cantilever_model(element, n, model, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    fixed = m.clamp(lambda x: np.isclose(x[0], 0.0))
    loads = point_load(m, m.beam.nnodes - 1, (0.0, -load, 0.0))
    times = {False: [], True: []}
    out = {}
    for _ in range(repeats + 1):  # the first round is not timed (first calls)
        for compiled in (False, True):
            t0 = time.process_time()
            out[compiled] = solve_static(m, loads, fixed, compiled=compiled)
            times[compiled].append(time.process_time() - t0)
    a, b = out[False], out[True]
    return {"numpy_s": min(times[False][1:]), "compiled_s": min(times[True][1:]),
            "iterations": [a.newton_iterations, b.newton_iterations], "stable": [a.stable, b.stable],
            "max_diff": float(np.abs(a.p - b.p).max())}


def main(argv=None):
    ap = common_arguments(__doc__)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--elements", type=int, nargs="+", default=[8, 40])
    args = ap.parse_args(argv)
    if args.quick:
        args.repeats, args.elements = 3, [4]
    rows, records = [], []
    for element, model, n, name, load in cases(args.elements):
        r = measure(element, model, n, load, args.repeats)
        r.update(element=element, model=model, elements=n, load=name)
        records.append(r)
        rows.append([element, model.upper(), n, name, 1e3 * r["numpy_s"], 1e3 * r["compiled_s"],
                     r["numpy_s"] / r["compiled_s"], "/".join(map(str, r["iterations"])),
                     "yes" if r["stable"][0] else "no", f"{r['max_diff']:.1e}"])
    emit("static_compiled", number_table(["element", "model", "n", "load", "NumPy [ms]", "compiled [ms]",
                                          "speed-up", "Newton it.", "stable", "max |dp|"], rows))
    x = np.array([r["numpy_s"] / r["compiled_s"] for r in records])
    emit("static_compiled", f"speed-up: median {np.median(x):.2f}x, range {x.min():.2f}-{x.max():.2f}x")
    write_json(args.json, {"cases": records})


if __name__ == "__main__":
    main()
