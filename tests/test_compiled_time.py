"""Time functions compiled: their values in the compiled loop, motions they drive and loads they scale.

The references are the Python classes (``skfem_crbf.forces.time_functions``),
``RigidRotation.state`` and the step-by-step compiled path, which
evaluates the loads' factors in Python at every step attempt.
"""
import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, simulate, straight_beam
from skfem_crbf.forces.loads import nodal_moment, point_load, scaled
from skfem_crbf.forces.time_functions import Constant, PiecewiseLinear, Ramp, SpinUp, evaluate, pack_records
from skfem_crbf.model.motion import RigidRotation
from skfem_crbf.output.sensors import Energy, NodePosition
from skfem_crbf.solvers import genalpha_compiled
from skfem_crbf.solvers.genalpha_compiled import CompiledStep

def _table(xs, ys):
    def ref(t):  # numpy's interpolation and the slope of the segment that holds t
        k = np.searchsorted(xs, t, side="right") - 1
        slope = 0.0 if k < 0 or k >= len(xs) - 1 else (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
        return np.interp(t, xs, ys), slope, 0.0
    return PiecewiseLinear(xs, ys), ref


def _spin_up(T, w):
    def ref(t):  # Simo & Vu-Quoc (1986, Part II), written out
        if t > T:
            return w * (t - T / 2), w, 0.0
        c = 2 * np.pi / T
        return (w / T * (t * t / 2 + (np.cos(c * t) - 1) / c**2), w / T * (t - np.sin(c * t) / c),
                w / T * (1 - np.cos(c * t)))
    return SpinUp(T, w), ref


CASES = [(Constant(-2.5), lambda t: (-2.5, 0.0, 0.0)),
         (Ramp(0.1, 0.4, 3.0), lambda t: (3.0 * min(max((t - 0.1) / 0.3, 0.0), 1.0),
                                           3.0 / 0.3 if 0.1 < t < 0.4 else 0.0, 0.0)),
         _table([0.0, 0.25, 0.5, 0.6], [0.0, 1.0, -0.5, 2.0]), _spin_up(0.4, 6.0)]
# inside, on and outside every breakpoint
TIMES = [-0.1, 0.0, 0.05, 0.1, 0.2, 0.25, 0.3, 0.4, 0.45, 0.5, 0.55, 0.6, 0.9]


@pytest.mark.parametrize("fn, ref", CASES, ids=lambda x: type(x).__name__)
def test_time_functions_against_their_formulas(fn, ref):
    # the classes (Python) and the compiled evaluate of their packed record (the compiled step)
    off, numbers = pack_records([fn.compiled_record()])
    for t in TIMES:
        want = ref(t)
        np.testing.assert_allclose((fn(t), fn.d1(t), fn.d2(t)), want, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(evaluate(numbers, off[0], t), want, rtol=1e-14, atol=1e-14)


def _beam(n=4):
    return BeamModel(straight_beam(1.0, n, 0.05, 0.04), "ancf24", Material(2e8, 0.3, 7800.0), "ecm")


@pytest.mark.parametrize("angle", [Ramp(0.0, 0.3, 1.2), PiecewiseLinear([0.0, 0.2, 0.5], [0.0, 0.4, 0.1])],
                         ids=["ramp", "table"])
def test_hub_angles_other_than_spin_up_are_compiled(angle):
    from skfem_crbf.model.motion_numba import drive, motion_arrays
    m = _beam()
    hub = RigidRotation(m, 0, (0.0, 0.3, 1.0), angle, center=(0.0, 0.1, 0.0))
    s = BeamSystem(m, motions=[hub])
    arrays = motion_arrays(s)
    assert arrays is not None and CompiledStep(s, (0.1, 0.2, 0.3, 0.6)).multistep
    for t in (0.0, 0.1, 0.2, 0.35, 0.7):
        p, pd, pdd = (np.zeros(s.model.n_p) for _ in range(3))
        drive(*arrays, t, p, pd, pdd)
        for got, want in zip((p, pd, pdd), hub.state(t)):
            np.testing.assert_allclose(got[hub.dofs], want, rtol=0, atol=1e-13 * max(1.0, np.abs(want).max()))


def _loaded(fn):
    # a free beam pushed and twisted at node 0 by a force and a moment that follow fn(t) (the spaghetti's set-up)
    m = _beam()
    loads = [scaled(point_load(m, 0, (0.0, 40.0, 10.0)), fn), scaled(nodal_moment(m, 0, (0.0, 0.0, 3.0)), fn)]
    return BeamSystem(m, loads=loads), [NodePosition(4, "tip"), Energy()]


def _run(system, sensors):
    return simulate(system, 0.5, 0.02, h=5e-3, sensors=sensors, rotation_warning=False, rho_inf=1.0)


def test_time_scaled_loads_run_whole_intervals_with_the_per_step_trajectory(monkeypatch):
    fn = PiecewiseLinear([0.0, 0.2, 0.4], [0.0, 1.0, 0.0])
    system, sensors = _loaded(fn)
    assert CompiledStep(system, (0.1, 0.2, 0.3, 0.6)).multistep
    whole = _run(system, sensors)
    # the step-by-step compiled path: the loads' factors evaluated in Python at each step attempt
    original = genalpha_compiled.load_time_arrays
    monkeypatch.setattr(genalpha_compiled, "load_time_arrays",
                        lambda dead, node, e0: None if dead or node else original(dead, node, e0))
    system, sensors = _loaded(fn)
    assert not CompiledStep(system, (0.1, 0.2, 0.3, 0.6)).multistep
    stepwise = _run(system, sensors)
    for key in ("steps", "newton_iterations", "factorizations", "rejected_steps"):
        assert whole.stats[key] == stepwise.stats[key]
    for col in whole.history:
        np.testing.assert_allclose(whole.history[col], stepwise.history[col], rtol=0,
                                   atol=1e-12 * max(1.0, np.abs(stepwise.history[col]).max()))
    # the loads did act (they put in 6.9 J) and were off after t = 0.4: the energy then stays constant, to the
    # trapezoidal rule's (rho_inf = 1) error on this nonlinear system (2.4e-6 relative here)
    late = whole.history["energy_total"][whole.times > 0.41]
    assert np.abs(late).min() > 1.0 and np.ptp(late) < 1e-4 * np.abs(late).max()


def test_a_plain_callable_factor_keeps_the_per_step_path():
    system, _ = _loaded(lambda t: min(t, 0.2))
    assert not CompiledStep(system, (0.1, 0.2, 0.3, 0.6)).multistep
