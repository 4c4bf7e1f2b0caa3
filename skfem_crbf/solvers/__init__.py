"""Solvers: static Newton with load stepping."""
from .static import StaticResult, StaticSolveError, solve_static

__all__ = ["StaticResult", "StaticSolveError", "solve_static"]
