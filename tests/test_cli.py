"""The command line: JSON output and one-line errors."""
import json
import subprocess
import sys

import pytest

from skfem_crbf.cli import main


def test_cantilever_json(capsys):
    assert main(["cantilever", "--element", "ancf24", "--elements", "5", "--load", "62500",
                 "--model", "ecm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"element", "elements", "model", "load", "tip_displacement",
                        "newton_iterations", "wall_time_s"}
    assert abs(out["tip_displacement"][1] / -8.0201e-4 - 1) < 2e-5  # Table 2


@pytest.mark.parametrize("argv", [
    ["cantilever", "--element", "nope"], ["cantilever", "--elements", "0"],
    ["cantilever", "--load", "nan"], ["cantilever", "--model", "abc"], ["frobnicate"],
    ["tables", "--out", "/proc/forbidden/dir"],
])
def test_bad_input_is_one_line_error(argv):
    r = subprocess.run([sys.executable, "-m", "skfem_crbf.cli", *argv], capture_output=True, text=True)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("skfem-crbf: error:")
