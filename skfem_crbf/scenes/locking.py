"""Two classic locking scenes: the roll-up of a straight beam and the 45-degree bend.

Both use the beam's own cross-section vectors for loads and report the tip
beside a reference value:

* roll-up: straight beam L = 10, h x h section, EI = 100 (E = 1200 / h^4),
  nu = 0, clamped at x = 0, end moment ``f 2 pi EI / L`` about z; the
  Euler-Bernoulli tip is ``(rho sin(L/rho), rho (1 - cos(L/rho)), 0)``,
  ``rho = EI / M`` (f = 1 closes a full circle).
* 45-degree bend (Bathe & Bolourchi 1979): R = 100, 45 degree arc in the x-y
  plane, square section of side ``side``, E = 1e7, nu = 0, clamped, dead tip
  force ``600 side^4`` out of the plane (the 1 x 1 case: tip (15.9, 47.2,
  53.4) in Bathe & Bolourchi; (15.79, 47.23, 53.37) in Simo & Vu-Quoc 1986
  with 8 elements).
"""
from __future__ import annotations

import numpy as np

from ..forces.loads import nodal_moment, point_load
from ..forces.material import Material
from ..kinematics.geometry import arc_beam, straight_beam
from ..model.beam import BeamModel
from ..solvers.static import solve_static

ROLLUP = dict(length=10.0, EI=100.0)
BEND = dict(radius=100.0, angle=np.pi / 4, E=1e7, force=600.0)
#: published tips of the 1 x 1 bend
BEND_PUBLISHED = {"Bathe & Bolourchi 1979": (15.9, 47.2, 53.4), "Simo & Vu-Quoc 1986 (8 el.)": (15.79, 47.23, 53.37)}


def rollup_exact(f: float) -> np.ndarray:
    """Euler-Bernoulli tip of the roll-up with the moment fraction ``f``."""
    L, EI = ROLLUP["length"], ROLLUP["EI"]
    rho = EI / (f * 2 * np.pi * EI / L)
    return np.array([rho * np.sin(L / rho), rho * (1 - np.cos(L / rho)), 0.0])


def rollup(element: str, elements: int, h: float, f: float, model: str = "ecm", **model_options) -> dict:
    """Solve the roll-up; returns ``tip``, ``exact``, ``error`` (|tip - exact| / L) and the solve."""
    L, EI = ROLLUP["length"], ROLLUP["EI"]
    m = BeamModel(straight_beam(L, elements, h, h), element, Material(12 * EI / h**4, 0.0), model,
                  **model_options)
    res = solve_static(m, nodal_moment(m, elements, (0.0, 0.0, f * 2 * np.pi * EI / L)), m.clamp(0))
    tip, exact = m.node_position(res.e, elements), rollup_exact(f)
    return {"tip": tip, "exact": exact, "error": float(np.linalg.norm(tip - exact) / L),
            "_model": m, "_result": res}


def bend_45(element: str, elements: int, side: float = 1.0, model: str = "ecm", **model_options) -> dict:
    """Solve the 45-degree bend; returns ``tip`` and the solve."""
    beam = arc_beam(BEND["radius"], BEND["angle"], elements, side, side, center=(BEND["radius"], 0, 0),
                    start=(-1, 0, 0), plane_normal=(0, 0, -1))
    m = BeamModel(beam, element, Material(BEND["E"], 0.0), model, **model_options)
    res = solve_static(m, point_load(m, elements, (0.0, 0.0, BEND["force"] * side**4)), m.clamp(0))
    return {"tip": m.node_position(res.e, elements), "_model": m, "_result": res}
