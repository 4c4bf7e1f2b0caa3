"""Joints between nodes by elimination: coincident coordinates become one unknown.

A joint between nodes ``a`` and ``b`` (at the same point in the reference)
lists which reduced coordinates the two share:

=============  =============================================  ====================================
kind           shared coordinates                             nodes
=============  =============================================  ====================================
``rigid``      all (position and section: a welded joint)     the same nodal map at both nodes
``spherical``  the position r                                 any
``revolute``   r and the first two Euler angles (the third,   CRBF nodes with ``euler_xyz`` and the
               about the section's local z axis, stays free)  same reference section frame
=============  =============================================  ====================================

*Why elimination.*  Where the joint's condition is "these coordinates are
equal", substituting one for the other is exact: the joint holds to the
last bit, adds no unknowns and no multipliers, keeps the iteration matrix
symmetric positive definite, and banded as long as the jointed nodes are
near each other in the numbering (consecutive members of ``join_beams``; a
joint closing a loop to an early node widens the band to the whole
matrix), and the integrators see an ordinary ODE instead of
an index-3 DAE.  The CRBF rotation parameters make this reach further than
positions: with ``A = A0 R_X(phi) R_Y(theta) R_Z(psi)`` two sections with
the same A0 and the same ``phi, theta`` differ by a rotation about their
common local z axis only, which is a revolute joint.  A revolute joint
about another axis, or between ANCF gradient nodes, is not a coordinate
equality; it would need Lagrange multipliers, which this package does not
have yet (for motion in the plane normal to the axis a spherical joint
acts as one: nothing drives the out-of-plane motion).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

JOINT_KINDS = ("rigid", "spherical", "revolute")


@dataclass(frozen=True)
class Joint:
    """A joint between two nodes of one mesh (see the module doc); pass a list to ``BeamModel(joints=...)``."""

    kind: str
    node_a: int
    node_b: int

    def __post_init__(self):
        if self.kind not in JOINT_KINDS:
            raise ValueError(f"unknown joint kind {self.kind!r}; choose from {', '.join(JOINT_KINDS)}")
        for name in ("node_a", "node_b"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                raise ValueError(f"joint {name} must be a node index >= 0, got {v!r}")
        if self.node_a == self.node_b:
            raise ValueError(f"a joint needs two different nodes, got {self.node_a} twice")


def _slots(m, names) -> list[int]:
    return [i for i, n in enumerate(m.names) if n.split("^")[0] in names]


def joint_ties(joints, maps) -> list:
    """The layout's ties ``(a, b, slots_a, slots_b)`` of ``joints`` on the nodal ``maps``."""
    ties = []
    for j in joints:
        if not isinstance(j, Joint):
            raise TypeError(f"{j!r} is not a Joint")
        if max(j.node_a, j.node_b) >= len(maps):
            raise ValueError(f"joint {j}: the mesh has nodes 0..{len(maps) - 1}")
        ma, mb = maps[j.node_a], maps[j.node_b]
        if j.kind == "rigid":
            if ma.names != mb.names or getattr(ma.rotation, "name", None) != getattr(mb.rotation, "name", None):
                raise ValueError(f"a rigid joint needs the same nodal map at both nodes ({ma.name} / {mb.name})")
            sa = sb = list(range(ma.size))
        elif j.kind == "spherical":
            sa, sb = _slots(ma, {"r"}), _slots(mb, {"r"})
        else:
            for m in (ma, mb):
                if m.rotation is None or m.rotation.name != "euler_xyz":
                    raise ValueError(f"a revolute joint by elimination needs CRBF nodes with euler_xyz rotations "
                                     f"(node map {m.name}); for motion in a plane a spherical joint acts as one")
            sa, sb = ([i for i, n in enumerate(m.names) if n.startswith("r^") or n in ("theta^1", "theta^2")]
                      for m in (ma, mb))
        ties.append((int(j.node_a), int(j.node_b), sa, sb))
    return ties


def check_joints(layout, joints, e0: np.ndarray) -> None:
    """Raise unless the jointed nodes coincide at the reference (and share their section frame where turned)."""
    ne = layout.ne
    for j in joints:
        ra, rb = e0[j.node_a * ne:j.node_a * ne + 3], e0[j.node_b * ne:j.node_b * ne + 3]
        if not np.allclose(ra, rb, rtol=0, atol=1e-9 * max(1.0, np.abs(e0).max())):
            raise ValueError(f"{j.kind} joint between nodes {j.node_a} and {j.node_b}: the nodes are not at the "
                             f"same point ({ra} and {rb})")
        if j.kind in ("rigid", "revolute"):
            fa, fb = (e0[k * ne:(k + 1) * ne].reshape(-1, 3)[1:] for k in (j.node_a, j.node_b))
            if not np.allclose(fa, fb, rtol=0, atol=1e-9):
                raise ValueError(f"{j.kind} joint between nodes {j.node_a} and {j.node_b}: the two reference "
                                 "sections differ; these joints share rotation parameters, which needs one "
                                 "reference frame")
