"""What the advisor measures: its scenes, one configuration's value and time, errors and limits.

A *configuration* is an element type, a number of elements and an
integration option (``'full'`` or ``'selective'``, see
:mod:`skfem_crbf.forces.integration`).  :func:`evaluate` returns its value
(the cantilever's tip deflection or mid-span strain, a number; the
pendulum's tip-X or strain history, an array) and wall time;
:func:`reference_value` the fine ANCF24 value every error is measured
against.  Both options converge to the same limit (the selective rules are
consistent, they only drop spurious energy), so the reference is ANCF24
with the paper's ``full`` rules for either option.

A scene file of the scene-file format is the third kind, ``'scene'``: its
probes and values (histories of sensor columns) are in
:mod:`.advisor_scene`, and its errors are NRMSE like the pendulum's.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..elements.registry import element_spec
from .versioning import cached_json
from .static_tables import observed_order, richardson_extrapolate

SCENES = ("cantilever-small", "cantilever-large", "pendulum-thin", "pendulum-thick")
Q_MIN = 2.0  # coarse probes are pre-asymptotic and understate the order (both parents converge at >= 2)
#: pendulum probes of the selective option, every element: without locking the linear elements
#: are in their asymptotic range on the cubic elements' meshes (their full probes need twice as many)
SELECTIVE_PROBES = (6, 12, 18)


def probe_meshes(kind: str, element: str, integration: str, params=None) -> tuple:
    """Element counts the advisor probes a configuration with (scene files: the next meshes they allow)."""
    spec = element_spec(element)
    if kind == "static":
        return spec.static_probes
    ns = spec.probes if integration == "full" else SELECTIVE_PROBES
    return tuple(sorted({params.valid(n) for n in ns})) if kind == "scene" and params is not None else ns


def scene_spec(scene, quantity: str = "tip", t_end: float | None = None):
    """(kind, parameters) of a named scene, a pendulum-parameter JSON file or a scene file (``'scene'``).

    ``quantity`` and ``t_end`` matter for scene files only: the sensor
    column(s) to get right, checked here, and an end time for the probes.
    """
    from .advisor_scene import is_scene_file, prepare
    if isinstance(scene, dict) and is_scene_file(scene):
        return "scene", prepare(scene, quantity, t_end)
    if not isinstance(scene, (str, Path)):
        raise ValueError(f"scene must be one of {', '.join(SCENES)} or a JSON scene file, got {scene!r}")
    scene = str(scene)
    if Path(scene).is_file() and is_scene_file(scene):
        return "scene", prepare(scene, quantity, t_end)
    if t_end is not None:
        raise ValueError(f"t_end applies to scene files only (the scene-file format, docs/multibody.md), "
                         f"not to {scene}")
    if scene in ("cantilever-small", "cantilever-large"):
        from ..scenes.paper import LARGE_LOAD, SMALL_LOAD
        return "static", {"load": SMALL_LOAD if scene.endswith("small") else LARGE_LOAD, "model": "gcm"}
    if scene in ("pendulum-thin", "pendulum-thick"):
        return "dynamic", {"preset": scene.split("-")[1]}
    path = Path(scene)
    if not path.is_file():
        raise ValueError(f"unknown scene {scene!r}: choose from {', '.join(SCENES)} or give a JSON scene file")
    try:
        spec = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"scene file {scene}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"scene file {scene}: cannot be read ({exc})") from None
    if not isinstance(spec, dict):
        raise ValueError(f"scene file {scene}: must hold one JSON object (keys kind, E, nu, rho, length, "
                         f"width, height, model), got {json.dumps(spec)[:40]}")
    kind = spec.pop("kind", "pendulum")
    if kind != "pendulum":
        raise ValueError(f"scene file {scene}: only kind 'pendulum' is supported, got {kind!r}")
    from ..forces.material import Material
    from ..kinematics.geometry import straight_beam
    from .cases import normalize
    try:
        normalize({"preset": spec})
        Material(spec["E"], spec["nu"], spec["rho"])
        straight_beam(spec["length"], 1, spec["width"], spec["height"])
        if not spec["rho"] > 0:
            raise ValueError(f"rho: a pendulum needs a positive density, got {spec['rho']!r}")
    except ValueError as exc:
        raise ValueError(f"scene file {scene}: {str(exc).removeprefix('preset: ')}") from None
    return "dynamic", {"preset": spec}


def evaluate(kind, params, element, n, quantity, cache, options=None, integration: str = "full"):
    """(value, wall time) of one configuration: a float (static) or a history (dynamic), None if it failed."""
    if kind == "scene":
        return params.evaluate(element, n, integration, cache)
    if kind == "static":
        from ..output.sensors import StrainProbe
        from ..scenes.paper import solve_cantilever
        t0 = time.perf_counter()
        r = solve_cantilever(element, n, params["load"], params["model"], integration=integration)
        wall = time.perf_counter() - t0
        if quantity == "tip":
            return r["tip_displacement"][1], wall
        m = r["_model"]
        eps = StrainProbe(m, 0.5 * float(np.ptp(m.beam.mesh.p[0])), y=m.beam.width / 2).strain(r["_result"].e)[0]
        return eps, wall
    case = {"preset": params["preset"], "element": element, "elements": n, "options": options or {}}
    if integration == "full":
        from .cases import run_case
        r = run_case(case, cache)
    else:
        r = _selective_case(case, cache)
    if not r["completed"]:
        return None, r["wall_time_s"]
    return np.asarray(r["history"]["tip_x" if quantity == "tip" else "eps_xx"]), r["wall_time_s"]


def _selective_case(case: dict, cache) -> dict:
    """A pendulum case with ``integration='selective'``, stored next to :func:`~.cases.run_case`'s files.

    The case format has no integration key, so this keeps its own file (the
    case key, which holds every parameter and the code version, plus a suffix).
    """
    from ..scenes.paper import run_pendulum
    from ..solvers.errors import IntegrationError
    from .cases import case_key, normalize
    c = normalize(case)

    def run():
        try:
            _, res = run_pendulum(c["element"], c["elements"], c["preset"], c["t_end"], c["dt_out"],
                                  c["integrator"], c["gravity_axis"], c["model"], c["rotation"],
                                  rotation_warning=False, model_options={"integration": "selective"},
                                  **c["options"])
        except IntegrationError as exc:
            res = exc.result
        return {"completed": bool(res.completed), "wall_time_s": float(res.wall_time_s), "message": res.message,
                "history": {k: np.asarray(res.history[k], float).tolist() for k in ("tip_x", "eps_xx")}}
    return cached_json(Path(cache) / f"{case_key(c)}-selective.json", run)


def error(kind, value, ref) -> float:
    """Relative error (static) or NRMSE (dynamic) of ``value`` against ``ref``; infinite for a failed run."""
    if value is None:
        return float("inf")
    if kind == "static":
        return abs(value - ref) / abs(ref)
    from .cases import nrmse
    value, ref = np.asarray(value, float), np.asarray(ref, float)
    if ref.ndim == 1:
        return nrmse(value, ref)
    # several columns (a sensor's x, y, z): RMS length of the error vector over the largest column's
    # range, so that a column that hardly moves (z in a planar scene) neither dominates nor divides by zero
    if value.shape != ref.shape:
        return float("inf")
    span = float(np.ptp(ref, axis=0).max())
    if span <= 1e-12 * max(1.0, float(np.abs(ref).max())):  # round-off only, e.g. z of a planar motion
        raise ValueError(f"the quantity does not move in the reference run (range {span:.1e}); its normalized "
                         "error is undefined: choose a column that moves")
    return float(np.sqrt(np.mean(np.sum((value - ref) ** 2, axis=1))) / span)


def extrapolate(kind, ns, values):
    """Richardson limit and order of two or three probe values (scalars or histories).

    With two probes the order is taken as :data:`Q_MIN`; with three the
    observed order is bounded below by it.
    """
    if len(ns) == 2:
        return richardson_extrapolate(ns[0], ns[1], np.asarray(values[0], float),
                                      np.asarray(values[1], float), Q_MIN), Q_MIN
    v1, v2, v3 = (np.asarray(v, float) for v in values)
    d1, d2 = np.linalg.norm(v2 - v1), np.linalg.norm(v3 - v2)
    ratio = d1 / d2 if d2 > 0 else np.inf
    p = observed_order(ns, ratio, lo=0.3, default=Q_MIN) if np.isfinite(ratio) and ratio > 1.0 else Q_MIN
    p = max(p, Q_MIN)
    return richardson_extrapolate(ns[1], ns[2], v2, v3, p), p


def reference_value(kind, params, quantity, cache, element: str = "ancf24", advised: int = 0):
    """Fine ANCF24 reference, ``full`` rules: 80 elements (static), 55 elements with 2 ms steps (dynamic).

    Scene files: ``element`` (ANCF24 unless it cannot take the scene) on three
    times its finest probe mesh and at least twice the ``advised`` mesh, with
    the scene's own integrator options.
    """
    if kind == "scene":
        return params.reference(element, probe_meshes(kind, element, "full", params), advised, cache)
    if kind == "static":
        return evaluate(kind, params, "ancf24", 80, quantity, cache)[0]
    from .cases import run_case
    from .dynamics import REFERENCE
    r = run_case({**REFERENCE, "preset": params["preset"]}, cache)
    return r["history"]["tip_x" if quantity == "tip" else "eps_xx"]
