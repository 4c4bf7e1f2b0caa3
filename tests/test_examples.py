"""The examples work as a user runs them, and the docs' Python snippets run as printed.

Each example is imported from its file and its ``main([...])`` called with
quick options; the numbers it returns are checked against the paper's
tables, Eq. 27, an independent rigid-bar integration or the files it
wrote.  One example also runs as a script in a fresh process.
"""
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from skfem_crbf.scenes.paper import ANALYTIC_SMALL_TIP
from skfem_crbf.studies.paper_data import static_cells

ROOT = Path(__file__).resolve().parents[1]


def _example(name):
    """The module ``examples/<name>.py``, imported from its file (examples/ is no package)."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _paper(table, element, n):
    return next(c[-1] for c in static_cells(table) if c[1:4] == (element, "ecm", n))


def test_cantilever_static_five_elements():
    rows = _example("cantilever_static").main([])
    assert list(rows) == ["ancf24", "crbf18", "crbf14", "linbeam18", "crbf12"]
    for element, row in rows.items():
        table = "table3" if element in ("linbeam18", "crbf12") else "table2"
        # the paper prints 5 digits; measured agreement 6e-6
        assert abs(row["ours"] / _paper(table, element, row["elements"]) - 1) < 5e-5
        # Timoshenko's tip (Eq. 27): the ECM beams lie 0.28 % (CRBF14) to 0.47 % (ANCF24) from it
        assert abs(row["ours"] / ANALYTIC_SMALL_TIP - 1) < 5e-3


def test_cantilever_static_runs_as_a_script(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "cantilever_static.py"), "--element", "ancf24"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    (row,) = [line.split() for line in r.stdout.splitlines()[1:]]
    assert row[:2] == ["ancf24", "20"]
    assert abs(float(row[2]) / _paper("table2", "ancf24", 20) - 1) < 5e-5  # printed to 7 digits


def test_cantilever_vtk_files(tmp_path):
    pv = pytest.importorskip("pyvista")
    from PIL import Image
    out = _example("cantilever_vtk").main([str(tmp_path / "o")])
    assert out["levels"] == pytest.approx([0.0, 1.25e7, 2.5e7, 3.75e7, 5e7, 6.25e7])
    # the last level is the paper's large load: ANCF/CRBF18 ECM with 10 elements
    # is 0.7 % more flexible than Table 4 (the known CRBF gap, static_tables.py)
    assert abs(out["tips"][-1] / _paper("table4", "crbf18", 10) - 1) < 1e-2
    reader = pv.get_reader(str(out["pvd"]))
    assert reader.time_values == pytest.approx([0.0, 12.5, 25.0, 37.5, 50.0, 62.5])
    final = pv.read(out["vtu"])
    reference = final.points - final.point_data["displacement"]
    i = np.nonzero(np.all(np.abs(reference - [2.0, 0.0, 0.0]) < 1e-12, axis=1))[0]
    assert abs(final.point_data["displacement"][i[0], 1] / out["tips"][-1] - 1) < 1e-12
    with Image.open(out["gif"]) as gif:
        assert gif.n_frames == 6
    assert out["png"].stat().st_size > 10_000


def test_solid_crosscheck_coarse():
    out = _example("solid_crosscheck").main(["--mesh", "8", "2", "1"])
    small, large = out.values()
    assert not small["nonlinear"] and large["nonlinear"]  # St. Venant-Kirchhoff for the large load
    # 8 x 2 x 1 graded mesh: -0.65 % from Eq. 27 and -0.63 % from the beam at the large load;
    # a coarse displacement mesh is stiffer, so both lie below (the study's fine-mesh limits:
    # -0.26 % and -0.27 %, docs/solid.md)
    assert -1e-2 < small["solid"] / ANALYTIC_SMALL_TIP - 1 < 0
    assert -1e-2 < large["solid"] / large["references"]["ANCF24 ECM 40 el."] - 1 < 0


def _rigid_bar_quarter_swing(length, width, g):
    """Time for a rigid bar pinned at one end, released horizontal, to hang vertical.

    Integrates ``k^2 theta'' = g d cos(theta)`` (angle below the horizontal,
    d = L/2, k^2 = L^2/3 + W^2/12 about the pivot) to theta = pi/2, with no
    elliptic integral: an independent check of the example's closed form.
    """
    k2, d = length**2 / 3 + width**2 / 12, length / 2

    def vertical(t, y):
        return y[0] - np.pi / 2
    vertical.terminal = True
    sol = solve_ivp(lambda t, y: [y[1], g * d / k2 * np.cos(y[0])], (0.0, 2.0), [0.0, 0.0],
                    events=vertical, rtol=1e-11, atol=1e-12)
    return float(sol.t_events[0][0])


def test_pendulum_example(tmp_path):
    import csv
    out = _example("pendulum").main(["crbf18", "5", "0.6", str(tmp_path / "p")])
    rigid = _rigid_bar_quarter_swing(1.0, 0.02, 9.81)
    assert abs(out["rigid"] / rigid - 1) < 1e-8
    # a flexible beam whips ahead of the rigid bar but not by much in the first quarter swing
    # (measured: 0.4679 s against 0.4834 s)
    assert 0.8 * rigid < out["t_cross"] < rigid
    # generalized-alpha dissipates a little: measured 1.0e-4 of the gravitational swing
    assert out["energy_drift"] < 1e-3 * out["energy_swing"]
    # the swing is about the rigid bar's: its centre drops L/2 to hanging, m g L/2 =
    # 7200 * 0.02^2 * 9.81 / 2 = 14.126 J (measured 13.96 J: the bent beam never hangs straight)
    assert abs(out["energy_swing"] / 14.126 - 1) < 0.05
    with open(out["history"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == out["samples"] == 61 and float(rows[-1]["t"]) == pytest.approx(0.6)
    assert out["pvd"].exists()


def _snippet(doc, count=1, index=0):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / doc).read_text(), re.S)
    assert len(blocks) == count
    return blocks[index]


def test_getting_started_snippet(tmp_path, monkeypatch, capsys):
    code = _snippet("getting-started.md", 2, 0)
    assert len(code.strip().splitlines()) < 20
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(compile(code, "getting-started.md", "exec"), ns)
    assert abs(ns["u_tip"][1] / _paper("table2", "crbf18", 10) - 1) < 5e-5
    assert "tip deflection" in capsys.readouterr().out
    assert (tmp_path / "cantilever.vtu").is_file() and (tmp_path / "cantilever.png").is_file()


def test_getting_started_pendulum_snippet(capsys):
    ns = {}
    exec(compile(_snippet("getting-started.md", 2, 1), "getting-started.md", "exec"), ns)
    r = ns["result"]
    assert capsys.readouterr().out.split() == [str(r.history["tip_y"][-1]), "m"]
    # released from rest: the tip falls, and kinetic + strain + potential energy stays constant
    # (rho_inf = 0.8 damps only unresolved modes) within 1 % of the potential energy released
    assert np.all(np.diff(r.history["tip_y"]) < 0)
    E, V = r.history["energy_total"], r.history["energy_potential"]
    assert np.ptp(E) <= 0.01 * np.ptp(V) and np.ptp(V) > 0


def test_output_snippet(tmp_path, monkeypatch):
    pytest.importorskip("pyvista")
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(compile(_snippet("output.md"), "output.md", "exec"), ns)
    assert ns["reader"].time_values == pytest.approx([12.5, 25.0, 37.5, 50.0, 62.5])
    # 10 elements x 3 axial cells + 1 stations, 3 x 3 section points
    assert (ns["final"].n_points, ns["final"].n_cells) == (31 * 9, 30 * 4 + 30)
    # the last frame is the large load: ANCF24 ECM, 10 elements, Table 4
    tip = ns["model"].node_position(ns["states"][-1], 10)[1]
    assert abs(tip / _paper("table4", "ancf24", 10) - 1) < 1e-6


def test_tip_mass_pendulum_stiff_limit_is_the_compound_pendulum(tmp_path):
    out = _example("tip_mass_pendulum").main(["--elements", "4", "--stiff", "--t-end", "0.6", "--h", "1e-3",
                                              "--out", str(tmp_path / "o")])
    assert out["distance"] < 1e-4 * 1.0  # issue 13 asks 0.5 % of L; measured 1.2e-5 m
    assert out["energy_drift"] < 1e-3
    header = (tmp_path / "o" / "history.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],tip_x [m]") and "sphere_x [m]" in header


def test_spin_up_follows_the_quasi_static_inertia_load(tmp_path):
    # the first 5 s: the hub's angular acceleration alpha(t) bends the beam like the load rho A alpha x,
    # tip deflection 11 rho A alpha L^5 / (120 EI); the first bending period (1.7 s) is short against the
    # spin-up (15 s), so the run lags and the spin stiffens it only a little (measured 5 % of the peak)
    from skfem_crbf.forces.time_functions import SpinUp
    out = _example("spin_up").main(["--elements", "4", "--h", "5e-3", "--t-end", "5", "--out", str(tmp_path / "o")])
    alpha = np.array([SpinUp(15.0, 4.0).d2(t) for t in out["times"]])
    quasi_static = -11 * 1.2 * alpha * 10.0**5 / (120 * 1.4e4)
    assert np.abs(out["transverse"] - quasi_static).max() < 0.1 * np.abs(quasi_static).max()
    assert (tmp_path / "o" / "history.csv").read_text().startswith("t,tip_transverse,tip_axial")
    # the same with error-controlled steps: the same answer, to a fraction of the tolerance of the check above
    tol = _example("spin_up").main(["--elements", "4", "--step-tol", "1e-7", "--t-end", "5",
                                    "--out", str(tmp_path / "t")])
    assert np.abs(tol["transverse"] - out["transverse"]).max() < 0.01 * np.abs(quasi_static).max()
    assert np.abs(tol["transverse"] - quasi_static).max() < 0.1 * np.abs(quasi_static).max()


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_double_pendulum_conserves_energy_and_holds_its_joint(element, tmp_path):
    out = _example("double_pendulum").main(["--element", element, "--elements", "4", "--out", str(tmp_path)])
    assert out["energy_variation"] < 5e-3  # rho_inf = 1 over 2 s (issue 13: 0.5 %); measured 6e-5
    r = out["result"]
    assert r.history["b_x"].min() < -2.0  # the second member swung past the pivot
