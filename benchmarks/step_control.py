"""Error-controlled steps against fixed steps (issue 15, item 2): time against error, printed, not tested.

    python -m benchmarks.step_control [--docs docs] [--json FILE] [--quick] [--repeats 3]

Three scenes, each run with fixed steps ``h`` and with error-controlled
steps ``step_tol`` (first step 2 ms, :mod:`skfem_crbf.solvers.step_control`):

* the thin pendulum, 6 ANCF24, ECM, selective rules, 2 s (the peer page's
  winner at 1 %), tip X;
* the thick pendulum, 5 ANCF24, ECM, full rules, 2 s, tip X;
* the spin-up of ``examples/spin_up.py``, 8 ANCF24, 10 s (the hub speeds up
  over its first 15 s), tip transverse deflection in the hub frame.

The error of a run is the NRMSE of its history (RMS difference over the
range) against the same mesh at h = 0.125 ms (the pendulums) or 0.25 ms
(the spin-up): the time discretisation error, which is what ``step_tol``
controls.  Times are ``simulate`` (compiled step, build excluded), best of
``--repeats`` runs taken alternately.  Each controlled run is also set
against the fixed steps at its error: the time a fixed step of that error
would take (log-log interpolation between the two fixed runs around it).
First, the estimate itself: one step of the thin pendulum against that
step's error measured with 64 substeps, for several h and rho_inf
(:func:`one_step_ratio`).  ``--docs DIR`` writes ``DIR/step_control.md``
and its chart.
"""
from __future__ import annotations

import time

import numpy as np

from benchmarks.kernels import common_arguments, emit, example, number_table, write_json, write_page
from skfem_crbf.solvers.step_control import NEWTON_CALM
from skfem_crbf.studies.cases import nrmse

FIXED = (1e-2, 5e-3, 2e-3, 1e-3, 5e-4)
TOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
#: output interval of every scene (s): no step is longer
DT_OUT = 0.01
#: (h, rho_inf) of the one-step check of the estimate (:func:`one_step_ratio`)
ONE_STEP = ((4e-3, 0.8), (2e-3, 0.8), (1e-3, 0.8), (5e-4, 0.8), (2e-3, 0.0), (2e-3, 0.5), (2e-3, 1.0))


def pendulum_scene(preset, n, integration):
    from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
    from skfem_crbf.solvers.dynamic import simulate

    def run(**options):
        system = pendulum_system("ancf24", n, preset, model="ecm", integration=integration)
        t0 = time.perf_counter()
        res = simulate(system, 2.0, DT_OUT, "genalpha", sensors=paper_sensors(system)[:1], **options)
        return time.perf_counter() - t0, np.asarray(res.history["tip_x"]), res.stats
    return f"{preset} pendulum, {n} ANCF24 ECM {integration}, 2 s", run, 1.25e-4


def spin_up_scene():
    su = example("spin_up")

    def run(**options):
        t0 = time.perf_counter()
        res = su.spin_up("ancf24", 8, t_end=10.0, dt_out=DT_OUT, **options)
        return time.perf_counter() - t0, np.asarray(res.history["tip_y"]), res.stats
    return "spin-up, 8 ANCF24, 10 s", run, 2.5e-4


def one_step_ratio(h: float, rho_inf: float, t0: float = 0.3, substeps: int = 64) -> tuple:
    """``(estimate, true)`` local position error of one step of h from a run's state at t0.

    Thin pendulum, 4 ANCF24 ECM: the estimate of :mod:`skfem_crbf.solvers.step_control` against the
    step's position error measured with ``substeps`` steps from the same positions and velocities (a
    consistent start), the largest over the free node positions.
    """
    from skfem_crbf.scenes.paper import pendulum_system
    from skfem_crbf.solvers.genalpha import GeneralizedAlpha
    from skfem_crbf.solvers.step_control import error_coefficient, position_coordinates
    system = pendulum_system("ancf24", 4, "thin", model="ecm")
    g = GeneralizedAlpha(system, *system.initial_state(None, None), h=h, tol=1e-13, rho_inf=rho_inf)
    g.advance(t0)
    q, v, a = g.q.copy(), g.v.copy(), g.a.copy()
    g.advance(t0 + h)
    pos = position_coordinates(system)
    estimate = np.abs(error_coefficient(g.am, g.af, g.beta) * h * h * (g.a - a))[pos].max()
    fine = GeneralizedAlpha(system, q, v, h=h / substeps, tol=1e-13, rho_inf=rho_inf)  # steady gravity: t from 0
    fine.advance(h)
    return float(estimate), float(np.abs(g.q - fine.q)[pos].max())


def estimate_check() -> list[dict]:
    rows = []
    for h, rho in ONE_STEP:
        est, true = one_step_ratio(h, rho)
        rows.append({"h": h, "rho_inf": rho, "estimate": est, "true": true})
    emit("estimate", "one step from the thin pendulum's state at 0.3 s (4 ANCF24 ECM): the estimate against the "
         "step's position error measured with 64 substeps\n")
    emit("estimate", number_table(["h [ms]", "rho_inf", "estimate [m]", "measured [m]", "estimate / measured"],
                                  [[1e3 * r["h"], r["rho_inf"], r["estimate"], r["true"],
                                    f"{r['estimate'] / r['true']:.3f}"] for r in rows]))
    return rows


def fixed_time_at(error: float, fixed: list[dict]) -> float | None:
    """Time of a fixed step of this error: log-log interpolation between the fixed runs around it (None outside)."""
    pts = sorted((r["error"], r["time_s"]) for r in fixed if r["error"] > 0)
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= error <= e1:
            w = np.log(error / e0) / np.log(e1 / e0) if e1 > e0 else 0.0
            return float(np.exp(np.log(t0) + w * np.log(t1 / t0)))
    return None


def scene_runs(scene, repeats: int, quick: bool) -> dict:
    title, run, h_ref = scene
    ref = run(h=h_ref, tol=1e-12)[1]
    settings = [("fixed", {"h": h}) for h in (FIXED[:3] if quick else FIXED)]
    settings += [("step_tol", {"h": 2e-3, "step_tol": s}) for s in (TOLS[1:3] if quick else TOLS)]
    best = {i: None for i in range(len(settings))}
    for _ in range(repeats):  # alternately, so that a slow moment of the machine spreads over all
        for i, (_, opt) in enumerate(settings):
            t, x, stats = run(**opt)
            if best[i] is None or t < best[i][0]:
                best[i] = (t, x, stats)
    rows = []
    for i, (kind, opt) in enumerate(settings):
        t, x, st = best[i]
        rows.append({"series": kind, "setting": opt.get("step_tol", opt["h"]), "time_s": t, "error": nrmse(x, ref),
                     "steps": st["steps"], "rejected": st["rejected_steps"],
                     "error_rejections": st.get("error_rejections", 0), "factorizations": st["factorizations"],
                     "iterations": st["newton_iterations"]})
    fixed = [r for r in rows if r["series"] == "fixed"]
    for r in rows:
        if r["series"] == "step_tol":
            tf = fixed_time_at(r["error"], fixed)
            r["fixed_time_s"] = tf
            r["ratio"] = None if tf is None else r["time_s"] / tf
    return {"title": title, "reference_h": h_ref, "rows": rows}


def report(scenes: list[dict]) -> None:
    for s in scenes:
        emit(s["title"], f"\n{s['title']}: error = NRMSE against the same mesh at h = {1e3 * s['reference_h']:g} ms\n")
        emit(s["title"], number_table(
            ["series", "h [ms] / step_tol", "time [s]", "error [%]", "steps", "rejected (by the estimate)",
             "factorisations", "Newton iterations", "fixed step at that error [s]", "time / fixed"],
            [[r["series"], f"{1e3 * r['setting']:g}" if r["series"] == "fixed" else f"{r['setting']:g}",
              r["time_s"], 100 * r["error"], r["steps"], f"{r['rejected']} ({r['error_rejections']})",
              r["factorizations"], r["iterations"], r.get("fixed_time_s") or "-",
              "-" if r.get("ratio") is None else f"{r['ratio']:.2f}x"] for r in s["rows"]]))


def chart(scenes: list[dict], path) -> None:
    from skfem_crbf.output.charts import pyplot, save_chart
    fig, axes = pyplot().subplots(1, len(scenes), figsize=(4.2 * len(scenes), 3.6))
    axes = list(np.atleast_1d(axes))
    for ax, s in zip(axes, scenes):
        for kind, style, label in (("fixed", "o-", "fixed h"), ("step_tol", "s--", "step_tol")):
            rows = [r for r in s["rows"] if r["series"] == kind]
            ax.loglog([100 * r["error"] for r in rows], [r["time_s"] for r in rows], style, label=label)
            for r in rows:
                ax.annotate(f"{1e3 * r['setting']:g} ms" if kind == "fixed" else f"{r['setting']:.0e}",
                            (100 * r["error"], r["time_s"]), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_title(s["title"], fontsize=8)
        ax.set_xlabel("time discretisation error (NRMSE) [%]")
        ax.set_ylabel("wall time [s]")
    save_chart(fig, axes, path, legend_size=7)


def page(scenes: list[dict], command: str) -> str:
    from benchmarks.kernels import _REPORT, _START, machine_info
    m, git = machine_info(), _START.get("git") or {}
    load = m["load_average_at_start"]
    ratios = [r["ratio"] for s in scenes for r in s["rows"] if r.get("ratio") is not None]
    parts = [f"# Error-controlled steps\n\nGenerated by `{command}`; every number below comes from that run "
             f"({m['cpu']}, {m['cores']} cores, load average {f'{load[0]:.2f}' if load else 'unknown'} at the start; commit "
             f"`{(git.get('commit') or 'unknown')[:7]}`{' with uncommitted changes' if git.get('dirty') else ''}).\n",
             "`GeneralizedAlpha(..., step_tol=...)` (and `simulate(..., step_tol=...)`, `skfem-crbf pendulum "
             "--step-tol`) chooses the steps so that the estimated local error of the nodes' positions stays "
             "below `step_tol` times the beam length per step; the estimate, the controller and why it changes "
             "the size seldom are in `skfem_crbf/solvers/step_control.py`. The charts put the fixed steps and "
             "the tolerance series side by side (time against the time discretisation error).\n",
             "The estimate itself, one step against the error of that step measured with 64 substeps "
             "(`benchmarks.step_control.one_step_ratio`, which `tests/test_step_control.py` holds to 0.7-1.5):\n",
             _REPORT["estimate"].strip() + "\n",
             "![time against error, fixed steps and step_tol](img/step_control.png)\n",
             f"Against fixed steps at the same error (where the fixed series brackets it) the controlled runs "
             f"took {min(ratios):.2f}-{max(ratios):.2f}x the time (median {np.median(ratios):.2f}x) in "
             f"{len(ratios)} comparisons.\n" if ratios else ""]
    per_tol = [r["error"] / r["setting"] for s in scenes for r in s["rows"] if r["series"] == "step_tol"]
    controlled = [(s["title"], r) for s in scenes for r in s["rows"] if r["series"] == "step_tol"]
    newton = sum(r["rejected"] - r["error_rejections"] for _, r in controlled)
    title, worst = max(controlled, key=lambda x: x[1]["rejected"] - x[1]["error_rejections"])
    fixed = max((r for s in scenes if s["title"] == title for r in s["rows"] if r["series"] == "fixed"),
                key=lambda r: r["setting"])  # the largest fixed step of that scene
    dt_ms = 1e3 * DT_OUT
    parts.append(
        f"`step_tol` bounds the error of each step, not of the run: over these runs the run's error (NRMSE) "
        f"came out {min(per_tol):.3g}-{max(per_tol):.3g} times `step_tol`. No step is longer than the output "
        f"interval ({dt_ms:g} ms here; steps land on every sample), so the loosest tolerances take about the "
        "steps of fixed steps of that size. Where the motion is smooth and periodic (the pendulums) a fixed step "
        "chosen by hand is as cheap or cheaper; where it has a transient (the spin-up's start, with a slow "
        "end) the controlled steps follow it and are cheaper. `rejected` counts steps tried again: in brackets "
        f"those the estimate rejected; the others ({newton} in all) failed Newton's iterations and were halved "
        f"as with fixed steps, {worst['rejected'] - worst['error_rejections']} of them in one run ({title}, "
        f"step_tol {worst['setting']:g}), whose estimate allows steps of the output interval; fixed steps of "
        f"{1e3 * fixed['setting']:g} ms fail there ({fixed['rejected']} times in {fixed['steps']} steps). After a "
        f"Newton failure the size stays below the failed one for {NEWTON_CALM} accepted steps, so that such a "
        "run settles on the size Newton can take instead of failing every few steps.\n")
    for s in scenes:
        parts.append(_REPORT[s["title"]].strip() + "\n")
    return "\n".join(parts)


def main(argv=None):
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of each setting (best is kept)")
    parser.add_argument("--docs", metavar="DIR", help="write DIR/step_control.md and DIR/img/step_control.png")
    args = parser.parse_args(argv)
    scenes = [pendulum_scene("thin", 6, "selective"), pendulum_scene("thick", 5, "full"), spin_up_scene()]
    for _, run, _ in scenes:  # compile and load the kernels before anything is timed
        run(h=1e-2, step_tol=1e-5)
    estimates = estimate_check()
    results = [scene_runs(s, 1 if args.quick else args.repeats, args.quick) for s in scenes]
    report(results)
    write_json(args.json, {"estimate": estimates, "scenes": results})
    if args.docs:
        from pathlib import Path
        docs = Path(args.docs)
        (docs / "img").mkdir(parents=True, exist_ok=True)
        chart(results, docs / "img" / "step_control.png")
        command = "python -m benchmarks.step_control --docs docs" + (" --quick" if args.quick else "")
        write_page(docs / "step_control.md", page(results, command))
    return results


if __name__ == "__main__":
    main()
