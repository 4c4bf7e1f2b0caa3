"""Nodal moments act on the cross-section: virtual work, exact tangents, the thick roll-up."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skfem_crbf import BeamModel, Material, nodal_moment, solve_static, straight_beam
from skfem_crbf.elements.registry import ELEMENTS

from conftest import load_tangent_check


def _model(element, n=2, rotation=None):
    kw = {"rotation": rotation} if rotation else {}
    return BeamModel(straight_beam(1.0, n, 0.1, 0.05), element, Material(1e6, 0.3), "ecm", **kw)


@pytest.mark.parametrize("follower", [False, True])
def test_virtual_work_of_a_rigid_section_rotation_is_m_dot_dtheta(follower, rng):
    # on a rigidly rotated section (orthonormal a2, a3) the generalized forces do the work M . dtheta
    # for da_i = dtheta x a_i (for the follower moment M is the turned moment R M0)
    m = _model("ancf24")
    R = Rotation.from_rotvec(rng.standard_normal(3)).as_matrix()
    e = m.e0.copy()
    k = 2 * m.layout.ne
    e[k + 6:k + 9], e[k + 9:k + 12] = R[:, 1], R[:, 2]
    M0 = np.array([1.0, -2.0, 3.0])
    load = nodal_moment(m, 2, M0, follower=follower)
    Q = load.force(e)
    M = R @ M0 if follower else M0
    for dtheta in np.eye(3):
        de = np.zeros(m.n_e)
        de[k + 6:k + 9], de[k + 9:k + 12] = np.cross(dtheta, R[:, 1]), np.cross(dtheta, R[:, 2])
        assert Q @ de == pytest.approx(M @ dtheta, abs=1e-13)
    assert not np.any(Q[k + 3:k + 6])  # nothing on r_x: the centreline tangent is not the section normal


@pytest.mark.parametrize("follower", [False, True])
def test_moment_torque_is_exact_on_a_deformed_section(follower, rng):
    # stretched and sheared section vectors: the generalized forces still exert the torque M (for the
    # follower moment M = l1 a2 x a3 + l2 a2 + l3 a3), so a free body gains exactly the moment's angular impulse
    m = _model("ancf24")
    e = m.e0 + 0.2 * rng.standard_normal(m.n_e)
    load = nodal_moment(m, 2, (1.0, -2.0, 3.0), follower=follower)
    Q = load.force(e).reshape(3, 4, 3)[2]
    E = e.reshape(3, 4, 3)[2]
    l1, l2, l3 = load.local
    M = l1 * np.cross(E[2], E[3]) + l2 * E[2] + l3 * E[3] if follower else np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(np.cross(E[2], Q[2]) + np.cross(E[3], Q[3]), M, rtol=0, atol=1e-13)
    assert not np.any(Q[:2])  # nothing on r and r_x


@pytest.mark.parametrize("element", list(ELEMENTS))
@pytest.mark.parametrize("follower", [False, True])
def test_mapped_moment_tangent_matches_finite_differences(element, follower, rng):
    m = _model(element, rotation="rotation_vector" if ELEMENTS[element].has_rotation else None)
    load = nodal_moment(m, 2, (2e3, -1e3, 5e3), follower=follower)
    load_tangent_check(m, load, m.p0 + 0.05 * rng.standard_normal(m.n_p))


def _rollup(element, n, h, f, follower=False, **kw):
    """Clamped straight beam L = 10, h x h, EI = 100, nu = 0, end moment f 2 pi EI / L about z."""
    L, EI = 10.0, 100.0
    m = BeamModel(straight_beam(L, n, h, h), element, Material(1200.0 / h**4, 0.0), "ecm", **kw)
    M = f * 2 * np.pi * EI / L
    res = solve_static(m, nodal_moment(m, n, (0.0, 0.0, M), follower=follower), m.clamp(0))
    rho = EI / M
    exact = np.array([rho * np.sin(L / rho), rho * (1 - np.cos(L / rho)), 0.0])
    return m.node_position(res.e, n), exact


@pytest.mark.parametrize("n", [8, 32, 128])
def test_thick_rollup_does_not_degrade_with_the_mesh(n):
    # with the moment on r_x the tip y fell to 0.64 of exact at 128 elements (the shear angle
    # grows as the mesh resolves it); through the section vectors it stays at the thin-beam value.
    # Measured 1.0005, 1.0032, 1.0034: Euler-Bernoulli is itself off by O((kappa h)^2) = O(2.5e-2) for this
    # thick section (the section shrinks by 0.4 % in y under the SVK bending), and the moment's torque is
    # exactly M (an earlier formula applied M |a2|^2, 0.4 % less, and landed within 2e-3)
    tip, exact = _rollup("ancf24", n, 1.0, 0.25)
    assert tip[1] / exact[1] == pytest.approx(1.0, abs=4e-3)


def test_follower_equals_dead_for_a_moment_about_the_bending_axis():
    # in-plane bending about z: the section turns about z, a follower moment keeps pointing along z
    dead, _ = _rollup("crbf18", 8, 1.0, 0.25)
    follower, _ = _rollup("crbf18", 8, 1.0, 0.25, follower=True)
    np.testing.assert_allclose(follower, dead, rtol=0, atol=1e-9)


def test_follower_twist_moment_turns_with_the_section():
    # a torque about the beam axis plus bending: for the follower moment the torque keeps acting about
    # the (rotated) section normal, for the dead one about global x: the two end states differ
    m = _model("ancf24", n=8)
    out = []
    for follower in (False, True):
        load = nodal_moment(m, 8, (0.5, 0.0, 20.0), follower=follower)
        res = solve_static(m, load, m.clamp(0))
        k = 8 * m.layout.ne
        a2, a3 = res.e[k + 6:k + 9], res.e[k + 9:k + 12]
        out.append(np.cross(a2, a3))
    assert np.linalg.norm(out[0] - out[1]) > 1e-3
