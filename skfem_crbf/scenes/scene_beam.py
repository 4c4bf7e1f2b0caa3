"""The model of a scene file: one beam or several members with joints, a material or section properties.

``beam`` holds the model keys (element, elastic model, integration,
rotations, and either ``width``, ``height`` and ``material`` or ``section``:
EA, GA, EIy, EIz, GJ, rhoA, rhoIy, rhoIz) and, for a single beam, its
geometry (length, elements, origin, direction, normal).  With ``members``
(a list of geometries) the scene has several beams in one model, joined by
``joints`` (``{"type": "spherical" | "revolute" | "rigid", "a": NODE, "b":
NODE}``).  A NODE is an index, ``"root"`` (node 0), ``"tip"`` (the last
node), ``{"s": arc length}``, ``{"member": k, "node": "root" | "tip" |
index}`` or ``{"body": name}``, the node of a free body: ``bodies`` entries
of ``"type": "free"`` join the model as free rigid bodies
(:func:`~skfem_crbf.model.free_bodies.free_body`), which joints may name.
"""
from __future__ import annotations

import numpy as np

from ..elements.registry import ELEMENTS
from ..forces.integration import INTEGRATIONS
from ..forces.material import MODELS, Material
from ..forces.section import BeamSection, continuum_section
from ..model.section_model import check_rigid_sections
from ..kinematics.geometry import join_beams, straight_beam
from ..kinematics.joints import JOINT_KINDS, Joint
from ..kinematics.rotations import ROTATIONS
from ..model.beam import BeamModel
from ..model.bodies import sphere_inertia
from ..model.free_bodies import free_body
from .scene_keys import SceneError, choice, count, get, items, node, number, table, text, vector

GEOMETRY_KEYS = {"length", "elements", "origin", "direction", "normal"}
MODEL_KEYS = {"element", "width", "height", "material", "section", "elastic_model", "integration", "rotation",
              "rotation_frame"}
SECTION_KEYS = {"EA", "GA", "EIy", "EIz", "GJ", "rhoA", "rhoIy", "rhoIz"}


def wrap(build, path):
    """Run ``build``; a ValueError or TypeError from the package gets the key path in front."""
    try:
        return build()
    except SceneError:
        raise
    except (ValueError, TypeError) as exc:
        raise SceneError(f"{path}: {exc}") from None


def _section(d, path):
    """``(width, height, material, model options)`` from width/height/material or section properties."""
    model = choice(get(d, "elastic_model", path, "ecm"), f"{path}.elastic_model", MODELS)
    if "section" in d:
        clash = sorted({"width", "height", "material"} & set(d))
        if clash:
            raise SceneError(f"{path}: give section properties or {', '.join(clash)}, not both")
        sec = table(d["section"], f"{path}.section", SECTION_KEYS)
        values = {k: number(v, f"{path}.section.{k}") for k, v in sec.items()}
        section = wrap(lambda: BeamSection(**values), f"{path}.section")
        cs = continuum_section(section, model)
        return cs.width, cs.height, cs.material, {"model": model, "k2": cs.k, "k3": cs.k,
                                                   "rotary_inertia": cs.rotary_inertia}
    mat = table(get(d, "material", path), f"{path}.material", {"E", "nu", "rho"})
    material = Material(number(get(mat, "E", f"{path}.material"), f"{path}.material.E", positive=True),
                        number(get(mat, "nu", f"{path}.material", 0.0), f"{path}.material.nu"),
                        number(get(mat, "rho", f"{path}.material"), f"{path}.material.rho", positive=True))
    return (number(get(d, "width", path), f"{path}.width", positive=True),
            number(get(d, "height", path), f"{path}.height", positive=True), material, {"model": model})


def _geometry(g, path, width, height):
    return straight_beam(number(get(g, "length", path), f"{path}.length", positive=True),
                         count(get(g, "elements", path), f"{path}.elements"), width, height,
                         origin=vector(get(g, "origin", path, [0, 0, 0]), f"{path}.origin"),
                         direction=vector(get(g, "direction", path, [1, 0, 0]), f"{path}.direction"),
                         normal=vector(get(g, "normal", path, [0, 1, 0]), f"{path}.normal"))


def build_model(data: dict) -> BeamModel:
    """The :class:`BeamModel` of a scene dict (keys ``beam``, ``members``, ``joints``)."""
    members = get(data, "members", "scene", None)
    d = table(get(data, "beam", "scene"), "scene.beam", MODEL_KEYS | (GEOMETRY_KEYS if members is None else set()))
    width, height, material, options = _section(d, "scene.beam")
    free = _free_bodies(get(data, "bodies", "scene", []), "scene.bodies")
    if members is None:
        if "joints" in data and not free:
            raise SceneError("scene.joints: joints need several members (scene.members) or a free body")
        beam = wrap(lambda: _geometry(d, "scene.beam", width, height), "scene.beam")
    else:
        parts = [wrap(lambda g=g, i=i: _geometry(table(g, f"scene.members[{i}]", GEOMETRY_KEYS),
                                               f"scene.members[{i}]", width, height), f"scene.members[{i}]")
                 for i, g in enumerate(items(members, "scene.members"))]
        if len(parts) < 2:
            raise SceneError("scene.members: give two or more members (or one beam in scene.beam)")
        beam = join_beams(*parts)
    element = choice(get(d, "element", "scene.beam", "ancf24"), "scene.beam.element", ELEMENTS)
    if "section" in d:
        check_rigid_sections(element, material, options["model"], "scene.beam.section")
    rotation = get(d, "rotation", "scene.beam", None)
    if rotation is not None:
        if not ELEMENTS[element].has_rotation:
            raise SceneError(f"scene.beam.rotation: element {element!r} has no rotation parameters")
        rotation = choice(rotation, "scene.beam.rotation", ROTATIONS)
    names = [b.name for b in free]
    joints = []
    for i, j in enumerate(items(get(data, "joints", "scene", None), "scene.joints")):
        p = f"scene.joints[{i}]"
        j = table(j, p, {"type", "a", "b"})
        kind = choice(get(j, "type", p), f"{p}.type", JOINT_KINDS)
        a, b = (resolve_node_in(beam, get(j, key, p), f"{p}.{key}", names) for key in ("a", "b"))
        joints.append(wrap(lambda: Joint(kind, a, b), p))
    model = options.pop("model")
    return wrap(lambda: BeamModel(
        beam, element, material, model, rotation=rotation, joints=joints, free_bodies=free,
        integration=choice(get(d, "integration", "scene.beam", "full"), "scene.beam.integration", INTEGRATIONS),
        rotation_frame=choice(get(d, "rotation_frame", "scene.beam", "reference"), "scene.beam.rotation_frame",
                              ("reference", "global")), **options), "scene")


def body_inertia(b: dict, path: str, mass: float):
    """The inertia tensor of a scene body entry: ``inertia`` (3 x 3) or ``sphere_radius``, or None."""
    radius, inertia = get(b, "sphere_radius", path, None), get(b, "inertia", path, None)
    if radius is not None and inertia is not None:
        raise SceneError(f"{path}: give inertia or sphere_radius, not both")
    if radius is not None:
        return sphere_inertia(mass, number(radius, f"{path}.sphere_radius", positive=True)), radius
    if inertia is not None:
        rows = items(inertia, f"{path}.inertia")
        if len(rows) != 3:
            raise SceneError(f"{path}.inertia: expected a 3 x 3 tensor, got {inertia!r}")
        inertia = [vector(r, f"{path}.inertia[{j}]") for j, r in enumerate(rows)]
    return inertia, None


FREE_BODY_KEYS = {"type", "name", "position", "mass", "inertia", "sphere_radius", "offset", "rotation"}


def _free_bodies(data, path) -> list:
    """The ``bodies`` entries of ``"type": "free"`` as free bodies, in order (their names checked by the caller)."""
    out = []
    for i, b in enumerate(items(data, path)):
        p = f"{path}[{i}]"
        if choice(get(table(b, p), "type", p, "tip"), f"{p}.type", ("tip", "free")) != "free":
            continue
        b = table(b, p, FREE_BODY_KEYS)
        mass = number(get(b, "mass", p), f"{p}.mass", positive=True)
        inertia, radius = body_inertia(b, p, mass)
        if inertia is None:
            raise SceneError(f"{p}: a free body needs inertia or sphere_radius")
        rotation = choice(get(b, "rotation", p, "rotation_vector"), f"{p}.rotation", ROTATIONS)
        out.append(wrap(lambda: free_body(vector(get(b, "position", p), f"{p}.position"), mass, inertia,
                                          vector(get(b, "offset", p, [0, 0, 0]), f"{p}.offset"),
                                          rotation=rotation, radius=radius,
                                          name=text(get(b, "name", p, f"body{i}"), f"{p}.name")), p))
    return out


def resolve_node_in(beam, value, path: str, bodies=()) -> int:
    """A node index of ``beam`` from a scene NODE (see the module doc); ``bodies`` the free bodies' names."""
    if isinstance(value, dict) and "body" in value:
        name = get(table(value, path, {"body"}), "body", path)
        if name not in bodies:
            raise SceneError(f"{path}.body: no free body called {name!r} (free bodies: {', '.join(bodies) or 'none'})")
        return beam.nnodes + list(bodies).index(name)
    if isinstance(value, dict) and "member" in value:
        value = table(value, path, {"member", "node"})
        k = value["member"]
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(beam.members):
            raise SceneError(f"{path}.member: expected a member index in 0..{len(beam.members) - 1}, got {k!r}")
        first, last = beam.members[k]
        local = get(value, "node", path)
        n = last - first + 1
        return first + node(local, f"{path}.node", n, 1.0) if not isinstance(local, dict) else \
            first + node(local, f"{path}.node", n, float(beam.s[last] - beam.s[first]))
    if beam.members and isinstance(value, dict):
        raise SceneError(f"{path}: with several members give {{\"member\": k, \"node\": ...}}")
    return node(value, path, beam.nnodes, float(np.ptp(beam.s)))


def resolve_node(model, value, path: str) -> int:
    """A node index of ``model``'s mesh (or of a free body) from a scene NODE."""
    return resolve_node_in(model.beam, value, path, [b.name for b in model.free_bodies])
