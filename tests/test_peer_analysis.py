"""The equal-accuracy logic of benchmarks.exudyn_peer on synthetic runs (no Exudyn, no timing).

Every expected number is worked out by hand from the runs below.
"""
import importlib.util
from pathlib import Path

import pytest

# benchmarks/ is not an installed package: load the module from its file (it imports only skfem_crbf and numpy)
_spec = importlib.util.spec_from_file_location(
    "peer_analysis", Path(__file__).resolve().parents[1] / "benchmarks" / "peer_analysis.py")
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
Stream, equal_accuracy, screen, step_streams, winner_text = (
    _mod.Stream, _mod.equal_accuracy, _mod.screen, _mod.step_streams, _mod.winner_text)


def run(code, element, n, time_s, error, h=5e-3, model=None, integration=None):
    return {"code": code, "element": element, "elements": n, "h": h, "model": model, "integration": integration,
            "time_s": time_s, "completed": True, "errors": {"own": error}}


def ours(element, n, time_s, error, integration="full", model="gcm", h=5e-3):
    return run("ours", element, n, time_s, error, h, model, integration)


RUNS = [
    run("exudyn", "ge3d", 8, 1.0, 0.005), run("exudyn", "ge3d", 16, 2.0, 0.0005),
    run("exudyn", "cable3d", 4, 0.2, 0.02),  # never below 1 %: no ratio
    run("exudyn", "ge2d", 8, 0.1, 0.008), run("exudyn", "ge2d", 16, 0.3, 0.0008),
    run("exudyn", "cable2d", 4, 0.05, 0.009), run("exudyn", "cable2d", 8, 0.08, 0.0009),
    ours("ancf24", 10, 0.5, 0.006), ours("ancf24", 20, 1.2, 0.0009, h=2e-3),
    ours("ancf24", 5, 0.3, 0.004, "selective"),
    ours("linbeam18", 15, 0.25, 0.012, "selective", h=2e-3),  # the advisor's pick: above 1 %
    ours("linbeam18", 30, 0.4, 0.003, "selective"),
]
PICKS = [{"threshold": 1e-2, "model": "gcm", "job": ["ours", "linbeam18", 15, 2e-3, "gcm", "selective"]}]


@pytest.fixture(scope="module")
def table():
    return equal_accuracy(RUNS, PICKS)


def test_best_of_ours_and_its_ratios(table):
    one, tenth = table
    assert one["best"]["label"] == "ancf24 GCM selective n=5, h 5 ms"
    # 0.3 s over ge3d 1.0 s, ge2d 0.1 s, cable2d 0.05 s; cable3d has no run below 1 %
    expected = {"ge3d": 0.3, "cable3d": None, "ge2d": 3.0, "cable2d": 6.0}
    for kind, v in expected.items():
        assert one["best_ratios"][kind] == (None if v is None else pytest.approx(v, rel=1e-12))
    # 0.1 %: only ancf24 full n=20 (1.2 s) of ours; ge3d 2.0 s, ge2d 0.3 s, cable2d 0.08 s
    assert tenth["best"]["label"] == "ancf24 GCM full n=20, h 2 ms"
    assert tenth["best_ratios"]["ge3d"] == pytest.approx(0.6, rel=1e-12)
    assert tenth["best_ratios"]["ge2d"] == pytest.approx(4.0, rel=1e-12)
    assert tenth["best_ratios"]["cable2d"] == pytest.approx(15.0, rel=1e-12)


def test_every_configuration_has_its_cheapest_run_or_its_closest(table):
    one, tenth = table
    rows = {c["configuration"]: c for c in one["configurations"]}
    assert list(rows) == ["ancf24 GCM full", "ancf24 GCM selective", "linbeam18 GCM selective"]
    assert rows["ancf24 GCM full"]["run"]["label"] == "ancf24 GCM full n=10, h 5 ms"
    assert rows["ancf24 GCM full"]["ratios"]["ge3d"] == pytest.approx(0.5, rel=1e-12)
    # linbeam18: n=30 (0.4 s) is below 1 %, the cheaper n=15 is not
    assert rows["linbeam18 GCM selective"]["run"]["time_s"] == 0.4
    tenth_rows = {c["configuration"]: c for c in tenth["configurations"]}
    assert tenth_rows["ancf24 GCM selective"]["run"] is None
    assert tenth_rows["ancf24 GCM selective"]["closest"]["error"] == 0.004


def test_advisor_pick_that_missed_is_reported(table):
    (pick,) = table[0]["advisor"]
    assert not pick["met"] and pick["run"]["error"] == 0.012
    assert pick["ratios"]["ge3d"] == pytest.approx(0.25, rel=1e-12)
    assert table[1]["advisor"] == []


def test_winner_sentence_states_targets_and_sides(table):
    text = winner_text("thin pendulum", table[0])
    assert "`ancf24 GCM selective n=5, h 5 ms` wins" in text
    assert "ge3d 0.30x (target 1x: met)" in text and "ge2d 3.00x (target 2x: not met)" in text
    assert "no cable3d run below the threshold" in text
    assert "ahead of ge3d; behind ge2d, cable2d" in text
    assert "missed the tolerance" in text and "0.83x the winner's time" in text  # 0.25 / 0.3
    # the next configuration below 1 %: linbeam18 selective n=30, 0.4 s / 0.3 s
    assert "the next configuration, `linbeam18 GCM selective n=30, h 5 ms`, takes 1.33x its time" in text


def test_stream_stops_below_the_smallest_threshold_and_at_a_floor():
    s = Stream(("ours", "ancf24", 5e-3, "gcm", "full"), (4, 8, 16, 32))
    for e in (0.05, 0.008, 0.0009):
        assert s.ready()
        s.record(e)
    assert s.done and s.first_below == 8  # 16 is below 0.1 %: 32 cannot be the cheapest
    floor = Stream(("ours", "ancf24", 5e-3, "gcm", "full"), (2, 4, 8, 16, 32))
    # below 1 % at 4; 0.0045 > 0.8 * 0.005 and 0.0044 > 0.8 * 0.0045: two stalls, 32 is not run
    for e in (0.02, 0.005, 0.0045, 0.0044):
        floor.record(e)
    assert floor.done and len(floor.errors) == 4


def test_finer_step_starts_where_the_coarser_one_came_below_the_largest_threshold():
    errors = {(10e-3, 2): 0.03, (10e-3, 4): 0.006, (10e-3, 8): 0.0008,
              (5e-3, 4): 0.005, (5e-3, 8): 0.0007}
    streams = step_streams("ours", "ancf24", "gcm", "full", (2, 4, 8), [5e-3, 10e-3])
    solve = lambda job: {"code": job[0], "element": job[1], "elements": job[2], "h": job[3], "model": job[4],
                         "integration": job[5], "time_s": 1.0}
    order, _ = screen(streams, solve, lambda r: errors[(r["h"], r["elements"])])
    # the 5 ms stream never runs the 2-element mesh, which is above 1 % at 10 ms
    assert [(j[3], j[2]) for j in order] == [(10e-3, 2), (10e-3, 4), (10e-3, 8), (5e-3, 4), (5e-3, 8)]


def test_setup_included_comparison_chooses_again_on_the_total_time():
    # solve only: ours A (1.0 s) beats B (2.0 s) and takes 1.0 / 1.5 of ge3d; with the set-up added
    # A costs 1 + 5 = 6 s and B 2 + 1 = 3 s, so B wins and takes 3 / (1.5 + 0.5) = 1.5x
    runs = [run("exudyn", "ge3d", 8, 1.5, 0.005), ours("ancf24", 10, 1.0, 0.004), ours("ancf24", 5, 2.0, 0.006),
            run("exudyn", "cable3d", 4, 0.1, 0.004)]  # no set-up time: left out of the set-up comparison
    for r, setup in zip(runs, (0.5, 5.0, 1.0, None)):
        if setup is not None:
            r["setup_s"] = setup
    solve_only = equal_accuracy(runs, thresholds=(1e-2,))[0]
    assert solve_only["best"]["time_s"] == 1.0 and solve_only["best_ratios"]["ge3d"] == pytest.approx(1.0 / 1.5)
    total = equal_accuracy(_mod.with_setup(runs), thresholds=(1e-2,))[0]
    assert total["best"]["job"][2] == 5 and total["best"]["time_s"] == 3.0
    assert total["best_ratios"]["ge3d"] == pytest.approx(1.5)
    assert total["exudyn"]["cable3d"] is None
    assert runs[1]["time_s"] == 1.0  # the runs themselves are not changed


def test_sweeps_keep_the_best_setup_time_of_the_timed_solves():
    timings = iter([(0.3, 0.02), (0.2, 0.05), (0.4, 0.01)])

    def solve(job):
        t, s = next(timings)
        return {**ours("ancf24", 5, t, 0.01), "setup_s": s}
    job = ("ours", "ancf24", 5, None, "gcm", "full")
    r, = _mod.sweeps([job], {job: solve(job)}, solve, 3, True)
    assert r["time_s"] == 0.2 and r["setup_s"] == 0.01 and r["repeats"] == 3
