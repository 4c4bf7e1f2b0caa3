"""Compiled (numba) versions of the elastic force and tangent kernels.

Same mathematics and array layout as :mod:`skfem_crbf.forces.kernels` (which is
the readable reference and is used to test these); one pass per element
and quadrature point, accumulating the element force and tangent without
temporaries; the tangent's material part is one BLAS product per element.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .material import VOIGT_PAIRS

_PAIRS = np.array(VOIGT_PAIRS, dtype=np.int64)  # numba sees it as a compile-time constant


@njit(cache=True)
def gradient_at(E, g, e, row, q, F):
    """F (in place) = sum_a E[e, :, a] g[row, q, a, :]: the deformation gradient of element e at point q.

    ``row`` is e where g has one row per element, the element's class where it
    has one per class of equal elements (:mod:`skfem_crbf.model.inversion`).
    """
    nsh = E.shape[2]
    for k in range(3):
        for j in range(3):
            acc = 0.0
            for a in range(nsh):
                acc += E[e, k, a] * g[row, q, a, j]
            F[k, j] = acc


@njit(cache=True)
def _point_state(E, g, e, q, D, F, eps, s, S):
    gradient_at(E, g, e, e, q, F)
    for v in range(6):
        i, j = _PAIRS[v, 0], _PAIRS[v, 1]
        c = F[0, i] * F[0, j] + F[1, i] * F[1, j] + F[2, i] * F[2, j]
        eps[v] = 0.5 * (c - 1.0) if v < 3 else c
    for v in range(6):
        acc = 0.0
        for w in range(6):
            acc += D[v, w] * eps[w]
        s[v] = acc
    S[0, 0], S[1, 1], S[2, 2] = s[0], s[1], s[2]
    S[0, 1] = S[1, 0] = s[3]
    S[0, 2] = S[2, 0] = s[4]
    S[1, 2] = S[2, 1] = s[5]


@njit(cache=True)
def _add_force(F, S, wq, g, e, q, P, f):
    """f[e, a, k] += wq (F S g_a)_k: the first Piola stress against the shape gradients."""
    for k in range(3):
        for j in range(3):
            P[k, j] = (F[k, 0] * S[0, j] + F[k, 1] * S[1, j] + F[k, 2] * S[2, j]) * wq
    for a in range(g.shape[2]):
        for k in range(3):
            f[e, a, k] += P[k, 0] * g[e, q, a, 0] + P[k, 1] * g[e, q, a, 1] + P[k, 2] * g[e, q, a, 2]


@njit(cache=True)
def forces(E, g, w, D, f):
    """Accumulate f[e, a, k] += sum_q w (F S g_a)_k (internal force)."""
    nel, nq, nsh = g.shape[0], g.shape[1], g.shape[2]
    F = np.empty((3, 3))
    eps = np.empty(6)
    s = np.empty(6)
    S = np.empty((3, 3))
    P = np.empty((3, 3))
    for e in range(nel):
        for q in range(nq):
            _point_state(E, g, e, q, D, F, eps, s, S)
            _add_force(F, S, w[e, q], g, e, q, P, f)


@njit(cache=True)
def forces_and_tangent(E, g, w, D, f, K):
    """Internal force as :func:`forces` and tangent K[e] += B^T D B + geometric part.

    The strain operators B (6 x n) of all quadrature points of an element
    are stacked into one (6 nq x n) matrix, so that the material part
    ``sum_q w B^T D B`` is a single BLAS product ``Bs^T (D Bs)`` per
    element, and the geometric part ``sum_q w g_a . S g_b`` another.
    """
    nel, nq, nsh = g.shape[0], g.shape[1], g.shape[2]
    n = 3 * nsh
    F = np.empty((3, 3))
    eps = np.empty(6)
    s = np.empty(6)
    S = np.empty((3, 3))
    P = np.empty((3, 3))
    Bs = np.empty((6 * nq, n))
    DBs = np.empty((6 * nq, n))
    G = np.empty((3 * nq, nsh))
    SG = np.empty((3 * nq, nsh))
    for e in range(nel):
        for q in range(nq):
            _point_state(E, g, e, q, D, F, eps, s, S)
            wq = w[e, q]
            _add_force(F, S, wq, g, e, q, P, f)
            r = 6 * q
            for a in range(nsh):
                g0, g1, g2 = g[e, q, a, 0], g[e, q, a, 1], g[e, q, a, 2]
                for k in range(3):
                    # strain operator d eps_v / d e_ak (engineering shear)
                    c = 3 * a + k
                    Bs[r, c] = F[k, 0] * g0
                    Bs[r + 1, c] = F[k, 1] * g1
                    Bs[r + 2, c] = F[k, 2] * g2
                    Bs[r + 3, c] = F[k, 0] * g1 + F[k, 1] * g0
                    Bs[r + 4, c] = F[k, 0] * g2 + F[k, 2] * g0
                    Bs[r + 5, c] = F[k, 1] * g2 + F[k, 2] * g1
                for j in range(3):
                    G[3 * q + j, a] = g[e, q, a, j]
                    SG[3 * q + j, a] = (S[j, 0] * g0 + S[j, 1] * g1 + S[j, 2] * g2) * wq
            # w D B, skipping the zeros of D (shear rows are diagonal)
            for v in range(6):
                for m in range(n):
                    DBs[r + v, m] = 0.0
                for u in range(6):
                    duv = D[v, u] * wq
                    if duv != 0.0:
                        for m in range(n):
                            DBs[r + v, m] += duv * Bs[r + u, m]
        Km = np.dot(Bs.T, DBs)
        Kg = np.dot(G.T, SG)
        for m in range(n):
            for m2 in range(n):
                K[e, m, m2] += Km[m, m2]
        for a in range(nsh):
            for b in range(nsh):
                for k in range(3):
                    K[e, 3 * a + k, 3 * b + k] += Kg[a, b]


@njit(cache=True)
def energy(E, g, w, D, U):
    """Accumulate U[e] += sum_q w 1/2 eps^T D eps (elastic energy per element)."""
    nel, nq = g.shape[0], g.shape[1]
    F = np.empty((3, 3))
    eps = np.empty(6)
    s = np.empty(6)
    S = np.empty((3, 3))
    for e in range(nel):
        for q in range(nq):
            _point_state(E, g, e, q, D, F, eps, s, S)
            acc = 0.0
            for v in range(6):
                acc += eps[v] * s[v]
            U[e] += 0.5 * w[e, q] * acc
