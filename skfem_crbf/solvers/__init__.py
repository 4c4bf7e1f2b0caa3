"""Solvers: static Newton with load stepping, generalized-alpha, Adams, the time-integration
driver and their errors. Imports: kinematics, elements, forces, model.
"""
from .static import StaticResult, StaticSolveError, solve_static

__all__ = ["StaticResult", "StaticSolveError", "solve_static"]
