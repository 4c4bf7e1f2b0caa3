"""Beam geometry: orientation independence, curved references, loads."""
import numpy as np
import pytest

from skfem_crbf.elements.registry import ELEMENTS as REGISTRY

from skfem_crbf.scenes.paper import solve_cantilever
from skfem_crbf import (BeamModel, Material, straight_beam, arc_beam,
                        solve_static, nodal_moment, point_load)

ELEMENTS = list(REGISTRY)  # every registered element


@pytest.mark.parametrize("element", ELEMENTS)
@pytest.mark.parametrize("load", [6.25e4, 6.25e7])
def test_oblique_cantilever_equals_x_axis(element, load):
    # same beam along an oblique axis with a rotated section: tip displacement in
    # the beam's own frame [axis, y, z] equals the X-axis result
    n = 4 if element in ("ancf24", "crbf18", "crbf14") else 8
    ref = solve_cantilever(element, n, load, "ecm")["tip_displacement"]
    obl = solve_cantilever(element, n, load, "ecm", direction=(1.0, -2.0, 0.7),
                           normal=(0.3, 0.5, 1.0))["tip_displacement"]
    np.testing.assert_allclose(obl, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("element", ELEMENTS)
def test_curved_reference_is_stress_free(element):
    model = BeamModel(arc_beam(0.5, 2.5, 6, 0.05, 0.02, plane_normal=(1, 1, 0), start=(0, 0, 1)),
                      element, Material(2e9, 0.3), "gcm")
    f = model.reduced_residual(model.p0, np.zeros(model.n_e), tangent=False)
    assert np.abs(f).max() < 1e-6  # N, against forces of order E A = 2e6 N per unit strain


def test_curved_beam_converges_to_straight_limit():
    # a very flat arc (R = 1000 L) behaves like the straight cantilever
    L, n = 2.0, 8
    straight = solve_cantilever("ancf24", n, 6.25e4, "ecm")["tip_displacement"][1]
    R = 1000 * L
    beam = arc_beam(R, L / R, n, 0.5, 0.1, start=(0, -1, 0), plane_normal=(0, 0, 1))
    model = BeamModel(beam, "ancf24", Material(2.07e11, 0.3), "ecm")
    tip = beam.nnodes - 1
    loads = point_load(model, tip, -6.25e4 * beam.frames[tip][:, 1])
    res = solve_static(model, loads, model.clamp(0))
    u = model.node_position(res.e, tip) - model.node_position(model.e0, tip)
    assert abs(beam.frames[tip][:, 1] @ u / straight - 1) < 2e-3


def test_tip_moment_matches_euler_bernoulli():
    # pure bending, nu = 0: tip deflection M L^2 / (2 E I), rotation M L / (E I)
    E, L, W, H, M = 2e9, 2.0, 0.02, 0.01, 0.05
    beam = straight_beam(L, 8, W, H)
    model = BeamModel(beam, "ancf24", Material(E, 0.0), "ecm")
    loads = nodal_moment(model, beam.nnodes - 1, (0.0, 0.0, M))
    res = solve_static(model, loads, model.clamp(lambda x: np.isclose(x[0], 0.0)))
    I = H * W**3 / 12
    u = model.node_position(res.e, beam.nnodes - 1) - beam.X[-1]
    assert abs(u[1] / (M * L**2 / (2 * E * I)) - 1) < 1e-3
    rx = res.e.reshape(beam.nnodes, 4, 3)[-1, 1]
    assert abs(np.arctan2(rx[1], rx[0]) / (M * L / (E * I)) - 1) < 1e-3


def test_fine_mesh_far_from_the_origin_solves_as_at_the_origin():
    # 1 mm elements 3 km from the origin: the reference geometry and the Gram form are built
    # from element-relative positions, so the solution equals the one at the origin
    tips = []
    for origin in ((0.0, 0.0, 0.0), (3e3, 1.1e3, -1.8e3)):
        beam = straight_beam(0.05, 50, 0.02, 0.02, origin=origin, direction=(1, 1, 0.3))
        model = BeamModel(beam, "crbf18", Material(2.07e11, 0.3), "ecm")
        tip = beam.nnodes - 1
        res = solve_static(model, point_load(model, tip, (0.0, 0.0, -1e3)), model.clamp(0))
        tips.append(model.node_position(res.e, tip) - model.node_position(model.e0, tip))
    np.testing.assert_allclose(tips[1], tips[0], rtol=0, atol=1e-6 * np.abs(tips[0]).max())
