"""The compiled generalized-alpha step against the NumPy reference path.

Independent values: LAPACK's banded LU (scipy) for the compiled band
solvers, ``BeamSystem.residual`` (itself checked by finite differences in
test_dynamics / test_loads) for the compiled residual and iteration
matrix, and the NumPy integrator's trajectory for the compiled step.
"""
import numpy as np
import pytest
from scipy.linalg import lapack

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, simulate
from skfem_crbf.forces.follower import follower_force
from skfem_crbf.forces.loads import nodal_moment, point_load, scaled
from skfem_crbf.forces.time_functions import SpinUp
from skfem_crbf.kinematics.geometry import arc_beam, join_beams, straight_beam
from skfem_crbf.kinematics.joints import Joint
from skfem_crbf.model.band_lu import (band_cholesky, band_lu, band_solve, band_storage, cholesky_solve,
                                     cholesky_storage)
from skfem_crbf.model.bodies import tip_body
from skfem_crbf.model.linalg import band_to_dense
from skfem_crbf.model.motion import RigidRotation
from skfem_crbf.model.step_data import compiled_support, split_loads, step_data
from skfem_crbf.model.step_kernels import system_residual
from skfem_crbf.output.sensors import NodePosition
from skfem_crbf.scenes.paper import pendulum_system
from skfem_crbf.solvers.genalpha import GeneralizedAlpha

CASES = [("ancf24", None), ("linbeam18", None), ("crbf18", "euler_xyz"), ("crbf18", "rotation_vector"),
         ("crbf14", "euler_xyz"), ("crbf14", "rotation_vector"), ("crbf12", "euler_xyz"),
         ("crbf12", "rotation_vector")]


def _band(rng, n, kl, ku, symmetric=False):
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            A[i, j] = rng.standard_normal()
    if symmetric:
        A = np.tril(A) + np.tril(A, -1).T + (2 * kl + 2) * np.eye(n)
    ab = np.zeros((2 * kl + ku + 1, n))
    for d in range(-kl, ku + 1):  # d = j - i
        j = np.arange(max(0, d), min(n, n + d))
        ab[kl + ku - d, j] = A[j - d, j]
    return A, ab


@pytest.mark.parametrize("n, kl, ku", [(60, 5, 3), (40, 11, 11), (7, 0, 0), (12, 11, 11)])
def test_band_lu_is_lapack(n, kl, ku):
    """Same pivots as LAPACK dgbtrf, factors to round-off, and A x = b to 1e-12."""
    rng = np.random.default_rng(n + kl)
    A, ab = _band(rng, n, kl, ku)
    lu, piv, info = lapack.dgbtrf(ab.copy(), kl, ku)
    abT, p = band_storage(ab), np.empty(n, dtype=np.int64)
    assert band_lu(abT, kl, ku, p) == info == 0
    np.testing.assert_array_equal(p, piv)
    assert np.abs(abT.T - lu).max() <= 1e-12 * np.abs(lu).max()
    b = rng.standard_normal(n)
    x = b.copy()
    band_solve(abT, kl, ku, p, x)
    assert np.abs(A @ x - b).max() <= 1e-12 * np.abs(b).max() * np.linalg.cond(A)


def test_band_lu_reports_a_singular_matrix():
    A, ab = _band(np.random.default_rng(0), 10, 2, 2)
    ab[:, 4] = 0.0  # column 4 of A vanishes
    assert band_lu(band_storage(ab), 2, 2, np.empty(10, dtype=np.int64)) == lapack.dgbtrf(ab, 2, 2)[2]


@pytest.mark.parametrize("n, kl", [(50, 6), (5, 6), (7, 6)])
def test_band_cholesky_solves_and_refuses_indefinite(n, kl):
    # n <= kl: a one-element mesh, whose band is wider than the matrix
    rng = np.random.default_rng(3)
    A, ab = _band(rng, n, kl, kl, symmetric=True)
    L = cholesky_storage(n, kl)
    assert band_cholesky(band_storage(ab), kl, kl, L)
    b = rng.standard_normal(n)
    x = b.copy()
    cholesky_solve(L, x)
    assert np.abs(A @ x - b).max() <= 1e-12
    if n < 50:
        return
    _, ab = _band(rng, 50, 6, 6, symmetric=True)
    ab[12, 20] = -1.0  # a negative diagonal entry: not positive definite
    assert not band_cholesky(band_storage(ab), 6, 6, L)


def _compare_residual(system, seed=0, t=0.37):
    """Compiled residual and iteration matrix against ``BeamSystem.residual`` at a random state (relative)."""
    rng = np.random.default_rng(seed)
    d = step_data(system)
    q = system.p_ref[system.free] + 1e-3 * rng.standard_normal(system.n)
    v, qdd = rng.standard_normal(system.n), rng.standard_normal(system.n)
    bp, gp = 3e-5, 4e-3
    r_ref, ab = system.residual(q, v, qdd, t, tangent=True, beta_p=bp, gamma_p=gp)
    p, pd = system.full(q, v, t)
    pdd = system._driven_accelerations(t)
    pdd = np.zeros(p.size) if pdd is None else pdd
    pdd[system.free] = qdd
    r, abT = np.empty(system.n), np.zeros((system.n, 2 * d.kl + d.ku + 1))
    dead, node, _ = split_loads(system.loads)
    F = sum((np.prod([f(t) for f in fs]) * x.force(system.model.e0, t) for x, fs in dead), np.zeros(system.model.n_e))
    scale = np.array([np.prod([f(t) for f in fs]) for _, fs in node])
    system_residual(d, p, pd, pdd, F, scale, True, bp, gp, r, abT)
    S_ref = band_to_dense(ab, system.assembler.kl, system.assembler.ku)
    S = band_to_dense(abT.T, d.kl, d.ku)
    return (np.abs(r - r_ref).max() / np.abs(r_ref).max(), np.abs(S - S_ref).max() / np.abs(S_ref).max())


@pytest.mark.parametrize("element, rotation", CASES)
def test_residual_and_matrix_equal_numpy(element, rotation):
    """The pendulum of every element and parametrisation: r and S to 1e-13 of their size."""
    dr, dS = _compare_residual(pendulum_system(element, 4, "thin", rotation=rotation))
    assert dr < 1e-13 and dS < 1e-13


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
def test_residual_equal_numpy_on_multibody_parts(element):
    """A curved (rotated frames) jointed beam on a hub with a tip body: r and S to 1e-13."""
    rot = {} if element == "ancf24" else {"rotation": "euler_xyz"}  # (revolute joints need Euler angles)
    arc = arc_beam(2.0, np.pi / 3, 3, 0.05, 0.04)
    beam = join_beams(straight_beam(1.0, 3, 0.05, 0.04), straight_beam(1.0, 3, 0.05, 0.04, origin=(1.0, 0.0, 0.0)))
    (_, a), (b, tip) = beam.members
    joint = Joint("revolute" if element != "ancf24" else "spherical", a, b)
    m = BeamModel(beam, element, Material(2e8, 0.3, 7800.0), "ecm", joints=[joint], **rot)
    hub = RigidRotation(m, 0, (0.0, 0.3, 1.0), SpinUp(1.0, 2.0))
    body = tip_body(m, tip, 0.4, radius=0.03)
    s = BeamSystem(m, loads=gravity(m, (0.0, -9.81, 0.0)) + body.gravity(m.n_e, (0.0, -9.81, 0.0)),
                   motions=[hub], bodies=[body])
    dr, dS = _compare_residual(s, t=0.6)
    assert dr < 1e-13 and dS < 1e-13
    rot = {} if element == "ancf24" else {"rotation": "rotation_vector"}
    m2 = BeamModel(arc, element, Material(2e8, 0.3, 7800.0), "gcm", **rot)  # frames A0 != I
    dr, dS = _compare_residual(BeamSystem(m2, m2.clamp(0), loads=gravity(m2, (0.0, 0.0, -9.81))))
    assert dr < 1e-13 and dS < 1e-13


@pytest.mark.parametrize("element, rotation", [CASES[0], CASES[1], CASES[2], CASES[5], CASES[6]])
def test_trajectory_equals_numpy_path(element, rotation):
    """0.3 s of the thin pendulum: the same step and iteration counts, states to 1e-10 m."""
    runs = {}
    for compiled in (False, True):
        s = pendulum_system(element, 4, "thin", rotation=rotation)
        runs[compiled] = simulate(s, 0.3, 0.01, "genalpha", h=5e-3, compiled=compiled, rotation_warning=False,
                                  sensors=[NodePosition(4, "tip")])
    a, b = runs[False], runs[True]
    for key in ("steps", "newton_iterations", "factorizations", "rejected_steps"):
        assert a.stats[key] == b.stats[key], key
    assert np.abs(a.history["tip_x"] - b.history["tip_x"]).max() < 1e-10
    assert np.abs(a.q - b.q).max() < 1e-10 * max(1.0, np.abs(a.q).max())


def _node_load_system(element, rotation=None):
    """A clamped beam with a dead moment, a follower moment and a time-scaled follower force."""
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.04), element, Material(2e8, 0.3, 7800.0), "ecm",
                  **({"rotation": rotation} if rotation else {}))
    loads = (nodal_moment(m, 4, (30.0, -20.0, 50.0)) + nodal_moment(m, 2, (5.0, 10.0, -8.0), follower=True)
             + scaled(follower_force(m, 4, (100.0, -40.0, 70.0)), lambda t: 1.0 + t * t)
             + scaled(point_load(m, 3, (0.0, -50.0, 0.0)), lambda t: np.sin(3.0 * t)))
    return BeamSystem(m, m.clamp(0), loads=loads)


@pytest.mark.parametrize("element, rotation", [CASES[0], CASES[1], CASES[2], CASES[5], CASES[7]])
def test_residual_equal_numpy_with_moments_and_follower_forces(element, rotation):
    """Nodal moments (dead, follower) and a time-scaled follower force: r and S to 1e-13."""
    dr, dS = _compare_residual(_node_load_system(element, rotation), seed=4, t=0.8)
    assert dr < 1e-13 and dS < 1e-13


@pytest.mark.parametrize("element, rotation", [("ancf24", None), ("crbf18", "rotation_vector")])
def test_trajectory_with_moments_equals_numpy_path(element, rotation):
    """0.2 s under 3-D moments and follower forces (an unsymmetric matrix, also on ANCF meshes): same counts,
    states to 1e-10 m."""
    runs = {}
    for compiled in (False, True):
        s = _node_load_system(element, rotation)
        runs[compiled] = simulate(s, 0.2, 0.01, "genalpha", h=2e-3, compiled=compiled, rotation_warning=False,
                                  sensors=[NodePosition(4, "tip")])
    a, b = runs[False], runs[True]
    assert a.stats["newton_iterations"] == b.stats["newton_iterations"] and a.stats["steps"] == b.stats["steps"]
    assert np.abs(a.q - b.q).max() < 1e-10


def test_compiled_option_and_reason():
    s = pendulum_system("ancf24", 3, "thin")
    assert GeneralizedAlpha(s, *s.initial_state()).compiled
    assert not GeneralizedAlpha(s, *s.initial_state(), compiled=False).compiled
    m = s.model

    class Spring:  # a configuration-dependent load without a compiled form
        dead, steady = False, True

        def force(self, e, t=0.0):
            return -1e3 * (e - m.e0)

        def stiffness(self, e, t=0.0):
            import scipy.sparse as sp
            return -1e3 * sp.identity(e.size, format="csr")

    other = BeamSystem(m, m.spherical_joint(0), loads=Spring())
    assert "has no compiled form" in compiled_support(other)
    integ = GeneralizedAlpha(other, *other.initial_state())
    assert not integ.compiled and "compiled_record" in integ.compiled_reason
    with pytest.raises(ValueError, match="compiled=True: the load .* depends on the configuration"):
        GeneralizedAlpha(other, *other.initial_state(), compiled=True)
    moment = BeamSystem(m, m.spherical_joint(0), loads=nodal_moment(m, 3, (0.0, 0.0, 1.0)))
    assert GeneralizedAlpha(moment, *moment.initial_state()).compiled

    class Doubled(type(nodal_moment(m, 3, (0.0, 0.0, 1.0)))):  # changes the force, inherits the compiled form
        def force(self, e, t=0.0):
            return 2.0 * super().force(e, t)

    changed = BeamSystem(m, m.spherical_joint(0), loads=Doubled(m, 3, (0.0, 0.0, 1.0)))
    assert not GeneralizedAlpha(changed, *changed.initial_state()).compiled
    with pytest.raises(ValueError, match="compiled must be"):
        GeneralizedAlpha(s, *s.initial_state(), compiled="yes")


def test_nonfinite_load_stops_the_compiled_step_at_once():
    """NaN in a load: a StepFailure at once (no cut-back cascade), the state of the last good step kept."""
    from skfem_crbf.solvers.errors import StepFailure

    s = pendulum_system("ancf24", 3, "thick")
    integ = GeneralizedAlpha(s, *s.initial_state(), h=5e-3)
    integ.advance(0.05)
    steps, q = integ.steps, integ.q.copy()
    c = integ._compiled
    c._F_steady = c._F_steady.copy()
    c._F_steady[s.free[5]] = np.nan  # a free coordinate: the residual, not the matrix
    with pytest.raises(StepFailure, match="non-finite generalized forces"):
        integ.advance(0.1)
    assert integ.steps == steps and integ.rejected_steps == 0
    np.testing.assert_array_equal(integ.q, q)


def test_cli_numpy_step_gives_the_same_history(tmp_path):
    """`skfem-crbf pendulum --numpy-step`: the NumPy path ran (summary says so) and its history equals the default's."""
    import csv
    import json

    from skfem_crbf.cli import main
    runs = {}
    for flag in ([], ["--numpy-step"]):
        out = tmp_path / ("numpy" if flag else "compiled")
        assert main(["pendulum", "--elements", "3", "--t-end", "0.1", "--out", str(out), "--quiet", "--no-vtk",
                     *flag]) == 0
        with open(out / "history.csv") as fh:
            runs[bool(flag)] = ([float(r["tip_x [m]"]) for r in csv.DictReader(fh)],
                                json.loads((out / "summary.json").read_text()))
    assert runs[False][1]["compiled_step"] is True and runs[True][1]["compiled_step"] is False
    assert np.abs(np.subtract(runs[False][0], runs[True][0])).max() < 1e-12


def test_compile_notice_is_silent_once_compiled():
    """After a compiled run in this process the step is loaded: no 'compiling' line on the next integrator."""
    from skfem_crbf.solvers.genalpha_compiled import compile_notice
    s = pendulum_system("ancf24", 2, "thin")
    simulate(s, 0.01, 0.01, "genalpha", h=5e-3, sensors=[NodePosition(2, "tip")])
    assert compile_notice() is None


@pytest.mark.parametrize("name", ["euler_xyz", "rotation_vector"])
def test_compiled_singularity_measure_equals_the_parametrisation(name):
    """The compiled step's singularity check uses the same measure as the classes (to 1e-14, 200 random sets)."""
    from skfem_crbf.kinematics.rotations import get_rotation
    from skfem_crbf.kinematics.rotations_numba import singularity_of_kind
    rot = get_rotation(name)
    theta = np.random.default_rng(7).uniform(-3.0, 3.0, (200, 3))
    compiled = np.array([singularity_of_kind(rot.compiled_kind, th) for th in theta])
    np.testing.assert_allclose(compiled, rot.singularity_measure(theta), rtol=0, atol=1e-14)


def _hub_system(element, rotation="rotation_vector", axis=(0.0, 0.3, 1.0)):
    rot = {} if element == "ancf24" else {"rotation": rotation}
    m = BeamModel(straight_beam(1.0, 4, 0.05, 0.04), element, Material(2e8, 0.3, 7800.0), "ecm", **rot)
    hub = RigidRotation(m, 0, axis, SpinUp(0.4, 6.0), center=(0.0, 0.1, 0.0))
    return BeamSystem(m, loads=gravity(m, (0.0, -9.81, 0.0)), motions=[hub]), hub


@pytest.mark.parametrize("element, rotation, axis", [
    ("ancf24", None, (0.0, 0.3, 1.0)), ("crbf18", "rotation_vector", (0.0, 0.3, 1.0)),
    ("crbf14", "rotation_vector", (0.2, -0.3, 1.0)), ("crbf12", "rotation_vector", (0.0, 0.3, 1.0)),
    ("crbf18", "euler_xyz", (0.0, 0.0, 1.0)),  # a hub about z turns the last Euler angle only
    ("crbf18", "euler_xyz", (0.0, 0.3, 1.0))])  # off the Euler lines: state() inverts the map, nothing compiled
def test_compiled_motion_equals_rigid_rotation_state(element, rotation, axis):
    # the driven values, velocities and accelerations of the compiled motion (motion_numba.drive) are
    # RigidRotation.state's, during the spin-up and after it (4.7 rad at 0.77 s: past pi); and the driven
    # node is the hub's rigid rotation: its ANCF coordinates R(angle) e0 (turned about the centre), their
    # velocity e' = B p' = angle' K e and acceleration e'' = B p'' + gamma, from the nodal map itself
    from skfem_crbf.kinematics.rotations import rotation_about, skew
    from skfem_crbf.model.motion_numba import drive, motion_arrays
    s, hub = _hub_system(element, rotation, axis)
    arrays = motion_arrays(s)
    assert (arrays is None) == (rotation == "euler_xyz" and axis[1] != 0.0)
    m, A0 = s.model.layout.node_map(0)
    n = np.asarray(axis) / np.linalg.norm(axis)
    K = skew(n)
    e0 = s.model.e0[:s.model.layout.ne].reshape(-1, 3)
    moves = np.array([kind == "r" for kind in m.kinds])
    for t in (0.0, 0.13, 0.4, 0.77):
        if arrays is not None:
            p, pd, pdd = (np.zeros(s.model.n_p) for _ in range(3))
            drive(*arrays, t, p, pd, pdd)
            for got, want in zip((p, pd, pdd), hub.state(t)):
                np.testing.assert_allclose(got[hub.dofs], want, rtol=0, atol=1e-13 * max(1.0, np.abs(want).max()))
        if element == "ancf24":
            continue
        th, w, a = hub.angle(t), hub.angle.d1(t), hub.angle.d2(t)
        X = e0.copy()
        X[moves] -= hub.center
        Y = X @ rotation_about(K, th).T
        e_want = (Y + np.where(moves[:, None], hub.center, 0.0)).ravel()
        pk, vk, ak = (x[hub.dofs] for x in hub.state(t))  # every coordinate of node 0 is driven
        e, B, H = m.evaluate(pk[None], second=True, A0=None if A0 is None else A0[None])
        np.testing.assert_allclose(e[0], e_want, rtol=0, atol=1e-13)
        np.testing.assert_allclose(B[0] @ vk, w * (Y @ K.T).ravel(), rtol=0, atol=1e-12)
        gamma = np.einsum("amn,m,n->a", H[0], vk, vk)
        np.testing.assert_allclose(B[0] @ ak + gamma, (Y @ (a * K + w * w * K @ K).T).ravel(), rtol=0, atol=1e-11)


def test_a_crbf_hub_off_its_euler_line_is_driven_in_python():
    # Euler angles turned about a tilted axis follow no line of parameters: no compiled record, and the
    # motion inverts the map as before (the step stays compiled, the intervals do not)
    s, hub = _hub_system("crbf18", "euler_xyz", (0.0, 0.3, 1.0))
    from skfem_crbf.solvers.genalpha_compiled import CompiledStep
    assert hub.compiled_record() is None and not CompiledStep(s, (0.1, 0.2, 0.3, 0.6)).multistep


@pytest.mark.parametrize("element", ["ancf24", "crbf18"])
def test_driven_trajectory_equals_numpy_path(element):
    """0.6 s on a spinning hub (through and past the spin-up): ANCF nodes and CRBF nodes with rotation
    vectors run whole intervals compiled; both take the NumPy path's steps and states."""
    s, hub = _hub_system(element)
    runs = [simulate(s, 0.6, 0.05, h=2e-3, compiled=c, rotation_warning=False,
                     sensors=[NodePosition(4, "tip")]) for c in (False, True)]
    from skfem_crbf.solvers.genalpha_compiled import CompiledStep
    assert CompiledStep(s, (0.1, 0.2, 0.3, 0.6)).multistep
    for key in ("steps", "newton_iterations", "factorizations"):
        assert runs[1].stats[key] == runs[0].stats[key]
    for col in ("tip_x", "tip_y", "tip_z"):
        np.testing.assert_allclose(runs[1].history[col], runs[0].history[col], rtol=0, atol=1e-10)


def test_angle_subclass_without_its_own_record_steps_in_python():
    # a SpinUp subclass with other formulas must not be driven by SpinUp's compiled record
    class Faster(SpinUp):
        def __call__(self, t):
            return 2.0 * super().__call__(t)

        def d1(self, t):
            return 2.0 * super().d1(t)

        def d2(self, t):
            return 2.0 * super().d2(t)
    s, hub = _hub_system("ancf24")
    hub.angle = Faster(0.4, 6.0)
    from skfem_crbf.solvers.genalpha_compiled import CompiledStep
    assert hub.compiled_record() is None and not CompiledStep(s, (0.1, 0.2, 0.3, 0.6)).multistep
