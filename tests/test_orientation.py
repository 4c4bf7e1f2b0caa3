"""CRBF rotation parameters measured from each node's reference: any beam orientation is regular."""
import numpy as np
import pytest

from skfem_crbf import StaticSolveError
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.scenes.paper import SMALL_LOAD, cantilever_model, solve_cantilever

ORIENTATIONS = {"vertical": ((0, 0, 1), (0, 1, 0)), "oblique": ((1, 1, 1), (1, -1, 0))}


@pytest.mark.parametrize("element", list(ELEMENTS))
@pytest.mark.parametrize("rotation", ["euler_xyz", "rotation_vector"])
@pytest.mark.parametrize("orientation", list(ORIENTATIONS))
def test_any_orientation_gives_the_x_axis_answer(element, rotation, orientation):
    # the same beam turned in space: the tip in the beam's own frame is the X-axis one
    direction, normal = ORIENTATIONS[orientation]
    ref = solve_cantilever(element, 6, SMALL_LOAD, "ecm", rotation=rotation)["tip_displacement"]
    turned = solve_cantilever(element, 6, SMALL_LOAD, "ecm", direction=direction, normal=normal,
                              rotation=rotation)["tip_displacement"]
    np.testing.assert_allclose(turned, ref, rtol=0, atol=1e-10 * abs(ref[1]))


def test_rotation_parameters_start_at_zero_on_a_turned_beam():
    m = cantilever_model("crbf18", 4, "ecm", direction=(0, 0, 1), normal=(0, 1, 0))
    theta = np.concatenate([m.p0[m.layout.node_dofs(k)[6:9]] for k in range(5)])
    assert np.abs(theta).max() < 1e-14
    # the paper's absolute Euler angles start at their singularity there (theta_Y = 90 degrees)
    g = cantilever_model("crbf18", 4, "ecm", direction=(0, 0, 1), normal=(0, 1, 0), rotation_frame="global")
    assert abs(abs(g.p0[7]) - np.pi / 2) < 1e-12


@pytest.mark.parametrize("element", ["crbf18", "crbf12"])
def test_singular_reference_stops_with_the_singularity_error(element):
    # absolute Euler angles on a vertical beam: never a non-equilibrium state, a clear error instead
    with pytest.raises(StaticSolveError, match="singularity") as info:
        solve_cantilever(element, 6, SMALL_LOAD, "ecm", direction=(0, 0, 1), normal=(0, 1, 0),
                         rotation="euler_xyz", rotation_frame="global")
    assert "rotation_frame='reference'" in str(info.value)
