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
load-factor correction that keeps the increment nearest its current
direction.  The predictor follows the tangent in the path's sense at the last
point, the tangent there oriented along the increment that reached it (not
the sign of the tangent's determinant, which flips at bifurcations as well).
An increment that holds a turn of the load factor is shortened until the turn
is located, so that no increment steps over a limit point.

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

#: a turn of the load factor is located to this share of ``lam_end`` (the increment holding it is halved)
TURN_TOL = 1e-3
#: what a tangent that cannot be factorised raises (scipy's banded LU, splu)
_SINGULAR = (np.linalg.LinAlgError, RuntimeError, ValueError)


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
        How many negative eigenvalues the tangent has there (0: a stable
        equilibrium), as :class:`~skfem_crbf.solvers.static.StaticResult`.
    limit_points
        Load factors where lambda turns along the path (a maximum: the load
        a branch carries; a minimum: where a snap-through comes back).  The
        increment holding a turn is shortened until lambda changes by at most
        ``TURN_TOL`` x ``lam_end`` over it; the value is the extremum of the
        cubic through its ends and their slopes.
    limit_kinds
        ``"maximum"`` or ``"minimum"`` for each of them.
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
    limit_kinds: list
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
    f0 = loads.force(e0, t)
    if not np.all(np.isfinite(f0)):
        raise ValueError("the external load contains NaN or infinite values")
    fscale = float(np.linalg.norm(f0))
    if fscale == 0.0:
        raise ValueError("the load is zero: there is no path to follow")
    external = external_load(model, loads, t)
    linearise = linearisation(model, loads.stiffness(e0, t), free)
    screen = hasattr(model, "volume_rule")

    def direction(q):  # g = d(B^T F)/d lambda on the free coordinates: the load at lambda = 1, mapped
        _, B = model.layout.evaluate(q)
        return (B.T @ external(q, 1.0)[0])[free]

    def system(q, lam):  # free residual, the tangent (a lazy solver) and the load's direction
        F, K = external(q, lam)
        R, tangent = linearise(q, F, K)
        return R, tangent, direction(q)

    def admissible(q, lam):  # None, or why the state is no answer
        near = model.layout.rotation_singularity(q, free)
        if near is not None:
            return singularity_message(near, lam)
        if screen and inverted_elements(model, model.to_ancf(q)).size:  # an equilibrium of the energy only
            return "inverted"
        return None

    _, tangent, g = system(p, 0.0)
    try:
        dp_t = tangent(g)
    except _SINGULAR as exc:
        raise StaticSolveError(f"the tangent at the reference cannot be factorised ({exc}): the supports "
                               "leave a mechanism", p=p, load_factor=0.0) from None
    dl = check_positive(arc_length, "arc_length") if arc_length is not None else 0.1 * lam_end * np.linalg.norm(dp_t)
    if not (np.isfinite(dl) and dl > 0.0):
        raise ValueError(f"no first increment from the linear response (length {dl!r}); give arc_length")
    first = dl
    lams, states, negative, turns, kinds = [0.0], [p.copy()], [tangent.inertia()[0]], [], []
    iterations, message, reached, rejected = 0, "", False, ""
    lam, sense = 0.0, 1.0  # sense: whether lambda rises (+1) or falls along the path at the last point
    while len(lams) <= max_points:
        if dl < 1e-6 * first:
            message = f"the increment fell below 1e-6 of the first at load factor {lam:.6g}{rejected}"
            break
        dlam = sense * dl / max(np.linalg.norm(dp_t), 1e-300)
        ok, it, trial = _corrector(system, p, lam, dlam * dp_t, dlam, dl, free, tol * fscale, max_iter)
        iterations += it
        rejected = ""
        if ok:
            q, lam_new, at_q = trial
            why = admissible(q, lam_new)
            if why is not None and why != "inverted":
                message = why
                break
            if why == "inverted":
                ok, rejected = False, " (the states ahead invert elements: det F <= 0)"
        if ok:
            step = q[free] - p[free]
            _, tangent_q, g_q = at_q if at_q is not None else system(q, lam_new)
            try:
                dp_q = tangent_q(g_q)
            except _SINGULAR:
                ok = False  # a singular point exactly: step past it with a shorter increment
        if not ok:
            dl *= 0.5
            continue
        # the path's sense at q: its tangent there, oriented along the increment
        sense_q = float(np.sign(dp_q @ step) or sense)
        turned = sense_q != sense
        if turned and abs(lam_new - lam) > TURN_TOL * lam_end:
            dl *= 0.5  # a turn inside the increment: shorten it until the turn is located to TURN_TOL
            continue
        if (lam - lam_end) * (lam_new - lam_end) <= 0.0 and lam_new != lam:
            # the increment crosses lam_end: land on it by load control, from the secant, or from the
            # tangent at the start where a turn lies inside (the secant would start on the far side)
            landed = p.copy()
            landed[free] += (lam_end - lam) * dp_t if turned else (lam_end - lam) / (lam_new - lam) * step
            out = {}
            conv, it = newton_increment(model, external, landed, free, linearise, lam_end, tol, max_iter, fscale,
                                        out)
            iterations += it
            if conv and admissible(landed, lam_end) is None:
                lams.append(lam_end)
                states.append(landed)
                negative.append(out["tangent"].inertia()[0])
                reached, message = True, f"reached load factor {lam_end:g}"
            else:
                message = f"the path crosses load factor {lam_end:g}, but Newton there did not reach an answer"
            break
        if turned:  # located to TURN_TOL: the extremum of the cubic through both ends and their slopes
            slopes = (sense / max(np.linalg.norm(dp_t), 1e-300), sense_q / max(np.linalg.norm(dp_q), 1e-300))
            turns.append(_extremum(float(np.linalg.norm(step)), lam, lam_new, *slopes, sense > 0))
            kinds.append("maximum" if sense > 0 else "minimum")
        p, lam, dp_t, sense = q, lam_new, dp_q, sense_q
        lams.append(lam)
        states.append(q.copy())
        negative.append(tangent_q.inertia()[0])
        if lam <= 0.0:
            message = "the path returned to zero load"
            break
        dl = min(dl * float(np.clip(np.sqrt(target_iterations / max(it, 1)), 0.5, 1.5)), max_arc * first)
    else:
        message = f"{max_points} points without reaching load factor {lam_end:g}"
    changes = [(float(lams[k - 1]), float(lams[k]), int(negative[k - 1]), int(negative[k]))
               for k in range(1, len(lams)) if negative[k] != negative[k - 1]]
    return PathResult(load_factors=np.array(lams), states=states, negative_eigenvalues=negative,
                      limit_points=turns, limit_kinds=kinds, stability_changes=changes, reached=reached,
                      message=message, iterations=iterations, wall_time_s=time.perf_counter() - t0)


def _extremum(length: float, l0: float, l1: float, d0: float, d1: float, maximum: bool) -> float:
    """The extreme load factor of the cubic in the path's length with ends (0, l0), (length, l1), slopes d0, d1."""
    x = np.linspace(0.0, 1.0, 201)
    h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
    values = h00 * l0 + h10 * length * d0 + h01 * l1 + h11 * length * d1
    return float(values.max() if maximum else values.min())


def _corrector(system, p, lam, dp, dlam, dl, free, tol_abs, max_iter):
    """Newton on R = 0 with |dp| = dl (Crisfield's cylindrical constraint).

    Returns ``(ok, iterations, (q, lambda, system(q, lambda) or None))``: the
    converged state with its residual, tangent and load direction where the
    last assembly was at it (None after a round-off correction moved it).
    """
    for it in range(1, max_iter + 1):
        q = p.copy()
        q[free] += dp
        at_q = system(q, lam + dlam)
        R, tangent, g = at_q
        if not np.all(np.isfinite(R)):
            return False, it, None
        if np.linalg.norm(R) <= tol_abs:
            return True, it - 1, (q, lam + dlam, at_q)
        try:
            both = tangent(np.column_stack([-R, g]))
        except _SINGULAR:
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
        new = u + dd * d_g
        # a correction at round-off level: slender beams' residuals stall above tol (as newton_increment)
        small = np.linalg.norm(new - dp) <= 1e-12 * max(np.linalg.norm(q[free]), 1.0) and \
            abs(dd) <= 1e-12 * max(abs(lam + dlam), 1.0)
        dp, dlam = new, dlam + dd
        if small:
            q = p.copy()
            q[free] += dp
            return True, it, (q, lam + dlam, None)
    return False, max_iter, None
