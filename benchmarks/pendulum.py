"""Wall time of the thin and thick pendulum (2 s) at 1 % accuracy, and the growth of the cost per step.

Part 1, time to accuracy.  For each preset (``thin``, ``thick``), mesh
size (5, 25, 55 elements) and element type, the pendulum is integrated
over 2 s with generalized-alpha (``rho_inf`` 0.8) at h = 10, 5, 2 and 1 ms
and the NRMSE of the tip-X history against the converged reference
(``skfem_crbf.studies.dynamics.REFERENCE``: ANCF24, 55 elements,
generalized-alpha, h = 2 ms) is computed.  The setting that reaches NRMSE
< 1 % in the shortest wall time is chosen; where no step size reaches
1 % the mesh is not converged in space and its h = 2 ms run is reported,
marked ``spatial error above 1 %``.  The chosen setting is then timed in
fresh runs (median of 3).  VODE Adams (rtol 1e-6) is timed at 5 elements
for comparison.

Part 2, cost growth.  The time per step of 0.1 s runs of the thin
pendulum (h = 2 ms) at 25, 50, 100, 200 and 400 elements for ANCF24,
CRBF18, LINBEAM18 and CRBF12, and its log-log slope from the first to the
last mesh (issue target: at most 1.15).

*wall* is what ``run_pendulum`` takes (building the system + integration,
what a user waits for); *integration* is ``result.wall_time_s`` alone.
The numba kernels are compiled before anything is timed.

Run from the repository root::

    python -m benchmarks.pendulum [--json FILE] [--quick] [--preset thin thick] [--element ancf24 ...]
    python -m benchmarks.pendulum --profile ancf24:55:thin:5     # where the time of one run goes
"""
from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from .kernels import ELEMENTS, common_arguments, emit, growth, number_table, warm_up_jit, write_json

PRESETS = ("thin", "thick")
MESHES = (5, 25, 55)
STEPS_MS = (10.0, 5.0, 2.0, 1.0)
RHO_INF = 0.8
NRMSE_TARGET = 0.01
FALLBACK_STEP_MS = 2.0
ADAMS_OPTIONS = {"rtol": 1e-6}
ADAMS_MESH = 5
SCALING_ELEMENTS = ("ancf24", "crbf18", "linbeam18", "crbf12")
SCALING_MESHES = (25, 50, 100, 200, 400)
SCALING_T_END = 0.1
SCALING_STEP_MS = 2.0
SLOPE_TARGET = 1.15
#: the issue's wall-time targets on the thin pendulum at 55 elements (s): ANCF24, every element
WALL_TARGET_ANCF24_S = 2.0
WALL_TARGET_ALL_S = 3.0
T_END = 2.0
DT_OUT = 0.01
SPATIAL = "spatial error above 1 %"


def timed_run(element: str, n: int, preset: str, t_end: float, integrator: str, **options) -> dict:
    """One pendulum run: wall time (build + integration), integration time, stats, tip-X history.

    A failed integration is a result too (``completed`` False).  The
    element-rotation warnings of coarse meshes are counted, not printed.
    """
    from skfem_crbf.scenes.paper import run_pendulum
    from skfem_crbf.solvers.dynamic import IntegrationError
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        t0 = time.perf_counter()
        try:
            _, res = run_pendulum(element, n, preset, t_end=t_end, dt_out=DT_OUT, integrator=integrator,
                                  **options)
        except IntegrationError as exc:
            res = exc.result
        wall = time.perf_counter() - t0
    print(".", end="", flush=True, file=sys.stderr)
    return {"wall_time_s": wall, "integration_time_s": res.wall_time_s, "completed": bool(res.completed),
            "message": res.message, "stats": dict(res.stats),
            "warnings": [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)],
            "tip_x": np.asarray(res.history.get("tip_x", []))}


def sweeps(settings, repeats: int) -> list:
    """Time every setting ``(args, options)`` of ``timed_run`` ``repeats`` times, one run per setting and sweep.

    Sweeping over all settings (instead of repeating one setting back to
    back) spreads load from other processes over the cells.  Returns, per
    setting, the last run with the median (and all) wall and integration
    times.
    """
    runs = [[] for _ in settings]
    for _ in range(max(repeats, 1)):
        for (args, options), out in zip(settings, runs):
            out.append(timed_run(*args, **options))
    summary = []
    for rs in runs:
        out = {k: v for k, v in rs[-1].items() if k not in ("wall_time_s", "integration_time_s")}
        for key in ("wall_time_s", "integration_time_s"):
            out[key] = float(np.median([r[key] for r in rs]))
            out[key.replace("_s", "_runs_s")] = [r[key] for r in rs]
        summary.append(out)
    return summary


def error_of(run: dict, ref_tip_x: np.ndarray) -> float:
    """Tip-X NRMSE of a run against the reference (infinite for a failed run)."""
    from skfem_crbf.studies.cases import nrmse
    return nrmse(run["tip_x"], ref_tip_x) if run["completed"] else float("inf")


def public(run: dict) -> dict:
    """A run without its history (for the JSON file)."""
    return {k: v for k, v in run.items() if k != "tip_x"}


def screen(preset: str, element: str, n: int, ref_tip_x, steps_ms) -> dict:
    """One run per step size; the fastest below the NRMSE target (or the fallback step)."""
    candidates = []
    for h_ms in steps_ms:
        run = timed_run(element, n, preset, T_END, "genalpha", h=h_ms * 1e-3, rho_inf=RHO_INF)
        candidates.append({"h_ms": h_ms, "nrmse_tip_x": error_of(run, ref_tip_x), **public(run)})
    good = [c for c in candidates if c["nrmse_tip_x"] < NRMSE_TARGET]
    if good:
        pick, status = min(good, key=lambda c: c["wall_time_s"]), f"NRMSE < {100 * NRMSE_TARGET:g} %"
    else:
        pick = next((c for c in candidates if c["h_ms"] == FALLBACK_STEP_MS), candidates[-1])
        status = SPATIAL
    return {"preset": preset, "element": element, "elements": n, "integrator": "genalpha",
            "h_ms": pick["h_ms"], "rho_inf": RHO_INF, "status": status, "meets_nrmse": bool(good),
            "best_nrmse_tip_x": min(c["nrmse_tip_x"] for c in candidates), "screening": pick,
            "candidates": candidates}


def time_chosen(cells, repeats: int) -> list:
    """Fresh timed runs (sweeps) of each cell's chosen setting; ``repeats`` 1 keeps the screening run.

    The runs are deterministic, so the NRMSE is the screening run's.
    """
    if repeats <= 1:
        runs = [cell["screening"] for cell in cells]
    else:
        runs = sweeps([((c["element"], c["elements"], c["preset"], T_END, "genalpha"),
                        {"h": c["h_ms"] * 1e-3, "rho_inf": RHO_INF}) for c in cells], repeats)
    return [{**{k: v for k, v in cell.items() if k != "screening"}, "repeats": max(repeats, 1),
             **public(run), "nrmse_tip_x": cell["screening"]["nrmse_tip_x"]} for cell, run in zip(cells, runs)]


def adams_rows(presets, elements, refs, repeats: int) -> list:
    """VODE Adams at ADAMS_MESH elements, for comparison."""
    cells = [(preset, element) for preset in presets for element in elements]
    runs = sweeps([((element, ADAMS_MESH, preset, T_END, "adams"), ADAMS_OPTIONS) for preset, element in cells],
                  repeats)
    return [{"preset": preset, "element": element, "elements": ADAMS_MESH, "integrator": "adams",
             **ADAMS_OPTIONS, "nrmse_tip_x": error_of(run, refs[preset]), "repeats": max(repeats, 1),
             **public(run)} for (preset, element), run in zip(cells, runs)]


def scaling_rows(elements, meshes, repeats: int) -> list:
    """Time per step (and per Newton iteration) of short thin-pendulum runs."""
    cells = [(element, n) for element in elements for n in meshes]
    runs = sweeps([((element, n, "thin", SCALING_T_END, "genalpha"),
                    {"h": SCALING_STEP_MS * 1e-3, "rho_inf": RHO_INF}) for element, n in cells], repeats)
    rows = []
    for (element, n), run in zip(cells, runs):
        st = run["stats"]  # the runs are deterministic: equal stats in every repeat
        rows.append({"element": element, "elements": n, "t_end": SCALING_T_END, "h_ms": SCALING_STEP_MS,
                     "time_per_step_s": run["integration_time_s"] / st["steps"],
                     "time_per_step_runs_s": [t / st["steps"] for t in run["integration_time_runs_s"]],
                     "time_per_iteration_s": run["integration_time_s"] / st["newton_iterations"],
                     "iterations_per_step": st["newton_iterations"] / st["steps"], "stats": st,
                     "completed": run["completed"], "repeats": max(repeats, 1)})
    return rows


def warm_up(elements) -> None:
    """Compile every kernel a pendulum run calls (force, tangent, rotation maps, Adams)."""
    warm_up_jit()
    for element in elements:
        timed_run(element, 2, "thin", 0.02, "genalpha", h=1e-2)
    timed_run(elements[0], 2, "thin", 0.02, "adams")


def cell_status(r: dict) -> str:
    return r["status"] if r["meets_nrmse"] else f"{r['status']} (best {100 * r['best_nrmse_tip_x']:.2f} %)"


def print_tables(chosen, adams, scaling, slopes, steps_ms) -> list:
    emit("accuracy", f"\npendulum, {T_END:g} s, tip-X NRMSE against the reference; generalized-alpha (rho_inf "
          f"{RHO_INF}) at the step that reaches NRMSE < {100 * NRMSE_TARGET:g} % fastest (or h = "
          f"{FALLBACK_STEP_MS:g} ms where no step does); wall = build + integration, median of "
          f"{chosen[0]['repeats'] if chosen else 0} runs:\n")
    emit("accuracy", number_table(
        ["preset", "element", "n", "h [ms]", "NRMSE tip_x [%]", "wall [s]", "integration [s]", "steps",
         "rejected", "Newton it.", "factorizations", "status"],
        [[r["preset"], r["element"], r["elements"], r["h_ms"], 100 * r["nrmse_tip_x"], r["wall_time_s"],
          r["integration_time_s"], r["stats"]["steps"], r["stats"]["rejected_steps"],
          r["stats"]["newton_iterations"], r["stats"]["factorizations"], cell_status(r)] for r in chosen]))
    emit("accuracy", "\nall generalized-alpha settings (one run each): NRMSE tip_x [%] / wall [s]:\n")
    emit("accuracy", number_table(["preset", "element", "n"] + [f"h = {h:g} ms" for h in steps_ms],
                       [[r["preset"], r["element"], r["elements"]]
                        + [f"{100 * c['nrmse_tip_x']:.3f} / {c['wall_time_s']:.3f}"
                           + ("" if c["completed"] else " (failed)") for c in r["candidates"]]
                        for r in chosen]))
    if adams:
        by_cell = {(r["preset"], r["element"], r["elements"]): r for r in chosen}
        emit("adams", f"\nVODE Adams (rtol {ADAMS_OPTIONS['rtol']:g}) at {ADAMS_MESH} elements, median of "
              f"{adams[0]['repeats']} runs, against the chosen generalized-alpha setting:\n")
        rows = []
        for r in adams:
            ga = by_cell.get((r["preset"], r["element"], r["elements"]))
            rows.append([r["preset"], r["element"], r["elements"], 100 * r["nrmse_tip_x"], r["wall_time_s"],
                         r["stats"]["steps"], r["stats"]["force_evaluations"],
                         "-" if ga is None else ga["wall_time_s"],
                         "-" if ga is None else r["wall_time_s"] / ga["wall_time_s"]])
        emit("adams", number_table(["preset", "element", "n", "NRMSE tip_x [%]", "wall [s]", "steps", "force evals",
                            "gen-alpha wall [s]", "Adams / gen-alpha"], rows))
    if scaling:
        emit("scaling", f"\ncost per step, thin pendulum, {SCALING_T_END:g} s at h = {SCALING_STEP_MS:g} ms "
              f"(integration time / steps, median of {scaling[0]['repeats']} runs):\n")
        emit("scaling", number_table(["element", "n", "ms / step", "Newton it. / step", "us / Newton it.",
                            "factorizations"],
                           [[r["element"], r["elements"], 1e3 * r["time_per_step_s"], r["iterations_per_step"],
                            1e6 * r["time_per_iteration_s"], r["stats"]["factorizations"]] for r in scaling]))
        emit("scaling", f"\nlog-log slope of the time per step (1 = linear; target <= {SLOPE_TARGET}):\n")
        emit("scaling", number_table(["element", "from", "to", "slope per step", "slope per Newton it.", "target met"],
                           [[s["element"], s["from"], s["to"], s["slope_per_step"], s["slope_per_iteration"],
                             "yes" if s["slope_per_step"] <= SLOPE_TARGET else "NO"] for s in slopes]))
    return targets(chosen, slopes)


def targets(chosen, slopes) -> list:
    """The issue's pendulum targets, judged on this run."""
    out = []
    thin55 = [r for r in chosen if r["preset"] == "thin" and r["elements"] == 55]
    anc = [r for r in thin55 if r["element"] == "ancf24"]
    if anc:
        r = anc[0]
        out.append({"target": f"thin, 55 ANCF24, NRMSE < {100 * NRMSE_TARGET:g} %: wall < {WALL_TARGET_ANCF24_S:g} s",
                    "measured": f"{r['wall_time_s']:.3f} s at h = {r['h_ms']:g} ms, NRMSE "
                                f"{100 * r['nrmse_tip_x']:.3f} %",
                    "met": bool(r["meets_nrmse"] and r["wall_time_s"] < WALL_TARGET_ANCF24_S)})
    if thin55:
        worst = max(thin55, key=lambda r: r["wall_time_s"])
        out.append({"target": f"thin, every element at 55: wall < {WALL_TARGET_ALL_S:g} s",
                    "measured": f"slowest {worst['element']} {worst['wall_time_s']:.3f} s; "
                                f"{sum(not r['meets_nrmse'] for r in thin55)} of {len(thin55)} above {100 * NRMSE_TARGET:g} % NRMSE",
                    "met": bool(worst["wall_time_s"] < WALL_TARGET_ALL_S)})
    if slopes:
        worst = max(slopes, key=lambda s: s["slope_per_step"])
        out.append({"target": f"time per step, slope {slopes[0]['from']} -> {slopes[0]['to']} <= {SLOPE_TARGET}",
                    "measured": f"largest {worst['element']} {worst['slope_per_step']:.3f}",
                    "met": bool(worst["slope_per_step"] <= SLOPE_TARGET)})
    if out:
        emit("targets", "\nissue targets:\n")
        emit("targets", number_table(["target", "measured", "met"],
                           [[t["target"], t["measured"], "yes" if t["met"] else "NO"] for t in out]))
    return out


def profile(spec: str, top: int = 12) -> dict:
    """cProfile one run ``ELEMENT:N:PRESET:H_MS`` (2 s, generalized-alpha); print the functions by own time.

    The run takes the NumPy reference path (``compiled=False``): the
    compiled step is one call per block of output intervals, which a profile cannot
    split; docs/compiled_step.md times the two paths against each other.
    """
    import cProfile
    import pstats
    element, n, preset, h_ms = spec.split(":")
    warm_up([element])
    prof = cProfile.Profile()
    prof.enable()
    run = timed_run(element, int(n), preset, T_END, "genalpha", h=float(h_ms) * 1e-3, rho_inf=RHO_INF,
                    compiled=False)
    prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values())
    rows = sorted(((v[2], v[3], v[1], f"{k[0].split('/')[-1]}:{k[1]}({k[2]})") for k, v in stats.stats.items()),
                  reverse=True)[:top]
    emit("profile", f"\nprofile of {element}, {n} elements, {preset}, h = {h_ms} ms, NumPy path: wall {run['wall_time_s']:.3f} s "
          f"(under cProfile), {run['stats']}; functions by own time:\n")
    emit("profile", number_table(["function", "calls", "own [s]", "own [%]", "incl. [s]"],
                       [[name, calls, own, 100 * own / total, incl] for own, incl, calls, name in rows]))
    return {"case": spec, "wall_time_s": run["wall_time_s"], "stats": run["stats"], "total_own_s": total,
            "functions": [{"function": name, "calls": calls, "own_s": own, "inclusive_s": incl}
                          for own, incl, calls, name in rows]}


def main(argv=None):
    from skfem_crbf.studies.dynamics import REFERENCE, reference
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--preset", nargs="+", default=list(PRESETS), choices=list(PRESETS))
    parser.add_argument("--element", nargs="+", default=list(ELEMENTS), choices=list(ELEMENTS),
                        help="element types of part 1 (part 2 uses the ones of these among "
                             + ", ".join(SCALING_ELEMENTS) + ")")
    parser.add_argument("--meshes", type=int, nargs="+", default=list(MESHES), help="part 1 mesh sizes")
    parser.add_argument("--steps-ms", type=float, nargs="+", default=list(STEPS_MS),
                        help="generalized-alpha step sizes to screen (ms)")
    parser.add_argument("--scaling-meshes", type=int, nargs="*", default=list(SCALING_MESHES),
                        help="part 2 mesh sizes (none: skip part 2)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timed runs of each chosen setting (default 3, --quick 1: the screening run)")
    parser.add_argument("--no-adams", action="store_true", help="skip the Adams comparison")
    parser.add_argument("--cache", metavar="DIR", default=None,
                        help="cache the reference runs here (default: compute them in this process)")
    parser.add_argument("--profile", metavar="ELEMENT:N:PRESET:H_MS",
                        help="only profile one run (e.g. ancf24:55:thin:5) and print where the time goes")
    args = parser.parse_args(argv)
    if args.profile:
        write_json(args.json, {"profile": profile(args.profile)})
        return 0
    repeats = args.repeats or (1 if args.quick else 3)
    scaling_elements = [e for e in SCALING_ELEMENTS if e in args.element]
    warm_up(args.element)
    refs, info, cells = {}, {}, []
    for preset in args.preset:
        ref = reference(preset, args.cache, T_END)
        info[preset] = {"case": ref["case"], "wall_time_s": ref["wall_time_s"], "stats": ref["stats"]}
        refs[preset] = np.asarray(ref["history"]["tip_x"])
        cells += [screen(preset, element, n, refs[preset], args.steps_ms)
                  for n in args.meshes for element in args.element]
    chosen = time_chosen(cells, repeats)
    adams = [] if args.no_adams else adams_rows(args.preset, args.element, refs, repeats)
    scaling = scaling_rows(scaling_elements, args.scaling_meshes, repeats)
    slopes = []
    ns = sorted(set(args.scaling_meshes))
    if len(ns) > 1:
        for element in scaling_elements:
            sel = {r["elements"]: r for r in scaling if r["element"] == element}
            slopes.append({"element": element, "from": ns[0], "to": ns[-1],
                           "slope_per_step": growth(ns, [sel[k]["time_per_step_s"] for k in ns]),
                           "slope_per_iteration": growth(ns, [sel[k]["time_per_iteration_s"] for k in ns])})
    print(file=sys.stderr)
    emit("accuracy", f"reference: {REFERENCE} (with rho_inf {RHO_INF}, the h = 2 ms ANCF24 55 cell is this run "
          "itself: NRMSE 0 by construction; its h = 1 ms cell estimates the reference's time-step error)")
    results = print_tables(chosen, adams, scaling, slopes, args.steps_ms)
    write_json(args.json, {"t_end": T_END, "dt_out": DT_OUT, "rho_inf": RHO_INF, "nrmse_target": NRMSE_TARGET,
                           "steps_ms": args.steps_ms, "fallback_step_ms": FALLBACK_STEP_MS,
                           "adams_options": ADAMS_OPTIONS, "adams_mesh": ADAMS_MESH, "scaling_t_end": SCALING_T_END,
                           "scaling_step_ms": SCALING_STEP_MS, "slope_target": SLOPE_TARGET,
                           "wall_targets_s": {"ancf24": WALL_TARGET_ANCF24_S, "all": WALL_TARGET_ALL_S},
                           "reference_case": REFERENCE, "repeats": repeats, "reference": info, "time_to_accuracy": chosen, "adams": adams,
                           "scaling": scaling, "slopes": slopes, "targets": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
