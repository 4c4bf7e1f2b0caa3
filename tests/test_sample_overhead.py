"""What a run records at every sample: the compiled and cached paths against straightforward recomputation."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, straight_beam
from skfem_crbf.forces.kernels import deformation_gradient, green_lagrange
from skfem_crbf.forces.loads import gravity
from skfem_crbf.forces.time_functions import SpinUp
from skfem_crbf.model.bodies import sphere_inertia, tip_body
from skfem_crbf.model.motion import RigidRotation
from skfem_crbf.output.sensors import Energy, NodeDisplacement, Strain, StrainProbe
from skfem_crbf.solvers.monitors import ElementRotationMonitor, section_turns

ELEMENTS = ["ancf24", "crbf18", "crbf12"]


def _system(element, n=6, bodies=False, motion=False):
    m = BeamModel(straight_beam(1.0, n, 0.05, 0.04, direction=(1, 0.3, 0)), element, Material(1e6, 0.3, 800.0),
                  "ecm")
    kw = {}
    if bodies:
        kw["bodies"] = [tip_body(m, n, 0.7, sphere_inertia(0.7, 0.05), offset=(0.02, 0.01, -0.03))]
    if motion:
        kw["motions"] = [RigidRotation(m, 0, (0.2, 0.1, 1.0), SpinUp(1.0, 2.0))]
    else:
        kw["fixed"] = m.spherical_joint(0)
    return BeamSystem(m, loads=gravity(m, (0, -9.81, 0)), **kw)


def _deformed(s, seed, scale):
    """A random state far from the reference: sections turned by tens of degrees, random velocities."""
    rng = np.random.default_rng(seed)
    q0 = s.p_ref[s.free]
    return q0 + scale * rng.standard_normal(s.n), rng.standard_normal(s.n)


def _reference_ancf(s, q, v, t):
    """e and e' = B p' through the sparse mesh-level B (not the cached node-level path)."""
    p, pd = s.full(q, v, t)
    e, B = s.layout.evaluate(p)
    return e, B @ pd


@pytest.mark.parametrize("element", ELEMENTS)
def test_section_turn_kernel_equals_numpy_formula(element):
    s = _system(element)
    q, _ = _deformed(s, 1, 0.3)
    ref = s.element_rotation_angles(q, 0.0)
    # the arccos formula loses digits for angles near zero: keep the comparison where it is well conditioned
    assert ref.min() > 5.0
    np.testing.assert_allclose(section_turns(s, s.ancf(q)), ref, rtol=1e-12, atol=0)
    monitor = ElementRotationMonitor(s, warn=False)
    monitor(q, 0.25)
    assert monitor.summary() == {"max_element_rotation_deg": pytest.approx(ref.max(), rel=1e-12, abs=0),
                                 "max_element_rotation_element": int(np.argmax(ref)),
                                 "max_element_rotation_t": 0.25}


@pytest.mark.parametrize("element", ELEMENTS)
def test_cached_coordinates_follow_the_state(element):
    s = _system(element, motion=True)
    q, v = _deformed(s, 2, 0.05)
    for t in (0.3, 0.3, 0.7):  # a repeated state, then a new time (the driven node moves)
        e_ref, ed_ref = _reference_ancf(s, q, v, t)
        np.testing.assert_allclose(s.ancf(q, t), e_ref, rtol=0, atol=1e-12)
        e, ed = s.velocities(q, v, t)
        np.testing.assert_allclose(e, e_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ed, ed_ref, rtol=0, atol=1e-12 * np.abs(ed_ref).max())
    e = s.ancf(q, 0.7)
    e[:] = 0.0  # the caller's copy: the kept coordinates must not change with it
    np.testing.assert_allclose(s.ancf(q, 0.7), e_ref, rtol=0, atol=1e-12)
    q += 0.01  # the integrator updates its state in place: same object, new contents
    np.testing.assert_allclose(s.ancf(q, 0.7), _reference_ancf(s, q, v, 0.7)[0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("element", ELEMENTS)
def test_energies_equal_the_assembled_forms(element):
    s = _system(element, bodies=True)
    q, v = _deformed(s, 3, 0.05)
    e, ed = _reference_ancf(s, q, v, 0.0)
    T = 0.5 * ed @ (s.M @ ed)  # the assembled mass (beam and tip body) against the element sum
    U, V = s.model.strain_energy(e), s.loads.potential(e, 0.0)
    got = Energy().measure(s, q, v, 0.0)
    for key, ref in [("energy_kinetic", T), ("energy_strain", U), ("energy_potential", V),
                     ("energy_total", T + U + V)]:
        assert got[key] == pytest.approx(ref, rel=1e-12, abs=0), key


@pytest.mark.parametrize("element", ELEMENTS)
def test_strain_kernel_equals_numpy_formula(element):
    s = _system(element)
    q, _ = _deformed(s, 4, 0.05)
    e = s.ancf(q)
    for x in (0.45, 1.0 / 3.0):  # inside an element, on a node shared by two (arc length, six elements)
        probe = StrainProbe(s.model, x, y=0.01, z=-0.015)
        n, k = probe._element_dofs.shape
        E = e[probe._element_dofs].reshape(n // 3, 3, k).transpose(2, 1, 0)
        ref = green_lagrange(deformation_gradient(E, probe._g))[:, 0].mean(axis=0)
        assert probe.elements.size == (2 if x == 1.0 / 3.0 else 1)
        np.testing.assert_allclose(probe.strain(e), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_sensors_follow_the_model_they_measure():
    # one sensor on two systems in turn: the node index and probe looked up once are those of each model
    a, b = _system("ancf24", n=4), _system("crbf18", n=6)
    tip, strain = NodeDisplacement(4), Strain(0.6)
    for s in (a, b, a):
        q, _ = _deformed(s, 5, 0.05)
        e = _reference_ancf(s, q, np.zeros(s.n), 0.0)[0]
        k = 4 * s.layout.ne
        u = tip.measure(s, q, None, 0.0)
        np.testing.assert_allclose([u["node_x"], u["node_y"], u["node_z"]], e[k:k + 3] - s.model.e0[k:k + 3],
                                   rtol=0, atol=1e-14)
        eps = StrainProbe(s.model, 0.6).strain(e)
        assert strain.measure(s, q, None, 0.0)["eps_xx"] == pytest.approx(eps[0], rel=1e-12, abs=0)
