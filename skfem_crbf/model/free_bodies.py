"""Free-flying rigid bodies: a node of their own, with a position r and rotation parameters theta.

A free body's node carries the reduced coordinates ``p = [r, theta]`` and
the ANCF-like coordinates (:func:`~skfem_crbf.kinematics.maps.free_body_maps`)

    e_b = [r, a1, a2, a3],    a_i the columns of A = A0 R(theta),

A0 the body's axes at the reference and R any parametrisation of
:mod:`skfem_crbf.kinematics.rotations` (``'rotation_vector'`` by default,
``'euler_xyz'``).  A body point at ``X`` in the body axes sits at
``x = r + X_i a_i``, linear in e_b, and the a_i are exactly orthonormal, so
the kinetic energy is exactly ``T = 1/2 e_b'^T M_b e_b'`` with the constant

    M_b = [[m, m c^T], [m c, J]] (x) I_3,    J = m c c^T + tr(I_c)/2 1 - I_c,

c the centre of mass and I_c the inertia about it in the body axes (the
:class:`~skfem_crbf.model.bodies.NodeBody` mass with C the unit matrix).  The
virtual work ``dp^T B^T (M_b e_b'' - F_b) = 0`` with ``e_b'' = B p'' + gamma``
(B = de_b/dp, gamma = (dB/dt) p', Eq. 14-15) is the body's Newton-Euler
equations in the coordinates (r, theta); unlike a tip body's, nothing is
approximated.

The body's node belongs to no beam element.  It gets a pseudo-element of
its own (both node slots the body's node, or the body's and a helper
node's, below) that carries only the mass block, so the systems map it with
the beam's mass through the one element-level path (``B^T M_b B``, the
``M_b gamma`` and iteration-matrix terms), its weight is
``body.gravity(model.n_e, g)``, ``point_load`` and ``nodal_moment`` at its
node act at r and on its axes, and joints (:mod:`skfem_crbf.kinematics.joints`)
tie its coordinates to a beam node's by elimination.

Nodes of the linear parent (LINBEAM18, CRBF12) have no slot for a1: there
the body's node carries ``[r, a2, a3]`` and a helper node, whose rotation
parameters are tied to the body's (so it adds no unknowns), carries
``[a1, a2, a3]``.  Body i's node is ``beam.nnodes + i`` on either parent;
the helper nodes come after all bodies' nodes and take no joints.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.checks import check_positive
from ..kinematics.geometry import finite_vector
from ..kinematics.maps import free_body_maps
from ..kinematics.rotations import get_rotation
from .bodies import NodeBody, check_inertia


@dataclass(frozen=True)
class FreeBody:
    """A free rigid body before it joins a model; make it with :func:`free_body`."""

    position: np.ndarray  # the body's node at the reference (m)
    mass: float
    inertia: np.ndarray   # about the centre of mass, global axes at the reference (kg m^2)
    offset: np.ndarray    # centre of mass relative to the node, global axes (m)
    frame: np.ndarray     # the body's axes at the reference (columns)
    rotation: str
    radius: float | None = None
    name: str = ""


def free_body(position, mass: float, inertia, offset=(0.0, 0.0, 0.0), frame=None,
              rotation: str = "rotation_vector", radius: float | None = None, name: str = "") -> FreeBody:
    """A free-flying rigid body with a node of its own; pass it to ``BeamModel(..., free_bodies=[...])``.

    Parameters
    ----------
    position
        Its node at the reference (m): the point where joints and point
        loads attach (e.g. a hinge), not necessarily the centre of mass.
    mass
        Its mass (kg, > 0).
    inertia
        Its inertia tensor (3, 3) about its centre of mass, in global axes
        at the reference (kg m^2; e.g. :func:`~skfem_crbf.model.bodies.sphere_inertia`),
        positive definite: a principal value of zero would leave a rotation
        without mass (a point mass is a tip body or a node of a beam).
    offset
        Its centre of mass relative to the node at the reference (global axes, m).
    frame
        The body's axes at the reference, as the columns of a rotation
        matrix (default: the global axes).  A revolute joint to a beam node
        needs the node's section frame here.
    rotation
        Parametrisation of its rotation (``'rotation_vector'``, regular up
        to a full turn from the reference, or ``'euler_xyz'``).
    radius
        A size for drawing it; no effect on the mechanics.
    name
        A name (scene files refer to the body's node as ``{"body": name}``).

    Returns
    -------
    FreeBody
        In the model, body i (in the order of ``free_bodies``) is
        ``model.free_bodies[i]``, a :class:`~skfem_crbf.model.bodies.NodeBody`
        on node ``beam.nnodes + i``.
    """
    position = finite_vector(position, "body position")
    mass = check_positive(mass, "body mass")
    offset = finite_vector(offset, "body offset")
    inertia = check_inertia(inertia)
    if not np.linalg.eigvalsh(inertia)[0] > 1e-12 * np.abs(inertia).max():
        raise ValueError("a free body's inertia must be positive definite (its rotation needs mass about every "
                         f"axis), got principal values {np.linalg.eigvalsh(inertia)}")
    try:
        A0 = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
    except (TypeError, ValueError):
        A0 = np.full(1, np.nan)
    if A0.shape != (3, 3) or not np.all(np.isfinite(A0)) or not np.allclose(A0.T @ A0, np.eye(3), atol=1e-10) \
            or np.linalg.det(A0) < 0:
        raise ValueError("body frame must be a rotation matrix (3 x 3, orthonormal columns, determinant +1)")
    get_rotation(rotation)  # a one-line error for an unknown name
    if radius is not None:
        radius = check_positive(radius, "body radius")
    return FreeBody(position, mass, inertia, offset, A0, rotation, radius, str(name))


class FreeBodyNodes:
    """The nodes, maps, ties and pseudo-elements of a model's free bodies (built by ``BeamModel``).

    Parameters
    ----------
    bodies
        :class:`FreeBody` list.
    parent
        The mesh's parent basis.
    nnodes
        The beam's nodes; body i's node is ``nnodes + i``.
    """

    def __init__(self, bodies, parent: str, nnodes: int):
        bodies = list(bodies)
        for b in bodies:
            if not isinstance(b, FreeBody):
                raise ValueError(f"free_bodies: {b!r} is not a free body (make one with free_body)")
        self.specs, self.parent = bodies, parent
        nb = len(bodies)
        if not nb:  # the usual model: what the lines below give for no body
            self.nodes = self.helpers = np.zeros(0, dtype=np.int64)
            self.n_named, self.maps, self.ties, self.e0 = nnodes, [], [], np.zeros(0)
            return
        self.nodes = nnodes + np.arange(nb)
        helper = parent != "ancf24"
        self.helpers = nnodes + nb + np.arange(nb) if helper else self.nodes
        self.n_named = nnodes + nb  # nodes that joints may name
        maps = {name: free_body_maps(parent, name) for name in {b.rotation for b in bodies}}  # one group each
        self.maps = [maps[b.rotation][0] for b in bodies] + ([maps[b.rotation][1] for b in bodies] if helper else [])
        self.ties = [(int(a), int(h), [3, 4, 5], [0, 1, 2]) for a, h in zip(self.nodes, self.helpers)] \
            if helper else []
        cols = [b.frame.T for b in bodies]  # rows a1, a2, a3
        if helper:
            e0 = [np.concatenate([b.position, c[1], c[2]]) for b, c in zip(bodies, cols)] + \
                 [c.ravel() for c in cols]
        else:
            e0 = [np.concatenate([b.position, c.ravel()]) for b, c in zip(bodies, cols)]
        self.e0 = np.concatenate(e0) if e0 else np.zeros(0)

    def pairs(self, t: np.ndarray, ne: int):
        """``(pairs, dofs)``: the nodes (2, nel + nb) and ANCF DOFs (nel + nb, 2 ne) of the mesh's elements
        followed by the bodies' pseudo-elements."""
        pairs = np.concatenate([t, np.stack([self.nodes, self.helpers]).astype(t.dtype)], axis=1) \
            if self.specs else np.array(t, order="C")
        # [node 0's ne DOFs, node 1's] of every pair
        return pairs, (pairs.T[:, :, None] * ne + np.arange(ne)).reshape(pairs.shape[1], 2 * ne)

    def bodies(self, pair_dofs: np.ndarray, nel: int) -> list:
        """The bodies as :class:`~skfem_crbf.model.bodies.NodeBody` on their pseudo-elements ``nel + i``."""
        if not self.specs:
            return []
        nk = pair_dofs.shape[1] // 6  # nodal vectors per node
        C = np.zeros((4, 2 * nk))
        if self.parent == "ancf24":  # one node: (r, a1, a2, a3)
            C[:, :4] = np.eye(4)
        else:  # body node (r, a2, a3), helper node (a1, a2, a3)
            C[0, 0], C[1, nk], C[2, 1], C[3, 2] = 1.0, 1.0, 1.0, 1.0
        out = []
        for i, b in enumerate(self.specs):
            center, inertia = b.frame.T @ b.offset, b.frame.T @ b.inertia @ b.frame
            out.append(NodeBody(int(self.nodes[i]), b.mass, center, inertia, nel + i, pair_dofs[nel + i], C,
                                b.position + b.offset, b.radius, b.name))
        return out
