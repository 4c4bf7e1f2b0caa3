"""The 3D solid cross-check (scikit-fem quadratic hexahedra) of the paper's cantilever.
Imports: every layer up to scenes.

Modules: :mod:`.geometry` (the block and its graded mesh), :mod:`.svk` (the
St. Venant-Kirchhoff forms on the discretised block), :mod:`.newton` (linear
solve, Newton with load steps) and :mod:`.cantilever` (the cross-check:
solve and read the tip).
"""
from .cantilever import LINEAR_LOAD_LIMIT, solid_cantilever
from .geometry import block_mesh, graded_nodes
from .newton import SolidSolveError
from .svk import SolidModel

__all__ = ["solid_cantilever", "SolidSolveError", "SolidModel", "graded_nodes", "block_mesh",
           "LINEAR_LOAD_LIMIT"]
