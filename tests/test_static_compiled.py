"""The compiled static Newton iterations give the NumPy reference's iterates, counts and stability."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, nodal_moment, point_load, solve_static, straight_beam
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.forces.follower import follower_force
from skfem_crbf.scenes.paper import LARGE_LOAD, SMALL_LOAD, cantilever_model


def _both(model, loads, fixed, **kw):
    a = solve_static(model, loads, fixed, compiled=False, **kw)
    b = solve_static(model, loads, fixed, compiled=True, **kw)
    return a, b


def _same(a, b, atol=1e-12, slack=0):
    # round-off apart (Cholesky against LU, another summation order): the same Newton sequence; where the
    # last iterations stagnate at round-off, that noise may decide the convergence test one iteration apart
    assert abs(b.newton_iterations - a.newton_iterations) <= slack
    assert b.load_steps == a.load_steps and b.cutbacks == a.cutbacks
    assert b.negative_eigenvalues == a.negative_eigenvalues
    np.testing.assert_allclose(b.p, a.p, rtol=0, atol=atol)


@pytest.mark.parametrize("element", list(ELEMENTS))
@pytest.mark.parametrize("load", [SMALL_LOAD, LARGE_LOAD])
def test_paper_cantilever_equals_numpy_path(element, load):
    # Tables 2-5's cantilever: stable under the small load, an unstable equilibrium (one negative
    # eigenvalue, the LU path) under the large one for the cubic elements
    m = cantilever_model(element, 6, "ecm", (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    fixed = m.clamp(lambda x: np.isclose(x[0], 0.0))
    a, b = _both(m, point_load(m, m.beam.nnodes - 1, (0.0, -load, 0.0)), fixed)
    _same(a, b)


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
@pytest.mark.parametrize("follower", [False, True])
def test_moments_and_follower_forces_equal_numpy_path(element, follower):
    # node-local loads: unsymmetric tangents (LU), rotation vectors through large rotations, load stepping
    kw = {"rotation": "rotation_vector"} if ELEMENTS[element].has_rotation else {}
    m = BeamModel(straight_beam(1.0, 6, 0.05, 0.05), element, Material(2e8, 0.3), "ecm", **kw)
    EI = m.material.E * 0.05 ** 4 / 12
    loads = [nodal_moment(m, 6, (0.0, 0.0, 0.3 * 2 * np.pi * EI), follower=follower),
             follower_force(m, 6, (0.0, -0.5 * EI, 0.2 * EI))]
    a, b = _both(m, loads, m.clamp(0), load_steps=2)
    _same(a, b, atol=1e-12, slack=1)  # crbf18, dead moment: 18 and 17 iterations, states 1.3e-15 apart


def test_cut_backs_equal_numpy_path():
    # a load increment too large for Newton from the reference: the same cut-backs on both paths
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.05), "ancf24", Material(2e8, 0.0), "ecm")
    EI = m.material.E * 0.05 ** 4 / 12
    a, b = _both(m, nodal_moment(m, 4, (0.0, 0.0, 0.9 * 2 * np.pi * EI)), m.clamp(0), max_iter=6)
    assert a.cutbacks > 0
    _same(a, b, atol=1e-10)


def test_tip_matches_the_roll_up_exactly():
    # an independent value on the compiled path: 32 selective ANCF24 roll up to the Euler-Bernoulli
    # circle arc within their discretisation error (docs/locking.md: 4.7e-4 L at f = 0.25)
    from skfem_crbf.scenes.locking import rollup
    r = rollup("ancf24", 32, 0.01, 0.25, integration="selective")
    assert r["error"] < 1e-3


def test_option_errors():
    m = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.3), "gcm", kernel="points")
    load = point_load(m, 2, (0.0, -1.0, 0.0))
    with pytest.raises(ValueError, match="compiled=True: the model uses the point-by-point kernel"):
        solve_static(m, load, m.clamp(0), compiled=True)
    with pytest.raises(ValueError, match="compiled must be None, True or False"):
        solve_static(m, load, m.clamp(0), compiled="yes")
    assert solve_static(m, load, m.clamp(0)).newton_iterations > 0  # the default falls back to NumPy


def test_free_body_hanging_equals_numpy_path():
    # a free body's pseudo-element (mass only, no stiffness) in the compiled tangent: the same solve
    from skfem_crbf import Joint, free_body
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.05), "crbf12", Material(2e9, 0.3, 500.0), "ecm",
                  rotation="euler_xyz", integration="selective",
                  free_bodies=[free_body((1.0, 0.0, 0.0), 3.0, np.diag([0.4, 0.7, 1.0]), offset=(0.0, -0.5, 0.0),
                                         rotation="euler_xyz")], joints=[Joint("revolute", 4, 5)])
    a, b = _both(m, m.free_bodies[0].gravity(m.n_e, (0.0, -9.81, 0.0)), m.clamp(0))
    _same(a, b)


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
def test_free_body_with_node_loads_equals_numpy_path(element):
    # node-local loads (a moment on a beam node, a follower force) with a free body: the NumPy path's node
    # blocks cover the body's nodes too (review finding: it raised), and both paths agree
    from skfem_crbf import Joint, free_body
    kw = {"rotation": "rotation_vector"} if element != "ancf24" else {}
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.05), element, Material(2e9, 0.3, 500.0), "ecm",
                  free_bodies=[free_body((1.0, 0.0, 0.0), 3.0, np.diag([0.4, 0.7, 1.0]), offset=(0.0, -0.5, 0.2))],
                  joints=[Joint("spherical", 4, 5)], **kw)
    loads = [m.free_bodies[0].gravity(m.n_e, (0.0, -9.81, 0.0)), nodal_moment(m, 2, (0.0, 0.0, 1.0)),
             follower_force(m, 3, (0.0, -0.5, 0.0)), point_load(m, 5, (3.0, 0.0, 0.0))]
    a, b = _both(m, loads, m.clamp(0))
    _same(a, b)
