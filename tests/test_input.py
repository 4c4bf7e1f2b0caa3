"""Bad input fails early with a clear message."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam, arc_beam, point_load
from skfem_crbf.scenes.paper import solve_cantilever


@pytest.mark.parametrize("kwargs,match", [
    (dict(E=0.0, nu=0.3), "Young"), (dict(E=-1.0, nu=0.3), "Young"),
    (dict(E=1e9, nu=0.5), "Poisson"), (dict(E=1e9, nu=-1.0), "Poisson"),
    (dict(E=np.nan, nu=0.3), "finite"), (dict(E=1e9, nu=0.3, rho=-1.0), "density"),
])
def test_bad_material(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Material(**kwargs)


@pytest.mark.parametrize("args,match", [
    ((0.0, 4, 0.1, 0.1), "length"), ((1.0, 0, 0.1, 0.1), "number of elements"),
    ((1.0, 2.5, 0.1, 0.1), "number of elements"), ((1.0, 4, -0.1, 0.1), "width"),
    ((1.0, 4, 0.1, 0.0), "height"),
])
def test_bad_geometry(args, match):
    with pytest.raises(ValueError, match=match):
        straight_beam(*args)


def test_bad_directions():
    with pytest.raises(ValueError, match="parallel"):
        straight_beam(1.0, 2, 0.1, 0.1, direction=(0, 1, 0), normal=(0, 2, 0))
    with pytest.raises(ValueError, match="radius"):
        arc_beam(0.0, 1.0, 4, 0.1, 0.1)
    with pytest.raises(ValueError, match="degenerate or inverted"):
        # section wider than twice the radius of curvature
        BeamModel(arc_beam(0.1, 1.0, 4, 0.3, 0.1), "ancf24", Material(1e9, 0.3))


def test_unknown_names_and_nan_load():
    beam = straight_beam(1.0, 2, 0.1, 0.1)
    with pytest.raises(ValueError, match="unknown element"):
        BeamModel(beam, "ancf99", Material(1e9, 0.3))
    with pytest.raises(ValueError, match="unknown elastic model"):
        BeamModel(beam, "ancf24", Material(1e9, 0.3), "xcm")
    with pytest.raises(ValueError, match="finite"):
        solve_cantilever("ancf24", 2, np.nan)
    model = BeamModel(beam, "ancf24", Material(1e9, 0.3))
    with pytest.raises(ValueError, match="finite"):
        point_load(model, 2, (0.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="node indices"):
        point_load(model, 7, (0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="quadrature"):
        BeamModel(beam, "ancf24", Material(1e9, 0.3), axial_points=0)
