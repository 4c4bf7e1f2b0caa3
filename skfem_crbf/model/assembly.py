"""Scatter of element vectors and matrices into global vectors, CSR and LAPACK band storage.

The sparsity pattern of a beam mesh never changes, so every index is
computed once (and once per topology for all models: :func:`assembler`):
one ``np.bincount`` per assembly, no COO -> CSR conversion.  DOFs marked ``-1`` (fixed coordinates, padding of mixed nodal
maps) are dropped, so solvers assemble directly on the free unknowns.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..kinematics.lru import LRUCache

#: scatters of recently seen DOF tables: models of one topology share one
_CACHE = LRUCache(32)


def assembler(dofs: np.ndarray, n: int) -> "Assembler":
    """The :class:`Assembler` of ``dofs`` and ``n``, built once per DOF table and shared.

    The scatter depends on the table's entries only, so a model (and a
    system) of a topology seen before takes its index arrays from the
    cache instead of sorting nel nd^2 keys again.
    """
    dofs = np.ascontiguousarray(dofs, dtype=np.int64)
    key = (dofs.shape, dofs.tobytes(), int(n))
    out = _CACHE.get(key)
    if out is None:
        out = _CACHE.put(key, Assembler(dofs, n))
        out.key = key  # what its index arrays depend on (for caches of what it assembles)
    return out


#: skfem DOF numberings of recently seen (parent, topology) pairs
_NUMBERING = LRUCache(32)


def vector_numbering(mesh, elem_cls):
    """``(ElementVector(elem_cls(), 3), Dofs)`` of ``mesh``, built once per parent and topology.

    scikit-fem numbers DOFs from the element connectivity alone (not the
    coordinates), so meshes with equal ``t`` share one numbering; its
    ``element_dofs`` are read-only.
    """
    from skfem import ElementVector
    from skfem.assembly import Dofs
    key = (elem_cls.__module__, elem_cls.__qualname__, mesh.p.shape, mesh.t.shape, mesh.t.tobytes())
    out = _NUMBERING.get(key)
    if out is None:
        velem = ElementVector(elem_cls(), 3)
        dofs = Dofs(mesh, velem)
        dofs.element_dofs.flags.writeable = False
        out = _NUMBERING.put(key, (velem, dofs))
    return out


def clear_cache() -> None:
    """Forget every cached scatter and numbering (for tests and memory)."""
    _CACHE.clear()
    _NUMBERING.clear()


def matrix_pattern(dofs: np.ndarray, n: int, by_sort: bool | None = None):
    """Entries (r, c) of the element matrices' sum, in CSR order, and the entry of each element entry.

    Returns ``(inv, r, c)``: ``inv`` (nel nd nd,) the position of every
    element entry in the sorted unique list of (row, column) pairs (``r.size``
    for dropped ones).  Element DOFs lie within a band of the largest
    element span, so the pairs are marked on a (row, offset) grid whose
    flat order is the CSR order: linear time, where sorting all nel nd^2
    keys (``by_sort``, the fallback for wide bands) is not; both give the
    same arrays.
    """
    dofs = np.asarray(dofs, dtype=np.int64)
    n = int(n)
    nd = dofs.shape[1]
    keep = dofs >= 0
    rows = np.broadcast_to(dofs[:, :, None], dofs.shape + (nd,))
    cols = np.broadcast_to(dofs[:, None, :], dofs.shape + (nd,))
    kk = (rows >= 0) & (cols >= 0)
    half = int(np.max(np.where(keep, dofs, -1).max(axis=1, initial=-1)
                      - np.where(keep, dofs, n).min(axis=1, initial=n), initial=0))
    width = 2 * half + 1
    if by_sort is None:
        by_sort = n * width > 4 * kk.size  # a grid larger than the keys: a few far-apart nodes
    if by_sort:
        key = np.where(kk, rows * n + cols, n * n).ravel()
        uniq, inv = np.unique(key, return_inverse=True)
        if uniq.size and uniq[-1] == n * n:  # the spare slot of dropped entries
            uniq = uniq[:-1]
        return inv.ravel(), uniq // n, uniq % n
    size = n * width
    pos = np.where(kk, rows * width + (cols - rows + half), size).ravel()
    mark = np.zeros(size + 1, dtype=bool)
    mark[pos] = True
    mark[size] = False
    slots = np.flatnonzero(mark)
    rank = np.cumsum(mark) - 1
    rank[size] = slots.size  # the spare slot
    r = slots // width
    return rank[pos], r, slots % width - half + r


class Assembler:
    """Precomputed scatter for element arrays with DOF table ``dofs``.

    Parameters
    ----------
    dofs : ndarray (nel, nd) of int
        Global index of each local DOF, ``-1`` to drop it.
    n
        Number of global DOFs.
    """

    def __init__(self, dofs: np.ndarray, n: int):
        self.key = None  # set by :func:`assembler`
        dofs = np.asarray(dofs, dtype=np.int64)
        n = int(n)  # a Python int: n * n overflows int32 beyond 46341 DOFs (3862 ANCF24 elements)
        self.n, self.nd = n, dofs.shape[1]
        keep = dofs >= 0
        self._vec_idx = np.where(keep, dofs, n).ravel()  # dropped entries go to a spare slot
        inv, r, c = matrix_pattern(dofs, n)
        self._mat_idx = inv
        self._nnz = r.size
        self._indices = c.astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=n))]).astype(np.int32)
        self.kl = int(np.max(r - c, initial=0))
        self.ku = int(np.max(c - r, initial=0))
        # LAPACK gbtrf storage: A[i, j] at ab[kl + ku + i - j, j], 2 kl + ku + 1 rows
        self._band_rows = 2 * self.kl + self.ku + 1
        self._band_idx_cache = None
        # shared by the models of one topology (:func:`assembler`); the CSR index arrays go into every
        # matrix this assembles, so an in-place scipy operation (eliminate_zeros, sort_indices) raises
        # instead of changing the pattern of every other model
        for a in (self._vec_idx, self._mat_idx, self._indices, self._indptr):
            a.flags.writeable = False

    @property
    def _band_idx(self) -> np.ndarray:
        # built on first use: a model's own scatter assembles CSR only, the solvers' band only
        if self._band_idx_cache is None:
            r = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(self._indptr))
            c = self._indices.astype(np.int64)
            pos = np.append((self.kl + self.ku + r - c) * self.n + c, self._band_rows * self.n)
            self._band_idx_cache = pos[self._mat_idx]
            self._band_idx_cache.flags.writeable = False
        return self._band_idx_cache

    def vector(self, fe: np.ndarray) -> np.ndarray:
        """Sum element vectors (nel, nd) into a global vector (n,)."""
        return np.bincount(self._vec_idx, weights=np.ravel(fe), minlength=self.n + 1)[:self.n]

    def csr(self, Ke: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices (nel, nd, nd) into a CSR matrix (n, n)."""
        data = np.bincount(self._mat_idx, weights=np.ravel(Ke), minlength=self._nnz + 1)[:self._nnz]
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))

    def band(self, Ke: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Sum element matrices into LAPACK band storage (``2 kl + ku + 1`` x n).

        With ``out`` the sum is added to an existing band array of the same
        layout (for matrices assembled from several contributions).
        """
        size = self._band_rows * self.n
        ab = np.bincount(self._band_idx, weights=np.ravel(Ke), minlength=size + 1)[:size]
        ab = ab.reshape(self._band_rows, self.n)
        if out is not None:
            out += ab
            return out
        return ab
