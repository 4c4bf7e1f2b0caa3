"""Extension points: a sixth element is one record; loads, sensors and integrators follow their protocols."""
import json

import numpy as np
import pytest

from skfem_crbf import (BeamModel, BeamSystem, ElementSpec, Material, crbf18_map, gravity, nodal_moment,
                        point_load, register_element, scaled, simulate, solve_static, straight_beam)
from skfem_crbf.cli import main
from skfem_crbf.elements.registry import ELEMENTS, unregister_element
from skfem_crbf.kinematics.rotations import ROTATIONS, RotationParametrisation, get_rotation
from conftest import iteration_matrix_check
from skfem_crbf.output.history import HistoryWriter, read_history
from skfem_crbf.output.sensors import Energy, NodeDisplacement, NodePosition, Strain, StrainProbe
from skfem_crbf.scenes.paper import paper_sensors, pendulum_system, solve_cantilever
from skfem_crbf.solvers.dynamic import INTEGRATORS, integrator_options


@pytest.fixture
def sixth_element():
    """A throw-away CRBF18 variant whose nodes use rotation vectors: one record, nothing else."""
    spec = register_element(ElementSpec("crbf18rv", "ancf24", crbf18_map, "CRBF18-RV", probes=(3, 6, 9),
                                        quick_meshes=(3,), convergence_meshes=(3, 6),
                                        default_rotation="rotation_vector"))
    yield spec
    unregister_element(spec.name)


def test_sixth_element_runs_every_command_and_study(sixth_element, tmp_path, capsys):
    from skfem_crbf.studies.advisor import advise
    from skfem_crbf.studies.dynamics import cpu_time_study
    m = solve_cantilever("crbf18rv", 8)["_model"]
    assert m.layout.maps[0].rotation.name == "rotation_vector"
    # the same element with Euler angles gives the same small-load tip (both parametrise one rotation)
    ours = solve_cantilever("crbf18rv", 8)["tip_displacement"][1]
    euler = solve_cantilever("crbf18", 8)["tip_displacement"][1]
    assert ours == pytest.approx(euler, rel=1e-9)

    assert main(["cantilever", "--element", "crbf18rv", "--elements", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["element"] == "crbf18rv" and out["tip_displacement"][1] < 0

    assert main(["pendulum", "--element", "crbf18rv", "--elements", "2", "--t-end", "0.04", "--quiet",
                 "--no-vtk", "--out", str(tmp_path / "run")]) == 0
    assert main(["convergence", "--preset", "thick", "--counts", "crbf18rv=2", "--t-end", "0.1",
                 "--out", str(tmp_path / "conv")]) == 0
    assert "crbf18rv" in (tmp_path / "conv" / "convergence_thick.csv").read_text()

    adv = advise("cantilever-small", "tip", 0.05, cache_dir=tmp_path / "advise")
    assert {r["element"] for r in adv.probes} == set(ELEMENTS)  # probed with the others

    rows = cpu_time_study(tmp_path / "cpu", presets=("thick",), counts=(1,))
    new = [r for r in rows if r["element"] == "crbf18rv"]
    assert len(new) == 1 and new[0]["completed"] and new[0]["paper_cpu_s"] is None
    assert "CRBF18-RV" in (tmp_path / "cpu" / "cpu_times.md").read_text()


def test_registry_refuses_a_duplicate_and_an_unknown_parent():
    with pytest.raises(ValueError, match="registered already"):
        register_element(ELEMENTS["crbf18"])
    with pytest.raises(ValueError, match="unknown parent"):
        ElementSpec("x", "ancf99", crbf18_map, "X")
    with pytest.raises(ValueError, match="unknown element"):
        BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "crbf99", Material(1e6, 0.3))


@pytest.mark.parametrize("name", sorted(ROTATIONS))
def test_rotation_parametrisations_follow_the_protocol(name, rng):
    rot = get_rotation(name)
    assert isinstance(rot, RotationParametrisation)
    theta = 0.4 * rng.standard_normal((4, rot.size))
    A, dA, _ = rot.derivatives(theta)
    np.testing.assert_allclose(A, rot.matrix(theta), atol=1e-13)
    np.testing.assert_allclose(rot.from_matrix(A), theta, atol=1e-10)  # inverse within |theta| < pi
    h = 1e-6
    for n in range(rot.size):  # dA/dtheta_n by central differences
        d = np.zeros(rot.size)
        d[n] = h
        fd = (rot.matrix(theta + d) - rot.matrix(theta - d)) / (2 * h)
        np.testing.assert_allclose(dA[..., n], fd, atol=1e-8)


def _cantilever(element="ancf24", n=4):
    m = BeamModel(straight_beam(1.0, n, 0.05, 0.04), element, Material(2e6, 0.3, 1000.0), "ecm")
    return m, m.clamp(0)


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_moment_in_the_iteration_matrix_matches_finite_differences(element, rng):
    # a configuration-dependent load (nodal moment) in dynamics: S = dr/dq'' + beta dr/dq must hold it
    m, fixed = _cantilever(element)
    s = BeamSystem(m, fixed, loads=[gravity(m, (0, -9.81, 0)), nodal_moment(m, 4, (0.0, 0.0, 0.02))])
    q = s.p_ref[s.free] + 0.02 * rng.standard_normal(s.n)
    qdd = 0.1 * rng.standard_normal(s.n)
    # exact tangent for ANCF nodes; CRBF: modified Newton (the q-derivative of gamma is left out; zero at q' = 0)
    iteration_matrix_check(s, q, np.zeros(s.n), qdd, rng.standard_normal(s.n),
                           rtol=1e-6 if element == "ancf24" else 1e-5)


def test_time_scaled_load_in_statics_and_dynamics():
    m, fixed = _cantilever()
    tip = point_load(m, 4, (0.0, -1.0, 0.0))
    ramp = scaled(tip, lambda t: 3.0 * t)
    # statics at t = 2 solves the load 6 x tip
    a = solve_static(m, ramp, fixed, t=2.0)
    b = solve_static(m, point_load(m, 4, (0.0, -6.0, 0.0)), fixed)
    np.testing.assert_allclose(a.p, b.p, rtol=0, atol=1e-12)
    # the dynamic residual at time t moves by -B^T F(t)
    s = BeamSystem(m, fixed, loads=ramp)
    q, z = s.p_ref[s.free], np.zeros(s.n)
    F = tip.force(m.e0)[s.free]
    np.testing.assert_allclose(s.residual(q, z, z, t=0.5) - s.residual(q, z, z, t=0.0), -1.5 * F, atol=1e-12)


def test_moment_only_static_tolerance_scales_with_the_moment():
    # the convergence test is relative to the whole external force (a moment has no constant part)
    m, fixed = _cantilever()
    load = nodal_moment(m, 4, (0.0, 0.0, 1e-3))
    res = solve_static(m, load, fixed)
    R = m.reduced_residual(res.p, load.force(res.e), tangent=False)
    scale = np.linalg.norm(load.force(m.e0))
    assert scale > 0 and np.linalg.norm(np.delete(R, fixed)) <= 1e-10 * max(scale, 1.0)
    # and the tip turns by about M L / EI (small rotation)
    EI = 2e6 * 0.04 * 0.05 ** 3 / 12  # bending about z: the 0.05 m side (y) is the depth
    r_x = res.e[4 * m.layout.ne + 3:4 * m.layout.ne + 6]
    assert np.arctan2(r_x[1], r_x[0]) == pytest.approx(1e-3 * 1.0 / EI, rel=0.02)


def test_sensors_and_units_and_counters(tmp_path):
    s = pendulum_system("crbf18", 3, "thick")
    sensors = [*paper_sensors(s), NodePosition(3, "end")]
    r1 = simulate(s, 0.1, 0.05, sensors=sensors)
    r2 = simulate(s, 0.1, 0.05, sensors=sensors)
    assert r1.stats == r2.stats  # counters restart with every run
    e = s.ancf(r1.q)
    np.testing.assert_allclose([r1.history[f"end_{a}"][-1] for a in "xyz"], s.model.node_position(e, 3))
    np.testing.assert_allclose(r1.history["end_x"] - r1.history["tip_x"], s.model.node_position(s.model.e0, 3)[0])
    eps = StrainProbe(s.model, 1.0).strain(e)
    assert r1.history["eps_xx"][-1] == pytest.approx(eps[0], abs=1e-15)
    assert r1.units["tip_x"] == "m" and r1.units["energy_total"] == "J" and r1.units["eps_xx"] == "-"
    # default sensors: the energies only
    assert set(simulate(s, 0.05, 0.05).history) == set(Energy().columns())
    with HistoryWriter(tmp_path / "h.csv", r1.units) as w:
        for t, i in zip(r1.times, range(r1.times.size)):
            w.write(t, {k: v[i] for k, v in r1.history.items()})
    back = read_history(tmp_path / "h.csv")
    assert (tmp_path / "h.csv").read_text().startswith("t [s],tip_x [m]")
    np.testing.assert_array_equal(back["tip_y"], r1.history["tip_y"])


def test_node_displacement_sensor_on_a_static_state():
    m, fixed = _cantilever()
    res = solve_static(m, point_load(m, 4, (0.0, -0.5, 0.0)), fixed)
    s = BeamSystem(m, fixed)
    q = res.p[s.free]
    row = NodeDisplacement(4, "tip").measure(s, q, np.zeros(s.n), 0.0)
    np.testing.assert_allclose(list(row.values()), res.e[4 * m.layout.ne:4 * m.layout.ne + 3] - [1.0, 0, 0],
                               rtol=0, atol=1e-15)
    strain = Strain(0.5, prefix="mid").measure(s, q, np.zeros(s.n), 0.0)
    assert set(strain) == {"mid_xx", "mid_xy", "mid_xz"}


def test_integrators_are_a_registry_with_checked_options():
    assert set(INTEGRATORS) == {"genalpha", "adams"}
    assert "h" in integrator_options("genalpha") and "rtol" in integrator_options("adams")
    s = pendulum_system("ancf24", 2, "thick")
    with pytest.raises(ValueError, match="no option rtol"):
        simulate(s, 0.1, 0.05, "genalpha", rtol=1e-3)
