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
    """Warn once per element where its two nodal cross-sections differ by more than ``limit_deg``.

    The linear interpolation of nodal unit vectors (paper section 2.1)
    degrades when neighbouring nodal frames differ by more than about 30
    degrees.  One monitor per run: :func:`simulate` makes a new one.
    """

    def __init__(self, system, limit_deg: float = 30.0):
        self.system = system
        self.limit_deg = float(limit_deg)
        self.warned: set[int] = set()

    def __call__(self, q: np.ndarray, t: float) -> None:
        ang = self.system.element_rotation_angles(q)
        for el in np.nonzero(ang > self.limit_deg)[0]:
            if int(el) not in self.warned:
                self.warned.add(int(el))
                warnings.warn(f"element {int(el)} turns its cross-section by {ang[el]:.0f} degrees between its "
                              f"nodes at t = {t:.4g} s (> {self.limit_deg:.0f}): the interpolated "
                              "section vectors lose accuracy, refine the mesh", RuntimeWarning, stacklevel=3)
