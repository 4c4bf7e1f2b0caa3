"""Error-controlled generalized-alpha steps (``step_tol``, skfem_crbf.solvers.step_control)."""
import numpy as np
import pytest

from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
from skfem_crbf.solvers.dynamic import simulate
from skfem_crbf.solvers.errors import IntegrationError
from skfem_crbf.solvers.genalpha import GeneralizedAlpha
from skfem_crbf.model.system import BeamSystem
from skfem_crbf.solvers.step_control import (CALM, GROW_MAX, NEWTON_CALM, SAFETY, SHRINK_MAX, attempt_size,
                                             error_coefficient, newton_memory, next_step, note_newton_failure,
                                             on_ladder, position_coordinates, regrow, step_factor)


def _thin(n=4, integration="full"):
    return pendulum_system("ancf24", n, "thin", model="ecm", integration=integration)


def _tip(system, t_end, **options):
    res = simulate(system, t_end, 0.01, "genalpha", sensors=paper_sensors(system)[:1], **options)
    return np.asarray(res.history["tip_x"]), res


@pytest.mark.parametrize("h, rho_inf", [(2e-3, 0.8), (1e-3, 0.8), (2e-3, 0.0)])
def test_the_estimate_is_the_local_error_of_one_step(h, rho_inf):
    """From the state of a run at 0.3 s, one step of h: the estimate against the position error of that
    step, measured against 64 substeps from the same positions and velocities (a consistent start;
    ``benchmarks.step_control.one_step_ratio``, whose table is on docs/step_control.md).
    rho_inf = 0 is where the shift of a matters most: Newmark's beta - 1/6 alone would be 2.5 times
    too large there."""
    from benchmarks.step_control import one_step_ratio
    assert position_coordinates(_thin()).size == 12  # r of the 4 nodes after the joint, which holds node 0's
    estimate, true = one_step_ratio(h, rho_inf)
    assert 0.7 < estimate / true < 1.5  # measured 0.98 and 1.29 at rho_inf = 0.8, 1.04 at 0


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
    none = newton_memory()
    assert next_step(1e-3, 1e-3, 2.0, np.inf, CALM, none, 0) == 2e-3
    assert next_step(1e-3, 1e-3, 2.0, np.inf, CALM - 1, none, 0) == 1e-3  # calm after a rejection
    assert next_step(1e-3, 1e-3, 2.0, 1.5e-3, CALM, none, 0) == 1.5e-3
    assert next_step(2e-4, 1e-3, 1.0, np.inf, CALM, none, 0) == 1e-3  # a step shortened to land keeps the size
    # Newton failed at 10 ms after 10 steps: no growth back to 10 ms for NEWTON_CALM steps, then again
    failed = newton_memory()
    note_newton_failure(failed, 1e-2, 10)
    assert on_ladder(next_step(5e-3, 5e-3, 2.0, np.inf, CALM, failed, 10 + NEWTON_CALM - 1), 1e-2) == 5e-3
    assert on_ladder(next_step(2.5e-3, 2.5e-3, 2.0, np.inf, CALM, failed, 20), 1e-2) == 5e-3  # growth below it
    assert on_ladder(next_step(5e-3, 5e-3, 2.0, np.inf, CALM, failed, 10 + NEWTON_CALM), 1e-2) == 1e-2
    note_newton_failure(failed, 5e-3, 30)  # a smaller failed size within the calm period is the new bound
    assert tuple(failed) == (5e-3, 30)
    note_newton_failure(failed, 1e-2, 30 + NEWTON_CALM)  # after it, the size of the new failure
    assert tuple(failed) == (1e-2, 30 + NEWTON_CALM)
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


def test_newton_failures_are_not_retried_every_few_steps():
    """Thin pendulum, 6 ANCF24 ECM selective, step_tol 1e-4: the estimate allows 10 ms steps, where Newton
    fails; growing back after CALM steps failed 60 times in 478 steps.  With the memory of the failed size at
    most one failure per NEWTON_CALM steps (and the first few while the bound settles): measured 11 in 507."""
    x, res = _tip(_thin(6, "selective"), 2.0, h=2e-3, step_tol=1e-4)
    newton_failures = res.stats["rejected_steps"] - res.stats["error_rejections"]
    assert 0 < newton_failures <= res.stats["steps"] / NEWTON_CALM + 6, res.stats
    # it settles on 5 ms steps, between the 10 ms failures: as accurate as fixed 5 ms steps (against 0.5 ms;
    # measured NRMSE 0.119 % and 0.124 %)
    ref, _ = _tip(_thin(6, "selective"), 2.0, h=5e-4)
    fixed, _ = _tip(_thin(6, "selective"), 2.0, h=5e-3)
    assert np.sqrt(np.mean((x - ref) ** 2)) < 1.5 * np.sqrt(np.mean((fixed - ref) ** 2))


def test_fixed_steps_cut_back_by_newton_grow_back_later():
    failed = newton_memory()
    assert regrow(5e-3, 1e-2, CALM, failed, 0) == 1e-2  # no failure remembered: back after CALM steps
    assert regrow(5e-3, 1e-2, CALM - 1, failed, 0) == 5e-3
    note_newton_failure(failed, 1e-2, 10)
    assert regrow(5e-3, 1e-2, CALM, failed, 10 + NEWTON_CALM - 1) == 5e-3  # not to the size that failed
    assert regrow(2.5e-3, 1e-2, CALM, failed, 20) == 5e-3  # below it
    assert regrow(5e-3, 1e-2, CALM, failed, 10 + NEWTON_CALM) == 1e-2
    # thin pendulum at 10 ms, where Newton fails: growing back every CALM steps failed 108 times in 471
    # steps, with the memory 13 times in 523 (measured); about as accurate as fixed 5 ms steps against
    # 0.5 ms (NRMSE 0.134 % and 0.124 %)
    x, res = _tip(_thin(6, "selective"), 2.0, h=1e-2)
    assert 0 < res.stats["rejected_steps"] <= res.stats["steps"] / NEWTON_CALM + 6, res.stats
    ref, _ = _tip(_thin(6, "selective"), 2.0, h=5e-4)
    fixed, _ = _tip(_thin(6, "selective"), 2.0, h=5e-3)
    assert np.sqrt(np.mean((x - ref) ** 2)) < 1.5 * np.sqrt(np.mean((fixed - ref) ** 2))


@pytest.mark.parametrize("options", [{"h": 1e-2}, {"h": 2e-3, "step_tol": 1e-4}])
def test_the_newton_memory_is_the_same_in_the_compiled_loop_and_the_python_loop(options):
    """Where Newton fails (thin pendulum at 10 ms, or at step_tol 1e-4), the compiled loop and the Python loop
    over compiled step attempts, switched at every other output time, take the same steps: the memory of the
    failed size passes between them (the NumPy Newton rounds differently from the compiled one, so both use
    the compiled attempts)."""
    runs = []
    for switch in (False, True):
        system = _thin(6, "selective")
        g = GeneralizedAlpha(system, *system.initial_state(None, None), **options)
        g.align(0.01)
        for k in range(1, 201):
            g._compiled.multistep = not (switch and k % 2)
            g.advance(0.01 * k)
        runs.append((g.stats, g.q.copy(), g._failed.copy()))
    (stats_a, q_a, failed_a), (stats_b, q_b, failed_b) = runs
    assert stats_a["rejected_steps"] >= 5  # Newton did fail, and the memory was used
    assert stats_a == stats_b and np.array_equal(failed_a, failed_b)
    assert np.max(np.abs(q_a - q_b)) < 1e-12


def test_compiled_and_numpy_paths_take_the_same_steps():
    out = {}
    for compiled in (True, False):
        x, res = _tip(_thin(6, "selective"), 0.6, h=2e-3, step_tol=1e-6, compiled=compiled)
        out[compiled] = x, {k: res.stats[k] for k in ("steps", "rejected_steps", "error_rejections",
                                                         "newton_iterations", "factorizations")}
    assert out[True][1] == out[False][1]
    assert out[True][1]["error_rejections"] > 0  # the test exercises the rejection branch
    np.testing.assert_allclose(out[True][0], out[False][0], rtol=0, atol=1e-12)


def test_the_steps_to_a_sample_are_equal_parts():
    for h, rest in [(3e-3, 1e-2), (1e-3, 1e-2), (2.5e-3, 7e-3), (1e-3, 1e-12), (5.0, 1e-8)]:
        part = attempt_size(h, rest)
        k = round(rest / part)
        assert part <= h * (1 + 1e-12) and k * part == pytest.approx(rest, rel=1e-12) and k >= 1
    assert attempt_size(1e-3, 1e-12) == 1e-12  # a sliver of an interval is one step (no division by zero)
    assert on_ladder(1e-3, 1e-12) == pytest.approx(1e-12)


def test_without_an_output_interval_the_steps_land_on_every_target():
    system = _thin()
    g = GeneralizedAlpha(system, *system.initial_state(None, None), h=2e-3, step_tol=1e-5)  # no align
    for t in (0.013, 0.05, 0.05 + 1e-11, 0.1):
        g.advance(t)
        assert g.t == pytest.approx(t, abs=1e-15)
    assert g.steps < 100


def test_h_max_bounds_the_steps():
    free, res_free = _tip(_thin(), 0.2, h=2e-3, step_tol=1e-4)
    capped, res_capped = _tip(_thin(), 0.2, h=2e-3, step_tol=1e-4, h_max=2.5e-3)
    assert res_free.stats["steps"] < 80 <= res_capped.stats["steps"]


def test_a_first_step_far_below_the_step_limit_is_not_refused():
    """Fixed steps of 1e-9 s would be 5e7 steps and are refused before the run; controlled ones grow."""
    with pytest.raises(ValueError, match="integration steps"):
        simulate(_thin(2), 0.05, 0.01, h=1e-9, step_limit=10_000)
    res = simulate(_thin(2), 0.05, 0.01, h=1e-9, step_tol=1e-5, step_limit=10_000)
    assert res.completed and res.stats["steps"] < 1_000


def test_a_system_without_a_free_node_position_is_refused():
    model = _thin(2).model
    held = np.concatenate([model.layout.node_dofs(k)[[i for i, x in enumerate(model.layout.names(k))
                                                      if x.startswith("r^")]] for k in range(model.layout.nnodes)])
    system = BeamSystem(model, held)
    with pytest.raises(ValueError, match="no node position is free"):
        GeneralizedAlpha(system, *system.initial_state(None, None), step_tol=1e-6)
    GeneralizedAlpha(system, *system.initial_state(None, None))  # fixed steps are fine


def test_the_command_line_takes_step_tol_for_generalized_alpha_only(tmp_path, capsys):
    from skfem_crbf.cli import main
    out = tmp_path / "run"
    assert main(["pendulum", "--elements", "2", "--t-end", "0.05", "--step-tol", "1e-6", "--out", str(out),
                 "--quiet", "--no-vtk"]) == 0
    assert main(["pendulum", "--integrator", "adams", "--step-tol", "1e-6", "--out", str(out), "--quiet"]) != 0
    assert "--step-tol controls generalized-alpha" in capsys.readouterr().err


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
