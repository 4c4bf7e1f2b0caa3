"""Nodal maps: B, gamma, the mapped tangent and the nonlinear mass."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam, element_map
from skfem_crbf.kinematics.rotations import EulerXYZ, skew

CRBF = ("crbf18", "crbf14", "crbf12")


def _model(element, n=3, geom=None, rho=7200.0):
    geom = geom or straight_beam(1.0, n, 0.1, 0.05)
    return BeamModel(geom, element, Material(2e7, 0.3, rho), "ecm")


def _random_state(model, rng, angle=0.6):
    p = model.p0 + 0.1 * rng.standard_normal(model.n_p)
    for k in range(model.beam.nnodes):
        names = model.layout.names(k)
        th = [model.layout.node_dofs(k)[i] for i, n in enumerate(names) if n.startswith("theta")]
        p[th] = model.p0[th] + angle * rng.uniform(-1, 1, 3) * [1, 0.5, 1]  # keep |theta_2| < pi/2
    return p


def test_euler_B_blocks_are_paper_formula(rng):
    # Eq. 10: d r_y / d theta = -skew(a2) G,  d r_z / d theta = -skew(a3) G
    rot = EulerXYZ()
    th = rng.uniform(-1.2, 1.2, (5, 3))
    A, dA, _ = rot.derivatives(th)
    G = rot.G(th)
    for j in range(3):
        np.testing.assert_allclose(dA[:, :, j, :], -skew(A[:, :, j]) @ G, atol=1e-14)


@pytest.mark.parametrize("rotation", ["euler_xyz", "rotation_vector"])
@pytest.mark.parametrize("element", CRBF)
def test_B_and_second_derivatives_against_finite_differences(element, rotation, rng):
    m = element_map(element, rotation)
    P = rng.standard_normal((4, m.size))
    e, B, H = m.evaluate(P)
    h = 1e-6
    for i in range(m.size):
        d = np.zeros(m.size)
        d[i] = h
        ep, Bp, _ = m.evaluate(P + d)
        em, Bm, _ = m.evaluate(P - d)
        np.testing.assert_allclose(B[:, :, i], (ep - em) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(H[:, :, :, i], (Bp - Bm) / (2 * h), atol=1e-8)


@pytest.mark.parametrize("element", CRBF)
def test_gamma_against_trajectory(element, rng):
    # e(t) = f(p(t)) with p(t) = p + v t + a t^2/2:  e'' = B p'' + gamma  (Eq. 12, 14)
    model = _model(element)
    p, v, a = _random_state(model, rng), rng.standard_normal(model.n_p), rng.standard_normal(model.n_p)
    h = 1e-4

    def e_of(t):
        return model.to_ancf(p + v * t + 0.5 * a * t**2)

    edd = (e_of(h) - 2 * e_of(0.0) + e_of(-h)) / h**2
    _, B = model.layout.evaluate(p)
    Hn = model.layout.evaluate_nodes(p)[2]
    np.testing.assert_allclose(B @ a + model.layout.gamma(Hn, v), edd, atol=1e-5 * np.abs(edd).max())


@pytest.mark.parametrize("element", CRBF)
def test_reduced_tangent_against_finite_differences(element, rng):
    model = _model(element, geom=arc_beam(1.0, 1.2, 3, 0.1, 0.05))
    p = _random_state(model, rng)
    fext = 1e3 * rng.standard_normal(model.n_e)  # the geometric term needs the total force
    R, K = model.reduced_residual(p, fext)
    K = K.toarray()
    h = 1e-6
    fd = np.column_stack([(model.reduced_residual(p + h * d, fext, tangent=False)
                           - model.reduced_residual(p - h * d, fext, tangent=False)) / (2 * h)
                          for d in np.eye(model.n_p)])
    np.testing.assert_allclose(K, fd, rtol=0, atol=1e-6 * np.abs(K).max())
    # without the geometric term the tangent is measurably wrong
    e, B = model.layout.evaluate(p)
    _, Ke = model.internal_force(e)
    assert np.abs((B.T @ Ke @ B).toarray() - fd).max() > 1e-4 * np.abs(K).max()


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf14"])
def test_reduced_tangent_with_a_follower_moment(element, rng):
    # a nodal moment acts through the section vectors, F(e(p)): its stiffness -B^T dF/de B enters
    # the mapped tangent node by node (statics' element-level path); check against FD of r(p)
    from skfem_crbf import nodal_moment
    model = _model(element, geom=arc_beam(1.0, 1.2, 3, 0.1, 0.05))
    loads = nodal_moment(model, model.beam.nnodes - 1, (2e3, -1e3, 5e3))
    p = model.p0 + 0.1 * rng.standard_normal(model.n_p) if element == "ancf24" else _random_state(model, rng)

    def r(q):
        return model.reduced_residual(q, loads.force(model.to_ancf(q)), tangent=False)
    _, K = model.reduced_residual(p, loads.force(model.to_ancf(p)), loads.stiffness(model.to_ancf(p)))
    K = K.toarray()
    h = 1e-6
    fd = np.column_stack([(r(p + h * d) - r(p - h * d)) / (2 * h) for d in np.eye(model.n_p)])
    np.testing.assert_allclose(K, fd, rtol=0, atol=1e-6 * np.abs(K).max())
    # the load stiffness is not negligible here
    _, K0 = model.reduced_residual(p, loads.force(model.to_ancf(p)))
    assert np.abs(K0.toarray() - fd).max() > 1e-4 * np.abs(K).max()


def test_load_coupling_two_nodes_in_the_tangent_and_in_statics(rng):
    # a linear spring between the positions of nodes 1 and 3 couples different nodes: the mapped
    # tangent takes the global sparse path; check it by finite differences, then solve statics with it
    import scipy.sparse as sp
    from skfem_crbf import AffineLoad, point_load, solve_static
    model = _model("crbf18", n=4)
    k = model.n_e // model.beam.nnodes
    rows, cols, vals = [], [], []
    for i in range(3):  # F_a = -c (r_a - r_b), F_b = -c (r_b - r_a)
        a, b = k + i, 3 * k + i
        rows += [a, a, b, b]
        cols += [a, b, b, a]
        vals += [-1e5, 1e5, -1e5, 1e5]
    spring = AffineLoad(np.zeros(model.n_e), sp.csr_matrix((vals, (rows, cols)), shape=(model.n_e, model.n_e)))
    p = _random_state(model, rng)

    def r(q):
        return model.reduced_residual(q, spring.force(model.to_ancf(q)), tangent=False)
    _, K = model.reduced_residual(p, spring.force(model.to_ancf(p)), spring.stiffness())
    h = 1e-6
    fd = np.column_stack([(r(p + h * d) - r(p - h * d)) / (2 * h) for d in np.eye(model.n_p)])
    np.testing.assert_allclose(K.toarray(), fd, rtol=0, atol=1e-6 * np.abs(fd).max())
    loads = point_load(model, 4, (0.0, -2e3, 0.0)) + spring
    res = solve_static(model, loads, model.clamp(0))
    R = model.reduced_residual(res.p, loads.force(res.e), tangent=False)
    free = np.setdiff1d(np.arange(model.n_p), model.clamp(0))
    assert np.linalg.norm(R[free]) <= 1e-9 * 2e3
    # the spring pulls nodes 1 and 3 together
    gap = lambda e: np.linalg.norm(e[3 * k:3 * k + 3] - e[k:k + 3])
    free_res = solve_static(model, point_load(model, 4, (0.0, -2e3, 0.0)), model.clamp(0))
    assert gap(res.e) < gap(free_res.e)


@pytest.mark.parametrize("element", CRBF)
def test_rigid_rotation_gives_zero_force(element, rng):
    model = _model(element)
    R = EulerXYZ().matrix(np.array([0.7, -1.1, 2.5]))[0]
    e0 = model.e0.reshape(model.beam.nnodes, -1, 3)
    e = (e0 @ R.T)
    e[:, 0] += [0.3, -2.0, 1.0]
    p = model.layout.from_ancf(e.ravel())
    f = model.reduced_residual(p, np.zeros(model.n_e), tangent=False)
    scale = np.abs(model.reduced_residual(_random_state(model, rng, 0.05), np.zeros(model.n_e),
                                          tangent=False)).max()
    assert np.abs(f).max() < 1e-10 * scale


@pytest.mark.parametrize("element", CRBF)
def test_kinetic_energy_of_spinning_beam(element, rng):
    # rigid spin about the origin: T = 1/2 p'^T (B^T M B) p' = 1/2 w.I w exactly
    L, W, H, rho = 1.0, 0.1, 0.05, 7200.0
    model = _model(element, n=4, geom=straight_beam(L, 4, W, H), rho=rho)
    omega = np.array([0.4, -1.3, 2.1])
    R = EulerXYZ().matrix(np.array([0.3, 0.4, -0.2]))[0]  # spin seen at a rotated pose
    e0 = model.e0.reshape(model.beam.nnodes, -1, 3)
    e = e0 @ R.T
    p = model.layout.from_ancf(e.ravel())
    edot = np.cross(omega, e)  # every nodal vector (positions too) turns with omega
    pdot = np.zeros(model.n_p)
    rot = EulerXYZ()
    for k in range(model.beam.nnodes):
        names = model.layout.names(k)
        dofs = model.layout.node_dofs(k)
        th = [dofs[i] for i, nm in enumerate(names) if nm.startswith("theta")]
        pdot[th] = np.linalg.solve(rot.G(p[th])[0], omega)
        pdot[dofs[:3]] = edot[k, 0]
        if "r_x^1" in names:
            i = names.index("r_x^1")
            pdot[dofs[i:i + 3]] = edot[k, 1]
    _, B = model.layout.evaluate(p)
    Mp = (B.T @ model.mass_matrix() @ B).toarray()
    mass = rho * L * W * H
    I0 = np.diag([mass * (W**2 + H**2) / 12, mass * (L**2 / 3 + H**2 / 12),
                  mass * (L**2 / 3 + W**2 / 12)])
    I0[0, 1] = I0[1, 0] = 0.0
    I = R @ I0 @ R.T
    np.testing.assert_allclose(0.5 * pdot @ Mp @ pdot, 0.5 * omega @ I @ omega, rtol=1e-12)
    np.testing.assert_allclose(Mp, Mp.T, atol=1e-14 * np.abs(Mp).max())
    assert np.linalg.eigvalsh(Mp).min() > 0


@pytest.mark.parametrize("element", CRBF)
def test_rotation_parametrisation_does_not_change_the_static_answer(element):
    # same element, same physics: the large-load cantilever must not depend on how rotations are parametrised
    from skfem_crbf.scenes.paper import LARGE_LOAD, solve_cantilever
    a = solve_cantilever(element, 6, LARGE_LOAD, "gcm")["tip_displacement"]
    b = solve_cantilever(element, 6, LARGE_LOAD, "gcm", rotation="rotation_vector")["tip_displacement"]
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
