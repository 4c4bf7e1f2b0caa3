"""Free rigid bodies: free fall, Euler's equations, torque-free rotation, a physical pendulum, statics."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from skfem_crbf import (BeamModel, BeamSystem, Joint, Material, follower_force, free_body, gravity, nodal_moment,
                        point_load, sensors, simulate, solve_static, straight_beam, tip_body)
from skfem_crbf.kinematics.rotations import get_rotation
from skfem_crbf.solvers.genalpha import GeneralizedAlpha

from conftest import iteration_matrix_check, random_rotation

MAT = Material(2e6, 0.3, 500.0)
IB = np.diag([0.4, 0.7, 1.0])  # principal inertias of the test body (kg m^2), distinct


def _model(element, bodies, joints=(), n=2, E=None, **kw):
    mat = MAT if E is None else Material(E, 0.3, 500.0)
    return BeamModel(straight_beam(1.0, n, 0.05, 0.05), element, mat, "ecm", free_bodies=bodies, joints=joints, **kw)


def _body_slots(system, body):
    """Free indices of the body's position and rotation parameters."""
    return np.searchsorted(system.free, system.model.layout.node_dofs(body.node))


class AngularMomentum:
    """The body's angular momentum about the origin, ``m r_c x v_c + omega-part``, from its axes' velocities."""

    def __init__(self, body):
        self.body = body

    def columns(self):
        return {f"L_{a}": "kg m^2/s" for a in "xyz"}

    def measure(self, system, q, v, t):
        e, ed = system.velocities(q, v, t)
        b = self.body
        A, Ad = b.axes(e), b.axes(ed)
        w = 0.5 * sum(np.cross(A[:, i], Ad[:, i]) for i in range(3))
        rc, vc = b.position(e), b.position(ed)
        L = b.mass * np.cross(rc, vc) + A @ b.inertia @ A.T @ w
        return dict(zip(self.columns(), L))


@pytest.mark.parametrize("element", ["crbf18", "crbf12"])
def test_free_fall(element):
    # a body thrown under gravity beside a clamped beam: r = r0 + v0 t + g t^2 / 2, no rotation
    g, r0, v0 = np.array([0.0, -9.81, 0.0]), np.array([3.0, 1.0, 0.0]), np.array([1.0, 2.0, -0.5])
    m = _model(element, [free_body(r0, 2.0, IB, offset=(0.0, -0.3, 0.1))])
    b = m.free_bodies[0]
    s = BeamSystem(m, m.clamp([0, 1, 2]), loads=[gravity(m, g), b.gravity(m.n_e, g)])
    q0, v = s.initial_state()
    v[_body_slots(s, b)[:3]] = v0
    r = simulate(s, 1.0, 0.1, v0=v, h=1e-2, sensors=[sensors.NodePosition(b.node, "b"),
                                                      sensors.NodeRotation(b.node, "rot")])
    t = r.times[:, None]
    got = np.column_stack([r.history[f"b_{a}"] for a in "xyz"])
    np.testing.assert_allclose(got, r0 + v0 * t + 0.5 * g * t ** 2, rtol=0, atol=1e-12)  # measured 2.1e-14
    assert max(np.abs(r.history[f"rot_{a}"]).max() for a in "xyz") < 1e-14


@pytest.mark.parametrize("element, rotation", [("ancf24", "rotation_vector"), ("crbf12", "rotation_vector"),
                                               ("ancf24", "euler_xyz")])
def test_acceleration_solves_euler_equations(element, rotation, rng):
    # at the reference, any frame, offset centre, no load: I_c w' + w x I_c w = 0 and the centre does not
    # accelerate, r'' = -(w' x c + w x (w x c)); with A = A0 R(theta), A0^T w = G(theta) theta' (G(0) = 1),
    # so A0^T w' = theta'' + G'[theta'] theta' (zero for the rotation vector at theta = 0, not for Euler angles)
    R = random_rotation(rng)
    c = np.array([0.1, -0.2, 0.3])
    Ic = R @ IB @ R.T
    m = _model(element, [free_body((2.0, 0.0, 0.0), 1.5, Ic, offset=c, frame=R, rotation=rotation)])
    b = m.free_bodies[0]
    s = BeamSystem(m, m.clamp([0, 1, 2]))
    q, v = s.initial_state()
    w, vr = np.array([0.8, -1.3, 0.5]), np.array([0.2, 0.1, -0.4])
    idx = _body_slots(s, b)
    v[idx[:3]], v[idx[3:]] = vr, R.T @ w
    a = s.acceleration(q, v)
    wd = np.linalg.solve(Ic, -np.cross(w, Ic @ w))
    G, th, x = get_rotation(rotation).G, v[idx[3:]], 1e-5
    Gd = ((G(x * th) - G(-x * th)) / (2 * x))[0]  # central difference: error x^2 |th|^3, far below the tolerance
    np.testing.assert_allclose(R @ (a[idx[3:]] + Gd @ th), wd, rtol=0, atol=1e-9 * np.abs(wd).max())  # 5e-11
    rdd = -(np.cross(wd, c) + np.cross(w, np.cross(w, c)))
    np.testing.assert_allclose(a[idx[:3]], rdd, rtol=0, atol=1e-12 * np.abs(rdd).max())
    # the kinetic energy of this rigid motion: m |v_c|^2 / 2 + w . I_c w / 2
    vc = vr + np.cross(w, c)
    T = s.energies(q, v)["energy_kinetic"]
    assert T == pytest.approx(0.5 * 1.5 * vc @ vc + 0.5 * w @ Ic @ w, rel=1e-12)


def test_torque_free_rotation_conserves_energy_and_momentum():
    # spin mostly about the intermediate axis (unstable: the body tumbles), rho_inf = 1, no load
    m = _model("crbf18", [free_body((2.0, 0.0, 0.0), 1.5, IB, offset=(0.1, 0.0, -0.05))])
    b = m.free_bodies[0]
    s = BeamSystem(m, m.clamp([0, 1, 2]))
    q, v = s.initial_state()
    idx = _body_slots(s, b)
    v[idx[3:]] = [0.05, 2.0, 0.05]
    L = AngularMomentum(b)
    # a tight Newton tolerance leaves the scheme's own error, second order in h (measured 1.2e-5, 3.5e-6,
    # 9.4e-7 of |L| for h = 8, 4, 2 ms; with the default tol the Newton error dominates at about 3e-5)
    r = simulate(s, 2.0, 0.05, v0=v, h=4e-3, rho_inf=1.0, tol=1e-13, sensors=[sensors.Energy(), L,
                                                                               sensors.NodeRotation(b.node, "rot")])
    T = r.history["energy_kinetic"]
    Lh = np.column_stack([r.history[f"L_{a}"] for a in "xyz"])
    assert np.ptp(T) < 2e-6 * T[0]  # measured 5.3e-7
    assert np.abs(Lh - Lh[0]).max() < 1e-5 * np.linalg.norm(Lh[0])  # measured 3.5e-6
    assert max(np.abs(r.history[f"rot_{a}"]).max() for a in "xyz") > 3.0  # it did tumble


def test_spin_about_a_principal_axis_is_steady():
    # w = 2.5 rad/s about the body's third (largest) axis: the rotation vector is w t along it
    R = random_rotation(np.random.default_rng(5))
    m = _model("crbf18", [free_body((2.0, 0.0, 0.0), 1.5, R @ IB @ R.T, frame=R)])
    b = m.free_bodies[0]
    s = BeamSystem(m, m.clamp([0, 1, 2]))
    q, v = s.initial_state()
    v[_body_slots(s, b)[3:]] = [0.0, 0.0, 2.5]
    r = simulate(s, 1.0, 0.1, v0=v, h=1e-2, rho_inf=1.0, sensors=[sensors.NodeRotation(b.node, "rot")])
    got = np.column_stack([r.history[f"rot_{a}"] for a in "xyz"])
    np.testing.assert_allclose(got, np.outer(r.times * 2.5, R[:, 2]), rtol=0, atol=1e-10)  # measured 4e-15


def _physical_pendulum(theta0, I_O, mgd, times):
    sol = solve_ivp(lambda t, y: [y[1], -mgd / I_O * np.sin(y[0])], (0, times[-1]), [theta0, 0.0],
                    t_eval=times, rtol=1e-11, atol=1e-12)
    return sol.y[0]


@pytest.mark.parametrize("element", ["crbf18", "crbf12"])
def test_physical_pendulum_on_a_spherical_joint_to_ground(element):
    # a body hinged at its node to ground, centre d = 0.4 m away, released 60 degrees from the vertical:
    # theta'' = -(m g d / I_O) sin(theta), I_O = I_c + m d^2 about the swing axis
    mass, d, g = 2.0, 0.4, 9.81
    th0 = np.radians(60.0)
    c = d * np.array([np.sin(th0), -np.cos(th0), 0.0])
    m = _model(element, [free_body((3.0, 0.0, 0.0), mass, IB, offset=c)])
    b = m.free_bodies[0]
    gv = (0.0, -g, 0.0)
    s = BeamSystem(m, np.concatenate([m.clamp([0, 1, 2]), m.spherical_joint(b.node)]),
                   loads=[b.gravity(m.n_e, gv)])
    r = simulate(s, 1.5, 0.05, h=2e-3, rho_inf=1.0, sensors=[sensors.BodyPosition(b, "c")])
    th = np.arctan2(r.history["c_x"] - 3.0, -r.history["c_y"])
    ref = _physical_pendulum(th0, IB[2, 2] + mass * d * d, mass * g * d, r.times)
    assert np.abs(th - ref).max() < 2e-5  # rad; measured 3.6e-6 (both elements: the beam is clamped)
    assert np.abs(r.history["c_z"]).max() < 1e-12


@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
def test_reaction_of_a_body_hanging_at_rest_is_its_weight(element):
    # the body hangs below its hinge to ground: it stays at rest, and the hinge carries m g
    m = _model(element, [free_body((2.0, 0.0, 0.0), 2.0, IB, offset=(0.0, -0.4, 0.0))])
    b = m.free_bodies[0]
    s = BeamSystem(m, np.concatenate([m.clamp([0, 1, 2]), m.spherical_joint(b.node)]),
                   loads=[b.gravity(m.n_e, (0.0, -9.81, 0.0))])
    r = simulate(s, 0.2, 0.1, h=1e-2, sensors=[sensors.JointReaction(b.node, "R"), sensors.BodyPosition(b, "c")])
    np.testing.assert_allclose(np.column_stack([r.history[f"R_{a}"] for a in "xyz"]), [[0.0, 2.0 * 9.81, 0.0]] * 3,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.history["c_y"], -0.4, rtol=0, atol=1e-14)


def test_body_on_a_stiff_beam_tip_swings_as_a_pendulum():
    # a body on a spherical joint at the tip of a stiff clamped beam: the compound pendulum of test above
    mass, d, g = 2.0, 0.4, 9.81
    th0 = np.radians(30.0)
    c = d * np.array([np.sin(th0), -np.cos(th0), 0.0])
    m = _model("crbf18", [free_body((1.0, 0.0, 0.0), mass, IB, offset=c)], joints=[Joint("spherical", 2, 3)],
               E=2e12)
    b = m.free_bodies[0]
    gv = (0.0, -g, 0.0)
    s = BeamSystem(m, m.clamp(0), loads=[b.gravity(m.n_e, gv)])
    r = simulate(s, 1.0, 0.05, h=2e-3, rho_inf=1.0,
                 sensors=[sensors.BodyPosition(b, "c"), sensors.NodePosition(2, "tip")])
    th = np.arctan2(r.history["c_x"] - r.history["tip_x"], r.history["tip_y"] - r.history["c_y"])
    ref = _physical_pendulum(th0, IB[2, 2] + mass * d * d, mass * g * d, r.times)
    assert np.abs(th - ref).max() < 5e-5  # rad; measured 1.6e-5


@pytest.mark.parametrize("element, kind", [("crbf18", "spherical"), ("crbf12", "revolute")])
def test_body_hanging_on_a_beam_tip_statics(element, kind):
    # a body on a spherical joint (or a hinge about z) at a cantilever's tip: it hangs straight below the
    # joint, which carries its weight and no moment, so the tip moves as under a point load m g
    mass, g = 3.0, (0.0, -9.81, 0.0)
    rot = "euler_xyz" if kind == "revolute" else "rotation_vector"
    m = _model(element, [free_body((1.0, 0.0, 0.0), mass, IB, offset=(0.0, -0.5, 0.0), rotation=rot)],
               joints=[Joint(kind, 4, 5)], n=4, E=2e9, integration="selective", rotation=rot)
    b = m.free_bodies[0]
    # on the spherical joint the spin about the vertical is neutral (no stiffness): hold it
    hold = m.dofs(b.node, ["theta^2"]) if kind == "spherical" else []
    res = solve_static(m, b.gravity(m.n_e, g), np.concatenate([m.clamp(0), hold]))
    same = _model(element, [], n=4, E=2e9, integration="selective", rotation=rot)
    ref = solve_static(same, point_load(same, 4, mass * np.array(g)), same.clamp(0))
    tip = m.node_position(res.e, 4)
    np.testing.assert_allclose(tip, same.node_position(ref.e, 4), rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.position(res.e), tip + [0.0, -0.5, 0.0], rtol=0, atol=1e-12)
    assert tip[1] < -1e-3  # it did bend


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
def test_iteration_matrix_with_a_free_body(element, rng):
    # a body on a spherical joint at the tip, under gravity, a follower moment on its axes and a follower force
    rot = {"rotation": "euler_xyz"} if element.startswith("crbf") else {}
    m = _model(element, [free_body((1.0, 0.0, 0.0), 1.5, IB, offset=(0.1, -0.2, 0.05), rotation="euler_xyz")],
               joints=[Joint("spherical", 2, 3)], **rot)
    b = m.free_bodies[0]
    g = (0.0, -9.81, 0.0)
    s = BeamSystem(m, m.clamp(0), loads=[gravity(m, g), b.gravity(m.n_e, g),
                                         nodal_moment(m, b.node, (0.3, -0.2, 0.5), follower=True),
                                         follower_force(m, b.node, (0.5, 0.2, -0.3))])
    q = s.p_ref[s.free] + 0.05 * rng.standard_normal(s.n)
    iteration_matrix_check(s, q, np.zeros(s.n), rng.standard_normal(s.n), rng.standard_normal(s.n))
    # the velocity term 2 B^T M H[q'] against differences of the residual in q'
    from skfem_crbf.model.linalg import band_to_dense
    v, qdd, dv = (rng.standard_normal(s.n) for _ in range(3))
    S0, S1 = (band_to_dense(s.residual(q, v, qdd, tangent=True, beta_p=0.0, gamma_p=gp)[1],
                            s.assembler.kl, s.assembler.ku) for gp in (0.0, 1.0))
    x = 1e-6
    fd = (s.residual(q, v + x * dv, qdd) - s.residual(q, v - x * dv, qdd)) / (2 * x)
    np.testing.assert_allclose((S1 - S0) @ dv, fd, rtol=0, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf12"])
def test_compiled_step_equals_numpy_path_with_a_free_body(element):
    # a body on a spherical joint at the tip of a flexible beam, under gravity: the compiled step (the
    # pseudo-element's mass in the same element loop) takes the NumPy path's steps and reaches its states
    rot = {"rotation": "rotation_vector"} if element.startswith("crbf") else {}
    m = _model(element, [free_body((1.0, 0.0, 0.0), 1.5, IB, offset=(0.1, -0.2, 0.05))],
               joints=[Joint("spherical", 2, 3)], **rot)
    b = m.free_bodies[0]
    g = (0.0, -9.81, 0.0)
    s = BeamSystem(m, m.clamp(0), loads=[gravity(m, g), b.gravity(m.n_e, g)])
    runs = [simulate(s, 0.1, 0.01, h=2e-3, compiled=c, rotation_warning=False,
                     sensors=[sensors.NodePosition(b.node, "body")]) for c in (False, True)]
    assert runs[1].stats["compiled_step"] and not runs[0].stats["compiled_step"]
    for key in ("steps", "newton_iterations", "factorizations"):
        assert runs[1].stats[key] == runs[0].stats[key]
    for col in ("body_x", "body_y", "body_z"):
        np.testing.assert_allclose(runs[1].history[col], runs[0].history[col], rtol=0, atol=1e-10)


def test_free_body_input_errors():
    with pytest.raises(ValueError, match="body position"):
        free_body((0.0, 1.0), 1.0, IB)
    with pytest.raises(ValueError, match="body mass"):
        free_body((0.0, 0.0, 0.0), 0.0, IB)
    with pytest.raises(ValueError, match="not physical"):
        free_body((0.0, 0.0, 0.0), 1.0, np.diag([1.0, 1.0, 3.0]))
    with pytest.raises(ValueError, match="positive definite"):
        free_body((0.0, 0.0, 0.0), 1.0, np.diag([1.0, 1.0, 0.0]))
    with pytest.raises(ValueError, match="3 x 3 tensor"):
        free_body((0.0, 0.0, 0.0), 1.0, [[1.0, 0.0], [0.0, 1.0, 2.0]])
    with pytest.raises(ValueError, match="body frame"):
        free_body((0.0, 0.0, 0.0), 1.0, IB, frame=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="unknown rotation parametrisation"):
        free_body((0.0, 0.0, 0.0), 1.0, IB, rotation="quaternion")
    with pytest.raises(ValueError, match="free_bodies: .* is not a free body"):
        _model("crbf18", [(0.0, 0.0, 0.0)])
    m = _model("crbf12", [free_body((1.0, 0.0, 0.0), 1.0, IB)])
    with pytest.raises(ValueError, match="node indices must lie in \\[0, 3\\]"):
        m.nodes(4)  # the helper node of the linear parent is not the user's
    with pytest.raises(ValueError, match="free body's node"):
        tip_body(m, 3, 1.0)
    with pytest.raises(ValueError, match="free bodies join its systems by themselves"):
        BeamSystem(m, m.clamp(0), bodies=m.free_bodies)
    with pytest.raises(ValueError, match="the mesh has nodes 0..3"):
        _model("crbf12", [free_body((1.0, 0.0, 0.0), 1.0, IB)], joints=[Joint("spherical", 2, 4)])


def _scene(**body):
    free = {"type": "free", "name": "bob", "position": [1.0, 0.0, 0.0], "mass": 2.0,
            "inertia": IB.tolist(), "offset": [0.2, -0.3, 0.0]}
    free.update(body)
    return {"beam": {"length": 1.0, "elements": 2, "element": "crbf18", "width": 0.05, "height": 0.05,
                     "material": {"E": 2e12, "nu": 0.3, "rho": 500.0}},
            "supports": [{"node": "root", "type": "clamp"}],
            "joints": [{"type": "spherical", "a": "tip", "b": {"body": "bob"}}],
            "bodies": [free], "loads": [{"type": "gravity", "g": [0.0, -9.81, 0.0]}],
            "sensors": [{"type": "body", "body": "bob"}, {"type": "rotation", "node": {"body": "bob"}}],
            "simulation": {"t_end": 0.1, "dt_out": 0.05, "options": {"h": 5e-3}}}


def test_scene_free_body_equals_the_api():
    from skfem_crbf.scenes.scene_file import load_scene
    scene = load_scene(_scene())
    r = simulate(scene.system, scene.t_end, scene.dt_out, sensors=scene.sensors, **scene.options)
    m = BeamModel(straight_beam(1.0, 2, 0.05, 0.05), "crbf18", Material(2e12, 0.3, 500.0), "ecm",
                  free_bodies=[free_body((1.0, 0.0, 0.0), 2.0, IB, offset=(0.2, -0.3, 0.0))],
                  joints=[Joint("spherical", 2, 3)])
    b, g = m.free_bodies[0], (0.0, -9.81, 0.0)
    s = BeamSystem(m, m.clamp(0), loads=[gravity(m, g), b.gravity(m.n_e, g)])
    ref = simulate(s, 0.1, 0.05, sensors=[sensors.BodyPosition(b, "bob")], h=5e-3)
    np.testing.assert_allclose(r.history["bob_y"], ref.history["bob_y"], rtol=0, atol=1e-14)
    assert r.history["bob_y"][-1] < -0.3 - 1e-3 and abs(r.history["rotation_z"][-1]) > 1e-2  # it swung


def test_scene_free_body_errors():
    from skfem_crbf.scenes.scene_file import load_scene
    from skfem_crbf.scenes.scene_keys import SceneError
    with pytest.raises(SceneError, match=r"^scene.bodies\[0\]: unknown key 'node'"):
        load_scene(_scene(node="tip"))
    with pytest.raises(SceneError, match=r"^scene.bodies\[0\]: a free body needs inertia or sphere_radius"):
        load_scene(_scene(inertia=None))
    with pytest.raises(SceneError, match=r"^scene.bodies\[0\].type: "):
        load_scene(_scene(type="floating"))
    with pytest.raises(SceneError, match=r"^scene.bodies\[0\]: a free body's inertia must be positive definite"):
        load_scene(_scene(inertia=np.diag([1.0, 1.0, 0.0]).tolist()))
    data = _scene()
    data["joints"][0]["b"] = {"body": "alice"}
    with pytest.raises(SceneError, match=r"^scene.joints\[0\].b.body: no free body called 'alice'"):
        load_scene(data)


def test_docs_snippet_runs(capsys):
    # docs/multibody.md's free-body script as printed, on a shorter run
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "docs" / "multibody.md").read_text()
    code = [c for c in re.findall(r"```python\n(.*?)```", text, re.S) if "free_body" in c]
    assert len(code) == 1
    exec(compile(code[0].replace("simulate(system, 0.5,", "simulate(system, 0.05,"), "multibody.md", "exec"), {})
    x, y = map(float, capsys.readouterr().out.split())
    assert np.hypot(x - 1.2, y + 0.3) < 0.05  # the body has barely moved from its start in 0.05 s
