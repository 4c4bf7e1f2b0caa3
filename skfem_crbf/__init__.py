"""skfem-crbf: spatial ANCF and ANCF/CRBF beam elements on scikit-fem.

Two parent ANCF bases (ANCF24, LINBEAM18) and nodal coordinate maps give
the five elements of Kulkarni & Shabana, "Spatial ANCF/CRBF beam elements".

The layers, each importing only those before it:
kinematics -> elements -> forces -> model -> solvers -> output -> scenes -> solid -> studies -> cli.
This module exports the user API (geometry and joints, elements, material
and sections, model, loads, bodies, motions, statics, dynamics, output);
the paper's scenes and scene files are in :mod:`skfem_crbf.scenes`.
"""
from .kinematics.geometry import Beam, straight_beam, arc_beam, join_beams
from .kinematics.joints import Joint
from .kinematics.maps import NodalMap, identity_map, crbf18_map, crbf14_map, crbf12_map
from .kinematics.rotations import ROTATIONS, RotationParametrisation
from .elements import ElementLineANCF24, ElementLineLINBEAM18
from .elements.registry import ELEMENTS, ElementSpec, element_map, element_spec, register_element
from .forces.material import Material, ecm_split
from .forces.loads import Load, AffineLoad, LoadSum, point_load, nodal_moment, gravity, scaled
from .forces.follower import follower_force, line_load
from .forces import time_functions
from .model.beam import BeamModel
from .forces.section import BeamSection, ContinuumSection, continuum_section
from .model.section_model import beam_model_from_section
from .model.system import BeamSystem
from .model.bodies import sphere_inertia, tip_body
from .model.free_bodies import free_body
from .model.motion import RigidRotation
from .solvers import (StaticResult, StaticSolveError, solve_static, PathResult, trace_path, DynamicResult,
                      IntegrationError, simulate)
from .output import sensors
from .output.vtk import FrameWriter, write_beam_vtu

__version__ = "0.1.0"

__all__ = [
    "Beam", "straight_beam", "arc_beam", "NodalMap", "identity_map", "crbf18_map", "crbf14_map",
    "crbf12_map", "ROTATIONS", "RotationParametrisation", "ElementLineANCF24", "ElementLineLINBEAM18",
    "ELEMENTS", "ElementSpec", "element_map", "element_spec", "register_element", "Material",
    "ecm_split", "Load", "AffineLoad", "LoadSum", "point_load", "nodal_moment", "gravity", "scaled", "BeamModel",
    "BeamSystem", "StaticResult", "StaticSolveError", "solve_static", "PathResult", "trace_path", "DynamicResult",
    "IntegrationError", "simulate", "sensors", "FrameWriter", "write_beam_vtu",
    "BeamSection", "ContinuumSection", "continuum_section", "beam_model_from_section",
    "join_beams", "Joint", "follower_force", "line_load", "time_functions", "sphere_inertia", "tip_body",
    "free_body", "RigidRotation",
]
