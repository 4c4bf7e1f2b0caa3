"""The multibody benchmarks against another formulation: Exudyn's planar geometrically exact beam.

The published curves of Simo & Vu-Quoc (1986, 1988) are not available to this project as data.  The next
independent value is a converged run of another formulation: Exudyn's ``ObjectBeamGeometricallyExact2D``
(a shear-deformable Simo-Reissner beam given directly by EA, GA, EI, rho A and rho I, the data of the
papers), with generalized-alpha at the spectral radius and step of ours.

* Spin-up: clamped to the hub by coordinate constraints (x = y = 0, the section angle = the hub angle
  through an offset user function); the tip turned into the hub frame, against our runs' histories.
* Flying spaghetti: free, the dead force and moment at A scaled by the hat profile (load user functions);
  A and B at 15 s, against our runs' end positions.

Ours come from the multibody sweep's JSON::

    pip install -e .[bench]                                   # Exudyn
    python -m benchmarks.multibody_sweep --json MB.json       # ours (every element, docs/multibody_results.md)
    python -m benchmarks.exudyn_multibody MB.json --json F --gap --page docs/multibody_exudyn.md

(``--exudyn-from F`` reruns only ours, with Exudyn's runs of an earlier ``--json F``; ``--gap`` measures why
the spaghetti ends of the two codes differ, :mod:`benchmarks.spaghetti_gap`.)
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.kernels import example, write_json, write_page  # noqa: E402
from benchmarks.peer_scenes import exudyn, exudyn_settings, on_grid  # noqa: E402

L = 10.0
SECTION = dict(EA=2.8e7, GA=1e7, EI=1.4e4, rhoA=1.2, rhoI=6e-4)
MESHES = (8, 16, 32)
H, RHO_INF, T_END, DT_OUT, OMEGA, T_SPIN = 1e-3, 0.9, 30.0, 0.01, 4.0, 15.0


def exudyn_spin_up(n: int, h: float = H, t_end: float = T_END) -> dict:
    """One Exudyn run: the tip in the hub frame every DT_OUT, and the time of ``SolveDynamic``."""
    exu = exudyn()
    import exudyn.itemInterface as ii
    from skfem_crbf.forces.time_functions import SpinUp
    angle = SpinUp(T_SPIN, OMEGA)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    x = np.linspace(0.0, L, n + 1)
    nodes = [mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[xi, 0, 0])) for xi in x]
    for i in range(n):
        mbs.AddObject(ii.ObjectBeamGeometricallyExact2D(
            nodeNumbers=[nodes[i], nodes[i + 1]], length=L / n, massPerLength=SECTION["rhoA"],
            crossSectionInertia=SECTION["rhoI"], bendingStiffness=SECTION["EI"],
            axialStiffness=SECTION["EA"], shearStiffness=SECTION["GA"]))
    ground = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ii.NodePointGround()), coordinate=0))
    for c in range(3):  # x, y held; the section angle follows the hub (the clamp)
        uf = (lambda mbs_, t, item, offset: float(angle(t))) if c == 2 else 0
        mbs.AddObject(ii.ObjectConnectorCoordinate(
            markerNumbers=[ground, mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))],
            offsetUserFunction=uf))
    sensor = mbs.AddSensor(ii.SensorNode(nodeNumber=nodes[-1], outputVariableType=exu.OutputVariableType.Position,
                                         storeInternal=True, writeToFile=False))
    mbs.Assemble()
    s = exudyn_settings()
    s.timeIntegration.endTime = t_end
    s.timeIntegration.numberOfSteps = int(round(t_end / h))
    s.timeIntegration.generalizedAlpha.spectralRadius = RHO_INF
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(s)
    wall = time.perf_counter() - t0
    data = mbs.GetSensorStoredData(sensor)
    # where Exudyn cut its step, the grid is interpolated through every step (a cubic spline, error ~ h^4)
    grid, px, resampled = on_grid(data[:, 0], data[:, 1])
    py = on_grid(data[:, 0], data[:, 2])[1]
    th = np.array([angle(t) for t in grid])
    return {"elements": n, "h": h, "t": grid.tolist(), "completed": bool(ok), "wall_time_s": wall,
            "steps": int(len(np.unique(data[:, 0])) - 1), "resampled": bool(resampled),
            "transverse": (-np.sin(th) * px + np.cos(th) * py).tolist(),
            "axial": (np.cos(th) * px + np.sin(th) * py - L).tolist()}


SPAGHETTI = dict(EA=1e4, GA=1e4, EI=500.0, rhoA=1.0, rhoI=10.0)
SPAGHETTI_RUNS = ((16, 0.01), (32, 0.01), (64, 0.005))


def exudyn_spaghetti(n: int, h: float, t_end: float = 15.0, section: dict = SPAGHETTI) -> dict:
    """One Exudyn flying spaghetti (hat profile, spectral radius 1): A and B at ``t_end``."""
    exu = exudyn()
    import exudyn.itemInterface as ii
    A, B = np.array([6.0, 0.0]), np.array([0.0, 8.0])
    length = float(np.linalg.norm(B - A))
    phi0 = float(np.arctan2(*(B - A)[::-1]))
    hat = lambda t: float(np.interp(t, [0.0, 2.5, 5.0], [0.0, 1.0, 0.0]))  # noqa: E731 - the example's profile
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    xs = [A + (B - A) * k / n for k in range(n + 1)]
    nodes = [mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[x[0], x[1], phi0])) for x in xs]
    for i in range(n):
        mbs.AddObject(ii.ObjectBeamGeometricallyExact2D(
            nodeNumbers=[nodes[i], nodes[i + 1]], length=length / n, massPerLength=section["rhoA"],
            crossSectionInertia=section["rhoI"], bendingStiffness=section["EI"],
            axialStiffness=section["EA"], shearStiffness=section["GA"]))
    mbs.AddLoad(ii.LoadForceVector(markerNumber=mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=nodes[0])),
                                   loadVector=[8.0, 0, 0],
                                   loadVectorUserFunction=lambda mbs_, t, load: [8.0 * hat(t), 0.0, 0.0]))
    mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=nodes[0])),
                                    loadVector=[0, 0, -80.0],
                                    loadVectorUserFunction=lambda mbs_, t, load: [0.0, 0.0, -80.0 * hat(t)]))
    sensors = [mbs.AddSensor(ii.SensorNode(nodeNumber=k, outputVariableType=exu.OutputVariableType.Position,
                                           storeInternal=True, writeToFile=False)) for k in (nodes[0], nodes[-1])]
    mbs.Assemble()
    s = exudyn_settings()
    s.timeIntegration.endTime = t_end
    s.timeIntegration.numberOfSteps = int(round(t_end / h))
    s.timeIntegration.generalizedAlpha.spectralRadius = 1.0
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(s)
    wall = time.perf_counter() - t0
    a, b = (mbs.GetSensorStoredData(x) for x in sensors)
    return {"elements": n, "h": h, "completed": bool(ok and abs(a[-1, 0] - t_end) < 1e-9), "wall_time_s": wall,
            "steps": int(len(np.unique(a[:, 0])) - 1), "a_end": a[-1, 1:3].tolist(), "b_end": b[-1, 1:3].tolist(),
            "angular_impulse": example("flying_spaghetti").angular_impulse(a[:, 0], a[:, 1], a[:, 2], "hat")}


def ours_spaghetti(meshes=(32, 64)) -> list:
    """Our flying spaghetti on finer meshes than the sweep's (h = 10 ms): A and B at 15 s."""
    fs = example("flying_spaghetti")
    out = []
    for el in ("ancf24", "crbf18", "crbf14", "linbeam18", "crbf12"):
        integration = "selective" if el in ("linbeam18", "crbf12") else "full"
        for n in meshes:
            _, r = fs.flying_spaghetti(el, n, 0.01, integration=integration)
            out.append({"element": el, "elements": n, "h": 0.01, "integration": integration,
                        "a_end": [float(r.history["a_x"][-1]), float(r.history["a_y"][-1])],
                        "b_end": [float(r.history["b_x"][-1]), float(r.history["b_y"][-1])]})
    return out


def nrmse(a, b) -> float:
    """RMS difference over the RMS of ``b`` (the multibody page's measure); inf for a run that stopped early."""
    if len(a) != len(b):
        return float("inf")
    a, b = np.asarray(a), np.asarray(b)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


def render(data: dict, mb: dict) -> str:
    ours = mb["spin_up"]
    ex = {r["elements"]: r for r in data["spin_up"]}
    finest = ex[max(ex)]
    out = ["# The multibody benchmarks against Exudyn's geometrically exact beam", "",
           "Generated by `python -m benchmarks.exudyn_multibody MB.json --json F --gap "
           f"--page docs/multibody_exudyn.md` (Exudyn {data['exudyn_version']}, python {data['python']}; ours from the multibody sweep of code "
           f"{data['ours_code']}). See the script's docstring for the set-up.", "",
           "The published curves of Simo & Vu-Quoc (1986, 1988) are not available as data. This page compares "
           "ours with converged runs of another formulation: Exudyn's planar geometrically exact (Simo-Reissner) "
           "beam, given directly by EA, GA, EI, rho A and rho I, with generalized-alpha at our spectral radius "
           "and step. Exudyn's integrator cut its step where Newton did not converge (the step counts below); "
           "its wall times are given for completeness, not as a comparison, since its clamp angle and loads come "
           "from Python user functions.", "",
           "## Spin-up", "",
           "The hub of [multibody results](multibody_results.md) (w = 4 rad/s, T = 15 s, spectral radius 0.9, "
           "1 ms). The quantity is the tip's transverse displacement in the hub frame over 0-30 s; NRMSE is the "
           "RMS difference over the RMS of the reference history, as on that page. Exudyn's samples are "
           "interpolated onto the 10 ms grid by a cubic spline through every step where it cut its step.", "",
           "| Exudyn elements | steps | min transverse (m) | NRMSE to its "
           f"{max(ex)} | wall (s) |", "|---|---|---|---|---|"]
    for n, r in sorted(ex.items()):
        out.append(f"| {n} | {r['steps']} | {min(r['transverse']):.4f} | "
                   f"{nrmse(r['transverse'], finest['transverse']):.1e} | {r['wall_time_s']:.1f} |")
    out += ["", f"Ours against Exudyn's {max(ex)}-element run:", "",
            "| element | integration | elements | min transverse (m) | NRMSE to Exudyn | NRMSE to our ANCF24 32 |",
            "|---|---|---|---|---|---|"]
    ref = next(r for r in ours if r["element"] == "ancf24" and r["elements"] == 32 and r["h"] == 1e-3)
    worst = 0.0
    for r in sorted((r for r in ours if r["h"] == 1e-3), key=lambda r: (r["element"], r["elements"])):
        e = nrmse(r["transverse"], finest["transverse"])
        if r["elements"] == max(x["elements"] for x in ours if x["element"] == r["element"] and x["h"] == 1e-3):
            worst = max(worst, e)
        own = "-" if r is ref else f"{nrmse(r['transverse'], ref['transverse']):.1e}"
        out.append(f"| {r['element'].upper()} | {r.get('integration', 'full')} | {r['elements']} | "
                   f"{min(r['transverse']):.4f} | {e:.1e} | {own} |")
    out += ["", f"At each element's finest mesh the largest NRMSE against Exudyn's converged run is {worst:.1e} "
            f"({'within' if worst <= 0.01 else '**outside**'} the 1 % the issue asks of the elements among "
            "themselves). The continuum elements carry a rectangular section fitted to EA, GA, EI, rho A and "
            "rho I (examples/spin_up.py); Exudyn's beam takes them as they are.", "",
            "![spin-up: ours against Exudyn](img/spin_up_exudyn.png)", ""]
    out += _spaghetti(data, mb)
    return "\n".join(out)


def _spaghetti(data: dict, mb: dict) -> list:
    runs = data["spaghetti"]
    finest = max(runs, key=lambda r: (r["elements"], -r["h"]))
    dist = lambda r, f: max(float(np.linalg.norm(np.subtract(r["a_end"][:2], f["a_end"][:2]))),  # noqa: E731
                            float(np.linalg.norm(np.subtract(r["b_end"][:2], f["b_end"][:2]))))
    out = ["## Flying spaghetti", "",
           "Free, the dead force (8, 0) and moment -80 at A scaled by the hat profile, spectral radius 1 "
           "(`examples/flying_spaghetti.py`). The quantity is the positions of A and B at 15 s; the distance "
           "is the larger of the two (m).", "",
           "| code | element | elements | h (ms) | steps | A at 15 s | B at 15 s | distance to Exudyn's finest |",
           "|---|---|---|---|---|---|---|---|"]
    pt = lambda x: f"({x[0]:.4f}, {x[1]:.4f})"  # noqa: E731
    for r in runs:
        out.append(f"| Exudyn | GE2D | {r['elements']} | {1e3 * r['h']:g} | {r['steps']} | {pt(r['a_end'])} | "
                   f"{pt(r['b_end'])} | {dist(r, finest):.1e} |")
    ours = sorted(mb["spaghetti"] + data.get("ours_spaghetti", []),
                  key=lambda r: (r["element"], r["elements"], -r["h"]))
    for r in ours:
        out.append(f"| ours | {r['element'].upper()} | {r['elements']} | {1e3 * r['h']:g} | - | {pt(r['a_end'])} | "
                   f"{pt(r['b_end'])} | {dist(r, finest):.1e} |")
    top = max(r["elements"] for r in ours)
    at_top = {r["element"]: dist(r, finest) for r in ours if r["elements"] == top and r["h"] == 0.01}
    own16 = dist(next(r for r in runs if r["elements"] == 16), finest)
    tops = {r["element"]: r for r in ours if r["elements"] == top and r["h"] == 0.01}
    gap = dist(tops["ancf24"], tops["crbf18"])
    out += ["", f"Exudyn's own 16-element run ends {own16:.1e} m from its finest. At {top} elements ours end "
            + ", ".join(f"{k.upper()} {v:.1e} m" for k, v in sorted(at_top.items(), key=lambda kv: kv[1]))
            + " from it. With the ends moving about 0.2 m per 1 % of rho I (examples/flying_spaghetti.py), these "
            "distances are those of about a tenth of a per cent in the section data. The deformable-section "
            f"elements (ANCF24, LINBEAM18) and the rigid-section ones (CRBF) converge to ends {gap:.1e} m apart "
            f"(ANCF24 against CRBF18 at {top}), and the CRBF elements lie farther from Exudyn's rigid-section "
            "beam. "
            + ("The next section measures why: the two codes' constitutive laws differ at O((kappa h)^2)."
               if "gap" in data else "This page's run has no measurement of why (`--gap` adds it)."), ""]
    if "gap" in data:
        from benchmarks.spaghetti_gap import render as render_gap
        out += render_gap(data["gap"])
    return out


def chart(data: dict, ours: list, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ex = max(data["spin_up"], key=lambda r: r["elements"])
    ref = next(r for r in ours if r["element"] == "ancf24" and r["elements"] == 32 and r["h"] == 1e-3)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(ex["t"], ex["transverse"], "k-", lw=2.5, alpha=0.5, label=f"Exudyn GE2D, {ex['elements']} el.")
    ax.plot(ref["t"], ref["transverse"], "C0--", lw=1.2, label="ours: ANCF24, 32 el.")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tip transverse displacement, hub frame (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("multibody", help="JSON of benchmarks.multibody_sweep (our runs)")
    ap.add_argument("--json", help="keep Exudyn's runs here")
    ap.add_argument("--from-json", help="render from an earlier --json file instead of running Exudyn")
    ap.add_argument("--exudyn-from", help="take Exudyn's runs from an earlier --json file (they do not depend on "
                                          "our code) and run only ours")
    ap.add_argument("--page", help="write the markdown page here (and its chart in docs/img)")
    ap.add_argument("--gap", action="store_true", help="(re)measure why the spaghetti ends differ between the codes "
                                                       "(benchmarks/spaghetti_gap.py, about 1.5 min)")
    args = ap.parse_args(argv)
    mb = json.load(open(args.multibody))
    if args.from_json:
        data = json.load(open(args.from_json))
    elif args.exudyn_from:
        data = json.load(open(args.exudyn_from))
        data.update(ours_code=mb.get("code_version", "?"), ours_spaghetti=ours_spaghetti())
        write_json(args.json, data)
    else:
        data = {"spin_up": [], "spaghetti": [], "exudyn_version": exudyn().__version__,
                "python": platform.python_version(), "ours_code": mb.get("code_version", "?")}
        for n in MESHES:
            data["spin_up"].append(exudyn_spin_up(n))
            print(f"spin-up, Exudyn {n} elements: {data['spin_up'][-1]['wall_time_s']:.1f} s", file=sys.stderr,
                  flush=True)
        data["ours_spaghetti"] = ours_spaghetti()
        for n, h in SPAGHETTI_RUNS:
            data["spaghetti"].append(exudyn_spaghetti(n, h))
            print(f"spaghetti, Exudyn {n} elements, h {h:g}: {data['spaghetti'][-1]['wall_time_s']:.1f} s",
                  file=sys.stderr, flush=True)
        write_json(args.json, data)
    if args.gap:
        from benchmarks.spaghetti_gap import run as run_gap
        data["gap"] = run_gap()
        write_json(args.json, data)
    write_page(args.page, render(data, mb))
    if args.page:
        chart(data, mb["spin_up"], str(Path(args.page).parent / "img" / "spin_up_exudyn.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
