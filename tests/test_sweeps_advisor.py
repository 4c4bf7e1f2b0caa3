"""Sweeps (resumable, local or Dask), the accuracy/cost advisor and mixed meshes."""
import json
import subprocess
import sys
import time

import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, identity_map, crbf18_map, point_load, solve_static
from skfem_crbf.scenes.paper import CANTILEVER, LARGE_LOAD, SMALL_LOAD
from skfem_crbf.studies.cases import case_key
from skfem_crbf.studies.sweep import pending, run_sweep

CASES = [{"preset": "thick", "element": el, "elements": n, "t_end": 0.2, "dt_out": 0.02}
         for el, n in (("ancf24", 2), ("linbeam18", 3), ("crbf12", 2), ("ancf24", 3))]


def test_killed_sweep_restarts_with_only_the_missing_cases(tmp_path):
    cases_file = tmp_path / "cases.json"
    cases_file.write_text(json.dumps(CASES))
    out = tmp_path / "sweep"
    proc = subprocess.Popen([sys.executable, "-m", "skfem_crbf.cli", "sweep", "--cases", str(cases_file),
                             "--out", str(out), "--timed"], stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and \
            len([p for p in out.glob("*.npz") if not p.name.endswith(".tmp.npz")]) < 2:
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    # a half-written (.tmp.npz) file of the killed case never counts as finished
    done = {p.name: p.stat().st_mtime_ns for p in out.glob("*.npz") if not p.name.endswith(".tmp.npz")}
    assert 1 <= len(done) < len(CASES), "kill the sweep half-way"
    missing = pending(CASES, out)
    assert len(missing) == len(CASES) - len(done)
    results = run_sweep(CASES, out, workers=1, progress=False)
    assert all(r["completed"] for r in results)
    for name, mtime in done.items():  # finished cases were not rerun
        assert (out / name).stat().st_mtime_ns == mtime
    assert {f"{case_key(c)}.npz" for c in CASES} <= {p.name for p in out.glob("*.npz")}


def test_dask_local_cluster_gives_the_local_results(tmp_path):
    pytest.importorskip("distributed")
    local = run_sweep(CASES[:2], tmp_path / "local", workers=2, progress=False)
    dask = run_sweep(CASES[:2], tmp_path / "dask", workers=2, dask="local", progress=False)
    for a, b in zip(local, dask):
        assert a["case"] == b["case"]
        for k in ("tip_x", "tip_y", "eps_xx"):
            np.testing.assert_array_equal(a["history"][k], b["history"][k])


def _tip(n, kind, load):
    beam = straight_beam(CANTILEVER["length"], n, CANTILEVER["width"], CANTILEVER["height"])
    mat = Material(CANTILEVER["E"], CANTILEVER["nu"])
    if kind == "mixed":  # ANCF24 nodes near the clamp, where the section deforms; CRBF18 elsewhere
        maps = [identity_map("ancf24") if k < max(2, n // 5) else crbf18_map() for k in range(n + 1)]
        m = BeamModel(beam, "crbf18", mat, "ecm", maps=maps)
    else:
        m = BeamModel(beam, kind, mat, "ecm")
    t = m.beam.nnodes - 1
    r = solve_static(m, point_load(m, t, [0.0, -load, 0.0]), m.clamp(lambda x: np.isclose(x[0], 0.0)))
    return (m.node_position(r.e, t) - m.node_position(m.e0, t))[1]


@pytest.mark.parametrize("load", [SMALL_LOAD, LARGE_LOAD])
def test_mixed_mesh_lies_between_the_pure_ones_and_converges(load):
    mixed = []
    for n in (5, 10, 20, 40):
        a, b, c = _tip(n, "ancf24", load), _tip(n, "mixed", load), _tip(n, "crbf18", load)
        assert min(a, c) - 1e-12 <= b <= max(a, c) + 1e-12
        mixed.append(b)
    steps = np.abs(np.diff(mixed))
    assert steps[1] < steps[0] and steps[2] < steps[1]  # Cauchy sequence: it converges
    if load == SMALL_LOAD:  # in the linear range the section deformation does not matter
        assert abs(mixed[-1] / _tip(40, "ancf24", load) - 1) < 1e-5


def test_advisor_recommendation_meets_the_tolerance(capsys):
    from skfem_crbf.cli import main
    from skfem_crbf.scenes.paper import solve_cantilever
    from skfem_crbf.studies.paper_data import static_cells
    assert main(["advise", "--scene", "cantilever-large", "--tol", "0.005", "--verify", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"element", "elements", "integrator", "predicted_error", "predicted_time_s", "probe_time_s",
            "verified_error", "verified_time_s"} <= set(out)
    assert out["verified_error"] <= 0.005
    # independently: the recommended beam against the paper's finest ANCF24 GCM cell (Table 4, 80
    # elements; the advisor's own reference is our 80-element ANCF24, not the paper)
    paper = next(c[-1] for c in static_cells("table4") if c[1:4] == ("ancf24", "gcm", 80))
    tip = solve_cantilever(out["element"], out["elements"], LARGE_LOAD, "gcm")["tip_displacement"][1]
    error = abs(tip / paper - 1)
    assert error <= 0.005
    # and the error model is honest: its prediction within a factor 1.5 of that error
    # (measured: ANCF24 with 9 elements, predicted 3.4e-3, actual 3.8e-3)
    assert error / 1.5 <= out["predicted_error"] <= 1.5 * error


@pytest.mark.parametrize("argv, code, names", [
    (["advise", "--scene", "nope"], 1, "'nope'"), (["advise", "--scene", "cantilever-small", "--tol", "2"], 1, "got 2"),
    (["sweep", "--cases", "/nonexistent.json", "--out", "{tmp}"], 2, "/nonexistent.json"),
])
def test_bad_advise_and_sweep_input_is_one_line_error(argv, code, names, tmp_path, cli_error):
    assert names in cli_error([a.replace("{tmp}", str(tmp_path)) for a in argv], code)
