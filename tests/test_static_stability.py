"""Stability of static equilibria: inertia of the tangent, critical loads, buckling modes."""
import json

import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, point_load, scaled, solve_static, straight_beam
from skfem_crbf.cli import main
from skfem_crbf.model.linalg import band_to_dense
from skfem_crbf.scenes.paper import LARGE_LOAD, SMALL_LOAD, cantilever_model, solve_cantilever
from skfem_crbf.solvers.buckling import critical_load
from skfem_crbf.solvers.stability import band_inertia


def test_band_inertia_counts_negative_eigenvalues(rng):
    n = 40
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - 4), min(n, i + 5)):
            A[i, j] = rng.standard_normal()
    A = A + A.T + np.diag(np.linspace(-3.0, 12.0, n))  # symmetric, indefinite
    b = 4
    ab = np.zeros((2 * b + b + 1, n))
    for d in range(-b, b + 1):
        j = np.arange(max(0, d), min(n, n + d))
        ab[b + b - d, j] = A[j - d, j]
    assert np.array_equal(band_to_dense(ab, b, b), A)
    assert band_inertia(ab, b, b) == (int((np.linalg.eigvalsh(A) < 0).sum()), 0)


@pytest.mark.parametrize("element,integration", [("ancf24", "full"), ("crbf12", "selective")])
def test_euler_column_critical_load(element, integration):
    # clamped-free column, nu = 0: P_cr = pi^2 E I / (4 L^2) about the weak axis, flexural mode without twist
    E, L, W, H = 1e9, 1.0, 0.02, 0.01
    m = BeamModel(straight_beam(L, 16, W, H), element, Material(E, 0.0), "ecm", integration=integration)
    P = np.pi**2 * E * W * H**3 / 12 / (4 * L**2)
    loads = point_load(m, 16, (-1.5 * P, 0.0, 0.0))
    res = solve_static(m, loads, m.clamp(0))
    assert res.negative_eigenvalues == [1] and not res.stable
    c = critical_load(m, loads, m.clamp(0), res)
    assert 1.5 * c["load_factor"] == pytest.approx(1.0, abs=5e-3)
    assert c["mode"]["translation_share"]["d3"] > 0.99 and c["mode"]["label"].startswith("flexural")


def test_paper_large_load_is_past_lateral_torsional_buckling():
    small = solve_cantilever("ancf24", 10, SMALL_LOAD, "ecm", critical=True)
    assert small["stable"] and "critical_load_N" not in small
    big = solve_cantilever("ancf24", 10, LARGE_LOAD, "ecm", critical=True)
    assert not big["stable"] and big["negative_eigenvalues"] == 1
    assert big["buckling_mode"]["label"].startswith("lateral-torsional")
    # independent check of the bracket: the lowest eigenvalue of the dense tangent changes sign in it
    m = cantilever_model("ancf24", 10, "ecm")
    loads, fixed = point_load(m, 10, (0.0, -LARGE_LOAD, 0.0)), m.clamp(0)
    free = np.setdiff1d(np.arange(m.n_p), fixed)
    c = critical_load(m, loads, fixed, solve_static(m, loads, fixed))
    lows = []
    for lam in (c["bracket"][0] * 0.995, c["bracket"][1] * 1.005):
        r = solve_static(m, scaled(loads, lambda t, c=lam: c), fixed)
        _, K = m.reduced_residual(r.p, lam * loads.force(m.e0))
        lows.append(np.linalg.eigvalsh(K.toarray()[np.ix_(free, free)]).min())
    assert lows[0] > 0 > lows[1]
    assert big["critical_load_N"] == pytest.approx(c["load_factor"] * LARGE_LOAD, rel=1e-12)


def test_cli_reports_stability(capsys):
    assert main(["cantilever", "--load", "6.25e7", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stable"] is False and out["critical_load_N"] < 6.25e7
    assert main(["cantilever", "--load", "6.25e7"]) == 0
    assert "unstable equilibrium" in capsys.readouterr().out


def test_buckled_branch_is_stable_and_out_of_plane():
    primary = solve_cantilever("ancf24", 10, LARGE_LOAD, "ecm")
    buckled = solve_cantilever("ancf24", 10, LARGE_LOAD, "ecm", branch="buckled")
    assert primary["branch"] == "primary" and not primary["stable"]
    assert buckled["branch"] == "buckled" and buckled["stable"]
    # the buckled equilibrium leaves the load plane; the primary one stays in it
    assert abs(primary["tip_displacement"][2]) < 1e-12 < 0.1 < abs(buckled["tip_displacement"][2])
    # and it is an equilibrium: its residual on the free coordinates vanishes to the solver's tolerance
    m, r = buckled["_model"], buckled["_result"]
    R = m.reduced_residual(r.p, point_load(m, 10, (0.0, -LARGE_LOAD, 0.0)).force(m.e0), tangent=False)
    assert np.linalg.norm(np.delete(R, m.clamp(0))) <= 1e-9 * LARGE_LOAD
    # below the critical load there is nothing to follow: the primary branch is returned
    assert solve_cantilever("ancf24", 10, SMALL_LOAD, "ecm", branch="buckled")["branch"] == "primary"


def _band(A, b):
    n = A.shape[0]
    ab = np.zeros((3 * b + 1, n))
    for d in range(-b, b + 1):
        j = np.arange(max(0, d), min(n, n + d))
        ab[2 * b - d, j] = A[j - d, j]
    return ab


def _eig_counts(A):
    w = np.linalg.eigvalsh(A)
    tiny = np.abs(w) <= 1e-12 * np.abs(A).max()
    return int(((w < 0) & ~tiny).sum()), int(tiny.sum())


@pytest.mark.parametrize("A", [
    [[0.0, 1.0], [1.0, 0.0]],                      # a zero first pivot of an indefinite matrix: 1 negative, 0 zero
    [[1.0, 1.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]],  # a zero middle pivot: eigenvalues 1 +- sqrt 2, 1
    [[1.0, 1.0], [1.0, 1.0]],                      # singular, semidefinite: one zero
])
def test_band_inertia_through_zero_pivots(A):
    A = np.array(A)
    b = A.shape[0] - 1
    assert band_inertia(_band(A, b), b, b) == _eig_counts(A)


def test_band_inertia_of_a_free_beam_has_the_six_rigid_motions():
    # the tangent of an unsupported beam at the reference: semidefinite with exactly six zero eigenvalues,
    # whose round-off pivots made the pivot-free LDL^T count spurious negative ones
    m = BeamModel(straight_beam(1.0, 6, 0.05, 0.03), "ancf24", Material(2e8, 0.3), "ecm")
    _, K = m.reduced_residual(m.p0, np.zeros(m.e0.size))
    K = K.toarray()
    b = int(max(abs(i - j) for i, j in zip(*np.nonzero(K))))
    assert _eig_counts(K) == (0, 6)
    assert band_inertia(_band(K, b), b, b) == (0, 6)
    # shifted down by a small amount the six become negative and nothing else moves
    assert band_inertia(_band(K - 1e-6 * np.abs(K).max() * np.eye(K.shape[0]), b), b, b) == (6, 0)


def test_band_inertia_refuses_a_tangent_that_is_not_finite():
    A = np.array([[1.0, np.nan], [np.nan, 1.0]])
    with pytest.raises(ValueError, match="not finite"):
        band_inertia(_band(A, 1), 1, 1)
