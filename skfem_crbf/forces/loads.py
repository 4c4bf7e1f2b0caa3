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
    return int(model.nodes(node)[0]) * model.layout.ne


def point_load(model, node: int, force) -> AffineLoad:
    """Dead force (3,) in N acting at the centreline point of a node."""
    force = finite_vector(force, "point load")
    f = np.zeros(model.n_e)
    k = _node_offset(model, node)
    f[k:k + 3] = force
    return AffineLoad(f, potential=True)


def nodal_moment(model, node: int, moment) -> AffineLoad:
    """Concentrated moment (3,) in N m at a node, through its gradient coordinates.

    With the gradients ``a_i = r_x, r_y, r_z`` of the node, the virtual work
    ``M . dtheta`` with ``dtheta = 1/2 sum_i a_i x da_i`` (exact for a rigid
    rotation of an orthonormal triad) gives ``Q_{a_i} = 1/2 M x a_i``, linear
    in the gradients.  This needs all three gradients, i.e. an ANCF24-parent
    node; on LINBEAM18 meshes apply a force couple instead.
    """
    moment = finite_vector(moment, "moment")
    names = model.elem.dofnames
    if not {"r_x", "r_y", "r_z"} <= set(names):
        raise ValueError("a concentrated moment needs r_x, r_y and r_z at the node (ANCF24-parent "
                         "elements); on LINBEAM18/CRBF12 meshes apply a force couple instead")
    k = _node_offset(model, node)
    half_skew = 0.5 * skew(moment)
    rows, cols, vals = [], [], []
    for kind in ("r_x", "r_y", "r_z"):
        idx = k + 3 * names.index(kind) + np.arange(3)
        rows.append(np.repeat(idx, 3))
        cols.append(np.tile(idx, 3))
        vals.append(half_skew.ravel())
    lin = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                        shape=(model.n_e, model.n_e))
    return AffineLoad(np.zeros(model.n_e), lin)


def gravity(model, g) -> AffineLoad:
    """Gravity: body force rho g over the volume (a conservative dead load)."""
    return AffineLoad(model.gravity_force(finite_vector(g, "gravity")), potential=True)
