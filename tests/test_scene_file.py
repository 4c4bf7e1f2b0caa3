"""Scene files: the same system as the API, outputs on disk, one-line errors that name the key."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, sensors, simulate, straight_beam
from skfem_crbf.model.bodies import sphere_inertia, tip_body
from skfem_crbf.output.history import read_history
from skfem_crbf.scenes.scene_file import load_scene, run_scene
from skfem_crbf.scenes.scene_keys import SceneError

EXAMPLE = Path(__file__).parents[1] / "examples" / "scenes" / "tip_mass_pendulum.json"


def _example(**simulation):
    data = json.loads(EXAMPLE.read_text())
    data["beam"]["elements"] = 4
    data["simulation"].update(t_end=0.2, **simulation)
    return data


def test_scene_equals_the_api_and_writes_its_outputs(tmp_path):
    scene = load_scene(_example())
    result, failure = run_scene(scene, tmp_path, progress=False)
    assert failure is None
    # the same scene through the API
    m = BeamModel(straight_beam(1.0, 4, 0.02, 0.02), "ancf24", Material(2e7, 0.3, 7200.0), "ecm")
    body = tip_body(m, 4, 2.88, sphere_inertia(2.88, 0.05))
    g = (0.0, -9.81, 0.0)
    s = BeamSystem(m, m.spherical_joint(0), loads=[gravity(m, g), body.gravity(m.n_e, g)], bodies=[body])
    ref = simulate(s, 0.2, 0.01, sensors=[sensors.NodePosition(4, "tip")], h=0.002, rho_inf=0.8)
    np.testing.assert_allclose(result.history["tip_y"], ref.history["tip_y"], rtol=0, atol=1e-14)
    header = (tmp_path / "history.csv").read_text().splitlines()[0]
    assert "sphere_x [m]" in header and "energy_total [J]" in header
    np.testing.assert_allclose(read_history(tmp_path / "history.csv")["sphere_y"], result.history["sphere_y"],
                               rtol=1e-12)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["scene"]["bodies"][0]["mass"] == 2.88 and summary["model"]["elements"] == 4
    pvd = (tmp_path / "frames.pvd").read_text()
    assert pvd.count('part="1"') == pvd.count('part="0"') > 0  # a body frame with every beam frame


def test_spin_up_scene_matches_the_hub_motion():
    # a stiff beam on a slowly spun-up hub (first bending period 0.12 s, spin-up 0.5 s) bends quasi-statically
    # under the inertia load rho A alpha(t) x: tip deflection in the hub frame -rho A alpha L^4 (11/120) / EI
    data = {"beam": {"length": 1.0, "elements": 4, "element": "crbf18", "rotation": "rotation_vector",
                     "width": 0.05, "height": 0.05, "material": {"E": 1e9, "nu": 0.0, "rho": 1000.0}},
            "motions": [{"type": "rotation", "node": "root", "axis": [0, 0, 1],
                         "angle": {"type": "spin_up", "T": 0.5, "omega": 2.0}, "names": ["r", "section"]}],
            "sensors": [{"type": "hub_frame", "node": "tip", "name": "tip"}, {"type": "position", "node": "tip"}],
            "simulation": {"t_end": 0.6, "dt_out": 0.05, "options": {"h": 1e-3}}}
    scene = load_scene(data)
    r = simulate(scene.system, scene.t_end, scene.dt_out, sensors=scene.sensors, **scene.options)
    th = np.array([scene.system.motions[0].angle(t) for t in r.times])
    assert th[-1] > 0.5  # it turned by half a radian or more
    alpha = np.array([scene.system.motions[0].angle.d2(t) for t in r.times])
    quasi_static = -2.5 * alpha * 11 / 120 / (1e9 * 0.05**4 / 12)
    # measured 5.4 % of the peak: the lag of the first mode behind the load (T_1 / T = 0.25)
    assert np.abs(r.history["tip_y"] - quasi_static).max() < 0.08 * np.abs(quasi_static).max()
    np.testing.assert_allclose(r.history["node_x"], np.cos(th) * (1 + r.history["tip_x"])
                               - np.sin(th) * r.history["tip_y"], atol=1e-12)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.pop("simulation"), r"scene.simulation: missing"),
    (lambda d: d["beam"].update(elements=2.5), r"scene.beam.elements: expected a positive integer"),
    (lambda d: d["beam"].update(lenght=1.0), r"scene.beam: unknown key 'lenght'"),
    (lambda d: d["beam"]["material"].update(E=-1), r"scene.beam.material.E: must be > 0"),
    (lambda d: d["loads"].append({"type": "point", "node": "tip", "force": [0, 1]}),
     r"scene.loads\[1\].force: expected 3 numbers"),
    (lambda d: d["loads"].append({"type": "push"}), r"scene.loads\[1\].type: expected one of"),
    (lambda d: d["loads"].append({"type": "point", "node": 99, "force": [0, 1, 0]}),
     r"scene.loads\[1\].node: expected a node index in 0..4"),
    (lambda d: d["loads"].append({"type": "point", "node": "tip", "force": [0, 1, 0],
                                  "time": {"type": "ramp", "t0": 1, "t1": 0}}), r"scene.loads\[1\].time: a ramp"),
    (lambda d: d["bodies"][0].update(inertia=[[1, 0, 0]]), r"scene.bodies\[0\]: give inertia or sphere_radius"),
    (lambda d: d["sensors"].append({"type": "body", "body": "moon"}), r"scene.sensors\[3\].body: no body called"),
    (lambda d: d["sensors"].append({"type": "position", "node": "tip", "name": "tip"}),
     r"two sensors write the column 'tip_x'"),
    (lambda d: d["simulation"]["options"].update(rtol=1e-3), r"scene.simulation.options: unknown key 'rtol'"),
    (lambda d: d["simulation"]["options"].update(turn_matrix=1),
     r"scene.simulation.options.turn_matrix: expected true or false"),
    (lambda d: d["simulation"]["options"].update(h=True), r"scene.simulation.options.h: expected a finite number"),
    (lambda d: d["supports"][0].update(node={"s": 0.3}), r"scene.supports\[0\].node.s: no node at arc length"),
    (lambda d: d["beam"].update(rotation="euler_xyz"), r"scene.beam.rotation: element 'ancf24' has no rotation"),
    (lambda d: d.update(beam=[1, 2]), r"scene.beam: expected an object"),
])
def test_bad_scene_gives_a_one_line_error_naming_the_key(edit, message):
    data = copy.deepcopy(_example())
    edit(data)
    with pytest.raises(SceneError, match=message) as info:
        load_scene(data)
    assert "\n" not in str(info.value)


def test_switch_options_reach_the_integrator():
    from skfem_crbf.solvers.dynamic import make_integrator
    data = copy.deepcopy(_example())
    data["simulation"]["options"].update(turn_matrix=False, compiled=False)
    scene = load_scene(data)
    assert scene.options["turn_matrix"] is False and scene.options["compiled"] is False
    integ = make_integrator("genalpha", scene.system, *scene.system.initial_state(), **scene.options)
    assert not integ.compiled and integ._groups is None  # the NumPy path, the kept matrix not turned
    data["simulation"]["options"].update(compiled=None, turn_matrix=True)  # null: the automatic choice
    scene = load_scene(data)
    integ = make_integrator("genalpha", scene.system, *scene.system.initial_state(), **scene.options)
    assert integ.compiled == (integ.compiled_reason is None)
    with pytest.raises(SceneError, match=r"turn_matrix: expected true or false, got None"):
        data["simulation"]["options"].update(turn_matrix=None)
        load_scene(data)


def test_unreadable_scene_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    with pytest.raises(SceneError, match="not valid JSON"):
        load_scene(bad)
    with pytest.raises(SceneError, match="cannot be read"):
        load_scene(tmp_path / "missing.json")


def _scene_file(name, **changes):
    data = json.loads((EXAMPLE.parent / f"{name}.json").read_text())
    for key, value in changes.items():
        section, _, field = key.partition("__")
        data[section][field] = value
    return data


def test_double_pendulum_scene_equals_the_example(tmp_path):
    import importlib.util
    spec = importlib.util.spec_from_file_location("dp", EXAMPLE.parents[1] / "double_pendulum.py")
    dp = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(dp)
    _, ref = dp.double_pendulum("ancf24", 2, 2e-3, 0.3)
    data = _scene_file("double_pendulum", simulation__t_end=0.3)
    for m in data["members"]:
        m["elements"] = 2
    scene = load_scene(data)
    r = simulate(scene.system, scene.t_end, scene.dt_out, sensors=scene.sensors, **scene.options)
    np.testing.assert_allclose(r.history["b_y"], ref.history["b_y"], rtol=0, atol=1e-13)
    assert {"joint_x", "joint_y", "joint_z"} <= set(r.history)


def test_spin_up_scene_equals_the_example_and_reports_the_hub_rotation():
    import importlib.util
    spec = importlib.util.spec_from_file_location("su", EXAMPLE.parents[1] / "spin_up.py")
    su = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(su)
    ref = su.spin_up("ancf24", 2, 5e-3, 4.0, 3.0)
    data = _scene_file("spin_up", simulation__t_end=3.0)
    data["beam"]["elements"] = 2
    data["simulation"]["options"].update(h=5e-3)
    scene = load_scene(data)
    r = simulate(scene.system, scene.t_end, scene.dt_out, sensors=scene.sensors, **scene.options)
    np.testing.assert_allclose(r.history["tip_y"], ref.history["tip_y"], rtol=0, atol=1e-12)
    # the tip section turns with the hub, less its bending slope under the inertia load rho A alpha x:
    # quasi-statically alpha rho A L^4 / (8 EI) (measured within 8 % at 2 elements, t = 3 s)
    hub = scene.system.motions[0].angle
    lag = hub(3.0) - r.history["rotation_z"][-1]
    assert lag == pytest.approx(hub.d2(3.0) * 1.2 * 10.0**4 / (8 * 1.4e4), rel=0.15)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["joints"][0]["b"].update(member=5), r"scene.joints\[0\].b.member: expected a member index in 0..1"),
    (lambda d: d["joints"][0].update(type="prismatic"), r"scene.joints\[0\].type: expected one of"),
    (lambda d: d["joints"][0].update(b={"member": 1, "node": "tip"}), r"scene: spherical joint .* not at the same"),
    (lambda d: d["beam"].update(section={"EA": 1.0}), r"scene.beam: give section properties or"),
    (lambda d: d.pop("members"), r"scene.joints: joints need several members"),
    (lambda d: d["sensors"].append({"type": "reaction", "node": {"s": 1.0}}), r"with several members give"),
])
def test_bad_multibody_scene(edit, message):
    data = _scene_file("double_pendulum")
    edit(data)
    with pytest.raises(SceneError, match=message):
        load_scene(data)


def test_a_clamp_name_missing_on_the_element_is_an_error():
    # ANCF names on a CRBF node would drive only r (a pin, not a clamp): refused, and 'section' fits any element
    from skfem_crbf import BeamModel, Material, straight_beam
    m = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "crbf18", Material(1e6, 0.0, 1.0))
    with pytest.raises(ValueError, match="has no DOF r_y, r_z"):
        m.dofs(0, ["r", "r_y", "r_z"])
    np.testing.assert_array_equal(m.dofs(0, ["r", "section"]), m.dofs(0, ["r", "theta"]))
    a = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.0, 1.0))
    np.testing.assert_array_equal(a.dofs(0, ["r", "section"]), a.dofs(0, ["r", "r_y", "r_z"]))
