"""Mesh-level nodal maps: e = f(p), the block-diagonal B and gamma (Eq. 14-15).

A :class:`NodalLayout` holds one :class:`~skfem_crbf.maps.NodalMap` per
node (maps may differ between nodes of one mesh as long as they share the
parent basis), numbers the reduced coordinates node by node, and evaluates
the mesh-level quantities with one vectorised call per map group.  B is
assembled sparse; nothing mesh-sized is ever dense.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class NodalLayout:
    """Per-node maps of a mesh.

    Parameters
    ----------
    maps
        One ``NodalMap`` per node, all on the same parent basis.
    """

    def __init__(self, maps):
        maps = list(maps)
        parents = {m.parent for m in maps}
        if len(parents) != 1:
            raise ValueError(f"all nodal maps of a mesh must share one parent basis, got {sorted(parents)}")
        self.maps = maps
        self.parent = parents.pop()
        self.ne = maps[0].ne
        self.nnodes = len(maps)
        sizes = np.array([m.size for m in maps])
        self.p_offsets = np.concatenate([[0], np.cumsum(sizes)])
        self.n_p = int(self.p_offsets[-1])
        self.n_e = self.ne * self.nnodes
        self.is_identity = all(m.is_identity for m in maps)
        self.groups = []
        by_key = {}
        for k, m in enumerate(maps):
            by_key.setdefault(id(m), (m, []))[1].append(k)
        for m, nodes in by_key.values():
            nodes = np.array(nodes)
            pidx = self.p_offsets[nodes][:, None] + np.arange(m.size)
            eidx = nodes[:, None] * self.ne + np.arange(self.ne)
            self.groups.append((m, nodes, pidx, eidx))
        rows = np.concatenate([np.broadcast_to(ei[:, :, None], (len(n), self.ne, m.size)).ravel()
                               for m, n, pi, ei in self.groups])
        cols = np.concatenate([np.broadcast_to(pi[:, None, :], (len(n), self.ne, m.size)).ravel()
                               for m, n, pi, ei in self.groups])
        self._b_rows, self._b_cols = rows, cols

    def node_dofs(self, node: int) -> np.ndarray:
        """Reduced DOF indices of one node."""
        return np.arange(self.p_offsets[node], self.p_offsets[node + 1])

    def names(self, node: int):
        return self.maps[node].names

    def from_ancf(self, e: np.ndarray) -> np.ndarray:
        """Reduced coordinates of an ANCF vector (e.g. p0 from e0)."""
        p = np.zeros(self.n_p)
        for m, nodes, pidx, eidx in self.groups:
            p[pidx] = m.from_ancf(e[eidx])
        return p

    def evaluate(self, p: np.ndarray, second: bool = True):
        """e = f(p), sparse B = de/dp (n_e x n_p) and per-group d2e/dp2.

        Returns
        -------
        e : ndarray (n_e,)
        B : csr_matrix
        H : list of (eidx, pidx, ndarray (m, ne, np, np) or None)
        """
        e = np.empty(self.n_e)
        data, H = [], []
        for m, nodes, pidx, eidx in self.groups:
            ek, Bk, Hk = m.evaluate(p[pidx], second=second)
            e[eidx] = ek
            data.append(Bk.ravel())
            H.append((eidx, pidx, Hk))
        B = sp.csr_matrix((np.concatenate(data), (self._b_rows, self._b_cols)),
                          shape=(self.n_e, self.n_p))
        return e, B, H

    def to_ancf(self, p: np.ndarray) -> np.ndarray:
        """e = f(p) only."""
        if self.is_identity:
            return np.array(p, dtype=float)
        e = np.empty(self.n_e)
        for m, nodes, pidx, eidx in self.groups:
            e[eidx] = m.evaluate(p[pidx], second=False)[0]
        return e

    def gamma(self, H, pdot: np.ndarray) -> np.ndarray:
        """Quadratic-velocity vector gamma = (dB/dt) p' = (d2e/dp2)[p', p'] (Eq. 11-14)."""
        g = np.zeros(self.n_e)
        for eidx, pidx, Hk in H:
            if Hk is not None:
                v = pdot[pidx]
                g[eidx] = np.einsum("kamn,km,kn->ka", Hk, v, v)
        return g

    def hessian_term(self, H, R: np.ndarray) -> sp.csr_matrix:
        """Geometric tangent term ``sum_i R_i d2e_i/dp2``, block diagonal (n_p x n_p).

        With ``R = -Q`` (Q the total generalized ANCF force) this is the
        second term of ``K_p = B^T K_e B - sum_i Q_i d2e_i/dp2``.
        """
        rows, cols, vals = [], [], []
        for eidx, pidx, Hk in H:
            if Hk is None:
                continue
            blk = np.einsum("ka,kamn->kmn", R[eidx], Hk)
            s = pidx.shape[1]
            rows.append(np.broadcast_to(pidx[:, :, None], (len(pidx), s, s)).ravel())
            cols.append(np.broadcast_to(pidx[:, None, :], (len(pidx), s, s)).ravel())
            vals.append(blk.ravel())
        if not vals:
            return sp.csr_matrix((self.n_p, self.n_p))
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(self.n_p, self.n_p))
