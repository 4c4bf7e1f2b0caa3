"""External loads as generalized ANCF forces, one protocol for statics and dynamics.

A load is anything with ``force(e, t)`` (the generalized force in ANCF
coordinates, n_e) and ``stiffness(e, t)`` (``dF/de``, sparse, or None where
it does not depend on the configuration).  The static Newton evaluates them
at its load factor ``lam`` as ``lam F(e, t)`` and the dynamics at the
current time; both reach the reduced coordinates through ``B^T`` like every
other force.  Loads add up with ``+``.
"""
from __future__ import annotations

from typing import Callable, Protocol, Sequence, runtime_checkable

import numpy as np
import scipy.sparse as sp

from ..kinematics.geometry import finite_vector
from ..kinematics.rotations import skew


@runtime_checkable
class Load(Protocol):
    """The load protocol: what both solvers call.

    Optional attributes that let solvers skip work: ``dead`` (True: the
    force does not depend on ``e``, ``stiffness`` is None) and ``steady``
    (True: it does not depend on ``t``).  Absent means False.  A
    conservative load may give ``potential(e, t)`` and, for a block of
    samples at once, ``potentials(E, t)`` (the same values row by row).
    """

    def force(self, e: np.ndarray, t: float) -> np.ndarray:
        """Generalized ANCF force (n_e,) at ANCF coordinates ``e`` and time ``t``."""

    def stiffness(self, e: np.ndarray, t: float) -> sp.spmatrix | None:
        """``dF/de`` (n_e, n_e), or None for a dead load."""


class LoadSum:
    """Several loads acting together (what ``load_a + load_b`` gives)."""

    def __init__(self, loads: Sequence[Load]):
        self.loads = []
        for load in loads:
            # the Protocol's isinstance inspects every member: try the common classes first
            if not isinstance(load, (LoadSum, AffineLoad, NodalMoment, TimeScaled)) and not isinstance(load, Load):
                raise TypeError(f"{load!r} is not a load (it needs force(e, t) and stiffness(e, t))")
            self.loads.extend(load.loads if isinstance(load, LoadSum) else [load])
        self.dead = all(getattr(x, "dead", False) for x in self.loads)
        self.steady = all(getattr(x, "steady", False) for x in self.loads)

    def force(self, e, t=0.0):
        if not self.loads:
            return np.zeros_like(e)
        return sum((x.force(e, t) for x in self.loads[1:]), self.loads[0].force(e, t))

    def potential(self, e, t=0.0) -> float:
        """Potential energy of the conservative loads among them (gravity, dead point forces)."""
        return sum(x.potential(e, t) for x in self.loads if hasattr(x, "potential"))

    def potentials(self, E: np.ndarray, t: np.ndarray) -> np.ndarray:
        """:meth:`potential` of every row of ``E`` (k, n_e) at the times ``t`` (k,): the same sums, to the bit.

        A load's own ``potentials(E, t)`` is used where the class that gives it
        also gives its ``potential`` (a subclass that changes only the one
        formula is asked sample by sample).
        """
        V = np.zeros(len(E))
        for x in self.loads:
            if not hasattr(x, "potential"):
                continue
            if hasattr(x, "potentials") and _owner(type(x), "potentials") is _owner(type(x), "potential"):
                V = V + x.potentials(E, t)  # without a call per sample
            else:
                V = V + np.array([x.potential(e, tk) for e, tk in zip(E, t)], dtype=float)
        return V

    def stiffness(self, e, t=0.0):
        ks = [k for k in (x.stiffness(e, t) for x in self.loads) if k is not None]
        return sum(ks[1:], ks[0]).tocsr() if ks else None

    def __add__(self, other):
        return LoadSum([self, other])

    def __repr__(self):
        return f"LoadSum({self.loads!r})"


def _owner(cls, name: str):
    """The class of ``cls``'s MRO that defines ``name``."""
    return next(c for c in cls.__mro__ if name in c.__dict__)


def total_load(loads) -> LoadSum:
    """One :class:`LoadSum` from a load, a list of loads or None (no load)."""
    if loads is None:
        return LoadSum([])
    return LoadSum(list(loads) if isinstance(loads, (list, tuple)) else [loads])


class AffineLoad:
    """``F(e) = constant + linear @ e`` in ANCF coordinates.

    Point forces and gravity are dead (``linear`` None); a concentrated
    moment through the gradient coordinates is linear in them.
    """

    def __init__(self, constant: np.ndarray, linear: sp.spmatrix | None = None, potential: bool = False):
        self.constant = np.asarray(constant, dtype=float)
        if not np.all(np.isfinite(self.constant)):
            raise ValueError("the external load contains NaN or infinite values")
        self.linear = None if linear is None else sp.csr_matrix(linear)
        self.dead = self.linear is None
        self.steady = True
        self._potential = potential and self.dead

    def force(self, e, t=0.0):
        return self.constant if self.linear is None else self.constant + self.linear @ e

    def stiffness(self, e=None, t=0.0):
        return self.linear

    def potential(self, e, t=0.0) -> float:
        """Potential energy ``-F . e`` of a conservative dead load (gravity), else 0."""
        return -float(self.constant @ e) if self._potential else 0.0

    def potentials(self, E: np.ndarray, t=None) -> np.ndarray:
        """:meth:`potential` of every row of ``E`` (row by row: a matrix product would sum in another order)."""
        c = self.constant
        return np.array([-float(c @ e) for e in E]) if self._potential else np.zeros(len(E))

    def __add__(self, other):
        return LoadSum([self, other])


class TimeScaled:
    """``fn(t) * load`` (a load scaled by a function of time, e.g. a ramp)."""

    def __init__(self, load: Load, fn: Callable[[float], float]):
        if not isinstance(load, Load) or not callable(fn):
            raise TypeError("scaled(load, fn) needs a load and a callable fn(t)")
        self.load, self.fn = load, fn
        self.dead = getattr(load, "dead", False)
        self.steady = False

    def _factor(self, t):
        f = float(self.fn(t))
        if not np.isfinite(f):
            raise ValueError(f"the time function of a load is not finite at t = {t:g}")
        return f

    def force(self, e, t=0.0):
        return self._factor(t) * self.load.force(e, t)

    def stiffness(self, e, t=0.0):
        k = self.load.stiffness(e, t)
        return None if k is None else self._factor(t) * k

    def __add__(self, other):
        return LoadSum([self, other])


def scaled(load: Load, fn: Callable[[float], float]) -> TimeScaled:
    """The load ``load`` times ``fn(t)``: a time-dependent load in dynamics."""
    return TimeScaled(load, fn)


def _offsets(names) -> np.ndarray:
    """Offsets of r, r_y and r_z within a node's ANCF coordinates."""
    return np.array([3 * names.index(kind) for kind in ("r", "r_y", "r_z")], dtype=np.int64)


def _node_offset(model, node) -> int:
    nodes = model.nodes(node)
    if nodes.size != 1:
        raise ValueError(f"a point load or moment acts at one node, got the selection {node!r} "
                         f"({nodes.size} nodes); add one load per node")
    return int(nodes[0]) * model.layout.ne


def point_load(model, node: int, force) -> AffineLoad:
    """Dead force (3,) in N acting at the centreline point of a node."""
    force = finite_vector(force, "point load")
    f = np.zeros(model.n_e)
    k = _node_offset(model, node)
    f[k:k + 3] = force
    return AffineLoad(f, potential=True)


class NodalMoment:
    """A concentrated moment on the cross-section of a node (dead or follower).

    It works through the node's section vectors ``a2 = r_y``, ``a3 = r_z``
    (every element has them: ANCF coordinates or, for CRBF nodes, the
    columns of A), never through ``r_x``, which differs from the section
    normal by the shear angle.  The generalized forces are

        Q_{a_j} = M' x a_j,    M' = (tr(G) I - G)^{-1} M,    G = a2 a2^T + a3 a3^T,

    chosen so that a rigid rotation of the current section,
    ``da_j = dphi x a_j``, does the work ``M . dphi`` exactly, however the
    section is stretched or sheared (``sum_j a_j x Q_j = (tr(G) I - G) M' = M``:
    the moment's torque and angular impulse are exact).  For an orthonormal
    section (CRBF nodes) ``tr(G) I - G = I + a1 a1^T`` with ``a1 = a2 x a3``,
    and the forces are ``Q_{a2} = m1 a3 / 2 - m3 a1``,
    ``Q_{a3} = m2 a1 - m1 a2 / 2`` with ``m_i = M . a_i``.

    A dead moment keeps its global vector M; a follower moment keeps its
    section components ``l_i`` (those of M in the reference section),
    ``M = l1 a2 x a3 + l2 a2 + l3 a3`` (on ANCF nodes it stretches with the
    section, to the order of its strain).  The stiffness dQ/de is exact
    (unsymmetric):

        dQ_j/da_k = -[a_j]x dM'/da_k + delta_jk [M']x,
        dM'/da_k = (tr(G) I - G)^{-1} (dM/da_k - 2 M' a_k^T + (a_k . M') I + a_k M'^T).
    """

    def __init__(self, model, node: int, moment, follower: bool = False):
        moment = finite_vector(moment, "moment")
        names = model.elem.dofnames
        k = _node_offset(model, node)
        self.idx = [k + 3 * names.index(kind) + np.arange(3) for kind in ("r_y", "r_z")]
        self.n_e = model.n_e
        self.follower = bool(follower)
        a2, a3 = (model.e0[i] for i in self.idx)
        A0 = np.column_stack([np.cross(a2, a3), a2, a3])
        self.moment = moment
        self.local = np.linalg.solve(A0, moment)  # section components in the reference
        self.dead = False
        self.steady = True
        self._node, self._offsets = k // model.layout.ne, _offsets(names)

    def compiled_record(self):
        """``(kind, node, offsets, vector, follower)`` for the compiled step (:mod:`skfem_crbf.forces.node_loads_numba`)."""
        return 0, self._node, self._offsets, self.local if self.follower else self.moment, self.follower

    def _state(self, e):
        a2, a3 = (np.asarray(e)[i] for i in self.idx)
        l1, l2, l3 = self.local
        M = l1 * np.cross(a2, a3) + l2 * a2 + l3 * a3 if self.follower else self.moment
        A = (a2 @ a2 + a3 @ a3) * np.eye(3) - np.outer(a2, a2) - np.outer(a3, a3)
        A_inv = np.linalg.inv(A)
        return (a2, a3), M, A_inv, A_inv @ M

    def force(self, e, t=0.0):
        a, _, _, Mp = self._state(e)
        F = np.zeros(self.n_e)
        for i, aj in zip(self.idx, a):
            F[i] = np.cross(Mp, aj)
        return F

    def stiffness(self, e, t=0.0) -> sp.csr_matrix:
        a, M, A_inv, Mp = self._state(e)
        I = np.eye(3)
        l1, l2, l3 = self.local
        dM = ([-l1 * skew(a[1]) + l2 * I, l1 * skew(a[0]) + l3 * I] if self.follower
              else [np.zeros((3, 3)), np.zeros((3, 3))])
        dMp = [A_inv @ (dM[k] - 2.0 * np.outer(Mp, a[k]) + (a[k] @ Mp) * I + np.outer(a[k], Mp)) for k in (0, 1)]
        rows, cols, vals = [], [], []
        for j in (0, 1):
            for k in (0, 1):
                blk = -skew(a[j]) @ dMp[k] + (skew(Mp) if j == k else 0.0)
                rows.append(np.repeat(self.idx[j], 3))
                cols.append(np.tile(self.idx[k], 3))
                vals.append(blk.ravel())
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(self.n_e, self.n_e))

    def __add__(self, other):
        return LoadSum([self, other])


def nodal_moment(model, node: int, moment, follower: bool = False) -> NodalMoment:
    """Concentrated moment (3,) in N m on the cross-section of a node, any element.

    ``follower=True`` turns the moment with the section (its components in
    the section frame stay those at the reference); otherwise it keeps its
    global direction.  See :class:`NodalMoment` for the virtual work.
    """
    return NodalMoment(model, node, moment, follower)


def gravity(model, g) -> AffineLoad:
    """Gravity: body force rho g over the volume (a conservative dead load)."""
    return AffineLoad(model.gravity_force(finite_vector(g, "gravity")), potential=True)
