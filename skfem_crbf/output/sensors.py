"""Sensors: what a dynamic run records at every sample (``simulate(..., sensors=[...])``).

A sensor is any object with ``columns() -> {column: unit}`` and
``measure(system, q, v, t) -> {column: value}``; the history and
``history.csv`` are named after the columns.  The paper's outputs are two
of them: :class:`NodeDisplacement` at the tip and :class:`Strain` at
mid-span (:func:`skfem_crbf.scenes.paper.paper_sensors`).
"""
from __future__ import annotations

import weakref

from typing import Protocol

import numpy as np
from skfem import CellBasis

from ..model.system import ENERGY_COLUMNS
from ..solvers.samples import block_energies

from ..forces.quadrature import build_rule
from ..kinematics.lru import LRUCache
from ..model.caches import register_cache
from ..kinematics.rotations import rotation_about, skew as skew_matrix
from .sample_kernels import probe_strain, probe_strains


class Sensor(Protocol):
    """The sensor protocol.

    A sensor may also have ``measure_block(system, block) -> {column:
    array}``, the same values at every sample of a
    :class:`~skfem_crbf.solvers.samples.SampleBlock`; ``simulate`` then
    asks it once per block of samples instead of once per sample.
    """

    def columns(self) -> dict[str, str]:
        """Column names and their units, in recording order."""

    def measure(self, system, q: np.ndarray, v: np.ndarray, t: float) -> dict[str, float]:
        """Values of the columns at a sample (free coordinates q, velocities v, time t)."""


AXES = ("x", "y", "z")


def _per_model(sensor, model, build):
    """``build(model)``, once per model: looked up at the first sample, not at every one.

    A sensor may measure several systems in turn (studies reuse them), so
    the value is kept together with the model it belongs to.
    """
    cached = sensor.__dict__.get("_cached")
    if cached is None or cached[0] is not model:
        cached = sensor._cached = (model, build(model))
    return cached[1]


def _node_index(sensor, model) -> int:
    """Mesh index of the sensor's node (``model.nodes`` checks it, and costs more than a sample)."""
    return _per_model(sensor, model, lambda m: int(m.nodes(sensor.node)[0]))


class NodePosition:
    """Position r of a node (m), columns ``<name>_x``, ``<name>_y``, ``<name>_z``."""

    unit = "m"

    def __init__(self, node: int, name: str = "node"):
        self.node, self.name = int(node), str(name)

    def columns(self) -> dict[str, str]:
        return {f"{self.name}_{a}": self.unit for a in AXES}

    def _position(self, system, q, t):
        return system.model.node_position(system.ancf(q, t), _node_index(self, system.model))

    def measure(self, system, q, v, t) -> dict[str, float]:
        return dict(zip(self.columns(), self._position(system, q, t)))

    def _positions(self, system, block):
        k = _node_index(self, system.model)
        return np.array([system.model.node_position(e, k) for e in block.e]).reshape(len(block), 3)

    def measure_block(self, system, block) -> dict[str, np.ndarray]:
        """:meth:`measure` at every sample of a :class:`~skfem_crbf.solvers.samples.SampleBlock`."""
        return dict(zip(self.columns(), self._positions(system, block).T))


class NodeDisplacement(NodePosition):
    """Displacement of a node from its reference position (m)."""

    def _reference(self, model):
        return model.node_position(model.e0, _node_index(self, model))

    def measure(self, system, q, v, t) -> dict[str, float]:
        return dict(zip(self.columns(), self._position(system, q, t) - self._reference(system.model)))

    def measure_block(self, system, block) -> dict[str, np.ndarray]:
        return dict(zip(self.columns(), (self._positions(system, block) - self._reference(system.model)).T))


class BodyPosition:
    """Centre of mass of a rigid body (:func:`~skfem_crbf.model.bodies.tip_body`), m."""

    def __init__(self, body, name: str = "body"):
        self.body, self.name = body, str(name)

    def columns(self) -> dict[str, str]:
        return {f"{self.name}_{a}": "m" for a in AXES}

    def measure(self, system, q, v, t) -> dict[str, float]:
        return dict(zip(self.columns(), self.body.position(system.ancf(q, t))))


class RotatingFrameDisplacement:
    """Displacement of a node in a frame turning by ``angle(t)`` about ``axis`` through ``center`` (m).

    ``u = R(angle)^T (x - c) - (x0 - c)``: for a beam on a spinning hub the
    components along the reference axes are the axial and transverse
    deflection seen from the hub (Simo & Vu-Quoc's spin-up output).
    """

    def __init__(self, node: int, angle, axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0), name: str = "node"):
        axis = np.asarray(axis, dtype=float)
        if axis.shape != (3,) or not np.linalg.norm(axis) > 0 or not callable(angle):
            raise ValueError("a rotating frame needs a non-zero axis (3,) and an angle function of time")
        self.node, self.angle, self.name = int(node), angle, str(name)
        self.K = skew_matrix(axis / np.linalg.norm(axis))
        self.center = np.asarray(center, dtype=float)

    def columns(self) -> dict[str, str]:
        return {f"{self.name}_{a}": "m" for a in AXES}

    def measure(self, system, q, v, t) -> dict[str, float]:
        model = system.model
        k = _node_index(self, model)
        R = rotation_about(self.K, float(self.angle(t)))
        x = model.node_position(system.ancf(q, t), k) - self.center
        u = R.T @ x - (model.node_position(model.e0, k) - self.center)
        return dict(zip(self.columns(), u))


class NodeRotation:
    """Rotation of a node's cross-section from its reference, as a rotation vector (rad).

    The section frame is ``(a2 x a3, a2, a3)`` made orthonormal (Gram-Schmidt
    on a2, a3; exact for CRBF nodes), and the rotation ``A A0^T`` is
    reported by its axis times its angle (at most pi).
    """

    def __init__(self, node: int, name: str = "rotation"):
        self.node, self.name = int(node), str(name)

    def columns(self) -> dict[str, str]:
        return {f"{self.name}_{a}": "rad" for a in AXES}

    def _frame(self, model, e, k):
        names = model.elem.dofnames
        E = np.asarray(e).reshape(model.layout.nnodes, -1, 3)[k]
        a2, a3 = E[names.index("r_y")], E[names.index("r_z")]
        a2 = a2 / np.linalg.norm(a2)
        a3 = a3 - (a3 @ a2) * a2
        a3 = a3 / np.linalg.norm(a3)
        return np.column_stack([np.cross(a2, a3), a2, a3])

    def measure(self, system, q, v, t) -> dict[str, float]:
        from scipy.spatial.transform import Rotation
        model = system.model
        k, A0 = _per_model(self, model, self._reference)
        R = self._frame(model, system.ancf(q, t), k) @ A0.T
        return dict(zip(self.columns(), Rotation.from_matrix(R).as_rotvec()))

    def _reference(self, model):
        k = int(model.nodes(self.node)[0])
        return k, self._frame(model, model.e0, k)


class JointReaction:
    """Force (N) that a joint or support exerts on one node, from Newton's law at the node's position.

    ``F = (M e'' + f_int - F_ext)`` at the node's position rows: for a joint
    between members a and b the force on member b's node (member a's node
    feels ``-F``); for a supported node the support's reaction.  It costs
    one acceleration solve per sample.
    """

    def __init__(self, node: int, name: str = "reaction"):
        self.node, self.name = int(node), str(name)

    def columns(self) -> dict[str, str]:
        return {f"{self.name}_{a}": "N" for a in AXES}

    def measure(self, system, q, v, t) -> dict[str, float]:
        k = _node_index(self, system.model) * system.model.layout.ne
        return dict(zip(self.columns(), system.ancf_residual(q, v, t)[k:k + 3]))


class Strain:
    """Green-Lagrange tensor strains ``eps_xx``, ``eps_xy``, ``eps_xz`` (-) at a material point.

    ``prefix`` names the columns (``<prefix>_xx``, ...); see :class:`StrainProbe`
    for ``s``, ``y``, ``z``.
    """

    def __init__(self, s: float, y: float = 0.0, z: float = 0.0, prefix: str = "eps"):
        self.s, self.y, self.z, self.prefix = float(s), float(y), float(z), str(prefix)

    def columns(self) -> dict[str, str]:
        return {f"{self.prefix}_{c}": "-" for c in ("xx", "xy", "xz")}

    def _probe(self, model):
        return _per_model(self, model, lambda m: strain_probe(m, self.s, self.y, self.z))

    def measure(self, system, q, v, t) -> dict[str, float]:
        eps = self._probe(system.model).strain(system.ancf(q, t))
        return dict(zip(self.columns(), (eps[0], 0.5 * eps[3], 0.5 * eps[4])))

    def measure_block(self, system, block) -> dict[str, np.ndarray]:
        eps = self._probe(system.model).strains(block.e).reshape(len(block), -1)
        return dict(zip(self.columns(), (eps[:, 0], 0.5 * eps[:, 3], 0.5 * eps[:, 4])))


class Energy:
    """Kinetic, strain and load-potential energy and their sum (J).

    The potential is that of the steady conservative loads (gravity, dead
    point forces and line loads); a time-scaled or follower load has none
    and does work instead, so the total changes while such a load acts.
    """

    def columns(self) -> dict[str, str]:
        return dict(ENERGY_COLUMNS)

    def measure(self, system, q, v, t) -> dict[str, float]:
        return system.energies(q, v, t)

    def measure_block(self, system, block) -> dict[str, np.ndarray]:
        return block_energies(system, block)


#: the probes of each live model, by point: a new sensor on the same model (every run of a study builds its
#: sensors afresh) finds its probe instead of building a scikit-fem basis again (a few milliseconds)
_PROBES = weakref.WeakKeyDictionary()
#: probes by what they are made of, for a model built again from the same inputs (the peer runs and sweeps
#: build one per run)
_PROBE_CACHE = LRUCache(64)


def strain_probe(model, s: float, y: float = 0.0, z: float = 0.0) -> "StrainProbe":
    """The :class:`StrainProbe` of ``model`` at (s, y, z), built once per model and point."""
    probes = _PROBES.setdefault(model, {})
    key = (float(s), float(y), float(z))
    if key not in probes:
        mesh, cls = model.beam.mesh, type(model.elem)
        content = (cls.__module__, cls.__qualname__, mesh.p.shape, mesh.p.tobytes(), mesh.t.shape,
                   mesh.t.tobytes(), model.e0.tobytes(), model.element_dofs.shape, model.element_dofs.tobytes(),
                   float(model.beam.width), float(model.beam.height), key)
        probe = _PROBE_CACHE.get(content)
        if probe is None:
            probe = _PROBE_CACHE.put(content, StrainProbe(model, *key).share())
        probes[key] = probe
    return probes[key]


def clear_probe_cache() -> None:
    """Empty the probes kept by content (:func:`skfem_crbf.model.caches.clear_setup_caches` calls it)."""
    _PROBE_CACHE.clear()


register_cache(clear_probe_cache)


class StrainProbe:
    """Green-Lagrange strain at arc length ``s`` and section point (y, z).

    The strain is measured in the local reference frame of the beam (x
    along the axis).  If ``s`` falls on a node shared by two elements the
    two one-sided values are averaged (the linear elements' r_x, and so
    their strain, jumps at nodes).

    Parameters
    ----------
    model
        :class:`~skfem_crbf.model.beam.BeamModel`.
    s
        Arc length in [0, L] (the mesh coordinate).
    y, z
        Section coordinates along d2 and d3 (default: the centroid).
    """

    def __init__(self, model, s: float, y: float = 0.0, z: float = 0.0):
        mesh = model.beam.mesh
        x0, x1 = mesh.p[0, mesh.t[0]], mesh.p[0, mesh.t[1]]
        lo, hi = np.minimum(x0, x1), np.maximum(x0, x1)
        tol = 1e-10 * float(np.ptp(mesh.p[0]))
        elems = np.nonzero((lo - tol <= s) & (s <= hi + tol))[0]
        if elems.size == 0:
            raise ValueError(f"probe arc length {s!r} is outside the beam [{lo.min()}, {hi.max()}]")
        if abs(y) > model.beam.width / 2 or abs(z) > model.beam.height / 2:
            raise ValueError(f"probe point (y, z) = ({y}, {z}) lies outside the cross-section")
        E0 = model.element_coordinates(model.e0)
        g = []
        for el in elems:
            xi = np.clip((s - x0[el]) / (x1[el] - x0[el]), 0.0, 1.0)
            basis = CellBasis(mesh, type(model.elem)(), quadrature=(np.array([[xi]]), np.array([1.0])),
                              elements=np.array([el]))
            g.append(build_rule(basis, E0[[el]], [y], [z], [1.0], model.material.D()).g)
        self.elements = elems
        self.s, self.y, self.z = float(s), float(y), float(z)
        self._g = np.ascontiguousarray(np.concatenate(g, axis=0))  # (k, 1, nsh, 3)
        self._element_dofs = np.ascontiguousarray(model.element_dofs[:, elems], dtype=np.int64)

    def share(self) -> "StrainProbe":
        """This probe with its public array read-only, so that models built alike can share it.

        The private arrays stay writeable (nothing writes them): a read-only array is another type to
        the compiled kernel, which would be compiled a second time.
        """
        self.elements.setflags(write=False)
        return self

    def strain(self, e: np.ndarray) -> np.ndarray:
        """Voigt Green-Lagrange strain ``[xx, yy, zz, 2xy, 2xz, 2yz]`` of ANCF state ``e``."""
        return probe_strain(e, self._element_dofs, self._g)

    def strains(self, E: np.ndarray) -> np.ndarray:
        """:meth:`strain` of every row of ``E`` (k, n_e) in one compiled call, (k, 6)."""
        return probe_strains(E, self._element_dofs, self._g)
