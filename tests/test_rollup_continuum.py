"""The roll-up's continuum references (skfem_crbf.scenes.locking.rollup_continuum) and the elements that reach them.

Euler-Bernoulli is the thin limit of the Saint Venant-Kirchhoff beam the elements model; the plane-section
continuum is checked three ways: its thin limit (the distance to Euler-Bernoulli falls as (kappa h)^2), its
stationary point against a direct minimisation of the strain energy integrated over the section by Gauss
quadrature, and the elements converging to it with the mesh (docs/rollup_reference.md).
"""
import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss
from scipy.optimize import minimize

from skfem_crbf.scenes.locking import ROLLUP, rollup, rollup_continuum, rollup_exact

L = ROLLUP["length"]


@pytest.mark.parametrize("section", ["deforming", "rigid"])
def test_the_continuum_tends_to_euler_bernoulli_as_kappa_h_squared(section):
    d = [np.linalg.norm(rollup_continuum(h, 0.25, section) - rollup_exact(0.25)) / L for h in (0.04, 0.02, 0.01)]
    assert d[2] < 1e-6
    assert d[0] / d[1] == pytest.approx(4.0, rel=0.02) and d[1] / d[2] == pytest.approx(4.0, rel=0.02)


@pytest.mark.parametrize("h, f", [(1.0, 0.25), (0.1, 1.0)])
def test_stationary_point_minimises_the_section_integrated_energy(h, f):
    # W per unit length from the Green-Lagrange strains at 12 Gauss points over the height (exact for the
    # degree-8 integrand), minimised directly over (a, k, s); the tip formula is that of the uniform arc
    E, EI = 12 * ROLLUP["EI"] / h**4, ROLLUP["EI"]
    M = f * 2 * np.pi * EI / L
    y, w = leggauss(12)
    y, w = y * h / 2, w * h / 2 * h

    def energy(x):
        a, k, s = x[0], x[1] / h, x[2]
        Exx = ((a - s * k * y) ** 2 - 1) / 2
        return (np.sum(w * E / 2 * Exx**2) + h * h * E / 2 * ((s * s - 1) / 2) ** 2 - M * k) / (E * h**3)

    x = minimize(energy, [1.0, M / EI * h, 1.0], method="BFGS", options={"gtol": 1e-14}).x
    a, k = x[0], x[1] / h
    tip = np.array([a / k * np.sin(k * L), a / k * (1 - np.cos(k * L)), 0.0])
    assert np.linalg.norm(tip - rollup_continuum(h, f, "deforming")) / L < 1e-6
    assert abs(x[2] - 1.0) > 1e-4  # the section did stretch: the two references differ
    assert np.linalg.norm(rollup_continuum(h, f, "rigid") - tip) / L > 5e-4


@pytest.mark.parametrize("element, own, other", [("ancf24", "deforming", "rigid"), ("linbeam18", "deforming", "rigid"),
                                                 ("crbf14", "rigid", "deforming"), ("crbf12", "rigid", "deforming")])
def test_each_element_converges_to_the_continuum_of_its_section(element, own, other):
    # h = 0.1, f = 1 (a full circle): Euler-Bernoulli is 1.2-1.8e-3 L away from both continua, more than the
    # issue's 1e-3; at 64 elements each element is within 1e-5 L of the reference with its section kinematics
    # (measured 3.6e-6, 2.6e-6, 3.5e-6, 7.2e-7)
    tip = rollup(element, 64, 0.1, 1.0, model="ecm", integration="selective")["tip"]
    assert np.linalg.norm(tip - rollup_continuum(0.1, 1.0, own)) / L < 1e-5
    assert np.linalg.norm(tip - rollup_continuum(0.1, 1.0, other)) / L > 5e-4
    assert np.linalg.norm(tip - rollup_exact(1.0)) / L > 1e-3


def test_bad_arguments():
    with pytest.raises(ValueError, match="section must be"):
        rollup_continuum(0.1, 0.25, "solid")
    with pytest.raises(ValueError, match="h > 0 and f > 0"):
        rollup_continuum(0.0, 0.25)


def test_a_rigid_section_shortens_its_centreline_as_it_bends():
    # Saint Venant-Kirchhoff with rigid plane sections and no axial force: the first-Piola force
    # int lambda S dA = 0 with lambda = a - y k gives (a^2 - 1) / 2 = -(k h)^2 / 8 (square h x h; k the
    # section's turn per reference length, a / R on the circle of radius R); Reissner's linear law keeps
    # the length (benchmarks/spaghetti_gap.py, docs/multibody_exudyn.md)
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.spaghetti_gap import _circle
    h, f, n = 1.0, 0.25, 32
    r = rollup("crbf18", n, h, f, integration="selective")
    m, e = r["_model"], r["_result"].e
    P = np.array([m.node_position(e, k)[:2] for k in range(n + 1)])
    R, arc = _circle(P)
    a = arc / ROLLUP["length"]
    assert 0.5 * (a * a - 1) == pytest.approx(-(a / R * h) ** 2 / 8, rel=0.01)
