"""The solid cross-check of the static cantilever: solve the block, read the tip.

A block ``[0, L] x [-W/2, W/2] x [-H/2, H/2]`` (the paper's cantilever,
``L = 2``, ``W = 0.5`` along y, ``H = 0.1`` m along z; see
:mod:`skfem_crbf.solid.geometry`) is clamped at ``x = 0`` and loaded by a
uniform dead traction on ``x = L`` whose resultant is ``load`` in ``-y``.
Small loads are solved by linear elasticity, large ones as the St.
Venant-Kirchhoff large-deflection problem (:mod:`skfem_crbf.solid.svk`,
:mod:`skfem_crbf.solid.newton`).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..scenes.paper import CANTILEVER
from .geometry import check_grading, tip_point
from .newton import SolidSolveError, solve_linear, solve_load_path
from .svk import SolidModel

__all__ = ["solid_cantilever", "LINEAR_LOAD_LIMIT"]

#: Loads up to this magnitude are solved linearly when ``nonlinear=None``.
LINEAR_LOAD_LIMIT = 1e6


def _check_inputs(load, mesh, grading, load_steps, tol, max_iter, min_increment,
                  intorder, poisson) -> tuple[int, int, int]:
    """Raise ValueError on bad arguments; return the mesh as three ints."""
    if not (isinstance(load, (int, float, np.floating, np.integer)) and math.isfinite(load)):
        raise ValueError(f"load must be a finite number, got {load!r}")
    try:
        mesh_t = tuple(int(n) for n in mesh)
    except TypeError:
        raise ValueError(f"mesh must be three element counts, got {mesh!r}") from None
    if len(mesh_t) != 3 or any(n < 1 for n in mesh_t) or any(
            int(n) != n for n in mesh):
        raise ValueError(f"mesh must be three integer element counts >= 1, got {mesh!r}")
    check_grading(grading)
    if int(load_steps) != load_steps or load_steps < 1:
        raise ValueError(f"load_steps must be an integer >= 1, got {load_steps!r}")
    if not (tol > 0 and max_iter >= 1 and 0 < min_increment <= 1):
        raise ValueError("tol must be > 0, max_iter >= 1 and 0 < min_increment <= 1")
    if int(intorder) != intorder or intorder < 2:
        raise ValueError(f"intorder must be an integer >= 2, got {intorder!r}")
    if not -1.0 < poisson < 0.5:
        raise ValueError(f"poisson must lie in (-1, 0.5), got {poisson!r}")
    return mesh_t


def _check_tip(tip: np.ndarray, load: float, nonlinear: bool) -> None:
    """Reject a tip displacement that no cantilever under this load can have."""
    if nonlinear or load != 0:
        bad = (not np.all(np.isfinite(tip))
               or abs(tip[1]) >= CANTILEVER["length"]
               or (load != 0 and np.sign(tip[1]) != -np.sign(load)))
        if bad:
            # both solves only return at the full load: load factor 1
            raise SolidSolveError(f"implausible tip displacement {tip.tolist()}", 1.0)


def solid_cantilever(load: float, mesh: tuple[int, int, int] = (16, 4, 2),
                     grading: float = 1.0, load_steps: int = 5, tol: float = 1e-9,
                     max_iter: int = 30, nonlinear: bool | None = None,
                     min_increment: float = 1e-3, intorder: int = 4,
                     poisson: float = CANTILEVER["nu"]) -> dict:
    """Solve the clamped block under an end shear load.

    Parameters
    ----------
    load : float
        Resultant ``P`` [N] of the uniform dead end traction, acting in -y
        (traction ``-P / (W H) e_y`` on ``x = L``).
    mesh : tuple of int
        Element counts ``(nx, ny, nz)`` of the tensor hexahedral mesh.
    grading : float
        Element size ratio free end / clamp in x (see
        :func:`~skfem_crbf.solid.geometry.graded_nodes`); 1.0 is uniform,
        > 1 refines toward the clamp.
    load_steps : int
        Number of equal dead-load increments for the nonlinear solve.
    tol : float
        Newton stops when ``||R|| <= tol * ||f_ext(load factor)||``.
    max_iter : int
        Newton iterations allowed per increment before cutting it back.
    nonlinear : bool or None
        Geometrically nonlinear (St. Venant-Kirchhoff) if True, linear
        elasticity if False; None means linear iff
        ``|load| <=`` :data:`LINEAR_LOAD_LIMIT` (1e6 N).
    min_increment : float
        Smallest load-factor increment the cut-back may use before giving up.
    intorder : int
        scikit-fem integration order of the cell and face rules (4: 3x3x3
        Gauss points; 6: 4x4x4).
    poisson : float
        Poisson's ratio (default the paper's 0.3; ``0`` separates the Poisson
        effects in the comparison with the beams, see docs/solid.md).

    Returns
    -------
    dict
        ``load``, ``mesh`` (list), ``grading``, ``intorder``, ``poisson``,
        ``nonlinear``, ``dofs`` (all DOFs incl. clamped), ``tip_displacement``
        ([ux, uy, uz] at the end-face centroid (L, 0, 0)),
        ``newton_iterations`` (total, including rejected attempts),
        ``load_steps_taken`` (accepted increments), ``wall_time_s``, plus
        ``relative_residual`` and ``cutbacks``.

    Raises
    ------
    ValueError
        On non-finite load, element counts < 1, non-positive grading or bad
        solver settings.
    SolidSolveError
        If the nonlinear solve does not converge down to ``min_increment`` or
        the converged state is implausible (inverted elements, tip not
        deflected in -y, or deflection larger than the beam length).
    """
    t0 = time.perf_counter()
    mesh_t = _check_inputs(load, mesh, grading, load_steps, tol, max_iter, min_increment,
                           intorder, poisson)
    if nonlinear is None:
        nonlinear = abs(load) > LINEAR_LOAD_LIMIT
    model = SolidModel(mesh_t, float(grading), int(intorder), float(poisson))

    if not nonlinear:
        u, rel = solve_linear(model, load)
        solve = dict(newton_iterations=0, load_steps_taken=1, cutbacks=0, relative_residual=rel)
    else:
        solve = solve_load_path(model, load, load_steps, tol, max_iter, min_increment)
        u = solve.pop("u")

    tip = model.point_value(u, tip_point())
    _check_tip(tip, load, nonlinear)
    return {
        "load": float(load),
        "mesh": list(mesh_t),
        "grading": float(grading),
        "intorder": int(intorder),
        "poisson": float(poisson),
        "nonlinear": bool(nonlinear),
        "dofs": int(model.ndofs),
        "tip_displacement": [float(v) for v in tip],
        "newton_iterations": int(solve["newton_iterations"]),
        "load_steps_taken": int(solve["load_steps_taken"]),
        "wall_time_s": time.perf_counter() - t0,
        "relative_residual": float(solve["relative_residual"]),
        "cutbacks": int(solve["cutbacks"]),
    }
