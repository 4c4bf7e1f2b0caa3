"""Run-time monitors: stop near a rotation singularity, warn where elements turn too much."""
from __future__ import annotations

import warnings

import numpy as np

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
        raise RotationSingularityError(
            f"node {node}: the {name} rotation parameters are close to their singularity at "
            f"t = {t:.6g} s (measure {measure:.3g} < {threshold}); rerun with "
            "rotation='rotation_vector' (CLI: --rotation rotation_vector) or an ANCF element "
            "(the angles are measured from each node's reference section, so this is a rotation "
            "of about 90 degrees from the start)")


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

    def __call__(self, q: np.ndarray, t: float) -> None:
        ang = self.system.element_rotation_angles(q, t)
        el = int(np.argmax(ang))
        if ang[el] > self.worst[0]:
            self.worst = (float(ang[el]), el, float(t))
        if self.warn and not self.warned and ang[el] > self.limit_deg:
            self.warned = True
            warnings.warn(f"element {el} turns its cross-section by {ang[el]:.1f} degrees between its nodes "
                          f"at t = {t:.4g} s, more than {self.limit_deg:g}: the interpolated section vectors "
                          "lose accuracy, refine the mesh (the run's worst element is in its stats)",
                          RuntimeWarning, stacklevel=3)

    def summary(self) -> dict:
        """``max_element_rotation_deg``, the element and the time where it occurred."""
        angle, el, t = self.worst
        return {"max_element_rotation_deg": angle, "max_element_rotation_element": el,
                "max_element_rotation_t": t}
