"""The 3D solid cross-check: operators, kinematics and coarse-mesh answers.

Independent values: scikit-fem's own vector ``linear_elasticity`` form,
finite differences of the residual and of the potential energy, the 1 N
traction resultant, exact reproduction of a quadratic displacement field,
Eq. 27 (Timoshenko & Goodier) and the paper's Table 4 (ANCF24 ECM, 40
elements).
"""
import numpy as np
import pytest
from skfem import Basis, ElementHex2, ElementVector
from skfem.models.elasticity import lame_parameters, linear_elasticity

from skfem_crbf.paper_data import static_cells
from skfem_crbf.scenes import ANALYTIC_SMALL_TIP, LARGE_LOAD, SMALL_LOAD
from skfem_crbf.solid import (LENGTH, POISSON, YOUNG, _SolidModel, graded_nodes,
                              solid_cantilever)


@pytest.fixture(scope="module")
def tiny():
    """Two graded elements along x: every operator is checked on it."""
    return _SolidModel((2, 1, 1), grading=3.0)


def _random_state(model, rng, size):
    return size * rng.standard_normal(model.nfree)


def test_stiffness_equals_skfem_vector_form(tiny):
    basis = Basis(tiny.mesh, ElementVector(ElementHex2()), intorder=4)
    K = linear_elasticity(*lame_parameters(YOUNG, POISSON)).assemble(basis)
    K = K[tiny.free][:, tiny.free].toarray()
    K0 = tiny.tangent(np.zeros(tiny.nfree)).toarray()
    assert np.abs(K0 - K).max() <= 1e-11 * np.abs(K).max()


def test_traction_resultant_is_one_newton_in_minus_y(tiny):
    # all end-face DOFs are free, so the free part carries the whole resultant
    np.testing.assert_allclose([tiny.fext[k::3].sum() for k in range(3)], [0.0, -1.0, 0.0], atol=1e-14)


def test_tangent_is_derivative_of_internal_force(tiny, rng):
    u = _random_state(tiny, rng, 1e-2)
    d = rng.standard_normal(tiny.nfree)
    h = 1e-6
    fd = (tiny.internal_force(u + h * d) - tiny.internal_force(u - h * d)) / (2 * h)
    Kd = tiny.tangent(u) @ d
    assert np.linalg.norm(fd - Kd) <= 1e-6 * np.linalg.norm(Kd)


def test_residual_is_gradient_of_potential_energy(tiny, rng):
    u = _random_state(tiny, rng, 1e-2)
    d = rng.standard_normal(tiny.nfree)
    load, h = 3.0e7, 1e-6
    fd = (tiny.energy(u + h * d, load) - tiny.energy(u - h * d, load)) / (2 * h)
    exact = tiny.residual(u, load) @ d
    assert abs(fd - exact) <= 1e-6 * abs(exact)


def test_point_value_reproduces_a_quadratic_field(tiny):
    """u = x^2 (1, -2, 0.5) vanishes on the clamp and lies in the triquadratic space."""
    c = np.array([1.0, -2.0, 0.5])
    x = tiny.sbasis.doflocs[0]
    u = (x[:, None] ** 2 * c).ravel()           # interleaved 3 * dof + component
    point = np.array([1.2345, 0.1, -0.02])
    np.testing.assert_allclose(tiny.point_value(u[tiny.free], point), point[0] ** 2 * c, rtol=1e-12)


def test_graded_nodes_nest_and_grow_geometrically():
    g, n = 4.0, 8
    x = graded_nodes(n, LENGTH, g)
    np.testing.assert_allclose(graded_nodes(2 * n, LENGTH, g)[::2], x, rtol=0, atol=1e-15)
    h = np.diff(x)
    np.testing.assert_allclose(h[1:] / h[:-1], g ** (1 / n), rtol=1e-12)
    assert (x[0], x[-1]) == (0.0, LENGTH)


def test_small_load_coarse_mesh_against_eq27():
    """16 x 4 x 2 elements graded 4:1 toward the clamp (4455 DOFs, 0.3 s).

    The study (docs/solid.md) shows the fine-mesh limit 0.25 % below
    Eq. 27 and this mesh another 0.1 % stiffer; tolerance 0.5 %.
    """
    r = solid_cantilever(SMALL_LOAD, (16, 4, 2), grading=4.0)
    assert not r["nonlinear"]
    assert r["relative_residual"] < 1e-10
    assert abs(r["tip_displacement"][1] / ANALYTIC_SMALL_TIP - 1) < 5e-3


def test_large_load_coarse_mesh_against_table4():
    """8 x 2 x 1 elements graded 4:1, Newton with 5 load steps (0.2 s).

    Compared with the paper's ANCF24 ECM 40-element value (Table 4): the
    coarse mesh is 0.6 % stiffer (the fine-mesh limit 0.3 %); tolerance 1.5 %.
    """
    beam = next(c[-1] for c in static_cells("table4") if c[1:4] == ("ancf24", "ecm", 40))
    r = solid_cantilever(LARGE_LOAD, (8, 2, 1), grading=4.0)
    assert r["nonlinear"] and r["load_steps_taken"] == 5 and r["cutbacks"] == 0
    assert r["relative_residual"] <= 1e-9
    assert abs(r["tip_displacement"][1] / beam - 1) < 1.5e-2
    # the end face also moves back (shortening of the chord): u_x < 0
    assert r["tip_displacement"][0] < -0.1


@pytest.mark.parametrize("kwargs", [dict(load=float("nan")), dict(load=1.0, mesh=(0, 1, 1)),
                                    dict(load=1.0, mesh=(2, 1)), dict(load=1.0, grading=-1.0),
                                    dict(load=1.0, load_steps=0)])
def test_bad_input(kwargs):
    with pytest.raises(ValueError):
        solid_cantilever(**kwargs)
