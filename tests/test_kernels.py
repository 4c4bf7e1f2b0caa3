"""Elastic energy, forces and tangent: finite differences and objectivity."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam
from conftest import rigid_motion, random_rotation

CASES = [(el, mod) for el in ("ancf24", "linbeam18") for mod in ("gcm", "ecm")]


def _deformed(model, rng, scale=0.2):
    return model.e0 + scale * rng.standard_normal(model.n_e)


@pytest.mark.parametrize("element,model_name", CASES)
def test_force_is_gradient_of_energy(element, model_name, rng):
    # central differences of U at a random large deformation (20 % gradients)
    model = BeamModel(straight_beam(1.0, 3, 0.1, 0.05), element, Material(2e7, 0.3), model_name)
    e = _deformed(model, rng)
    f = model.internal_force(e, tangent=False)
    h = 1e-6
    fd = np.array([(model.strain_energy(e + h * d) - model.strain_energy(e - h * d)) / (2 * h)
                   for d in np.eye(model.n_e)])
    np.testing.assert_allclose(f, fd, rtol=0, atol=1e-6 * np.abs(f).max())


@pytest.mark.parametrize("element,model_name", CASES)
def test_tangent_is_jacobian_of_force(element, model_name, rng):
    model = BeamModel(arc_beam(1.0, 1.0, 3, 0.1, 0.05), element, Material(2e7, 0.3), model_name)
    e = _deformed(model, rng)
    _, K = model.internal_force(e)
    K = K.toarray()
    h = 1e-6
    fd = np.column_stack([(model.internal_force(e + h * d, tangent=False)
                           - model.internal_force(e - h * d, tangent=False)) / (2 * h)
                          for d in np.eye(model.n_e)])
    np.testing.assert_allclose(K, fd, rtol=0, atol=1e-6 * np.abs(K).max())
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())


@pytest.mark.parametrize("element,model_name", CASES)
@pytest.mark.parametrize("curved", [False, True])
def test_rigid_motion_gives_zero_strain_and_force(element, model_name, curved, rng):
    geom = arc_beam(0.8, 2.0, 4, 0.1, 0.05) if curved else \
        straight_beam(2.0, 4, 0.5, 0.1, direction=(1, -2, 0.5), normal=(0, 0, 1))
    model = BeamModel(geom, element, Material(2.07e11, 0.3), model_name)
    e = rigid_motion(model, random_rotation(rng), rng.standard_normal(3))
    # scale of forces for a 1 % strain, to judge round-off
    fscale = np.abs(model.internal_force(model.e0 + 0.01 * rng.standard_normal(model.n_e),
                                         tangent=False)).max()
    assert np.abs(model.internal_force(e, tangent=False)).max() < 1e-10 * fscale
    assert model.strain_energy(e) < 1e-20 * fscale


@pytest.mark.parametrize("element,model_name", CASES)
def test_compiled_kernels_match_numpy_reference(element, model_name, rng):
    from skfem_crbf.forces.kernels import internal_forces
    model = BeamModel(arc_beam(1.0, 1.0, 4, 0.1, 0.05), element, Material(2e7, 0.3), model_name)
    E = model.element_coordinates(_deformed(model, rng))
    f_nb, K_nb = internal_forces(E, model.rules, backend="numba")
    f_np, K_np = internal_forces(E, model.rules, backend="numpy")
    np.testing.assert_allclose(f_nb, f_np, rtol=0, atol=1e-12 * np.abs(f_np).max())
    np.testing.assert_allclose(K_nb, K_np, rtol=0, atol=1e-12 * np.abs(K_np).max())
    np.testing.assert_allclose(internal_forces(E, model.rules, tangent=False, backend="numba"),
                               f_np, rtol=0, atol=1e-12 * np.abs(f_np).max())
    from skfem_crbf.forces.kernels import strain_energy
    U_np = strain_energy(E, model.rules, backend="numpy")
    np.testing.assert_allclose(strain_energy(E, model.rules), U_np, rtol=1e-12, atol=0)


@pytest.mark.parametrize("element,model_name", CASES)
def test_gram_kernel_matches_point_by_point_integration(element, model_name, rng):
    # the quadratic form in G = E^T E is integrated once; forces and tangent must equal the
    # point-by-point NumPy reference at a large deformation of a curved beam (round-off only)
    from skfem_crbf.forces import gram
    from skfem_crbf.forces.kernels import internal_forces
    model = BeamModel(arc_beam(1.0, 1.0, 4, 0.1, 0.05), element, Material(2e7, 0.3), model_name)
    assert model.kernel == "gram"
    E = model.element_coordinates(_deformed(model, rng))
    f_np, K_np = internal_forces(E, model.rules, backend="numpy")
    f, K = gram.internal_forces(E, model.form)
    np.testing.assert_allclose(f, f_np, rtol=0, atol=1e-12 * np.abs(f_np).max())
    np.testing.assert_allclose(K, K_np, rtol=0, atol=1e-12 * np.abs(K_np).max())
    np.testing.assert_allclose(gram.internal_forces(E, model.form, tangent=False), f,
                               rtol=0, atol=1e-14 * np.abs(f).max())
    from skfem_crbf.forces.kernels import strain_energy
    np.testing.assert_allclose(gram.strain_energy(E, model.form), strain_energy(E, model.rules, backend="numpy"),
                               rtol=1e-12, atol=0)


@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
def test_gram_kernel_keeps_precision_far_from_the_origin(element, rng):
    # G is not translation invariant: without the per-element shift its entries grow like
    # the squared distance to the origin (1e6 here) and the strain loses ~6 digits
    model = BeamModel(straight_beam(1.0, 4, 0.1, 0.05), element, Material(2e7, 0.3), "gcm")
    e = _deformed(model, rng, 0.05)
    shift = np.zeros(model.n_e)
    k = model.n_e // model.beam.nnodes
    for node in range(model.beam.nnodes):
        shift[node * k:node * k + 3] = (1e3, -2e3, 5e2)  # positions only; slopes unchanged
    f = model.internal_force(e, tangent=False)
    f_far = model.internal_force(e + shift, tangent=False)
    np.testing.assert_allclose(f_far, f, rtol=0, atol=1e-10 * np.abs(f).max())


def test_unknown_kernel_is_rejected():
    with pytest.raises(ValueError, match="kernel"):
        BeamModel(straight_beam(1.0, 2, 0.1, 0.05), "ancf24", Material(2e7, 0.3), "gcm", kernel="fast")


def test_gram_form_classes_follow_the_element_geometry(rng):
    # a uniform straight beam has one element class; a graded one as many classes as lengths,
    # and every element's form still reproduces the point-by-point forces
    from skfem_crbf.forces import gram
    from skfem_crbf.forces.kernels import internal_forces
    uniform = BeamModel(straight_beam(1.0, 30, 0.1, 0.05, direction=(1, 2, -1)), "ancf24",
                        Material(2e7, 0.3), "ecm")
    assert uniform.form.H.shape[0] == 1
    nodes = np.array([0.0, 0.1, 0.2, 0.45, 0.7, 0.85, 1.0])  # lengths 0.1, 0.25, 0.15
    graded = BeamModel(straight_beam(1.0, 6, 0.1, 0.05, nodes=nodes), "ancf24", Material(2e7, 0.3), "gcm")
    assert graded.form.H.shape[0] == 3
    assert len(set(graded.form.cls[[0, 1]])) == 1 and len(set(graded.form.cls[[2, 3]])) == 1
    E = graded.element_coordinates(_deformed(graded, rng))
    f_np = internal_forces(E, graded.rules, tangent=False, backend="numpy")
    np.testing.assert_allclose(gram.internal_forces(E, graded.form, tangent=False), f_np,
                               rtol=0, atol=1e-12 * np.abs(f_np).max())
