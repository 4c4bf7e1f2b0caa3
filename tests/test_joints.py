"""Joints by elimination: numbering, exactness against one continuous beam, a double pendulum's energy."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, point_load, sensors, simulate, solve_static
from skfem_crbf.kinematics.geometry import join_beams, straight_beam
from skfem_crbf.kinematics.joints import Joint

from conftest import iteration_matrix_check

MAT = Material(2e6, 0.0, 5400.0)


def _two(n1=3, n2=2, L1=2.0, L2=1.0, h=0.1):
    return join_beams(straight_beam(L1, n1, h, h), straight_beam(L2, n2, h, h, origin=(L1, 0, 0)))


def _one(h=0.1):
    """One beam through the nodes of :func:`_two`."""
    return straight_beam(3.0, 5, h, h, nodes=[0.0, 2 / 3, 4 / 3, 2.0, 2.5, 3.0])


def _rot(element):
    return {"rotation": "euler_xyz"} if element.startswith("crbf") else {}


def test_join_numbers_members_and_ties():
    beam = _two()
    assert beam.members == ((0, 3), (4, 6)) and beam.nnodes == 7
    m = BeamModel(beam, "ancf24", MAT, "ecm", joints=[Joint("spherical", 3, 4)])
    assert m.n_p == m.n_e - 3  # one shared position
    np.testing.assert_array_equal(m.layout.node_dofs(4)[:3], m.layout.node_dofs(3)[:3])


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
def test_rigid_joint_is_one_continuous_beam(element):
    # two members welded at a node are the same discretisation as one beam through that node
    P = (0.0, -5.0, 3.0)
    one = BeamModel(_one(), element, MAT, "ecm", **_rot(element))
    two = BeamModel(_two(), element, MAT, "ecm", joints=[Joint("rigid", 3, 4)], **_rot(element))
    r1 = solve_static(one, point_load(one, 5, P), one.clamp(0))
    r2 = solve_static(two, point_load(two, 6, P), two.clamp(0))
    np.testing.assert_allclose(two.node_position(r2.e, 6), one.node_position(r1.e, 5), rtol=0, atol=1e-12)


def test_revolute_joint_carries_bending_about_the_other_axes():
    # a hinge about z between two CRBF12 members: an out-of-plane load bends through it as through one beam
    P = (0.0, 0.0, -2.0)
    one = BeamModel(_one(), "crbf12", MAT, "ecm", integration="selective",
                    rotation="euler_xyz")
    two = BeamModel(_two(), "crbf12", MAT, "ecm", integration="selective", rotation="euler_xyz",
                    joints=[Joint("revolute", 3, 4)])
    r1 = solve_static(one, point_load(one, 5, P), one.clamp(0))
    r2 = solve_static(two, point_load(two, 6, P), two.clamp(0))
    np.testing.assert_allclose(two.node_position(r2.e, 6), one.node_position(r1.e, 5), rtol=0, atol=1e-12)
    assert one.node_position(r1.e, 5)[2] < -1e-3  # it did bend


@pytest.mark.parametrize("element, kind", [("ancf24", "spherical"), ("crbf18", "revolute")])
def test_iteration_matrix_with_a_joint(element, kind, rng):
    m = BeamModel(_two(2, 2), element, MAT, "ecm", joints=[Joint(kind, 2, 3)], **_rot(element))
    s = BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0, -9.81, 0)))
    q = s.p_ref[s.free] + 0.02 * rng.standard_normal(s.n)
    iteration_matrix_check(s, q, np.zeros(s.n), 0.1 * rng.standard_normal(s.n), rng.standard_normal(s.n))


@pytest.mark.parametrize("element, kind", [("ancf24", "spherical"), ("crbf12", "revolute")])
def test_double_pendulum_holds_its_joint_and_energy(element, kind):
    # two thick-pendulum members (L = 1 each here), pinned at 0 and hinged to each other, swing under gravity
    beam = join_beams(straight_beam(1.0, 3, 0.1, 0.1), straight_beam(1.0, 3, 0.1, 0.1, origin=(1.0, 0, 0)))
    extra = {"integration": "selective"} if element == "crbf12" else {}
    m = BeamModel(beam, element, Material(2e7, 0.0, 5400.0), "ecm", joints=[Joint(kind, 3, 4)],
                  **_rot(element), **extra)
    s = BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0, -9.81, 0)))
    r = simulate(s, 1.0, 0.02, sensors=[sensors.NodePosition(3, "a"), sensors.NodePosition(4, "b"),
                                        sensors.Energy()], h=2e-3, rho_inf=1.0, rotation_warning=False)
    gap = np.hypot(r.history["a_x"] - r.history["b_x"], r.history["a_y"] - r.history["b_y"])
    assert gap.max() == 0.0  # the members share the joint's coordinates
    assert r.history["b_y"].min() < -0.5  # it swung
    E = r.history["energy_total"]
    assert np.ptp(E) < 5e-3 * np.abs(r.history["energy_potential"]).max()


def test_joint_errors():
    beam = _two()
    with pytest.raises(ValueError, match="not at the same point"):
        BeamModel(beam, "ancf24", MAT, "ecm", joints=[Joint("spherical", 2, 4)])
    with pytest.raises(ValueError, match="revolute joint by elimination needs CRBF nodes with euler_xyz"):
        BeamModel(beam, "ancf24", MAT, "ecm", joints=[Joint("revolute", 3, 4)])
    with pytest.raises(ValueError, match="unknown joint kind"):
        Joint("prismatic", 3, 4)
    with pytest.raises(ValueError, match="two different nodes"):
        Joint("rigid", 3, 3)
    with pytest.raises(ValueError, match="same cross-section"):
        join_beams(straight_beam(1.0, 2, 0.1, 0.1), straight_beam(1.0, 2, 0.2, 0.1))


def test_support_reaction_of_a_hanging_beam_is_its_weight():
    # at the static equilibrium of a clamped hanging beam with a tip mass the support carries the total weight
    from skfem_crbf.model.bodies import tip_body
    m = BeamModel(straight_beam(1.0, 4, 0.02, 0.02, direction=(0, -1, 0), normal=(1, 0, 0)), "crbf18", Material(2e9, 0.3, 7200.0),
                  "ecm", rotation="rotation_vector")
    body = tip_body(m, 4, 3.0)
    g = (0.0, -9.81, 0.0)
    loads = [gravity(m, g), body.gravity(m.n_e, g)]
    st = solve_static(m, loads, m.clamp(0))
    s = BeamSystem(m, m.clamp(0), loads=loads, bodies=[body])
    q = st.p[s.free]
    F = sensors.JointReaction(0).measure(s, q, np.zeros(s.n), 0.0)
    weight = (7200.0 * 0.02 * 0.02 * 1.0 + 3.0) * 9.81
    np.testing.assert_allclose([F["reaction_x"], F["reaction_y"], F["reaction_z"]], [0.0, weight, 0.0],
                               rtol=0, atol=1e-8 * weight)


def test_joint_reaction_balances_the_second_members_momentum():
    # Newton for member b as a whole: d/dt (its momentum) = joint force on it + its weight
    beam = join_beams(straight_beam(1.0, 3, 0.1, 0.1), straight_beam(1.0, 3, 0.1, 0.1, origin=(1.0, 0, 0)))
    m = BeamModel(beam, "ancf24", Material(2e7, 0.0, 5400.0), "ecm", joints=[Joint("spherical", 3, 4)])
    s = BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0, -9.81, 0)))
    out = {}

    def grab(t, row, q, v):
        e, ed = s.velocities(q, v, t)
        momentum = (s.M @ ed).reshape(m.layout.nnodes, -1, 3)[4:, 0].sum(axis=0)  # position rows of member b
        out[round(t, 6)] = (momentum, s.ancf_residual(q, v, t)[4 * m.layout.ne:4 * m.layout.ne + 3])
    simulate(s, 0.4, 0.01, sensors=[sensors.Energy()], h=5e-4, rho_inf=1.0, callback=grab, rotation_warning=False)
    weight = np.array([0.0, -9.81 * 5400.0 * 0.01 * 1.0, 0.0])
    for t in (0.1, 0.2, 0.3):
        dp = (out[round(t + 0.01, 6)][0] - out[round(t - 0.01, 6)][0]) / 0.02
        F = out[round(t, 6)][1]
        np.testing.assert_allclose(dp, F + weight, rtol=0, atol=2e-2 * np.abs(weight).max())
