"""Mesh-level nodal maps: e = f(p), the block-diagonal B and gamma (Eq. 14-15).

A :class:`NodalLayout` holds one :class:`~skfem_crbf.kinematics.maps.NodalMap` per
node (maps may differ between nodes of one mesh as long as they share the
parent basis), numbers the reduced coordinates node by node, and evaluates
the mesh-level quantities with one vectorised call per map group.  B is
assembled sparse; nothing mesh-sized is ever dense.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit


class NodalLayout:
    """Per-node maps of a mesh.

    Parameters
    ----------
    maps
        One ``NodalMap`` per node, all on the same parent basis.
    ties
        Joints by elimination: ``(a, b, slots_a, slots_b)`` makes the listed
        reduced coordinates of node ``b`` the same unknowns as those of node
        ``a`` (e.g. the position of two coincident nodes: a spherical
        joint; see :mod:`skfem_crbf.kinematics.joints`).  Tied coordinates
        get one reduced index, so every assembly adds both nodes'
        contributions to it.

    Rotation parameters of CRBF nodes are measured from each node's own
    reference section frame A0 (``A = A0 R(theta)``, theta = 0 at the
    reference) once :meth:`set_reference` has been called, so that their
    singularity is always 90 degrees of rotation (Euler angles) away from
    the start, whatever the beam's orientation.  Where A0 is the unit matrix
    (beams along X) nothing changes, to the last bit.
    """

    def __init__(self, maps, ties=()):
        maps = list(maps)
        parents = {m.parent for m in maps}
        if len(parents) != 1:
            raise ValueError(f"all nodal maps of a mesh must share one parent basis, got {sorted(parents)}")
        self.maps = maps
        self.parent = parents.pop()
        self.ne = maps[0].ne
        self.nnodes = len(maps)
        sizes = np.array([m.size for m in maps])
        self.ties = list(ties)
        self._dof_table = _number_dofs(sizes, self.ties)
        self.n_p = int(max(d.max(initial=-1) for d in self._dof_table) + 1)
        self.n_e = self.ne * self.nnodes
        # with ties p is no longer e, even where every map is the identity
        self.is_identity = all(m.is_identity for m in maps) and not self.ties
        self.groups = []
        by_key = {}
        for k, m in enumerate(maps):
            by_key.setdefault(id(m), (m, []))[1].append(k)
        for m, nodes in by_key.values():
            nodes = np.array(nodes)
            pidx = np.array([self._dof_table[k] for k in nodes])
            eidx = nodes[:, None] * self.ne + np.arange(self.ne)
            self.groups.append((m, nodes, pidx, eidx))
        rows = np.concatenate([np.broadcast_to(ei[:, :, None], (len(n), self.ne, m.size)).ravel()
                               for m, n, pi, ei in self.groups])
        cols = np.concatenate([np.broadcast_to(pi[:, None, :], (len(n), self.ne, m.size)).ravel()
                               for m, n, pi, ei in self.groups])
        self._b_rows, self._b_cols = rows, cols
        # Node-level arrays padded to the largest map, so that element-level
        # products (B_el^T K_el B_el) run as one batched matmul even on meshes
        # that mix maps; padded columns carry the DOF index -1 and are dropped.
        self.s_max = int(sizes.max())
        self.padded_dofs = np.full((self.nnodes, self.s_max), -1, dtype=np.int64)
        for k in range(self.nnodes):
            self.padded_dofs[k, :sizes[k]] = self.node_dofs(k)
        # one map on every node (no mixing, no ties): node-level arrays are plain reshapes
        self._uniform = len(self.groups) == 1 and not self.ties
        self.frames = [None] * len(self.groups)  # per group: reference frames A0, None = identity

    def set_reference(self, e0: np.ndarray) -> None:
        """Take each CRBF node's section frame in ``e0`` as its rotation reference A0."""
        for i, (m, nodes, pidx, eidx) in enumerate(self.groups):
            if m.rotation is None:
                continue
            vec = {kind: e0[eidx][:, 3 * k:3 * k + 3] for k, kind in enumerate(m.kinds)}
            a2, a3 = vec["r_y"], vec["r_z"]
            A0 = np.stack([np.cross(a2, a3), a2, a3], axis=2)
            # the unit matrix multiplies exactly, but skipping it keeps X-axis beams as cheap as before
            self.frames[i] = None if np.array_equal(A0, np.broadcast_to(np.eye(3), A0.shape)) else A0

    def node_map(self, node: int):
        """``(map, A0)`` of one node: its nodal map and reference frame (3, 3) or None."""
        for (m, nodes, pidx, eidx), A0 in zip(self.groups, self.frames):
            where = np.nonzero(nodes == node)[0]
            if where.size:
                return m, (None if A0 is None else A0[where[0]])
        raise ValueError(f"node {node} is not in the mesh")

    def rotation_singularity(self, p: np.ndarray, free: np.ndarray | None = None):
        """``(node, measure, threshold, name)`` of the first node past its parametrisation's threshold, or None.

        ``free``: reduced DOF indices that move; nodes whose rotation
        parameters are all fixed (a clamp) are not watched.
        """
        moving = None
        if free is not None:
            moving = np.zeros(self.n_p, dtype=bool)
            moving[free] = True
        for m, nodes, pidx, eidx in self.groups:
            if m.rotation is None:
                continue
            theta = pidx[:, m.slices["theta"]]
            measure = m.rotation.singularity_measure(p[theta])
            if moving is not None:
                measure = np.where(moving[theta].any(axis=1), measure, np.inf)
            k = int(np.argmin(measure))
            if measure[k] < m.rotation.singularity_threshold:
                return int(nodes[k]), float(measure[k]), m.rotation.singularity_threshold, m.rotation.name
        return None

    def node_dofs(self, node: int) -> np.ndarray:
        """Reduced DOF indices of one node (in the order of its map's names)."""
        return self._dof_table[node].copy()

    def names(self, node: int):
        return self.maps[node].names

    def from_ancf(self, e: np.ndarray) -> np.ndarray:
        """Reduced coordinates of an ANCF vector (e.g. p0 from e0)."""
        p = np.zeros(self.n_p)
        for (m, nodes, pidx, eidx), A0 in zip(self.groups, self.frames):
            p[pidx] = m.from_ancf(e[eidx], A0)
        return p

    def evaluate(self, p: np.ndarray):
        """e = f(p) and the sparse mesh-level B = de/dp (n_e x n_p).

        The solvers work node by node (:meth:`evaluate_nodes`); the sparse B
        serves global products such as ``B^T K B`` of loads that couple
        different nodes.
        """
        e = np.empty(self.n_e)
        data = []
        for (m, nodes, pidx, eidx), A0 in zip(self.groups, self.frames):
            ek, Bk, _ = m.evaluate(p[pidx], second=False, A0=A0)
            e[eidx] = ek
            data.append(Bk.ravel())
        B = sp.csr_matrix((np.concatenate(data), (self._b_rows, self._b_cols)),
                          shape=(self.n_e, self.n_p))
        return e, B

    def evaluate_nodes(self, p: np.ndarray, second: bool = True):
        """e = f(p) and node-level, padded B and d2e/dp2.

        Returns
        -------
        e : ndarray (n_e,)
        Bn : ndarray (nnodes, ne, s_max)
        Hn : ndarray (nnodes, ne, s_max, s_max), or None if every map is linear
        """
        if self._uniform:
            m = self.maps[0]
            ek, Bn, Hn = m.evaluate(p.reshape(self.nnodes, m.size), second=second, A0=self.frames[0])
            return ek.ravel(), Bn, (Hn if second and not self.is_identity else None)
        e = np.empty(self.n_e)
        Bn = np.zeros((self.nnodes, self.ne, self.s_max))
        Hn = None
        if second and not self.is_identity:
            Hn = np.zeros((self.nnodes, self.ne, self.s_max, self.s_max))
        for (m, nodes, pidx, eidx), A0 in zip(self.groups, self.frames):
            ek, Bk, Hk = m.evaluate(p[pidx], second=second, A0=A0)
            e[eidx] = ek
            Bn[nodes, :, :m.size] = Bk
            if Hn is not None and Hk is not None:
                Hn[nodes, :, :m.size, :m.size] = Hk
        return e, Bn, Hn

    def padded(self, x: np.ndarray) -> np.ndarray:
        """A reduced vector as node-level padded array (nnodes, s_max), zeros in the padding."""
        if self._uniform:
            return np.asarray(x).reshape(self.nnodes, self.s_max)
        return np.where(self.padded_dofs >= 0, np.append(x, 0.0)[self.padded_dofs], 0.0)

    def to_ancf(self, p: np.ndarray) -> np.ndarray:
        """e = f(p) only."""
        if self.is_identity:
            return np.array(p, dtype=float)
        e = np.empty(self.n_e)
        for (m, nodes, pidx, eidx), A0 in zip(self.groups, self.frames):
            e[eidx] = m.evaluate(p[pidx], second=False, A0=A0)[0]
        return e

    def gamma(self, Hn: np.ndarray, pdot: np.ndarray) -> np.ndarray:
        """Quadratic-velocity vector gamma = (dB/dt) p' = (d2e/dp2)[p', p'] (Eq. 11-14), (n_e,).

        ``Hn`` the node-level d2e/dp2 of :meth:`evaluate_nodes`, ``pdot`` all
        reduced velocities.
        """
        return hessian_quadratic(Hn, np.ascontiguousarray(self.padded(pdot))).ravel()


def _number_dofs(sizes, ties) -> list:
    """Reduced indices of every node's coordinates, node by node, tied ones sharing their partner's."""
    partner = {}
    for a, b, slots_a, slots_b in ties:
        if not 0 <= a < len(sizes) or not 0 <= b < len(sizes) or a == b:
            raise ValueError(f"a joint ties two different nodes of the mesh, got {a} and {b}")
        for i, j in zip(slots_a, slots_b):
            lo, hi = ((a, i), (b, j)) if a < b else ((b, j), (a, i))
            if hi in partner:
                raise ValueError(f"coordinate {hi[1]} of node {hi[0]} is tied twice")
            partner[hi] = lo
    table, n = [], 0
    for k, size in enumerate(sizes):
        idx = np.empty(size, dtype=np.int64)
        for j in range(size):
            if (k, j) in partner:
                a, i = partner[(k, j)]
                idx[j] = table[a][i]  # the lower node is numbered first
            else:
                idx[j], n = n, n + 1
        table.append(idx)
    return table


@njit(cache=True)
def hessian_quadratic(Hn: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``gamma[k, a] = sum_mn Hn[k, a, m, n] x[k, m] x[k, n]`` (node level, Eq. 11-14)."""
    nn, ne, s = Hn.shape[0], Hn.shape[1], Hn.shape[2]
    out = np.zeros((nn, ne))
    for k in range(nn):
        for a in range(ne):
            acc = 0.0
            for i in range(s):
                xi = x[k, i]
                if xi != 0.0:
                    row = 0.0
                    for j in range(s):
                        row += Hn[k, a, i, j] * x[k, j]
                    acc += xi * row
            out[k, a] = acc
    return out
