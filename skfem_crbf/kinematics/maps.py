"""Nodal coordinate maps e^k = f(p^k) on a parent ANCF basis (paper sections 3-5).

Every element of the paper is a parent basis (ANCF24 or LINBEAM18) plus a
map from reduced nodal coordinates ``p^k`` to the parent's ANCF nodal
coordinates ``e^k``:

=============  =========  =======================  ==============================
element        parent     p^k                      e^k = f(p^k)
=============  =========  =======================  ==============================
ANCF24         ancf24     [r, r_x, r_y, r_z]       identity
ANCF/CRBF18    ancf24     [r, r_x, theta]          [r, r_x, a2, a3]   (Eq. 6-13)
ANCF/CRBF14    ancf24     [r, theta, alpha]        [r, alpha a1, a2, a3] (Eq. 16-19)
LINBEAM18      linbeam18  [r, r_y, r_z]            identity
CRBF12         linbeam18  [r, theta]               [r, a2, a3]        (Eq. 23-24)
=============  =========  =======================  ==============================

A map returns f, its Jacobian ``B^k = de^k/dp^k`` and its second
derivatives ``d2e^k/dp^k2``.  From these one code path gives everything:
``gamma^k = (d2e/dp2)[p', p']`` (= ``(dB/dt) p'``, Eq. 11-13, 19, 24), and
the geometric tangent term ``sum_i Q_i d2e_i/dp2`` of statics.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .lru import LRUCache
from .rotations import get_rotation

PARENT_KINDS = {"ancf24": ("r", "r_x", "r_y", "r_z"), "linbeam18": ("r", "r_y", "r_z")}


class NodalMap:
    """A nodal coordinate map on a parent basis.

    Parameters
    ----------
    parent
        ``'ancf24'`` or ``'linbeam18'``.
    sources
        For each parent kind, how it is produced: ``('copy', name)`` copies
        the reduced block ``name``; ``('col', j)`` is column j of the
        rotation matrix A; ``('alpha_col', j)`` is ``alpha`` times it.
    blocks
        Reduced blocks ``[(name, size), ...]`` in order; ``'theta'`` has the
        rotation parametrisation's size.
    rotation
        Rotation parametrisation name (used only if a block is ``theta``).
    """

    def __init__(self, name: str, parent: str, sources, blocks, rotation: str = "euler_xyz"):
        self.name = name
        self.parent = parent
        self.kinds = PARENT_KINDS[parent]
        self.sources = tuple(sources)
        self.rotation = get_rotation(rotation) if any(b == "theta" for b, _ in blocks) else None
        sizes = {b: (self.rotation.size if b == "theta" else n) for b, n in blocks}
        self.slices, start = {}, 0
        for b, _ in blocks:
            self.slices[b] = slice(start, start + sizes[b])
            start += sizes[b]
        self.size = start
        self.ne = 3 * len(self.kinds)
        self.is_identity = all(s[0] == "copy" for s in self.sources) and self.size == self.ne
        self.names = [f"{b}^{c + 1}" if sizes[b] > 1 else b
                      for b, _ in blocks for c in range(sizes[b])]
        # the sources as integer codes for the compiled evaluation
        codes = {"copy": 0, "col": 1, "alpha_col": 2}
        self._codes = np.array([codes[how] for how, _ in self.sources], dtype=np.int64)
        self._args = np.array([self.slices[arg].start if how == "copy" else arg
                               for how, arg in self.sources], dtype=np.int64)
        self._th = self.slices["theta"].start if "theta" in self.slices else -1
        self._al = self.slices["alpha"].start if "alpha" in self.slices else -1
        # what from_ancf and evaluate depend on (the key of the references' cache)
        self._signature = (type(self), name, parent, self.sources,
                           tuple((b, sl.start, sl.stop) for b, sl in self.slices.items()),
                           None if self.rotation is None else (type(self.rotation), self.rotation.name))
        # p is e block by block in the parent's order: from_ancf is a copy
        self._plain = self.is_identity and [arg for _, arg in self.sources] == list(self.kinds)
        if self.rotation is not None and self.rotation.size != 3:  # pragma: no cover - both have 3
            raise ValueError("nodal maps need three rotation parameters")

    def __repr__(self):
        rot = f", rotation={self.rotation.name!r}" if self.rotation else ""
        return f"NodalMap({self.name!r}, parent={self.parent!r}{rot})"

    def evaluate(self, P: np.ndarray, second: bool = True, A0: np.ndarray | None = None):
        """f, B and d2e/dp2 for m nodes.

        Parameters
        ----------
        P : ndarray (m, size)
        A0 : ndarray (m, 3, 3), optional
            Reference section frames: the rotation is ``A = A0 R(theta)``,
            theta measured from the node's own reference (None: ``A = R(theta)``).

        Returns
        -------
        e : (m, ne)
        B : (m, ne, size)
        H : (m, ne, size, size) or None (None when the map is linear)
        """
        P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
        m = P.shape[0]
        e = np.zeros((m, self.ne))
        B = np.zeros((m, self.ne, self.size))
        second = bool(second and not self.is_identity)
        H = np.zeros((m, self.ne, self.size, self.size) if second else (1, 1, 1, 1))
        if self.rotation is not None:
            A, dA, ddA = self.rotation.derivatives(P[:, self.slices["theta"]])
            if A0 is not None:
                A, dA, ddA = (np.einsum("kij,kj...->ki...", A0, X) for X in (A, dA, ddA))
        else:
            A, dA, ddA = _NO_ROTATION
        _fill(P, self._codes, self._args, self._th, self._al, A, dA, ddA, e, B, H, second)
        return e, B, (H if second else None)

    def from_ancf(self, e0: np.ndarray, A0: np.ndarray | None = None, verify: bool = True) -> np.ndarray:
        """Reduced coordinates of ANCF nodal coordinates (m, ne), e.g. the reference.

        With reference frames ``A0`` (m, 3, 3) the rotation parameters are
        those of ``A0^T A`` (zero at the reference).  ``verify=False`` skips
        the check below, for callers whose coordinates are representable by
        construction (a rigid motion of a representable reference).

        Raises ``ValueError`` if the ANCF coordinates are not representable
        (e.g. non-orthonormal transverse gradients for a CRBF map).
        """
        e0 = np.atleast_2d(e0)
        m = e0.shape[0]
        if self._plain:  # the same numbers as the general path below, without evaluating the map
            P = np.array(e0, dtype=float)
            if verify and not np.all(np.isfinite(P)):
                raise ValueError(f"{self.name}: these ANCF nodal coordinates cannot be represented "
                                 "(they contain NaN or inf)")
            return P
        key = None
        if verify and e0.nbytes <= REFERENCE_CACHE_BYTES:  # a model's reference: models are built again and again
            key = (self._signature, e0.shape, e0.dtype.str, e0.tobytes(),
                   None if A0 is None else (A0.shape, A0.dtype.str, A0.tobytes()))
            P = _REFERENCES.get(key)
            if P is not None:
                return P.copy()
        vec = {kind: e0[:, 3 * k:3 * k + 3] for k, kind in enumerate(self.kinds)}
        P = np.zeros((m, self.size))
        if self.rotation is not None:
            a2, a3 = vec["r_y"], vec["r_z"]
            A = np.stack([np.cross(a2, a3), a2, a3], axis=2)
            if A0 is not None:
                A = np.einsum("kji,kjl->kil", A0, A)
            P[:, self.slices["theta"]] = self.rotation.from_matrix(A)
        for (how, arg), kind in zip(self.sources, self.kinds):
            if how == "copy":
                P[:, self.slices[arg]] = vec[kind]
            elif how == "alpha_col":
                P[:, self.slices["alpha"]] = np.linalg.norm(vec[kind], axis=1)[:, None]
        if not verify:
            return P
        back = self.evaluate(P, second=False, A0=A0)[0]
        err = np.abs(back - e0).max()
        if not err <= 1e-8 * max(1.0, np.abs(e0).max()):
            raise ValueError(f"{self.name}: these ANCF nodal coordinates cannot be represented "
                             f"(mismatch {err:.2e}); CRBF nodes need orthonormal r_y, r_z "
                             "(and r_x along r_y x r_z for CRBF14)")
        if key is not None:
            stored = P.copy()
            stored.flags.writeable = False
            _REFERENCES.put(key, stored)
        return P


_NO_ROTATION = (np.zeros((1, 3, 3)), np.zeros((1, 3, 3, 3)), np.zeros((1, 3, 3, 3, 3)))
#: verified reduced coordinates of recently seen references (:meth:`NodalMap.from_ancf`), by map and bytes
_REFERENCES = LRUCache(32)
#: larger references are converted afresh (the key holds their coordinates)
REFERENCE_CACHE_BYTES = 2 ** 18


def clear_cache() -> None:
    """Forget every cached reference (for tests and memory)."""
    _REFERENCES.clear()


@njit(cache=True)
def _fill(P, codes, args, th, al, A, dA, ddA, e, B, H, second):
    """e, B (and d2e/dp2) of every node from the sources: copy a block, a column of A, alpha times one."""
    for p in range(P.shape[0]):
        fill_node(P, p, codes, args, th, al, A, dA, ddA, e, B, H, second)


@njit(cache=True)
def fill_node(P, p, codes, args, th, al, A, dA, ddA, e, B, H, second):
    """Row p of e, B (and d2e/dp2) from one node's source codes (also used by the compiled time step)."""
    for k in range(codes.size):
        r, a = 3 * k, args[k]
        if codes[k] == 0:    # copy: e_k = p_block
            for i in range(3):
                e[p, r + i] = P[p, a + i]
                B[p, r + i, a + i] = 1.0
        elif codes[k] == 1:  # col: e_k = A[:, a](theta)
            for i in range(3):
                e[p, r + i] = A[p, i, a]
                for n in range(3):
                    B[p, r + i, th + n] = dA[p, i, a, n]
                    if second:
                        for l in range(3):
                            H[p, r + i, th + n, th + l] = ddA[p, i, a, n, l]
        else:                # alpha_col: e_k = alpha A[:, a](theta)
            alpha = P[p, al]
            for i in range(3):
                e[p, r + i] = alpha * A[p, i, a]
                B[p, r + i, al] = A[p, i, a]
                for n in range(3):
                    B[p, r + i, th + n] = alpha * dA[p, i, a, n]
                    if second:
                        H[p, r + i, th + n, al] = dA[p, i, a, n]
                        H[p, r + i, al, th + n] = dA[p, i, a, n]
                        for l in range(3):
                            H[p, r + i, th + n, th + l] = alpha * ddA[p, i, a, n, l]


def identity_map(parent: str) -> NodalMap:
    """Plain ANCF nodes: p = e."""
    kinds = PARENT_KINDS[parent]
    return NodalMap(parent, parent, [("copy", k) for k in kinds], [(k, 3) for k in kinds])


def crbf18_map(rotation: str = "euler_xyz") -> NodalMap:
    """ANCF/CRBF18: p = [r, r_x, theta], r_y = a2, r_z = a3 (Eq. 10-13)."""
    return NodalMap("crbf18", "ancf24", [("copy", "r"), ("copy", "r_x"), ("col", 1), ("col", 2)],
                    [("r", 3), ("r_x", 3), ("theta", 3)], rotation)


def crbf14_map(rotation: str = "euler_xyz") -> NodalMap:
    """ANCF/CRBF14: p = [r, theta, alpha], r_x = alpha a1, r_y = a2, r_z = a3 (Eq. 16-19)."""
    return NodalMap("crbf14", "ancf24",
                    [("copy", "r"), ("alpha_col", 0), ("col", 1), ("col", 2)],
                    [("r", 3), ("theta", 3), ("alpha", 1)], rotation)


def crbf12_map(rotation: str = "euler_xyz") -> NodalMap:
    """CRBF12 on LINBEAM18: p = [r, theta], r_y = a2, r_z = a3 (Eq. 23-24)."""
    return NodalMap("crbf12", "linbeam18", [("copy", "r"), ("col", 1), ("col", 2)],
                    [("r", 3), ("theta", 3)], rotation)


def free_body_maps(parent: str, rotation: str = "rotation_vector") -> list:
    """Maps of a free rigid body's node: p = [r, theta], e = [r, a1, a2, a3], a_i the columns of A(theta).

    The linear parent's nodes have no slot for a1, so there the body's node
    carries ``[r, a2, a3]`` and a second map, of a helper node whose theta
    is tied to the body's (:mod:`skfem_crbf.model.free_bodies`), carries
    ``[a1, a2, a3]``.
    """
    r_theta = [("r", 3), ("theta", 3)]
    if parent == "ancf24":
        return [NodalMap("free_body", parent, [("copy", "r"), ("col", 0), ("col", 1), ("col", 2)], r_theta, rotation)]
    return [NodalMap("free_body", parent, [("copy", "r"), ("col", 1), ("col", 2)], r_theta, rotation),
            NodalMap("free_body_axes", parent, [("col", 0), ("col", 1), ("col", 2)], [("theta", 3)], rotation)]
