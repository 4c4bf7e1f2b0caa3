"""Element-level mapping of ANCF forces and tangents to reduced coordinates (Eq. 14-15).

B is block diagonal per node, so the reduced quantities are formed element
by element from the parent's element arrays and the nodes' map blocks:

    Q_p = B^T Q_e,     S_el = B_el^T A_el B_el,

plus the node-level geometric blocks ``sum_i R_i d2e_i/dp2`` (and
``-B^T K_ext B`` of configuration-dependent loads), added to the element
that owns the node.  Everything is scattered once into band storage (or
CSR) on the kept coordinates; constrained ones are dropped at the scatter.
The static Newton, the dynamics and :meth:`BeamModel.reduced_residual` all
run through this one code path.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .assembly import assembler
from ..kinematics.lru import LRUCache


class ReducedMap:
    """Element-level ``B^T (.) B`` of a model on the coordinates ``free``.

    Parameters
    ----------
    model
        :class:`~skfem_crbf.model.beam.BeamModel`.
    free
        Reduced DOF indices that are kept (default: all); the others are
        constrained and dropped.
    """

    def __init__(self, model, free=None):
        layout = model.layout
        self.layout = layout
        self.identity = layout.is_identity
        n_p = layout.n_p
        self.free = np.arange(n_p) if free is None else np.asarray(free, dtype=np.int64)
        self.n = self.free.size
        t = model.pairs  # the elements' nodes, then the free bodies' pseudo-elements (mass only)
        self.n_elastic = model.nelements
        self._t = t
        # the index arrays follow from the numbering, the kept coordinates and the element pairs alone
        padded = layout.padded_dofs
        key = None if padded.nbytes > INDEX_CACHE_BYTES else \
            (model.parent, n_p, self.n_elastic, padded.shape, padded.tobytes(), self.free.tobytes(),
             t.shape, t.dtype.str, t.tobytes())
        idx = _INDEX_CACHE.get(key)
        if idx is None:
            idx = _INDEX_CACHE.put(key, _index_arrays(model, self.free, n_p))
        free_nodes, self._slots, self._shared, self.assembler, owner, slot, self._owner = idx
        # own copies of what the compiled step's data take as they are (shared arrays are read-only)
        self._free_nodes, self.owner_element, self.owner_slot = free_nodes.copy(), owner.copy(), slot.copy()

    def kinematics(self, p: np.ndarray, second: bool = True):
        """``e = f(p)``, node-level padded ``B`` and ``d2e/dp2`` (None, None for ANCF meshes)."""
        if self.identity:
            return p, None, None
        return self.layout.evaluate_nodes(p, second=second)

    def reduce(self, Bn, R: np.ndarray) -> np.ndarray:
        """``B^T R`` on the kept coordinates, R a global ANCF vector."""
        if Bn is None:
            return R[self.free]
        rn = np.einsum("kam,ka->km", Bn, R.reshape(Bn.shape[0], -1))
        if not self._shared:  # each kept coordinate belongs to one node: a plain assignment
            out = np.zeros(self.n + 1)
            out[self._slots] = rn
            return out[:self.n]
        return np.bincount(self._slots.ravel(), weights=rn.ravel(), minlength=self.n + 1)[:self.n]

    def blockdiag(self, Xn: np.ndarray) -> np.ndarray:
        """Element arrays (nel, 2 ne, 2 s) of node-level blocks (nnodes, ne, s)."""
        t0, t1 = self._t
        ne, s = Xn.shape[1:]
        out = np.zeros((t0.size, 2 * ne, 2 * s))
        out[:, :ne, :s] = Xn[t0]
        out[:, ne:, s:] = Xn[t1]
        return out

    def add_node_blocks(self, S: np.ndarray, G: np.ndarray) -> np.ndarray:
        """Add node-level blocks G (nnodes, s, s) to the element arrays S in place."""
        s = G.shape[1]
        for k, (nodes, elems) in enumerate(self._owner):
            S[elems, k * s:(k + 1) * s, k * s:(k + 1) * s] += G[nodes]
        return S

    def geometric_blocks(self, Hn, R: np.ndarray) -> np.ndarray:
        """``sum_i R_i d2e_i/dp2`` per node (nnodes, s, s)."""
        return np.einsum("ka,kamn->kmn", R.reshape(Hn.shape[0], -1), Hn)

    def pad(self, A: np.ndarray) -> np.ndarray:
        """Element arrays of the elastic elements (nel, ...) with zero blocks for the free bodies' pseudo-elements."""
        extra = self._t.shape[1] - A.shape[0]
        return A if extra == 0 else np.concatenate([A, np.zeros((extra,) + A.shape[1:])])

    def tangent(self, Bn, Hn, A: np.ndarray, R: np.ndarray | None = None, node_blocks=None) -> np.ndarray:
        """Element arrays of ``B^T A B + sum_i R_i d2e_i/dp2 (+ node_blocks)``.

        ``A`` are ANCF element matrices (nel, 2 ne, 2 ne), those of the
        free bodies' pseudo-elements zero if left out; ``node_blocks``
        optional extra ANCF node-level matrices (nnodes, ne, ne) (e.g.
        ``-dF_ext/de`` of moments), mapped as ``B_k^T N_k B_k``.
        """
        A = self.pad(A)
        if Bn is None:
            S = A.copy()
            if node_blocks is not None:
                self.add_node_blocks(S, node_blocks)
            return S
        Bel = self.blockdiag(Bn)
        S = np.matmul(Bel.transpose(0, 2, 1), A @ Bel)
        G = None
        if Hn is not None and R is not None:
            G = self.geometric_blocks(Hn, R)
        if node_blocks is not None:
            Nb = np.matmul(Bn.transpose(0, 2, 1), node_blocks @ Bn)
            G = Nb if G is None else G + Nb
        if G is not None:
            self.add_node_blocks(S, G)
        return S

    def csr(self, S: np.ndarray) -> sp.csr_matrix:
        return self.assembler.csr(S)

    def band(self, S: np.ndarray) -> np.ndarray:
        return self.assembler.band(S)


#: index arrays of recently seen (numbering, kept coordinates, element pairs), shared by their maps
_INDEX_CACHE = LRUCache(32)
#: larger meshes are indexed afresh (an entry holds a few times the numbering's bytes)
INDEX_CACHE_BYTES = 2 ** 18


def clear_cache() -> None:
    """Forget every cached index set (for tests and memory)."""
    _INDEX_CACHE.clear()


def _index_arrays(model, free: np.ndarray, n_p: int) -> tuple:
    """``(free_nodes, slots, shared, assembler, owner, slot, owner_lists)`` of :class:`ReducedMap` (read-only).

    ``free_nodes`` (nnodes, s_max): the kept index of every node slot (-1:
    dropped); ``slots``: the same with the dropped ones at ``n``; ``shared``:
    whether tied nodes share kept coordinates; the scatter on the kept
    coordinates; the element and slot (0, 1) that owns each node's
    node-level blocks, and per slot the ``(nodes, elements)`` it owns.
    """
    layout, t, n = model.layout, model.pairs, free.size
    if not np.array_equal(model.element_dofs.T, model.pair_dofs[:model.nelements]):  # pragma: no cover
        raise RuntimeError("element DOFs are not node blocks; the element-level mapping needs them")
    index = np.full(n_p, -1, dtype=np.int64)
    index[free] = np.arange(n)
    free_nodes = np.where(layout.padded_dofs >= 0, np.append(index, -1)[layout.padded_dofs], -1)
    slots = np.where(free_nodes >= 0, free_nodes, n)
    kept = free_nodes[free_nodes >= 0]
    shared = bool(kept.size) and np.bincount(kept).max() > 1  # tied nodes (joints) share coordinates
    scatter = assembler(np.concatenate([free_nodes[t[0]], free_nodes[t[1]]], axis=1), n)
    # Node-level blocks go to each node's first element, slot 0 or 1 of its node pair.
    owner = np.empty(layout.nnodes, dtype=np.int64)
    slot = np.empty(layout.nnodes, dtype=np.int64)
    owner[t[1]], slot[t[1]] = np.arange(t.shape[1]), 1
    owner[t[0]], slot[t[0]] = np.arange(t.shape[1]), 0
    lists = tuple((np.nonzero(slot == s)[0], owner[slot == s]) for s in (0, 1))
    for a in (free_nodes, slots, owner, slot) + lists[0] + lists[1]:
        a.flags.writeable = False
    return free_nodes, slots, shared, scatter, owner, slot, lists


def split_node_local(K: sp.spmatrix, ne: int):
    """``(local, rest)``: the node-diagonal blocks of a sparse ANCF matrix and the remainder (None if empty).

    Nodal moments couple the coordinates of one node only and map node by
    node; a load that couples different nodes (e.g. a spring between two
    nodes) leaves a remainder, which needs the global sparse path.
    """
    C = K.tocoo()
    same = C.row // ne == C.col // ne
    local = sp.csr_matrix((C.data[same], (C.row[same], C.col[same])), shape=K.shape)
    if same.all():
        return local, None
    rest = sp.csr_matrix((C.data[~same], (C.row[~same], C.col[~same])), shape=K.shape)
    return local, rest


def node_blocks_of(K: sp.spmatrix, nnodes: int, ne: int) -> np.ndarray:
    """Dense node-diagonal blocks (nnodes, ne, ne) of a sparse ANCF matrix that has no others."""
    C = K.tocoo()
    if np.any(C.row // ne != C.col // ne):
        raise ValueError("load stiffness couples different nodes; the element-level path needs node-local "
                         "loads (use BeamModel.reduced_residual, or solve_static, which falls back to it)")
    out = np.zeros((nnodes, ne, ne))
    np.add.at(out, (C.row // ne, C.row % ne, C.col % ne), C.data)
    return out
