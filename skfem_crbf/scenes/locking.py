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


def rollup_continuum(h: float, f: float, section: str = "deforming") -> np.ndarray:
    """Tip of the roll-up of a Saint Venant-Kirchhoff beam (nu = 0) whose sections stay plane.

    Euler-Bernoulli (:func:`rollup_exact`) is the thin limit; the continuum elements model a
    Saint Venant-Kirchhoff solid, whose bending is nonlinear at O((kappa h)^2).  Under a pure end
    moment the bent beam is a uniform arc: centreline stretch ``a``, section rotation ``k`` per unit
    reference length, and the section's height scaled by ``s`` (its width stays, nu = 0).  A fibre at
    height y then has the stretch ``u = a - s k y`` along the arc and no shear, so per unit length,
    with ``I2 = h^4 / 12`` and ``I4 = h^6 / 80`` (the section's second and fourth moments),

        W = E/8 [A (a^2 - 1)^2 + (6 a^2 - 2) (s k)^2 I2 + (s k)^4 I4] + E A / 8 (s^2 - 1)^2 - M k,

    the Green-Lagrange strains ``(u^2 - 1) / 2`` and ``(s^2 - 1) / 2`` integrated over the section.
    ``section="deforming"`` finds a, k and s where W is stationary: the kinematics of the elements whose
    section vectors are free (a linear field over the section, ANCF24 and LINBEAM18, which converge to
    it); ``"rigid"`` keeps s = 1, the rigid sections of CRBF12 and the CRBF nodes.  The tip is
    ``(a / k) (sin kL, 1 - cos kL, 0)``.
    """
    from scipy.optimize import root
    if section not in ("deforming", "rigid"):
        raise ValueError(f"section must be 'deforming' or 'rigid', got {section!r}")
    if not (h > 0 and f > 0):
        raise ValueError(f"rollup_continuum needs h > 0 and f > 0, got h = {h!r}, f = {f!r}")
    L, EI = ROLLUP["length"], ROLLUP["EI"]
    m = f * 2 * np.pi / L * h / 12  # M / (E h^3) with E = 12 EI / h^4: the gradient in units of E h^2, E h^3

    def gradient(x):  # of W in the unknowns a, K = k h and s, divided by E A, E h^3 and E h^2
        a, K, s_ = x if section == "deforming" else (*x, 1.0)
        B = s_ * K
        W_B = ((6 * a * a - 2) * B / 6 + B**3 / 20) / 8
        g = [(4 * a * (a * a - 1) + a * B * B) / 8, s_ * W_B - m]
        return g + [K * W_B + s_ * (s_ * s_ - 1) / 2] if section == "deforming" else g

    x0 = [1.0, 12 * m, 1.0][:3 if section == "deforming" else 2]
    sol = root(gradient, x0, method="hybr", tol=1e-14)  # (it may report no progress at round-off: test W')
    if not np.abs(gradient(sol.x)).max() <= 1e-9 * m:
        raise RuntimeError(f"rollup_continuum: no stationary state found ({sol.message})")
    a, k = sol.x[0], sol.x[1] / h
    return np.array([a / k * np.sin(k * L), a / k * (1 - np.cos(k * L)), 0.0])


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
