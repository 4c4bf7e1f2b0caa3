"""Rigid bodies on nodes: exact rigid-motion kinetic energy, the static string force, a compound pendulum."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, sensors, simulate, solve_static, straight_beam
from skfem_crbf.kinematics.rotations import skew
from skfem_crbf.model.bodies import sphere_inertia, tip_body

ELEMENTS = ["ancf24", "crbf18", "crbf14", "linbeam18", "crbf12"]


@pytest.mark.parametrize("element", ELEMENTS)
def test_body_kinetic_energy_of_rigid_motion(element):
    # a rigid motion (translation v0 plus rotation w about the node) of an offset body with a full inertia
    # tensor: T = m |v0 + w x c|^2 / 2 + w . I_c w / 2, to round-off
    m = BeamModel(straight_beam(1.0, 3, 0.1, 0.1, direction=(1, 2, 0.5)), element, Material(1e6, 0.0, 1.0), "ecm")
    Ic = np.array([[0.3, 0.05, 0.0], [0.05, 0.2, 0.02], [0.0, 0.02, 0.25]])
    c = np.array([0.1, -0.2, 0.05])
    body = tip_body(m, 3, 2.5, Ic, offset=c)
    s = BeamSystem(m, bodies=[body])
    Mb = (s.M - m.mass_matrix()).toarray()
    v0, w = np.array([0.4, -1.0, 0.3]), np.array([0.7, 0.2, -1.1])
    r_node = m.node_position(m.e0, 3)
    E = m.e0.reshape(m.layout.nnodes, -1, 3)
    ed = np.einsum("ij,kaj->kai", skew(w), E)  # gradients turn with w
    ed[:, 0] = v0 + np.cross(w, E[:, 0] - r_node)  # positions: translation plus rotation about the node
    T = 0.5 * ed.ravel() @ Mb @ ed.ravel()
    vc = v0 + np.cross(w, c)
    assert T == pytest.approx(0.5 * 2.5 * vc @ vc + 0.5 * w @ Ic @ w, rel=1e-12)
    np.testing.assert_allclose(body.position(m.e0), r_node + c, atol=1e-14)


@pytest.mark.parametrize("element", ["ancf24", "crbf12"])
def test_hanging_tip_mass_string_force(element):
    # a beam hanging along -x under gravity with a tip mass M; the string force N(X) = g (M + rho A (L - X))
    # stretches a Saint Venant-Kirchhoff bar (nu = 0) by lambda with E A lambda (lambda^2 - 1) / 2 = N
    # (to first order u_tip = (M + m / 2) g L / (E A))
    E, A, L, rho, g, M = 2e9, 1e-4, 2.0, 1000.0, 9.81, 30.0
    m = BeamModel(straight_beam(L, 4, 1e-2, 1e-2), element, Material(E, 0.0, rho), "ecm")
    body = tip_body(m, 4, M)
    gv = (g, 0.0, 0.0)
    # hold the root's position and section, not r_x (a clamp on r_x would hold the root's axial strain at zero)
    names = [n for n in ("r", "r_y", "r_z", "theta") if any(x.startswith(n) for x in m.layout.names(0))]
    res = solve_static(m, [gravity(m, gv), body.gravity(m.n_e, gv)], m.dofs(0, names))
    u = m.node_position(m.to_ancf(res.p), 4)[0] - L
    X, w = np.polynomial.legendre.leggauss(20)
    X, w = L * (X + 1) / 2, L * w / 2
    lam = [brentq(lambda a, N=N: E * A * a * (a * a - 1) / 2 - N, 1.0, 1.1) for N in g * (M + rho * A * (L - X))]
    assert u == pytest.approx(w @ (np.array(lam) - 1), rel=1e-6)


def _rigid_pendulum(L, h, m_beam, M, R, t_eval, g=9.81):
    """Rigid rod (square section h) pinned at one end with a sphere at the other, released horizontal."""
    I_O = m_beam * (L ** 2 / 3 + h ** 2 / 12) + M * (L ** 2 + 0.4 * R ** 2)
    arm = g * (m_beam * L / 2 + M * L)
    sol = solve_ivp(lambda t, y: [y[1], -arm * np.cos(y[0]) / I_O], (0, t_eval[-1]), [0.0, 0.0],
                    t_eval=t_eval, rtol=1e-11, atol=1e-12)
    return L * np.cos(sol.y[0]), L * np.sin(sol.y[0])


@pytest.mark.parametrize("element", ["ancf24", "crbf12"])
def test_stiff_tip_mass_pendulum_is_a_compound_pendulum(element):
    # the thin pendulum's geometry with a tip sphere of the beam's mass, made stiff: it swings as a rigid body
    L, h, rho, R = 1.0, 0.02, 7200.0, 0.05
    m_beam = rho * h * h * L
    m = BeamModel(straight_beam(L, 4, h, h), element, Material(2e12, 0.3, rho), "ecm")
    body = tip_body(m, 4, m_beam, sphere_inertia(m_beam, R))
    g = (0.0, -9.81, 0.0)
    s = BeamSystem(m, m.spherical_joint(0), loads=[gravity(m, g), body.gravity(m.n_e, g)], bodies=[body])
    r = simulate(s, 0.6, 0.02, sensors=[sensors.NodePosition(4, "tip")], h=1e-3, rho_inf=0.8,
                 rotation_warning=False)
    x, y = _rigid_pendulum(L, h, m_beam, m_beam, R, r.times)
    err = np.hypot(r.history["tip_x"] - x, r.history["tip_y"] - y)
    assert err.max() < 1e-4 * L  # measured 4e-6 (ANCF24) and 6e-6 (CRBF12)


def test_body_input_errors():
    m = BeamModel(straight_beam(1.0, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.0, 1.0), "ecm")
    with pytest.raises(ValueError, match="one node"):
        tip_body(m, [0, 1], 1.0)
    with pytest.raises(ValueError, match="body mass"):
        tip_body(m, 2, -1.0)
    with pytest.raises(ValueError, match="not physical"):
        tip_body(m, 2, 1.0, np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(ValueError, match="symmetric"):
        tip_body(m, 2, 1.0, [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
