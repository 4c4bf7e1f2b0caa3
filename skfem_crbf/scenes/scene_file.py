"""Scenes as files: one beam with supports, bodies, loads, motions, sensors and a run (JSON).

``skfem-crbf run SCENE --out DIR`` builds the scene with :func:`load_scene`
and runs it with :func:`run_scene` (history.csv, summary.json, frames.pvd
with the bodies).  The format, with every key, is in docs/multibody.md;
the examples in ``examples/scenes/`` are complete files.  Every value is
checked, and an error names its key path (``scene.loads[1].force: ...``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..forces.follower import follower_force, line_load
from ..forces.loads import gravity, nodal_moment, point_load, scaled
from ..model.bodies import tip_body
from ..model.motion import RigidRotation
from ..model.system import BeamSystem
from ..output import sensors as sensor_lib
from ..solvers.dynamic import INTEGRATORS, integrator_options, integrator_switches, switch_allows_none
from .scene_beam import body_inertia, build_model, resolve_node as _node, wrap as _wrap
from .scene_keys import SceneError, choice, get, items, number, switch, table, text, time_function, vector

TOP_KEYS = {"title", "beam", "members", "joints", "supports", "bodies", "loads", "motions", "sensors", "simulation"}


@dataclass
class Scene:
    """A built scene: the system, what it records and how it runs."""

    system: BeamSystem
    sensors: list
    bodies: dict
    t_end: float
    dt_out: float
    integrator: str
    options: dict
    title: str = ""
    source: dict = field(default_factory=dict)


def _read(source) -> dict:
    if isinstance(source, dict):
        return source
    path = Path(source)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise SceneError(f"scene file {path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"scene file {path}: cannot be read ({exc})") from None
    return table(data, f"scene file {path}")


def _supports(model, data, path) -> np.ndarray:
    fixed = []
    for i, s in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        s = table(s, p, {"node", "type", "names"})
        k = _node(model, get(s, "node", p), f"{p}.node")
        kind = choice(get(s, "type", p), f"{p}.type", ("clamp", "spherical", "dofs"))
        if kind == "clamp":
            fixed.append(model.clamp(k))
        elif kind == "spherical":
            fixed.append(model.spherical_joint(k))
        else:
            names = [text(n, f"{p}.names[{j}]") for j, n in enumerate(items(get(s, "names", p), f"{p}.names"))]
            fixed.append(_wrap(lambda: model.dofs(k, names), f"{p}.names"))
    return np.unique(np.concatenate(fixed)) if fixed else np.zeros(0, dtype=np.int64)


def _bodies(model, data, path) -> dict:
    """Tip bodies (built here) and the model's free bodies (built with it), by name."""
    out, free = {}, iter(model.free_bodies)
    for i, b in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        name = text(get(b, "name", p, f"body{i}"), f"{p}.name")
        if name in out:
            raise SceneError(f"{p}.name: two bodies are called {name!r}")
        if get(b, "type", p, "tip") == "free":  # checked by build_model
            out[name] = next(free)
            continue
        b = table(b, p, {"type", "name", "node", "mass", "inertia", "sphere_radius", "offset"})
        mass = number(get(b, "mass", p), f"{p}.mass", positive=True)
        inertia, radius = body_inertia(b, p, mass)
        k = _node(model, get(b, "node", p), f"{p}.node")
        offset = vector(get(b, "offset", p, [0, 0, 0]), f"{p}.offset")
        out[name] = _wrap(lambda: tip_body(model, k, mass, inertia, offset, radius), p)
    return out


def _loads(model, bodies, data, path) -> list:
    loads = []
    keys = {"point": {"node", "force", "follower"}, "moment": {"node", "moment", "follower"},
            "gravity": {"g"}, "line": {"q", "from", "to"}}
    for i, d in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        kind = choice(get(table(d, p), "type", p), f"{p}.type", keys)
        d = table(d, p, keys[kind] | {"type", "time"})
        if kind == "gravity":
            g = vector(get(d, "g", p), f"{p}.g")
            parts = [gravity(model, g)] + [b.gravity(model.n_e, g) for b in bodies.values()]
        elif kind == "line":
            q = vector(get(d, "q", p), f"{p}.q")
            lo, hi = get(d, "from", p, None), get(d, "to", p, None)
            lo = -np.inf if lo is None else number(lo, f"{p}.from")
            hi = np.inf if hi is None else number(hi, f"{p}.to")
            parts = [_wrap(lambda: line_load(model, q, None if np.isinf(lo) and np.isinf(hi)
                                             else (lambda s: (s > lo) & (s < hi))), p)]
        else:
            k = _node(model, get(d, "node", p), f"{p}.node")
            key = "moment" if kind == "moment" else "force"
            v = vector(get(d, key, p), f"{p}.{key}")
            follower = get(d, "follower", p, False)
            if not isinstance(follower, bool):
                raise SceneError(f"{p}.follower: expected true or false, got {follower!r}")
            if kind == "moment":
                parts = [nodal_moment(model, k, v, follower=follower)]
            else:
                parts = [follower_force(model, k, v) if follower else point_load(model, k, v)]
        if "time" in d:
            fn = time_function(d["time"], f"{p}.time")
            parts = [scaled(x, fn) for x in parts]
        loads.extend(parts)
    return loads


def _motions(model, data, path) -> list:
    out = []
    for i, d in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        d = table(d, p, {"type", "node", "axis", "center", "angle", "names"})
        choice(get(d, "type", p), f"{p}.type", ("rotation",))
        k = _node(model, get(d, "node", p), f"{p}.node")
        names = get(d, "names", p, None)
        if names is not None:
            names = [text(n, f"{p}.names[{j}]") for j, n in enumerate(items(names, f"{p}.names"))]
        angle = time_function(get(d, "angle", p), f"{p}.angle")
        out.append(_wrap(lambda: RigidRotation(model, k, vector(get(d, "axis", p), f"{p}.axis"), angle,
                                               vector(get(d, "center", p, [0, 0, 0]), f"{p}.center"), names), p))
    return out


def _sensors(model, bodies, motions, data, path) -> list:
    keys = {"position": {"node", "name"}, "displacement": {"node", "name"}, "strain": {"s", "y", "z", "name"},
            "energy": set(), "body": {"body", "name"}, "hub_frame": {"node", "motion", "name"},
            "rotation": {"node", "name"}, "reaction": {"node", "name"}}
    out = []
    for i, d in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        kind = choice(get(table(d, p), "type", p), f"{p}.type", keys)
        d = table(d, p, keys[kind] | {"type"})
        default = {"strain": "eps", "body": get(d, "body", p, "body"), "rotation": "rotation",
                   "reaction": "reaction"}.get(kind, "node")
        name = text(get(d, "name", p, default), f"{p}.name")
        simple = {"position": sensor_lib.NodePosition, "displacement": sensor_lib.NodeDisplacement,
                  "rotation": sensor_lib.NodeRotation, "reaction": sensor_lib.JointReaction}
        if kind in simple:
            out.append(simple[kind](_node(model, get(d, "node", p), f"{p}.node"), name))
        elif kind == "strain":
            s, y, z = (number(get(d, k, p, 0.0), f"{p}.{k}") for k in ("s", "y", "z"))
            out.append(sensor_lib.Strain(s, y, z, prefix=name))
            _wrap(lambda: sensor_lib.StrainProbe(model, s, y, z), p)  # checks the point now, not mid-run
        elif kind == "energy":
            out.append(sensor_lib.Energy())
        elif kind == "body":
            b = text(get(d, "body", p), f"{p}.body")
            if b not in bodies:
                raise SceneError(f"{p}.body: no body called {b!r} (bodies: {', '.join(bodies) or 'none'})")
            out.append(sensor_lib.BodyPosition(bodies[b], name))
        else:
            j = get(d, "motion", p, 0)
            if isinstance(j, bool) or not isinstance(j, int) or not 0 <= j < len(motions):
                raise SceneError(f"{p}.motion: expected the index of a motion (0..{len(motions) - 1}), got {j!r}")
            m = motions[j]
            axis = -np.array([m.K[1, 2], m.K[2, 0], m.K[0, 1]])
            out.append(sensor_lib.RotatingFrameDisplacement(_node(model, get(d, "node", p), f"{p}.node"), m.angle,
                                                             axis, m.center, name))
    names = [c for s in out for c in s.columns()]
    dup = sorted({c for c in names if names.count(c) > 1})
    if dup:
        raise SceneError(f"{path}: two sensors write the column {dup[0]!r}; give them different names")
    return out


def load_scene(source) -> Scene:
    """Build a :class:`Scene` from a JSON file (path) or an already parsed dict."""
    data = table(_read(source), "scene", TOP_KEYS)
    model = build_model(data)
    fixed = _supports(model, get(data, "supports", "scene", []), "scene.supports")
    bodies = _bodies(model, get(data, "bodies", "scene", []), "scene.bodies")
    loads = _loads(model, bodies, get(data, "loads", "scene", []), "scene.loads")
    motions = _motions(model, get(data, "motions", "scene", []), "scene.motions")
    sens = _sensors(model, bodies, motions, get(data, "sensors", "scene", None) or
                    [{"type": "displacement", "node": "tip", "name": "tip"}, {"type": "energy"}], "scene.sensors")
    sim = table(get(data, "simulation", "scene"), "scene.simulation", {"t_end", "dt_out", "integrator", "options"})
    integrator = choice(get(sim, "integrator", "scene.simulation", "genalpha"), "scene.simulation.integrator",
                        INTEGRATORS)
    options = table(get(sim, "options", "scene.simulation", {}), "scene.simulation.options",
                    set(integrator_options(integrator)))
    switches = integrator_switches(integrator)
    options = {k: (switch(v, f"scene.simulation.options.{k}", switch_allows_none(integrator, k)) if k in switches else
                   number(v, f"scene.simulation.options.{k}")) for k, v in options.items()}
    tips = [b for b in bodies.values() if all(b is not f for f in model.free_bodies)]
    system = _wrap(lambda: BeamSystem(model, fixed, loads=loads, motions=motions, bodies=tips), "scene")
    return Scene(system, sens, bodies, number(get(sim, "t_end", "scene.simulation"), "scene.simulation.t_end",
                                              positive=True),
                 number(get(sim, "dt_out", "scene.simulation", 0.01), "scene.simulation.dt_out", positive=True),
                 integrator, options, text(get(data, "title", "scene", "scene"), "scene.title"), data)


def run_scene(scene: Scene, out, progress: bool = True, frame_every: int = 5, vtk: bool = True):
    """Run a scene into the folder ``out`` (history.csv, summary.json, frames.pvd); ``(result, failure)``."""
    from ..output.record import record_run
    return record_run(scene.system, out, scene.t_end, scene.dt_out, scene.integrator, scene.sensors,
                      scene.options, frame_every=frame_every, vtk=vtk, progress=progress,
                      summary={"title": scene.title, "scene": scene.source}, bodies=list(scene.bodies.values()))
