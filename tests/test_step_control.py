"""Error-controlled generalized-alpha steps (``step_tol``, skfem_crbf.solvers.step_control)."""
import numpy as np
import pytest

from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
from skfem_crbf.solvers.dynamic import simulate
from skfem_crbf.solvers.errors import IntegrationError
from skfem_crbf.solvers.genalpha import GeneralizedAlpha
from skfem_crbf.solvers.step_control import (CALM, GROW_MAX, SAFETY, SHRINK_MAX, error_coefficient,
                                             next_step, on_ladder, position_coordinates, step_factor)


def _thin(n=4, integration="full"):
    return pendulum_system("ancf24", n, "thin", model="ecm", integration=integration)


def _tip(system, t_end, **options):
    res = simulate(system, t_end, 0.01, "genalpha", sensors=paper_sensors(system)[:1], **options)
    return np.asarray(res.history["tip_x"]), res


@pytest.mark.parametrize("h", [2e-3, 1e-3])
def test_the_estimate_is_the_local_error_of_one_step(h):
    """From the state of a run at 0.3 s, one step of h: the estimate against the position error of that
    step, measured against 64 substeps from the same positions and velocities (a consistent start)."""
    system = _thin()
    q0, v0 = system.initial_state(None, None)
    g = GeneralizedAlpha(system, q0, v0, h=h, tol=1e-13)
    g.advance(0.3)
    q, v, a = g.q.copy(), g.v.copy(), g.a.copy()
    g.advance(0.3 + h)
    pos = position_coordinates(system)
    assert pos.size == 12  # r of the 4 nodes after the joint, which holds node 0's
    estimate = np.abs(error_coefficient(g.am, g.af, g.beta) * h * h * (g.a - a))[pos].max()
    fine = GeneralizedAlpha(system, q, v, h=h / 64, tol=1e-13)  # gravity is steady: start the clock at 0
    fine.advance(h)
    true = np.abs(g.q - fine.q)[pos].max()
    assert 0.5 < estimate / true < 2.0  # measured 0.98 at 2 ms, 1.29 at 1 ms


def test_the_error_coefficient_of_the_trapezoidal_rule_is_one_twelfth():
    g = GeneralizedAlpha(_thin(2), *(_thin(2).initial_state(None, None)), rho_inf=1.0)
    assert error_coefficient(g.am, g.af, g.beta) == pytest.approx(1.0 / 12.0, abs=1e-15)


def test_the_controller():
    assert step_factor(8.0) == (False, pytest.approx(SAFETY / 2.0))
    assert step_factor(1e6) == (False, SHRINK_MAX)
    assert step_factor(float("nan")) == (False, SHRINK_MAX)
    assert step_factor(0.5) == (True, 1.0)  # 0.9 * 0.5^(-1/3) = 1.13: too little to refactorise for
    assert step_factor(0.05) == (True, GROW_MAX)
    assert step_factor(0.0) == (True, GROW_MAX)
    assert next_step(1e-3, 1e-3, 2.0, np.inf, CALM) == 2e-3
    assert next_step(1e-3, 1e-3, 2.0, np.inf, CALM - 1) == 1e-3  # calm after a rejection
    assert next_step(1e-3, 1e-3, 2.0, 1.5e-3, CALM) == 1.5e-3
    assert next_step(2e-4, 1e-3, 1.0, np.inf, CALM) == 1e-3  # a step shortened to land keeps the size
    assert on_ladder(3e-3, 1e-2) == pytest.approx(2.5e-3, rel=1e-15)
    assert on_ladder(2.5e-3, 1e-2) == pytest.approx(2.5e-3, rel=1e-15)
    assert on_ladder(0.5, 1e-2) == pytest.approx(1e-2, rel=1e-15)


def test_a_tighter_step_tol_converges_to_the_fine_solution():
    """Global error against a run at h = 0.25 ms of the same mesh: local error ~ h^3 = tol, global
    ~ h^2 ~ tol^(2/3), a factor 4.6 per decade."""
    ref, _ = _tip(_thin(), 1.0, h=2.5e-4)
    errors, steps = [], []
    for tol in (1e-5, 1e-6, 1e-7):
        x, res = _tip(_thin(), 1.0, h=2e-3, step_tol=tol)
        errors.append(np.sqrt(np.mean((x - ref) ** 2)) / np.ptp(ref))
        steps.append(res.stats["steps"])
        assert res.times[-1] == pytest.approx(1.0, abs=1e-12) and len(res.times) == 101
    assert errors[0] / errors[1] > 2.5 and errors[1] / errors[2] > 2.5, errors
    assert steps[0] < steps[1] < steps[2]
    assert errors[2] < 1e-4


def test_compiled_and_numpy_paths_take_the_same_steps():
    out = {}
    for compiled in (True, False):
        x, res = _tip(_thin(6, "selective"), 0.6, h=2e-3, step_tol=1e-6, compiled=compiled)
        out[compiled] = x, {k: res.stats[k] for k in ("steps", "rejected_steps", "error_rejections",
                                                         "newton_iterations", "factorizations")}
    assert out[True][1] == out[False][1]
    assert out[True][1]["error_rejections"] > 0  # the test exercises the rejection branch
    np.testing.assert_allclose(out[True][0], out[False][0], rtol=0, atol=1e-12)


def test_steps_are_divisors_of_the_output_interval():
    system = _thin()
    g = GeneralizedAlpha(system, *system.initial_state(None, None), h=3e-3, step_tol=1e-6)
    g.align(0.01)
    assert g.h == pytest.approx(0.01 / 4, rel=1e-15)
    for k in range(1, 6):
        g.advance(0.01 * k)
        assert 0.01 / g.h == pytest.approx(round(0.01 / g.h), abs=1e-9)
    assert g.t == pytest.approx(0.05, abs=1e-15)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_tolerance_out_of_reach_fails_with_its_reason(compiled):
    system = _thin(2)
    with pytest.raises(IntegrationError, match="local error estimate stays above step_tol"):
        simulate(system, 0.2, 0.01, "genalpha", h=2e-3, h_min=1e-3, step_tol=1e-12, compiled=compiled)


@pytest.mark.parametrize("options, match", [
    ({"step_tol": 0.5}, "step_tol must be <= 0.1"),
    ({"step_tol": 0.0}, "step_tol must be >= 1e-12"),
    ({"step_tol": float("nan")}, "step_tol"),
    ({"step_tol": 1e-6, "h_max": 1e-3}, "h_max must not be below the first step"),
    ({"h_max": 1e-2}, "give step_tol too"),
])
def test_bad_step_control_input(options, match):
    system = _thin(2)
    with pytest.raises(ValueError, match=match):
        GeneralizedAlpha(system, *system.initial_state(None, None), h=2e-3, **options)
