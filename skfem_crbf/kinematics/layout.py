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


_EY, _EZ = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])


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
        first = maps[0] if maps else None
        # one map object on every node (the common case): one group, without a loop over the nodes
        same = bool(maps) and maps.count(first) == len(maps)  # NodalMap has no __eq__: counts identity
        parents = {first.parent} if same else {m.parent for m in maps}
        if len(parents) != 1:
            raise ValueError(f"all nodal maps of a mesh must share one parent basis, got {sorted(parents)}")
        self.maps = maps
        self.parent = parents.pop()
        self.ne = first.ne
        self.nnodes = len(maps)
        self.ties = list(ties)
        self.n_e = self.ne * self.nnodes
        self._b_pattern = None  # the rows and columns of the sparse B, built on first use (:meth:`evaluate`)
        if same and not self.ties:
            self._number_uniform(first)
        else:
            self._number_groups(maps)
        # with ties p is no longer e, even where every map is the identity
        self.is_identity = all(g[0].is_identity for g in self.groups) and not self.ties
        # one map on every node (no mixing, no ties): node-level arrays are plain reshapes
        self._uniform = len(self.groups) == 1 and not self.ties
        self.frames = [None] * len(self.groups)  # per group: reference frames A0, None = identity

    def _number_uniform(self, m) -> None:
        """The numbering of one map on every node, no ties: node k's coordinates are ``k s ... (k + 1) s - 1``.

        The arrays :meth:`_number_groups` gives in that case, as ranges.
        """
        nn, s, ne = self.nnodes, m.size, self.ne
        self._dof_flat = np.arange(nn * s, dtype=np.int64)
        self._dof_start = list(range(0, nn * s + 1, s))
        self.n_p = nn * s
        self.groups = [(m, np.arange(nn, dtype=np.int64), np.arange(nn * s, dtype=np.int64).reshape(nn, s),
                        np.arange(nn * ne, dtype=np.int64).reshape(nn, ne))]
        self.s_max = s
        self.padded_dofs = np.arange(nn * s, dtype=np.int64).reshape(nn, s)

    def _number_groups(self, maps) -> None:
        """Reduced indices node by node (ties share), the map groups (nodes, p and e indices) and the padding."""
        sizes = np.array([m.size for m in maps])
        # reduced indices of every node's coordinates, node by node: node k's are flat[start[k]:start[k + 1]]
        self._dof_flat, self._dof_start = _number_dofs(sizes, self.ties)
        self.n_p = int(self._dof_flat.max(initial=-1) + 1)
        by_key = {}
        for k, m in enumerate(maps):
            by_key.setdefault(id(m), (m, []))[1].append(k)
        self.groups = []
        start = np.asarray(self._dof_start[:-1], dtype=np.int64)
        for m, nodes in by_key.values():
            nodes = np.asarray(nodes, dtype=np.int64)
            pidx = self._dof_flat[start[nodes][:, None] + np.arange(m.size)]
            eidx = nodes[:, None] * self.ne + np.arange(self.ne)
            self.groups.append((m, nodes, pidx, eidx))
        # Node-level arrays padded to the largest map, so that element-level
        # products (B_el^T K_el B_el) run as one batched matmul even on meshes
        # that mix maps; padded columns carry the DOF index -1 and are dropped.
        self.s_max = int(sizes.max())
        self.padded_dofs = np.full((self.nnodes, self.s_max), -1, dtype=np.int64)
        for m, nodes, pidx, eidx in self.groups:
            self.padded_dofs[nodes, :m.size] = pidx

    def set_reference(self, e0: np.ndarray) -> None:
        """Take each CRBF node's section frame in ``e0`` as its rotation reference A0."""
        for i, (m, nodes, pidx, eidx) in enumerate(self.groups):
            if m.rotation is None:
                continue
            E = e0[eidx]
            a2, a3 = (E[:, 3 * m.kinds.index(kind):3 * m.kinds.index(kind) + 3] for kind in ("r_y", "r_z"))
            # the unit matrix multiplies exactly, but skipping it keeps X-axis beams as cheap as before;
            # A0 = [a2 x a3, a2, a3] equals it exactly where a2 and a3 do (then a2 x a3 is e_x)
            if (a2 == _EY).all() and (a3 == _EZ).all():
                self.frames[i] = None
                continue
            A0 = np.stack([np.cross(a2, a3), a2, a3], axis=2)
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
        node = int(node)  # a negative index counts from the end, as on a list of the nodes
        start = self._dof_start
        k = node + self.nnodes if node < 0 else node
        if not 0 <= k < self.nnodes:
            raise IndexError(f"node {node} is not in the mesh of {self.nnodes} nodes")
        return self._dof_flat[start[k]:start[k + 1]].copy()

    def names(self, node: int):
        return self.maps[node].names

    def from_ancf(self, e: np.ndarray) -> np.ndarray:
        """Reduced coordinates of an ANCF vector (e.g. p0 from e0)."""
        if self._uniform:  # p and e node by node in one group: the index arrays are plain reshapes
            return self.maps[0].from_ancf(e.reshape(self.nnodes, self.ne), self.frames[0]).ravel()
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
        if self._b_pattern is None:  # the row and column of every entry of B, group by group
            shapes = [(len(n), self.ne, m.size) for m, n, pi, ei in self.groups]
            rows = [np.broadcast_to(ei[:, :, None], sh).ravel() for (m, n, pi, ei), sh in zip(self.groups, shapes)]
            cols = [np.broadcast_to(pi[:, None, :], sh).ravel() for (m, n, pi, ei), sh in zip(self.groups, shapes)]
            self._b_pattern = (np.concatenate(rows), np.concatenate(cols))
        B = sp.csr_matrix((np.concatenate(data), self._b_pattern), shape=(self.n_e, self.n_p))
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


def _number_dofs(sizes, ties):
    """Reduced indices of every node's coordinates, node by node, tied ones sharing their partner's.

    Returns ``(flat, start)``: the indices of all nodes' coordinates one
    after another and the list of each node's first position (``nnodes + 1``
    Python ints).  Untied coordinates are numbered in that order; a tied one
    takes its partner's index (the partner is on a lower node, numbered first).
    """
    sizes = np.asarray(sizes, dtype=np.int64)
    start = [0] + np.cumsum(sizes).tolist()
    if not ties:
        return np.arange(start[-1], dtype=np.int64), start
    nnodes = len(sizes)
    partner = {}
    for a, b, slots_a, slots_b in ties:
        if not 0 <= a < nnodes or not 0 <= b < nnodes or a == b:
            raise ValueError(f"a joint ties two different nodes of the mesh, got {a} and {b}")
        for i, j in zip(slots_a, slots_b):
            if not (0 <= i < sizes[a] and 0 <= j < sizes[b]):
                raise ValueError(f"a joint ties coordinate {i} of node {a} to coordinate {j} of node {b}; "
                                 f"the nodes have {sizes[a]} and {sizes[b]}")
            lo, hi = ((a, i), (b, j)) if a < b else ((b, j), (a, i))
            if hi in partner:
                raise ValueError(f"coordinate {hi[1]} of node {hi[0]} is tied twice")
            partner[hi] = lo
    pos = {start[k] + j: start[a] + i for (k, j), (a, i) in partner.items()}  # flat positions
    tied = np.zeros(start[-1], dtype=bool)
    tied[list(pos)] = True
    flat = np.cumsum(~tied) - 1  # the untied coordinates numbered in order
    for hi in sorted(pos):  # lower positions first: a partner's own partner is resolved before
        flat[hi] = flat[pos[hi]]
    return flat.astype(np.int64), start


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
