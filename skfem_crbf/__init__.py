"""skfem-crbf: spatial ANCF and ANCF/CRBF beam elements on scikit-fem.

Two parent ANCF bases (ANCF24, LINBEAM18) and nodal coordinate maps give
the five elements of Kulkarni & Shabana, "Spatial ANCF/CRBF beam elements".
"""
from .elements import ElementLineANCF24, ElementLineLINBEAM18
from .kinematics.geometry import Beam, straight_beam, arc_beam
from .forces.material import Material, ecm_split
from .kinematics.maps import NodalMap, ELEMENTS, element_map, identity_map, crbf18_map, crbf14_map, crbf12_map
from .model.beam import BeamModel
from .forces.loads import Loads, point_load, nodal_moment, gravity
from .solvers import solve_static, StaticResult, StaticSolveError
from .scenes.paper import solve_cantilever, cantilever_model

__version__ = "0.1.0"

__all__ = [
    "ElementLineANCF24", "ElementLineLINBEAM18", "Beam", "straight_beam", "arc_beam",
    "Material", "ecm_split", "NodalMap", "ELEMENTS", "element_map", "identity_map",
    "crbf18_map", "crbf14_map", "crbf12_map", "BeamModel", "Loads", "point_load",
    "nodal_moment", "gravity", "solve_static", "StaticResult", "StaticSolveError",
    "solve_cantilever", "cantilever_model",
]
