"""Compiled forces and stiffness of the node-local configuration-dependent loads (the compiled time step's).

The same formulas as :class:`~skfem_crbf.forces.loads.NodalMoment` and
:class:`~skfem_crbf.forces.follower.FollowerForce` (see their docstrings),
one node at a time, for :mod:`skfem_crbf.model.step_kernels`.  A load takes
part through its ``compiled_record()``: ``(kind, node, offsets, vector,
follower)`` with kind :data:`MOMENT` or :data:`FOLLOWER_FORCE`, the
offsets of r, r_y and r_z within the node's ANCF coordinates and the
moment (global, or section components if ``follower``) or the follower
force's section components.  A load without it keeps a system on the
NumPy path.
"""
from __future__ import annotations

import numpy as np
from numba import njit

MOMENT, FOLLOWER_FORCE = 0, 1


@njit(cache=True)
def _skew(v, out, scale):
    out[0, 0] = out[1, 1] = out[2, 2] = 0.0
    out[0, 1], out[0, 2] = -scale * v[2], scale * v[1]
    out[1, 0], out[1, 2] = scale * v[2], -scale * v[0]
    out[2, 0], out[2, 1] = -scale * v[1], scale * v[0]


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _inv3(A, out):
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    out[0, 0], out[1, 0], out[2, 0] = c00 / det, c01 / det, c02 / det
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) / det
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) / det
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) / det
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) / det
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) / det
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) / det


@njit(cache=True)
def node_load(kind, x, vec, follower, scale, Q, dQ, tangent):
    """Generalized force ``Q`` (9,) and, with ``tangent``, ``dQ/dx`` (9, 9) of one load at its node.

    ``x = (r, a2, a3)`` (9,) are the node's position and section vectors
    (the caller gathers them at the record's offsets); Q and dQ are over
    those 9 coordinates, scaled by ``scale`` (the time function's value).
    """
    a2, a3 = x[3:6], x[6:9]
    Q[:] = 0.0
    if tangent:
        dQ[:, :] = 0.0
    c = np.empty(3)
    _cross(a2, a3, c)
    S = np.empty((3, 3))
    if kind == FOLLOWER_FORCE:
        for i in range(3):
            Q[i] = scale * (vec[0] * c[i] + vec[1] * a2[i] + vec[2] * a3[i])
        if tangent:
            _skew(a3, S, -vec[0] * scale)  # d(a2 x a3)/da2 = -[a3]x
            for i in range(3):
                S[i, i] += vec[1] * scale
                for j in range(3):
                    dQ[i, 3 + j] = S[i, j]
            _skew(a2, S, vec[0] * scale)
            for i in range(3):
                S[i, i] += vec[2] * scale
                for j in range(3):
                    dQ[i, 6 + j] = S[i, j]
        return
    M = np.empty(3)
    for i in range(3):
        M[i] = vec[0] * c[i] + vec[1] * a2[i] + vec[2] * a3[i] if follower else vec[i]
    G = np.empty((3, 3))
    tr = 0.0
    for i in range(3):
        tr += a2[i] * a2[i] + a3[i] * a3[i]
    for i in range(3):
        for j in range(3):
            G[i, j] = (tr if i == j else 0.0) - a2[i] * a2[j] - a3[i] * a3[j]
    Ai = np.empty((3, 3))
    _inv3(G, Ai)
    Mp = Ai @ M
    q = np.empty(3)
    for j, a in enumerate((a2, a3)):
        _cross(Mp, a, q)
        for i in range(3):
            Q[3 + 3 * j + i] = scale * q[i]
    if not tangent:
        return
    dM = np.zeros((2, 3, 3))
    if follower:
        _skew(a3, dM[0], -vec[0])
        _skew(a2, dM[1], vec[0])
        for i in range(3):
            dM[0, i, i] += vec[1]
            dM[1, i, i] += vec[2]
    W = np.empty((3, 3))
    for k, ak in enumerate((a2, a3)):
        am = 0.0
        for i in range(3):
            am += ak[i] * Mp[i]
        for i in range(3):
            for j in range(3):
                W[i, j] = dM[k, i, j] - 2.0 * Mp[i] * ak[j] + (am if i == j else 0.0) + ak[i] * Mp[j]
        dMp = Ai @ W
        for j, aj in enumerate((a2, a3)):
            _skew(aj, S, -1.0)
            blk = S @ dMp
            if j == k:
                _skew(Mp, S, 1.0)
                blk += S
            for i in range(3):
                for l in range(3):
                    dQ[3 + 3 * j + i, 3 + 3 * k + l] = scale * blk[i, l]
