"""Prescribed motions compiled: the driven coordinates at a time, inside the compiled step's loop.

With them a driven scene (a beam on a hub) runs whole output intervals in
one compiled call, as a scene without motions does, instead of returning to
Python at every step for the motion's state.  A motion takes part through
``compiled_record()`` (:meth:`~skfem_crbf.model.motion.RigidRotation.compiled_record`:
ANCF nodes turned about a fixed axis) with an angle that has one (every
time function of :mod:`skfem_crbf.forces.time_functions`, evaluated by its
compiled :func:`~skfem_crbf.forces.time_functions.evaluate`); any other
motion keeps the step-by-step path.  The formulas are those of
``RigidRotation._ancf``: ``e = R(theta) X + shift``, ``e' = theta' K (e - shift)``,
``e'' = (theta'' K + theta'^2 K^2)(e - shift)``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.time_functions import evaluate, pack_records
from .step_data import compiled_by


def motion_arrays(system):
    """The motions of ``system`` as arrays for :func:`drive`, or None if one has no compiled form.

    Returns ``(angle_off, angles, K, K2, X, shift, row_off, pick, dofs, pick_off, lin, const)``:
    the motions' angle records (:func:`~skfem_crbf.forces.time_functions.pack_records`,
    motion ``m``'s at ``angles[angle_off[m]]``); per motion its axis matrices ``K`` and ``K^2``;
    the rows of every motion's nodal vectors ``X`` (relative to the axis) and
    ``shift``, the motion ``m``'s rows at ``row_off[m]:row_off[m + 1]``; the
    driven entries ``pick`` (flat positions in the motion's rows, -1 for the value
    ``lin angle + const`` of a CRBF node's rotation parameter or stretch) and the
    reduced coordinates ``dofs`` they set, motion ``m``'s at
    ``pick_off[m]:pick_off[m + 1]``.
    """
    recs = []
    for motion, dofs in zip(system.motions, system._driven):
        own = getattr(type(motion), "compiled_record", None)
        rec = motion.compiled_record() if own is not None and compiled_by(type(motion), "compiled_record",
                                                                          ("state",)) else None
        if rec is None:
            return None
        recs.append((rec, np.asarray(dofs, dtype=np.int64)))
    f = lambda parts, shape: (np.ascontiguousarray(np.concatenate(parts), dtype=float) if parts  # noqa: E731
                              else np.zeros(shape))
    angle_off, angles = pack_records([r[0] for r, _ in recs])
    K, K2 = f([r[1][None] for r, _ in recs], (0, 3, 3)), f([r[2][None] for r, _ in recs], (0, 3, 3))
    X, shift = f([r[3] for r, _ in recs], (0, 3)), f([r[4] for r, _ in recs], (0, 3))
    row_off = np.cumsum([0] + [r[3].shape[0] for r, _ in recs]).astype(np.int64)
    pick = np.concatenate([r[5] for r, _ in recs]).astype(np.int64) if recs else np.zeros(0, dtype=np.int64)
    dofs = np.concatenate([d for _, d in recs]) if recs else np.zeros(0, dtype=np.int64)
    pick_off = np.cumsum([0] + [d.size for _, d in recs]).astype(np.int64)
    lin, const = f([r[6] for r, _ in recs], (0,)), f([r[7] for r, _ in recs], (0,))
    return angle_off, angles, K, K2, X, shift, row_off, pick, dofs, pick_off, lin, const


@njit(cache=True)
def drive(angle_off, angles, K, K2, X, shift, row_off, pick, dofs, pick_off, lin, const, t, p, pd, pdd):
    """Set the driven entries of ``p, pd, pdd`` (all reduced coordinates) to the motions' values at t."""
    R = np.empty((3, 3))
    Y = np.empty(3)
    for m in range(angle_off.size - 1):
        th, w, a = evaluate(angles, angle_off[m], t)
        s, c1 = np.sin(th), 1.0 - np.cos(th)
        for i in range(3):
            for j in range(3):
                R[i, j] = (1.0 if i == j else 0.0) + s * K[m, i, j] + c1 * K2[m, i, j]
        for q in range(pick_off[m], pick_off[m + 1]):
            if pick[q] < 0:  # a rotation parameter on its line, or a kept stretch
                k = dofs[q]
                p[k], pd[k], pdd[k] = lin[q] * th + const[q], lin[q] * w, lin[q] * a
                continue
            r = row_off[m] + pick[q] // 3
            c = pick[q] % 3
            for j in range(3):  # Y = R X, the turned vector relative to the axis
                Y[j] = R[j, 0] * X[r, 0] + R[j, 1] * X[r, 1] + R[j, 2] * X[r, 2]
            v = acc = 0.0
            for j in range(3):
                v += K[m, c, j] * Y[j]
                acc += (a * K[m, c, j] + w * w * K2[m, c, j]) * Y[j]
            k = dofs[q]
            p[k], pd[k], pdd[k] = Y[c] + shift[r, c], w * v, acc
