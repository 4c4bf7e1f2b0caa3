"""Beams given by section properties: stiffnesses of the mapped continuum, the section mass rule, errors."""
from pathlib import Path

import numpy as np
import pytest

from skfem_crbf import (BeamModel, BeamSection, Material, beam_model_from_section, continuum_section,
                        gravity, point_load, solve_static, straight_beam)

#: Simo & Vu-Quoc 1986 (spin-up) and 1988 (flying spaghetti), as in issue 13, item 8
SPIN_UP = BeamSection(EA=2.8e7, GA=1e7, EIy=1.4e4, EIz=1.4e4, GJ=1.4e4, rhoA=1.2, rhoIy=6e-4, rhoIz=6e-4)
SPAGHETTI = BeamSection(EA=1e4, GA=1e4, EIy=500, EIz=500, GJ=500, rhoA=1.0, rhoIy=10, rhoIz=10)
#: an unequal section, and one whose shear is too soft for a Poisson ratio below NU_MAX
RECT = BeamSection(EA=1e6, GA=4e5, EIy=2e3, EIz=5e3, GJ=1e3, rhoA=2.0, rhoIy=0.03, rhoIz=0.002)
SOFT_SHEAR = BeamSection(EA=1e6, GA=1e5, EIy=2e3, EIz=2e3, GJ=1e3, rhoA=1.0)
SECTIONS = {"spin_up": SPIN_UP, "spaghetti": SPAGHETTI, "rect": RECT, "soft_shear": SOFT_SHEAR}
DOC = Path(__file__).parents[1] / "docs" / "theory.md"


def _state(model, fields):
    """ANCF vector with node values ``fields[name](x)`` (3-vectors) for every nodal coordinate name."""
    x = model.beam.s
    return np.stack([np.column_stack(fields[n](x)) for n in model.elem.dofnames], axis=1).ravel()


def _modes(g):
    """Prescribed small deformations of a beam along X of size ``g``: (name, fields, stiffness key)."""
    one, zero = (lambda x: np.ones_like(x)), (lambda x: np.zeros_like(x))
    ex = lambda x: (one(x), zero(x), zero(x))
    ey = lambda x: (zero(x), one(x), zero(x))
    ez = lambda x: (zero(x), zero(x), one(x))
    return {
        # r = (x, g x, 0) with the sections unturned: uniform xy shear g (xz for the second)
        "GA_y": {"r": lambda x: (x, g * x, zero(x)), "r_x": lambda x: (one(x), g * one(x), zero(x)),
                 "r_y": ey, "r_z": ez},
        "GA_z": {"r": lambda x: (x, zero(x), g * x), "r_x": lambda x: (one(x), zero(x), g * one(x)),
                 "r_y": ey, "r_z": ez},
        # uniform curvature g about z (the section turns with the centreline) and about y
        "EIz": {"r": lambda x: (x, g * x**2 / 2, zero(x)), "r_x": lambda x: (one(x), g * x, zero(x)),
                "r_y": lambda x: (-g * x, one(x), zero(x)), "r_z": ez},
        "EIy": {"r": lambda x: (x, zero(x), g * x**2 / 2), "r_x": lambda x: (one(x), zero(x), g * x),
                "r_y": ey, "r_z": lambda x: (-g * x, zero(x), one(x))},
        # uniform twist rate g
        "GJ": {"r": lambda x: (x, zero(x), zero(x)), "r_x": ex,
               "r_y": lambda x: (zero(x), one(x), g * x), "r_z": lambda x: (zero(x), -g * x, one(x))},
    }


@pytest.mark.parametrize("model", ["ecm", "gcm"])
@pytest.mark.parametrize("name", list(SECTIONS))
def test_element_stiffnesses_are_the_section_values(name, model):
    # the strain energy of a prescribed uniform shear, curvature or twist g over length L is
    # 1/2 S g^2 L with S the stiffness the elements actually have; it must be GA, EIy, EIz of the
    # section (GA times the reported mismatch where nu was limited) and, for torsion, GJ times the
    # reported ratio; the states are exact in the ANCF24 basis, the energy is exact to O(g^2)
    s = SECTIONS[name]
    cs = continuum_section(s, model)
    L = 3.0
    m = beam_model_from_section(s, L, 4, "ancf24", model)
    expected = {"GA_y": s.GA * cs.mismatches.get("GA", 1.0), "EIz": s.EIz, "EIy": s.EIy,
                "GJ": s.GJ * cs.mismatches["GJ"]}
    expected["GA_z"] = expected["GA_y"]
    for mode, fields in _modes(1e-6 / L).items():
        g = 1e-6 / L
        U = m.strain_energy(_state(m, fields))
        assert U == pytest.approx(0.5 * expected[mode] * g**2 * L, rel=1e-7), mode
    # only the soft shear on the GCM misses GA (nu limited to NU_MAX); the ECM has no Poisson ratio and
    # takes k = 2 GA / EA
    assert ("GA" in cs.mismatches) == (name == "soft_shear" and model == "gcm")
    if model == "ecm":
        assert cs.material.nu == 0.0 and cs.k == pytest.approx(2 * s.GA / s.EA, rel=1e-14)
    elif name == "soft_shear":
        assert cs.material.nu == 0.45


@pytest.mark.parametrize("model", ["ecm", "gcm"])
@pytest.mark.parametrize("name", ["spaghetti", "rect"])
def test_axial_pull_and_tip_force(name, model):
    # static solutions on ANCF24: a pull P (strain 1e-8) of a bar supported against rigid motion only
    # gives F L / EA to O(strain); a transverse tip force on a Timoshenko clamp (r, r_y, r_z fixed,
    # the centreline slope free) gives P L^3 / (3 EI) + P L / GA, approached at O(h^2)
    s = SECTIONS[name]
    GA = s.GA * continuum_section(s, model).mismatches.get("GA", 1.0)
    L = 10.0
    errors = {}
    for n in (16, 32):
        m = beam_model_from_section(s, L, n, "ancf24", model)
        tip = m.beam.nnodes - 1
        rx, ry, rz = (m.dofs(0, [d]) for d in ("r_x", "r_y", "r_z"))
        supports = np.concatenate([m.dofs(0, ["r"]), rx[1:], ry[[0, 2]], rz[:1]])
        P = 1e-8 * s.EA
        u = m.node_position(solve_static(m, point_load(m, tip, (P, 0, 0)), supports).e, tip)[0] - L
        assert u == pytest.approx(P * L / s.EA, rel=1e-7)
        clamp = m.dofs(0, ["r", "r_y", "r_z"])
        for k, EI in ((1, s.EIz), (2, s.EIy)):
            P = 1e-7 * EI / L**2
            force = np.zeros(3)
            force[k] = P
            u = m.node_position(solve_static(m, point_load(m, tip, force), clamp).e, tip)[k]
            errors[n, k] = u / (P * L**3 / (3 * EI) + P * L / GA) - 1
    for k in (1, 2):
        assert abs(errors[32, k]) < 3e-4
        assert 3.5 < errors[16, k] / errors[32, k] < 4.5  # second order: the limit is the Timoshenko value


@pytest.mark.parametrize("model", ["ecm", "gcm"])
@pytest.mark.parametrize("element", ["ancf24", "linbeam18"])
@pytest.mark.parametrize("name", ["spaghetti", "rect", "soft_shear"])
def test_rigid_rotation_kinetic_energy_and_mass(element, name, model):
    # a rigid rotation at rate w about an axis through the end x = 0: v = w a x (X - X0), so
    # T = 1/2 w^2 (rhoA L^3 / 3 + rhoI_a L) about a section axis a (y or z), 1/2 w^2 (rhoIy + rhoIz) L
    # about the beam axis; a translation at unit speed: T = 1/2 rhoA L (the rule keeps rhoA); the soft
    # shear section gives no rho I: those of a homogeneous section, rhoA EI / EA, on either model
    s = SECTIONS[name]
    L, w = 2.5, 0.7
    direction, normal = np.array([1.0, 2.0, 2.0]) / 3, np.array([0.0, 1.0, -1.0])
    m = beam_model_from_section(s, L, 5, element, model, origin=(0.3, -0.2, 0.1), direction=direction,
                                normal=normal)
    M = m.mass_matrix()
    E0 = m.e0.reshape(m.beam.nnodes, -1, 3)
    t, d2, d3 = m.beam.frames[0].T
    rhoIy, rhoIz = s.rotary_inertia
    for axis, rhoI in ((d2, rhoIy), (d3, rhoIz), (t, None)):
        ed = np.cross(w * axis, E0)  # gradients turn with w
        ed[:, 0] = np.cross(w * axis, E0[:, 0] - m.beam.X[0])
        T = 0.5 * ed.ravel() @ M @ ed.ravel()
        exact = 0.5 * w**2 * ((rhoIy + rhoIz) * L if rhoI is None else s.rhoA * L**3 / 3 + rhoI * L)
        assert T == pytest.approx(exact, rel=1e-10)
    v = np.zeros_like(E0)
    v[:, 0] = direction
    assert v.ravel() @ M @ v.ravel() == pytest.approx(s.rhoA * L, rel=1e-12)
    # gravity depends on rhoA only: its work on a unit translation is rhoA L g
    g = np.array([0.0, 0.0, -9.81])
    v[:, 0] = (0.0, 0.0, 1.0)
    assert v.ravel() @ gravity(m, g).force(m.e0, 0.0) == pytest.approx(-9.81 * s.rhoA * L, rel=1e-12)
    # the element blocks are what the assembled matrix holds
    np.testing.assert_allclose(m._assemble_matrix(m.element_mass()).toarray(), M.toarray(), rtol=0, atol=1e-14)


def test_rotary_inertia_option_and_describe():
    beam = straight_beam(2.0, 3, 0.2, 0.1)
    mat = Material(1e7, 0.3, 500.0)
    plain = BeamModel(beam, "ancf24", mat, "ecm")
    # the homogeneous values given explicitly change nothing (to round-off)
    same = BeamModel(beam, "ancf24", mat, "ecm", rotary_inertia=(500 * 0.2 * 0.1**3 / 12, 500 * 0.1 * 0.2**3 / 12))
    np.testing.assert_allclose(same.mass_matrix().toarray(), plain.mass_matrix().toarray(), rtol=1e-14, atol=1e-16)
    assert plain.describe()["rotary_inertia"] is None
    assert same.describe()["rotary_inertia"] == pytest.approx([500 * 0.2 * 0.1**3 / 12, 500 * 0.1 * 0.2**3 / 12])
    spag = beam_model_from_section(SPAGHETTI, 10.0, 4)
    assert spag.describe()["rotary_inertia"] == [10.0, 10.0]
    assert continuum_section(SPAGHETTI).rotary_inertia_scale == pytest.approx((200.0, 200.0), rel=1e-12)
    assert continuum_section(SPIN_UP).rotary_inertia_scale == pytest.approx((1.0, 1.0), rel=1e-12)


@pytest.mark.parametrize("call, message", [
    (lambda: BeamSection(0.0, 1, 1, 1, 1, 1), "BeamSection: EA must be > 0"),
    (lambda: BeamSection(1, -1, 1, 1, 1, 1), "BeamSection: GA must be > 0"),
    (lambda: BeamSection(1, 1, np.nan, 1, 1, 1), "BeamSection: EIy must be a finite number"),
    (lambda: BeamSection(1, 1, 1, "2", 1, 1), "BeamSection: EIz must be a number"),
    (lambda: BeamSection(1, 1, 1, 1, True, 1), "BeamSection: GJ must be a number"),
    (lambda: BeamSection(1, 1, 1, 1, 1, -1), "BeamSection: rhoA must be >= 0"),
    (lambda: BeamSection(1, 1, 1, 1, 1, 1, rhoIy=0.0), "BeamSection: rhoIy must be > 0"),
    (lambda: BeamSection(1, 1, 1, 1, 1, 0.0, rhoIz=1.0), "BeamSection: rhoIz needs a positive rhoA"),
    (lambda: continuum_section(SPIN_UP, "abc"), "unknown elastic model"),
    (lambda: continuum_section(SPIN_UP, "ecm", k=0), "shear correction factor k must be > 0"),
    (lambda: continuum_section("EA=1"), "section must be a BeamSection"),
    (lambda: beam_model_from_section(SPIN_UP, 10.0, 4, k2=1.0), "sets k2 from the section"),
    (lambda: BeamModel(straight_beam(1, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.3, 1.0),
                       rotary_inertia=(1.0,)), "rotary_inertia must be two numbers"),
    (lambda: BeamModel(straight_beam(1, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.3, 1.0),
                       rotary_inertia=(1.0, -2.0)), "rotary_inertia rhoIz must be > 0"),
    (lambda: BeamModel(straight_beam(1, 2, 0.1, 0.1), "ancf24", Material(1e6, 0.3),
                       rotary_inertia=(1.0, 1.0)), "rotary_inertia needs a positive density"),
])
def test_invalid_input_one_line_errors(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert message in str(info.value) and "\n" not in str(info.value)


def mapping_table() -> str:
    """The table of docs/theory.md, "Beams given by section properties", from continuum_section."""
    rows = ["| case | model | W = H (m) | E (Pa) | nu | rho (kg/m^3) | k | rho I / homogeneous | GJ model / GJ |",
            "|---|---|---|---|---|---|---|---|---|"]
    for case, s in (("spin-up", SPIN_UP), ("flying spaghetti", SPAGHETTI)):
        for model in ("ecm", "gcm"):
            c = continuum_section(s, model)
            assert c.width == pytest.approx(c.height, rel=1e-14)
            rows.append(f"| {case} | {model.upper()} | {c.width:.5g} | {c.material.E:.5g} | {c.material.nu:.4g} "
                        f"| {c.material.rho:.5g} | {c.k:.4g} | {c.rotary_inertia_scale[0]:.4g} "
                        f"| {c.mismatches['GJ']:.4g} |")
    return "\n".join(rows)


def test_theory_doc_states_the_computed_mapping():
    # the numbers in the documentation are these function values, not typed by hand
    assert mapping_table() in DOC.read_text()


def saint_venant_ratios() -> dict:
    """Torsional stiffness of the paper's 0.5 m x 0.1 m cantilever (GCM, ECM) over Saint-Venant's G J."""
    from skfem_crbf.scenes.paper import CANTILEVER, cantilever_model
    b, t = CANTILEVER["width"], CANTILEVER["height"]
    n = np.arange(1, 400, 2)  # Timoshenko & Goodier's series for the rectangle, b / t = 5
    J = b * t**3 / 3 * (1 - 192 / np.pi**5 * t / b * np.sum(np.tanh(n * np.pi * b / (2 * t)) / n**5))
    out = {}
    for model in ("gcm", "ecm"):
        m = cantilever_model("ancf24", 4, model)
        g = 1e-6 / m.beam.length
        U = m.strain_energy(_state(m, _modes(g)["GJ"]))
        out[model] = 2 * U / (g**2 * m.beam.length) / (m.material.mu * J)
    return out


def test_torsion_of_the_paper_cantilever_against_saint_venant():
    # the linear section field twists with G (Iy + Iz) (GCM) and 5/6 of it (ECM): measured by the energy
    # of a uniform twist, against Saint-Venant's J = 0.2913 b t^3 of the 5:1 rectangle
    r = saint_venant_ratios()
    Ip_over_J = (0.5 * 0.1**3 + 0.1 * 0.5**3) / 12 / (0.29131675 * 0.5 * 0.1**3)
    assert r["gcm"] == pytest.approx(Ip_over_J, rel=1e-6)
    assert r["ecm"] == pytest.approx(5 / 6 * Ip_over_J, rel=1e-6)
    assert f"{r['gcm']:.3g} times (GCM) and {r['ecm']:.3g} times (ECM)" in DOC.read_text()


def test_dynamics_uses_the_section_mass_rule():
    # the system's element masses are the model's (rho I scaled), so solve and energies agree
    from skfem_crbf import BeamSystem
    sec = BeamSection(EA=1e4, GA=1e4, EIy=500.0, EIz=500.0, GJ=500.0, rhoA=1.0, rhoIy=10.0, rhoIz=10.0)
    m = beam_model_from_section(sec, 10.0, 4)
    np.testing.assert_allclose(BeamSystem(m).M_el, m.element_mass(), rtol=0, atol=0)


@pytest.mark.parametrize("element", ["ancf24", "crbf18", "crbf14", "linbeam18", "crbf12"])
@pytest.mark.parametrize("name", ["spaghetti", "spin_up"])
def test_every_element_pulls_with_the_section_ea(element, name):
    # a pull P (strain 1e-8) of a bar held against rigid motion only: F L / EA for every element on the ECM
    # mapping, the rigid-section CRBF elements too (with the old mapping, nu = k EA / (2 GA) - 1, their sections
    # could not contract and met (1 - nu) / ((1 + nu)(1 - 2 nu)) EA: 1.75 EA on the spaghetti, 1.07 on the spin-up)
    s = SECTIONS[name]
    L = 10.0
    rot = {"rotation": "euler_xyz"} if element.startswith("crbf") else {}
    integration = "selective" if element in ("linbeam18", "crbf12") else "full"
    m = beam_model_from_section(s, L, 8, element, "ecm", integration=integration, **rot)
    tip = m.beam.nnodes - 1
    names = m.layout.names(0)
    held = {"r^1", "r^2", "r^3"} | {n for n in names if n.startswith("theta")}
    supports = m.dofs(0, sorted({n.split("^")[0] for n in held}))
    P = 1e-8 * s.EA
    u = m.node_position(solve_static(m, point_load(m, tip, (P, 0, 0)), supports).e, tip)[0] - L
    assert u == pytest.approx(P * L / s.EA, rel=1e-6)


def test_rigid_sections_with_a_poisson_ratio_warn():
    # the GCM needs nu for GA, and an explicit ECM k implies one: a CRBF beam then warns, ANCF24 does not
    with pytest.warns(RuntimeWarning, match=r"rigid sections of crbf18 meet 1\.754 EA") as caught:
        beam_model_from_section(SPAGHETTI, 10.0, 4, "crbf18", "ecm", k=5 / 6, rotation="euler_xyz")
    assert caught[0].filename == __file__  # the warning names the caller
    with pytest.warns(RuntimeWarning, match="the GCM needs that nu for GA"):
        beam_model_from_section(SPIN_UP, 10.0, 4, "crbf12", "gcm", integration="selective")
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        beam_model_from_section(SPAGHETTI, 10.0, 4, "ancf24", "ecm", k=5 / 6)
        beam_model_from_section(SPAGHETTI, 10.0, 4, "crbf18", "ecm", rotation="euler_xyz")


def test_a_scene_gives_rigid_sections_the_same_warning(tmp_path):
    from skfem_crbf.scenes.scene_file import load_scene
    scene = {"beam": {"element": "crbf12", "integration": "selective", "elastic_model": "gcm",
                      "length": 10.0, "elements": 4,
                      "section": {"EA": 2.8e7, "GA": 1e7, "EIy": 1.4e4, "EIz": 1.4e4, "GJ": 1.4e4, "rhoA": 1.2}},
             "supports": [{"node": 0, "type": "clamp"}], "simulation": {"t_end": 0.01}}
    with pytest.warns(RuntimeWarning, match=r"scene.beam.section: the rigid sections of crbf12 meet \d\.\d+ EA"):
        load_scene(scene)
