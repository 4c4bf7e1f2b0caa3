"""Prescribed motion: coordinates of nodes that follow given functions of time (a rheonomic constraint).

A motion drives all reduced coordinates of some nodes.  It gives their
values, velocities and accelerations at a time, consistent with each other
(the integrators see a smooth constraint, not a jump).  The system treats
the driven coordinates like fixed ones, with these values instead of the
reference (:class:`~skfem_crbf.model.system.BeamSystem`).
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

from ..forces.time_functions import TimeFunction
from ..kinematics.geometry import finite_vector
from ..kinematics.rotations import rotation_about, skew
from .step_data import time_record


class Motion(Protocol):
    """The motion protocol: ``dofs`` (reduced indices it drives) and ``state(t)``."""

    dofs: np.ndarray

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Values, velocities and accelerations of ``dofs`` at time ``t``."""


class RigidRotation:
    """Nodes turned rigidly about a fixed axis by the angle ``angle(t)`` (e.g. a clamp on a rotating hub).

    Positions turn about ``center``, gradients and section frames with them:
    ``e(t) = R(theta) e0`` (about the centre for positions),
    ``e' = theta' K e``, ``e'' = (theta'' K + theta'^2 K^2) e`` with
    ``K = skew(axis)``.  For CRBF nodes the reduced velocities and
    accelerations follow from ``e' = B p'`` and ``e'' = B p'' + gamma``
    (B has full column rank for a rigid section, so the least-squares
    solution is exact).

    Parameters
    ----------
    model
        The beam model.
    nodes
        Node selection (as :meth:`BeamModel.nodes`).
    axis
        Rotation axis (3,), normalised here.
    angle
        A :class:`~skfem_crbf.forces.time_functions.TimeFunction` with
        ``angle(0) = 0`` (the motion starts at the reference).
    center
        A point on the axis.
    names
        Which of the nodes' coordinates are driven (names as in
        :meth:`BeamModel.dofs`), default all of them.  A clamped face fixes
        ``["r", "section"]`` (r_y, r_z or the CRBF rotations) but not r_x: driving r_x too also
        holds the axial stretch at the root, which shortens the centrifugal
        stretch on coarse meshes (``tests/test_motion.py`` drives the face).
    """

    def __init__(self, model, nodes, axis, angle: TimeFunction, center=(0.0, 0.0, 0.0), names=None):
        axis = finite_vector(axis, "rotation axis")
        if not np.linalg.norm(axis) > 0:
            raise ValueError("the rotation axis must not be zero")
        if not all(callable(getattr(angle, name, None)) for name in ("__call__", "d1", "d2")):
            raise TypeError("angle must be a time function with value, d1 and d2 (skfem_crbf.forces.time_functions)")
        if abs(angle(0.0)) > 1e-12:
            raise ValueError(f"the prescribed angle must start at 0 (the reference), got {angle(0.0)!r}")
        self.model, self.angle = model, angle
        self.axis = axis / np.linalg.norm(axis)
        self.K = skew(self.axis)
        self.center = finite_vector(center, "rotation centre")
        self.nodes = model.nodes(nodes)
        layout = model.layout
        all_dofs = np.concatenate([layout.node_dofs(k) for k in self.nodes])
        self.dofs = all_dofs if names is None else model.dofs(self.nodes, list(names))
        where = {int(d): i for i, d in enumerate(all_dofs)}  # node order (tied nodes need not be sorted)
        self._pick = np.array([where[int(d)] for d in self.dofs], dtype=np.int64)
        ne = layout.ne
        self._e0 = np.array([model.e0[k * ne:(k + 1) * ne] for k in self.nodes])  # (m, ne)
        position = np.array([name == "r" for name in model.elem.dofnames])
        # every nodal vector as a row, positions relative to the axis (they turn about it)
        X = self._e0.reshape(len(self.nodes), -1, 3).copy()
        X[:, position] -= self.center
        self._X = X.reshape(-1, 3)
        self._shift = np.zeros_like(X)
        self._shift[:, position] = self.center
        self._shift = self._shift.reshape(-1, 3)
        self._K2 = self.K @ self.K
        # each node's map and frame, looked up once (state() runs every step)
        self._maps = [layout.node_map(k) for k in self.nodes]
        self._ancf_only = all(m.is_identity for m, _ in self._maps)
        self._entries = None if self._ancf_only else self._linear_entries(model)

    def _ancf(self, t):
        th, w, a = float(self.angle(t)), float(self.angle.d1(t)), float(self.angle.d2(t))
        K, K2 = self.K, self._K2
        Y = self._X @ rotation_about(K, th).T
        shape = (len(self.nodes), -1)
        return ((Y + self._shift).reshape(shape), (w * (Y @ K.T)).reshape(shape),
                (Y @ (a * K + w * w * K2).T).reshape(shape))

    def _linear_entries(self, model):
        """Where every CRBF node's rotation parameters follow the angle linearly: ``(pick, lin, const)``.

        A node turned about the axis n (in its reference frame, n = A0^T axis) has ``R(theta) =
        R_n(angle)``; where the parametrisation gives that on a line, ``theta = angle u`` (a rotation
        vector: u = n, for every angle; Euler angles: u = e_i where n is their i-th axis) and
        ``theta' = angle' u``, ``theta'' = angle'' u`` exactly, without inverting the map.  Per driven
        coordinate ``pick`` is its flat position in the turned rows (vectors: r, r_x), or -1 with the
        value ``lin angle + const`` (rotation parameters; ``alpha``, which a rigid motion keeps).
        None where a node does not qualify (its reference parameters are not zero, or no line of
        parameters gives the rotation): :meth:`state` then inverts the map.  The line goes on past a
        parametrisation's singularity (a rotation vector's full turn): the driven node's map is never
        inverted and it is not watched, while its free neighbours are (``check_state``).
        """
        layout = model.layout
        ne, entry = layout.ne, {}
        probe = np.array([0.4, 1.9, -2.7, 5.0])
        for i, (k, (m, A0)) in enumerate(zip(self.nodes, self._maps)):
            dofs = layout.node_dofs(k)
            if m.is_identity:
                for j, d in enumerate(dofs):
                    entry[int(d)] = (i * ne + j, 0.0, 0.0)
                continue
            if m.rotation is None or set(m.slices) - {"theta", "alpha"} - {arg for how, arg in m.sources
                                                                          if how == "copy"}:
                return None  # a map with blocks this rule does not know: state() inverts it
            p0 = m.from_ancf(self._e0[i][None, :], None if A0 is None else A0[None], verify=False)[0]
            if np.abs(p0[m.slices["theta"]]).max() > 1e-14:
                return None
            n = self.axis if A0 is None else A0.T @ self.axis
            turned = [rotation_about(skew(n), a) for a in probe]
            u = next((c for c in [n, *np.eye(3), *(-np.eye(3))] if np.allclose(
                m.rotation.derivatives(probe[:, None] * c[None, :])[0], turned, rtol=0, atol=1e-12)), None)
            if u is None:
                return None
            copied = {arg: kind for (how, arg), kind in zip(m.sources, m.kinds) if how == "copy"}
            for block, sl in m.slices.items():
                for c, j in enumerate(range(sl.start, sl.stop)):
                    if block == "theta":
                        entry[int(dofs[j])] = (-1, float(u[c]), 0.0)
                    elif block == "alpha":  # the stretch of r_x: a rigid motion keeps it
                        entry[int(dofs[j])] = (-1, 0.0, float(p0[j]))
                    else:  # a copied vector (r, r_x): turned as an ANCF node's
                        entry[int(dofs[j])] = (i * ne + 3 * m.kinds.index(copied[block]) + c, 0.0, 0.0)
        rows = [entry[int(d)] for d in self.dofs]
        return (np.array([r[0] for r in rows], dtype=np.int64), np.array([r[1] for r in rows], dtype=float),
                np.array([r[2] for r in rows], dtype=float))

    def compiled_record(self):
        """``(angle record, K, K^2, X, shift, pick, lin, const)`` for the compiled step, or None.

        ANCF nodes (their reduced coordinates are the turned vectors) and CRBF nodes whose rotation
        parameters follow the angle on a line (:meth:`_linear_entries`) qualify, with an angle that has
        a compiled form (every time function of the package) and ``state`` not overridden;
        :mod:`skfem_crbf.model.motion_numba` evaluates them.
        """
        # a subclass that changes the angle's formulas but inherits the record would be driven by its parent's
        angle = time_record(self.angle)
        if angle is None:
            return None
        if self._ancf_only:
            n = self._pick.size
            return angle, self.K, self._K2, self._X, self._shift, self._pick, np.zeros(n), np.zeros(n)
        if self._entries is None:
            return None
        return (angle, self.K, self._K2, self._X, self._shift, *self._entries)

    def state(self, t: float):
        e, ed, edd = self._ancf(t)
        if self._ancf_only:  # ANCF nodes: the reduced coordinates are the ANCF ones
            return tuple(x.reshape(-1)[self._pick] for x in (e, ed, edd))
        if self._entries is not None:  # the compiled record's formulas (see _linear_entries)
            pick, lin, const = self._entries
            rows = pick >= 0
            th, w, a = float(self.angle(t)), float(self.angle.d1(t)), float(self.angle.d2(t))
            out = []
            for x, scale, c in ((e, th, const), (ed, w, 0.0), (edd, a, 0.0)):
                y = lin * scale + c
                y[rows] = x.reshape(-1)[pick[rows]]
                out.append(y)
            return tuple(out)
        p, v, acc = [], [], []
        for i, (m, A0) in enumerate(self._maps):
            if m.is_identity:  # ANCF node: the reduced coordinates are the ANCF ones
                p.append(e[i]), v.append(ed[i]), acc.append(edd[i])
                continue
            # a rigid rotation of the node's (representable) reference: no representability check
            pk = m.from_ancf(e[i][None, :], None if A0 is None else A0[None], verify=False)[0]
            _, B, H = m.evaluate(pk[None, :], second=True, A0=None if A0 is None else A0[None])
            B_plus = np.linalg.pinv(B[0])  # B has full column rank: the least-squares solutions are exact
            vk = B_plus @ ed[i]
            gamma = 0.0 if H is None else np.einsum("amn,m,n->a", H[0], vk, vk)
            ak = B_plus @ (edd[i] - gamma)
            p.append(pk), v.append(vk), acc.append(ak)
        return tuple(np.concatenate(x)[self._pick] for x in (p, v, acc))
