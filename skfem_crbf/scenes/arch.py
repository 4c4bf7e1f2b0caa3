"""A shallow clamped arch under a crown load: a snap-through (limit points, a bifurcation before them).

A circular arch of radius R = 100 over 2 x 0.2 rad (span 39.7, rise 1.99), square section 1 x 1,
E = 1e7, nu = 0 (ECM), clamped at both ends, with a dead point load P downward at the crown.
"""
from __future__ import annotations

import numpy as np

from ..forces.loads import point_load
from ..forces.material import Material
from ..kinematics.geometry import arc_beam
from ..model.beam import BeamModel

ARCH = {"radius": 100.0, "half_angle": 0.2, "side": 1.0, "E": 1e7}


def shallow_arch(element: str = "ancf24", elements: int = 20, load: float = 2e4, **model_options):
    """``(model, load, fixed, crown)``: the arch from (-R sin a, 0) over the crown (0, R (1 - cos a)) to (R sin a, 0).

    ``load`` is the crown load at load factor 1; ``crown`` the crown's node (``elements`` must be even).
    """
    if int(elements) != elements or elements < 2 or elements % 2:
        raise ValueError(f"elements must be an even count (a node at the crown), got {elements!r}")
    R, a = ARCH["radius"], ARCH["half_angle"]
    beam = arc_beam(R, 2 * a, int(elements), ARCH["side"], ARCH["side"], center=(0.0, -R * np.cos(a), 0.0),
                    start=(-np.sin(a), np.cos(a), 0.0), plane_normal=(0.0, 0.0, -1.0))
    m = BeamModel(beam, element, Material(ARCH["E"], 0.0), "ecm", **model_options)
    crown = int(elements) // 2
    fixed = np.union1d(m.clamp(0), m.clamp(int(elements)))
    return m, point_load(m, crown, (0.0, -float(load), 0.0)), fixed, crown
