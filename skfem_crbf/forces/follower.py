"""Follower point forces and distributed line loads.

A follower force keeps its components in the node's section frame
``(a1, a2, a3)``: ``a2 = r_y``, ``a3 = r_z`` (ANCF coordinates, or the
columns of A for CRBF nodes) and ``a1 = a2 x a3`` (not ``r_x``, which
stretches and shears with the centreline).  It acts at the centreline
point, so its virtual work is ``F . dr`` with

    F(e) = f1 (a2 x a3) + f2 a2 + f3 a3,

``f_i`` the force's components in the reference section.  F depends on
the section vectors, so the load has the (unsymmetric) stiffness (on ANCF nodes the section
vectors also stretch, and the force's magnitude with them, to the order of
the section strain)

    dF/da2 = -f1 [a3]x + f2 I,        dF/da3 = f1 [a2]x + f3 I,

with ``[a]x`` the cross-product matrix.  Both are node-local, like the
nodal moment's, so the CRBF maps carry them as node blocks.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..kinematics.geometry import finite_vector
from ..kinematics.rotations import skew
from .kernels import body_force
from .loads import AffineLoad, LoadSum, _node_offset, _offsets


class FollowerForce:
    """A point force at a node that turns with the node's cross-section (see the module doc)."""

    def __init__(self, model, node: int, force):
        force = finite_vector(force, "follower force")
        names = model.elem.dofnames
        k = _node_offset(model, node)
        self.ir = k + np.arange(3)
        self.i2, self.i3 = (k + 3 * names.index(kind) + np.arange(3) for kind in ("r_y", "r_z"))
        self.n_e = model.n_e
        a2, a3 = model.e0[self.i2], model.e0[self.i3]
        A0 = np.column_stack([np.cross(a2, a3), a2, a3])
        self.local = np.linalg.solve(A0, force)  # the components it keeps (A0 orthonormal for straight and arc beams)
        self.dead = False
        self.steady = True
        self._node, self._offsets = k // model.layout.ne, _offsets(names)

    def compiled_record(self):
        """``(kind, node, offsets, vector, follower)`` for the compiled step (:mod:`skfem_crbf.forces.node_loads_numba`)."""
        return 1, self._node, self._offsets, self.local, True

    def force(self, e, t=0.0):
        e = np.asarray(e)
        a2, a3 = e[self.i2], e[self.i3]
        f1, f2, f3 = self.local
        F = np.zeros(self.n_e)
        F[self.ir] = f1 * np.cross(a2, a3) + f2 * a2 + f3 * a3
        return F

    def stiffness(self, e, t=0.0) -> sp.csr_matrix:
        e = np.asarray(e)
        a2, a3 = e[self.i2], e[self.i3]
        f1, f2, f3 = self.local
        I = np.eye(3)
        blocks = ((self.i2, -f1 * skew(a3) + f2 * I), (self.i3, f1 * skew(a2) + f3 * I))
        rows = np.concatenate([np.repeat(self.ir, 3) for _ in blocks])
        cols = np.concatenate([np.tile(ci, 3) for ci, _ in blocks])
        vals = np.concatenate([blk.ravel() for _, blk in blocks])
        return sp.csr_matrix((vals, (rows, cols)), shape=(self.n_e, self.n_e))

    def __add__(self, other):
        return LoadSum([self, other])


def follower_force(model, node: int, force) -> FollowerForce:
    """A point force (3,) in N at ``node`` that turns with its cross-section.

    ``force`` is given in global axes at the reference configuration; the
    load keeps its components in the node's section frame.
    """
    return FollowerForce(model, node, force)


def line_load(model, q, elements=None) -> AffineLoad:
    """A dead distributed force ``q`` (3,) in N per unit reference length on the centreline.

    Parameters
    ----------
    model
        The beam model.
    q
        Force per unit length (N/m), global axes.
    elements
        None (the whole beam), a callable of the element mid-points' arc
        length (``lambda s: s > 5.0``) or a list of element indices.

    Notes
    -----
    ``F = int_0^L S(s, 0, 0)^T q ds``: the uniform body force ``q / A``
    over the section integrates to the centreline term only (the section
    is symmetric), so the volume rule gives it exactly.
    """
    q = finite_vector(q, "line load")
    nel = model.nelements
    if elements is None:
        mask = np.ones(nel, dtype=bool)
    elif callable(elements):
        mesh = model.beam.mesh
        mid = 0.5 * (mesh.p[0, mesh.t[0]] + mesh.p[0, mesh.t[1]])
        mask = np.asarray(elements(mid), dtype=bool)
        if mask.shape != (nel,):
            raise ValueError("a line load's element selection must return one bool per element")
    else:
        idx = np.asarray(elements)
        if idx.dtype.kind not in "iu" or idx.ndim != 1 or idx.size == 0 or idx.min() < 0 or idx.max() >= nel:
            raise ValueError(f"line load elements must be indices in 0..{nel - 1}, got {elements!r}")
        mask = np.zeros(nel, dtype=bool)
        mask[idx] = True
    if not mask.any():
        raise ValueError("the line load's element selection picks no element")
    fe = body_force(model.volume_rule, q / model.beam.area)
    fe[~mask] = 0.0
    return AffineLoad(model._assemble_vector(fe), potential=True)
