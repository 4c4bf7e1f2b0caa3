"""Arc-length continuation through limit points (skfem_crbf/solvers/continuation.py)."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, nodal_moment, point_load, solve_static, straight_beam
from skfem_crbf.solvers.continuation import trace_path

#: a Saint Venant-Kirchhoff bar in compression carries at most E A / (3 sqrt 3) (nominal stress
#: E lam (lam^2 - 1) / 2 is extremal at stretch 1 / sqrt 3)
SVK_LIMIT = 1.0 / (3.0 * np.sqrt(3.0))


def _example(name):
    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("element", ["linbeam18", "crbf12"])
@pytest.mark.parametrize("model", ["ecm", "gcm"])
def test_the_path_of_a_compressed_bar_follows_the_closed_form_through_its_limit(element, model):
    # uniform strain (linear elements, nu = 0): every point of the path has 0.25 lambda = s (1 - s^2) / 2
    m = BeamModel(straight_beam(1.0, 2, 1.0, 1.0), element, Material(1.0, 0.0), model)
    force = 0.25
    path = trace_path(m, point_load(m, 2, (-force, 0.0, 0.0)), m.clamp(0))
    s = np.array([m.node_position(m.to_ancf(q), 2)[0] for q in path.states])
    # to the corrector's tolerance, tol |F| = 1e-10 x 0.25
    assert np.max(np.abs(force * path.load_factors - 0.5 * s * (1 - s * s))) < 5e-11
    assert not path.reached  # the bar carries 0.19 < 0.25
    assert len(path.limit_points) == 1 and path.limit_kinds == ["maximum"]
    # the turn is located to TURN_TOL and valued by the cubic through its increment's ends and slopes
    assert path.limit_points[0] == pytest.approx(SVK_LIMIT / force, rel=1e-5)
    assert s.min() < 0.1  # past the limit, down the falling branch towards zero length
    # stable at first; the bar buckles sideways before the limit (the tangent modulus E (3 s^2 - 1) / 2
    # falls to 0 there), and the fold adds negative eigenvalues: the falling branch is unstable
    peak = int(np.argmax(path.load_factors))
    assert path.negative_eigenvalues[1] == 0
    assert min(path.negative_eigenvalues[peak + 1:]) > path.negative_eigenvalues[peak - 1]


@pytest.mark.parametrize("arc_length", [0.2, 0.05])
def test_a_path_landing_next_to_its_limit_stays_on_the_stable_side(arc_length):
    # lam_end = 0.765 lies 0.6 % below the limit: an increment that stepped over the peak and landed from
    # its far end reached the falling branch (s = 0.54); the turn is now located first
    m = BeamModel(straight_beam(1.0, 2, 1.0, 1.0), "linbeam18", Material(1.0, 0.0), "ecm")
    path = trace_path(m, point_load(m, 2, (-0.25, 0.0, 0.0)), m.clamp(0), lam_end=0.765, arc_length=arc_length)
    assert path.reached and path.limit_points == []
    s = m.node_position(m.to_ancf(path.states[-1]), 2)[0]
    assert s > 1.0 / np.sqrt(3.0)
    assert 0.25 * 0.765 == pytest.approx(0.5 * s * (1 - s * s), rel=1e-10)


def test_a_slender_beam_whose_residual_stalls_above_tol_still_converges():
    # L/h = 100: the residual levels off above tol |F|; the corrector accepts a round-off correction
    for element in ("ancf24", "crbf18"):
        m = BeamModel(straight_beam(1.0, 16, 0.01, 0.01), element, Material(2e11, 0.0), "ecm")
        load = point_load(m, 16, (0.0, -2e3, 0.0))
        path = trace_path(m, load, m.clamp(0))
        assert path.reached
        assert np.max(np.abs(path.states[-1] - solve_static(m, load, m.clamp(0), load_steps=4).p)) < 1e-9


def test_a_path_without_a_limit_lands_on_the_load_controlled_equilibrium():
    L, EI, h, n = 10.0, 100.0, 0.1, 16
    m = BeamModel(straight_beam(L, n, h, h), "crbf18", Material(12 * EI / h**4, 0.0), "ecm",
                  integration="selective")
    load = nodal_moment(m, n, (0.0, 0.0, 0.25 * 2 * np.pi * EI / L))
    path = trace_path(m, load, m.clamp(0))
    assert path.reached and path.load_factors[-1] == 1.0 and path.limit_points == []
    assert np.all(np.diff(path.load_factors) > 0)
    ref = solve_static(m, load, m.clamp(0))
    assert np.max(np.abs(path.states[-1] - ref.p)) < 1e-8


def test_the_arch_snaps_at_the_same_load_for_both_element_families_and_arc_lengths():
    ex = _example("snap_through")
    runs = {(el, a): ex.snap_through(el, 12, 1e4, a) for el in ("ancf24", "crbf18") for a in (0.2, 0.1)}
    for r in runs.values():
        assert r["path"].reached
        p = r["path"]
        first = p.limit_points[0]
        # the first turn is a fold: an eigenvalue of the tangent crosses zero there (the inertia count is
        # a factorisation's, the turn the path's load factors: two independent measures); an asymmetric
        # bifurcation comes shortly before it, so the count is 0 at first and grows across the fold
        k = int(np.argmax(p.load_factors[:np.argmin(np.diff(p.load_factors) > 0) + 1]))
        assert p.negative_eigenvalues[1] == 0
        assert p.negative_eigenvalues[k + 1] == p.negative_eigenvalues[k - 1] + 1
        assert p.negative_eigenvalues[k - 1] == 1  # the asymmetric bifurcation, before the fold
        assert p.stability_changes[0][2:] == (0, 1) and p.stability_changes[0][1] < first
        assert p.limit_kinds[:2] == ["maximum", "minimum"] and p.limit_points[1] < first
    loads = {key: r["turning_loads"][0] for key, r in runs.items()}
    assert loads[("ancf24", 0.1)] == pytest.approx(loads[("ancf24", 0.2)], rel=2e-3)  # converged in the arc
    assert loads[("crbf18", 0.1)] == pytest.approx(loads[("ancf24", 0.1)], rel=1e-2)  # across formulations


def test_the_example_writes_its_path(tmp_path):
    _example("snap_through").main(["--elements", "8", "--load", "1e4", "--out", str(tmp_path)])
    rows = (tmp_path / "path.csv").read_text().splitlines()
    assert rows[0] == "load,crown_deflection,negative_eigenvalues" and len(rows) > 10
    assert (tmp_path / "path.png").stat().st_size > 1000


def test_bad_arguments():
    from skfem_crbf import StaticSolveError
    m = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "ancf24", Material(1.0, 0.0), "ecm")
    load = point_load(m, 2, (0.0, -1e-6, 0.0))
    for kw in ({"arc_length": -1.0}, {"lam_end": 0.0}, {"max_points": 0}, {"max_arc": 0.0}):
        with pytest.raises(ValueError):
            trace_path(m, load, m.clamp(0), **kw)
    with pytest.raises(ValueError, match="the load is zero"):
        trace_path(m, point_load(m, 2, (0.0, 0.0, 0.0)), m.clamp(0))
    with pytest.raises(StaticSolveError, match="mechanism"):
        trace_path(m, load, [])  # nothing held: the tangent is singular


def test_the_stability_study_shows_load_control_jumping_the_snap(tmp_path):
    # docs/stability.md part (f): asked for a load above the limit, load control lands on the snapped side
    from skfem_crbf.studies.stability import SNAP_LOADS, snap_through
    r = snap_through(tmp_path, elements=("ancf24",), n=20)[0]
    assert r["reached"] and r["limit_load"] < SNAP_LOADS[1]
    assert r["load_control_stable"]
    # the path's snapped branch at that load (interpolated between two of its points)
    assert r["load_control_deflection"] == pytest.approx(r["path_deflection_snapped"], rel=1e-2)
    assert (tmp_path / "stability_snap.png").stat().st_size > 1000
