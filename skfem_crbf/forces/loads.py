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
    (True: it does not depend on ``t``).  Absent means False.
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
            if not isinstance(load, Load):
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

    def stiffness(self, e, t=0.0):
        ks = [k for k in (x.stiffness(e, t) for x in self.loads) if k is not None]
        return sum(ks[1:], ks[0]).tocsr() if ks else None

    def __add__(self, other):
        return LoadSum([self, other])

    def __repr__(self):
        return f"LoadSum({self.loads!r})"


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
    normal by the shear angle.  With ``a1 = a2 x a3``, the virtual rotation
    of the section is

        dtheta = a1 (a3 . da2 - a2 . da3) / 2 + a2 (a1 . da3) - a3 (a1 . da2),

    exact for a rigid rotation of an orthonormal section (then
    ``da_i = dtheta x a_i``).  The virtual work ``M . dtheta`` with the
    moment's section components ``m_i = M . a_i`` gives the generalized
    forces

        Q_{a2} = m1 a3 / 2 - m3 a1,        Q_{a3} = m2 a1 - m1 a2 / 2.

    A dead moment keeps its global vector M (``m_i`` change with the
    section); a follower moment keeps its section components, those of M in
    the reference section.  The stiffness dQ/de is exact (unsymmetric).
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
        self.local = A0.T @ moment  # section components in the reference
        self.dead = False
        self.steady = True

    def _section(self, e):
        a2, a3 = (np.asarray(e)[i] for i in self.idx)
        a1 = np.cross(a2, a3)
        m = self.local if self.follower else np.array([self.moment @ a1, self.moment @ a2, self.moment @ a3])
        return a1, a2, a3, m

    def force(self, e, t=0.0):
        a1, a2, a3, (m1, m2, m3) = self._section(e)
        F = np.zeros(self.n_e)
        F[self.idx[0]] = 0.5 * m1 * a3 - m3 * a1
        F[self.idx[1]] = m2 * a1 - 0.5 * m1 * a2
        return F

    def stiffness(self, e, t=0.0) -> sp.csr_matrix:
        a1, a2, a3, (m1, m2, m3) = self._section(e)
        S2, S3, I = skew(a2), skew(a3), np.eye(3)
        # the part with the components m_i held fixed (the whole of it for a follower moment)
        K22, K23 = m3 * S3, 0.5 * m1 * I - m3 * S2
        K32, K33 = -m2 * S3 - 0.5 * m1 * I, m2 * S2
        if not self.follower:  # dead: m1 = M.(a2 x a3), m2 = M.a2, m3 = M.a3 vary too
            M = self.moment
            dm1_2, dm1_3 = np.cross(a3, M), np.cross(M, a2)
            K22 = K22 + 0.5 * np.outer(a3, dm1_2)
            K23 = K23 + 0.5 * np.outer(a3, dm1_3) - np.outer(a1, M)
            K32 = K32 + np.outer(a1, M) - 0.5 * np.outer(a2, dm1_2)
            K33 = K33 - 0.5 * np.outer(a2, dm1_3)
        i2, i3 = self.idx
        rows, cols, vals = [], [], []
        for ri, ci, blk in ((i2, i2, K22), (i2, i3, K23), (i3, i2, K32), (i3, i3, K33)):
            rows.append(np.repeat(ri, 3))
            cols.append(np.tile(ci, 3))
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
