"""The 3D solid cross-check: operators, kinematics and coarse-mesh answers.

Independent values: scikit-fem's own vector ``linear_elasticity`` form,
finite differences of the residual and of the potential energy, the 1 N
traction resultant, exact reproduction of a quadratic displacement field,
Eq. 27 (Timoshenko & Goodier), the paper's Table 4 (ANCF24 ECM, 40
elements) and, for the study's files, a fresh direct solve.
"""
import numpy as np
import pytest
from skfem import Basis, ElementHex2, ElementVector
from skfem.models.elasticity import lame_parameters, linear_elasticity

from skfem_crbf.studies.paper_data import static_cells
from skfem_crbf.scenes.paper import ANALYTIC_SMALL_TIP, CANTILEVER, LARGE_LOAD, SMALL_LOAD
from skfem_crbf.solid import SolidModel, graded_nodes, solid_cantilever

YOUNG, POISSON, LENGTH = CANTILEVER["E"], CANTILEVER["nu"], CANTILEVER["length"]
#: the section: W along the load (y), H along z
W, H = CANTILEVER["width"], CANTILEVER["height"]


def _eq27(P):
    """Eq. 27: Euler-Bernoulli + the shear term P (4 + 5 nu) W^2 L / (24 E I), along -y."""
    EI = YOUNG * H * W**3 / 12
    return -P / (6 * EI) * ((4 + 5 * POISSON) * W**2 * LENGTH / 4 + 2 * LENGTH**3)


@pytest.fixture(scope="module")
def tiny():
    """Two graded elements along x: every operator is checked on it."""
    return SolidModel((2, 1, 1), grading=3.0)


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
                                    dict(load=1.0, load_steps=0), dict(load=1.0, poisson=0.5),
                                    dict(load=1.0, intorder=1)])
def test_bad_input(kwargs):
    with pytest.raises(ValueError):
        solid_cantilever(**kwargs)


def test_linear_beam_theory_against_eq27():
    """Eq. 27 = Euler-Bernoulli + the shear term P (4 + 5 nu) W^2 L / (24 E I)."""
    from skfem_crbf.studies.solid_study import linear_beam_theory
    E, L, P = YOUNG, LENGTH, SMALL_LOAD
    EI = E * H * W**3 / 12
    assert abs(_eq27(P) / ANALYTIC_SMALL_TIP - 1) < 1e-5      # the paper prints 6 digits
    t = linear_beam_theory(P)
    assert abs(t["euler_bernoulli"] / (-P * L**3 / (3 * EI)) - 1) < 1e-14
    assert abs((t["timoshenko"] - t["euler_bernoulli"]) / (-P * L * 2.6 * 6 / (5 * E * W * H)) - 1) < 1e-14


def test_solid_study_files_and_richardson(tmp_path):
    import csv
    from skfem_crbf.studies.solid_study import run_solid_study
    meshes = ((2, 1, 1), (4, 2, 2), (8, 4, 4))
    res = run_solid_study(tmp_path, meshes=meshes, loads=(SMALL_LOAD,), progress=False)
    rows = list(csv.DictReader(res["csv"].open()))
    solids = [float(r["uy_m"]) for r in rows if r["kind"] == "solid"]
    assert [r["mesh"] for r in rows if r["kind"] == "solid"] == ["2x1x1", "4x2x2", "8x4x4"]
    # Richardson by hand: observed order from the three meshes, refinement ratio 2
    u1, u2, u3 = solids
    p = np.log2((u2 - u1) / (u3 - u2))
    limit = u3 + (u3 - u2) / (2**p - 1)
    s = res["summary"][SMALL_LOAD]
    assert abs(s["limit"] / limit - 1) < 1e-9 and abs(s["order"] - p) < 1e-6
    # the CSV holds the solver's answer: a fresh direct solve of the finest mesh with the
    # study's default grading 4 (round-off of the CSV text: 17 digits)
    fresh = solid_cantilever(SMALL_LOAD, meshes[-1], grading=4.0)
    finest = next(r for r in rows if r["kind"] == "solid" and r["mesh"] == "8x4x4")
    assert abs(float(finest["uy_m"]) / fresh["tip_displacement"][1] - 1) < 1e-12
    assert int(finest["dofs"]) == fresh["dofs"] == 3 * 17 * 9 * 9       # (2n + 1) nodes per direction
    # its target is Eq. 27 recomputed here (the paper's constant has 6 digits: 2e-5)
    eq27 = _eq27(SMALL_LOAD)
    assert abs(float(finest["rel_diff_target"]) - (fresh["tip_displacement"][1] / eq27 - 1)) < 2e-5
    assert abs(float(next(r["uy_m"] for r in rows if r["kind"] == "analytic")) / eq27 - 1) < 1e-5
    assert "Acceptance" in res["markdown"].read_text()
    # the Poisson check repeats the middle mesh: the nu = 0.3 solve is the same one
    check = {r["poisson"]: r for r in res["poisson"]}
    assert abs(check[0.3]["solid_uy_m"] / u2 - 1) < 1e-12
    # its nu = 0.3 beam is Table 2's ANCF24 ECM 40-element cell (5 digits printed)
    paper = next(c[-1] for c in static_cells("table2") if c[1:4] == ("ancf24", "ecm", 40))
    assert abs(check[0.3]["beam_uy_m"] / paper - 1) < 5e-5
    # nu = 0: the ECM beam is the Timoshenko beam with k = 5/6, G = E / 2 (0.03 % measured)
    EI = YOUNG * H * W**3 / 12
    timoshenko = -SMALL_LOAD * (LENGTH**3 / (3 * EI) + LENGTH / (5 / 6 * YOUNG / 2 * (W * H)))
    assert abs(check[0.0]["beam_uy_m"] / timoshenko - 1) < 1e-3


@pytest.mark.parametrize("argv, code", [(["--meshes", "2x1"], 2), (["--meshes", "2x1x1", "4x2x1", "8x4x4"], 1),
                                        (["--grading", "nan"], 1)])
def test_solid_study_bad_input_is_one_line(argv, code, tmp_path):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "skfem_crbf.studies.solid_study", "--out", str(tmp_path), *argv],
                       capture_output=True, text=True)
    assert r.returncode == code
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_three_point_rule_is_exact_for_the_linear_solid():
    """Box elements have a constant Jacobian: the linear stiffness is a polynomial of
    degree <= 4 per direction, which 3 Gauss points integrate exactly (intorder 4 = 6)."""
    a, b = (solid_cantilever(SMALL_LOAD, (4, 2, 1), grading=4.0, intorder=k)["tip_displacement"][1]
            for k in (4, 6))
    assert abs(a / b - 1) < 1e-10  # round-off of two sparse LU solves


@pytest.mark.parametrize("grading", [1e-300, 1e-6, 1e6, 1e300, float("nan"), True])
def test_degenerate_grading_is_refused_with_one_line(grading):
    # beyond [1e-3, 1e3] the smallest hexahedra degenerate (1e-300: a zero Jacobian deep in scikit-fem)
    from skfem_crbf.solid import solid_cantilever
    with pytest.raises(ValueError, match=r"grading .* must lie in \[0.001, 1000\]"):
        solid_cantilever(6.25e4, mesh=(4, 2, 2), grading=grading)
