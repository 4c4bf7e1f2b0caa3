"""Solvers: static Newton with load stepping, generalized-alpha, Adams, the time-integration
driver and their errors. Imports: kinematics, elements, forces, model.
"""
from .errors import IntegrationError, RotationSingularityError, StaticSolveError, StepFailure
from .static import StaticResult, solve_static
from .dynamic import INTEGRATORS, DynamicResult, Integrator, integrator_options, simulate

__all__ = ["IntegrationError", "RotationSingularityError", "StaticSolveError", "StepFailure",
           "StaticResult", "solve_static", "INTEGRATORS", "DynamicResult", "Integrator",
           "integrator_options", "simulate"]
