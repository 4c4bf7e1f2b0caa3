"""CRBF12 with integration='selective' on a curved reference: the nodal transverse rule on the section axes."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, arc_beam
from skfem_crbf.forces.integration import energy_rules, section_axes
from skfem_crbf.forces.kernels import strain_energy
from skfem_crbf.forces.material import ecm_split
from skfem_crbf.forces.quadrature import IntegrationRule
from skfem_crbf.scenes.locking import bend_45

LINEAR = ("crbf12", "linbeam18")


@pytest.fixture(scope="module")
def bends():
    return {(el, n): bend_45(el, n, integration="selective") for el in LINEAR for n in (16, 64)}


def _nodal_rules(m):
    """The model's rules on the 2-point Lobatto rule (the nodes), from the same split the model uses."""
    q = m.quadrature
    parts = list(ecm_split(m.material, m.k2, m.k3))
    triples = energy_rules(m.parent, m.model, parts, m.integration, q["axial"], q["centerline"])
    return [r for r, (axial, _, _) in zip(m.rules, triples, strict=True) if (axial.kind, axial.points) == ("lobatto", 2)]


def test_crbf12_bend_converges_to_the_linbeam18_limit(bends):
    # issue 12: each element's 16-element tip within 0.1 of its own converged (64-element) value
    for el in LINEAR:
        assert np.linalg.norm(bends[el, 16]["tip"] - bends[el, 64]["tip"]) < 0.1, el
    # rigid (CRBF12) or free (LINBEAM18) sections on the same linear parent: one limit, within 0.01
    assert np.linalg.norm(bends["crbf12", 64]["tip"] - bends["linbeam18", 64]["tip"]) < 0.01


def test_rigid_sections_carry_no_nodal_transverse_energy(bends):
    # CRBF12 nodes have orthonormal r_y, r_z: the section strains vanish there exactly, bent or not;
    # on the tangent-first axes the nodal rule saw the chord's shear instead (2 % of the energy)
    m, e = bends["crbf12", 16]["_model"], bends["crbf12", 16]["_result"].e
    E = m.element_coordinates(e)
    nodal = _nodal_rules(m)
    assert nodal
    total = m.strain_energy(e)
    assert total > 1e3  # the bend is strained: 600 N through a tip travel of about 50
    nodal_energy = sum(strain_energy(E, [IntegrationRule(r.N, r.g, r.w, r.D)]).sum() for r in nodal)
    assert abs(nodal_energy) < 1e-10 * total


def test_section_axes_measure_the_section_only():
    # a skewed section: the tangent is not normal to the section plane
    J0 = np.array([[1.0, 0.0, 0.0], [0.3, 2.0, 0.5], [0.0, 0.0, 1.0]])  # columns dX/dx, dX/dy, dX/dz
    Q = section_axes(J0)
    assert np.allclose(Q, [[1 / np.hypot(1, 0.3), 0, 0], [0.3 / np.hypot(1, 0.3), 1, 0], [0, 0, 1]], atol=1e-15)
    # stretch and shear the centreline, keep the section vectors: zero yy, zz, yz on the section axes
    J = J0.copy()
    J[:, 0] = [1.4, -0.2, 0.7]
    F = J @ np.linalg.inv(J0)
    strain = 0.5 * (F.T @ F - np.eye(3))
    on_axes = Q.T @ strain @ Q
    assert np.allclose([on_axes[1, 1], on_axes[2, 2], on_axes[1, 2]], 0.0, atol=1e-14)
    # xx along the tangent: the centreline's own Green strain
    assert on_axes[0, 0] == pytest.approx(0.5 * (J[:, 0] @ J[:, 0] / (J0[:, 0] @ J0[:, 0]) - 1), rel=1e-13)
    # while the tangent-first orthonormal frame (R0) sees transverse strain there
    R0, Rr = np.linalg.qr(J0)
    R0 = R0 * np.sign(np.diag(Rr))
    assert abs((R0.T @ strain @ R0)[1, 1]) > 1e-2
    # on an orthonormal J0 (a rotated section normal to its tangent) the section axes are J0 itself
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(section_axes(rot), rot, atol=1e-15)


@pytest.mark.parametrize("element", LINEAR)
@pytest.mark.parametrize("model,nu", [("gcm", 0.3), ("ecm", 0.0), ("ecm", 0.3)])
def test_free_arc_has_exactly_the_six_rigid_modes(element, model, nu):
    # the section axes are not orthonormal on a curved linear element: still six zero modes, none negative
    m = BeamModel(arc_beam(1.0, 1.3, 5, 0.1, 0.08), element, Material(1e6, nu), model, integration="selective")
    _, K = m.reduced_residual(m.p0, np.zeros(m.n_e))
    w = np.linalg.eigvalsh(0.5 * (K.toarray() + K.toarray().T))
    tiny = np.abs(w) < 1e-9 * np.abs(w).max()
    assert tiny.sum() == 6
    assert w[~tiny].min() > 0
