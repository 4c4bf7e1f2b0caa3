"""Solvers: static Newton with load stepping, arc-length continuation, generalized-alpha, Adams, the time-integration
driver and their errors. Imports: kinematics, elements, forces, model.
"""
from .errors import IntegrationError, RotationSingularityError, StaticSolveError, StepFailure
from .static import StaticResult, solve_static
from .continuation import PathResult, trace_path
from .dynamic import INTEGRATORS, DynamicResult, Integrator, integrator_options, simulate

__all__ = ["IntegrationError", "RotationSingularityError", "StaticSolveError", "StepFailure",
           "StaticResult", "solve_static", "PathResult", "trace_path", "INTEGRATORS", "DynamicResult", "Integrator",
           "integrator_options", "simulate"]
