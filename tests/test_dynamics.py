"""Equations of motion: residual, iteration matrix and mass against finite differences and invariants."""
import numpy as np
import pytest

from skfem_crbf.elements.registry import ELEMENTS as REGISTRY

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam, gravity
from skfem_crbf.model.linalg import band_to_dense
from skfem_crbf.model.system import BeamSystem

ELEMENTS = list(REGISTRY)  # every registered element


def _system(element, curved=False, **kw):
    beam = arc_beam(1.0, 0.8, 3, 0.05, 0.04) if curved else straight_beam(1.0, 3, 0.05, 0.04)
    m = BeamModel(beam, element, Material(2e6, 0.3, 1000.0), "gcm")
    return BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0.0, -9.81, 0.0)), **kw)


def _state(s, rng, scale=0.05):
    q = s.p_ref[s.free] + scale * rng.standard_normal(s.n)
    return q, rng.standard_normal(s.n), rng.standard_normal(s.n)


@pytest.mark.parametrize("element", ELEMENTS)
def test_acceleration_solves_the_residual(element, rng):
    s = _system(element, curved=True)
    q, v, _ = _state(s, rng)
    a = s.acceleration(q, v)
    scale = np.abs(s.residual(q, v, np.zeros(s.n))).max()
    assert np.abs(s.residual(q, v, a)).max() <= 1e-9 * scale


@pytest.mark.parametrize("element", ELEMENTS)
def test_iteration_matrix_is_the_derivative_of_the_residual(element, rng):
    # S = dr/dq'' + beta' dr/dq + gamma' dr/dq'; exact at q' = 0 (the map's
    # third derivatives only enter through gamma), and the q' part separately.
    s = _system(element, curved=True)
    q, v, qdd = _state(s, rng)
    bp, gp = 0.3, 0.7
    d = rng.standard_normal(s.n)
    h = 1e-6

    def r(x, vel):
        return s.residual(q + bp * x * d, vel + gp * x * d, qdd + x * d)

    zero = np.zeros(s.n)
    _, ab = s.residual(q, zero, qdd, tangent=True, beta_p=bp, gamma_p=gp)
    S = band_to_dense(ab, s.assembler.kl, s.assembler.ku)
    fd = (r(h, zero) - r(-h, zero)) / (2 * h)
    np.testing.assert_allclose(S @ d, fd, rtol=0, atol=1e-6 * np.abs(fd).max())
    # velocity part: d r / d q' = 2 B^T M H[q'] exactly (gamma is quadratic in q')
    _, ab = s.residual(q, v, qdd, tangent=True, beta_p=0.0, gamma_p=1.0)
    _, ab0 = s.residual(q, v, qdd, tangent=True, beta_p=0.0, gamma_p=0.0)
    C = band_to_dense(ab - ab0, s.assembler.kl, s.assembler.ku)
    hv = 1e-2  # r is quadratic in q': central differences are exact up to round-off
    fd = (s.residual(q, v + hv * d, qdd) - s.residual(q, v - hv * d, qdd)) / (2 * hv)
    np.testing.assert_allclose(C @ d, fd, rtol=0, atol=1e-5 * np.abs(fd).max())


@pytest.mark.parametrize("element", ELEMENTS)
def test_nonlinear_mass_is_symmetric_positive_definite(element, rng):
    s = _system(element)
    q, v, _ = _state(s, rng, scale=0.5)
    _, ab = s.residual(q, v, np.zeros(s.n), tangent=True, beta_p=0.0, gamma_p=0.0)
    Mp = band_to_dense(ab, s.assembler.kl, s.assembler.ku)
    np.testing.assert_allclose(Mp, Mp.T, rtol=0, atol=1e-13 * np.abs(Mp).max())
    assert np.linalg.eigvalsh(Mp).min() > 0


@pytest.mark.parametrize("element", ["crbf18", "crbf14", "crbf12"])
def test_mesh_gamma_is_the_time_derivative_of_B(element, rng):
    # along p(t) = p + t v + t^2/2 w: d2e/dt2 = B w + gamma (Eq. 14-15)
    s = _system(element, curved=True)
    q, v, w = _state(s, rng)
    h = 1e-4

    def e(t):
        return s.ancf(q + t * v + 0.5 * t * t * w)

    edd_fd = (e(h) - 2 * e(0.0) + e(-h)) / h**2
    # residual with M -> identity is awkward; compare through r = B^T (M e'' + f - F)
    r = s.residual(q, v, w)
    r_static = s.residual(q, np.zeros(s.n), np.zeros(s.n))
    p = s.full(q)
    _, Bn, _ = s.layout.evaluate_nodes(p, second=False)
    Mr = s.reduced.reduce(Bn, s.M @ edd_fd)
    np.testing.assert_allclose(r - r_static, Mr, rtol=0, atol=1e-5 * np.abs(Mr).max())
