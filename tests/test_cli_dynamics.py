"""The pendulum and study commands: files written, columns, one-line errors."""
import csv
import json

import numpy as np
import pytest

from skfem_crbf.cli import main


def test_pendulum_writes_history_summary_and_frames(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["pendulum", "--element", "crbf12", "--elements", "3", "--t-end", "0.1",
                 "--out", str(out), "--quiet", "--frame-every", "2", "--png"]) == 0
    assert (out / "pendulum.png").stat().st_size > 10_000
    with open(out / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 11 and float(rows[-1]["t [s]"]) == pytest.approx(0.1)
    assert {"t [s]", "tip_x [m]", "tip_y [m]", "tip_z [m]", "eps_xx [-]", "eps_xy [-]", "eps_xz [-]",
            "energy_total [J]"} <= set(rows[0])
    # released from rest under gravity along -y: the tip falls, nothing moves out of plane
    assert float(rows[1]["tip_y [m]"]) < 0 and abs(float(rows[-1]["tip_z [m]"])) < 1e-12
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["steps"] > 0
    assert {"wall_time_s", "steps", "rejected_steps", "force_evaluations"} <= set(summary)
    assert summary["units"]["tip_x"] == "m" and summary["force_evaluations"] > 0
    import pyvista as pv
    reader = pv.get_reader(str(out / "frames.pvd"))
    assert len(reader.time_values) == 6  # samples 0, 2, ..., 10
    assert np.isclose(reader.time_values[-1], 0.1)


def test_pendulum_default_mesh_meets_one_percent_without_a_rotation_warning(tmp_path, capsys):
    from skfem_crbf.studies.cases import nrmse, run_case
    from skfem_crbf.studies.dynamics import REFERENCE
    out = tmp_path / "run"
    assert main(["pendulum", "--out", str(out), "--quiet", "--no-vtk"]) == 0  # thin, ANCF24, 2 s
    assert "warning" not in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["element"] == "ancf24" and summary["max_element_rotation_deg"] < 30
    with open(out / "history.csv") as fh:
        tip_x = np.array([float(r["tip_x [m]"]) for r in csv.DictReader(fh)])
    # against the converged ANCF24 (55 elements, 2 ms): the default mesh is within 1 % NRMSE of tip X
    # (the former default, 5 elements, was about 5 %)
    ref = run_case({**REFERENCE, "preset": "thin"}, tmp_path / "ref")["history"]["tip_x"]
    assert nrmse(tip_x, ref) <= 0.01


def test_convergence_command_writes_tables_and_charts(tmp_path):
    out = tmp_path / "conv"
    assert main(["convergence", "--preset", "thick", "--counts", "ancf24=1,2", "crbf12=2",
                 "--t-end", "0.1", "--out", str(out)]) == 0
    with open(out / "convergence_thick.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 and all(r["completed"] == "True" for r in rows)
    for name in ("convergence_thick_tip_x.png", "history_thick_eps_xx.png", "speed_accuracy_thick.png"):
        assert (out / name).stat().st_size > 10_000
    # second run only reads the cached cases
    n_cases = len(list((out / "cases").glob("*.npz")))
    assert main(["convergence", "--preset", "thick", "--counts", "ancf24=1,2", "crbf12=2",
                 "--t-end", "0.1", "--out", str(out)]) == 0
    assert len(list((out / "cases").glob("*.npz"))) == n_cases


def test_convergence_tolerance_series(tmp_path):
    # one more series per --step-tol: the same meshes with error-controlled steps, in the CSV and the charts
    out = tmp_path / "conv"
    assert main(["convergence", "--preset", "thick", "--counts", "ancf24=1,2", "--step-tol", "1e-6",
                 "--t-end", "0.2", "--out", str(out)]) == 0
    with open(out / "convergence_thick.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["elements"], r["series"]) for r in rows] == [
        ("1", "genalpha"), ("1", "genalpha, step_tol 1e-06"), ("2", "genalpha"), ("2", "genalpha, step_tol 1e-06")]
    assert all(r["completed"] == "True" for r in rows)
    fixed, controlled = rows[0::2], rows[1::2]
    assert all(int(r["steps"]) == 100 for r in fixed)  # 0.2 s of 2 ms steps
    for a, b in zip(controlled, fixed):
        assert int(a["steps"]) != int(b["steps"])  # the tolerance chose its own steps
        # on these coarse meshes the mesh error (NRMSE 1e-3 to 1e-1) dwarfs the time error of either series: the
        # controlled steps must reach the fixed steps' error to within 10 %
        assert float(a["nrmse_tip_x"]) == pytest.approx(float(b["nrmse_tip_x"]), rel=0.1)
    assert (out / "speed_accuracy_thick.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, code, names", [
    (["pendulum", "--out", "/proc/forbidden/dir"], 2, "/proc/forbidden/dir"),
    (["pendulum", "--preset", "medium", "--out", "{tmp}"], 2, "'medium'"),
    (["pendulum", "--elements", "0", "--out", "{tmp}"], 1, "got 0"),
    (["pendulum", "--t-end", "-1", "--out", "{tmp}"], 1, "got -1"),
    (["pendulum", "--integrator", "rk4", "--out", "{tmp}"], 2, "'rk4'"),
    (["convergence", "--counts", "ancf25=1", "--out", "{tmp}"], 2, "'ancf25=1'"),
    (["cpu-times", "--presets", "huge", "--out", "{tmp}"], 2, "'huge'"),
    (["convergence", "--counts", "ancf24=1", "--step-tol", "0.5", "--out", "{tmp}"], 1, "--step-tol"),
])
def test_bad_input_is_one_line_error(argv, code, names, tmp_path, cli_error):
    # code 2: the arguments are malformed; 1: the library rejects their values
    assert names in cli_error([a.replace("{tmp}", str(tmp_path)) for a in argv], code)
