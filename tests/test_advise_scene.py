"""The advisor on scene files (issue 13, item 7): any scene of `skfem-crbf run`, any sensor column."""
import copy
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from skfem_crbf.cli import main
from skfem_crbf.elements.registry import ELEMENTS, element_spec
from skfem_crbf.scenes.scene_file import load_scene
from skfem_crbf.solvers.dynamic import simulate
from skfem_crbf.studies.advisor import advise
from skfem_crbf.studies.advisor_scene import prepare

SCENES = Path(__file__).resolve().parents[1] / "examples" / "scenes"
T_END = 0.3  # s: the first swing of the tip-mass pendulum; the probes take about 0.1-0.3 s each


def _scene(name: str, t_end: float = T_END) -> dict:
    data = json.loads((SCENES / name).read_text())
    data["simulation"]["t_end"] = t_end
    return data


def _history(data: dict, element: str, n: int, integration: str, columns) -> np.ndarray:
    """The columns of one run, built and run here as `skfem-crbf run` does (not through the advisor)."""
    d = copy.deepcopy(data)
    d["beam"].update(element=element, elements=n, integration=integration)
    if not element_spec(element).has_rotation:
        d["beam"].pop("rotation", None)
    s = load_scene(d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(s.system, s.t_end, s.dt_out, s.integrator, sensors=s.sensors, **s.options)
    return np.column_stack([r.history[c] for c in columns])


def _nrmse(x, ref) -> float:
    """RMS length of the error vector over the largest column range (one column: the usual NRMSE)."""
    return float(np.sqrt(np.mean(np.sum((x - ref) ** 2, axis=1))) / np.ptp(ref, axis=0).max())


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("advise-scene")


def test_advice_on_a_scene_file_meets_the_tolerance(cache):
    """Tip-mass pendulum, tip position to 0.1 %: ANCF24 on 3 elements misses it (about 0.6 %), so the
    mesh has to come from the error model; checked against a 108-element ANCF24 run made here."""
    data, tol = _scene("tip_mass_pendulum.json"), 1e-3
    adv = advise(data, "tip", tol, verify=True, cache_dir=cache)
    assert adv.quantity == "tip" and adv.reference == "ancf24" and adv.mesh == [adv.elements]
    cols = ("tip_x", "tip_y", "tip_z")
    ref = _history(data, "ancf24", 108, "full", cols)
    err = _nrmse(_history(data, adv.element, adv.elements, adv.integration, cols), ref)
    assert err <= tol
    # the advisor's own check (54 elements, the reference's 3 x 18) agrees with this one to the
    # reference's error: 54 against 108 ANCF24 elements differ by about 2e-4 here
    assert adv.verified_error == pytest.approx(err, abs=3e-4)
    coarse = _nrmse(_history(data, "ancf24", 3, "full", cols), ref)
    assert coarse > tol  # so the tolerance asks for a mesh, not for any mesh at all


def test_unknown_quantity_is_a_one_line_error_listing_the_columns(tmp_path, capsys):
    data = _scene("tip_mass_pendulum.json")
    with pytest.raises(ValueError, match="records tip_x, tip_y, tip_z, sphere_x") as info:
        advise(data, "tipx", 0.01, cache_dir=tmp_path)
    assert "\n" not in str(info.value) and "energy_total" in str(info.value)
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(data))
    assert main(["advise", "--scene", str(path), "--quantity", "tip_w", "--cache", str(tmp_path)]) == 1
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("skfem-crbf: error: quantity 'tip_w'") and "sphere_z" in err[0]
    # a prefix means all of a sensor's columns, an exact name one column
    assert prepare(data, "sphere").columns == ("sphere_x", "sphere_y", "sphere_z")
    assert prepare(data, "tip_y").columns == ("tip_y",)
    # z of a motion in the x-y plane (gravity along -y, beam along x) is zero by symmetry: round-off only
    with pytest.raises(ValueError, match="does not move in the reference run"):
        advise(data, "tip_z", 0.01, cache_dir=tmp_path, t_end=0.05, integration="full", element_types=("ancf24",))
    with pytest.raises(ValueError, match="t_end applies to scene files only"):
        advise("pendulum-thin", "tip", 0.01, t_end=0.5)


def test_revolute_joint_skips_the_elements_without_euler_angles(cache):
    """Double pendulum with a revolute joint between its members, on CRBF18 nodes (Euler angles)."""
    data = _scene("double_pendulum.json")
    data["joints"][0]["type"] = "revolute"
    data["beam"]["element"] = "crbf18"
    adv = advise(data, "b", 0.01, verify=True, cache_dir=cache, integration="full")
    skipped = {s["element"]: s["reason"] for s in adv.skipped if s["reason"].startswith("cannot run")}
    # independently: the element types whose scene cannot be built
    cannot = set()
    for el in ELEMENTS:
        d = copy.deepcopy(data)
        d["beam"]["element"] = el
        try:
            load_scene(d)
        except ValueError:
            cannot.add(el)
    assert cannot == set(skipped) == {"ancf24", "linbeam18"}
    assert all("revolute joint" in why for why in skipped.values())
    assert adv.element not in cannot and adv.reference == "crbf18"  # the first element that runs it
    assert adv.mesh == [adv.elements, adv.elements]  # both members refined together
    assert adv.verified_error <= 0.01


def test_node_indices_stay_at_their_arc_length_on_every_probe_mesh():
    """An index names a point of the scene's own mesh: node 12 of 16 is s = 0.75 on a 1 m beam."""
    data = _scene("tip_mass_pendulum.json")
    data["bodies"][0]["node"] = 12
    data["simulation"].update(t_end=0.01, dt_out=0.01)
    p = prepare(data, "sphere")
    assert p.data["bodies"][0]["node"] == {"s": 0.75} and p.valid(6) == 8  # 6 elements have no node at 0.75
    s = load_scene(p.scene("crbf18", 8, "full"))
    r = simulate(s.system, s.t_end, s.dt_out, s.integrator, sensors=s.sensors, **s.options)
    assert r.history["sphere_x"][0] == pytest.approx(0.75, abs=1e-12)


def test_cli_advises_a_scene_file_end_to_end(cache, tmp_path, capsys):
    path = tmp_path / "pendulum.json"
    path.write_text((SCENES / "tip_mass_pendulum.json").read_text())  # t_end 2 s, shortened by --t-end
    argv = ["advise", "--scene", str(path), "--quantity", "tip", "--tol", "0.001", "--t-end", str(T_END),
            "--cache", str(cache)]
    assert main(argv + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert f"use {element_spec(out['element']).display_name} with {out['elements']} elements, " \
           f"{out['integration']} integration (genalpha)" in text
    # the same probes (cached, with their timings) give the same pick through the Python API
    adv = advise(_scene("tip_mass_pendulum.json"), "tip", 0.001, cache_dir=cache)
    assert (adv.element, adv.elements, adv.integration) == (out["element"], out["elements"], out["integration"])
