"""Beam geometry: centreline, cross-section frames and the reference coordinates e0.

A beam is a ``MeshLine1`` in the arc length ``s`` of its centreline (the
element coordinate x of the straight configuration; scikit-fem's line mesh
must stay 1-D) plus, at every node, the reference position ``X(s)`` and an
orthonormal frame ``[t, d2, d3]`` (tangent, cross-section axes y and z).
The reference nodal coordinates ``e0`` of a parent basis follow from the
names of its nodal coordinates: ``r -> X``, ``r_x -> t``, ``r_y -> d2``,
``r_z -> d3`` (so ``X = S e0``, the reference of Eq. 25).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from skfem import MeshLine1

from .checks import ELEMENT_BYTES, SMALL_MODEL_BYTES, check_count, check_memory, check_positive, check_real

#: lengths (m) a beam may have: fourth powers of them enter the section integrals and
#: must stay far from the floating-point range
LENGTH_RANGE = (1e-30, 1e30)
#: a reference point farther than this many beam lengths from the origin leaves the
#: displacements below the round-off of the coordinates (1e-10 of the length at 1e6)
MAX_OFFSET = 1e6


def finite_vector(v, name: str) -> np.ndarray:
    """``v`` as a float 3-vector, or a ValueError naming ``name``."""
    if type(v) is tuple and len(v) == 3 and all(type(x) is float and math.isfinite(x) for x in v):
        return np.array(v)  # the common case (the defaults), as below without its checks
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)) or \
            np.asarray(v).dtype == bool or isinstance(v, (str, bytes)):
        raise ValueError(f"{name} must be three finite numbers, got {v!r}")
    return a


def _norm(v) -> float:
    with np.errstate(over="ignore", under="ignore"):  # extreme vectors are rescaled by the caller
        return float(np.linalg.norm(v))


def _unit(v, name):
    """``v / |v|`` without under- or overflow of the norm; a ValueError for a zero vector."""
    norm = _norm(v)
    if not 1e-150 < norm < 1e150:  # rescale only where the plain norm would lose digits
        if not np.any(v):
            raise ValueError(f"{name} must be non-zero, got {v.tolist()}")
        v = v / np.max(np.abs(v))
        norm = np.linalg.norm(v)
    return v / norm


def _check_positive(value, name):
    v = check_positive(value, name)
    if not LENGTH_RANGE[0] <= v <= LENGTH_RANGE[1]:
        raise ValueError(f"{name} must lie between {LENGTH_RANGE[0]:g} and {LENGTH_RANGE[1]:g}, got {value!r}")
    return v


def _check_offset(point, size, name):
    if np.abs(point).max() > MAX_OFFSET * size:
        raise ValueError(f"{name} {point.tolist()} lies more than {MAX_OFFSET:g} beam lengths from the "
                         "origin: the displacements would be below the round-off of the coordinates; "
                         "move the origin of the coordinates near the beam")


def _check_elements(n):
    n = check_count(n, "number of elements")
    if n * ELEMENT_BYTES > SMALL_MODEL_BYTES:  # reading /proc costs more than building a small model
        check_memory(n * ELEMENT_BYTES, f"a model of {n} elements", "use fewer elements")
    return n


@dataclass
class Beam:
    """A beam: mesh in arc length, node positions and frames, cross-section.

    Attributes
    ----------
    mesh : MeshLine1
        Mesh in the arc-length coordinate, vertices ``s``.
    X : ndarray (nnodes, 3)
        Reference centreline positions.
    frames : ndarray (nnodes, 3, 3)
        Columns ``[t, d2, d3]``: unit tangent and cross-section axes.
    width, height : float
        Section size along d2 (W, y) and d3 (H, z).
    members : tuple of (first node, last node)
        The beams of a mesh made by :func:`join_beams` (empty for one beam).
    """

    mesh: MeshLine1
    X: np.ndarray
    frames: np.ndarray
    width: float
    height: float
    members: tuple = ()

    @property
    def s(self) -> np.ndarray:
        return self.mesh.p[0]

    @property
    def length(self) -> float:
        return float(self.s[-1] - self.s[0])

    @property
    def nnodes(self) -> int:
        return self.X.shape[0]

    @property
    def area(self) -> float:
        return self.width * self.height

    def node_at(self, s: float) -> int:
        """Index of the node at arc length ``s`` (raises if there is none)."""
        i = int(np.argmin(np.abs(self.s - s)))
        if not np.isclose(self.s[i], s, atol=1e-9 * max(self.length, 1.0)):
            raise ValueError(f"no node at arc length s = {s}")
        return i

    def nodal_reference(self, dofnames) -> np.ndarray:
        """Reference nodal coordinates, shape (nnodes, nkinds, 3)."""
        table = {"r": self.X, "r_x": self.frames[:, :, 0],
                 "r_y": self.frames[:, :, 1], "r_z": self.frames[:, :, 2]}
        return np.stack([table[name] for name in dofnames], axis=1)


def _frame(direction, normal) -> np.ndarray:
    """Columns ``[t, d2, d3]`` of a straight beam (read-only: shared by the beams of equal axes)."""
    return _frame_of(np.ascontiguousarray(direction, dtype=float).tobytes(),
                     np.ascontiguousarray(normal, dtype=float).tobytes())


@lru_cache(maxsize=64)
def _frame_of(direction: bytes, normal: bytes) -> np.ndarray:
    # keyed by the bytes (-0.0 is not 0.0); a ValueError is raised again on every call, never cached
    direction, normal = np.frombuffer(direction), np.frombuffer(normal)
    t = _unit(direction, "beam direction")
    # the plain formula where the norm is representable, as before (no change in the last digit)
    n = normal if 1e-150 < _norm(normal) < 1e150 else _unit(normal, "cross-section axis 'normal'")
    d2 = n - np.dot(n, t) * t
    if np.linalg.norm(d2) < 1e-12 * np.linalg.norm(n):
        raise ValueError("cross-section axis 'normal' must not be parallel to the beam direction")
    d2 /= np.linalg.norm(d2)
    A = np.column_stack([t, d2, np.cross(t, d2)])
    A.flags.writeable = False
    return A


def straight_beam(length: float, n_elements: int, width: float, height: float,
                  origin=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0),
                  normal=(0.0, 1.0, 0.0), nodes=None) -> Beam:
    """A straight beam along ``direction`` with section axis y along ``normal``.

    Parameters
    ----------
    length, n_elements, width, height
        Length L, number of equal elements (ignored if ``nodes`` is given),
        section width W (along y) and height H (along z).
    origin, direction, normal
        Start point, beam axis and the section's y axis (made orthogonal to
        the axis); z completes a right-handed frame.
    nodes
        Optional increasing arc-length coordinates from 0 to L.
    """
    _check_positive(length, "beam length")
    _check_positive(width, "section width")
    _check_positive(height, "section height")
    origin = finite_vector(origin, "origin")
    direction = finite_vector(direction, "direction")
    normal = finite_vector(normal, "normal")
    if not direction.any():
        raise ValueError("beam direction must be non-zero")
    _check_offset(origin, length, "origin")
    if nodes is None:
        s = np.linspace(0.0, length, _check_elements(n_elements) + 1)
    else:
        try:
            s = np.asarray(nodes, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"nodes must be a list of arc-length coordinates, got {nodes!r}") from None
        if s.ndim != 1 or s.size < 2 or not np.all(np.isfinite(s)) or np.any(np.diff(s) <= 0) \
                or not np.isclose(s[0], 0) or not np.isclose(s[-1], length):
            raise ValueError("nodes must increase strictly from 0 to the beam length")
        _check_elements(s.size - 1)
    A = _frame(direction, normal)
    X = origin + s[:, None] * A[None, :, 0]  # np.outer's products
    return Beam(MeshLine1.init_tensor(s), X, np.repeat(A[None], s.size, axis=0),
                float(width), float(height))


def arc_beam(radius: float, angle: float, n_elements: int, width: float, height: float,
             center=(0.0, 0.0, 0.0), start=(1.0, 0.0, 0.0), plane_normal=(0.0, 0.0, 1.0),
             section_in_plane: bool = True) -> Beam:
    """A beam along a circular arc (an initially curved reference).

    The arc starts at ``center + radius * start`` and turns by ``angle``
    (radians, right-handed about ``plane_normal``).  The section's y axis
    is the inward radial direction if ``section_in_plane`` (bending in the
    arc's plane is bending about z), else the plane normal.
    """
    for v, name in ((radius, "arc radius"), (width, "section width"), (height, "section height")):
        _check_positive(v, name)
    if check_real(angle, "arc angle") == 0:
        raise ValueError(f"arc angle must be finite and non-zero, got {angle!r}")
    _check_positive(radius * abs(angle), "arc length (radius * angle)")
    n = _check_elements(n_elements)
    center = finite_vector(center, "center")
    _check_offset(center, radius, "center")
    u = finite_vector(start, "start")
    k = _unit(finite_vector(plane_normal, "plane_normal"), "plane_normal")
    if not 1e-150 < _norm(u) < 1e150:
        u = _unit(u, "start")
    size = np.linalg.norm(u)
    u = u - np.dot(u, k) * k
    if np.linalg.norm(u) < 1e-12 * size:
        raise ValueError("arc start direction 'start' must not be parallel to 'plane_normal'")
    u /= np.linalg.norm(u)
    v = np.cross(k, u)
    sgn = np.sign(angle)
    phi = np.linspace(0.0, abs(angle), n + 1)
    s = radius * phi
    radial = np.cos(phi)[:, None] * u + sgn * np.sin(phi)[:, None] * v
    X = center + radius * radial
    t = -np.sin(phi)[:, None] * u + sgn * np.cos(phi)[:, None] * v
    d2 = -radial if section_in_plane else np.repeat(k[None] * sgn, n + 1, axis=0)
    d3 = np.cross(t, d2)
    frames = np.stack([t, d2, d3], axis=2)
    return Beam(MeshLine1.init_tensor(s), X, frames, float(width), float(height))


def join_beams(*beams: Beam) -> Beam:
    """Several beams in one mesh (for joints between them, :mod:`skfem_crbf.kinematics.joints`).

    The beams keep their nodes in order, one after another; member ``k``
    runs from node ``members[k][0]`` to ``members[k][1]`` of the result
    (``beam.members``).  Their arc-length coordinates follow each other
    with a gap of one unit (so that no two members share an arc length):
    select nodes by index or through ``members`` rather than by arc length.
    All members share one cross-section (width and height), as one model
    has one section.
    """
    if len(beams) < 2 or not all(isinstance(b, Beam) for b in beams):
        raise ValueError("join_beams needs two or more beams (straight_beam, arc_beam)")
    if any(b.members for b in beams):
        raise ValueError("join_beams takes plain beams, not joined ones")
    w, h = beams[0].width, beams[0].height
    if any(not (np.isclose(b.width, w) and np.isclose(b.height, h)) for b in beams):
        raise ValueError("joined beams must have the same cross-section (one model has one section)")
    s, t, members, start, offset = [], [], [], 0.0, 0
    for b in beams:
        s.append(b.s - b.s[0] + start)
        t.append(b.mesh.t + offset)
        members.append((offset, offset + b.nnodes - 1))
        start = s[-1][-1] + 1.0
        offset += b.nnodes
    mesh = MeshLine1(np.concatenate(s)[None, :], np.concatenate(t, axis=1))
    return Beam(mesh, np.concatenate([b.X for b in beams]), np.concatenate([b.frames for b in beams]),
                float(w), float(h), tuple(members))
