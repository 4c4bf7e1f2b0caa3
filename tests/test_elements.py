"""The parent bases as scikit-fem elements: numbering, shape functions, mass."""
import numpy as np
import pytest
import skfem
from skfem import BilinearForm, CellBasis, ElementVector
from skfem.helpers import dot

from skfem_crbf import ElementLineANCF24, ElementLineLINBEAM18, Material, straight_beam, BeamModel


def test_ancf24_dof_numbering_is_paper_nodal_vector():
    m = skfem.MeshLine1.init_tensor(np.linspace(0, 2, 5))
    b = CellBasis(m, ElementVector(ElementLineANCF24(), 3))
    assert b.N == 12 * 5
    assert b.element_dofs.shape == (24, 4)
    nodal = b.get_dofs(lambda x: np.isclose(x[0], 2.0)).nodal
    # node 4 holds [r, r_x, r_y, r_z] with three components each, in this order
    assert [int(nodal[n][0]) for n in ("r^1", "r_x^1", "r_y^1", "r_z^3")] == [48, 51, 54, 59]


def test_hermite_functions_match_eq5_on_uneven_mesh():
    # exact Eq. 5 values at xi = 0.3 on an element of length 0.7 (second element)
    m = skfem.MeshLine1.init_tensor(np.array([0.0, 0.5, 1.2]))
    X = np.array([[0.3]])
    b = CellBasis(m, ElementLineANCF24(), quadrature=(X, np.ones(1)))
    l, xi = 0.7, 0.3
    expected = [1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3), 1 - xi, 1 - xi,
                3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3), xi, xi]
    got = [np.asarray(b.basis[a][0])[1, 0] for a in range(8)]
    np.testing.assert_allclose(got, expected, rtol=1e-14)
    # d/dx of the slope function at its node equals 1: r_x is the physical slope
    X0 = np.array([[0.0]])
    b0 = CellBasis(m, ElementLineANCF24(), quadrature=(X0, np.ones(1)))
    np.testing.assert_allclose(b0.basis[1][0].grad[0][:, 0], 1.0, rtol=1e-14)


@pytest.mark.parametrize("element,parent_cls", [("ancf24", ElementLineANCF24),
                                                ("linbeam18", ElementLineLINBEAM18)])
def test_mass_matrix_equals_scikit_fem_bilinear_form(element, parent_cls):
    # independent value: scikit-fem's own assembly of the centre-line and
    # section blocks, rho * (A r.s + Iyy r_y.s_y + Izz r_z.s_z) for a centred section
    W, H, rho = 0.3, 0.1, 7800.0
    beam = straight_beam(1.5, 4, W, H)
    model = BeamModel(beam, element, Material(2e11, 0.3, rho))
    M = model.mass_matrix().toarray()
    A, Iy, Iz = W * H, W**3 * H / 12, W * H**3 / 12
    sec = {"1": A, "y": Iy, "z": Iz}
    kinds = [s for _, s in parent_cls().local_functions()]
    basis = CellBasis(beam.mesh, ElementVector(parent_cls(), 3), intorder=6)
    expected = np.zeros_like(M)
    for fa in set(kinds):
        # mass of the DOFs whose section factor is fa (cross terms vanish for a centred section)
        form = BilinearForm(lambda u, v, w: rho * sec[fa] * dot(u, v))
        Mf = form.assemble(basis).toarray()
        local = np.array([k == fa for k in kinds for _ in range(3)])
        mask = np.zeros(basis.N, bool)
        mask[np.unique(basis.element_dofs[local])] = True
        expected[np.ix_(mask, mask)] = Mf[np.ix_(mask, mask)]
    np.testing.assert_allclose(M, expected, rtol=1e-12, atol=1e-12 * np.abs(M).max())


@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
def test_total_mass_and_spd(element):
    W, H, L, rho = 0.2, 0.05, 1.3, 7200.0
    model = BeamModel(straight_beam(L, 5, W, H, direction=(1, 2, 3), normal=(0, 0, 1)),
                      element, Material(2e7, 0.3, rho))
    M = model.mass_matrix().toarray()
    np.testing.assert_allclose(M, M.T, atol=0)
    assert np.linalg.eigvalsh(M).min() > 0
    # a rigid translation along any axis carries the whole mass rho V
    u = np.zeros(model.n_e)
    nk = len(model.elem.dofnames)
    u.reshape(-1, nk, 3)[:, 0, 1] = 1.0
    np.testing.assert_allclose(u @ M @ u, rho * W * H * L, rtol=1e-13)
