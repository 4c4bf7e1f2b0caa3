"""A kept iteration matrix turned with the nodes: modified Newton that survives large rotations.

The elastic energy of every element depends on its nodal vectors only
through their Gram matrix ``E^T E`` (:mod:`skfem_crbf.forces.gram`), and
the ANCF mass is ``m (x) I_3``.  For a mesh of ANCF nodes (every
coordinate a 3-vector: r, r_x, r_y, r_z) the iteration matrix
``S = M + beta_p K`` is therefore covariant under a rigid rotation R of
all nodal vectors:

    S(R e) = T S(e) T^T,     T = diag(R, R, ..., R).

A matrix factorised at the configuration e_f is then turned to the
current one by a rotation per node, R_k, the rotation that best maps node
k's gradient vectors at e_f onto their current values (the orthogonal
factor of ``sum_i a_i b_i^T``; for LINBEAM18 nodes, r_y, r_z and their
cross product):

    S(e)^-1 ~ T S(e_f)^-1 T^T,     T = diag(R_1 (x) I, ..., R_n (x) I).

This is exact for a rigid rotation of the whole mesh and leaves, for a
deforming one, only the change of each element's shape *relative to its
nodes' rotations*: the co-rotational idea, used here for the iteration
matrix only.  Measured on the thin pendulum (55 ANCF24, h = 5 ms), the
spectral radius of ``S_f^-1 (S - S_f)`` one step after the factorisation
is 0.14-0.27 for the plain kept matrix and 0.010-0.013 turned; three
steps after, 0.5-1.0 and 0.03 (`benchmarks/turned_matrix.py`).

Per-node rotations do not keep a uniform translation of the mesh a
translation, so the turned matrix would no longer solve the translational
part of the residual as the plain kept matrix does (exactly, for internal
and dead forces: S u = M u for a translation u, whatever the state): a
free-flying beam would conserve its momentum only to the Newton
tolerance.  Where the mesh can translate (every position free),
:func:`keep_translation` adds to each correction the uniform translation
that gives it the plain matrix's net force, ``U S_f d = -U r`` (a rank-3
correction; ``U S_f`` is taken from the kept matrix, :func:`kept_translation`).

The turned matrix only replaces the kept one inside the modified Newton
iterations: the residual, the convergence test and the rebuild rules are
the same, so the converged steps satisfy the same equations to the same
tolerance.  It applies where every free coordinate belongs to a nodal
vector that is free as a whole (ANCF24 and LINBEAM18 meshes; fixed or
driven vectors are fine); :func:`vector_groups` returns None otherwise:
CRBF rotation parameters do not turn linearly, and joints that tie
coordinates of two members (a layout that is not the identity) are not
turned either.
"""
from __future__ import annotations

import numpy as np
from numba import njit


def vector_groups(layout, red):
    """The nodal vectors of a mesh of ANCF nodes, or None where the matrix cannot be turned.

    Returns
    -------
    gradients : ndarray (nnodes, 3) of int
        Full-coordinate index of the first component of each node's
        gradient vectors (r_x, r_y, r_z; -1 for the missing r_x of a
        LINBEAM18 node).
    free : ndarray (F, 3) of int
        Free indices of the nodal vectors (positions too) that are free as
        a whole.
    node : ndarray (F,) of int
        The node of each of them.
    translation : ndarray (nnodes, 3) of int
        Free indices of every node's position where all are free (the
        mesh can translate), else an empty (0, 3) array.
    """
    if not layout.is_identity:
        return None
    cols, slots = layout.padded_dofs, red._free_nodes
    nn, width = cols.shape
    counts = (cols >= 0).sum(axis=1)
    if not (counts == width).all() or width not in (9, 12):
        return None  # padding (mixed parents) or a node that is not r with two or three gradients
    nvec = width // 3
    V, S = cols.reshape(nn, nvec, 3), slots.reshape(nn, nvec, 3)
    free = S >= 0
    if (free.any(axis=2) != free.all(axis=2)).any():
        return None  # a vector free in some directions only (a slider): T does not act on it
    gradients = np.full((nn, 3), -1, dtype=np.int64)
    gradients[:, 4 - nvec:] = V[:, 1:, 0]
    whole = free.all(axis=2)
    node = np.nonzero(whole)[0]
    groups = S[whole]
    if 3 * len(groups) != red.free.size:
        return None
    translation = S[:, 0] if whole[:, 0].all() else np.zeros((0, 3), dtype=np.int64)
    return (gradients, np.ascontiguousarray(groups, dtype=np.int64), np.ascontiguousarray(node, dtype=np.int64),
            np.ascontiguousarray(translation, dtype=np.int64))


def translation_arrays(translation, n: int):
    """Room for ``U S_f`` (3, n) and ``(U S_f U^T)^-1`` (3, 3) (:func:`kept_translation` fills them).

    (0, n) where the mesh cannot translate (no correction).
    """
    return np.zeros((3 if translation.shape[0] else 0, n)), np.zeros((3, 3))


@njit(cache=True)
def kept_translation(abT, kl, ku, translation, MU, Ginv) -> None:
    """``MU = U S_f`` and ``Ginv = (U S_f U^T)^-1`` from the band of the matrix about to be factorised.

    ``abT[j, kl + ku + i - j] = S_f[i, j]`` (:mod:`skfem_crbf.model.band_lu`; NumPy's LAPACK band
    transposed).  Taken from the kept matrix itself rather than from the mass, so that the corrected
    translation is the plain matrix's also where a load has a stiffness (a spring, a follower force):
    ``U S_f = U M`` only for internal and dead forces.
    """
    if translation.shape[0] == 0:
        return
    n, kv = abT.shape[0], kl + ku
    MU[:, :] = 0.0
    for i in range(3):
        for k in range(translation.shape[0]):
            row = translation[k, i]
            for j in range(max(0, row - kl), min(n, row + ku + 1)):
                MU[i, j] += abT[j, kv + row - j]
    G = np.zeros((3, 3))
    for i in range(3):
        for m in range(3):
            for k in range(translation.shape[0]):
                G[i, m] += MU[i, translation[k, m]]
    det = (G[0, 0] * (G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1]) - G[0, 1] * (G[1, 0] * G[2, 2] - G[1, 2] * G[2, 0])
           + G[0, 2] * (G[1, 0] * G[2, 1] - G[1, 1] * G[2, 0]))
    if not abs(det) > 1e-300 * max(1.0, np.abs(G).max()) ** 3:
        Ginv[:, :] = 0.0  # no translational correction (a pathological load stiffness): the turned solve alone
        return
    Ginv[:, :] = np.linalg.inv(G)


@njit(cache=True)
def keep_translation(translation, MU, Ginv, r, d) -> None:
    """d += U^T c so that the translational part of the correction is the kept matrix's: ``U S_f d = -U r``."""
    if translation.shape[0] == 0:
        return
    b = np.zeros(3)
    for i in range(3):
        acc = 0.0
        for k in range(translation.shape[0]):
            acc -= r[translation[k, i]]
        for j in range(d.size):
            acc -= MU[i, j] * d[j]
        b[i] = acc
    for i in range(3):
        c = Ginv[i, 0] * b[0] + Ginv[i, 1] * b[1] + Ginv[i, 2] * b[2]
        for k in range(translation.shape[0]):
            d[translation[k, i]] += c


def no_groups():
    """The empty groups: the kept matrix is used as it is."""
    return (np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64),
            np.zeros((0, 3), dtype=np.int64))


@njit(cache=True)
def node_rotations(gradients, p_ref, p, R) -> None:
    """R[k] (in place): the rotation that best maps node k's gradient vectors in ``p_ref`` onto those in ``p``.

    The orthogonal factor of ``C = sum_i a_i b_i^T`` over the gradients
    b_i of ``p_ref`` and a_i of ``p`` (Kabsch's fit); a node with two
    gradients (r_y, r_z) adds their cross products, so that C has full
    rank.
    """
    C = np.empty((3, 3))
    a = np.empty((3, 3))
    b = np.empty((3, 3))
    for k in range(gradients.shape[0]):
        for v in range(3):
            j = gradients[k, v]
            for i in range(3):
                a[v, i] = p[j + i] if j >= 0 else 0.0
                b[v, i] = p_ref[j + i] if j >= 0 else 0.0
        if gradients[k, 0] < 0:  # r_y x r_z in place of r_x
            a[0, 0], a[0, 1], a[0, 2] = (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1], a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2],
                                         a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
            b[0, 0], b[0, 1], b[0, 2] = (b[1, 1] * b[2, 2] - b[1, 2] * b[2, 1], b[1, 2] * b[2, 0] - b[1, 0] * b[2, 2],
                                         b[1, 0] * b[2, 1] - b[1, 1] * b[2, 0])
        for i in range(3):
            for j in range(3):
                C[i, j] = a[0, i] * b[0, j] + a[1, i] * b[1, j] + a[2, i] * b[2, j]
        polar_rotation(C, R[k])


@njit(cache=True)
def _det3(X) -> float:
    return (X[0, 0] * (X[1, 1] * X[2, 2] - X[1, 2] * X[2, 1]) - X[0, 1] * (X[1, 0] * X[2, 2] - X[1, 2] * X[2, 0])
            + X[0, 2] * (X[1, 0] * X[2, 1] - X[1, 1] * X[2, 0]))


@njit(cache=True)
def polar_rotation(C, R) -> None:
    """R (in place): the rotation nearest to C (Frobenius norm), det R = +1.

    Higham's scaled Newton iteration ``X <- (z X + X^-T / z) / 2``,
    ``z = |det X|^(-1/3)``, on the 3 x 3 cofactors: a few iterations,
    against tens of microseconds for LAPACK's SVD of a 3 x 3 matrix called
    once per step.  Where C is singular or reflecting (det C <= 0, which
    a rigid motion of a mesh with gradient vectors does not give) it takes
    the SVD and flips the last singular direction.
    """
    X = C.copy()
    det = _det3(X)
    if not det > 1e-300 or not np.isfinite(det):
        U, _, Vt = np.linalg.svd(C)
        if np.linalg.det(U) * np.linalg.det(Vt) < 0.0:
            U[:, 2] = -U[:, 2]
        R[:, :] = U @ Vt
        return
    cof = np.empty((3, 3))
    for _ in range(30):
        det = _det3(X)
        z = abs(det) ** (-1.0 / 3.0)
        # X^-T = cofactor matrix / det
        cof[0, 0] = X[1, 1] * X[2, 2] - X[1, 2] * X[2, 1]
        cof[0, 1] = X[1, 2] * X[2, 0] - X[1, 0] * X[2, 2]
        cof[0, 2] = X[1, 0] * X[2, 1] - X[1, 1] * X[2, 0]
        cof[1, 0] = X[0, 2] * X[2, 1] - X[0, 1] * X[2, 2]
        cof[1, 1] = X[0, 0] * X[2, 2] - X[0, 2] * X[2, 0]
        cof[1, 2] = X[0, 1] * X[2, 0] - X[0, 0] * X[2, 1]
        cof[2, 0] = X[0, 1] * X[1, 2] - X[0, 2] * X[1, 1]
        cof[2, 1] = X[0, 2] * X[1, 0] - X[0, 0] * X[1, 2]
        cof[2, 2] = X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0]
        change = 0.0
        for i in range(3):
            for j in range(3):
                x = 0.5 * (z * X[i, j] + cof[i, j] / (z * det))
                change = max(change, abs(x - X[i, j]))
                X[i, j] = x
        if change <= 1e-14:
            break
    R[:, :] = X


@njit(cache=True)
def turn(free, node, R, x, back: bool) -> None:
    """x <- T^T x (``back``) or T x, T = diag(R[node[g]]) on the free nodal vectors g (in place)."""
    for g in range(free.shape[0]):
        i0, i1, i2 = free[g, 0], free[g, 1], free[g, 2]
        Q = R[node[g]]
        x0, x1, x2 = x[i0], x[i1], x[i2]
        if back:
            x[i0] = Q[0, 0] * x0 + Q[1, 0] * x1 + Q[2, 0] * x2
            x[i1] = Q[0, 1] * x0 + Q[1, 1] * x1 + Q[2, 1] * x2
            x[i2] = Q[0, 2] * x0 + Q[1, 2] * x1 + Q[2, 2] * x2
        else:
            x[i0] = Q[0, 0] * x0 + Q[0, 1] * x1 + Q[0, 2] * x2
            x[i1] = Q[1, 0] * x0 + Q[1, 1] * x1 + Q[1, 2] * x2
            x[i2] = Q[2, 0] * x0 + Q[2, 1] * x1 + Q[2, 2] * x2
