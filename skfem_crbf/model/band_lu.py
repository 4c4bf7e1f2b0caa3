"""Banded LU with partial pivoting, compiled, for the compiled time step.

The same algorithm as LAPACK's unblocked ``dgbtf2`` / ``dgbtrs`` (which
``dgbtrf`` uses for bands narrower than its block size, as every beam band
is), written as numba loops so that the compiled generalized-alpha step
(:mod:`skfem_crbf.solvers.genalpha_compiled`) factorises and solves without
returning to Python.  LAPACK itself cannot be called from a numba function
that is cached on disk (a ctypes pointer is a dynamic global), and without
the cache every process would compile the step again.

Storage is the transpose of LAPACK's: ``abT[j, kl + ku + i - j] = A[i, j]``
(C order, so that a LAPACK column, which the algorithm walks, is a
contiguous row here); the first ``kl`` entries of every row are workspace.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def band_lu(abT, kl, ku, piv):
    """Factorise in place; returns 0, or k + 1 if the pivot of column k is zero (the matrix is singular)."""
    n = abT.shape[0]
    kv = kl + ku
    info = 0
    # fill-in above the band lands in the workspace rows: start them at zero
    for j in range(n):
        for i in range(kl):
            abT[j, i] = 0.0
    ju = 0
    mult = np.empty(kl)  # the column's multipliers, apart from abT so that the update loop vectorises
    for j in range(n):
        km = min(kl, n - 1 - j)
        jp = 0
        big = abs(abT[j, kv])
        for i in range(1, km + 1):
            if abs(abT[j, kv + i]) > big:
                big, jp = abs(abT[j, kv + i]), i
        piv[j] = j + jp
        if abT[j, kv + jp] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                a, b = kv + j - c, kv + j + jp - c
                abT[c, a], abT[c, b] = abT[c, b], abT[c, a]
        if km > 0:
            rec = 1.0 / abT[j, kv]
            for i in range(km):
                abT[j, kv + 1 + i] *= rec
                mult[i] = abT[j, kv + 1 + i]
            for c in range(j + 1, ju + 1):
                # a view, a loop from 0 and no branch: numba then drops its negative-index checks and vectorises
                o = kv + j + 1 - c
                u = abT[c, o - 1]
                row = abT[c, o:o + km]
                for i in range(km):
                    row[i] -= mult[i] * u
    return info


@njit(cache=True, fastmath={"reassoc", "contract"})
def band_solve(abT, kl, ku, piv, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_lu`."""
    n = abT.shape[0]
    kv = kl + ku
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        k = piv[j]
        if k != j:
            b[j], b[k] = b[k], b[j]
        x = b[j]
        seg, lcol = b[j + 1:j + 1 + lm], abT[j, kv + 1:kv + 1 + lm]  # views: the loop vectorises
        for i in range(lm):
            seg[i] -= lcol[i] * x
    for j in range(n - 1, -1, -1):
        b[j] /= abT[j, kv]
        x = b[j]
        lo = max(0, j - kv)
        seg, ucol = b[lo:j], abT[j, kv + lo - j:kv]
        for i in range(j - lo):
            seg[i] -= x * ucol[i]


@njit(cache=True)
def band_cholesky(abT, kl, ku, L):
    """Cholesky factor of the symmetric band matrix in ``abT`` (its lower half) into ``L``; False if not SPD.

    ``L`` (n, 2 kl + 2), from :func:`cholesky_storage`, holds the factor
    twice: by columns, ``L[j, i] = L(j + i, j)`` for i <= kl, and by rows,
    ``L[j, kl + 1 + i] = L(j, j - kl + i)`` for i < kl, with
    ``L[j, 2 kl + 1] = 1 / L(j, j)``.  The rows let the forward
    substitution of :func:`cholesky_solve` run as dot products over values
    already computed (a fifth faster than updating the entries still to
    come, which a solve per Newton iteration notices).

    A quarter of the banded LU's work (no pivoting, no fill-in above the
    band): the iteration matrix of an ANCF mesh, ``M + beta_p K``, is
    symmetric and, but for states far beyond a limit point with long
    steps, positive definite.  ``abT`` is left unchanged, so that a
    failure can fall back to :func:`band_lu`.
    """
    n = abT.shape[0]
    kv = kl + ku
    for j in range(n):
        for i in range(min(kl, n - 1 - j) + 1):
            L[j, i] = abT[j, kv + i]  # A(j + i, j)
    col = np.empty(kl + 1)  # column j of L apart from L, so that the update loop vectorises
    for j in range(n):
        ajj = L[j, 0]
        if not ajj > 0.0:
            return False
        ajj = np.sqrt(ajj)
        L[j, 0] = ajj
        kn = min(kl, n - 1 - j)
        rec = 1.0 / ajj
        for i in range(1, kn + 1):
            L[j, i] *= rec
            col[i] = L[j, i]
        for c in range(1, kn + 1):
            # views, loops from 0 and no branch: numba then drops its negative-index checks and vectorises
            lc = col[c]
            row = L[j + c]
            src = col[c:kn + 1]
            for i in range(src.size):
                row[i] -= src[i] * lc
    for j in range(n):
        for i in range(kl):
            c = kl - i  # L(j, j - c) = L[j - c, c]
            L[j, kl + 1 + i] = L[j - c, c] if j >= c else 0.0
        L[j, 2 * kl + 1] = 1.0 / L[j, 0]
    return True


def cholesky_storage(n: int, kl: int) -> np.ndarray:
    """The array ``L`` (n, 2 kl + 2) that :func:`band_cholesky` fills."""
    return np.zeros((n, 2 * (kl + 1)))


@njit(cache=True, fastmath={"reassoc", "contract"})
def cholesky_solve(L, b):
    """Solve ``L L^T x = b`` in place with the factor of :func:`band_cholesky`."""
    n = L.shape[0]
    kl = L.shape[1] // 2 - 1
    for j in range(min(kl, n)):  # the first rows reach back fewer than kl entries
        acc = 0.0
        for i in range(kl - j, kl):
            acc += L[j, kl + 1 + i] * b[j - kl + i]
        b[j] = (b[j] - acc) * L[j, 2 * kl + 1]
    for j in range(kl, n):
        acc = 0.0
        base = j - kl
        for i in range(kl):
            acc += L[j, kl + 1 + i] * b[base + i]
        b[j] = (b[j] - acc) * L[j, 2 * kl + 1]
    for j in range(n - 1, -1, -1):
        k = min(kl, n - 1 - j)
        acc = 0.0
        for i in range(k):
            acc += L[j, 1 + i] * b[j + 1 + i]
        b[j] = (b[j] - acc) * L[j, 2 * kl + 1]


def band_storage(ab: np.ndarray) -> np.ndarray:
    """The transposed storage of this module from LAPACK gbtrf storage ``ab`` (2 kl + ku + 1, n)."""
    return np.ascontiguousarray(np.asarray(ab, dtype=float).T)
