"""Scatter of element vectors and matrices into global vectors, CSR and LAPACK band storage.

The sparsity pattern of a beam mesh never changes, so every index is
computed once: one ``np.bincount`` per assembly, no COO -> CSR
conversion.  DOFs marked ``-1`` (fixed coordinates, padding of mixed nodal
maps) are dropped, so solvers assemble directly on the free unknowns.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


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
        dofs = np.asarray(dofs, dtype=np.int64)
        self.n, self.nd = int(n), dofs.shape[1]
        keep = dofs >= 0
        self._vec_idx = np.where(keep, dofs, n).ravel()  # dropped entries go to a spare slot
        rows = np.broadcast_to(dofs[:, :, None], dofs.shape + (self.nd,))
        cols = np.broadcast_to(dofs[:, None, :], dofs.shape + (self.nd,))
        kk = (rows >= 0) & (cols >= 0)
        key = np.where(kk, rows * n + cols, n * n).ravel()
        uniq, inv = np.unique(key, return_inverse=True)
        if uniq.size and uniq[-1] == n * n:  # the spare slot of dropped entries
            uniq = uniq[:-1]
        self._mat_idx = inv
        self._nnz = uniq.size
        r, c = uniq // n, uniq % n
        self._indices = c.astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=n))]).astype(np.int32)
        self.kl = int(np.max(r - c, initial=0))
        self.ku = int(np.max(c - r, initial=0))
        # LAPACK gbtrf storage: A[i, j] at ab[kl + ku + i - j, j], 2 kl + ku + 1 rows
        self._band_rows = 2 * self.kl + self.ku + 1
        band = (self.kl + self.ku + r - c) * n + c
        self._band_idx = np.append(band, self._band_rows * n)[inv]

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
