"""Guards where methods fail: rotation singularities, coarse-mesh rotation, divergence, NaN."""
import warnings

import re

import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, point_load, solve_static, StaticSolveError
from skfem_crbf.kinematics.rotations import RotationVector
from skfem_crbf.scenes.paper import paper_sensors, pendulum_system
from skfem_crbf.solvers import IntegrationError, simulate


def test_rotation_vector_derivatives_and_series_branch(rng):
    rot = RotationVector()
    # both sides of the series / closed-form switch at |psi| = 1 and near zero
    for norm in (0.0, 1e-6, 1.0 - 1e-9, 1.0 + 1e-9, 2.5, 5.5):
        d = rng.standard_normal(3)
        psi = norm * d / np.linalg.norm(d)
        A, dA, ddA = rot.derivatives(psi)
        from scipy.spatial.transform import Rotation
        np.testing.assert_allclose(A[0], Rotation.from_rotvec(psi).as_matrix(), atol=1e-14)
        h = 1e-6
        for n in range(3):
            e = np.zeros(3)
            e[n] = h
            Ap, dAp, _ = rot.derivatives(psi + e)
            Am, dAm, _ = rot.derivatives(psi - e)
            np.testing.assert_allclose(dA[..., n], (Ap - Am) / (2 * h), atol=1e-8)
            np.testing.assert_allclose(ddA[..., n], (dAp - dAm) / (2 * h), atol=1e-7)


def test_euler_angles_stop_at_the_singularity_and_keep_results():
    # gravity along -Z turns the nodal frames about Y through 90 degrees: theta -> pi/2
    s = pendulum_system("crbf12", 4, "thin", gravity_axis="z")
    with pytest.raises(IntegrationError) as info, warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        simulate(s, 1.0, 0.01, "genalpha", sensors=paper_sensors(s))
    msg = str(info.value)
    assert "node" in msg and "rotation_vector" in msg and "t = " in msg
    res = info.value.result
    assert not res.completed and 0.1 < res.times[-1] < 1.0
    assert np.all(np.isfinite(res.history["tip_x"]))


@pytest.mark.parametrize("element", ["crbf18", "crbf14", "crbf12"])
def test_rotation_vector_swings_through_where_euler_angles_fail(element):
    # square section, isotropic: the X-Z swing is the X-Y swing turned 90 degrees about X.
    # For planar motion both parametrisations are linear in the swing angle, so the
    # discrete trajectories coincide to round-off.  (The coarse *thin* beam is locally
    # unstable - perturbations grow ~3x per step while it whips - so it is not used here.)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        runs = {}
        for axis, rotation in (("z", "rotation_vector"), ("y", "euler_xyz")):
            s = pendulum_system(element, 4, "thick", axis, rotation=rotation)
            runs[axis] = simulate(s, 1.0, 0.01, sensors=paper_sensors(s))
    z, y = runs["z"], runs["y"]
    assert z.completed
    np.testing.assert_allclose(z.history["tip_x"], y.history["tip_x"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(z.history["tip_z"], y.history["tip_y"], rtol=0, atol=1e-10)
    # and the thin X-Z pendulum, where Euler angles stop, runs to the end
    thin = simulate(pendulum_system(element, 4, "thin", "z", rotation="rotation_vector"), 1.0, 0.02)
    assert thin.completed and thin.times[-1] == pytest.approx(1.0)


def test_coarse_mesh_rotation_warns_with_element_and_angle():
    # 4 elements cannot follow the whipping thin beam: a section turns > 30 degrees near t = 1 s
    # once per run, and the run's worst element and angle are in its stats (also without the warning)
    import warnings
    s = pendulum_system("ancf24", 4, "thin")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(s, 1.3, 0.01)
    hits = [w for w in caught if "turns its cross-section" in str(w.message)]
    assert len(hits) == 1
    assert re.search(r"element \d turns its cross-section by \d+\.\d degrees", str(hits[0].message))
    assert r.stats["max_element_rotation_deg"] > 30
    # the angle is the one between the element's two nodal frames in the final state when it is worst there
    angles = s.element_rotation_angles(r.q)
    assert r.stats["max_element_rotation_deg"] >= angles.max() - 1e-12
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet = simulate(s, 1.3, 0.01, rotation_warning=False)
    assert quiet.stats["max_element_rotation_deg"] == r.stats["max_element_rotation_deg"]


def test_static_divergence_cuts_back_then_fails_clearly():
    m = BeamModel(straight_beam(2.0, 4, 0.1, 0.1), "crbf12", Material(2e7, 0.3), "gcm")
    fixed = m.clamp(lambda x: np.isclose(x[0], 0.0))
    free = np.setdiff1d(np.arange(m.n_p), fixed)
    # a compressive tip load 100 times the Euler load pi^2 EI / (4 L^2) = 103 N, pushed slightly
    # sideways: the first increments converge, Newton with 5 iterations cannot follow further
    load = point_load(m, m.beam.nnodes - 1, [-1e4, 1e2, 0.0])
    with pytest.raises(StaticSolveError) as info:
        solve_static(m, load, fixed, max_iter=5, min_increment=0.01)
    assert "increment" in str(info.value) or "converge" in str(info.value)
    lam, p = info.value.load_factor, info.value.p
    assert 0.0 < lam < 1.0  # measured 0.078
    # the kept state is an equilibrium at its load factor: the static residual there is at the
    # solver's tolerance (1e-10 of the load; measured 1e-12), while the reference is far from it
    fext = lam * load.force(m.e0, 0.0)
    residual = m.reduced_residual(p, fext, tangent=False)[free]
    unloaded = m.reduced_residual(m.p0, fext, tangent=False)[free]
    assert np.linalg.norm(residual) <= 1e-10 * np.linalg.norm(load.force(m.e0, 0.0))
    assert np.linalg.norm(unloaded) > 0.5 * np.linalg.norm(fext)


def test_explicit_adams_forced_past_its_stable_step_is_reported():
    s = pendulum_system("ancf24", 10, "thin")
    with pytest.raises(IntegrationError) as info, warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        simulate(s, 0.5, 0.01, "adams", min_step=2e-3)
    assert "adams" in str(info.value)
    assert info.value.result.times[0] == 0.0


def test_nan_stops_at_once_and_keeps_results(monkeypatch):
    s = pendulum_system("ancf24", 3, "thick")
    calls = {"n": 0}
    original = s._elastic

    def poisoned(e, tangent):
        calls["n"] += 1
        out = original(e, tangent)
        if calls["n"] > 200:
            out = (out[0] * np.nan, out[1]) if tangent else out * np.nan
        return out

    monkeypatch.setattr(s, "_elastic", poisoned)
    with pytest.raises(IntegrationError, match="non-finite") as info:  # the NumPy path (the compiled one:
        simulate(s, 1.0, 0.01, "genalpha", sensors=paper_sensors(s), compiled=False)  # test_compiled_step)
    kept = info.value.result
    assert calls["n"] < 210  # stopped at once, no cut-back cascade
    # the kept samples are those of an unpoisoned run up to the last good time, bit for bit
    assert kept.times.size > 1 and not kept.completed
    clean = pendulum_system("ancf24", 3, "thick")
    ref = simulate(clean, float(kept.times[-1]), 0.01, "genalpha", sensors=paper_sensors(clean), compiled=False)
    np.testing.assert_array_equal(kept.times, ref.times)
    for column in ("tip_x", "tip_y", "eps_xx", "energy_total"):
        np.testing.assert_array_equal(kept.history[column], ref.history[column])
    with pytest.raises(ValueError, match="NaN"):
        simulate(pendulum_system("ancf24", 3, "thick"), 0.1, 0.01, v0=np.full(s.n, np.nan))


@pytest.mark.parametrize("name", ["euler_xyz", "rotation_vector"])
def test_compiled_rotation_derivatives_match_numpy(name, rng):
    from skfem_crbf.kinematics.rotations import get_rotation
    rot = get_rotation(name)
    for norm in (1e-7, 0.5, 1.0 - 1e-9, 1.0 + 1e-9, 3.0):
        th = rng.standard_normal((7, 3))
        th *= norm / np.linalg.norm(th, axis=1)[:, None]
        for a, b in zip(rot.derivatives(th), rot.derivatives_numpy(th)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
