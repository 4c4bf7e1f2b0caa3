"""The 3D solid cross-check (scikit-fem quadratic hexahedra) of the paper's cantilever.
Imports: every layer up to scenes.
"""
