"""The paper's scenes: the static cantilever (section 7.1) and the pendulum (7.2-7.3)."""
from __future__ import annotations

import time

import numpy as np

from ..kinematics.geometry import straight_beam
from ..forces.loads import gravity, point_load
from ..kinematics.checks import check_count, check_real
from ..model.system import BeamSystem
from ..output.sensors import Energy, NodeDisplacement, Strain
from ..forces.material import Material
from ..model.beam import BeamModel
from ..solvers.buckling import buckled_branch, critical_load
from ..solvers.static import solve_static

#: Section 7.1: E, nu, L, section 0.5 m along the load direction y, 0.1 m along z.
CANTILEVER = dict(E=2.07e11, nu=0.3, length=2.0, width=0.5, height=0.1)
SMALL_LOAD = 6.25e4
LARGE_LOAD = 6.25e7
#: Eq. 27 (Timoshenko & Goodier) and the commercial code's values quoted in the paper.
ANALYTIC_SMALL_TIP = -8.06159e-4
COMMERCIAL_TIP = {SMALL_LOAD: -8.1024e-4, LARGE_LOAD: -0.71131}


def cantilever_model(element: str = "ancf24", elements: int = 10, model: str = "gcm",
                     direction=(1.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), **model_options) -> BeamModel:
    """The paper's cantilever beam (section 7.1) as a :class:`BeamModel`."""
    beam = straight_beam(CANTILEVER["length"], elements, CANTILEVER["width"], CANTILEVER["height"],
                         direction=direction, normal=normal)
    material = Material(CANTILEVER["E"], CANTILEVER["nu"])
    return BeamModel(beam, element, material, model, **model_options)


def solve_cantilever(element: str = "ancf24", elements: int = 10, load: float = SMALL_LOAD,
                     model: str = "gcm", direction=(1.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0),
                     load_steps: int | None = None, critical: bool = False, branch: str = "primary",
                     **model_options) -> dict:
    """Clamp at x = 0, dead tip load ``load`` in N along -y (the section's d2 axis).

    The result also says whether the equilibrium is ``stable`` (and the
    tangent's ``negative_eigenvalues``); with ``critical`` an unstable one
    also gets ``critical_load_N`` and ``buckling_mode`` (bisection on the
    tangent, :func:`~skfem_crbf.solvers.buckling.critical_load`).
    ``branch="buckled"`` returns the stable buckled equilibrium instead of an
    unstable primary one (:func:`~skfem_crbf.solvers.buckling.buckled_branch`).

    Returns a dict with ``element``, ``elements``, ``model``, ``load``,
    ``tip_displacement`` ([ux, uy, uz] in m, in the beam's own frame
    [axis, y, z]), ``newton_iterations``, ``load_steps``, ``wall_time_s``
    (model setup and solve), ``setup_time_s`` and ``solve_time_s``; the
    solved :class:`BeamModel` and the state are under ``_model``, ``_result``.
    """
    if branch not in ("primary", "buckled"):
        raise ValueError(f"branch must be 'primary' or 'buckled', got {branch!r}")
    load = check_real(load, "load")
    t0 = time.perf_counter()
    m = cantilever_model(element, elements, model, direction, normal, **model_options)
    frame = m.beam.frames[0]
    tip = m.beam.nnodes - 1
    loads = point_load(m, tip, -load * frame[:, 1])
    if load_steps is None:
        # one increment: Newton converges from the reference for both of the
        # paper's loads on every element (7 iterations at most, same equilibrium
        # as 4 increments to 1e-13 m); the solver still halves it if needed
        load_steps = 1
    t1 = time.perf_counter()
    fixed = m.clamp(lambda x: np.isclose(x[0], 0.0))
    res = solve_static(m, loads, fixed, load_steps=load_steps)
    t2 = time.perf_counter()
    extra = {}
    if (critical or branch == "buckled") and not res.stable:
        c = critical_load(m, loads, fixed, res)
        extra = {"critical_load_N": c["load_factor"] * float(load), "buckling_mode": c["mode"]}
    if branch == "buckled" and not res.stable:
        res = buckled_branch(m, loads, fixed, res)
    extra["branch"] = "buckled" if branch == "buckled" and res.stable and extra else "primary"
    extra["stability_time_s"] = time.perf_counter() - t2  # the critical load and branch, not in wall_time_s
    u = m.node_position(res.e, tip) - m.node_position(m.e0, tip)
    return {
        "element": element,
        "elements": int(elements),
        "model": model,
        "load": float(load),
        "tip_displacement": (frame.T @ u).tolist(),
        "newton_iterations": res.newton_iterations,
        "load_steps": res.load_steps,
        "wall_time_s": t2 - t0,
        "setup_time_s": t1 - t0,
        "solve_time_s": t2 - t1,
        "stable": res.stable,
        "negative_eigenvalues": res.negative_eigenvalues[-1],
        **extra,
        "_model": m,
        "_result": res,
    }


#: Section 7.2-7.3 pendulum presets (the thick set's elastic model is not stated; GCM as the thin one).
PENDULUM = {
    "thin": dict(E=2e7, nu=0.3, rho=7200.0, length=1.0, width=0.02, height=0.02, model="gcm"),
    "thick": dict(E=2e6, nu=0.0, rho=5400.0, length=2.0, width=0.1, height=0.1, model="gcm"),
}
GRAVITY = 9.81


def pendulum_system(element: str = "ancf24", elements: int = 5, preset: str = "thin",
                    gravity_axis: str = "y", model: str | None = None, rotation: str | None = None,
                    **model_options) -> BeamSystem:
    """The paper's pendulum as a :class:`~skfem_crbf.model.system.BeamSystem`.

    Beam along +X, spherical joint at x = 0, released from rest horizontal,
    gravity 9.81 m/s^2 along ``-gravity_axis`` (``'y'``, the vertical axis
    of the paper, or ``'z'``, which swings the beam about Y and drives Euler
    angles into their singularity).
    """
    if isinstance(preset, dict):  # a user scene: the keys of a PENDULUM entry
        missing = set(PENDULUM["thin"]) - set(preset)
        if missing:
            raise ValueError(f"pendulum scene lacks {sorted(missing)}")
        c = preset
    elif not isinstance(preset, str) or preset not in PENDULUM:
        raise ValueError(f"unknown pendulum preset {preset!r}; choose from {', '.join(PENDULUM)}")
    else:
        c = PENDULUM[preset]
    axes = {"y": 1, "z": 2}
    if not isinstance(gravity_axis, str) or gravity_axis not in axes:
        raise ValueError(f"gravity axis must be 'y' or 'z', got {gravity_axis!r}")
    elements = check_count(elements, "number of elements")
    beam = straight_beam(c["length"], elements, c["width"], c["height"])
    m = BeamModel(beam, element, Material(c["E"], c["nu"], c["rho"]), model or c["model"],
                  rotation=rotation, **model_options)
    g = np.zeros(3)
    g[axes[gravity_axis]] = -GRAVITY
    return BeamSystem(m, m.spherical_joint(0), loads=gravity(m, g))


def paper_units() -> dict:
    """Unit of every column of the paper's outputs (:func:`paper_sensors`)."""
    return {k: u for s in (NodeDisplacement(0, "tip"), Strain(0.0), Energy()) for k, u in s.columns().items()}


def paper_sensors(system: BeamSystem) -> list:
    """The paper's outputs: tip displacement (``tip_x``, ...), centre strains (``eps_xx``, ...), energies.

    The tip is the node farthest along the beam axis; the strains are taken
    at mid-span on the centreline (Figs. 6-11).
    """
    mesh = system.model.beam.mesh
    tip = int(np.argmax(mesh.p[0]))
    return [NodeDisplacement(tip, "tip"), Strain(0.5 * float(np.ptp(mesh.p[0]))), Energy()]


def run_pendulum(element: str = "ancf24", elements: int = 5, preset: str = "thin", t_end: float = 2.0,
                 dt_out: float = 0.01, integrator: str = "genalpha", gravity_axis: str = "y",
                 model: str | None = None, rotation: str | None = None, callback=None,
                 progress: bool = False, model_options: dict | None = None, rotation_warning: bool = True,
                 **integrator_options):
    """Build and integrate the pendulum; returns ``(system, result)``.

    ``result`` is a :class:`~skfem_crbf.solvers.dynamic.DynamicResult`;
    a failed run raises :class:`~skfem_crbf.solvers.dynamic.IntegrationError`
    carrying the samples so far.
    """
    from ..solvers.dynamic import simulate
    system = pendulum_system(element, elements, preset, gravity_axis, model, rotation,
                             **(model_options or {}))
    result = simulate(system, t_end, dt_out, integrator, callback=callback, progress=progress,
                      sensors=paper_sensors(system), rotation_warning=rotation_warning, **integrator_options)
    return system, result
