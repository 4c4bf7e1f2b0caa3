"""Rigid bodies fixed to a beam node (a tip mass, a hub, a payload).

A body point at ``X`` in the node's section frame sits at

    x(X) = r + X1 a1 + X2 a2 + X3 a3

with ``a2 = r_y``, ``a3 = r_z`` the node's section vectors (for CRBF nodes
the columns of its rotation matrix) and ``a1`` the centreline tangent: the
node's ``r_x`` on the cubic parent, the element chord ``(r_1 - r_0) / l``
on the linear one.  x is linear in the ANCF coordinates, so the body's
kinetic energy ``1/2 int rho |x'|^2 dV`` is ``1/2 e'^T M_b e'`` with a
*constant* matrix, exactly like the ANCF mass; for CRBF nodes the system
maps it through B with the rest of the mass (``B^T M_b B`` and the
``M_b gamma`` terms).  It needs the body's mass, first and second moments
only:

    M_b = C^T [[m, m c^T], [m c, J]] C (x) I_3,   J = m c c^T + tr(I_c)/2 1 - I_c,

``c`` the centre of mass and ``I_c`` the inertia tensor about it, both in
the node's reference section frame, C the coefficients of (r, a1, a2, a3)
in the element coordinates.

The body is rigid to the order of the strain at the node: ``a1`` stretches
and shears with the centreline (r_x differs from the section normal by the
shear angle).  For a compact tip body that is far below the discretisation
error; a body with large offsets along the axis on a strongly sheared node
feels it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..forces.loads import AffineLoad
from ..kinematics.checks import check_positive
from ..kinematics.geometry import finite_vector


def sphere_inertia(mass: float, radius: float) -> np.ndarray:
    """Inertia tensor (3, 3) of a homogeneous sphere about its centre, ``2/5 m R^2 1`` (kg m^2)."""
    mass, radius = check_positive(mass, "sphere mass"), check_positive(radius, "sphere radius")
    return 0.4 * mass * radius ** 2 * np.eye(3)


@dataclass(frozen=True)
class NodeBody:
    """A rigid body fixed to one node of a :class:`~skfem_crbf.model.beam.BeamModel`.

    Build it with :func:`tip_body`, or as a free body with a node of its
    own (:func:`~skfem_crbf.model.free_bodies.free_body`, then
    ``model.free_bodies``).  ``element`` is the element (for a free body
    the pseudo-element of its node) whose mass block carries it, ``dofs``
    that element's ANCF coordinates, ``C`` (4, n) the coefficients of (r, a1, a2, a3) in them (nodal-vector
    level, before the Kronecker product with the three components).
    """

    node: int
    mass: float
    center: np.ndarray   # centre of mass in the node's reference section frame (m)
    inertia: np.ndarray  # about the centre, in the reference section frame (kg m^2)
    element: int
    dofs: np.ndarray
    C: np.ndarray
    center_reference: np.ndarray  # global position of the centre at the reference (m)
    radius: float | None = None  # for display only (VTK glyphs)
    name: str = ""  # a free body's name (scene files name its node {"body": name})

    def moments(self) -> np.ndarray:
        """``[[m, m c^T], [m c, J]]``: mass, first and second moments about the node (section frame)."""
        m, c = self.mass, self.center
        J = m * np.outer(c, c) + 0.5 * np.trace(self.inertia) * np.eye(3) - self.inertia
        P = np.empty((4, 4))
        P[0, 0], P[0, 1:], P[1:, 0], P[1:, 1:] = m, m * c, m * c, J
        return P

    def element_mass(self) -> np.ndarray:
        """The body's mass matrix on its element's ANCF coordinates (2 ne, 2 ne)."""
        return np.kron(self.C.T @ self.moments() @ self.C, np.eye(3))

    def center_map(self) -> np.ndarray:
        """The (3, 2 ne) matrix giving the centre of mass from the element's ANCF coordinates."""
        phi = self.C.T @ np.concatenate([[1.0], self.center])
        return np.kron(phi[None, :], np.eye(3))

    def position(self, e: np.ndarray) -> np.ndarray:
        """Centre of mass (3,) at ANCF state ``e``."""
        return self.center_map() @ np.asarray(e)[self.dofs]

    def axes(self, e: np.ndarray) -> np.ndarray:
        """The body's axes (3, 3), columns a1, a2, a3 of its node at ANCF state ``e``."""
        return (self.C[1:] @ np.asarray(e)[self.dofs].reshape(-1, 3)).T

    def gravity(self, n_e: int, g) -> AffineLoad:
        """The body's weight ``m g`` at its centre, a conservative dead load on the ANCF coordinates."""
        g = finite_vector(g, "gravity")
        F = np.zeros(n_e)
        np.add.at(F, self.dofs, self.mass * (self.center_map().T @ g))  # a free body's dofs may repeat
        return AffineLoad(F, potential=True)


def check_inertia(inertia) -> np.ndarray:
    """A body's inertia tensor (3, 3) as floats (zeros for None), or a one-line ``ValueError``."""
    try:
        I_c = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    except (TypeError, ValueError):  # ragged or not numbers
        raise ValueError("body inertia must be a finite 3 x 3 tensor (kg m^2)") from None
    if I_c.shape != (3, 3) or not np.all(np.isfinite(I_c)):
        raise ValueError(f"body inertia must be a finite 3 x 3 tensor (kg m^2), got shape {I_c.shape}")
    if not np.allclose(I_c, I_c.T, rtol=0, atol=1e-12 * max(1.0, np.abs(I_c).max())):
        raise ValueError("body inertia tensor must be symmetric")
    w = np.linalg.eigvalsh(I_c)
    if w[0] < -1e-12 * max(1.0, w[-1]) or w[0] + w[1] < w[2] * (1 - 1e-9):
        raise ValueError(f"body inertia principal values {w} are not physical (each >= 0, triangle inequality)")
    return I_c


def tip_body(model, node, mass: float, inertia=None, offset=(0.0, 0.0, 0.0),
             radius: float | None = None) -> NodeBody:
    """A rigid body of ``mass`` (kg) fixed to ``node`` (index or selection of one node).

    Parameters
    ----------
    model
        The :class:`~skfem_crbf.model.beam.BeamModel`.
    node
        The node that carries it (e.g. the tip).
    mass
        Its mass (kg, > 0).
    inertia
        Its inertia tensor (3, 3) about its centre of mass in global axes at
        the reference configuration (kg m^2; e.g. :func:`sphere_inertia`),
        or None for a point mass.
    offset
        Its centre of mass relative to the node at the reference (global
        axes, m).
    radius
        A size for drawing it (VTK frames, renders); no effect on the mechanics.

    Returns
    -------
    NodeBody
        Pass it to ``BeamSystem(..., bodies=[body])``; its weight is
        ``body.gravity(model.n_e, g)``.
    """
    nodes = model.nodes(node)
    if nodes.size != 1:
        raise ValueError(f"a body is fixed to one node, got the selection {node!r} ({nodes.size} nodes)")
    k = int(nodes[0])
    mass = check_positive(mass, "body mass")
    offset = finite_vector(offset, "body offset")
    I_c = check_inertia(inertia)
    if k >= model.beam.nnodes:
        raise ValueError(f"node {k} is a free body's node; a tip body is fixed to a beam node "
                         f"(0..{model.beam.nnodes - 1})")

    names = model.elem.dofnames
    ne = model.layout.ne
    t = model.beam.mesh.t
    elems = np.nonzero((t[0] == k) | (t[1] == k))[0]
    el = int(elems[0])
    local = 0 if t[0, el] == k else 1
    nk = ne // 3  # nodal vectors per node
    C = np.zeros((4, 2 * nk))
    C[0, local * nk + names.index("r")] = 1.0
    C[2, local * nk + names.index("r_y")] = 1.0
    C[3, local * nk + names.index("r_z")] = 1.0
    if "r_x" in names:
        C[1, local * nk + names.index("r_x")] = 1.0
    else:  # linear parent: the element chord stands for the tangent
        xs = model.beam.mesh.p[0, t[:, el]]
        length = float(xs[1] - xs[0])
        C[1, names.index("r")] = -1.0 / length
        C[1, nk + names.index("r")] = 1.0 / length
    dofs = model.element_dofs[:, el]
    E0 = model.e0[dofs].reshape(2 * nk, 3)
    A0 = (C[1:] @ E0).T  # columns a1, a2, a3 at the reference
    if not np.allclose(A0.T @ A0, np.eye(3), atol=1e-8):
        raise ValueError(f"node {k}'s reference section frame is not orthonormal; a body needs a straight "
                         "reference element at its node")
    center = A0.T @ offset
    I_local = A0.T @ I_c @ A0
    r0 = model.e0[k * ne:k * ne + 3]
    if radius is not None:
        radius = check_positive(radius, "body radius")
    return NodeBody(k, mass, center, I_local, el, dofs, C, r0 + offset, radius)


def body_mass_blocks(bodies, nel: int, nd: int):
    """``(elements, blocks)``: the element indices and (2 ne, 2 ne) mass blocks of ``bodies``."""
    bodies = list(bodies)
    for b in bodies:
        if not isinstance(b, NodeBody):
            raise TypeError(f"{b!r} is not a body (make one with tip_body)")
        if b.dofs.size != nd or not 0 <= b.element < nel:
            raise ValueError("a body belongs to another model (its element does not fit this mesh)")
    return [b.element for b in bodies], [b.element_mass() for b in bodies]

