"""The flying spaghetti example: a free beam obeys the conservation laws once its load is off.

The beam has no supports, so with the load off (t > 5 s) its energy and its
linear and angular momentum stay constant, and the momenta equal the
impulses the load gave it: ``int F dt = (8, 0, 0) x 2.5 s`` (both profiles) and
``int (r_A x F + M) dt`` along the path of A.  Quick runs: 4 elements,
h = 0.01 s, about 6 s of motion.
"""
import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _example():
    spec = importlib.util.spec_from_file_location("example_flying_spaghetti", ROOT / "examples" / "flying_spaghetti.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def spaghetti():
    return _example()


def test_energy_and_momenta_are_conserved_after_the_hat_load(spaghetti, tmp_path):
    out = spaghetti.main(["--elements", "4", "--h", "0.01", "--t-end", "6.5", "--out", str(tmp_path)])
    r = out["result"]
    # the acceptance of issue 13: energy within 0.5 % after the load with rho_inf = 1 (measured 2e-7)
    assert out["energy_drift"] < 5e-3
    # linear momentum = the impulse (20, 0, 0) N s: the trapezoidal rule (rho_inf = 1) integrates the
    # piecewise-linear load exactly and the elastic forces do not move the centre of mass
    # (measured 1e-14 of it; the bound is the Newton tolerance's reach)
    assert np.allclose(out["momentum_after_load"], [20.0, 0.0, 0.0], rtol=0, atol=1e-7)
    assert np.allclose(out["linear_impulse"], [20.0, 0.0, 0.0])
    # angular momentum constant once the load is off (measured 1.5e-8 relative)
    lz = out["angular_momentum_after_load"]
    assert np.ptp(lz) < 1e-5 * abs(lz[0])
    # the file: exactly the columns, every 0.01 s, the recorded end positions
    with (tmp_path / "history.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z"]
    assert len(rows) == 1 + 651 and float(rows[-1][0]) == pytest.approx(6.5)
    assert [float(x) for x in rows[-1][1:4]] == pytest.approx(out["a_end"].tolist(), rel=1e-12)
    # planar: nothing leaves the plane z = 0 (the load and the section are symmetric about it)
    assert np.max(np.abs(np.concatenate([r.history["a_z"], r.history["b_z"]]))) < 1e-9


def test_rigid_sections_take_the_angular_impulse_of_the_force_and_the_moment(spaghetti, tmp_path):
    # CRBF18 sections stay orthonormal, where the nodal moment's torque sum e_a x Q_a is exactly M;
    # L_z after the load = int (r_A x F)_z + M_z dt along the recorded path of A (trapezoidal on the
    # 0.01 s samples; measured 2e-6 relative)
    out = spaghetti.main(["--element", "crbf18", "--elements", "4", "--h", "0.01", "--t-end", "6",
                          "--out", str(tmp_path)])
    lz = out["angular_momentum_after_load"]
    assert abs(lz[-1] / out["angular_impulse"] - 1) < 1e-4
    assert out["energy_drift"] < 5e-3
    assert np.allclose(out["momentum_after_load"], [20.0, 0.0, 0.0], rtol=0, atol=1e-7)


def test_step_profile_gives_its_impulse_whatever_the_step(spaghetti, tmp_path):
    # p = 1 up to 2.5 s: impulse (20, 0, 0) N s exactly because the drop is centred on 2.5 s
    # (a drop after it would give 8 (2.5 + h/2) = 20.04 N s at h = 0.01 s)
    for h in (0.01, 0.02):
        system, r = spaghetti.flying_spaghetti("ancf24", 4, h, "step", t_end=3.0)
        assert r.history["p_x"][-1] == pytest.approx(20.0, abs=1e-7)
        assert abs(r.history["p_y"][-1]) < 1e-7
    assert spaghetti.impulse("step") == pytest.approx(2.5) and spaghetti.impulse("hat") == pytest.approx(2.5)
