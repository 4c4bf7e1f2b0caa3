"""integration='selective' converges like L_e^4 on the roll-up: the rotation-chord correction (forces/chord.py)."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, arc_beam, straight_beam
from skfem_crbf.forces.chord import BETA
from skfem_crbf.scenes.locking import rollup
from conftest import rollup_lowest_eigenvalue, random_rotation, rigid_motion

CUBIC, LINEAR = ("ancf24", "crbf18", "crbf14"), ("linbeam18", "crbf12")


def _rotation(axis, phi):
    n = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return np.eye(3) + np.sin(phi) * K + (1 - np.cos(phi)) * K @ K


@pytest.mark.parametrize("parent", ["ancf24", "linbeam18"])
def test_chords_measure_the_rotation_of_each_bending_plane(parent, rng):
    # one straight element, W != H; node 1's section turned rigidly by phi about n (node 0 at rest):
    # chi_z = (1 - cos phi) n_z^2, chi_y = (1 - cos phi) n_y^2 on the cubic parent (a twist is not
    # bending), chi_z = s_y = (1 - cos phi)(1 - n_y^2) on the linear ones (module doc of forces/chord.py)
    W, H, l, E = 0.1, 0.06, 0.7, 3e6
    m = BeamModel(straight_beam(l, 1, W, H), parent, Material(E, 0.0), "ecm", integration="selective")
    c = m.correction
    Iz, Iy = H * W**3 / 12, W * H**3 / 12  # int y^2 dA, int z^2 dA
    np.testing.assert_allclose(c.k[0], 2 * BETA[parent] * E * np.array([Iz, Iy]) / l, rtol=1e-13)
    E0 = m.element_coordinates(m.e0)
    names = m.elem.dofnames
    for axis in ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], rng.standard_normal(3)):
        n = np.asarray(axis) / np.linalg.norm(axis)
        phi = 0.4
        R = _rotation(n, phi)
        Ed = E0.copy()
        for name in names[1:]:  # the gradient vectors of node 1 (positions do not enter chi)
            j = len(names) + names.index(name)
            Ed[0, :, j] = R @ E0[0, :, j]
        if parent == "ancf24":
            chi = (1 - np.cos(phi)) * np.array([n[2] ** 2, n[1] ** 2])
        else:
            chi = (1 - np.cos(phi)) * np.array([1 - n[1] ** 2, 1 - n[2] ** 2])
        assert c.energy(Ed)[0] == pytest.approx(0.5 * np.sum(c.k[0] * chi**2), rel=1e-12, abs=1e-30)


@pytest.mark.parametrize("parent", ["ancf24", "linbeam18"])
@pytest.mark.parametrize("model,nu", [("gcm", 0.3), ("ecm", 0.3)])
def test_selective_gram_form_matches_points_and_finite_differences(parent, model, nu, rng):
    # curved reference (chi_0 != 0), large random deformation: the Gram form (H with the correction)
    # and the point-by-point kernels (correction evaluated directly) agree to round-off; the tangent
    # is the derivative of the force
    beam = arc_beam(1.0, 1.0, 3, 0.1, 0.05)
    gram = BeamModel(beam, parent, Material(2e7, nu), model, integration="selective")
    points = BeamModel(beam, parent, Material(2e7, nu), model, integration="selective", kernel="points")
    e = gram.e0 + 0.2 * rng.standard_normal(gram.n_e)
    f, K = gram.internal_force(e)
    fp, Kp = points.internal_force(e)
    np.testing.assert_allclose(f, fp, rtol=0, atol=1e-11 * np.abs(f).max())
    np.testing.assert_allclose(K.toarray(), Kp.toarray(), rtol=0, atol=1e-11 * np.abs(K).max())
    assert gram.strain_energy(e) == pytest.approx(points.strain_energy(e), rel=1e-11)
    h = 1e-6
    fd = np.column_stack([(gram.internal_force(e + h * d, tangent=False)
                           - gram.internal_force(e - h * d, tangent=False)) / (2 * h) for d in np.eye(gram.n_e)])
    np.testing.assert_allclose(K.toarray(), fd, rtol=0, atol=1e-6 * np.abs(K).max())
    fe = np.array([(gram.strain_energy(e + h * d) - gram.strain_energy(e - h * d)) / (2 * h) for d in np.eye(gram.n_e)])
    np.testing.assert_allclose(f, fe, rtol=0, atol=1e-6 * np.abs(f).max())


@pytest.mark.parametrize("parent", ["ancf24", "linbeam18"])
def test_selective_rigid_motion_of_a_curved_beam_is_free(parent, rng):
    m = BeamModel(arc_beam(0.8, 2.0, 4, 0.1, 0.05), parent, Material(2.07e11, 0.3), "ecm", integration="selective")
    e = rigid_motion(m, random_rotation(rng), rng.standard_normal(3))
    fscale = np.abs(m.internal_force(m.e0 + 0.01 * rng.standard_normal(m.n_e), tangent=False)).max()
    assert np.abs(m.internal_force(e, tangent=False)).max() < 1e-10 * fscale
    assert np.abs(m.correction.energy(m.element_coordinates(e))).max() < 1e-20 * fscale


@pytest.fixture(scope="module")
def thin_rollups():
    # h = 0.01 (L/h = 1000): Euler-Bernoulli is the continuum's answer to (kappa h)^2 < 4e-5
    runs = {}
    for el in CUBIC + LINEAR:
        for n in ((8, 16) if el in CUBIC else (16, 32)):
            for f in (0.25, 1.0):
                runs[el, n, f] = rollup(el, n, 0.01, f, integration="selective")["error"]
    return runs


@pytest.mark.parametrize("element", CUBIC + LINEAR)
def test_rollup_meets_the_issue_12_acceptance_at_h_001(thin_rollups, element):
    # issue 12: tip error <= 1e-3 L with 16 elements (cubic parent) or 32 (linear), also at f = 1
    # (a full circle); before the correction the errors were 4.3e-2 (16 ANCF24) and 6.5e-3 (32 LINBEAM18)
    n = 16 if element in CUBIC else 32
    for f in (0.25, 1.0):
        assert thin_rollups[element, n, f] <= 1e-3, (element, f)


@pytest.mark.parametrize("element", CUBIC + LINEAR)
def test_rollup_converges_faster_than_l_squared(thin_rollups, element):
    # the chord error of the section rotation (order dtheta^2) is gone: halving the elements cuts the
    # error by more than the 4 of an O(L_e^2) method (measured 7.4 for ANCF24 at f = 0.25, 16 for
    # LINBEAM18 at f = 1; LINBEAM18 at f = 0.25 keeps the O(L_e^2) chord of its straight centreline)
    coarse, fine = (8, 16) if element in CUBIC else (16, 32)
    f = 0.25 if element in CUBIC else 1.0
    assert thin_rollups[element, coarse, f] > 6 * thin_rollups[element, fine, f]


def test_rolled_up_linear_element_has_no_soft_spurious_mode():
    # LINBEAM18 at f = 0.25: the tangent of the equilibrium stays as stiff as at the start
    r = rollup("linbeam18", 32, 0.01, 0.25, integration="selective")
    assert rollup_lowest_eigenvalue(r, 0.25) > 0.5 * rollup_lowest_eigenvalue(r, 0.25, r["_model"].p0)