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


#: two quick cases, then two that take a second or more: the kill after two files lands during the third
#: (with four quick ones a fast machine finished the sweep between two polls)
KILL_CASES = CASES[:2] + [{**c, "elements": 8, "t_end": 1.0} for c in CASES[2:]]


def test_killed_sweep_restarts_with_only_the_missing_cases(tmp_path):
    cases_file = tmp_path / "cases.json"
    cases_file.write_text(json.dumps(KILL_CASES))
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
    assert 1 <= len(done) < len(KILL_CASES), "kill the sweep half-way"
    missing = pending(KILL_CASES, out)
    assert len(missing) == len(KILL_CASES) - len(done)
    results = run_sweep(KILL_CASES, out, workers=1, progress=False)
    assert all(r["completed"] for r in results)
    for name, mtime in done.items():  # finished cases were not rerun
        assert (out / name).stat().st_mtime_ns == mtime
    assert {f"{case_key(c)}.npz" for c in KILL_CASES} <= {p.name for p in out.glob("*.npz")}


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
    assert {"element", "elements", "integration", "integrator", "predicted_error", "predicted_time_s",
            "probe_time_s", "verified_error", "verified_time_s"} <= set(out)
    assert out["verified_error"] <= 0.005
    # independently: the recommended beam against the paper's finest ANCF24 GCM cell (Table 4, 80
    # elements; the advisor's own reference is our 80-element ANCF24, not the paper)
    paper = next(c[-1] for c in static_cells("table4") if c[1:4] == ("ancf24", "gcm", 80))
    tip = solve_cantilever(out["element"], out["elements"], LARGE_LOAD, "gcm",
                           integration=out["integration"])["tip_displacement"][1]
    error = abs(tip / paper - 1)
    assert error <= 0.005
    # and the error model is honest: its prediction within a factor 1.5 of that error
    # (measured: ANCF24 with 9 elements, predicted 3.4e-3, actual 3.8e-3)
    assert error / 1.5 <= out["predicted_error"] <= 1.5 * error


def test_selective_option_lets_the_advisor_use_a_locking_element(tmp_path):
    """Thin pendulum, LINBEAM18 only: with full rules it locks (no mesh within 200 elements reaches 1 %
    on the probes' trend; docs/locking.md: 95 elements with the ECM), with selective rules a coarse mesh does."""
    from skfem_crbf.scenes.paper import run_pendulum
    from skfem_crbf.studies.advisor import advise
    from skfem_crbf.studies.cases import nrmse, run_case
    from skfem_crbf.studies.dynamics import REFERENCE
    cache = tmp_path / "advise"
    both = advise("pendulum-thin", "tip", 0.01, verify=True, cache_dir=cache, element_types=("linbeam18",))
    assert (both.element, both.integration) == ("linbeam18", "selective") and both.elements <= 40
    assert {(r["element"], r["integration"]) for r in both.probes} == {
        ("linbeam18", "full"), ("linbeam18", "selective"), ("ancf24", "full")}  # ANCF24: the reference's probes
    with pytest.raises(RuntimeError, match="no element type reaches 0.01"):
        advise("pendulum-thin", "tip", 0.01, cache_dir=cache, element_types=("linbeam18",), integration="full")
    # independently: the advised mesh with each option against the converged ANCF24 (55 elements, 2 ms)
    ref = run_case({**REFERENCE, "preset": "thin"}, cache)["history"]["tip_x"]
    err = {integ: nrmse(run_pendulum("linbeam18", both.elements, "thin", model_options={"integration": integ},
                                     rotation_warning=False)[1].history["tip_x"], ref)
           for integ in ("full", "selective")}
    assert err["selective"] <= 0.01 and err["full"] > 0.03  # locked: about 8 % (docs/locking.md, ECM)
    assert both.verified_error == pytest.approx(err["selective"], rel=1e-9)
    # the error model is honest to a factor 3 (predicted 6.9e-3 with a safety factor 0.7; measured 3.3e-3)
    assert err["selective"] / 3 <= both.predicted_error <= 3 * err["selective"]


@pytest.mark.parametrize("integration, probed", [("full", {"full"}), ("selective", {"selective"})])
def test_advise_integration_option_restricts_what_is_probed_and_picked(integration, probed, tmp_path, capsys):
    from skfem_crbf.cli import main
    from skfem_crbf.studies.advisor import advise
    chart = tmp_path / "advice.png"
    assert main(["advise", "--scene", "cantilever-large", "--tol", "0.005", "--integration", integration,
                 "--chart", str(chart), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["integration"] == integration and out["runner_up"]["integration"] == integration
    assert chart.stat().st_size > 10_000
    adv = advise("cantilever-large", "tip", 0.005, integration=integration)
    # the other option is probed only for the reference (ANCF24, full), and never picked
    assert {r["integration"] for r in adv.probes if r["element"] != "ancf24"} == probed
    assert {c["integration"] for c in adv.candidates} == probed
    assert main(["advise", "--scene", "cantilever-large", "--tol", "0.005", "--integration", integration]) == 0
    assert f"{integration} integration (newton)" in capsys.readouterr().out


def test_selective_probes_skip_what_cannot_win_and_keep_to_the_budget():
    from skfem_crbf.studies.advisor import PRUNE_MARGIN, _probe_selective
    # full-rule timings t = a + b n: ANCF24 a = 0.4, b = 0.1 (one element 0.5 s); CRBF18 a = 2.4 (2.5 s)
    full = {el: [(n, 0.0, a + 0.1 * n) for n in (6, 12, 18)] for el, a in (("ancf24", 0.4), ("crbf18", 2.4))}
    configs = [(el, i) for el in full for i in ("full", "selective")]
    best = 1.2  # a full candidate's predicted time: CRBF18 (2.5 s) > 1.5 x 1.2, ANCF24 (0.5 s) is not
    assert 0.5 < PRUNE_MARGIN * best < 2.5
    probed = []

    def probe(el, integ):
        probed.append((el, integ))
        return [(n, 0.0, 0.4 + 0.1 * n) for n in (6, 12, 18)]

    probes, candidates = {(el, "full"): pr for el, pr in full.items()}, [{"predicted_time_s": best}]
    skipped = _probe_selective("dynamic", configs, probes, candidates, probe, 100.0, lambda *a: {"predicted_time_s": 0.9})
    assert probed == [("ancf24", "selective")] and len(candidates) == 2
    assert skipped == [{"element": "crbf18", "integration": "selective", "reason": "cannot be cheaper"}]
    # a budget below the ANCF24 selective probes' predicted cost (3 x 0.4 + 0.1 x 36 = 4.8 s) skips them too
    probes, candidates, probed[:] = {(el, "full"): pr for el, pr in full.items()}, [{"predicted_time_s": best}], []
    skipped = _probe_selective("dynamic", configs, probes, candidates, probe, 4.7, lambda *a: None)
    assert probed == [] and [s["reason"] for s in skipped] == ["probe budget", "cannot be cheaper"]


def test_advisor_chart_tick_labels_do_not_overlap():
    from skfem_crbf.output.charts import pyplot
    from skfem_crbf.studies.advisor import _readable_log_axis
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    x, y = [1.7e-3, 4e-3, 1e-2, 6e-2], [0.45, 0.6, 1.1, 2.3]  # about 1.5 and 0.7 decades
    ax.loglog(x, y, "o-")
    _readable_log_axis(ax.xaxis, x)
    _readable_log_axis(ax.yaxis, y)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        boxes = [t.get_window_extent(renderer) for t in axis.get_majorticklabels() + axis.get_minorticklabels()
                 if t.get_text() and t.get_visible() and lim[0] <= t.get_position()[axis is ax.yaxis] <= lim[1]]
        assert len(boxes) >= 3, "at least three labelled ticks"
        assert not any(a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:])
    plt.close(fig)


@pytest.mark.parametrize("argv, code, names", [
    (["advise", "--scene", "nope"], 1, "'nope'"), (["advise", "--scene", "cantilever-small", "--tol", "2"], 1, "got 2"),
    (["advise", "--scene", "cantilever-small", "--integration", "some"], 2, "'some'"),
    (["sweep", "--cases", "/nonexistent.json", "--out", "{tmp}"], 2, "/nonexistent.json"),
])
def test_bad_advise_and_sweep_input_is_one_line_error(argv, code, names, tmp_path, cli_error):
    assert names in cli_error([a.replace("{tmp}", str(tmp_path)) for a in argv], code)
