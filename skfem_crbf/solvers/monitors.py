"""Run-time monitors: stop near a rotation singularity, warn where elements turn too much."""
from __future__ import annotations

import warnings

import numpy as np
from numba import njit

from .errors import RotationSingularityError, StepFailure


def check_state(system, q: np.ndarray, t: float) -> None:
    """Raise if the free coordinates ``q`` are not finite or a node is near its rotation singularity.

    Integrators call it after every accepted step (it is cheap).

    Raises
    ------
    StepFailure
        Non-finite state.
    RotationSingularityError
        Naming the node, the time and the remedy.
    """
    if not np.isfinite(q).all():
        raise StepFailure(f"non-finite state at t = {t:.6g} s")
    worst = system.rotation_singularity(q)
    if worst is not None:
        node, measure, threshold, name = worst
        if name == "rotation_vector":  # singular at a full turn from each node's reference section
            remedy = ("an ANCF element, or Euler angles where the rotation stays about one of their axes "
                      "(rotation='euler_xyz'; a node turned by a full turn from its reference section)")
        else:
            remedy = ("rotation='rotation_vector' (CLI: --rotation rotation_vector) or an ANCF element "
                      "(the angles are measured from each node's reference section, so this is a rotation "
                      "of about 90 degrees from the start)")
        raise RotationSingularityError(
            f"node {node}: the {name} rotation parameters are close to their singularity at "
            f"t = {t:.6g} s (measure {measure:.3g} < {threshold}); rerun with {remedy}")


class ElementRotationMonitor:
    """Watch how far each element turns its cross-section between its two nodes; warn once per run.

    The linear interpolation of nodal unit vectors (paper section 2.1)
    degrades when neighbouring nodal frames differ by more than about 30
    degrees.  The monitor keeps the worst element, angle and time of the
    run (:meth:`summary`) and warns at most once, when the limit is first
    passed; ``warn=False`` (the package's own studies, whose coarse meshes
    are chosen on purpose) only records.  One monitor per run.
    """

    def __init__(self, system, limit_deg: float = 30.0, warn: bool = True):
        self.system = system
        self.limit_deg = float(limit_deg)
        self.warn = bool(warn)
        self.worst = (-1.0, -1, 0.0)  # angle, element, time
        self.warned = False
        self._topology = _topology(system)

    def __call__(self, q: np.ndarray, t: float) -> None:
        self.observe(self.system.ancf(q, t), t, stacklevel=3)

    def observe(self, e: np.ndarray, t: float, stacklevel: int = 2) -> None:
        """Watch the state with ANCF coordinates ``e`` (of the whole mesh) at time t.

        ``stacklevel`` as :func:`warnings.warn`'s, counted from the caller.
        """
        self._take(_turns(e, *self._topology), t, stacklevel + 1)

    def turns_of_block(self, E: np.ndarray) -> np.ndarray:
        """Every element's angle (degrees) at each row of E (k, n_e): a block of samples in one call."""
        nnodes, iy, iz, t0, t1 = self._topology
        out = np.empty((E.shape[0], t0.size))
        _block_turns(np.ascontiguousarray(E, dtype=float).reshape(E.shape[0], nnodes, -1, 3), iy, iz, t0, t1,
                     out)
        return out

    def take(self, angles: np.ndarray, t: float, stacklevel: int = 2) -> None:
        """:meth:`observe` with the sample's angles already computed (a row of :meth:`turns_of_block`)."""
        self._take(angles, t, stacklevel + 1)

    def take_block(self, turns: np.ndarray, times: list, stacklevel: int = 2) -> None:
        """:meth:`take` for every row of ``turns`` (:meth:`turns_of_block`) at ``times``, in order."""
        worst = turns.max(axis=1) if turns.size else np.zeros(0)
        if not np.isfinite(worst).all():  # the row-by-row rules for NaN angles
            for row, t in zip(turns, times):
                self._take(row, t, stacklevel + 1)
            return
        if worst.size:
            j = int(np.argmax(worst))  # the first sample of the block's worst, as row by row
            self._take(turns[j], times[j], stacklevel + 1, warn=False)
        if self.warn and not self.warned:
            over = np.nonzero(worst > self.limit_deg)[0]
            if over.size:
                self._take(turns[over[0]], times[over[0]], stacklevel + 1)

    def _take(self, ang, t, stacklevel, warn=True):
        el = int(np.argmax(ang))
        worst = float(ang[el])
        if worst > self.worst[0]:
            self.worst = (worst, el, float(t))
        if warn and self.warn and not self.warned and worst > self.limit_deg:
            self.warned = True
            warnings.warn(f"element {el} turns its cross-section by {worst:.1f} degrees between its nodes "
                          f"at t = {t:.4g} s, more than {self.limit_deg:g}: the interpolated section vectors "
                          "lose accuracy, refine the mesh (the run's worst element is in its stats)",
                          RuntimeWarning, stacklevel=stacklevel + 1)

    def summary(self) -> dict:
        """``max_element_rotation_deg``, the element and the time where it occurred."""
        angle, el, t = self.worst
        return {"max_element_rotation_deg": angle, "max_element_rotation_element": el,
                "max_element_rotation_t": t}


def section_turns(system, e: np.ndarray) -> np.ndarray:
    """Angle (degrees) between the cross-section frames of each element's two nodes, at ANCF state ``e``.

    The compiled form of :meth:`~skfem_crbf.model.system.BeamSystem.element_rotation_angles`
    (same frames, same formula): the monitor runs at every output sample,
    where the NumPy form's two dozen small array operations cost more than
    a step of a fine mesh.
    """
    return _turns(e, *_topology(system))


def _topology(system) -> tuple:
    """Node count, the slots of r_y and r_z in a node's vectors, each element's two nodes."""
    model = system.model
    names = model.elem.dofnames
    t0, t1 = np.ascontiguousarray(model.beam.mesh.t[:2], dtype=np.int64)
    return model.layout.nnodes, names.index("r_y"), names.index("r_z"), t0, t1


def _turns(e, nnodes, iy, iz, t0, t1):
    out = np.empty(t0.size)
    _section_turns(np.ascontiguousarray(e, dtype=float).reshape(nnodes, -1, 3), iy, iz, t0, t1, out)
    return out


@njit(cache=True)
def _block_turns(Ek, iy, iz, t0, t1, out):
    for k in range(Ek.shape[0]):
        _section_turns(Ek[k], iy, iz, t0, t1, out[k])


@njit(cache=True)
def _section_turns(E, iy, iz, t0, t1, out):
    A = np.empty((E.shape[0], 3, 3))  # every node's frame once (a node has two elements)
    for k in range(A.shape[0]):
        x0, x1, x2 = E[k, iy, 0], E[k, iy, 1], E[k, iy, 2]
        n = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 / n, x1 / n, x2 / n
        y0, y1, y2 = E[k, iz, 0], E[k, iz, 1], E[k, iz, 2]
        d = y0 * x0 + y1 * x1 + y2 * x2
        y0, y1, y2 = y0 - d * x0, y1 - d * x1, y2 - d * x2
        n = np.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        y0, y1, y2 = y0 / n, y1 / n, y2 / n
        A[k, 0, 0], A[k, 1, 0], A[k, 2, 0] = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
        A[k, 0, 1], A[k, 1, 1], A[k, 2, 1] = x0, x1, x2
        A[k, 0, 2], A[k, 1, 2], A[k, 2, 2] = y0, y1, y2
    for el in range(t0.size):
        c = 0.0  # trace(A0^T A1) = 1 + 2 cos(angle)
        for i in range(3):
            for j in range(3):
                c += A[t0[el], i, j] * A[t1[el], i, j]
        out[el] = np.degrees(np.arccos(min(max((c - 1.0) / 2.0, -1.0), 1.0)))
