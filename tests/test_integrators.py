"""Time integration: energy conservation, the rigid pendulum, integrator agreement, failures."""
import numpy as np
import pytest

from skfem_crbf.elements.registry import ELEMENTS as REGISTRY
from scipy.special import ellipk

from skfem_crbf import BeamModel, Material, straight_beam, point_load, solve_static, gravity
from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
from skfem_crbf.model.system import BeamSystem
from skfem_crbf.solvers.dynamic import IntegrationError, simulate

ELEMENTS = list(REGISTRY)  # every registered element


def nrmse(x, ref):
    """Normalized RMS error: RMS of the difference over the range of the reference."""
    return float(np.sqrt(np.mean((np.asarray(x) - ref) ** 2)) / np.ptp(ref))


def _predeformed(element, E=2e6):
    m = BeamModel(straight_beam(1.0, 3, 0.05, 0.05), element, Material(E, 0.3, 1000.0), "gcm")
    fixed = m.clamp(lambda x: np.isclose(x[0], 0))
    st = solve_static(m, point_load(m, m.beam.nnodes - 1, [0.0, -20.0, 5.0]), fixed, load_steps=2)
    return BeamSystem(m, fixed), st.p


@pytest.mark.parametrize("element", ELEMENTS)
def test_genalpha_without_damping_conserves_energy(element):
    # released from a large static deflection (tip moves ~0.7 m), no gravity:
    # T + U must stay constant; rho_inf = 1 is the (energy-consistent) trapezoidal rule
    s, p = _predeformed(element)
    r = simulate(s, 2.0, 0.01, "genalpha", p_start=p, h=1e-3, rho_inf=1.0, sensors=paper_sensors(s))
    E = r.history["energy_total"]
    assert np.ptp(r.history["tip_y"]) > 0.5  # it really vibrates
    assert np.abs(E - E[0]).max() <= 1e-3 * E[0]


def test_adams_at_tight_tolerance_conserves_energy():
    s, p = _predeformed("crbf12", E=2e5)
    r = simulate(s, 2.0, 0.01, "adams", p_start=p, rtol=1e-8, atol=1e-10, sensors=paper_sensors(s))
    E = r.history["energy_total"]
    assert np.abs(E - E[0]).max() <= 1e-3 * E[0]


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_stiff_pendulum_follows_the_rigid_bar(element):
    # A bar released horizontally about a spherical joint: quarter period to
    # the vertical is sqrt(I / (m g L/2)) K(sin 45 deg), I = m (L^2/3 + W^2/12).
    L, W, g = 1.0, 0.02, 9.81
    m = BeamModel(straight_beam(L, 4, W, W), element, Material(2e11, 0.3, 7200.0), "gcm")
    s = BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0.0, -g, 0.0)))
    quarter = np.sqrt((L**2 / 3 + W**2 / 12) / (g * L / 2)) * ellipk(np.sin(np.pi / 4) ** 2)
    r = simulate(s, 0.55, 0.005, "genalpha", h=1e-3, sensors=paper_sensors(s))
    x = L + r.history["tip_x"]  # tip position along X crosses 0 at the vertical
    k = np.nonzero(x < 0)[0][0]
    t_cross = r.times[k - 1] + (r.times[k] - r.times[k - 1]) * x[k - 1] / (x[k - 1] - x[k])
    assert abs(t_cross - quarter) <= 5e-3 * quarter


def test_spherical_joint_node_stays_fixed_and_energy_is_balanced():
    s = pendulum_system("crbf18", 4, "thick")
    r = simulate(s, 0.5, 0.01, "genalpha", keep_states=True, sensors=paper_sensors(s))
    for q in r.states:
        np.testing.assert_array_equal(s.model.node_position(s.ancf(q), 0), np.zeros(3))
    E = r.history["energy_total"]
    scale = np.abs(r.history["energy_potential"]).max()
    # with gravity the total only loses what generalized-alpha damps (rho_inf = 0.8)
    assert np.all(E <= 1e-6 * scale) and E.min() >= -0.02 * scale


def test_adams_and_genalpha_agree():
    s = pendulum_system("ancf24", 3, "thick")
    ref = simulate(s, 1.0, 0.01, "adams", rtol=1e-8, atol=1e-10, sensors=paper_sensors(s))
    s2 = pendulum_system("ancf24", 3, "thick")
    ga = simulate(s2, 1.0, 0.01, "genalpha", h=2e-3, sensors=paper_sensors(s2))
    for key in ("tip_x", "tip_y"):
        assert nrmse(ga.history[key], ref.history[key]) < 5e-3


def test_failure_keeps_the_results_so_far():
    s = pendulum_system("ancf24", 3, "thin")
    with pytest.raises(IntegrationError) as info:
        # one Newton iteration and no room to cut the step: must fail early, cleanly
        simulate(s, 1.0, 0.01, "genalpha", h=0.01, max_iter=1, h_min=0.009, sensors=paper_sensors(s))
    res = info.value.result
    assert not res.completed and res.times.size >= 1 and res.times[0] == 0.0
    assert "Newton" in str(info.value)
    with pytest.raises(IntegrationError, match="excess work"):
        simulate(pendulum_system("ancf24", 3, "thin"), 0.5, 0.05, "adams", max_steps=50)


def test_bad_input_is_rejected():
    s = pendulum_system("linbeam18", 2, "thick")
    with pytest.raises(ValueError, match="integrator"):
        simulate(s, 1.0, 0.01, "euler", sensors=paper_sensors(s))
    with pytest.raises(ValueError, match="t_end"):
        simulate(s, -1.0, sensors=paper_sensors(s))
    with pytest.raises(ValueError, match="preset"):
        pendulum_system("ancf24", 2, "medium")
    with pytest.raises(ValueError, match="rho_inf"):
        simulate(s, 0.1, 0.01, "genalpha", rho_inf=2.0, sensors=paper_sensors(s))
    massless = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "ancf24", Material(2e6, 0.3), "gcm")
    with pytest.raises(ValueError, match="density"):
        BeamSystem(massless, massless.spherical_joint(0))


def test_short_pendulum_matches_the_stored_reference():
    # regression guard; regenerate with python -m skfem_crbf.studies.reference_data
    import json
    from pathlib import Path
    from skfem_crbf.studies.reference_data import KEYS, compute
    stored = json.loads((Path(__file__).parent / "data" / "pendulum_reference.json").read_text())
    for old, new in zip(stored, compute()):
        assert old["case"] == new["case"]
        for k in KEYS:
            a, b = np.array(old[k]), np.array(new[k])
            # round-off (e.g. a reordered BLAS sum) moves the iterate only within the
            # Newton tolerance (1e-9 L per step) on this stable scene
            assert np.abs(a - b).max() <= 1e-6 * max(np.ptp(a), 1e-12), (old["case"]["element"], k)


def test_newton_error_shrinks_with_the_step(monkeypatch):
    # the generalized-alpha Newton test tightens as (h / TOL_STEP)^2 below 2 ms, so that a finer step does
    # not carry a larger iteration error (the acceptable acceleration error was tol L / (beta h^2)):
    # NRMSE of a spin-up history at the default tol against tol = 1e-14, at 2 ms and 0.5 ms
    import skfem_crbf.solvers.genalpha as genalpha
    from skfem_crbf import BeamSection, BeamSystem, beam_model_from_section, simulate
    from skfem_crbf.forces.time_functions import SpinUp
    from skfem_crbf.model.motion import RigidRotation
    from skfem_crbf.output.sensors import RotatingFrameDisplacement
    section = BeamSection(EA=2.8e7, GA=1e7, EIy=1.4e4, EIz=1.4e4, GJ=1.4e4, rhoA=1.2, rhoIy=6e-4, rhoIz=6e-4)

    def tip(h, tol, turn):
        m = beam_model_from_section(section, 10.0, 4, "ancf24", "ecm")
        a = SpinUp(3.0, 4.0)
        s = BeamSystem(m, motions=[RigidRotation(m, 0, (0, 0, 1), a, names=["r", "section"])])
        return simulate(s, 2.0, 0.01, sensors=[RotatingFrameDisplacement(4, a, (0, 0, 1), name="tip")], h=h,
                        tol=tol, rotation_warning=False, turn_matrix=turn).history["tip_y"]

    def newton_error(h, turn=False):
        a, b = tip(h, 1e-9, turn), tip(h, 1e-14, turn)
        return np.sqrt(np.mean((a - b) ** 2) / np.mean(b ** 2))
    # the plain kept matrix, refactorised every few steps on this hub (its Newton iterations then overshoot)
    coarse, fine = newton_error(2e-3), newton_error(5e-4)
    assert fine < 0.2 * coarse  # measured 1.5e-7 and 1.1e-8
    # the matrix turned with the nodes, kept for the whole run: it converges linearly, so its iterate sits
    # nearer the tolerance, 1e-9 L per step (10 nm on the 10 m beam, 1e3 steps at 2 ms); the tightening holds
    turned_coarse, turned_fine = newton_error(2e-3, True), newton_error(5e-4, True)
    assert turned_coarse < 1e-5 and turned_fine < 0.2 * turned_coarse  # measured 2.5e-6 and 1.2e-8
    monkeypatch.setattr(genalpha, "TOL_STEP", 1e-12)  # the former test: tol L at every step
    assert newton_error(5e-4) > 0.4 * coarse  # measured 3.2e-7


def test_newton_test_keeps_its_round_off_floor():
    # a 10 us step at tol = 1e-15 (the smallest allowed): the h^2 tightening must stop at 1e-15 L, where
    # round-off still lets iterations pass, instead of rejecting and halving steps (it rejected 15 of 65)
    from skfem_crbf import BeamModel, BeamSystem, Material, point_load, simulate, solve_static, straight_beam
    m = BeamModel(straight_beam(1.0, 3, 0.05, 0.05), "ancf24", Material(2e9, 0.3, 1000.0), "gcm")
    fixed = m.clamp(0)
    st = solve_static(m, point_load(m, 3, [0.0, -2000.0, 500.0]), fixed, load_steps=2)
    r = simulate(BeamSystem(m, fixed), 5e-4, 1e-4, p_start=st.p, h=1e-5, tol=1e-15, rotation_warning=False)
    assert r.stats["rejected_steps"] == 0 and r.stats["steps"] == 50
