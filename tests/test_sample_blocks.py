"""Blocks of output samples (``simulate`` with a blockable integrator) record what the sample-by-sample loop records.

The compiled generalized-alpha path runs many output intervals in one
call and hands the block to the sensors (``skfem_crbf.solvers.samples``).
The reference is the same run with blocks switched off (the integrator's
``blockable`` patched to False), sample by sample through ``advance``:
both take the same steps, so histories, states, counters and the samples
kept at a failure must agree to the bit.
"""
import warnings

import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, simulate
from skfem_crbf.forces.time_functions import SpinUp
from skfem_crbf.kinematics.geometry import straight_beam
from skfem_crbf.model.motion import RigidRotation
from skfem_crbf.output.sensors import Energy, NodePosition, NodeRotation
from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
from skfem_crbf.solvers.dynamic import IntegrationError
from skfem_crbf.solvers.genalpha import GeneralizedAlpha


def _both(monkeypatch, build, *args, callback=True, **kwargs):
    """``build()``'s system run with blocks and sample by sample: (result or error, calls) for each.

    ``callback=False``: no callback (blocks are then stored as columns, never as rows), and ``calls``
    holds the warnings of the run instead.
    """
    out = []
    for blocks in (True, False):
        with monkeypatch.context() as mp:
            if not blocks:
                mp.setattr(GeneralizedAlpha, "blockable", property(lambda self: False))
            system, sensors = build()
            calls = []
            options = {"rotation_warning": False, **kwargs}
            if callback:
                options["callback"] = lambda t, row, q, v: calls.append((t, dict(row), q.copy(), v.copy()))
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    res = simulate(system, *args, sensors=sensors, keep_states=True, **options)
                except IntegrationError as exc:
                    res = exc
            if not callback:
                calls = [(str(w.message), w.category, w.filename, w.lineno) for w in caught]
            out.append((res, calls))
    return out


def _same(a, b):
    ra, rb = (x.result if isinstance(x, IntegrationError) else x for x in (a, b))
    assert np.array_equal(ra.times, rb.times)
    assert ra.history.keys() == rb.history.keys()
    for k in ra.history:
        assert np.array_equal(ra.history[k], rb.history[k]), k
    assert np.array_equal(np.array(ra.states), np.array(rb.states))
    assert np.array_equal(ra.q, rb.q) and np.array_equal(ra.v, rb.v)
    assert ra.stats == rb.stats
    assert ra.completed == rb.completed and ra.message == rb.message


def _pendulum(element, n):
    def build():
        s = pendulum_system(element, n, "thin")
        return s, paper_sensors(s)
    return build


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_blocks_record_what_samples_record(monkeypatch, element):
    (blk, calls_b), (one, calls_1) = _both(monkeypatch, _pendulum(element, 4), 0.6, 0.01, h=5e-3)
    system = pendulum_system(element, 4, "thin")
    integ = GeneralizedAlpha(system, *system.initial_state(), h=5e-3)
    assert integ.blockable  # the run above took the block path
    assert blk.completed and blk.times.size == 61
    _same(blk, one)
    # the callbacks saw the same samples in the same order
    assert [c[0] for c in calls_b] == [c[0] for c in calls_1]
    for cb, c1 in zip(calls_b, calls_1):
        assert cb[1] == c1[1] and np.array_equal(cb[2], c1[2]) and np.array_equal(cb[3], c1[3])


def test_blocks_with_a_driven_hub_and_sample_sensors(monkeypatch):
    # a compiled motion (the driven entries of e and e' change with t) and a sensor without measure_block
    def build():
        m = BeamModel(straight_beam(1.0, 4, 0.05, 0.04), "ancf24", Material(2e8, 0.3, 7800.0), "ecm")
        hub = RigidRotation(m, 0, (0.0, 0.3, 1.0), SpinUp(0.4, 6.0), center=(0.0, 0.1, 0.0))
        s = BeamSystem(m, loads=gravity(m, (0.0, -9.81, 0.0)), motions=[hub])
        return s, [NodePosition(4, "tip"), NodeRotation(4), Energy()]
    (blk, _), (one, _) = _both(monkeypatch, build, 0.5, 0.01, h=2e-3)
    assert blk.completed
    assert np.ptp(blk.history["energy_kinetic"]) > 0.0  # the hub did spin the beam up
    _same(blk, one)


def _falling_beam():
    # no support: the beam falls freely, y = -g t^2 / 2 passes -2 m (blowup 2 x L = 1 m) at t = 0.64 s
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.04), "ancf24", Material(2e8, 0.3, 7800.0), "ecm")
    return BeamSystem(m, loads=gravity(m, (0.0, -9.81, 0.0))), [NodePosition(4, "tip")]


@pytest.mark.parametrize("build, options, message", [
    (_falling_beam, {"h": 5e-3, "blowup": 2.0}, "blew up"),
    # 10 ms steps on the thin pendulum cut back (about 200 steps and cuts in 1 s): past 120 the run stops
    (_pendulum("ancf24", 4), {"h": 1e-2, "step_limit": 120}, "step_limit")])
def test_a_failure_inside_a_block_keeps_the_samples_before_it(monkeypatch, build, options, message):
    (blk, calls_b), (one, calls_1) = _both(monkeypatch, build, 1.0, 0.01, **options)
    assert isinstance(blk, IntegrationError) and message in str(blk)
    t_last = blk.result.times[-1]
    assert abs(t_last - 0.63) < 0.011 if message == "blew up" else 0.1 < t_last < 0.95
    _same(blk, one)
    assert len(calls_b) == len(calls_1) == blk.result.times.size


class _TipInMillimetres(NodePosition):
    """A user's sensor that changes measure only: it must not be measured by NodePosition.measure_block."""

    unit = "mm"

    def measure(self, system, q, v, t):
        return {k: 1e3 * x for k, x in super().measure(system, q, v, t).items()}


def test_a_sensor_subclass_that_changes_measure_is_asked_sample_by_sample(monkeypatch):
    def build():
        s = pendulum_system("ancf24", 4, "thin")
        return s, [_TipInMillimetres(4, "tip"), Energy()]
    (blk, _), (one, _) = _both(monkeypatch, build, 0.2, 0.01, h=5e-3)
    _same(blk, one)
    # the tip of the 1 m pendulum, in millimetres: it starts at x = 1000 mm and falls (y < 0)
    assert blk.history["tip_x"][0] == pytest.approx(1000.0) and blk.history["tip_y"][-1] < -10.0


def test_a_step_limit_beyond_int64_is_no_limit():
    s = pendulum_system("ancf24", 4, "thin")
    r = simulate(s, 0.05, 0.01, h=5e-3, sensors=[], rotation_warning=False, step_limit=10**20)
    assert r.completed and r.stats["steps"] == 10


@pytest.mark.parametrize("element, n", [("ancf24", 4), ("ancf24", 3)])
def test_blocks_without_a_callback_record_what_samples_record(monkeypatch, element, n):
    # without a callback a block is kept as columns; the rotation monitor takes the block at once and
    # must warn once, at the same sample, naming this file (the caller of simulate) as the per-sample
    # loop does; 3 or 4 elements turn a section past 30 degrees near t = 1 s (test_stability_guards)
    (blk, warned_b), (one, warned_1) = _both(monkeypatch, _pendulum(element, n), 1.3, 0.01, h=5e-3,
                                             callback=False, rotation_warning=True)
    assert blk.completed and blk.times.size == 131
    _same(blk, one)
    assert blk.stats["max_element_rotation_deg"] > 30.0
    hits = [w for w in warned_b if "turns its cross-section" in w[0]]
    assert len(hits) == 1 and hits[0][2] == __file__
    assert hits == [w for w in warned_1 if "turns its cross-section" in w[0]]


def test_a_model_subclass_that_changes_strain_energy_is_asked_row_by_row():
    class Doubled(BeamModel):
        def strain_energy(self, e):
            return 2.0 * super().strain_energy(e)

    beam = straight_beam(1.0, 3, 0.05, 0.04)
    plain, doubled = (cls(beam, "ancf24", Material(2e8, 0.3, 7800.0), "ecm") for cls in (BeamModel, Doubled))
    E = plain.e0 + 1e-3 * np.random.default_rng(5).standard_normal((4, plain.e0.size))
    U = plain.strain_energies(E)
    assert U.min() > 0.0 and np.array_equal(U, [plain.strain_energy(x) for x in E])
    assert np.array_equal(doubled.strain_energies(E), 2.0 * U)


def test_load_potentials_of_a_block_are_the_samples_potentials_to_the_bit():
    from skfem_crbf.forces.loads import point_load, total_load

    class Spring:  # a user's load with a potential of its own, depending on time
        def force(self, e, t=0.0):
            return -(1.0 + t) * e

        def stiffness(self, e, t=0.0):
            return None

        def potential(self, e, t=0.0):
            return 0.5 * (1.0 + t) * float(e @ e)

    m = BeamModel(straight_beam(1.0, 6, 0.05, 0.04), "ancf24", Material(2e8, 0.3, 7800.0), "ecm")
    loads = total_load([gravity(m, (0.0, -9.81, 0.0)), point_load(m, 6, (1.0, 2.0, 3.0)), Spring()])
    E = m.e0 + np.random.default_rng(6).standard_normal((9, m.e0.size))
    t = np.linspace(0.0, 1.0, 9)
    V = loads.potentials(E, t)
    assert np.array_equal(V, [loads.potential(e, tk) for e, tk in zip(E, t)])
    assert np.ptp(V) > 0.0


def test_a_load_subclass_that_changes_its_potential_is_asked_sample_by_sample():
    # AffineLoad's block potentials would give the parent's formula for a subclass that changes potential
    from skfem_crbf.forces.loads import AffineLoad, total_load

    class Doubled(AffineLoad):
        def potential(self, e, t=0.0):
            return 2.0 * super().potential(e, t)

    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.04), "ancf24", Material(2e8, 0.3, 7800.0), "ecm")
    g = gravity(m, (0.0, -9.81, 0.0))
    doubled = Doubled(g.constant, None, potential=True)
    E = m.e0 + np.random.default_rng(7).standard_normal((5, m.e0.size))
    t = np.linspace(0.0, 1.0, 5)
    V = total_load([doubled]).potentials(E, t)
    assert np.array_equal(V, [2.0 * g.potential(e, tk) for e, tk in zip(E, t)])
