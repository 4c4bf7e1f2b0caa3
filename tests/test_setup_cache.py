"""Set-up caches (rules per element class, Gram forms, scatters, numberings, mass factors).

Every cached quantity is compared with the same quantity built element by
element without any cache (the code path of before the caches), bit for
bit: the caches must not change a single number.
"""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam
from skfem_crbf.elements import PARENTS
from skfem_crbf.forces import gram
from skfem_crbf.forces.integration import energy_rules
from skfem_crbf.forces.kernels import body_force, consistent_mass
from skfem_crbf.forces.material import ecm_split
from skfem_crbf.forces.quadrature import (IntegrationRule, build_rule, centerline_rule, clear_caches,
                                          element_classes, section_rule, translation_coefficients)
from skfem_crbf.forces.section import section_mass_scale
from skfem_crbf.model import assembly, linalg
from skfem_crbf.model.assembly import Assembler, assembler
from skfem_crbf.model.system import BeamSystem

STEEL = Material(2.07e11, 0.3, 7800.0)


def _clear():
    clear_caches()
    gram.clear_cache()
    assembly.clear_cache()
    linalg.clear_cache()


def _reference_rules(m):
    """The model's rules built on the whole mesh, element by element, without a cache."""
    beam, q = m.beam, m.quadrature
    parts = [m.material.D()] if m.model == "gcm" else list(ecm_split(m.material, m.k2, m.k3))
    sections = {"volume": section_rule(beam.width, beam.height, *q["section"]),
                "centerline": centerline_rule(beam.width, beam.height)}
    E0 = m.element_coordinates(m.e0)
    return [build_rule(axial.basis(beam.mesh, PARENTS[m.parent]()), E0, *sections[s], D, axes=axial.axes)
            for axial, s, D in energy_rules(m.parent, m.model, parts, m.integration, q["axial"], q["centerline"])]


GEOMETRIES = {
    "uniform": lambda: straight_beam(1.3, 40, 0.02, 0.03),
    "tilted": lambda: straight_beam(2.0, 9, 0.05, 0.02, direction=(1, -2, 0.5), normal=(0, 0, 1)),
    "graded": lambda: straight_beam(1.0, 6, 0.1, 0.05, nodes=[0.0, 0.1, 0.2, 0.45, 0.7, 0.85, 1.0]),
    "arc": lambda: arc_beam(1.0, 1.3, 11, 0.02, 0.03),
}


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("element,model_name,integration",
                         [("ancf24", "ecm", "full"), ("crbf18", "gcm", "selective"), ("linbeam18", "ecm", "full")])
def test_cached_set_up_is_bit_identical_to_an_element_by_element_build(geometry, element, model_name, integration):
    _clear()
    for _ in range(2):  # the first model fills the caches, the second reads them
        m = BeamModel(GEOMETRIES[geometry](), element, STEEL, model_name, integration=integration)
        ref = _reference_rules(m)
        for r0, r1 in zip(ref, m.rules, strict=True):
            for name in "Ngw":
                assert np.array_equal(getattr(r0, name), getattr(r1, name))
        plain = [IntegrationRule(r.N, r.g, r.w, r.D) for r in ref]  # no classes, no key: never cached
        form = gram.gram_form(plain, m.element_coordinates(m.e0), translation_coefficients(m.elem), m.correction)
        for name in ("H", "Hx", "cls", "E0"):
            assert np.array_equal(getattr(form, name), getattr(m.form, name))
        scale = section_mass_scale(m.elem, m.beam.width, m.beam.height, STEEL.rho, m.rotary_inertia)
        assert np.array_equal(m.element_mass(), consistent_mass(ref[0], STEEL.rho, scale))
        g = np.array([0.0, -9.81, 2.0])
        assert np.array_equal(m.gravity_force(g), m._assemble_vector(body_force(ref[0], STEEL.rho * g)))


def test_models_of_different_geometry_or_material_do_not_share_data():
    _clear()
    a = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", STEEL, "ecm")
    wide = BeamModel(straight_beam(1.0, 8, 0.04, 0.03), "ancf24", STEEL, "ecm")
    soft = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", Material(1e9, 0.3, 7800.0), "ecm")
    again = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", STEEL, "ecm")
    # equal geometry shares the class data, other sections do not
    assert again.rules[0].classes().g is a.rules[0].classes().g
    assert wide.rules[0].classes().g is not a.rules[0].classes().g
    # the section area enters the weights (ratio 2) and E the form (ratio 207), as built without caches
    np.testing.assert_allclose(wide.volume_rule.w.sum() / a.volume_rule.w.sum(), 2.0, rtol=1e-14)
    np.testing.assert_allclose(a.form.H, 207.0 * soft.form.H, rtol=1e-12, atol=1e-12 * np.abs(a.form.H).max())
    for m in (a, wide, soft):
        plain = [IntegrationRule(r.N, r.g, r.w, r.D) for r in _reference_rules(m)]
        ref = gram.gram_form(plain, m.element_coordinates(m.e0), translation_coefficients(m.elem))
        assert np.array_equal(ref.H, m.form.H)


def test_element_classes_group_equal_bytes_in_order_of_first_appearance():
    E0 = np.zeros((5, 3, 2))
    E0[:, 0, 1] = [1.0, 2.0, 1.0, 3.0, 2.0]
    cls, reps, key = element_classes(E0, np.array([1.0, 0.0]), np.ones(5))
    assert cls.tolist() == [0, 1, 0, 2, 1] and reps.tolist() == [0, 1, 3]
    assert key.shape == (3, 7)
    E0[2, 0, 1] = np.nextafter(1.0, 2.0)  # one ulp apart: a class of its own
    assert element_classes(E0, np.array([1.0, 0.0]), np.ones(5))[0].tolist() == [0, 1, 2, 3, 1]


def test_uniform_mesh_keeps_one_class_whatever_its_size():
    _clear()
    sizes = {}
    for n in (10, 1000):
        m = BeamModel(straight_beam(float(n), n, 0.02, 0.03), "ancf24", STEEL, "ecm")  # 1 m elements
        sizes[n] = m.rules[0].classes().g.shape[0]
        assert m.form.H.shape[0] == 1
    # 1 m elements from linspace(0, n, n + 1) are exact: one class for any n
    assert sizes == {10: 1, 1000: 1}


def test_assembler_cache_returns_one_object_per_dof_table():
    dofs = np.array([[0, 1, 2, 3], [2, 3, 4, 5]])
    a = assembler(dofs, 6)
    assert assembler(dofs.copy(), 6) is a
    assert assembler(dofs, 7) is not a
    assert assembler(dofs[:, ::-1], 6) is not a
    rng = np.random.default_rng(3)
    Ke = rng.standard_normal((2, 4, 4))
    ref = np.zeros((6, 6))
    for e in range(2):
        ref[np.ix_(dofs[e], dofs[e])] += Ke[e]
    np.testing.assert_array_equal(a.csr(Ke).toarray(), Assembler(dofs, 6).csr(Ke).toarray())
    np.testing.assert_allclose(a.csr(Ke).toarray(), ref, rtol=0, atol=1e-15)


def test_assembler_drops_entries_with_many_dofs_and_an_int32_size():
    # n * n beyond int32 (n > 46341): the spare slot of dropped entries must still be found
    n = np.int32(50_000)
    dofs = np.array([[n - 2, -1], [n - 1, n - 2]])
    a = Assembler(dofs, n)
    fe = np.array([[1.0, 5.0], [2.0, 3.0]])
    v = a.vector(fe)
    assert v.shape == (50_000,) and v[-2] == 4.0 and v[-1] == 2.0 and v.sum() == 6.0
    K = a.csr(np.ones((2, 2, 2)))
    assert K.nnz == 4 and K.sum() == 5.0


def test_system_mass_on_free_coordinates_and_its_cached_factors():
    _clear()
    m = BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", STEEL, "ecm")
    s1 = BeamSystem(m, m.spherical_joint(0))
    x = np.random.default_rng(5).standard_normal(s1.n)
    # the free scatter gives the free block of the full mass, bit for bit (same entries, same order)
    block = s1.M[s1.free][:, s1.free]
    for mine, theirs in zip(s1._M_free._args, (block.indptr, block.indices, block.data), strict=True):
        np.testing.assert_array_equal(mine, theirs)
    np.testing.assert_array_equal(s1.free, np.setdiff1d(np.arange(m.n_p), s1.fixed))
    s2 = BeamSystem(BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", STEEL, "ecm"), m.spherical_joint(0))
    assert s2._mass_lu is s1._mass_lu
    other = BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", Material(2.07e11, 0.3, 1000.0), "ecm")
    s3 = BeamSystem(other, other.spherical_joint(0))
    assert s3._mass_lu is not s1._mass_lu
    # M x = b solved with the factors, against the dense solve
    Mf = s3.M[s3.free][:, s3.free].toarray()
    np.testing.assert_allclose(s3._mass_lu.solve(x), np.linalg.solve(Mf, x), rtol=1e-10)


def test_matrix_pattern_on_a_grid_equals_the_sorted_keys_and_a_dense_sum():
    # random DOF tables with dropped (-1) and repeated entries, narrow and wide bands
    from skfem_crbf.model.assembly import matrix_pattern
    from skfem_crbf.model.linalg import band_to_dense
    rng = np.random.default_rng(11)
    for trial in range(60):
        nel, nd, n = int(rng.integers(1, 15)), int(rng.integers(1, 6)), int(rng.integers(6, 60))
        near = rng.integers(0, n - 5, nel)[:, None] + rng.integers(0, 5, (nel, nd))
        dofs = np.where(rng.random((nel, nd)) < 0.2, -1, near if trial % 2 else rng.integers(0, n, (nel, nd)))
        for x, y in zip(matrix_pattern(dofs, n, by_sort=True), matrix_pattern(dofs, n, by_sort=False), strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        a = Assembler(dofs, n)
        Ke = rng.standard_normal((nel, nd, nd))
        rows, cols = np.broadcast_to(dofs[:, :, None], Ke.shape), np.broadcast_to(dofs[:, None, :], Ke.shape)
        kept = (rows >= 0) & (cols >= 0)
        dense = np.zeros((n, n))
        np.add.at(dense, (rows[kept], cols[kept]), Ke[kept])
        np.testing.assert_allclose(a.csr(Ke).toarray(), dense, rtol=0, atol=1e-13)
        np.testing.assert_allclose(band_to_dense(a.band(Ke), a.kl, a.ku), dense, rtol=0, atol=1e-13)


def test_shared_sparsity_pattern_cannot_be_changed_in_place():
    # models of one topology share the CSR index arrays of their matrices: an in-place pattern change on one
    # model's matrix must raise, not alter every later model's mass matrix
    from skfem_crbf import BeamModel, Material, straight_beam
    a = BeamModel(straight_beam(1.0, 4, 0.1, 0.1), "ancf24", Material(1e6, 0.3, 1000.0))
    M = a.mass_matrix()
    M.data[:5] = 0.0
    with pytest.raises(ValueError):
        M.eliminate_zeros()
    b = BeamModel(straight_beam(2.0, 4, 0.2, 0.1), "ancf24", Material(2e6, 0.3, 500.0))
    Mb = b.mass_matrix().toarray()
    np.testing.assert_allclose(Mb, Mb.T, rtol=0, atol=0)  # the pattern is intact: still symmetric
