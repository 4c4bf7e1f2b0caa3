"""Stability study: where methods fail, and what a user should pick instead.

(a) the pendulum swinging in the X-Z plane (gravity along -Z), which turns
    nodal frames about Y through 90 degrees, for every element and rotation
    parametrisation: which finish, which stop, and their tip error;
(b) the stable step and force evaluations of explicit Adams against
    implicit generalized-alpha versus the number of elements;
(c) long (20 s) runs: energy drift per integrator and element;
(d) locking: GCM against ECM tip deflection versus elements and slenderness;
(e) static stability: the paper's large-load cantilever is past lateral-torsional
    buckling; its critical load, mode, and both branches (primary and buckled);
(f) snap-through of a shallow arch: load control beside arc-length continuation.

``python -m skfem_crbf.studies.stability --out DIR [--parts a b c d e f] [--quick]``
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..elements.registry import element_spec
from ..output.charts import pyplot, save_chart
from ..output.tables import write_csv
from .cases import nrmse, run_case
from .dynamics import REFERENCE, _bar

Z_COUNTS = {"ancf24": 25, "crbf18": 25, "crbf14": 25, "linbeam18": 95, "crbf12": 95}
#: (b) generalized-alpha steps tried, largest first: the first without a cut-back is reported
GENALPHA_STEPS = (1e-2, 5e-3, 2e-3, 1e-3, 5e-4)
#: (c) the integrators of the long runs and their options
DRIFT_INTEGRATORS = (("adams", {"rtol": 1e-7, "atol": 1e-9}), ("genalpha", {"rho_inf": 1.0}),
                     ("genalpha", {"rho_inf": 0.8}))
#: (d) the small-load cantilever of the locking study: material, square section side H, shear factor
LOCKING_BEAM = {"E": 2.07e11, "nu": 0.3, "H": 0.1, "shear_factor": 5 / 6}


def z_pendulum(out: Path, counts: dict = Z_COUNTS, rotations=("euler_xyz", "rotation_vector")) -> list[dict]:
    """(a) thin pendulum under gravity along -Z."""
    cache = out / "cases"
    ref = run_case({**REFERENCE, "preset": "thin", "gravity_axis": "z"}, cache)
    rows = []
    cases = [(el, n, rot) for el, n in counts.items()
             for rot in (rotations if element_spec(el).has_rotation else ("none",))]
    bar = _bar(len(cases), "-Z pendulum")
    for el, n, rot in cases:
        r = run_case({"preset": "thin", "element": el, "elements": n, "gravity_axis": "z",
                      "rotation": "euler_xyz" if rot == "none" else rot}, cache)
        rows.append({"element": el, "elements": n, "rotation": rot, "completed": r["completed"],
                     "t_reached": float(r["times"][-1]), "wall_time_s": r["wall_time_s"],
                     "nrmse_tip_x": nrmse(r["history"]["tip_x"], ref["history"]["tip_x"]) if r["completed"]
                     else float("nan"), "message": r["message"]})
        bar.update(1)
    bar.close()
    write_csv(out / "stability_z_pendulum.csv", rows)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [f"{element_spec(r['element']).display_name}\n{r['rotation'] if r['rotation'] != 'none' else ''}" for r in rows]
    colors = ["tab:green" if r["completed"] else "tab:red" for r in rows]
    ax.bar(range(len(rows)), [r["t_reached"] for r in rows], color=colors)
    for i, r in enumerate(rows):
        txt = f"{r['nrmse_tip_x']:.1e}" if r["completed"] else "stopped"
        ax.text(i, r["t_reached"] + 0.03, txt, ha="center", fontsize=7)
    ax.set_xticks(range(len(rows)), labels, fontsize=7)
    ax.set(ylabel="simulated time reached (s)", ylim=(0, 2.3),
           title="thin pendulum in the X-Z plane\ngreen: finished (label: tip-X NRMSE), red: stopped")
    save_chart(fig, ax, out / "stability_z_pendulum.png", legend=False)
    return rows


def stable_steps(out: Path, counts=(1, 5, 15, 25, 55), presets=("thin", "thick"), t_end: float = 0.2,
                 elements=("ancf24", "crbf18", "linbeam18", "crbf12")) -> list[dict]:
    """(b) mean stable step of Adams and largest cut-back-free generalized-alpha step."""
    cache = out / "cases"
    rows = []
    cases = [(p, el, n) for p in presets for el in elements for n in counts]
    bar = _bar(len(cases), "stable steps")
    for preset, el, n in cases:
        base = {"preset": preset, "element": el, "elements": n, "t_end": t_end, "dt_out": t_end / 20}
        ad = run_case({**base, "integrator": "adams"}, cache)
        best = None
        for h in GENALPHA_STEPS:
            ga = run_case({**base, "integrator": "genalpha", "options": {"h": min(h, base["dt_out"])}}, cache)
            if ga["completed"] and ga["stats"]["rejected_steps"] == 0:
                best = (min(h, base["dt_out"]), ga)
                break
        rows.append({"preset": preset, "element": el, "elements": n,
                     "adams_mean_step_s": t_end / max(ad["stats"]["steps"], 1) if ad["completed"] else float("nan"),
                     "adams_force_evaluations_per_s": ad["stats"]["force_evaluations"] / t_end,
                     "genalpha_step_s": best[0] if best else float("nan"),
                     "genalpha_force_evaluations_per_s":
                         (best[1]["stats"]["force_evaluations"] + best[1]["stats"]["tangent_evaluations"]) / t_end
                         if best else float("nan")})
        bar.update(1)
    bar.close()
    write_csv(out / "stability_steps.csv", rows)
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for preset, ls in zip(presets, ("-", "--")):
        for el in elements:
            sel = [r for r in rows if r["preset"] == preset and r["element"] == el]
            n = [r["elements"] for r in sel]
            axes[0].loglog(n, [r["adams_mean_step_s"] for r in sel], "o" + ls, label=f"adams {el} {preset}")
            axes[0].loglog(n, [r["genalpha_step_s"] for r in sel], "s" + ls, alpha=0.6,
                           label=f"genalpha {el} {preset}")
            axes[1].loglog(n, [r["adams_force_evaluations_per_s"] for r in sel], "o" + ls, label=f"adams {el} {preset}")
            axes[1].loglog(n, [r["genalpha_force_evaluations_per_s"] for r in sel], "s" + ls, alpha=0.6,
                           label=f"genalpha {el} {preset}")
    axes[0].set(xlabel="elements", ylabel="step (s)",
                title="Adams mean (stable) step vs generalized-alpha step\n(curves as in the legend on the right)")
    axes[1].set(xlabel="elements", ylabel="force + tangent evaluations per simulated s")
    axes[1].legend(fontsize=6, ncol=2)  # one legend for both panels (same curves)
    save_chart(fig, list(axes), out / "stability_steps.png", legend=False)
    return rows


def energy_drift(out: Path, t_end: float = 20.0, elements=("ancf24", "crbf18", "crbf12"), n: int = 5) -> list[dict]:
    """(c) thick pendulum over ``t_end``: total energy change relative to the gravitational swing."""
    cache = out / "cases"
    integrators = DRIFT_INTEGRATORS
    rows, curves = [], []
    bar = _bar(len(elements) * len(integrators), "long runs")
    for el in elements:
        for integ, opts in integrators:
            # rotation vectors: over 20 s round-off grows into out-of-plane motion
            # that would walk Euler angles into their singularity
            r = run_case({"preset": "thick", "element": el, "elements": n, "integrator": integ,
                          "t_end": t_end, "dt_out": 0.05, "options": opts,
                          "rotation": "rotation_vector" if element_spec(el).has_rotation else "euler_xyz"}, cache)
            E, Vg = r["history"]["energy_total"], r["history"]["energy_potential"]
            scale = float(np.ptp(Vg))
            drift = (E - E[0]) / scale
            label = f"{el} {integ}" + (f" rho_inf={opts['rho_inf']}" if "rho_inf" in opts else "")
            rows.append({"element": el, "elements": n, "integrator": label, "completed": r["completed"],
                         "final_drift": float(drift[-1]), "max_abs_drift": float(np.abs(drift).max()),
                         "wall_time_s": r["wall_time_s"]})
            curves.append((label, r["times"], drift))
            bar.update(1)
    bar.close()
    write_csv(out / "stability_energy.csv", rows)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, t, d in curves:
        ax.plot(t, d, label=label, lw=1)
    ax.set(xlabel="time (s)", ylabel="(E - E0) / gravitational energy swing",
           title=f"thick pendulum, {n} elements: energy drift")
    save_chart(fig, ax, out / "stability_energy.png", legend_size=7)
    return rows


def locking(out: Path, slenderness=(4, 10, 30, 100, 300, 1000), counts=(1, 2, 4, 8, 16),
            elements=("ancf24", "linbeam18")) -> list[dict]:
    """(d) small-load cantilever tip deflection / Timoshenko's, GCM against ECM."""
    from ..kinematics.geometry import straight_beam
    from ..forces.loads import point_load
    from ..forces.material import Material
    from ..model.beam import BeamModel
    from ..solvers.static import solve_static
    E, nu, H, k = (LOCKING_BEAM[key] for key in ("E", "nu", "H", "shear_factor"))
    mat = Material(E, nu)
    rows = []
    bar = _bar(len(slenderness) * len(counts) * len(elements) * 2, "locking")
    for s in slenderness:
        L = s * H
        I, A, G = H**4 / 12, H * H, E / (2 * (1 + nu))
        P = 1e-5 * L * 3 * E * I / L**3  # tip deflection ~ 1e-5 L: linear range
        exact = P * L**3 / (3 * E * I) + P * L / (k * G * A)
        for el in elements:
            for model in ("gcm", "ecm"):
                for n in counts:
                    m = BeamModel(straight_beam(L, n, H, H), el, mat, model)
                    tip = m.beam.nnodes - 1
                    res = solve_static(m, point_load(m, tip, [0.0, -P, 0.0]),
                                       m.clamp(lambda x: np.isclose(x[0], 0.0)))
                    uy = -(m.node_position(res.e, tip) - m.node_position(m.e0, tip))[1]
                    rows.append({"slenderness": s, "element": el, "model": model, "elements": n,
                                 "ratio_to_timoshenko": uy / exact})
                    bar.update(1)
    bar.close()
    write_csv(out / "stability_locking.csv", rows)
    plt = pyplot()
    fig, axes = plt.subplots(1, len(elements), figsize=(5.5 * len(elements), 4), squeeze=False)
    for ax, el in zip(axes[0], elements):
        for s in slenderness:
            for model, ls in (("gcm", "--"), ("ecm", "-")):
                sel = [r for r in rows if r["slenderness"] == s and r["element"] == el and r["model"] == model]
                ax.semilogx([r["elements"] for r in sel], [r["ratio_to_timoshenko"] for r in sel], "o" + ls,
                            label=f"L/H={s} {model.upper()}")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set(xlabel="elements", ylabel="tip deflection / Timoshenko", ylim=(0, 1.2),
               title=f"{element_spec(el).display_name}: locking (dashed GCM, solid ECM)")
        ax.legend(fontsize=6, ncol=2)
    save_chart(fig, list(axes[0]), out / "stability_locking.png", legend=False)
    return rows


#: (e) element and elastic model of the buckling cases (10 elements, the paper's large load)
BUCKLING_CASES = (("ancf24", "ecm"), ("ancf24", "gcm"), ("crbf18", "ecm"), ("linbeam18", "ecm"))


def static_buckling(out: Path, cases=BUCKLING_CASES, elements: int = 10) -> list[dict]:
    """Primary and buckled equilibria of the paper's large-load cantilever; chart ``stability_buckling.png``."""
    from ..scenes.paper import LARGE_LOAD, solve_cantilever
    rows, shapes = [], {}
    for element, model in cases:
        prim = solve_cantilever(element, elements, LARGE_LOAD, model, critical=True)
        buck = solve_cantilever(element, elements, LARGE_LOAD, model, branch="buckled")
        rows.append({"element": element, "model": model, "elements": elements, "load_N": LARGE_LOAD,
                     "primary_stable": prim["stable"], "negative_eigenvalues": prim["negative_eigenvalues"],
                     "critical_load_N": prim.get("critical_load_N"),
                     "mode": prim.get("buckling_mode", {}).get("label", ""),
                     "primary_tip_y": prim["tip_displacement"][1], "primary_tip_z": prim["tip_displacement"][2],
                     "buckled_stable": buck["stable"], "branch": buck["branch"],
                     "buckled_tip_x": buck["tip_displacement"][0], "buckled_tip_y": buck["tip_displacement"][1],
                     "buckled_tip_z": buck["tip_displacement"][2]})
        if (element, model) == cases[0]:
            shapes = {name: _centreline(r) for name, r in (("primary", prim), ("buckled", buck))}
    write_csv(out / "stability_buckling.csv", rows)
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for name, style in (("primary", "--"), ("buckled", "-")):
        X = shapes[name]
        axes[0].plot(X[:, 0], X[:, 1], style, marker="o", ms=3, label=f"{name} branch")
        axes[1].plot(X[:, 0], X[:, 2], style, marker="o", ms=3, label=f"{name} branch")
    el, model = cases[0]
    for ax, (lab, title) in zip(axes, (("y (m)", "side view (load plane)"), ("z (m)", "top view (out of plane)"))):
        ax.set(xlabel="x (m)", ylabel=lab, title=title)
    fig.suptitle(f"{element_spec(el).display_name} {model.upper()}, {elements} elements, P = {LARGE_LOAD:g} N")
    save_chart(fig, list(axes), out / "stability_buckling.png")
    return rows


def _centreline(result: dict) -> np.ndarray:
    m, e = result["_model"], result["_result"].e
    return np.array([m.node_position(e, k) for k in range(m.beam.nnodes)])


#: (f) the arch's load at the path's end and the load (past its limit) that load control is asked for
SNAP_LOADS = (2e4, 4500.0)


def snap_through(out: Path, elements=("ancf24", "crbf18"), n: int = 20, arc_length: float = 0.2) -> list[dict]:
    """The shallow arch (:mod:`skfem_crbf.scenes.arch`) by arc-length continuation and by load control.

    The path's turns and first stability change, and where ``solve_static`` ends at ``SNAP_LOADS[1]``
    (above the limit load): on the snapped side, with the path's deflection there beside it.
    Chart ``stability_snap.png``.
    """
    from ..scenes.arch import shallow_arch
    from ..solvers.continuation import trace_path
    from ..solvers.static import solve_static
    end, asked = SNAP_LOADS
    rows, curves = [], {}
    for element in elements:
        m, load, fixed, crown = shallow_arch(element, n, end)
        path = trace_path(m, load, fixed, arc_length=arc_length, max_arc=2.0)
        y0 = m.node_position(m.e0, crown)[1]
        w = np.array([y0 - m.node_position(m.to_ancf(q), crown)[1] for q in path.states])
        P = end * path.load_factors
        m2, load2, _, _ = shallow_arch(element, n, asked)
        lc = solve_static(m2, load2, fixed, load_steps=4)
        w_lc = y0 - m2.node_position(lc.e, crown)[1]
        # the path's equilibrium at the asked load on the snapped side: past the peak and the minimum after it
        falls = np.flatnonzero(np.diff(P) < 0)
        i_min = int(falls[0]) + int(np.argmin(P[falls[0]:])) if falls.size else P.size - 1
        up = np.flatnonzero(P[i_min:] >= asked)
        w_path = float(np.interp(asked, P[i_min + up[0] - 1:i_min + up[0] + 1],
                                 w[i_min + up[0] - 1:i_min + up[0] + 1])) if up.size and up[0] > 0 else np.nan
        first = path.stability_changes[0] if path.stability_changes else (np.nan, np.nan, 0, 0)
        rows.append({"element": element, "elements": n, "reached": path.reached, "points": len(P),
                     "limit_load": end * path.limit_points[0] if path.limit_points else np.nan,
                     "minimum_load": end * path.limit_points[1] if len(path.limit_points) > 1 else np.nan,
                     "first_unstable_between": f"{end * first[0]:.0f}-{end * first[1]:.0f}",
                     "load_control_deflection": w_lc, "load_control_stable": lc.stable,
                     "path_deflection_snapped": w_path})
        curves[element] = (w, P, np.asarray(path.negative_eigenvalues) == 0, w_lc)
    write_csv(out / "stability_snap.csv", rows)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for element, (w, P, stable, w_lc) in curves.items():
        line, = ax.plot(w, P, "-", lw=1, label=f"{element_spec(element).display_name}: arc-length path")
        ax.plot(w[~stable], P[~stable], "x", ms=4, color=line.get_color(), label="  unstable points")
        ax.plot([w_lc], [asked], "s", ms=8, mfc="none", color=line.get_color(),
                label=f"  load control at P = {asked:g}")
    ax.axhline(asked, color="0.6", lw=0.8, ls=":")
    ax.set_ylim(0.0, 2.0 * asked)  # the snap, not the stiff rise after it
    ax.set(xlabel="crown deflection", ylabel="crown load P", title=f"shallow arch, {n} elements")
    save_chart(fig, [ax], out / "stability_snap.png")
    return rows


PARTS = {"a": z_pendulum, "b": stable_steps, "c": energy_drift, "d": locking, "e": static_buckling,
         "f": snap_through}


def run_stability_study(out, parts=tuple(PARTS), quick: bool = False) -> dict:
    """Run the chosen parts into ``out``; ``quick`` uses coarser meshes and shorter runs."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for p in parts:
        if p not in PARTS:
            raise ValueError(f"unknown stability part {p!r}; choose from {', '.join(PARTS)}")
        if quick:
            kw = {"a": {"counts": {"ancf24": 10, "crbf18": 10, "crbf12": 20}},
                  "b": {"counts": (1, 5, 15), "presets": ("thin",)},
                  "c": {"t_end": 5.0, "elements": ("ancf24", "crbf18")},
                  "d": {"slenderness": (4, 100, 1000), "counts": (1, 4, 16)},
                  "e": {"cases": BUCKLING_CASES[:1]}, "f": {"elements": ("ancf24",)}}[p]
        else:
            kw = {}
        results[p] = PARTS[p](out, **kw)
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Stability study (issue: where methods fail)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--parts", nargs="+", default=list(PARTS), choices=list(PARTS))
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    run_stability_study(args.out, args.parts, args.quick)
    print(f"wrote the stability study into {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
