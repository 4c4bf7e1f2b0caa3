"""The pendulum and study commands: files written, columns, one-line errors."""
import csv
import json
import subprocess
import sys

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
    assert len(rows) == 11 and float(rows[-1]["t"]) == pytest.approx(0.1)
    assert {"t", "tip_x", "tip_y", "tip_z", "eps_xx", "eps_xy", "eps_xz", "energy_total"} <= set(rows[0])
    # released from rest under gravity along -y: the tip falls, nothing moves out of plane
    assert float(rows[1]["tip_y"]) < 0 and abs(float(rows[-1]["tip_z"])) < 1e-12
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["steps"] > 0
    assert {"wall_time_s", "steps", "rejected_steps", "force_evaluations"} <= set(summary)
    import pyvista as pv
    reader = pv.get_reader(str(out / "frames.pvd"))
    assert len(reader.time_values) == 6  # samples 0, 2, ..., 10
    assert np.isclose(reader.time_values[-1], 0.1)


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


@pytest.mark.parametrize("argv", [
    ["pendulum", "--out", "/proc/forbidden/dir"], ["pendulum", "--preset", "medium", "--out", "x"],
    ["pendulum", "--elements", "0", "--out", "{tmp}"], ["pendulum", "--t-end", "-1", "--out", "{tmp}"],
    ["pendulum", "--integrator", "rk4", "--out", "{tmp}"],
    ["convergence", "--counts", "ancf25=1", "--out", "{tmp}"],
    ["cpu-times", "--presets", "huge", "--out", "{tmp}"],
])
def test_bad_input_is_one_line_error(argv, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    r = subprocess.run([sys.executable, "-m", "skfem_crbf.cli", *argv], capture_output=True, text=True)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("skfem-crbf: error:")
