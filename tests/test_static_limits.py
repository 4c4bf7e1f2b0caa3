"""Where static load stepping must stop: limit points and inverted states (solvers/static.py, model/inversion.py)."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, point_load
from skfem_crbf.kinematics.geometry import straight_beam
from skfem_crbf.model.inversion import inverted_elements, smallest_jacobians
from skfem_crbf.solvers.static import StaticSolveError, solve_static

#: the largest compressive nominal stress of a Saint Venant-Kirchhoff bar: P = E lam (lam^2 - 1) / 2
#: is extremal at lam = 1 / sqrt 3, where |P| = E / (3 sqrt 3)
SVK_LIMIT = 1.0 / (3.0 * np.sqrt(3.0))


def _bar(element, model, n=2):
    # a stubby bar (L = h = 1, E = 1, nu = 0): compression stays uniform (no Poisson coupling), and
    # the Euler load of the clamped bar (pi^2 / 48 = 0.206) lies above the material's limit
    return BeamModel(straight_beam(1.0, n, 1.0, 1.0), element, Material(1.0, 0.0), model)


@pytest.mark.parametrize("element", ["linbeam18", "crbf12"])
@pytest.mark.parametrize("model", ["ecm", "gcm"])
def test_compressed_bar_stops_at_the_materials_limit_load(element, model):
    # linear elements strain uniformly, so the discrete limit load is the material's exactly
    m = _bar(element, model)
    force = 0.25  # above E A / (3 sqrt 3) = 0.19245
    with pytest.raises(StaticSolveError, match="a limit point") as info:
        solve_static(m, point_load(m, 2, (-force, 0.0, 0.0)), m.clamp(0))
    exact = SVK_LIMIT / force
    err = info.value
    assert err.load_factor <= exact + 1e-9
    assert abs(err.load_factor - exact) < 1e-3 * exact
    assert abs(err.limit_point - exact) < 2e-3 * exact
    # before the screen, the first increment converged at load factor 1 on a bar turned inside out
    # (tip x = -1.19, a root of the same energy); rejected, it is cut back to the limit instead.  The
    # increments rejected last diverge: no stale inversion is reported
    assert err.inverted is None
    tip = m.node_position(m.to_ancf(err.p), 2)[0]
    lam = np.sqrt(1.0 / 3.0)
    assert lam < tip < lam + 0.02  # the stretch at the limit is 1 / sqrt 3


def test_a_load_below_the_limit_converges_on_the_physical_branch():
    m = _bar("crbf12", "ecm")
    force = 0.15
    res = solve_static(m, point_load(m, 2, (-force, 0.0, 0.0)), m.clamp(0))
    stretch = m.node_position(res.e, 2)[0]
    # the physical root of lam (lam^2 - 1) / 2 = -0.15 between 1 / sqrt 3 and 1
    roots = np.roots([0.5, 0.0, -0.5, force])
    physical = [r.real for r in roots if abs(r.imag) < 1e-12 and 1 / np.sqrt(3) < r.real < 1]
    assert stretch == pytest.approx(physical[0], rel=1e-9)


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "linbeam18"])
def test_smallest_jacobian_is_the_volume_ratio(element):
    m = _bar(element, "ecm", n=3)
    e0 = m.to_ancf(m.p0)
    assert np.allclose(smallest_jacobians(m, e0), 1.0, atol=1e-12)
    assert inverted_elements(m, e0).size == 0
    # a uniform stretch by s along x scales every position and r_x by s: det F = s
    ne = m.layout.ne
    names = m.elem.dofnames
    e = e0.copy().reshape(-1, ne)
    e[:, 0] *= 0.7  # x of r
    if "r_x" in names:
        ix = 3 * names.index("r_x")
        e[:, ix] *= 0.7
    assert np.allclose(smallest_jacobians(m, e.ravel()), 0.7, atol=1e-12)
    # mirrored along x (r_x reversed with the sections kept): inside out everywhere
    e[:, 0] *= -1.0
    if "r_x" in names:
        e[:, ix] *= -1.0
    assert list(inverted_elements(m, e.ravel())) == [0, 1, 2]


def test_rollup_no_longer_ends_on_an_inverted_equilibrium():
    # CRBF18, 32 elements, h = 0.1, closed ring: before the screen Newton accepted a state with inverted
    # elements on the way and ended 1.6e-2 L from the continuum's answer; now it converges to it
    from skfem_crbf.scenes.locking import ROLLUP, rollup, rollup_continuum
    r = rollup("crbf18", 32, 0.1, 1.0, integration="selective")
    reference = rollup_continuum(0.1, 1.0, "rigid")
    assert np.linalg.norm(r["tip"] - reference) / ROLLUP["length"] < 2e-4
    assert inverted_elements(r["_model"], r["_result"].e).size == 0
