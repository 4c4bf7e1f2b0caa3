"""Side-by-side peer runs: the thin and thick pendulum and the large cantilever in Exudyn and in skfem-crbf.

Exudyn (https://github.com/jgerstmayr/EXUDYN, ``pip install exudyn`` or
``pip install -e .[bench]``) is a compiled (C++) multibody code.  This
script builds the paper's scenes in it with

* ``ge3d``: ``ObjectBeamGeometricallyExact``, its 3D shear-deformable
  geometrically exact beam (two ``NodeRigidBodyEP`` nodes; sectional
  stiffness ``diag(EA, k GA, k GA, GJ, EI_y, EI_z)`` with the shear factor
  k = 5/6 of our ECM, Saint-Venant torsion constant, sectional inertia
  ``rho diag(I_y + I_z, I_y, I_z)``),
* ``cable3d``: ``ObjectANCFCable`` (3D ANCF cable, Euler-Bernoulli, two
  ``NodePointSlope1`` nodes: position and axial slope),
* ``ge2d`` / ``cable2d``: the planar ``ObjectBeamGeometricallyExact2D`` and
  ``ObjectANCFCable2D`` (the pendulum swings in the X-Y plane and the
  cantilever bends in it, so the planar elements solve the same problem),

and runs them next to ours (``skfem_crbf.scenes.paper``) in one process, one
run after the other (Exudyn and ours alternate, so that load from other
processes spreads over both codes):

* pendulum (``thin`` and ``thick``, 2 s): spherical joint at x = 0 (the
  planar elements: ``ObjectJointRevolute2D``), gravity through
  ``LoadMassProportional``, generalized-alpha with spectral radius 0.8 in
  both codes, Exudyn's tip displacement recorded by a ``SensorNode`` every
  10 ms; h = 1 and 2 ms (``--steps``) in both codes; timed is
  ``mbs.SolveDynamic`` (Exudyn) and ``simulate`` (ours: integrator set-up,
  steps and samples), never the model set-up; best of
  ``--pendulum-repeats`` runs (3);
* the large cantilever (62.5 MN tip load, static): clamped node 0, dead tip
  force; timed is ``mbs.SolveStatic`` (Exudyn) and ``solve_time_s`` of
  ``solve_cantilever`` (ours), best of ``--repeats`` solves (5) after an
  untimed sweep.

Both codes keep their default Newton settings; a tolerance check reruns
the equal-accuracy pairs with looser ones, and a modelling check reruns the
thick pendulum with a stiffer material (its large axial strains are where
the codes' material laws part).

Each run's error is measured against several references: our converged
pendulum (``skfem_crbf.studies.dynamics.REFERENCE``, ANCF24 55 elements,
GCM, the paper's model; also its ECM variant) or cantilever (ANCF24, 160
elements, GCM and ECM), and Exudyn's finest ``ge3d`` run.  *own* measures
each run against the converged solution of its own code and elastic model
(the discretisation error).  The error is the NRMSE of tip X
(``skfem_crbf.studies.cases.nrmse``: RMS difference / range of the
reference) for the pendulum and the relative error of the tip u_y for the
cantilever.  The ratio table takes, per yardstick and threshold (1 %,
0.1 %), the cheapest run of each code below it and prints ours / Exudyn.

Run from the repository root::

    python -m benchmarks.exudyn_peer [--json FILE] [--quick] [--scenes thin thick cantilever]

About 11 minutes on the 2-core machine (``--quick``: about 30 s).
"""
from __future__ import annotations

import sys
import time

import numpy as np

from .peer_scenes import (DT_OUT, KINDS, RHO_INF, SHEAR_FACTOR, T_END, exudyn, exudyn_cantilever,
                          exudyn_pendulum, our_reference, ours_cantilever, ours_pendulum)
from .kernels import common_arguments, emit, number_table, warm_up_jit, write_json

THRESHOLDS = (1e-2, 1e-3)
#: Newton tolerances (ours, Exudyn) of the tolerance check: the defaults, then 100x and 10^4x looser
TOLERANCES = ((1e-9, 1e-8), (1e-7, 1e-6), (1e-5, 1e-4))


# --------------------------------------------------------------- analysis
def own_yardstick(run: dict) -> str:
    return "exudyn" if run["code"] == "exudyn" else f"ours-{run['model']}"


def add_errors(runs, references: dict, error) -> None:
    """``run['errors'][name]`` = error(run, reference) for every reference, plus 'own'."""
    for r in runs:
        r["errors"] = {name: (error(r, ref) if r["completed"] else float("inf")) for name, ref in references.items()}
        r["errors"]["own"] = r["errors"][own_yardstick(r)]


def label(r: dict) -> str:
    model = f" {r['model'].upper()}" if r.get("model") else ""
    step = f", h {1e3 * r['h']:g} ms" if r.get("h") else ""
    return f"{r['element']}{model} n={r['elements']}{step}"


def cheapest(runs, yardstick, threshold):
    ok = [r for r in runs if r["errors"][yardstick] < threshold]
    return min(ok, key=lambda r: r["time_s"]) if ok else None


def ratio_rows(runs, yardsticks):
    """Per yardstick and threshold: our cheapest run below it and ours / Exudyn for every Exudyn element."""
    ours = [r for r in runs if r["code"] == "ours"]
    rows, records = [], []
    for y in yardsticks:
        for thr in THRESHOLDS:
            best = cheapest(ours, y, thr)
            cells, rec = [], {"yardstick": y, "threshold": thr, "ours": best and label(best),
                              "ours_time_s": best and best["time_s"], "ratios": {}}
            for kind in KINDS:
                peer = cheapest([r for r in runs if r["element"] == kind], y, thr)
                where = peer and f"n={peer['elements']}" + (f", {1e3 * peer['h']:g} ms" if peer.get("h") else "")
                if peer is None:
                    cells.append("n/r")
                    rec["ratios"][kind] = None
                elif best is None:
                    cells.append(f"- ({where})")
                    rec["ratios"][kind] = {"ratio": None, "exudyn": label(peer), "exudyn_time_s": peer["time_s"]}
                else:
                    cells.append(f"{best['time_s'] / peer['time_s']:.2f}x ({where})")
                    rec["ratios"][kind] = {"ratio": best["time_s"] / peer["time_s"], "exudyn": label(peer),
                                           "exudyn_time_s": peer["time_s"]}
            rows.append([y, f"{100 * thr:g} %", label(best) if best else "not reached"] + cells)
            records.append(rec)
    return rows, records


def print_tables(key, title, runs, yardsticks, error_name, dynamic=True):
    """The runs (time in s for the pendulum, ms for the static solves) and the equal-accuracy ratios.

    Emitted as the report sections ``<key>_runs`` and ``<key>_ratio``.
    """
    print(f"\n### {title}\n")
    headers = ["code", "element", "model", "n", *(["h [ms]", "time [s]", "steps"] if dynamic else
                                                    ["time [ms]", "load steps", "tip u_y [m]"]),
               "Newton it.", *[f"{error_name} vs {y} [%]" for y in yardsticks]]
    emit(f"{key}_runs", number_table(headers, [
        [r["code"], r["element"], r.get("model") or "-", r["elements"],
         *([f"{1e3 * r['h']:g}", float(r["time_s"]), r["steps"]] if dynamic
           else [1e3 * r["time_s"], r["steps"], f"{r['tip'][1]:.6f}"]),
         r["newton_iterations"],
         *[f"{100 * r['errors'][y]:.4g}" for y in yardsticks]] for r in runs]))
    rows, records = ratio_rows(runs, ["own", *yardsticks])
    emit(f"{key}_ratio", f"{title}: time ours / Exudyn at equal accuracy (the cheapest run of each code whose "
          f"{error_name} against the yardstick is below the threshold; 'own' = each run against its "
          "own code's converged solution; in brackets the Exudyn run; n/r = no Exudyn run below the threshold, "
          "- = no run of ours below it):\n")
    emit(f"{key}_ratio", number_table(["yardstick", "threshold", "ours (cheapest)", *KINDS], rows))
    return records


def interleave(a, b):
    """a0, b0, a1, b1, ...: alternate the two codes' runs."""
    out = []
    for i in range(max(len(a), len(b))):
        out += a[i:i + 1] + b[i:i + 1]
    return out


def strip(r: dict) -> dict:
    """A run as JSON: the tip history to 1e-9 m, without the sample times (every DT_OUT from 0)."""
    out = {k: v for k, v in r.items() if k != "times"}
    if "tip_x" in out:
        out["tip_x"] = np.round(np.asarray(out["tip_x"], float), 9).tolist()
    return out


# ---------------------------------------------------------------- scenes
def sweeps(jobs, solve, repeats: int, warm_sweep: bool, tag: str):
    """``repeats`` sweeps of one ``solve(job)`` per job (after an untimed sweep if ``warm_sweep``).

    Returns one run per job: the first run's results with ``time_s`` the
    smallest and ``time_median_s`` the median of its timed solves.
    """
    samples = [[] for _ in jobs]
    for sweep in range(repeats + int(warm_sweep)):
        for job, out in zip(jobs, samples):
            r = solve(job)
            if sweep or not warm_sweep:
                out.append(r)
                print(f"  {tag} sweep {sweep}: {r['code']:6s} {label(r):32s} {r['time_s']:8.4f} s",
                      file=sys.stderr, flush=True)
    runs = []
    for out in samples:
        r = dict(out[0])
        times = [x["time_s"] for x in out]
        r.update(time_s=float(np.min(times)), time_median_s=float(np.median(times)), repeats=len(times))
        runs.append(r)
    return runs


def pendulum_jobs(args):
    steps = [1e-3] if args.quick else args.steps
    exu_counts = [4, 16] if args.quick else args.exudyn_elements
    ref_job = ("exudyn", "ge3d", 64 if args.quick else args.exudyn_reference, min(steps), None)
    jobs_exu = [("exudyn", k, n, h, None) for h in steps for k in KINDS for n in exu_counts]
    if args.quick:
        plan = [("ancf24", "gcm", [5, 15]), ("crbf18", "gcm", [5, 15]), ("ancf24", "ecm", [15])]
    else:
        plan = [("ancf24", "gcm", args.ours_elements), ("crbf18", "gcm", args.ours_elements),
                ("linbeam18", "gcm", args.linear_elements), ("crbf12", "gcm", args.linear_elements),
                ("ancf24", "ecm", args.ours_elements), ("crbf18", "ecm", args.ours_elements)]
    jobs_ours = [("ours", el, n, h, m) for h in steps for el, m, counts in plan for n in counts]
    return interleave(jobs_exu + [ref_job], jobs_ours), ref_job


def solve_pendulum_job(preset, job, tol=None):
    code, element, n, h, model = job
    if code == "exudyn":
        r = exudyn_pendulum(element, n, preset, h, newton_tol=tol)
    else:
        r = ours_pendulum(element, n, preset, h, model, tol=tol)
    if r["completed"] and not np.allclose(r["times"], np.arange(len(r["times"])) * DT_OUT, atol=1e-6):
        raise RuntimeError(f"{label(r)}: samples are not every {DT_OUT} s")
    r["tolerance"] = tol
    return r


def job_of(r) -> tuple:
    return (r["code"], r["element"], r["elements"], r.get("h"), r.get("model"))


def tolerance_check(preset, records, runs):
    """The equal-accuracy pairs (own yardstick, 1 %) rerun with Newton tolerances 100x and 10^4x looser."""
    from skfem_crbf.studies.cases import nrmse
    rec = next(x for x in records if x["yardstick"] == "own" and x["threshold"] == THRESHOLDS[0])
    if rec["ours"] is None:
        return []
    by_label = {label(r): r for r in runs}
    ours = by_label[rec["ours"]]
    rows, out = [], []
    for kind in ("ge3d", "ge2d"):
        peer = rec["ratios"].get(kind)
        if peer is None:
            continue
        peer = by_label[peer["exudyn"]]
        for level, (t_ours, t_exu) in enumerate(TOLERANCES):
            pair = [solve_pendulum_job(preset, job_of(r), tol if level else None)
                    for r, tol in ((ours, t_ours), (peer, t_exu))]
            change = [nrmse(p["tip_x"], r["tip_x"]) for p, r in zip(pair, (ours, peer))]
            rows.append([kind, f"{t_ours:g} / {t_exu:g}", label(ours), float(pair[0]["time_s"]),
                         f"{100 * change[0]:.2g}", label(peer), float(pair[1]["time_s"]), f"{100 * change[1]:.2g}",
                         f"{pair[0]['time_s'] / pair[1]['time_s']:.2f}x"])
            out.append({"exudyn_element": kind, "tolerance_ours": t_ours, "tolerance_exudyn": t_exu,
                        "ours": label(ours), "ours_time_s": pair[0]["time_s"], "ours_change": change[0],
                        "exudyn": label(peer), "exudyn_time_s": pair[1]["time_s"], "exudyn_change": change[1],
                        "ratio": pair[0]["time_s"] / pair[1]["time_s"]})
    emit(f"{preset}_tol", f"{preset} pendulum: the 'own, 1 %' pairs with looser Newton tolerances (ours: the generalized-alpha "
          "tol, a correction below tol * L; Exudyn: newton.relativeTolerance; the first row of each element is the "
          "default of both codes); change = NRMSE of tip X against the same run at the default tolerance; "
          "one timed run each (the table above: best of the sweeps):\n")
    emit(f"{preset}_tol", number_table(["Exudyn", "tol ours / Exudyn", "ours", "time [s]", "change [%]",
                                        "Exudyn run", "time [s]", "change [%]", "ours / Exudyn"], rows))
    return out


def modelling_check(args):
    """The thick pendulum with E x 1, 10, 100: how the codes' difference follows the axial strain."""
    from skfem_crbf.scenes.paper import PENDULUM
    from skfem_crbf.studies.cases import nrmse
    rows, out = [], []
    for factor in (1, 10, 100):
        scene = {**PENDULUM["thick"], "E": PENDULUM["thick"]["E"] * factor}
        ours = ours_pendulum("ancf24", args.check_elements, scene, 1e-3, "ecm")
        peers = {k: exudyn_pendulum(k, args.check_exudyn_elements, scene, 1e-3)["tip_x"] for k in ("ge2d", "cable2d")}
        d = {"E_factor": factor, "max_centre_strain": ours["max_eps_xx"],
             "ours_vs_ge2d": nrmse(ours["tip_x"], peers["ge2d"]),
             "ours_vs_cable2d": nrmse(ours["tip_x"], peers["cable2d"]),
             "cable2d_vs_ge2d": nrmse(peers["cable2d"], peers["ge2d"])}
        out.append(d)
        rows.append([f"{factor}", f"{100 * d['max_centre_strain']:.3g}",
                     *[f"{100 * d[k]:.3g}" for k in ("ours_vs_ge2d", "ours_vs_cable2d", "cable2d_vs_ge2d")]])
    emit("check", f"modelling check: the thick pendulum with Young's modulus x 1, 10, 100 (ours: ancf24 ECM "
          f"n={args.check_elements}, Exudyn n={args.check_exudyn_elements}, h 1 ms): NRMSE of tip X between "
          "the codes beside the largest Green strain eps_xx at the beam centre (ours):\n")
    emit("check", number_table(["E factor", "max eps_xx [%]", "ours vs ge2d [%]", "ours vs cable2d [%]",
                                "cable2d vs ge2d [%]"], rows))
    return out


def pendulum_scene(preset, args):
    from skfem_crbf.studies.cases import nrmse
    jobs, ref_job = pendulum_jobs(args)
    references = {"ours-gcm": our_reference(preset, "gcm"), "ours-ecm": our_reference(preset, "ecm")}
    # warm-up (not timed): numba kernels of every element, Exudyn's first solve
    for el in ("ancf24", "crbf18", "linbeam18", "crbf12"):
        ours_pendulum(el, 2, preset, 1e-2, "gcm")
    exudyn_pendulum("ge3d", 2, preset, 1e-2)
    t0 = time.perf_counter()
    runs = sweeps(jobs, lambda job: solve_pendulum_job(preset, job), 1 if args.quick else args.pendulum_repeats,
                  False, preset)
    references["exudyn"] = next(r for r in runs if job_of(r) == ref_job)["tip_x"]
    add_errors(runs, references, lambda r, ref: nrmse(r["tip_x"], ref))
    runs.sort(key=lambda r: (r["code"] != "exudyn", r["element"], r.get("model") or "", r["elements"], r["h"]))
    cross = {f"{a} vs {b}": nrmse(references[a], references[b])
             for a, b in [("exudyn", "ours-gcm"), ("exudyn", "ours-ecm"), ("ours-ecm", "ours-gcm")]}
    print()
    emit(f"{preset}_head", f"{preset} pendulum, {T_END:g} s, generalized-alpha (spectral radius {RHO_INF}); time = best of "
          f"{runs[0]['repeats']} run(s); references: ours-gcm / ours-ecm = our ANCF24 55 elements, h 2 ms (GCM / ECM), "
          f"exudyn = Exudyn ge3d n={ref_job[2]}, h {1e3 * ref_job[3]:g} ms; NRMSE of tip X between the references: "
          + ", ".join(f"{k} {100 * v:.3g} %" for k, v in cross.items()))
    records = print_tables(preset, f"{preset} pendulum", runs, ["ours-gcm", "ours-ecm", "exudyn"], "NRMSE")
    tolerances = [] if args.quick else tolerance_check(preset, records, runs)
    return {"preset": preset, "exudyn_reference": ref_job, "reference_differences": cross,
            "total_time_s": time.perf_counter() - t0, "runs": [strip(r) for r in runs],
            "equal_accuracy": records, "tolerances": tolerances}


def cantilever_scene(args):
    from skfem_crbf.scenes.paper import LARGE_LOAD, solve_cantilever
    exu_counts = [4, 16, 64] if args.quick else args.cantilever_exudyn_elements
    ours_counts = [5, 10, 20] if args.quick else args.cantilever_ours_elements
    ref_ours = 40 if args.quick else args.cantilever_reference
    ref_exu = 128 if args.quick else args.cantilever_exudyn_reference
    jobs = interleave([("exudyn", k, n, None, None) for k in KINDS for n in exu_counts],
                      [("ours", el, n, None, m) for el in ("ancf24", "crbf18", "linbeam18", "crbf12")
                       for m in ("gcm", "ecm") for n in ours_counts])
    references = {f"ours-{m}": solve_cantilever("ancf24", ref_ours, LARGE_LOAD, m)["tip_displacement"][1]
                  for m in ("gcm", "ecm")}
    references["exudyn"] = exudyn_cantilever("ge3d", ref_exu, LARGE_LOAD)["tip"][1]
    solve = lambda j: (exudyn_cantilever(j[1], j[2], LARGE_LOAD) if j[0] == "exudyn"
                       else ours_cantilever(j[1], j[2], LARGE_LOAD, j[4]))
    t0 = time.perf_counter()
    runs = sweeps(jobs, solve, 2 if args.quick else args.repeats, True, "cantilever")
    add_errors(runs, references, lambda r, ref: abs(r["tip"][1] - ref) / abs(ref))
    runs.sort(key=lambda r: (r["code"] != "exudyn", r["element"], r.get("model") or "", r["elements"]))
    print()
    emit("cantilever_head", f"large cantilever ({LARGE_LOAD:g} N along -y), static; time = best of {runs[0]['repeats']} solves "
          f"(ours: the solve without the model set-up); references (tip u_y): ours-gcm / ours-ecm = our ANCF24 "
          f"{ref_ours} elements {references['ours-gcm']:.6f} / {references['ours-ecm']:.6f} m, exudyn = Exudyn "
          f"ge3d n={ref_exu} {references['exudyn']:.6f} m")
    records = print_tables("cantilever", "large cantilever", runs, ["ours-gcm", "ours-ecm", "exudyn"], "rel. error of u_y",
                           dynamic=False)
    return {"load_N": LARGE_LOAD, "references": references, "total_time_s": time.perf_counter() - t0,
            "reference_elements": {"ours": ref_ours, "exudyn": ref_exu},
            "runs": [strip(r) for r in runs], "equal_accuracy": records}


def main(argv=None):
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["thin", "thick", "cantilever"],
                        choices=["thin", "thick", "cantilever"])
    parser.add_argument("--steps", type=float, nargs="+", default=[1e-3, 2e-3],
                        help="time steps of both codes (s; default 1e-3 2e-3)")
    parser.add_argument("--exudyn-elements", type=int, nargs="+", default=[4, 6, 8, 12, 16, 24, 32, 48, 64])
    parser.add_argument("--exudyn-reference", type=int, default=128, help="ge3d elements of Exudyn's reference run")
    parser.add_argument("--ours-elements", type=int, nargs="+", default=[5, 8, 10, 12, 15, 20, 25],
                        help="element counts of ancf24 / crbf18 (GCM and ECM)")
    parser.add_argument("--linear-elements", type=int, nargs="+", default=[5, 15, 25],
                        help="element counts of linbeam18 / crbf12")
    parser.add_argument("--pendulum-repeats", type=int, default=3, help="timed runs per pendulum cell (best counts)")
    parser.add_argument("--check-elements", type=int, default=35, help="ancf24 elements of the modelling check")
    parser.add_argument("--check-exudyn-elements", type=int, default=128, help="Exudyn elements of the modelling check")
    parser.add_argument("--cantilever-exudyn-elements", type=int, nargs="+",
                        default=[2, 4, 6, 8, 12, 16, 24, 32, 64, 128])
    parser.add_argument("--cantilever-exudyn-reference", type=int, default=512)
    parser.add_argument("--cantilever-ours-elements", type=int, nargs="+", default=[2, 3, 5, 8, 10, 15, 20, 40])
    parser.add_argument("--cantilever-reference", type=int, default=160, help="ancf24 elements of our reference")
    parser.add_argument("--repeats", type=int, default=5, help="timed static solves per cantilever cell")
    args = parser.parse_args(argv)
    exu = exudyn()
    warm_up_jit()
    print(f"Exudyn {exu.__version__} (single thread, EigenSparse linear solver, default Newton settings) "
          f"against skfem-crbf; {'quick run' if args.quick else 'full run'}")
    from skfem_crbf.scenes.paper import CANTILEVER, PENDULUM
    from skfem_crbf.studies.dynamics import REFERENCE
    out = {"exudyn_version": exu.__version__, "t_end_s": T_END, "dt_out_s": DT_OUT, "spectral_radius": RHO_INF,
           "thresholds": THRESHOLDS, "tolerances": TOLERANCES, "reference_case": REFERENCE,
           "presets": PENDULUM, "cantilever": CANTILEVER, "shear_factor": SHEAR_FACTOR, "pendulum_repeats": 1 if args.quick else args.pendulum_repeats,
           "cantilever_repeats": 2 if args.quick else args.repeats, "scenes": {}}
    for scene in args.scenes:
        out["scenes"][scene] = cantilever_scene(args) if scene == "cantilever" else pendulum_scene(scene, args)
    if "thick" in args.scenes and not args.quick:
        out["modelling_check"] = modelling_check(args)
    write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
