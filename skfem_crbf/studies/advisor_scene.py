"""Scene files in the advisor: probe any scene of the scene-file format by editing its beam.

A scene file (``docs/multibody.md``) fixes everything except what the
advisor chooses: ``beam.element``, the mesh (``beam.elements``, or every
``members[i].elements`` scaled together) and ``beam.integration``.  A probe
is the scene with those three edited, run as ``skfem-crbf run`` runs it
(its integrator and options, :func:`~skfem_crbf.solvers.dynamic.simulate`);
its value is the history of the sensor columns the quantity names: one
column (``tip_y``) or a sensor's prefix (``tip``: ``tip_x, tip_y, tip_z``).

*Mesh.*  The scene's own member counts divided by their greatest common
divisor are its pattern ``r`` (one beam: ``r = (1,)``); the advisor's ``n``
means ``n r_i`` elements on member i, so one beam gets n elements and two
equal members n each.  A node given by an index would name a different
point on every mesh, so indices are first rewritten as arc lengths on the
scene's own mesh; a mesh without a node at one of those arc lengths (or at
an ``{"s": ...}`` of the file) gives way to the next finer mesh that has one.

*Elements.*  ``beam.rotation`` is dropped for elements without rotation
parameters; CRBF elements keep the scene's or take their default (Euler
angles ``euler_xyz``, which also suit spinning scenes: a rotation vector is
singular at 2 pi).  Coordinate ``names`` of motions and ``dofs`` supports are
those of the scene's own element; the section's orientation is ``r_y, r_z``
on ANCF nodes and ``theta`` on CRBF nodes, so each stands for the other (as
``examples/spin_up.py`` clamps its beam to the hub on every element).  An
element that cannot take the scene (a name it has no counterpart for, a
revolute joint on nodes without Euler angles) fails when the scene is built
or at its first step: :meth:`SceneProbes.check` returns the reason and the
advisor skips that element.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..elements.registry import element_map, element_spec

#: the reference mesh is this times the finest probe of the reference element (the pendulum's: 55 ~ 3 x 18)
REFERENCE_FACTOR = 3
#: the section's orientation: ANCF gradients or CRBF angles, whichever the element's nodes have
SECTION = ("r_y", "r_z", "theta")


def is_scene_file(scene) -> bool:
    """True for a dict or a JSON file holding one object with a ``beam`` key (the scene-file format)."""
    if isinstance(scene, dict):
        return "beam" in scene
    try:
        data = json.loads(Path(scene).read_text(encoding="utf-8"))
    except (OSError, ValueError, TypeError):
        return False  # the older pendulum-parameter reader says what is wrong with it
    return isinstance(data, dict) and "beam" in data


def quantity_columns(quantity, columns, where: str) -> tuple:
    """The columns named by ``quantity``: one column, or every ``quantity_*`` column; a one-line error otherwise."""
    if isinstance(quantity, str) and quantity in columns:
        return (quantity,)
    picked = tuple(c for c in columns if isinstance(quantity, str) and quantity and c.startswith(quantity + "_"))
    if not picked:
        prefixes = sorted({c.rsplit("_", 1)[0] for c in columns if "_" in c})
        raise ValueError(f"quantity {quantity!r}: {where} records {', '.join(columns)} "
                         f"(or give a sensor's prefix: {', '.join(prefixes)})")
    return picked


@dataclass
class SceneProbes:
    """A scene file prepared for probing: its data, mesh pattern and the quantity's columns."""

    data: dict
    name: str
    pattern: tuple
    base: int
    columns: tuple
    arcs: list  # (member index or None, arc length / member length) of every node given by an arc length
    failures: dict = field(default_factory=dict)

    @property
    def integrator(self) -> str:
        """The scene's time integrator (every probe and the advice use it)."""
        return self.data["simulation"].get("integrator", "genalpha")

    def mesh(self, n: int) -> list[int]:
        """Elements of every member for the advisor's ``n``."""
        return [n * r for r in self.pattern]

    def valid(self, n: int) -> int:
        """The coarsest mesh ``>= n`` with a node at every arc length the scene names."""
        for k in range(max(1, int(n)), math.ceil(n / self.base) * self.base + 1):
            counts = self.mesh(k)
            if all(abs(f * counts[m or 0] - round(f * counts[m or 0])) <= 1e-9 * counts[m or 0]
                   for m, f in self.arcs):
                return k
        return math.ceil(n / self.base) * self.base  # a multiple of the scene's own mesh, which it built with

    def scene(self, element: str, n: int, integration: str, t_end: float | None = None) -> dict:
        """The scene dict of one probe."""
        d = copy.deepcopy(self.data)
        beam = d["beam"]
        beam["element"], beam["integration"] = element, integration
        if element_spec(element).has_rotation:
            beam.setdefault("rotation", element_spec(element).default_rotation)
        else:
            beam.pop("rotation", None)
        for item in _named(d):
            item["names"] = _names_for(item["names"], element)[0]
        if "members" in d:
            for m, k in zip(d["members"], self.mesh(n)):
                m["elements"] = k
        else:
            beam["elements"] = n
        if t_end is not None:
            d["simulation"]["t_end"] = t_end
        return d

    def check(self, element: str, integration: str, n: int) -> str | None:
        """Why ``element`` cannot run the scene (built on ``n`` elements, one output interval), or None.

        The short run also compiles the element's kernels, which would
        otherwise be timed with its first probe.
        """
        dt = float(self.data["simulation"].get("dt_out", 0.01))
        for item in _named(self.data):
            missing = _names_for(item["names"], element)[1]
            if missing:
                have = ", ".join(dict.fromkeys(x.split("^")[0] for x in element_map(element).names))
                return (f"its nodes have no {', '.join(missing)} (they have {have}), named in the scene's "
                        f"{item['names']}")
        try:
            res = _run(self.scene(element, n, integration, dt))
        except ValueError as exc:
            return str(exc).splitlines()[0].removeprefix("scene: ")
        return None if res.completed else res.message

    def evaluate(self, element: str, n: int, integration: str, cache) -> tuple:
        """(history of the columns, samples x columns, or None if the run failed; wall time) of one probe."""
        from .versioning import cached_json
        from .versioning import code_version
        d = self.scene(element, n, integration)
        digest = hashlib.sha1(json.dumps({"scene": d, "code": code_version()}, sort_keys=True).encode()).hexdigest()
        path = Path(cache) / f"scene-{element}-{integration}-n{n}-{digest[:10]}.json"

        def run():
            res = _run(d)
            return {"completed": bool(res.completed), "wall_time_s": float(res.wall_time_s),
                    "message": res.message, "history": {k: np.asarray(v, float).tolist()
                                                        for k, v in res.history.items()}}
        r = cached_json(path, run)
        if not r["completed"]:
            self.failures[(element, integration)] = r["message"]
            return None, r["wall_time_s"]
        return np.column_stack([r["history"][c] for c in self.columns]), r["wall_time_s"]

    def reference(self, element: str, probes: tuple, advised: int, cache):
        """The reference history: ``element`` (full rules) on :data:`REFERENCE_FACTOR` times its finest probe,
        and at least twice the advised mesh."""
        n = self.valid(max(REFERENCE_FACTOR * max(probes), 2 * advised))
        value, _ = self.evaluate(element, n, "full", cache)
        if value is None:
            raise RuntimeError(f"reference run ({element}, {n} elements) failed: "
                               f"{self.failures.get((element, 'full'), 'no message')}")
        return value


def _run(data: dict):
    """Build and run a scene dict; a failed integration returns its partial result."""
    from ..scenes.scene_file import load_scene
    from ..solvers.dynamic import simulate
    from ..solvers.errors import IntegrationError
    s = load_scene(data)
    try:
        with warnings.catch_warnings():  # coarse probes turn their sections far: expected, not news
            warnings.simplefilter("ignore")
            return simulate(s.system, s.t_end, s.dt_out, s.integrator, sensors=s.sensors, rotation_warning=False,
                            **s.options)
    except IntegrationError as exc:
        return exc.result


def _named(data: dict) -> list:
    """Motions and ``dofs`` supports that name coordinates."""
    return [x for x in (data.get("motions") or []) + (data.get("supports") or []) if x.get("names") is not None]


def _names_for(names: list, element: str) -> tuple[list, list]:
    """``names`` on ``element``'s nodes (the section's coordinates for each other) and those it has not."""
    own = {n.split("^")[0] for n in element_map(element).names}
    out = []
    for n in names:
        out += [x for x in SECTION if x in own] if n in SECTION and n not in own else [n]
    out = list(dict.fromkeys(out))
    return out, [n for n in out if n.split("^")[0] not in own]


def _node_slots(data: dict):
    """``(container, key)`` of every node reference of a scene dict."""
    for part in ("supports", "bodies", "loads", "motions", "sensors"):
        for item in data.get(part) or []:
            if "node" in item:
                yield item, "node"
    for j in data.get("joints") or []:
        for key in ("a", "b"):
            yield j, key


def _by_arc(beam, k: int, member: int | None):
    """Node ``k`` of the scene's own mesh (an index into ``member``, or the whole mesh) as a mesh-free NODE."""
    first, last = beam.members[member] if member is not None else (0, beam.nnodes - 1)
    k = first + k % (last - first + 1)
    if member is None and beam.members:  # a global index: say which member it is on
        member = next(i for i, (a, b) in enumerate(beam.members) if a <= k <= b)
        first, last = beam.members[member]
    local = "root" if k == first else "tip" if k == last else {"s": float(beam.s[k] - beam.s[first])}
    return local if member is None else {"member": member, "node": local}


def _arcs(data: dict, beam) -> list:
    """``(member, s / length)`` of every node given by an arc length (after :func:`_by_arc`)."""
    out = []
    for item, key in _node_slots(data):
        v, member = item[key], None
        if isinstance(v, dict) and "member" in v:
            v, member = v["node"], v["member"]
        if isinstance(v, dict) and "s" in v:  # not {"body": name}, a free body's node on every mesh
            first, last = beam.members[member] if member is not None else (0, beam.nnodes - 1)
            out.append((member, v["s"] / float(beam.s[last] - beam.s[first])))
    return out


def prepare(path, quantity, t_end: float | None = None) -> SceneProbes:
    """A scene file (or dict) checked and prepared for probing, with the columns ``quantity`` names."""
    from ..scenes.scene_file import load_scene
    name = "scene" if isinstance(path, dict) else str(path)
    data = copy.deepcopy(path) if isinstance(path, dict) else json.loads(Path(path).read_text(encoding="utf-8"))
    try:
        scene = load_scene(data)
        if t_end is not None:
            if isinstance(t_end, bool) or not isinstance(t_end, (int, float)) or not scene.dt_out <= t_end < math.inf:
                raise ValueError(f"t_end: expected a time >= the output interval {scene.dt_out:g} s, got {t_end!r}")
            data["simulation"]["t_end"] = float(t_end)
    except ValueError as exc:
        raise ValueError(f"scene file {name}: {exc}" if name != "scene" else str(exc)) from None
    beam = scene.system.model.beam
    for item, key in _node_slots(data):
        v = item[key]
        if isinstance(v, dict) and "member" in v and isinstance(v["node"], int):
            item[key] = _by_arc(beam, v["node"], v["member"])
        elif isinstance(v, int) and not isinstance(v, bool):
            item[key] = _by_arc(beam, v, None)
    counts = [int(m["elements"]) for m in data["members"]] if "members" in data else [int(data["beam"]["elements"])]
    g = math.gcd(*counts)
    columns = quantity_columns(quantity, [c for s in scene.sensors for c in s.columns()],
                               f"scene file {name}" if name != "scene" else "the scene")
    return SceneProbes(data, name, tuple(c // g for c in counts), g, columns, _arcs(data, beam))
