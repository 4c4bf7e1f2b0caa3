"""The compiled generalized-alpha step against the NumPy path (issue 15, item 1), printed, not tested.

    python -m benchmarks.compiled_step [--json FILE] [--quick] [--repeats 3]

For every element on the thin pendulum (55 elements, h = 5 ms, 2 s: the
issue's acceptance case, and 5 elements for the fixed per-step cost), the
spin-up (8 ANCF24 and 8 CRBF18, 1 ms, 10 s), the flying spaghetti (16
ANCF24 and 16 CRBF18, 10 ms, 15 s: a dead moment and force, time-scaled)
and the double pendulum (8 ANCF24 per member, 2 ms, 2 s): wall time of ``simulate`` with
``compiled=False`` and ``compiled=True`` (the default), best of
``--repeats`` runs taken alternately, the step, Newton-iteration and
factorisation counts of both (they must agree), the largest difference of
the recorded histories between the two paths, and the speed-up.

Then the kept iteration matrix turned with the nodes
(:mod:`skfem_crbf.solvers.rotated_matrix`) against the plain kept matrix
(``turn_matrix=False``), on the scenes where it applies (ANCF24 and
LINBEAM18 meshes): compiled wall time and counts; and on the thin
pendulum (55 ANCF24, the NumPy path's states after 10, 30 and 50 steps)
the spectral radius of ``S_f^-1 (S - S_f)``, the error of a matrix
factorised one or three steps before, plain and turned.
"""
from __future__ import annotations

import time

import numpy as np

from benchmarks.kernels import common_arguments, emit, example, number_table, write_json


def pendulum_case(element: str, n: int, h: float, t_end: float = 2.0, preset: str = "thin"):
    from skfem_crbf.scenes.paper import run_pendulum

    def run(compiled: bool, **options):
        return run_pendulum(element, n, preset, t_end=t_end, h=h, compiled=compiled, rotation_warning=False,
                            **options)[1]
    return f"{preset} pendulum, {n} {element}, {1e3 * h:g} ms, {t_end:g} s", run


def spin_up_case(element: str, t_end: float):
    su = example("spin_up")
    integration = "selective" if element in ("linbeam18", "crbf12") else "full"

    def run(compiled: bool, **options):
        return su.spin_up(element, 8, 1e-3, 4.0, t_end, integration=integration, compiled=compiled, **options)
    return f"spin-up, 8 {element}, 1 ms, {t_end:g} s", run


def spaghetti_case(element: str):
    fs = example("flying_spaghetti")

    def run(compiled: bool, **options):
        return fs.flying_spaghetti(element, 16, 0.01, t_end=15.0, compiled=compiled, **options)[1]
    return f"flying spaghetti, 16 {element}, 10 ms, 15 s", run


def double_pendulum_case():
    dp = example("double_pendulum")

    def run(compiled: bool):
        return dp.double_pendulum("ancf24", 8, 2e-3, 2.0, compiled=compiled)[1]
    return "double pendulum, 2 x 8 ancf24, 2 ms, 2 s", run


def measure(run, repeats: int) -> dict:
    run(False), run(True)  # compile / load the kernels, warm the caches
    best = {False: None, True: None}
    results = {}
    for _ in range(repeats):
        for compiled in (False, True):
            t0 = time.perf_counter()
            r = run(compiled)
            wall = time.perf_counter() - t0
            if best[compiled] is None or wall < best[compiled]:
                best[compiled] = wall
            results[compiled] = r
    a, b = results[False], results[True]
    diff = max(float(np.abs(a.history[k] - b.history[k]).max()) for k in a.history)
    counts = {k: (a.stats[k], b.stats[k]) for k in ("steps", "newton_iterations", "factorizations")}
    return {"numpy_s": best[False], "compiled_s": best[True], "speedup": best[False] / best[True],
            "history_difference": diff, "counts": counts, "same_counts": all(x == y for x, y in counts.values())}


def measure_turned(run, repeats: int) -> dict:
    """Compiled wall time (best of ``repeats``, taken alternately) and counts, plain and turned kept matrix."""
    run(True, turn_matrix=False), run(True)
    best, stats = {False: None, True: None}, {}
    for _ in range(repeats):
        for turn in (False, True):
            t0 = time.perf_counter()
            r = run(True, turn_matrix=turn)
            wall = time.perf_counter() - t0
            best[turn] = wall if best[turn] is None else min(best[turn], wall)
            stats[turn] = {k: r.stats[k] for k in ("steps", "newton_iterations", "factorizations")}
    return {"plain_s": best[False], "turned_s": best[True], "plain": stats[False], "turned": stats[True]}


def matrix_radii(steps=(10, 30, 50), lags=(1, 3)) -> list:
    """Spectral radius of ``S_f^-1 (S - S_f)`` on the thin pendulum (55 ANCF24, h = 5 ms), plain and turned."""
    from skfem_crbf.model.linalg import band_to_dense
    from skfem_crbf.scenes.paper import pendulum_system
    from skfem_crbf.solvers.genalpha import GeneralizedAlpha
    from skfem_crbf.solvers.rotated_matrix import node_rotations, vector_groups
    s = pendulum_system("ancf24", 55, "thin")
    q0, v0 = s.initial_state(None, None)
    h = 5e-3
    ig = GeneralizedAlpha(s, q0, v0, h=h, compiled=False)
    c = (1.0 - ig.af) / (1.0 - ig.am)
    bp, gp = h * h * ig.beta * c, h * ig.gamma * c
    states = []
    for _ in range(max(steps) + max(lags) + 1):
        ig.advance(ig.t + h)
        states.append((ig.q.copy(), ig.v.copy(), ig.qdd.copy(), ig.t))
    gradients, free, node, _ = vector_groups(s.model.layout, s.reduced)

    def matrix(k):
        q, v, qdd, t = states[k]
        return band_to_dense(s.residual(q, v, qdd, t, tangent=True, beta_p=bp, gamma_p=gp)[1], s.assembler.kl,
                             s.assembler.ku)

    def radius(Sf, S):
        return float(np.abs(np.linalg.eigvals(np.linalg.solve(Sf, S - Sf))).max())

    rows = []
    for k in steps:
        Sf = matrix(k)
        for lag in lags:
            S = matrix(k + lag)
            R = np.zeros((s.model.layout.nnodes, 3, 3))
            node_rotations(gradients, s.full(states[k][0], None, states[k][3]),
                           s.full(states[k + lag][0], None, states[k + lag][3]), R)
            T = np.zeros_like(Sf)
            for g, nd in zip(free, node):
                T[np.ix_(g, g)] = R[nd]
            rows.append({"step": k, "lag": lag, "plain": radius(Sf, S), "turned": radius(T @ Sf @ T.T, S)})
    return rows


def main(argv=None) -> dict:
    ap = common_arguments(__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per path (best kept; --quick: 1)")
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    cases = [pendulum_case(e, 55, 5e-3) for e in ("ancf24", "crbf18", "crbf14", "linbeam18", "crbf12")]
    cases += [pendulum_case("ancf24", 5, 5e-3), spin_up_case("ancf24", 10.0), spin_up_case("crbf18", 10.0),
              spaghetti_case("ancf24"), spaghetti_case("crbf18"), double_pendulum_case()]
    rows, out = [], {}
    for name, run in cases:
        res = measure(run, repeats)
        out[name] = res
        steps, its, facs = res["counts"]["steps"], res["counts"]["newton_iterations"], res["counts"]["factorizations"]
        rows.append([name, res["numpy_s"], res["compiled_s"], f"{res['speedup']:.2f}x",
                     f"{steps[1]} / {its[1]} / {facs[1]}", "yes" if res["same_counts"] else "NO",
                     f"{res['history_difference']:.1e}"])
        print(f"{name}: {res['numpy_s']:.3f} s -> {res['compiled_s']:.3f} s", flush=True)
    emit("compiled", "wall time of simulate (build excluded, sensors included), best of "
         f"{repeats}; counts steps / Newton iterations / factorisations of the compiled run; "
         "'same' whether both paths made the same counts; largest difference of any recorded column:\n")
    emit("compiled", number_table(["scene", "NumPy [s]", "compiled [s]", "speed-up", "counts", "same",
                                   "max difference"], rows))
    turned_cases = [pendulum_case(e, 55, 5e-3) for e in ("ancf24", "linbeam18")]
    turned_cases += [pendulum_case("ancf24", 5, 5e-3), spin_up_case("ancf24", 10.0), spaghetti_case("ancf24")]
    # where turning loses: a stiff, mass-dominated beam at a short step (see the page)
    turned_cases += [pendulum_case("ancf24", 5, 2e-3, preset="thick"), pendulum_case("ancf24", 5, 1e-2, preset="thick")]
    turned, trows = {}, []
    for name, run in turned_cases:
        res = turned[name] = measure_turned(run, repeats)
        fmt = lambda c: f"{c['steps']} / {c['newton_iterations']} / {c['factorizations']}"  # noqa: E731
        trows.append([name, res["plain_s"], res["turned_s"], f"{res['plain_s'] / res['turned_s']:.2f}x",
                      fmt(res["plain"]), fmt(res["turned"])])
        print(f"{name}: plain {res['plain_s']:.3f} s, turned {res['turned_s']:.3f} s", flush=True)
    emit("turned", f"compiled wall time of simulate, best of {repeats}; counts steps / Newton iterations / "
         "factorisations:\n")
    emit("turned", number_table(["scene", "plain kept matrix [s]", "turned [s]", "speed-up", "counts plain",
                                 "counts turned"], trows))
    radii = matrix_radii()
    emit("radii", number_table(["after step", "steps since the factorisation", "plain", "turned"],
                               [[r["step"], r["lag"], r["plain"], r["turned"]] for r in radii]))
    write_json(args.json, {"cases": out, "repeats": repeats, "turned": turned, "radii": radii})
    return out


if __name__ == "__main__":
    main()
