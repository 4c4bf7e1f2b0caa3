"""The clamped block of the solid cross-check and its graded hexahedral mesh.

The block is the paper's cantilever (:data:`skfem_crbf.scenes.paper.CANTILEVER`)
as a solid: ``[0, L] x [-W/2, W/2] x [-H/2, H/2]`` with the beam's names,
``W = width = 0.5`` m along the load direction y and ``H = height = 0.1`` m
along z.
"""
from __future__ import annotations

import math

import numpy as np
from skfem import MeshHex

from ..scenes.paper import CANTILEVER

__all__ = ["graded_nodes", "block_mesh", "tip_point", "end_face_area"]


#: element size ratios (free end / clamp) a solid mesh may have: beyond them the smallest
#: hexahedra degenerate (1e-300 gives a zero Jacobian, 1e-6 a Newton failure on 4 elements)
GRADING_RANGE = (1e-3, 1e3)


def check_grading(grading) -> float:
    """The grading ratio, or a one-line ValueError outside :data:`GRADING_RANGE`."""
    lo, hi = GRADING_RANGE
    if isinstance(grading, bool) or not isinstance(grading, (int, float)) or not lo <= grading <= hi:
        raise ValueError(f"grading (element size at the free end / at the clamp) must lie in [{lo:g}, {hi:g}], "
                         f"got {grading!r}")
    return float(grading)


def graded_nodes(n: int, length: float, grading: float) -> np.ndarray:
    """Node coordinates on ``[0, length]`` graded geometrically toward 0.

    ``x(s) = length * (g**s - 1) / (g - 1)`` at ``s = k / n``, so consecutive
    element sizes grow by ``g**(1/n)`` and the element size at the free end
    is about ``g`` times the one at the clamp.  Doubling ``n`` with the same
    ``g`` nests the meshes exactly, which Richardson extrapolation needs.

    Parameters
    ----------
    n : int
        Number of elements.
    length : float
        Interval length.
    grading : float
        Size ratio ``g`` (free end / clamp); 1.0 gives a uniform mesh.

    Returns
    -------
    numpy.ndarray
        ``n + 1`` increasing coordinates, the ends exactly 0 and ``length``.
    """
    s = np.linspace(0.0, 1.0, n + 1)
    if abs(grading - 1.0) < 1e-12:
        x = length * s
    else:
        x = length * np.expm1(s * math.log(grading)) / math.expm1(math.log(grading))
    x[0], x[-1] = 0.0, length
    return x


def block_mesh(mesh: tuple[int, int, int], grading: float) -> MeshHex:
    """Tensor hexahedral mesh of the block, graded toward the clamp in x only.

    Parameters
    ----------
    mesh : tuple of int
        Element counts ``(nx, ny, nz)``.
    grading : float
        Element size ratio free end / clamp along x (see :func:`graded_nodes`).

    Returns
    -------
    skfem.MeshHex
        The trilinear mesh; the space on it is chosen by the caller.
    """
    nx, ny, nz = mesh
    W, H = CANTILEVER["width"], CANTILEVER["height"]
    return MeshHex.init_tensor(
        graded_nodes(nx, CANTILEVER["length"], grading),
        np.linspace(-W / 2, W / 2, ny + 1),
        np.linspace(-H / 2, H / 2, nz + 1),
    )


def tip_point() -> np.ndarray:
    """The end-face centroid ``(L, 0, 0)`` where the tip deflection is read."""
    return np.array([CANTILEVER["length"], 0.0, 0.0])


def end_face_area() -> float:
    """Area ``W H`` of the loaded end face (and of the beam's section)."""
    return CANTILEVER["width"] * CANTILEVER["height"]
