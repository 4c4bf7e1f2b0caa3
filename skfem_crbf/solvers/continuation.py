"""Arc-length continuation: static equilibrium paths through limit points (Riks; Crisfield).

Load control (:func:`~skfem_crbf.solvers.static.solve_static`) raises the load
factor step by step, so it stops at a limit point, the largest load a path
carries (``StaticSolveError.limit_point``).  Arc-length control makes the load
factor lambda an unknown and fixes instead the length of each increment in the
coordinates, Crisfield's cylindrical constraint

    R(p, lambda) = B^T (f_int(f(p)) - lambda F(f(p))) = 0,    |p - p_k| = dl,

so the path goes on through the limit: the load falls after it, and a
snap-through comes back up on its far side.  Each corrector iteration solves
the tangent for the residual and for the load's direction ``g = B^T F`` in
one factorisation, and takes the root of the constraint's quadratic in the
load-factor correction nearer to the last increment's direction.  The
predictor follows the tangent in the sense of the previous increment (not the
sign of the tangent's determinant, which flips at bifurcations as well).

This is a reference solver in NumPy (the tangents of :mod:`.static`), for the
few hundred increments of a path; load control stays the fast way to a load.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..forces.loads import total_load
from ..kinematics.checks import check_count, check_dofs, check_positive, check_real, check_vector
from ..model.inversion import inverted_elements
from .static import external_load, linearisation, newton_increment, singularity_message
from .errors import StaticSolveError


@dataclass
class PathResult:
    """An equilibrium path from the reference.

    Attributes
    ----------
    load_factors
        lambda at every accepted point (the reference first, at 0).
    states
        Reduced coordinates p at those points.
    negative_eigenvalues
        The tangent's negative eigenvalues there (0: a stable equilibrium).
    limit_points
        Load factors where lambda turns along the path (a maximum: the load
        a branch carries; a minimum: where a snap-through comes back), the
        extremum of the parabola in the path's length through the three
        points around the turn.
    stability_changes
        ``(lambda_a, lambda_b, count_a, count_b)`` for every pair of
        neighbouring points whose negative-eigenvalue counts differ: an
        eigenvalue crossed zero between them, at a limit point (where lambda
        turns too) or at a bifurcation onto another path (where it does not;
        a structure with imperfections follows that one).
        :func:`~skfem_crbf.solvers.buckling.critical_load` narrows such a
        bracket on the rising part of a path.
    reached
        True if the path got to ``lam_end`` (the last point is there).
    message
        Why the path ended.
    iterations, wall_time_s
        Corrector iterations in all and the time taken.
    """

    load_factors: np.ndarray
    states: list
    negative_eigenvalues: list
    limit_points: list
    stability_changes: list
    reached: bool
    message: str
    iterations: int
    wall_time_s: float = field(default=0.0)


def trace_path(model, loads, fixed, fixed_values=None, arc_length: float | None = None, lam_end: float = 1.0,
               max_points: int = 200, tol: float = 1e-10, max_iter: int = 20, target_iterations: int = 5,
               max_arc: float = 4.0, t: float = 0.0) -> PathResult:
    """Follow the static equilibrium path of ``model`` under ``loads`` x lambda from lambda = 0.

    Parameters
    ----------
    model, loads, fixed, fixed_values, t
        As for :func:`~skfem_crbf.solvers.static.solve_static`.
    arc_length
        First increment's length in the free coordinates (default: a tenth
        of the linear response to the load at ``lam_end``).  It then grows or
        shrinks so that increments take about ``target_iterations``, up to
        ``max_arc`` times the first.
    lam_end
        The path ends where lambda reaches it (landed on exactly, by load
        control from the crossing increment).
    max_points
        Accepted increments before the path ends unreached.
    tol
        Convergence when ``|R_free| <= tol |F|`` (F the load at the start).

    Returns
    -------
    PathResult
        The path; ``reached`` says whether it got to ``lam_end``.  A path
        that cannot go on (the increment falls below 1e-6 of the first, a
        rotation singularity, only inverted states ahead, a return to zero
        load) ends there with ``message`` saying so; its points are kept.
    """
    max_points, max_iter = check_count(max_points, "max_points"), check_count(max_iter, "max_iter")
    max_arc = check_positive(max_arc, "max_arc")
    target_iterations = check_count(target_iterations, "target_iterations")
    tol, lam_end, t = check_positive(tol, "tol"), check_positive(lam_end, "lam_end"), check_real(t, "t")
    t0 = time.perf_counter()
    p = model.p0.copy()
    fixed = check_dofs(fixed, model.n_p)
    p[fixed] = model.p0[fixed] if fixed_values is None else check_vector(fixed_values, fixed.size, "fixed_values")
    free = np.setdiff1d(np.arange(model.n_p), fixed)
    loads = total_load(loads)
    e0 = model.to_ancf(p)
    fscale = float(np.linalg.norm(loads.force(e0, t))) or 1.0
    external = external_load(model, loads, t)
    linearise = linearisation(model, loads.stiffness(e0, t), free)

    def direction(q):  # g = d(B^T F)/d lambda on the free coordinates: the load at lambda = 1, mapped
        _, B = model.layout.evaluate(q)
        return (B.T @ external(q, 1.0)[0])[free]

    def system(q, lam):  # free residual, its tangent's solve of [-R, g] and the tangent
        F, K = external(q, lam)
        R, tangent = linearise(q, F, K)
        return R, tangent, direction(q)

    R, tangent, g = system(p, 0.0)
    dp_t = tangent(g)
    dl = check_positive(arc_length, "arc_length") if arc_length is not None else 0.1 * lam_end * np.linalg.norm(dp_t)
    first = dl
    lams, states, negative, turns = [0.0], [p.copy()], [tangent.inertia()[0]], []
    last_dp, iterations, message, reached, rejected = None, 0, "", False, ""
    arcs = [0.0]  # the path's length in the free coordinates at each point
    lam = 0.0
    while len(lams) <= max_points:
        if dl < 1e-6 * first:
            message = f"the increment fell below 1e-6 of the first at load factor {lam:.6g}{rejected}"
            break
        # predictor: along the tangent, in the sense of the last increment
        sense = 1.0 if last_dp is None else float(np.sign(dp_t @ last_dp) or 1.0)
        dlam = sense * dl / max(np.linalg.norm(dp_t), 1e-300)
        ok, it, trial = _corrector(system, p, lam, dlam * dp_t, dlam, dl, free, tol * fscale, max_iter)
        iterations += it
        rejected = ""
        if ok:
            q, lam_new = trial
            near = model.layout.rotation_singularity(q, free)
            if near is not None:
                message = singularity_message(near, lam_new)
                break
            if inverted_elements(model, model.to_ancf(q)).size:  # an equilibrium of the energy only
                ok, rejected = False, " (the states ahead invert elements: det F <= 0)"
        if not ok:
            dl *= 0.5
            continue
        step = q[free] - p[free]
        if (lam - lam_end) * (lam_new - lam_end) <= 0.0 and lam_new != lam:
            # the increment crosses lam_end: land on it by load control from the interpolated state
            landed = p.copy()
            landed[free] += (lam_end - lam) / (lam_new - lam) * step
            out = {}
            conv, it = newton_increment(model, external, landed, free, linearise, lam_end, tol, max_iter, fscale, out)
            iterations += it
            if conv:
                lams.append(lam_end)
                states.append(landed)
                negative.append(out["tangent"].inertia()[0])
                reached, message = True, f"reached load factor {lam_end:g}"
            else:
                lams.append(lam_new)
                states.append(q.copy())
                negative.append(system(q, lam_new)[1].inertia()[0])
                message = f"passed load factor {lam_end:g}, but Newton at it did not converge from the path"
            break
        p, lam, last_dp = q, lam_new, step
        lams.append(lam)
        states.append(q.copy())
        arcs.append(arcs[-1] + float(np.linalg.norm(step)))
        if len(lams) >= 3 and (lams[-1] - lams[-2]) * (lams[-2] - lams[-3]) < 0.0:
            turns.append(_extremum(arcs[-3:], lams[-3:]))  # lambda turned at the point before
        R, tangent, g = system(p, lam)
        negative.append(tangent.inertia()[0])
        dp_t = tangent(g)
        if lam <= 0.0:
            message = "the path returned to zero load"
            break
        dl = min(dl * float(np.clip(np.sqrt(target_iterations / max(it, 1)), 0.5, 1.5)), max_arc * first)
    else:
        message = f"{max_points} points without reaching load factor {lam_end:g}"
    return PathResult(load_factors=np.array(lams), states=states, negative_eigenvalues=negative,
                      limit_points=turns, stability_changes=[
                          (lams[k - 1], lams[k], negative[k - 1], negative[k]) for k in range(1, len(lams))
                          if negative[k] != negative[k - 1]], reached=reached, message=message, iterations=iterations,
                      wall_time_s=time.perf_counter() - t0)


def _extremum(x, y) -> float:
    """The extreme value of the parabola through three points (x increasing)."""
    c2, c1, c0 = np.polyfit(np.asarray(x) - x[1], y, 2)
    return float(c0 - c1 * c1 / (4.0 * c2)) if c2 != 0.0 else float(y[1])


def _corrector(system, p, lam, dp, dlam, dl, free, tol_abs, max_iter):
    """Newton on R = 0 with |dp| = dl (Crisfield's cylindrical constraint); ``(ok, iterations, (q, lambda))``."""
    for it in range(1, max_iter + 1):
        q = p.copy()
        q[free] += dp
        R, tangent, g = system(q, lam + dlam)
        if not np.all(np.isfinite(R)):
            return False, it, None
        if np.linalg.norm(R) <= tol_abs:
            return True, it - 1, (q, lam + dlam)
        try:
            both = tangent(np.column_stack([-R, g]))
        except (np.linalg.LinAlgError, RuntimeError, ValueError):
            return False, it, None
        d_r, d_g = both[:, 0], both[:, 1]
        u = dp + d_r
        a, b, c = d_g @ d_g, 2.0 * d_g @ u, u @ u - dl * dl
        disc = b * b - 4.0 * a * c
        if not (disc >= 0.0 and a > 0.0):
            return False, it, None
        roots = ((-b + np.sqrt(disc)) / (2 * a), (-b - np.sqrt(disc)) / (2 * a))
        # the root that keeps the increment nearest its direction (the other one turns back along the path)
        dd = max(roots, key=lambda r: float((u + r * d_g) @ dp))
        dp, dlam = u + dd * d_g, dlam + dd
    return False, max_iter, None
