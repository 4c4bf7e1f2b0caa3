"""The examples run as written, and the docs' Python snippets run as printed.

Each example is started as a script in a fresh process (``python
examples/x.py``) in a temporary folder; its printed numbers are checked
against the paper's tables, Eq. 27 or the files it wrote.
"""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skfem_crbf.studies.paper_data import static_cells

ROOT = Path(__file__).resolve().parents[1]


def _run(script, *args, cwd):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / script), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def _paper(table, element, n):
    return next(c[-1] for c in static_cells(table) if c[1:4] == (element, "ecm", n))


def test_cantilever_static_five_elements(tmp_path):
    out = _run("cantilever_static.py", cwd=tmp_path)
    rows = [line.split() for line in out.splitlines()[1:]]
    assert [r[0] for r in rows] == ["ancf24", "crbf18", "crbf14", "linbeam18", "crbf12"]
    for element, n, ours, _, _ in rows:
        table = "table3" if element in ("linbeam18", "crbf12") else "table2"
        # the paper prints 5 digits; measured agreement 6e-6
        assert abs(float(ours) / _paper(table, element, int(n)) - 1) < 5e-5


def test_cantilever_vtk_files(tmp_path):
    pv = pytest.importorskip("pyvista")
    from PIL import Image
    out = _run("cantilever_vtk.py", tmp_path / "o", cwd=tmp_path)
    tips = [float(v) for v in re.findall(r"tip u_y = +(\S+) m", out)]
    assert len(tips) == 5
    # the last level is the paper's large load: ANCF/CRBF18 ECM with 10 elements
    # is 0.7 % more flexible than Table 4 (the known CRBF gap, static_tables.py)
    assert abs(tips[-1] / _paper("table4", "crbf18", 10) - 1) < 1e-2
    reader = pv.get_reader(str(tmp_path / "o" / "loading.pvd"))
    assert reader.time_values == pytest.approx([0.0, 12.5, 25.0, 37.5, 50.0, 62.5])
    final = pv.read(tmp_path / "o" / "cantilever.vtu")
    reference = final.points - final.point_data["displacement"]
    i = np.nonzero(np.all(np.abs(reference - [2.0, 0.0, 0.0]) < 1e-12, axis=1))[0]
    assert abs(final.point_data["displacement"][i[0], 1] - tips[-1]) < 1e-5  # printed to 5 decimals
    with Image.open(tmp_path / "o" / "loading.gif") as gif:
        assert gif.n_frames == 6
    assert (tmp_path / "o" / "cantilever.png").stat().st_size > 10_000


def test_solid_crosscheck_coarse(tmp_path):
    out = _run("solid_crosscheck.py", cwd=tmp_path)
    ratios = {m.group(1).strip(): float(m.group(2)) / 100
              for m in re.finditer(r"^ +(.+?) +\S+ m +solid / it - 1 = ([+-][\d.]+)%", out, re.M)}
    # 16 x 4 x 2 graded mesh: -0.37 % from Eq. 27 and -0.38 % from the beam at the large load
    # (the study's fine-mesh limits: -0.26 % and -0.27 %, docs/solid.md)
    assert abs(ratios["analytic Eq. 27"]) < 5e-3
    assert abs(ratios["ANCF24 ECM 40 el."]) < 1e-2
    assert "St. Venant-Kirchhoff" in out


def _snippet(doc):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / doc).read_text(), re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_getting_started_snippet(tmp_path, monkeypatch, capsys):
    code = _snippet("getting-started.md")
    assert len(code.strip().splitlines()) < 20
    monkeypatch.chdir(tmp_path)
    ns = {}
    exec(compile(code, "getting-started.md", "exec"), ns)
    assert abs(ns["u_tip"][1] / _paper("table2", "crbf18", 10) - 1) < 5e-5
    assert "tip deflection" in capsys.readouterr().out
    assert (tmp_path / "cantilever.vtu").is_file() and (tmp_path / "cantilever.png").is_file()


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


def test_pendulum_example(tmp_path):
    import csv
    out = _run("pendulum.py", "crbf18", 5, 0.6, tmp_path / "p", cwd=tmp_path)
    assert "tip crosses the vertical" in out
    t_cross = float(re.search(r"vertical at t = (\S+) s", out).group(1))
    rigid = float(re.search(r"rigid bar: (\S+) s", out).group(1))
    # a flexible beam whips ahead of the rigid bar but not by much in the first quarter swing
    assert 0.8 * rigid < t_cross < rigid
    with open(tmp_path / "p" / "history.csv") as fh:
        assert len(list(csv.reader(fh))) == 62
    assert (tmp_path / "p" / "frames.pvd").exists()
