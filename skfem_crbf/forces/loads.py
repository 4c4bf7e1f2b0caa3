"""External loads as generalized ANCF forces: point loads, moments, gravity.

Loads live in ANCF coordinates and reach the reduced coordinates through
``B^T`` like every other force.  A load is ``F(e) = constant + linear @ e``:
dead forces have ``linear = None``; a concentrated moment acting through the
gradient coordinates depends linearly on them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..kinematics.rotations import skew


def _vector(v, name):
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be three finite numbers, got {v!r}")
    return v


@dataclass
class Loads:
    """``F(e) = constant + linear @ e`` in ANCF coordinates."""

    constant: np.ndarray
    linear: sp.csr_matrix | None = None

    def __add__(self, other: "Loads") -> "Loads":
        lin = [x for x in (self.linear, other.linear) if x is not None]
        return Loads(self.constant + other.constant, sum(lin[1:], lin[0]) if lin else None)

    def force(self, e: np.ndarray, factor: float = 1.0) -> np.ndarray:
        f = self.constant if self.linear is None else self.constant + self.linear @ e
        return factor * f

    def stiffness(self, factor: float = 1.0):
        """dF/de (sparse) or None for dead loads."""
        return None if self.linear is None else factor * self.linear


def no_load(model) -> Loads:
    return Loads(np.zeros(model.n_e))


def point_load(model, node: int, force) -> Loads:
    """Dead force (3,) in N acting at the centreline point of a node."""
    force = _vector(force, "point load")
    node = int(model.nodes(node)[0])
    f = np.zeros(model.n_e)
    k = model.n_e // model.beam.nnodes
    f[node * k:node * k + 3] = force
    return Loads(f)


def nodal_moment(model, node: int, moment) -> Loads:
    """Concentrated moment (3,) in N m at a node, through its gradient coordinates.

    With the gradients ``a_i = r_x, r_y, r_z`` of the node, the virtual work
    ``M . dtheta`` with ``dtheta = 1/2 sum_i a_i x da_i`` (exact for a rigid
    rotation of an orthonormal triad) gives ``Q_{a_i} = 1/2 M x a_i``, linear
    in the gradients.  This needs all three gradients, i.e. an ANCF24-parent
    node; on LINBEAM18 meshes apply a force couple instead.
    """
    moment = _vector(moment, "moment")
    names = model.elem.dofnames
    if not {"r_x", "r_y", "r_z"} <= set(names):
        raise ValueError("a concentrated moment needs r_x, r_y and r_z at the node (ANCF24-parent "
                         "elements); on LINBEAM18/CRBF12 meshes apply a force couple instead")
    node = int(model.nodes(node)[0])
    k = model.n_e // model.beam.nnodes
    half_skew = 0.5 * skew(moment)
    rows, cols, vals = [], [], []
    for kind in ("r_x", "r_y", "r_z"):
        base = node * k + 3 * names.index(kind)
        idx = base + np.arange(3)
        rows.append(np.repeat(idx, 3))
        cols.append(np.tile(idx, 3))
        vals.append(half_skew.ravel())
    lin = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                        shape=(model.n_e, model.n_e))
    return Loads(np.zeros(model.n_e), lin)


def gravity(model, g) -> Loads:
    """Gravity: body force rho g over the volume."""
    return Loads(model.gravity_force(_vector(g, "gravity")))
