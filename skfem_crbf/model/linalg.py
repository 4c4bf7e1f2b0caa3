"""Banded LU factorisation (LAPACK gbtrf/gbtrs) for beam matrices.

Beam coordinates are numbered node by node, so every mass, tangent and
iteration matrix of a mesh is banded with a half-bandwidth below twice the
nodal coordinate count, whatever the number of elements.  A banded LU is
several times faster than a general sparse LU at these sizes and its
factors are reused across Newton iterations.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy.linalg import lapack

from ..kinematics.lru import LRUCache


class SingularMatrixError(np.linalg.LinAlgError):
    """The matrix to factorise is singular (e.g. a mechanism left unconstrained)."""


class BandedLU:
    """LU factors of a band matrix in LAPACK gbtrf storage.

    Parameters
    ----------
    ab : ndarray (2 kl + ku + 1, n)
        ``A[i, j]`` at ``ab[kl + ku + i - j, j]`` (the first ``kl`` rows are
        workspace), as produced by :meth:`skfem_crbf.model.assembly.Assembler.band`.
    kl, ku
        Number of sub- and super-diagonals.
    """

    def __init__(self, ab: np.ndarray, kl: int, ku: int):
        if not np.all(np.isfinite(ab)):
            raise SingularMatrixError("matrix has non-finite entries")
        self.kl, self.ku = kl, ku
        self.lu, self.piv, info = lapack.dgbtrf(ab, kl, ku, overwrite_ab=1)
        if info > 0:
            raise SingularMatrixError(f"matrix is singular (zero pivot at unknown {info - 1})")

    def solve(self, b: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self.lu, self.kl, self.ku, b, self.piv)
        if info != 0:  # pragma: no cover - only for malformed arguments
            raise ValueError(f"dgbtrs failed with info={info}")
        return x


#: factors of recently seen constant matrices (masses), keyed by their band entries
_FACTORS = LRUCache(8)
#: larger matrices are factorised afresh (a cache entry would hold as much memory as the model)
FACTOR_CACHE_BYTES = 2 ** 21


def factor_once(ab: np.ndarray, kl: int, ku: int) -> BandedLU:
    """:class:`BandedLU` of a constant matrix, shared by every matrix with the same band entries.

    For the mass matrices of systems built again and again (sweeps,
    studies); the factors are never modified by :meth:`BandedLU.solve`.
    """
    key = (ab.shape, int(kl), int(ku), ab.tobytes()) if ab.nbytes <= FACTOR_CACHE_BYTES else None
    return _FACTORS.get(key) or _FACTORS.put(key, BandedLU(ab, kl, ku))


def factor_keyed(key, band, kl: int, ku: int) -> BandedLU:
    """:func:`factor_once` of the band matrix ``band()``, found by ``key`` without building the band.

    ``key`` is a hashable that determines every entry of the matrix (e.g.
    the cache keys of a model's element masses and of the scatter that
    assembles them; None: no key, the band is built and looked up by its
    entries).  A hit costs neither the assembly nor the hash of the entries.
    """
    lu = _FACTORS.get(key)
    if lu is None:
        ab = band()
        lu = factor_once(ab, kl, ku)
        if ab.nbytes <= FACTOR_CACHE_BYTES:
            _FACTORS.put(key, lu)
    return lu


def clear_cache() -> None:
    """Forget every cached factorisation (for tests and memory)."""
    _FACTORS.clear()


def band_to_dense(ab: np.ndarray, kl: int, ku: int) -> np.ndarray:
    """Dense matrix of gbtrf band storage (for checks and small problems)."""
    n = ab.shape[1]
    A = np.zeros((n, n))
    for d in range(-kl, ku + 1):  # d = j - i
        j = np.arange(max(0, d), min(n, n + d))
        A[j - d, j] = ab[kl + ku - d, j]
    return A


@njit(cache=True)
def _csr_matvec(indptr, indices, data, x, y):
    for i in range(indptr.size - 1):
        acc = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            acc += data[k] * x[indices[k]]
        y[i] = acc


class CSRProduct:
    """``A @ x`` for a fixed CSR matrix without scipy's per-call dispatch.

    Integrators multiply the same small mass matrix thousands of times;
    scipy's dispatch costs more than the product itself at these sizes.
    """

    def __init__(self, A):
        A = A.tocsr()
        self.shape = A.shape
        self._args = (A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data.astype(float))

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        y = np.empty(self.shape[0])
        _csr_matvec(*self._args, np.ascontiguousarray(x, dtype=float), y)
        return y


def element_quadratic(x: np.ndarray, A_el: np.ndarray, element_dofs: np.ndarray) -> float:
    """``1/2 x^T A x`` with A the assembly of the element matrices ``A_el`` (nel, m, m).

    ``element_dofs`` (m, nel) as ``BeamModel.element_dofs``.  The kinetic
    energy of every output sample: element by element, compiled, a third of
    the time of the batched NumPy product and its gather at these sizes.
    """
    return float(element_quadratics(np.asarray(x, dtype=float)[None, :], A_el, element_dofs)[0])


def element_quadratics(X: np.ndarray, A_el: np.ndarray, element_dofs: np.ndarray) -> np.ndarray:
    """:func:`element_quadratic` of every row of X (k, n): a block of output samples in one call.

    The same compiled loop for one row or many, so that a sample's energy
    does not depend on the block it is measured in.
    """
    out = np.empty(X.shape[0])
    _element_quadratics(np.ascontiguousarray(X, dtype=float), A_el, np.ascontiguousarray(element_dofs), out)
    return out


@njit(cache=True, fastmath={"reassoc", "contract"})  # reassociation lets the row products vectorise
def _element_quadratics(X, A_el, dofs, out):
    m, nel = dofs.shape
    xe = np.empty(m)
    for k in range(X.shape[0]):
        acc = 0.0
        for el in range(nel):
            for i in range(m):
                xe[i] = X[k, dofs[i, el]]
            for i in range(m):
                s = 0.0
                for j in range(m):
                    s += A_el[el, i, j] * xe[j]
                acc += xe[i] * s
        out[k] = 0.5 * acc
