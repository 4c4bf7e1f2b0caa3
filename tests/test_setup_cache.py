"""Set-up caches (rules per element class, Gram forms, scatters, numberings, mass factors).

Every cached quantity is compared with the same quantity built element by
element without any cache (the code path of before the caches), bit for
bit: the caches must not change a single number.
"""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam
from skfem_crbf.elements import PARENTS
from skfem_crbf.forces import gram
from skfem_crbf.forces.integration import energy_rules
from skfem_crbf.forces.kernels import body_force, consistent_mass
from skfem_crbf.forces.material import ecm_split
from skfem_crbf.forces.quadrature import (IntegrationRule, build_rule, centerline_rule, element_classes,
                                          section_rule, translation_coefficients)
from skfem_crbf.forces.section import section_mass_scale
from skfem_crbf.model.assembly import Assembler, assembler
from skfem_crbf.model.caches import clear_setup_caches
from skfem_crbf.model.system import BeamSystem

STEEL = Material(2.07e11, 0.3, 7800.0)


def _clear():
    clear_setup_caches()


def _reference_rules(m):
    """The model's rules built on the whole mesh, element by element, without a cache."""
    beam, q = m.beam, m.quadrature
    parts = [m.material.D()] if m.model == "gcm" else list(ecm_split(m.material, m.k2, m.k3))
    sections = {"volume": section_rule(beam.width, beam.height, *q["section"]),
                "centerline": centerline_rule(beam.width, beam.height)}
    E0 = m.element_coordinates(m.e0)
    return [build_rule(axial.basis(beam.mesh, PARENTS[m.parent]()), E0, *sections[s], D, axes=axial.axes)
            for axial, s, D in energy_rules(m.parent, m.model, parts, m.integration, q["axial"], q["centerline"])]


GEOMETRIES = {
    "uniform": lambda: straight_beam(1.3, 40, 0.02, 0.03),
    "tilted": lambda: straight_beam(2.0, 9, 0.05, 0.02, direction=(1, -2, 0.5), normal=(0, 0, 1)),
    "graded": lambda: straight_beam(1.0, 6, 0.1, 0.05, nodes=[0.0, 0.1, 0.2, 0.45, 0.7, 0.85, 1.0]),
    "arc": lambda: arc_beam(1.0, 1.3, 11, 0.02, 0.03),
}


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("element,model_name,integration",
                         [("ancf24", "ecm", "full"), ("crbf18", "gcm", "selective"), ("linbeam18", "ecm", "full")])
def test_cached_set_up_is_bit_identical_to_an_element_by_element_build(geometry, element, model_name, integration):
    _clear()
    for _ in range(2):  # the first model fills the caches, the second reads them
        m = BeamModel(GEOMETRIES[geometry](), element, STEEL, model_name, integration=integration)
        ref = _reference_rules(m)
        for r0, r1 in zip(ref, m.rules, strict=True):
            for name in "Ngw":
                assert np.array_equal(getattr(r0, name), getattr(r1, name))
        plain = [IntegrationRule(r.N, r.g, r.w, r.D) for r in ref]  # no classes, no key: never cached
        form = gram.gram_form(plain, m.element_coordinates(m.e0), translation_coefficients(m.elem), m.correction)
        for name in ("H", "Hx", "cls", "E0"):
            assert np.array_equal(getattr(form, name), getattr(m.form, name))
        scale = section_mass_scale(m.elem, m.beam.width, m.beam.height, STEEL.rho, m.rotary_inertia)
        assert np.array_equal(m.element_mass(), consistent_mass(ref[0], STEEL.rho, scale))
        g = np.array([0.0, -9.81, 2.0])
        assert np.array_equal(m.gravity_force(g), m._assemble_vector(body_force(ref[0], STEEL.rho * g)))


def test_models_of_different_geometry_or_material_do_not_share_data():
    _clear()
    a = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", STEEL, "ecm")
    wide = BeamModel(straight_beam(1.0, 8, 0.04, 0.03), "ancf24", STEEL, "ecm")
    soft = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", Material(1e9, 0.3, 7800.0), "ecm")
    again = BeamModel(straight_beam(1.0, 8, 0.02, 0.03), "ancf24", STEEL, "ecm")
    # equal geometry shares the class data, other sections do not
    assert again.rules[0].classes().g is a.rules[0].classes().g
    assert wide.rules[0].classes().g is not a.rules[0].classes().g
    # the section area enters the weights (ratio 2) and E the form (ratio 207), as built without caches
    np.testing.assert_allclose(wide.volume_rule.w.sum() / a.volume_rule.w.sum(), 2.0, rtol=1e-14)
    np.testing.assert_allclose(a.form.H, 207.0 * soft.form.H, rtol=1e-12, atol=1e-12 * np.abs(a.form.H).max())
    for m in (a, wide, soft):
        plain = [IntegrationRule(r.N, r.g, r.w, r.D) for r in _reference_rules(m)]
        ref = gram.gram_form(plain, m.element_coordinates(m.e0), translation_coefficients(m.elem))
        assert np.array_equal(ref.H, m.form.H)


def test_element_classes_group_equal_bytes_in_order_of_first_appearance():
    E0 = np.zeros((5, 3, 2))
    E0[:, 0, 1] = [1.0, 2.0, 1.0, 3.0, 2.0]
    cls, reps, key = element_classes(E0, np.array([1.0, 0.0]), np.ones(5))
    assert cls.tolist() == [0, 1, 0, 2, 1] and reps.tolist() == [0, 1, 3]
    assert key.shape == (3, 7)
    E0[2, 0, 1] = np.nextafter(1.0, 2.0)  # one ulp apart: a class of its own
    assert element_classes(E0, np.array([1.0, 0.0]), np.ones(5))[0].tolist() == [0, 1, 2, 3, 1]


def test_uniform_mesh_keeps_one_class_whatever_its_size():
    _clear()
    sizes = {}
    for n in (10, 1000):
        m = BeamModel(straight_beam(float(n), n, 0.02, 0.03), "ancf24", STEEL, "ecm")  # 1 m elements
        sizes[n] = m.rules[0].classes().g.shape[0]
        assert m.form.H.shape[0] == 1
    # 1 m elements from linspace(0, n, n + 1) are exact: one class for any n
    assert sizes == {10: 1, 1000: 1}


def test_assembler_cache_returns_one_object_per_dof_table():
    dofs = np.array([[0, 1, 2, 3], [2, 3, 4, 5]])
    a = assembler(dofs, 6)
    assert assembler(dofs.copy(), 6) is a
    assert assembler(dofs, 7) is not a
    assert assembler(dofs[:, ::-1], 6) is not a
    rng = np.random.default_rng(3)
    Ke = rng.standard_normal((2, 4, 4))
    ref = np.zeros((6, 6))
    for e in range(2):
        ref[np.ix_(dofs[e], dofs[e])] += Ke[e]
    np.testing.assert_array_equal(a.csr(Ke).toarray(), Assembler(dofs, 6).csr(Ke).toarray())
    np.testing.assert_allclose(a.csr(Ke).toarray(), ref, rtol=0, atol=1e-15)


def test_assembler_drops_entries_with_many_dofs_and_an_int32_size():
    # n * n beyond int32 (n > 46341): the spare slot of dropped entries must still be found
    n = np.int32(50_000)
    dofs = np.array([[n - 2, -1], [n - 1, n - 2]])
    a = Assembler(dofs, n)
    fe = np.array([[1.0, 5.0], [2.0, 3.0]])
    v = a.vector(fe)
    assert v.shape == (50_000,) and v[-2] == 4.0 and v[-1] == 2.0 and v.sum() == 6.0
    K = a.csr(np.ones((2, 2, 2)))
    assert K.nnz == 4 and K.sum() == 5.0


def test_system_mass_on_free_coordinates_and_its_cached_factors():
    _clear()
    m = BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", STEEL, "ecm")
    s1 = BeamSystem(m, m.spherical_joint(0))
    x = np.random.default_rng(5).standard_normal(s1.n)
    # the free scatter gives the free block of the full mass, bit for bit (same entries, same order)
    block = s1.M[s1.free][:, s1.free]
    for mine, theirs in zip(s1._M_free._args, (block.indptr, block.indices, block.data), strict=True):
        np.testing.assert_array_equal(mine, theirs)
    np.testing.assert_array_equal(s1.free, np.setdiff1d(np.arange(m.n_p), s1.fixed))
    s2 = BeamSystem(BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", STEEL, "ecm"), m.spherical_joint(0))
    assert s2._mass_lu is s1._mass_lu
    other = BeamModel(straight_beam(1.0, 6, 0.02, 0.03), "ancf24", Material(2.07e11, 0.3, 1000.0), "ecm")
    s3 = BeamSystem(other, other.spherical_joint(0))
    assert s3._mass_lu is not s1._mass_lu
    # M x = b solved with the factors, against the dense solve
    Mf = s3.M[s3.free][:, s3.free].toarray()
    np.testing.assert_allclose(s3._mass_lu.solve(x), np.linalg.solve(Mf, x), rtol=1e-10)


def test_matrix_pattern_on_a_grid_equals_the_sorted_keys_and_a_dense_sum():
    # random DOF tables with dropped (-1) and repeated entries, narrow and wide bands
    from skfem_crbf.model.assembly import matrix_pattern
    from skfem_crbf.model.linalg import band_to_dense
    rng = np.random.default_rng(11)
    for trial in range(60):
        nel, nd, n = int(rng.integers(1, 15)), int(rng.integers(1, 6)), int(rng.integers(6, 60))
        near = rng.integers(0, n - 5, nel)[:, None] + rng.integers(0, 5, (nel, nd))
        dofs = np.where(rng.random((nel, nd)) < 0.2, -1, near if trial % 2 else rng.integers(0, n, (nel, nd)))
        for x, y in zip(matrix_pattern(dofs, n, by_sort=True), matrix_pattern(dofs, n, by_sort=False), strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        a = Assembler(dofs, n)
        Ke = rng.standard_normal((nel, nd, nd))
        rows, cols = np.broadcast_to(dofs[:, :, None], Ke.shape), np.broadcast_to(dofs[:, None, :], Ke.shape)
        kept = (rows >= 0) & (cols >= 0)
        dense = np.zeros((n, n))
        np.add.at(dense, (rows[kept], cols[kept]), Ke[kept])
        np.testing.assert_allclose(a.csr(Ke).toarray(), dense, rtol=0, atol=1e-13)
        np.testing.assert_allclose(band_to_dense(a.band(Ke), a.kl, a.ku), dense, rtol=0, atol=1e-13)


def test_shared_sparsity_pattern_cannot_be_changed_in_place():
    # models of one topology share the CSR index arrays of their matrices: an in-place pattern change on one
    # model's matrix must raise, not alter every later model's mass matrix
    from skfem_crbf import BeamModel, Material, straight_beam
    a = BeamModel(straight_beam(1.0, 4, 0.1, 0.1), "ancf24", Material(1e6, 0.3, 1000.0))
    M = a.mass_matrix()
    M.data[:5] = 0.0
    with pytest.raises(ValueError):
        M.eliminate_zeros()
    b = BeamModel(straight_beam(2.0, 4, 0.2, 0.1), "ancf24", Material(2e6, 0.3, 500.0))
    Mb = b.mass_matrix().toarray()
    np.testing.assert_allclose(Mb, Mb.T, rtol=0, atol=0)  # the pattern is intact: still symmetric


def _system_arrays(s) -> dict:
    """Every array a system's set-up produces (model, layout, reduced map, mass factors, loads, step data)."""
    from skfem_crbf.model.step_data import compiled_support, step_data
    m, lay, red = s.model, s.model.layout, s.reduced
    out = {"e0": m.e0, "p0": m.p0, "element_dofs": m.element_dofs, "gather": m._gather, "pairs": m.pairs,
           "pair_dofs": m.pair_dofs, "padded": lay.padded_dofs, "n_p": np.array(lay.n_p),
           "node_dofs": np.concatenate([lay.node_dofs(k) for k in range(lay.nnodes)]),
           "M_el": s.M_el, "M.data": s.M.data, "M.indices": s.M.indices, "M.indptr": s.M.indptr,
           "free": s.free, "fixed": s.fixed, "p_ref": s.p_ref,
           "F": s.external_force(m.e0, 0.0), "free_nodes": red._free_nodes, "slots": red._slots,
           "owner": red.owner_element, "owner_slot": red.owner_slot, "band_idx": s.assembler._band_idx,
           "mat_idx": s.assembler._mat_idx, "H": m.form.H, "form_cls": m.form.cls}
    for i, (group, A0) in enumerate(zip(lay.groups, lay.frames)):
        out.update({f"group{i}.{k}": a for k, a in zip(("nodes", "pidx", "eidx"), group[1:])})
        out[f"frames{i}"] = np.array(None) if A0 is None else A0
    for i, r in enumerate(m.rules):
        out.update({f"rule{i}.{k}": getattr(r, k) for k in ("N", "g", "w", "D", "cls")})
    if s.identity:
        out["lu"], out["piv"] = s._mass_lu.lu, s._mass_lu.piv
    if compiled_support(s) is None:
        out.update({f"step.{k}": np.asarray(v) for k, v in step_data(s)._asdict().items()})
    return out


def _same_bits(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k in a:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.dtype == object or x.tobytes() == y.tobytes(), k  # bytes: -0.0 differs from 0.0


def _free_body_system(element):
    from skfem_crbf import Joint, free_body, gravity
    m = BeamModel(straight_beam(1.0, 2, 0.05, 0.05), element, Material(2e6, 0.3, 500.0), "ecm",
                  free_bodies=[free_body((1.0, 0.0, 0.0), 1.5, np.diag([0.4, 0.7, 1.0]), offset=(0.1, -0.2, 0.05),
                                         rotation="euler_xyz")], joints=[Joint("spherical", 2, 3)])
    return BeamSystem(m, m.clamp(0), loads=[gravity(m, (0, -9.81, 0)), m.free_bodies[0].gravity(m.n_e, (0, -9.81, 0))])


def _tilted_system(element):
    from skfem_crbf import gravity
    m = BeamModel(straight_beam(2.0, 5, 0.5, 0.1, direction=(1, -2, 0.5), normal=(0, 0, 1)), element,
                  Material(2.07e11, 0.3, 7800.0), "ecm", integration="selective")
    return BeamSystem(m, m.clamp(lambda x: np.isclose(x[0], 0.0)), loads=gravity(m, (0, 0, -9.81)))


SYSTEMS = {
    **{f"pendulum-{el}": (lambda el=el: __import__("skfem_crbf.scenes.paper", fromlist=["x"]).pendulum_system(el, 12))
       for el in ("ancf24", "crbf18", "linbeam18", "crbf12")},
    **{f"tilted-{el}": (lambda el=el: _tilted_system(el)) for el in ("crbf18", "crbf14")},
    **{f"free-body-{el}": (lambda el=el: _free_body_system(el)) for el in ("ancf24", "crbf12")},
}


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_a_system_from_warm_caches_equals_a_cold_one_and_owns_what_it_may_change(name):
    build = SYSTEMS[name]
    _clear()
    cold = _system_arrays(build())  # every cache empty: computed, nothing looked up
    warm_system = build()
    warm = _system_arrays(warm_system)
    _same_bits(cold, warm)
    # a model's own arrays may change without reaching another model; the shared ones cannot change
    m, red = warm_system.model, warm_system.reduced
    own = [m.e0, m.p0, m.pairs, m.pair_dofs, m.layout.padded_dofs, red._free_nodes, red.owner_element,
           red.owner_slot, warm_system.free, warm_system.p_ref, warm_system.external_force(m.e0, 0.0)] + \
        [A0 for A0 in m.layout.frames if A0 is not None]
    for a in own + ([warm_system.M_el] if warm_system.bodies else []):  # with bodies: the system's own masses
        a[...] = 7
    for a in (m.element_mass(), red._slots, m.rules[0].cls, red._owner[0][0]):
        with pytest.raises(ValueError):
            a.flat[0] = 7
    _same_bits(cold, _system_arrays(build()))


def test_layout_numbers_tied_coordinates_after_their_partners():
    # three LINBEAM18 nodes (9 coordinates each), node 1's position tied to node 0's, node 2's to node 1's
    # (a chain), and node 2's r_y to node 0's: the untied ones are numbered in order, node by node
    from skfem_crbf.kinematics.layout import NodalLayout
    from skfem_crbf.kinematics.maps import identity_map
    m = identity_map("linbeam18")
    lay = NodalLayout([m, m, m], [(0, 1, [0, 1, 2], [0, 1, 2]), (2, 1, [0, 1, 2], [0, 1, 2]),
                                  (0, 2, [3, 4, 5], [3, 4, 5])])
    assert lay.node_dofs(0).tolist() == list(range(9))
    assert lay.node_dofs(1).tolist() == [0, 1, 2] + list(range(9, 15))
    assert lay.node_dofs(2).tolist() == [0, 1, 2, 3, 4, 5, 15, 16, 17]
    assert lay.n_p == 18 and not lay.is_identity
    np.testing.assert_array_equal(lay.padded_dofs, [lay.node_dofs(k) for k in range(3)])
    with pytest.raises(ValueError, match="tied twice"):
        NodalLayout([m, m, m], [(0, 2, [0], [0]), (1, 2, [0], [0])])
    with pytest.raises(ValueError, match="coordinate 9 of node 1"):
        NodalLayout([m, m], [(0, 1, [0], [9])])


def _variant(element="crbf18", rho=7200.0, rotary=None, rotation=None, g=(0.0, -9.81, 0.0), clamp=False,
             width=0.02, direction=(1.0, 0.0, 0.0), frame="reference"):
    from skfem_crbf import gravity
    beam = straight_beam(1.0, 12, width, 0.02, direction=direction)
    m = BeamModel(beam, element, Material(2e7, 0.3, rho), "gcm", rotation=rotation, rotary_inertia=rotary,
                  rotation_frame=frame)
    return BeamSystem(m, m.clamp(0) if clamp else m.spherical_joint(0), loads=gravity(m, g))


VARIANTS = {"base": {}, "density": {"rho": 7300.0}, "rotary inertia": {"rotary": (1e-6, 2e-6)},
            "rotation vector": {"rotation": "rotation_vector"}, "gravity along z": {"g": (0.0, 0.0, -9.81)},
            "clamp": {"clamp": True}, "wider": {"width": 0.03}, "tilted": {"direction": (1.0, 1.0, 0.0)},
            "tilted, global frame": {"direction": (1.0, 1.0, 0.0), "frame": "global"},
            "ancf24": {"element": "ancf24"}, "ancf24 denser": {"element": "ancf24", "rho": 7300.0},
            "linbeam18": {"element": "linbeam18"}, "crbf12": {"element": "crbf12"}}


def test_models_that_differ_in_one_input_take_nothing_from_each_others_cache_entries():
    # each variant built with empty caches, then all in a row with the caches filling: a key that left out
    # an input (density, rotary inertia, rotations, gravity, supports, section, direction, rotation frame,
    # element) would
    # hand a later variant an earlier one's numbers
    cold = {}
    for name, kw in VARIANTS.items():
        _clear()
        cold[name] = _system_arrays(_variant(**kw))
    _clear()
    for _ in range(2):
        for name, kw in VARIANTS.items():
            _same_bits(cold[name], _system_arrays(_variant(**kw)))
    assert not np.array_equal(cold["base"]["M_el"], cold["density"]["M_el"])  # the variants do differ
    assert not np.array_equal(cold["base"]["p0"], cold["tilted"]["p0"])


def test_strain_probes_are_shared_by_models_built_alike_and_by_no_others():
    # a study builds its model and sensors again for every run; the probe (a scikit-fem basis at the
    # point) is kept by what it is made of: equal to a probe built afresh, to the bit, for every variant
    from skfem_crbf.output.sensors import StrainProbe, strain_probe

    def strains(m, probe):
        e = m.e0 + 0.01 * np.random.default_rng(3).standard_normal(m.e0.size)
        return probe.strain(e)

    cold = {}
    for name, kw in VARIANTS.items():
        _clear()
        m = _variant(**kw).model
        cold[name] = strains(m, StrainProbe(m, 0.55, y=0.005))
    _clear()
    for _ in range(2):
        for name, kw in VARIANTS.items():
            m = _variant(**kw).model
            np.testing.assert_array_equal(strains(m, strain_probe(m, 0.55, y=0.005)), cold[name], err_msg=name)
    a, b = _variant().model, _variant().model
    assert strain_probe(a, 0.55) is strain_probe(b, 0.55)
    assert strain_probe(a, 0.55) is not strain_probe(_variant(direction=(1.0, 1.0, 0.0)).model, 0.55)
    assert strain_probe(a, 0.55) is not strain_probe(a, 0.55, y=0.005)
    assert not strain_probe(a, 0.55).elements.flags.writeable
    assert not np.array_equal(cold["base"], cold["tilted"])  # the variants do differ
