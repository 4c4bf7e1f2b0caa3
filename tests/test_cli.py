"""The command line: JSON output and one-line errors."""
import json

import pytest

from skfem_crbf.cli import main


def test_cantilever_json(capsys):
    assert main(["cantilever", "--element", "ancf24", "--elements", "5", "--load", "62500",
                 "--model", "ecm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"element", "elements", "model", "load", "tip_displacement",
                        "newton_iterations", "wall_time_s"}
    assert abs(out["tip_displacement"][1] / -8.0201e-4 - 1) < 2e-5  # Table 2


@pytest.mark.parametrize("argv, code, names", [
    (["cantilever", "--element", "nope"], 2, "'nope'"), (["cantilever", "--elements", "0"], 1, "got 0"),
    (["cantilever", "--load", "nan"], 1, "got nan"), (["cantilever", "--model", "abc"], 2, "'abc'"),
    (["frobnicate"], 2, "'frobnicate'"), (["tables", "--out", "/proc/forbidden/dir"], 2, "/proc/forbidden/dir"),
])
def test_bad_input_is_one_line_error(argv, code, names, cli_error):
    # code 2: the arguments are malformed; 1: the library rejects their values
    assert names in cli_error(argv, code)


def test_run_a_scene_file(tmp_path, capsys):
    # skfem-crbf run writes the scene's sensors (units in the header), its summary with the scene, the frames
    from pathlib import Path
    scene = Path(__file__).parents[1] / "examples" / "scenes" / "double_pendulum.json"
    assert main(["run", str(scene), "--out", str(tmp_path), "--t-end", "0.1", "--quiet"]) == 0
    header = (tmp_path / "history.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],a_x [m]") and "joint_x [N]" in header
    rows = (tmp_path / "history.csv").read_text().splitlines()[1:]
    assert len(rows) == 11 and float(rows[-1].split(",")[0]) == pytest.approx(0.1)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] and summary["scene"]["joints"][0]["type"] == "spherical"
    assert (tmp_path / "frames.pvd").exists()


def test_run_bad_scene_names_the_key(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"beam": {"length": 1.0, "elements": 0}}))
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "scene.beam" in err
