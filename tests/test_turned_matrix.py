"""The kept iteration matrix turned with the nodes (skfem_crbf.solvers.rotated_matrix)."""
import numpy as np
import pytest
from scipy.linalg import polar
from scipy.spatial.transform import Rotation

from skfem_crbf import BeamSystem, simulate
from skfem_crbf.model.linalg import band_to_dense
from skfem_crbf.scenes.paper import pendulum_system
from skfem_crbf.solvers.genalpha import GeneralizedAlpha
from skfem_crbf.solvers.rotated_matrix import node_rotations, polar_rotation, vector_groups


def test_polar_rotation_is_the_orthogonal_polar_factor():
    rng = np.random.default_rng(0)
    for k in range(6):
        Q = Rotation.random(random_state=k).as_matrix()
        P = rng.standard_normal((3, 3))
        C = Q @ (P @ P.T + 0.1 * np.eye(3))  # a rotation times a positive definite stretch
        R = np.zeros((3, 3))
        polar_rotation(C, R)
        assert np.abs(R - Q).max() <= 1e-13
        assert np.abs(R - polar(C)[0]).max() <= 1e-13
    C = np.diag([1.0, 2.0, -3.0])  # reflecting: the nearest rotation flips the smallest singular direction
    polar_rotation(C, R)
    assert np.abs(R @ R.T - np.eye(3)).max() <= 1e-14 and np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    assert np.abs(R - np.diag([-1.0, 1.0, -1.0])).max() <= 1e-14


def _rotated(system, p, Q):
    """p with every nodal vector turned by Q (positions about the origin)."""
    out = p.copy()
    for node in range(system.model.layout.nnodes):
        cols = system.model.layout.padded_dofs[node]
        for k in range(len(cols) // 3):
            out[cols[3 * k:3 * k + 3]] = Q @ p[cols[3 * k:3 * k + 3]]
    return out


@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
def test_node_rotations_recover_a_rigid_rotation(element):
    s = pendulum_system(element, 4, "thin")
    gradients = vector_groups(s.model.layout, s.reduced)[0]
    rng = np.random.default_rng(1)
    p_ref = s.p_ref + 1e-3 * rng.standard_normal(s.p_ref.size)  # a deformed state
    Q = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    R = np.zeros((s.model.layout.nnodes, 3, 3))
    node_rotations(gradients, p_ref, _rotated(s, p_ref, Q), R)
    assert np.abs(R - Q).max() <= 1e-13


@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
def test_iteration_matrix_is_covariant_under_a_rigid_rotation(element):
    # the premise of turning the kept matrix: S(R e) = T S(e) T^T (Gram-form energy, mass m (x) I_3)
    s = pendulum_system(element, 3, "thin")
    free = vector_groups(s.model.layout, s.reduced)[1]
    rng = np.random.default_rng(2)
    p = s.p_ref + 1e-2 * rng.standard_normal(s.p_ref.size)
    p[s.fixed] = 0.0  # the pinned node at the origin, so that the rotation keeps the joint
    Q = Rotation.from_rotvec([0.9, 0.2, -0.4]).as_matrix()
    qdd = rng.standard_normal(s.free.size)

    def S(pp):
        return band_to_dense(s.residual(pp[s.free], np.zeros(s.free.size), qdd, 0.0, tangent=True, beta_p=1e-4,
                                        gamma_p=1e-2)[1], s.assembler.kl, s.assembler.ku)
    T = np.zeros((s.free.size, s.free.size))
    for g in free:
        T[np.ix_(g, g)] = Q
    S0, S1 = S(p), S(_rotated(s, p, Q))
    assert np.abs(S1 - T @ S0 @ T.T).max() <= 1e-11 * np.abs(S0).max()


def test_crbf_and_partly_fixed_vectors_keep_the_plain_matrix():
    s = pendulum_system("crbf18", 3, "thin")
    assert vector_groups(s.model.layout, s.reduced) is None  # rotation parameters do not turn linearly
    m = pendulum_system("ancf24", 3, "thin").model
    slider = BeamSystem(m, fixed=[0, 1])  # r of node 0 free along z only
    assert vector_groups(slider.model.layout, slider.reduced) is None
    with pytest.raises(ValueError, match="turn_matrix"):
        GeneralizedAlpha(slider, *slider.initial_state(), turn_matrix="yes")


@pytest.mark.parametrize("compiled", [False, True])
def test_turned_matrix_solves_the_same_steps_with_fewer_factorisations(compiled):
    s = pendulum_system("ancf24", 5, "thin")
    plain = simulate(s, 0.3, 0.01, h=5e-3, compiled=compiled, turn_matrix=False, rotation_warning=False)
    turned = simulate(s, 0.3, 0.01, h=5e-3, compiled=compiled, rotation_warning=False)
    # the same equations to the same Newton tolerance (1e-9 L per step), accumulated over 60 steps
    assert np.abs(plain.q - turned.q).max() <= 1e-7
    assert abs(plain.history["energy_total"] - turned.history["energy_total"]).max() <= 1e-7
    assert turned.stats["factorizations"] < 0.7 * plain.stats["factorizations"]


def test_both_paths_turn_alike():
    s = pendulum_system("linbeam18", 4, "thin")
    a = simulate(s, 0.2, 0.01, h=5e-3, compiled=False, rotation_warning=False)
    b = simulate(s, 0.2, 0.01, h=5e-3, compiled=True, rotation_warning=False)
    assert {k: a.stats[k] for k in ("steps", "newton_iterations", "factorizations")} == \
        {k: b.stats[k] for k in ("steps", "newton_iterations", "factorizations")}
    assert max(np.abs(a.history[k] - b.history[k]).max() for k in a.history) <= 1e-10


def test_sweep_cases_take_the_switch():
    from skfem_crbf.studies.cases import normalize
    case = {"preset": "thick", "element": "ancf24", "elements": 2, "t_end": 0.1, "dt_out": 0.02}
    assert normalize({**case, "options": {"turn_matrix": False}})["options"] == {"turn_matrix": False}
    assert normalize({**case, "options": {"compiled": None}})["options"] == {"compiled": None}  # automatic
    for bad in (1, None):
        with pytest.raises(ValueError, match="turn_matrix: must be true or false"):
            normalize({**case, "options": {"turn_matrix": bad}})


def test_kept_translation_reads_the_net_force_rows_of_the_band():
    # U S_f and (U S_f U^T)^-1 from the band storage, against the dense matrix (rows of each direction summed)
    from skfem_crbf.solvers.rotated_matrix import kept_translation, translation_arrays
    rng = np.random.default_rng(4)
    n, kl, ku = 18, 4, 3
    A = np.diag(10.0 + rng.random(n))
    for k in range(1, kl + 1):
        A += np.diag(rng.standard_normal(n - k), -k)
    for k in range(1, ku + 1):
        A += np.diag(rng.standard_normal(n - k), k)
    abT = np.zeros((n, 2 * kl + ku + 1))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            abT[j, kl + ku + i - j] = A[i, j]
    translation = np.arange(n).reshape(-1, 3)[::2]  # every other node's position
    U = np.zeros((3, n))
    for i in range(3):
        U[i, translation[:, i]] = 1.0
    MU, Ginv = translation_arrays(translation, n)
    kept_translation(abT, kl, ku, translation, MU, Ginv)
    np.testing.assert_allclose(MU, U @ A, rtol=0, atol=1e-14)
    np.testing.assert_allclose(Ginv, np.linalg.inv(U @ A @ U.T), rtol=1e-13, atol=0)
    assert translation_arrays(np.zeros((0, 3), dtype=np.int64), n)[0].shape == (0, n)


def test_a_free_beam_on_ground_springs_keeps_one_factorisation_turned():
    # ground springs F = -k (e - e0) have a translational stiffness: the corrected translation must be the
    # kept matrix's (U S_f), not the mass's; with U M the turned run refactorised at every step (60 against 1)
    import scipy.sparse as sp
    from skfem_crbf.forces.loads import AffineLoad
    m = pendulum_system("ancf24", 4, "thin").model
    k = 1e6
    s = BeamSystem(m, loads=AffineLoad(k * m.e0, -k * sp.identity(m.e0.size, format="csr")))
    q0, v0 = s.initial_state()
    runs = {}
    for turn in (False, True):
        g = GeneralizedAlpha(s, q0, v0 + 1.0, h=5e-3, turn_matrix=turn)
        assert (g._groups is not None and g._groups[3].shape == (5, 3)) == turn  # the mesh can translate
        g.advance(0.3)
        runs[turn] = g
    assert runs[True].stats["factorizations"] == runs[False].stats["factorizations"] == 1
    assert runs[True].stats["newton_iterations"] <= runs[False].stats["newton_iterations"]
    np.testing.assert_allclose(runs[True].q, runs[False].q, rtol=0, atol=1e-7)
