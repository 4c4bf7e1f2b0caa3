"""Prescribed motion: consistent values, velocities and accelerations; the centrifugal stretch of a spinning beam."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, sensors, simulate, straight_beam
from skfem_crbf.forces.time_functions import PiecewiseLinear, Ramp, SpinUp
from skfem_crbf.model.motion import RigidRotation


@pytest.mark.parametrize("fn", [SpinUp(2.0, 3.0), Ramp(0.0, 1.0, 2.0), PiecewiseLinear([0, 1, 2], [0, 1, 0])])
def test_time_function_derivatives(fn):
    h = 1e-6
    for t in (0.3, 0.7, 1.4, 2.5):
        assert fn.d1(t) == pytest.approx((fn(t + h) - fn(t - h)) / (2 * h), rel=1e-6, abs=1e-9)
    if isinstance(fn, SpinUp):
        for t in (0.3, 1.4, 2.5):
            assert fn.d2(t) == pytest.approx((fn.d1(t + h) - fn.d1(t - h)) / (2 * h), rel=1e-6, abs=1e-9)
        assert fn.d1(2.0) == pytest.approx(3.0) and fn.d2(2.0) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf14", "crbf12"])
def test_rigid_rotation_is_consistent_in_time(element):
    # values, velocities and accelerations of the driven coordinates agree by finite differences
    m = BeamModel(straight_beam(1.0, 2, 0.1, 0.1, direction=(1, 1, 0)), element, Material(1e6, 0.0, 1.0), "ecm")
    motion = RigidRotation(m, [0, 2], (0.3, 0.2, 1.0), SpinUp(1.0, 2.0), center=(0.1, 0.0, 0.0))
    h = 1e-5
    for t in (0.4, 1.3):
        p, v, a = motion.state(t)
        pp, vp, _ = motion.state(t + h)
        pm, vm, _ = motion.state(t - h)
        np.testing.assert_allclose(v, (pp - pm) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-5)
    # and the nodes turn rigidly: the ANCF position of node 2 is on the circle about the axis
    s = BeamSystem(m, motions=[motion])
    e = s.ancf(s.p_ref[s.free], 1.3)
    r = m.node_position(e, 2) - (0.1, 0, 0)
    r0 = m.node_position(m.e0, 2) - (0.1, 0, 0)
    assert np.linalg.norm(r) == pytest.approx(np.linalg.norm(r0), rel=1e-12)


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_spinning_beam_centrifugal_stretch(element):
    # hub at x = 0 spun up smoothly to w and held: E A u' = rho A w^2 (L^2 - x^2) / 2, so the tip's radial
    # displacement is rho w^2 L^3 / (3 E); the face clamp drives r, r_y, r_z and the rotation, not r_x
    E, rho, L, W, w = 1e9, 1000.0, 1.0, 0.1, 10.0
    m = BeamModel(straight_beam(L, 8, W, W), element, Material(E, 0.0, rho), "ecm")
    names = ["r", "r_y", "r_z", "theta"]
    spin = SpinUp(1.0, w)
    hub = RigidRotation(m, 0, (0, 0, 1), spin, names=[n for n in names if n in {x.split("^")[0] for x in m.layout.names(0)}])
    r = simulate(BeamSystem(m, motions=[hub]), 2.0, 0.1, sensors=[sensors.NodePosition(8, "tip")], h=2e-3,
                 rho_inf=0.6)
    late = r.times >= 1.5
    th = np.array([spin(t) for t in r.times[late]])
    radial = r.history["tip_x"][late] * np.cos(th) + r.history["tip_y"][late] * np.sin(th) - L
    assert radial.mean() == pytest.approx(rho * w**2 * L**3 / (3 * E), rel=2e-3)
