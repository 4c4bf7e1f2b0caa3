"""Follower point forces and line loads: exact tangents, frame covariance, closed forms."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, point_load, solve_static, straight_beam
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.forces.follower import follower_force, line_load

from conftest import iteration_matrix_check, load_tangent_check


def _model(element, n=2, **kw):
    rot = {"rotation": "rotation_vector"} if ELEMENTS[element].has_rotation else {}
    return BeamModel(straight_beam(1.0, n, 0.1, 0.05, **kw), element, Material(1e6, 0.3, 500.0), "ecm", **rot)


@pytest.mark.parametrize("element", list(ELEMENTS))
def test_mapped_follower_tangent_matches_finite_differences(element, rng):
    m = _model(element)
    load = follower_force(m, 2, (2e3, -1e3, 5e3))
    load_tangent_check(m, load, m.p0 + 0.05 * rng.standard_normal(m.n_p))


def test_follower_force_turns_with_a_rigid_rotation(rng):
    # rotate the whole reference rigidly: the follower force is the rotated reference force
    m = _model("ancf24", direction=(1.0, 0.5, -0.2))
    f0 = np.array([1.0, -2.0, 3.0])
    load = follower_force(m, 1, f0)
    R = Rotation.from_rotvec(rng.standard_normal(3)).as_matrix()
    e = (m.e0.reshape(-1, 3) @ R.T).ravel()
    k = m.layout.ne
    np.testing.assert_allclose(load.force(e)[k:k + 3], R @ f0, atol=1e-13)
    np.testing.assert_allclose(load.force(m.e0)[k:k + 3], f0, atol=1e-13)


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_follower_force_in_the_iteration_matrix(element, rng):
    m = _model(element, n=4)
    s = BeamSystem(m, m.clamp(0), loads=[gravity(m, (0, -9.81, 0)), follower_force(m, 4, (0.0, -50.0, 20.0))])
    q = s.p_ref[s.free] + 0.02 * rng.standard_normal(s.n)
    iteration_matrix_check(s, q, np.zeros(s.n), 0.1 * rng.standard_normal(s.n), rng.standard_normal(s.n))


def test_small_follower_force_equals_the_dead_force():
    # to first order the section has not turned: the tip deflections agree to O(load^2)
    m = _model("ancf24", n=4)
    P = (0.0, -1e-3, 0.0)
    dead = solve_static(m, point_load(m, 4, P), m.clamp(0))
    foll = solve_static(m, follower_force(m, 4, P), m.clamp(0))
    ud, uf = (m.node_position(r.e, 4) - m.node_position(m.e0, 4) for r in (dead, foll))
    np.testing.assert_allclose(uf, ud, rtol=1e-4, atol=1e-6 * np.abs(ud).max())


def test_line_load_total_and_cantilever_deflection():
    L, h, E, q = 2.0, 0.1, 1e9, -10.0
    m = BeamModel(straight_beam(L, 16, h, h), "ancf24", Material(E, 0.0), "ecm")
    load = line_load(m, (0.0, q, 0.0))
    F = load.force(m.e0).reshape(m.layout.nnodes, -1, 3)
    assert F[:, 0, 1].sum() == pytest.approx(q * L, rel=1e-13)  # the position entries carry the resultant
    res = solve_static(m, load, m.clamp(0))
    EI, kGA = E * h**4 / 12, 5 / 6 * E / 2 * h * h
    w = q * L**4 / (8 * EI) + q * L**2 / (2 * kGA)  # Timoshenko
    assert m.node_position(res.e, 16)[1] == pytest.approx(w, rel=1e-2)
    half = line_load(m, (0.0, q, 0.0), elements=lambda s: s > L / 2)
    Fh = half.force(m.e0).reshape(m.layout.nnodes, -1, 3)
    assert Fh[:, 0, 1].sum() == pytest.approx(q * L / 2, rel=1e-13)
    with pytest.raises(ValueError, match="picks no element"):
        line_load(m, (0, q, 0), elements=lambda s: s > 10 * L)
    with pytest.raises(ValueError, match="indices"):
        line_load(m, (0, q, 0), elements=[99])


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "linbeam18"])
def test_time_scaled_follower_loads_in_the_iteration_matrix(element, rng):
    # follower moment and force, scaled by a ramp, at a time inside the ramp: S = dr/dq'' + beta dr/dq
    from skfem_crbf import nodal_moment, scaled
    from skfem_crbf.forces.time_functions import Ramp
    m = _model(element, n=4)
    ramp = Ramp(0.0, 1.0, 2.0)
    loads = [scaled(nodal_moment(m, 4, (3.0, -2.0, 5.0), follower=True), ramp),
             scaled(follower_force(m, 3, (1.0, 40.0, -20.0)), ramp)]
    s = BeamSystem(m, m.clamp(0), loads=loads)
    q = s.p_ref[s.free] + 0.02 * rng.standard_normal(s.n)
    qdd, d = 0.1 * rng.standard_normal(s.n), rng.standard_normal(s.n)
    iteration_matrix_check(s, q, np.zeros(s.n), qdd, d, t=0.4)
