"""The paper's scenes run by each code, for benchmarks.exudyn_peer: Exudyn's beams and cables, and ours.

Each runner returns the run's tip history or tip displacement, its time
and the solver's statistics; ``exudyn_peer`` times them side by side.
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
import warnings
from functools import lru_cache

import numpy as np

from skfem_crbf.studies.versioning import code_version

from .kernels import emit, number_table
from .peer_analysis import KINDS, job_of, label

T_END, DT_OUT, RHO_INF = 2.0, 0.01, 0.8
#: Newton tolerances (ours, Exudyn) of the tolerance check: the defaults, then 100x and 10^4x looser
TOLERANCES = ((1e-9, 1e-8), (1e-7, 1e-6), (1e-5, 1e-4))
#: shear correction factor of the geometrically exact beams: 5/6, as our ECM (``material.ecm_split``)
SHEAR_FACTOR = 5 / 6


def exudyn():
    try:
        import exudyn as exu
    except ImportError:
        sys.exit("Exudyn is not installed: pip install exudyn  (or pip install -e .[bench])")
    return exu


def section(E, nu, rho, wy, wz):
    """Sectional properties of the wy (along y, the bending plane) x wz rectangle."""
    A, Iz, Iy = wy * wz, wz * wy ** 3 / 12, wy * wz ** 3 / 12
    a, b = max(wy, wz), min(wy, wz)
    J = a * b ** 3 * (1 / 3 - 0.21 * b / a * (1 - b ** 4 / (12 * a ** 4)))  # Saint-Venant torsion
    return dict(A=A, Iy=Iy, Iz=Iz, J=J, G=E / (2 * (1 + nu)), k=SHEAR_FACTOR, rho=rho, E=E)


def exudyn_beam(mbs, kind, n, L, s):
    """Nodes and elements of ``n`` beam elements of ``kind`` along +X from the origin."""
    exu = exudyn()
    import exudyn.itemInterface as ii
    from exudyn.rigidBodyUtilities import eulerParameters0
    le = L / n
    x = [i * le for i in range(n + 1)]
    E, G, A, rho = s["E"], s["G"], s["A"], s["rho"]
    if kind == "ge3d":
        sec = exu.BeamSection()
        sec.stiffnessMatrix = np.diag([E * A, s["k"] * G * A, s["k"] * G * A, G * s["J"], E * s["Iy"], E * s["Iz"]])
        sec.inertia = rho * np.diag([s["Iy"] + s["Iz"], s["Iy"], s["Iz"]])
        sec.massPerLength = rho * A
        nodes = [mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=[xi, 0, 0] + list(eulerParameters0))) for xi in x]
        make = lambda n0, n1: ii.ObjectBeamGeometricallyExact(nodeNumbers=[n0, n1], length=le, sectionData=sec)
    elif kind == "ge2d":
        nodes = [mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[xi, 0, 0])) for xi in x]
        make = lambda n0, n1: ii.ObjectBeamGeometricallyExact2D(
            nodeNumbers=[n0, n1], length=le, massPerLength=rho * A, crossSectionInertia=rho * s["Iz"],
            bendingStiffness=E * s["Iz"], axialStiffness=E * A, shearStiffness=s["k"] * G * A)
    elif kind == "cable3d":
        nodes = [mbs.AddNode(ii.NodePointSlope1(referenceCoordinates=[xi, 0, 0, 1, 0, 0])) for xi in x]
        make = lambda n0, n1: ii.ObjectANCFCable(nodeNumbers=[n0, n1], length=le, massPerLength=rho * A,
                                                 bendingStiffness=E * s["Iz"], axialStiffness=E * A)
    elif kind == "cable2d":
        nodes = [mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=[xi, 0, 1, 0])) for xi in x]
        make = lambda n0, n1: ii.ObjectANCFCable2D(nodeNumbers=[n0, n1], length=le, massPerLength=rho * A,
                                                   bendingStiffness=E * s["Iz"], axialStiffness=E * A)
    else:
        raise ValueError(f"unknown Exudyn element kind {kind!r}; choose from {', '.join(KINDS)}")
    elements = [mbs.AddObject(make(nodes[i], nodes[i + 1])) for i in range(n)]
    return nodes, elements


def exudyn_settings(linear_solver: str = "sparse"):
    """Simulation settings without any file, console or renderer output."""
    exu = exudyn()
    s = exu.SimulationSettings()
    s.show.computationTime = False
    s.show.statistics = False
    s.show.globalTimers = False
    s.solution.file.write = False
    # every step (no measurable cost); pendulum histories are put on the 10 ms grid by on_grid
    s.solution.sensors.writePeriod = 0.0
    s.timeIntegration.verboseMode = 0
    s.staticSolver.verboseMode = 0
    s.linearSolver.solverType = (exu.LinearSolverType.EigenSparse if linear_solver == "sparse"
                                 else exu.LinearSolverType.EXUdense)
    return s


def solver_stats(solver) -> dict:
    it = solver.it
    return {"steps": int(it.currentStepIndex) - 1, "newton_iterations": int(it.newtonStepsCount),
            "jacobians": int(it.newtonJacobiCount)}


def exudyn_pendulum(kind, n, preset, h, newton_tol=None, linear_solver="sparse") -> dict:
    """One Exudyn pendulum run: tip X displacement every 10 ms and the time of ``SolveDynamic``.

    ``preset``: a name of ``skfem_crbf.scenes.paper.PENDULUM`` or a dict of its keys;
    ``newton_tol``: Newton's relative tolerance (None: Exudyn's default).
    """
    exu = exudyn()
    import exudyn.itemInterface as ii
    from skfem_crbf.scenes.paper import GRAVITY, PENDULUM
    c = preset if isinstance(preset, dict) else PENDULUM[preset]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, elements = exudyn_beam(mbs, kind, n, c["length"],
                                  section(c["E"], c["nu"], c["rho"], c["width"], c["height"]))
    for e in elements:
        mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=e)),
                                            loadVector=[0, -GRAVITY, 0]))
    ground = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=mbs.AddObject(ii.ObjectGround())))
    joint = ii.ObjectJointRevolute2D if kind.endswith("2d") else ii.ObjectJointSpherical
    mbs.AddObject(joint(markerNumbers=[ground, mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=nodes[0]))]))
    sensor = mbs.AddSensor(ii.SensorNode(nodeNumber=nodes[-1], outputVariableType=exu.OutputVariableType.Displacement,
                                         storeInternal=True, writeToFile=False))
    mbs.Assemble()
    s = exudyn_settings(linear_solver)
    s.timeIntegration.endTime = T_END
    s.timeIntegration.numberOfSteps = int(round(T_END / h))
    s.timeIntegration.generalizedAlpha.spectralRadius = RHO_INF
    if newton_tol is not None:
        s.timeIntegration.newton.relativeTolerance = newton_tol
    t0 = time.perf_counter()
    try:
        ok = mbs.SolveDynamic(s, storeSolver=True)
    except exu.SolverError:  # a failed run counts as never accurate
        ok = False
    wall = time.perf_counter() - t0
    data = mbs.GetSensorStoredData(sensor)
    times, tip_x, resampled = on_grid(data[:, 0], data[:, 1])
    return {"code": "exudyn", "element": kind, "model": None, "elements": n, "h": h, "time_s": wall,
            "completed": bool(ok), "times": times, "tip_x": tip_x, "resampled": resampled,
            **solver_stats(mbs.sys["dynamicSolver"])}


def on_grid(t: np.ndarray, x: np.ndarray):
    """Samples of every step -> samples every DT_OUT from 0 (as far as the run got).

    Where Exudyn cut its step (Newton trouble), the grid times are no longer
    step times; they are then interpolated with a cubic spline through every
    step (error of order h^4, far below the thresholds).  Returns
    ``(times, values, resampled)``.
    """
    from scipy.interpolate import CubicSpline
    t, keep = np.unique(np.asarray(t, float), return_index=True)
    x = np.asarray(x, float)[keep]
    grid = np.arange(int(np.floor(t[-1] / DT_OUT + 1e-6)) + 1) * DT_OUT
    k = np.clip(np.searchsorted(t, grid - 1e-9), 0, t.size - 1)
    if np.allclose(t[k], grid, rtol=0, atol=1e-9):
        return grid, x[k], False
    return grid, CubicSpline(t, x)(grid), True


def exudyn_cantilever(kind, n, load, linear_solver="sparse") -> dict:
    """One static Exudyn cantilever solve: tip displacement and the time of ``SolveStatic``."""
    exu = exudyn()
    import exudyn.itemInterface as ii
    from skfem_crbf.scenes.paper import CANTILEVER
    c = CANTILEVER
    t_build = time.perf_counter()  # the set-up: the system, its items and Assemble (ours: setup_time_s)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, _ = exudyn_beam(mbs, kind, n, c["length"], section(c["E"], c["nu"], 0.0, c["width"], c["height"]))
    # clamp: every coordinate of node 0 (Euler parameters: e1..e3, e0 follows from their norm constraint)
    fixed = {"ge3d": [0, 1, 2, 4, 5, 6], "ge2d": [0, 1, 2], "cable3d": list(range(6)), "cable2d": list(range(4))}[kind]
    ground = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ii.NodePointGround()), coordinate=0))
    for i in fixed:
        mbs.AddObject(ii.ObjectConnectorCoordinate(
            markerNumbers=[ground, mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=i))]))
    mbs.AddLoad(ii.LoadForceVector(markerNumber=mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=nodes[-1])),
                                   loadVector=[0, -load, 0]))
    mbs.Assemble()
    s = exudyn_settings(linear_solver)
    s.staticSolver.numberOfLoadSteps = 1  # as ours: one increment, reduced by the solver if Newton fails
    t0 = time.perf_counter()
    try:
        ok = mbs.SolveStatic(s, storeSolver=True)
    except exu.SolverError:
        ok = False
    wall = time.perf_counter() - t0
    u = mbs.GetNodeOutput(nodes[-1], exu.OutputVariableType.Displacement)
    return {"code": "exudyn", "element": kind, "model": None, "elements": n, "time_s": wall, "completed": bool(ok),
            "setup_s": t0 - t_build,
            "tip": [float(v) for v in u], **solver_stats(mbs.sys["staticSolver"])}


#: converged references (run_case caches them by their parameters); SKFEM_CRBF_PEER_CACHE overrides
CACHE_ROOT = os.environ.get("SKFEM_CRBF_PEER_CACHE", os.path.join(tempfile.gettempdir(), "skfem-crbf-peer-cache"))


def cache_dir() -> str:
    """The run cache of this code version: results of other code are never looked at."""
    return os.path.join(CACHE_ROOT, code_version())


# -------------------------------------------------------------------- ours
def ours_pendulum(element, n, preset, h, model, tol=None, integration="full", record="tip") -> dict:
    """One run of ours; ``tol``: the generalized-alpha Newton tolerance (None: our default).

    ``record``: ``'tip'`` records the tip displacement only, what the Exudyn
    runs record (the timed runs); ``'paper'`` the paper's set too (centre
    strains, energies: ``max_eps_xx`` of the modelling check).

    ``integration``: the elastic energy's rules, ``'full'`` (the paper's) or
    ``'selective'`` (locking-free, :mod:`skfem_crbf.forces.integration`).

    Timed is ``simulate`` (integrator set-up with the initial acceleration,
    the steps and the samples), as ``SolveDynamic`` in Exudyn; not timed is
    the model set-up (``pendulum_system``), as ``mbs.Assemble`` in Exudyn.
    """
    from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
    from skfem_crbf.solvers.dynamic import IntegrationError, simulate
    options = {} if tol is None else {"tol": tol}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = pendulum_system(element, n, preset, model=model, integration=integration)
        t0 = time.perf_counter()
        try:
            sensors = paper_sensors(system)  # tip, centre strains, energies
            res = simulate(system, T_END, DT_OUT, "genalpha", h=h, rho_inf=RHO_INF,
                           sensors=sensors[:1] if record == "tip" else sensors, **options)
        except IntegrationError as exc:
            res = exc.result
        wall = time.perf_counter() - t0
    return {"code": "ours", "element": element, "model": model, "integration": integration, "elements": n,
            "h": h, "time_s": wall, "completed": res.completed, "times": res.times, "tip_x": res.history["tip_x"],
            "steps": res.stats["steps"], "newton_iterations": res.stats["newton_iterations"],
            "jacobians": res.stats["factorizations"], "warnings": len(caught),
            "max_eps_xx": float(np.max(np.abs(res.history["eps_xx"]))) if "eps_xx" in res.history else None}


def ours_cantilever(element, n, load, model, integration="full") -> dict:
    """One static solve of ours; timed is the solve without the model set-up (``solve_time_s``)."""
    from skfem_crbf.scenes.paper import solve_cantilever
    r = solve_cantilever(element, n, load, model, integration=integration)
    return {"code": "ours", "element": element, "model": model, "integration": integration, "elements": n,
            "time_s": r["solve_time_s"],
            "setup_s": r["setup_time_s"], "completed": True, "tip": r["tip_displacement"],
            "newton_iterations": r["newton_iterations"], "steps": r["load_steps"]}


@lru_cache(maxsize=None)
def our_reference(preset: str, model: str) -> np.ndarray:
    """Tip X of our converged pendulum (``REFERENCE``: ANCF24, 55 elements, h = 2 ms) in ``model``."""
    from skfem_crbf.studies.cases import run_case
    from skfem_crbf.studies.dynamics import REFERENCE
    ref = run_case({**REFERENCE, "preset": preset, "model": model}, cache_dir())
    if not ref["completed"]:
        raise RuntimeError(f"reference run failed: {ref['message']}")
    return np.asarray(ref["history"]["tip_x"], float)


# --------------------------------------------------------------- advisor
def advisor_picks(scene: str, preset, thresholds, models, quick: bool = False, skip: bool = False) -> list[dict]:
    """The advisor's pick for every model and threshold, as a job of ours to time like the others.

    ``scene`` is one of the advisor's named scenes (``'pendulum-thin'``,
    ``'pendulum-thick'``, ``'cantilever-large'``: the paper's model, GCM);
    a pendulum in another model goes to the advisor as a file of the
    preset's parameters with that model.  The advisor picks element, mesh and
    integration option (``advise(..., integration='both')``); its pendulum
    recommendation runs at generalized-alpha's default step, which the job
    takes.  The calls of one model share one folder of probe runs, so the
    second threshold reuses the first's probes.  ``quick``: ANCF24 and
    LINBEAM18 only.  A call that finds no pick is kept with ``failed``.
    """
    if skip:
        return []
    import inspect
    import json
    from skfem_crbf.scenes.paper import PENDULUM
    from skfem_crbf.solvers.genalpha import GeneralizedAlpha
    from skfem_crbf.studies.advisor import advise
    h = inspect.signature(GeneralizedAlpha.__init__).parameters["h"].default if preset else None
    out = []
    with tempfile.TemporaryDirectory(prefix="peer-advisor-") as tmp:
        for model in models:
            arg = scene
            if preset is not None and model != PENDULUM[preset]["model"]:
                arg = os.path.join(tmp, f"{preset}-{model}.json")
                with open(arg, "w") as f:
                    json.dump({**PENDULUM[preset], "model": model}, f)
            for thr in thresholds:
                rec = {"threshold": thr, "model": model,
                       "scene": scene if arg == scene else f"{scene} parameters with model {model}"}
                t0 = time.perf_counter()
                try:
                    adv = advise(arg, "tip", thr, cache_dir=os.path.join(tmp, f"runs-{model}"), integration="both",
                                 element_types=("ancf24", "linbeam18") if quick else None)
                except RuntimeError as exc:
                    rec["failed"] = str(exc)
                else:
                    rec.update(job=["ours", adv.element, adv.elements, h, model, adv.integration],
                               integrator=adv.integrator, predicted_error=adv.predicted_error,
                               predicted_time_s=adv.predicted_time_s, probe_time_s=adv.probe_time_s,
                               runner_up=adv.runner_up, skipped=adv.skipped)
                rec["wall_s"] = time.perf_counter() - t0
                print(f"  advisor {scene} {model} {100 * thr:g} %: "
                      f"{rec.get('failed') or rec['job'][1:]} ({rec['wall_s']:.1f} s)", file=sys.stderr, flush=True)
                out.append(rec)
    return out


# ---------------------------------------------------------------- checks
def tolerance_check(preset, records, runs, solve) -> list[dict]:
    """The equal-accuracy pairs (own yardstick, the largest threshold) rerun with 100x and 10^4x looser tolerances.

    ``records``: the ratio records of every yardstick; ``solve(job, tol)``
    reruns a job with a Newton tolerance (None: the code's default).
    """
    from skfem_crbf.studies.cases import nrmse
    thr = max(x["threshold"] for x in records)
    rec = next(x for x in records if x["yardstick"] == "own" and x["threshold"] == thr)
    if rec["ours"] is None:
        return []
    by_job = {job_of(r): r for r in runs}
    ours = by_job[tuple(rec["ours"]["job"])]
    rows, out = [], []
    for kind in ("ge3d", "ge2d"):
        peer = rec["ratios"].get(kind)
        if peer is None:
            continue
        peer = by_job[tuple(peer["exudyn"]["job"])]
        for level, (t_ours, t_exu) in enumerate(TOLERANCES):
            pair = [solve(job_of(r), tol if level else None) for r, tol in ((ours, t_ours), (peer, t_exu))]
            change = [nrmse(p["tip_x"], r["tip_x"]) for p, r in zip(pair, (ours, peer))]
            rows.append([kind, f"{t_ours:g} / {t_exu:g}", label(ours), float(pair[0]["time_s"]),
                         f"{100 * change[0]:.2g}", label(peer), float(pair[1]["time_s"]), f"{100 * change[1]:.2g}",
                         f"{pair[0]['time_s'] / pair[1]['time_s']:.2f}x"])
            out.append({"exudyn_element": kind, "tolerance_ours": t_ours, "tolerance_exudyn": t_exu,
                        "ours": label(ours), "ours_time_s": pair[0]["time_s"], "ours_change": change[0],
                        "exudyn": label(peer), "exudyn_time_s": pair[1]["time_s"], "exudyn_change": change[1],
                        "ratio": pair[0]["time_s"] / pair[1]["time_s"]})
    emit(f"{preset}_tol", f"{preset} pendulum: the 'own, {100 * thr:g} %' pairs with looser Newton tolerances (ours: the "
         "generalized-alpha tol, a correction below tol * L; Exudyn: newton.relativeTolerance; the first row of each "
         "element is the default of both codes); change = NRMSE of tip X against the same run at the default "
         "tolerance; one timed run each (the tables above: best of the sweeps):\n")
    emit(f"{preset}_tol", number_table(["Exudyn", "tol ours / Exudyn", "ours", "time [s]", "change [%]",
                                        "Exudyn run", "time [s]", "change [%]", "ours / Exudyn"], rows) if rows
         else f"(no ge3d or ge2d run is below {100 * thr:g} %: no pair to rerun)")
    return out


def modelling_check(args) -> list[dict]:
    """The thick pendulum with E x 1, 10, 100: how the codes' difference follows the axial strain."""
    from skfem_crbf.scenes.paper import PENDULUM
    from skfem_crbf.studies.cases import nrmse
    rows, out = [], []
    for factor in (1, 10, 100):
        scene = {**PENDULUM["thick"], "E": PENDULUM["thick"]["E"] * factor}
        ours = ours_pendulum("ancf24", args.check_elements, scene, 1e-3, "ecm", record="paper")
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
