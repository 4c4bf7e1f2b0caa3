"""Side-by-side peer runs: the thin and thick pendulum and the large cantilever in Exudyn and in skfem-crbf.

Exudyn (https://github.com/jgerstmayr/EXUDYN, ``pip install exudyn`` or
``pip install -e .[bench]``) is a compiled (C++) multibody code.  This
script builds the paper's scenes in it with its 3D geometrically exact beam
``ge3d``, its 3D ANCF cable ``cable3d`` and their planar versions ``ge2d``
and ``cable2d`` (``benchmarks.peer_scenes``), and runs them next to ours
(``skfem_crbf.scenes.paper``) in one process, the two codes' runs
alternating, so that load from other processes spreads over both:

* pendulum (``thin`` and ``thick``, 2 s): generalized-alpha with spectral
  radius 0.8 in both codes at every step of ``--steps`` (10, 5, 2 ms);
  timed is ``mbs.SolveDynamic`` (Exudyn) and ``simulate`` (ours), never the
  model set-up; best of ``--pendulum-repeats`` sweeps (4);
* the large cantilever (62.5 MN tip load, static): timed is
  ``mbs.SolveStatic`` (Exudyn) and ``solve_time_s`` of ``solve_cantilever``
  (ours), best of ``--repeats`` sweeps (5) after an untimed one.

Ours runs every element (ANCF24, ANCF/CRBF18, ANCF/CRBF14, LINBEAM18,
CRBF12) with either integration option (``full``, ``selective``) and
either elastic model (GCM, ECM): a *configuration*.  Each configuration,
and each Exudyn element, runs as a *stream* per time step on ever finer
meshes (:class:`benchmarks.peer_analysis.Stream`); a stream stops where no
finer mesh can be its cheapest run below a threshold.  The advisor
(``skfem_crbf.studies.advisor.advise``) is asked for its pick at every
scene, model and threshold, and the pick is timed like every other run.

A run's error is its NRMSE of tip X (pendulum) or relative error of the tip
u_y (cantilever) against a yardstick: our converged solution of each model
(``ours-gcm``, ``ours-ecm``: ANCF24, 55 elements, h = 2 ms; the cantilever
160 elements), Exudyn's finest ``ge3d`` run (128 elements at the smallest
step; the cantilever 512), or *own*: each run against its own code's
converged solution of its own model.  At each threshold (1 %,
0.1 %) the tables give, for every configuration of ours, its cheapest run
whose own error is below it and its time over the cheapest such run of each
Exudyn element, and say which of ours wins and whether it meets issue 15's
targets (:data:`TARGETS`).  Both codes keep their default Newton settings; a
tolerance check reruns the winning pairs with looser ones, and a modelling
check reruns the thick pendulum with a stiffer material (its large axial
strains are where the codes' material laws part).

Run from the repository root::

    python -m benchmarks.exudyn_peer [--json FILE] [--quick] [--scenes thin thick cantilever]

About 7 minutes on the 2-core machine (``--quick``: about a minute).
"""
from __future__ import annotations

import time

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS, element_spec
from skfem_crbf.forces.integration import INTEGRATIONS

from .kernels import common_arguments, emit, number_table, warm_up_jit, write_json
from .peer_analysis import (FLOOR_GAIN, KINDS, MODELS, TARGETS, THRESHOLDS, add_errors, equal_accuracy, label,
                            own_yardstick, ratio_cell, ratio_rows, scale_times, screen, step_streams, sweeps,
                            winner_text, with_setup)
from .peer_scenes import (DT_OUT, RHO_INF, SHEAR_FACTOR, T_END, TOLERANCES, advisor_picks, exudyn,
                          exudyn_cantilever, exudyn_pendulum, modelling_check, our_reference, ours_cantilever,
                          ours_pendulum, tolerance_check)

#: meshes of our streams by parent element and option, coarse to fine (a stream stops early, see Stream)
COUNTS = {("ancf24", "full"): (5, 8, 10, 12, 15, 20, 25, 30),
          ("ancf24", "selective"): (3, 4, 5, 6, 8, 10, 12, 15, 20, 25),
          ("linbeam18", "full"): (15, 35, 65, 95, 130, 180),
          ("linbeam18", "selective"): (5, 8, 10, 15, 20, 25, 35, 50, 70)}
QUICK_COUNTS = {("ancf24", "full"): (8,), ("ancf24", "selective"): (4, 8),
                ("linbeam18", "full"): (20,), ("linbeam18", "selective"): (8, 16)}
CANTILEVER_COUNTS = (2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128)


# ----------------------------------------------------------------- tables
def emit_equal_accuracy(key: str, title: str, records: list[dict], unit: str) -> None:
    """The per-configuration tables (sections ``<key>_configs_<threshold>``) and the winner sentences."""
    for rec in records:
        thr = f"{100 * rec['threshold']:g} %"
        section = f"{key}_configs_{100 * rec['threshold']:g}"
        peers = "; ".join(f"{p['label']} ({p['time_s']:.3g} {unit}, {100 * p['error']:.3g} %)" if p else f"{k} none"
                          for k, p in rec["exudyn"].items())
        emit(section, f"{title}, {thr}: each configuration's cheapest run with its own error below {thr}, and its "
             f"time over that of Exudyn's cheapest run of each element below {thr} ({peers}); targets "
             + ", ".join(f"{k} {v:g}x" for k, v in TARGETS.items()) + ":\n")
        rows = []
        for c in rec["configurations"]:
            if c["run"] is None:
                cl = c["closest"]
                rows.append([c["configuration"], f"not reached (closest: {cl['label'].split(' ', 3)[-1]}, "
                             f"{100 * cl['error']:.3g} %)", "-", "-", *["-"] * len(KINDS)])
            else:
                r = c["run"]
                rows.append([c["configuration"], r["label"].split(" ", 3)[-1], f"{100 * r['error']:.3g}",
                             float(r["time_s"]), *[ratio_cell(c["ratios"][k]) for k in KINDS]])
        if rec["best"]:
            b = rec["best"]
            rows.append(["**best of ours**", b["label"], f"{100 * b['error']:.3g}", float(b["time_s"]),
                         *[ratio_cell(rec["best_ratios"][k]) for k in KINDS]])
        for a in rec["advisor"]:
            if a["failed"]:
                rows.append([f"advisor ({a['model'].upper()})", f"no pick: {a['failed']}", "-", "-",
                             *["-"] * len(KINDS)])
                continue
            r = a["run"]
            rows.append([f"advisor ({a['model'].upper()})", r["label"],
                         f"{100 * r['error']:.3g} ({'met' if a['met'] else 'MISSED'})", float(r["time_s"]),
                         *[ratio_cell(a["ratios"][k]) for k in KINDS]])
        emit(section, number_table(["ours", f"cheapest run below {thr}", "own error [%]", f"time [{unit}]",
                                    *KINDS], rows))
        emit(f"{key}_winner", winner_text(title, rec, unit) + "\n")


def print_tables(key, title, runs, yardsticks, error_name, dynamic=True):
    """Every run (section ``<key>_runs``) and the best of ours against every yardstick (``<key>_ratio``)."""
    print(f"\n### {title}\n")
    headers = ["code", "element", "model", "option", "n", *(["h [ms]", "time [s]", "steps"] if dynamic else
                                                            ["time [ms]", "load steps", "tip u_y [m]"]),
               "Newton it.", *[f"{error_name} vs {y} [%]" for y in yardsticks]]
    emit(f"{key}_runs", number_table(headers, [
        [r["code"], r["element"], r.get("model") or "-", r.get("integration") or "-", r["elements"],
         *([f"{1e3 * r['h']:g}", float(r["time_s"]), r["steps"]] if dynamic
           else [1e3 * r["time_s"], r["steps"], f"{r['tip'][1]:.6f}"]),
         r["newton_iterations"], *[f"{100 * r['errors'][y]:.4g}" for y in yardsticks]] for r in runs]))
    rows, records = ratio_rows(runs, ["own", *yardsticks])
    emit(f"{key}_ratio", f"{title}: the best of ours against every yardstick: time ours / Exudyn of the cheapest "
         f"run of each code whose {error_name} against the yardstick is below the threshold ('own' = each run "
         "against its own code's converged solution; in brackets the Exudyn run; n/r = no Exudyn run below the "
         "threshold, - = no run of ours below it):\n")
    emit(f"{key}_ratio", number_table(["yardstick", "threshold", "ours (cheapest)", *KINDS], rows))
    return records


def strip(r: dict) -> dict:
    """A run as JSON: the tip history to 1e-9 m, without the sample times (every DT_OUT from 0)."""
    out = {k: v for k, v in r.items() if k != "times"}
    if "tip_x" in out:
        out["tip_x"] = np.round(np.asarray(out["tip_x"], float), 9).tolist()
    return out


def our_streams(counts_by_parent, steps, models, quick=False) -> list:
    """A stream per configuration of ours and step; ``counts_by_parent[(parent element, option)]``.

    ``quick``: the ECM for ANCF24 only (each code path once).
    """
    return [s for el in ELEMENTS for m in models for o in INTEGRATIONS if not (quick and m != "gcm" and el != "ancf24")
            for s in step_streams("ours", el, m, o, counts_by_parent[(element_spec(el).parent, o)], steps)]


# ---------------------------------------------------------------- scenes
def pendulum_scene(preset, args):
    from skfem_crbf.studies.cases import nrmse
    steps = args.steps if not args.quick else (1e-2, 5e-3)
    exu_counts = (4, 8, 16) if args.quick else args.exudyn_elements
    ref_job = ("exudyn", "ge3d", 64 if args.quick else args.exudyn_reference, min(steps), None, None)
    references = {f"ours-{m}": our_reference(preset, m) for m in MODELS}
    solve = lambda j, tol=None: solve_pendulum_job(preset, j, tol)
    for el in ELEMENTS:  # warm-up (not timed): numba kernels of every element and option, Exudyn's first solve
        for o in INTEGRATIONS:
            ours_pendulum(el, 2, preset, 1e-2, "gcm", integration=o)
    exudyn_pendulum("ge3d", 2, preset, 1e-2)
    t0 = time.perf_counter()
    exu_ref = solve(ref_job)
    references["exudyn"] = exu_ref["tip_x"]
    picks = advisor_picks(f"pendulum-{preset}", preset, THRESHOLDS, MODELS, args.quick, args.no_advisor)
    streams = [s for k in KINDS for s in step_streams("exudyn", k, None, None, exu_counts, steps)]
    streams += our_streams(QUICK_COUNTS if args.quick else COUNTS, steps, MODELS, args.quick)
    error = lambda r: nrmse(r["tip_x"], references[own_yardstick(r)]) if r["completed"] else np.inf
    order, first = screen(streams, solve, error, [tuple(p["job"]) for p in picks if p.get("job")])
    runs = sweeps(order, first, solve, 1 if args.quick else args.pendulum_repeats, True)
    add_errors(runs, references, lambda r, ref: nrmse(r["tip_x"], ref))
    runs.sort(key=lambda r: (r["code"] != "exudyn", r["element"], r.get("model") or "", r.get("integration") or "",
                             r["elements"], r["h"]))
    cross = {f"{a} vs {b}": nrmse(references[a], references[b])
             for a, b in [("exudyn", "ours-gcm"), ("exudyn", "ours-ecm"), ("ours-ecm", "ours-gcm")]}
    print()
    emit(f"{preset}_head", f"{preset} pendulum, {T_END:g} s, generalized-alpha (spectral radius {RHO_INF}); time = best of "
         f"{runs[0]['repeats']} run(s); references: ours-gcm / ours-ecm = our ANCF24 55 elements, h 2 ms (GCM / ECM), "
         f"exudyn = Exudyn ge3d n={ref_job[2]}, h {1e3 * ref_job[3]:g} ms; NRMSE of tip X between the references: "
         + ", ".join(f"{k} {100 * v:.3g} %" for k, v in cross.items()))
    records = print_tables(preset, f"{preset} pendulum", runs, ["ours-gcm", "ours-ecm", "exudyn"], "NRMSE")
    table = equal_accuracy(runs, picks)
    emit_equal_accuracy(preset, f"{preset} pendulum", table, "s")
    tolerances = [] if args.quick else tolerance_check(preset, records, runs, solve)
    return {"preset": preset, "exudyn_reference": {"job": list(ref_job), "time_s": exu_ref["time_s"]},
            "reference_differences": cross, "total_time_s": time.perf_counter() - t0, "steps": list(steps),
            "runs": [strip(r) for r in runs], "equal_accuracy": records, "configurations": table,
            "advisor": picks, "tolerances": tolerances}


def solve_pendulum_job(preset, job, tol=None):
    code, element, n, h, model, integration = job
    if code == "exudyn":
        r = exudyn_pendulum(element, n, preset, h, newton_tol=tol)
    else:
        r = ours_pendulum(element, n, preset, h, model, tol=tol, integration=integration)
    if r["completed"] and not np.allclose(r["times"], np.arange(len(r["times"])) * DT_OUT, atol=1e-6):
        raise RuntimeError(f"{label(r)}: samples are not every {DT_OUT} s")
    r["tolerance"] = tol
    return r


def cantilever_scene(args):
    from skfem_crbf.scenes.paper import LARGE_LOAD, solve_cantilever
    exu_counts = (4, 16, 64) if args.quick else args.cantilever_exudyn_elements
    ours_counts = (2, 5, 10, 20) if args.quick else CANTILEVER_COUNTS
    ref_ours = 40 if args.quick else args.cantilever_reference
    ref_exu = 128 if args.quick else args.cantilever_exudyn_reference
    references = {f"ours-{m}": solve_cantilever("ancf24", ref_ours, LARGE_LOAD, m)["tip_displacement"][1]
                  for m in MODELS}
    references["exudyn"] = exudyn_cantilever("ge3d", ref_exu, LARGE_LOAD)["tip"][1]
    solve = lambda j: (exudyn_cantilever(j[1], j[2], LARGE_LOAD) if j[0] == "exudyn"
                       else ours_cantilever(j[1], j[2], LARGE_LOAD, j[4], j[5]))
    for el in ELEMENTS:  # warm-up: first-call costs of every element and option
        for o in INTEGRATIONS:
            ours_cantilever(el, 2, LARGE_LOAD, "gcm", o)
    t0 = time.perf_counter()
    picks = advisor_picks("cantilever-large", None, THRESHOLDS, ("gcm",), args.quick, args.no_advisor)
    streams = [s for k in KINDS for s in step_streams("exudyn", k, None, None, exu_counts, [None])]
    streams += our_streams({key: ours_counts for key in COUNTS}, [None], MODELS, args.quick)
    error = lambda r: abs(r["tip"][1] - references[own_yardstick(r)]) / abs(references[own_yardstick(r)])
    order, first = screen(streams, solve, error, [tuple(p["job"]) for p in picks if p.get("job")])
    runs = sweeps(order, first, solve, 2 if args.quick else args.repeats, False)
    add_errors(runs, references, lambda r, ref: abs(r["tip"][1] - ref) / abs(ref))
    runs.sort(key=lambda r: (r["code"] != "exudyn", r["element"], r.get("model") or "", r.get("integration") or "",
                             r["elements"]))
    print()
    emit("cantilever_head", f"large cantilever ({LARGE_LOAD:g} N along -y), static; time = best of {runs[0]['repeats']} solves "
         f"(ours: the solve without the model set-up); references (tip u_y): ours-gcm / ours-ecm = our ANCF24 "
         f"{ref_ours} elements {references['ours-gcm']:.6f} / {references['ours-ecm']:.6f} m, exudyn = Exudyn "
         f"ge3d n={ref_exu} {references['exudyn']:.6f} m")
    records = print_tables("cantilever", "large cantilever", runs, ["ours-gcm", "ours-ecm", "exudyn"],
                           "rel. error of u_y", dynamic=False)
    table = equal_accuracy(runs, picks)
    emit_equal_accuracy("cantilever", "large cantilever", scale_times(table, 1e3), "ms")
    # issue 15's acceptance times our set-up too: the same comparison with each code's set-up added
    setup_table = equal_accuracy(with_setup(runs))
    emit_equal_accuracy("cantilever_setup", "large cantilever, set-up included", scale_times(setup_table, 1e3), "ms")
    for rec in setup_table:  # the sweeps repeat a job in one process: our set-up there hits warm caches
        b = rec["best"]
        rec["cold_setup_s"] = b and cold_setup(lambda: solve(tuple(b["job"])), args.repeats)
    return {"load_N": LARGE_LOAD, "references": references, "total_time_s": time.perf_counter() - t0,
            "reference_elements": {"ours": ref_ours, "exudyn": ref_exu}, "runs": [strip(r) for r in runs],
            "equal_accuracy": records, "configurations": table, "configurations_setup": setup_table,
            "advisor": picks}


def cold_setup(solve_job, repeats: int) -> float:
    """Best set-up time of ours over ``repeats`` solves, each after emptying every set-up cache (a first model)."""
    from skfem_crbf.model.caches import clear_setup_caches
    best = float("inf")
    for _ in range(repeats):
        clear_setup_caches()
        best = min(best, solve_job()["setup_s"])
    return best


def main(argv=None):
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["thin", "thick", "cantilever"],
                        choices=["thin", "thick", "cantilever"])
    parser.add_argument("--steps", type=float, nargs="+", default=[1e-2, 5e-3, 2e-3],
                        help="time steps of both codes (s; default 1e-2 5e-3 2e-3)")
    parser.add_argument("--exudyn-elements", type=int, nargs="+", default=[4, 6, 8, 12, 16, 24, 32, 48, 64, 96])
    parser.add_argument("--exudyn-reference", type=int, default=128, help="ge3d elements of Exudyn's reference run")
    parser.add_argument("--pendulum-repeats", type=int, default=4, help="timed runs per pendulum cell (best counts)")
    parser.add_argument("--check-elements", type=int, default=35, help="ancf24 elements of the modelling check")
    parser.add_argument("--check-exudyn-elements", type=int, default=128, help="Exudyn elements of the modelling check")
    parser.add_argument("--cantilever-exudyn-elements", type=int, nargs="+",
                        default=[2, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128])
    parser.add_argument("--cantilever-exudyn-reference", type=int, default=512)
    parser.add_argument("--cantilever-reference", type=int, default=160, help="ancf24 elements of our reference")
    parser.add_argument("--repeats", type=int, default=5, help="timed static solves per cantilever cell")
    parser.add_argument("--no-advisor", action="store_true", help="skip the advisor's picks")
    args = parser.parse_args(argv)
    exu = exudyn()
    warm_up_jit()
    print(f"Exudyn {exu.__version__} (single thread, EigenSparse linear solver, default Newton settings) "
          f"against skfem-crbf; {'quick run' if args.quick else 'full run'}")
    from skfem_crbf.scenes.paper import CANTILEVER, PENDULUM
    from skfem_crbf.studies.dynamics import REFERENCE
    out = {"exudyn_version": exu.__version__, "t_end_s": T_END, "dt_out_s": DT_OUT, "spectral_radius": RHO_INF,
           "thresholds": THRESHOLDS, "targets": TARGETS, "tolerances": TOLERANCES, "reference_case": REFERENCE,
           "presets": PENDULUM, "cantilever": CANTILEVER, "shear_factor": SHEAR_FACTOR, "floor_gain": FLOOR_GAIN,
           "pendulum_repeats": 1 if args.quick else args.pendulum_repeats,
           "cantilever_repeats": 2 if args.quick else args.repeats, "scenes": {}}
    t0 = time.perf_counter()
    for scene in args.scenes:
        out["scenes"][scene] = cantilever_scene(args) if scene == "cantilever" else pendulum_scene(scene, args)
    if "thick" in args.scenes and not args.quick:
        out["modelling_check"] = modelling_check(args)
    out["wall_time_s"] = time.perf_counter() - t0
    write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
