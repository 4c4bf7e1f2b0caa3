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
