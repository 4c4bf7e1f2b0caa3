"""Static equilibrium: Newton-Raphson with adaptive load stepping.

Solves ``B^T (f_int(f(p)) - lambda F_ext(f(p), t)) = 0`` on the free reduced
coordinates for lambda going from 0 to 1, with loads that follow the load
protocol of :mod:`skfem_crbf.forces.loads` (evaluated at a fixed time t).  An increment whose Newton
iterations diverge or do not converge is halved (cut-back) and retried;
after an easy increment the next one grows.  A converged state that inverts
an element (det F <= 0, :mod:`skfem_crbf.model.inversion`) is rejected like
a diverged one.  Failure raises :class:`StaticSolveError` carrying the last
converged state and the reason load stepping stopped: a limit point (the
tangent's smallest eigenvalue falling to zero, ``.limit_point``) or
iterations that diverge while it does not fall.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import scipy.sparse.linalg as spla

from ..forces.loads import total_load
from ..kinematics.checks import check_count, check_dofs, check_positive, check_real, check_vector
from ..model.reduced import ReducedMap, split_node_local
from ..model.inversion import inverted_elements
from ..model.linalg import BandedLU
from ..model.step_data import model_support
from .errors import StaticSolveError
from .stability import band_inertia, dense_inertia, limit_point, smallest_eigenvalue


@dataclass
class StaticResult:
    """Converged static state.

    Attributes
    ----------
    p, e
        Reduced and ANCF coordinates.
    newton_iterations
        Total Newton iterations (all increments).
    load_steps
        Accepted load increments.
    cutbacks
        Rejected (halved) increments.
    wall_time_s
        Solve time.
    history
        Accepted load factors.
    negative_eigenvalues
        At each accepted load factor, the number of negative eigenvalues of
        the tangent on the free coordinates (0: a stable equilibrium).
    """

    p: np.ndarray
    e: np.ndarray
    newton_iterations: int
    load_steps: int
    cutbacks: int
    wall_time_s: float
    history: list = field(default_factory=list)
    negative_eigenvalues: list = field(default_factory=list)

    @property
    def stable(self) -> bool:
        """True if the final equilibrium is stable (positive definite tangent on the free coordinates)."""
        return bool(self.negative_eigenvalues) and self.negative_eigenvalues[-1] == 0


def solve_static(model, loads, fixed, fixed_values=None, load_steps: int = 1, tol: float = 1e-10,
                 max_iter: int = 25, min_increment: float = 1e-4, p_start=None,
                 t: float = 0.0, compiled: bool | None = None) -> StaticResult:
    """Solve the static problem of ``model`` under ``loads``.

    Parameters
    ----------
    model
        :class:`~skfem_crbf.model.beam.BeamModel`.
    loads
        A load or a list of loads (:mod:`skfem_crbf.forces.loads`), scaled
        by the load factor.
    fixed
        Reduced DOF indices held fixed (e.g. ``model.clamp(...)``).
    fixed_values
        Their values (default: the reference ``model.p0``).
    load_steps
        Initial number of equal load increments.
    tol
        Convergence when the free residual satisfies
        ``|R_free| <= tol * |F_ext(e_start)|``, the full external
        force of every load at the start state (or the Newton correction
        is at round-off level).
    max_iter
        Newton iterations per increment before cut-back.
    min_increment
        Smallest load increment before giving up.
    p_start
        Initial guess (default the reference).
    t
        Time at which time-dependent loads are evaluated.
    compiled
        ``None`` (default): the Newton iterations run compiled
        (:mod:`skfem_crbf.solvers.static_compiled`) where the model and loads
        allow it; ``True`` requires that (``ValueError`` naming the obstacle);
        ``False``: the NumPy reference.  Both reach the same accepted states
        (to round-off) with the same cut-backs; only an increment that
        diverges may stop after a different number of iterations.
    """
    load_steps = check_count(load_steps, "load_steps")
    if compiled not in (None, True, False):
        raise ValueError(f"compiled must be None, True or False, got {compiled!r}")
    max_iter = check_count(max_iter, "max_iter")
    tol = check_positive(tol, "tol")
    min_increment = check_positive(min_increment, "min_increment", high=1.0)
    t = check_real(t, "t")
    t0 = time.perf_counter()
    p = model.p0.copy() if p_start is None else check_vector(p_start, model.n_p, "p_start")
    fixed = check_dofs(fixed, model.n_p)
    if fixed_values is not None:
        p[fixed] = check_vector(fixed_values, fixed.size, "fixed_values")
    else:
        p[fixed] = model.p0[fixed]
    keep = np.ones(model.n_p, dtype=bool)
    keep[fixed] = False
    free = np.flatnonzero(keep)  # = setdiff1d(arange(n_p), fixed), without its sort
    loads = total_load(loads)
    e_start = model.to_ancf(p)
    f_start = loads.force(e_start, t)
    if not np.all(np.isfinite(f_start)):
        raise ValueError("the external load contains NaN or infinite values")
    # relative to the load itself: a floor in newtons would make small-unit models converge to an
    # absolute residual far above their load (a 4 mm beam under 1e-8 N)
    fscale = float(np.linalg.norm(f_start)) or 1.0
    reason = model_support(model, loads) if compiled is not False else "compiled=False"
    if compiled is True and reason is not None:
        raise ValueError(f"compiled=True: {reason}")
    if reason is None:
        from .static_compiled import CompiledNewton
        newton = _compiled_newton(CompiledNewton(model, loads, free, t), tol * fscale, max_iter)
    else:
        linearise = linearisation(model, loads.stiffness(e_start, t), free)
        external = external_load(model, loads, t)

        def newton(trial, target, last):
            return newton_increment(model, external, trial, free, linearise, target, tol, max_iter, fscale, last)

    lam, dlam = 0.0, 1.0 / load_steps
    before = (lam, p)  # the accepted state before the last: the failure diagnosis's second point
    iterations = cutbacks = 0
    history, negative = [], []
    inverted = None  # (load factor, elements) of the last trial rejected as inverted
    while lam < 1.0 - 1e-14:
        dlam = min(dlam, 1.0 - lam)
        target = lam + dlam
        trial = p.copy()
        last = {}
        ok, it = newton(trial, target, last)
        iterations += it
        near = model.layout.rotation_singularity(trial, free)
        if ok and near is not None:
            # B loses rank there: B^T R = 0 no longer means equilibrium, so this is no answer
            raise StaticSolveError(singularity_message(near, target), p=p, load_factor=lam)
        if ok and hasattr(model, "volume_rule"):
            bad = inverted_elements(model, model.to_ancf(trial))
            if bad.size:  # an equilibrium of the energy, not of a material: cut back as for divergence
                ok, inverted = False, (target, bad)
        if ok:
            before, inverted = (lam, p), None
            p, lam = trial, target
            history.append(lam)
            negative.append(last["tangent"].inertia()[0])
            if it <= 4:
                dlam *= 2.0
        else:
            cutbacks += 1
            dlam *= 0.5
            if dlam < min_increment:
                star = None
                if near is not None:
                    why = singularity_message(near, target)
                else:
                    why, star = _limit_message(model, loads, t, free, [before, (lam, p)])
                if inverted is not None:
                    why += (f"; the last converged trial (load factor {inverted[0]:.6g}) inverts element(s) "
                            f"{_listed(inverted[1])} (det F <= 0) and was rejected")
                raise StaticSolveError(
                    f"Newton did not converge: load increment fell below {min_increment:g} at load "
                    f"factor {lam:.6g} ({cutbacks} cut-backs); {why}; the last converged state is kept in "
                    "the exception (.p, .load_factor)", p=p, load_factor=lam, limit_point=star,
                    inverted=None if inverted is None else inverted[1])
    return StaticResult(p=p, e=model.to_ancf(p), newton_iterations=iterations,
                        load_steps=len(history), cutbacks=cutbacks,
                        wall_time_s=time.perf_counter() - t0, history=history,
                        negative_eigenvalues=negative)


def _compiled_newton(solver, tol_abs, max_iter):
    """``newton(p, lam, last)`` of the compiled path; ``last["tangent"]`` gives the inertia."""
    def newton(trial, target, last):
        ok, it = solver(trial, target, tol_abs, max_iter)
        last["tangent"] = solver
        return ok, it
    return newton


def singularity_message(near, lam: float) -> str:
    """The error text for a node at its rotation singularity (``near`` from ``rotation_singularity``)."""
    node, measure, threshold, name = near
    return (f"node {node}: the {name} rotation parameters reach their singularity at load factor "
            f"{lam:.6g} (measure {measure:.3g} < {threshold}), where the reduced equilibrium no longer "
            "implies equilibrium; use rotation_frame='reference' (the default), rotation='rotation_vector' "
            "(CLI: --rotation rotation_vector) "
            "or an ANCF element")


def _listed(items, most: int = 8) -> str:
    shown = ", ".join(str(int(i)) for i in items[:most])
    return shown + (f" and {len(items) - most} more" if len(items) > most else "")


#: a falling smallest eigenvalue that extrapolates to zero within this share of the load factor
#: reached (plus ``LIMIT_REACH_ABS``) marks a limit point (docs/limits.md)
LIMIT_REACH, LIMIT_REACH_ABS = 0.05, 1e-3


def _limit_message(model, loads, t, free, accepted) -> tuple[str, float | None]:
    """Why load stepping stopped, judged from the tangent at the last two accepted states.

    A limit point (the tangent turning singular as the load grows) cannot be
    passed by load control, however small the increments: no equilibrium of
    this path carries more load.  Load stepping cannot tell that from a
    diverging iteration, so the smallest eigenvalue is measured at the two
    states (a failure path only: two eigenvalue solves).  No size of the
    eigenvalue alone says "singular": a regular slender beam's tangent has
    eigenvalues 1e-13 of its largest entry, so only their fall counts.
    """
    external = external_load(model, loads, t)

    def smallest(lam, p):
        F, K = external(p, lam)
        return smallest_eigenvalue(model.reduced_residual(p, F, K)[1][free][:, free])

    (lam0, p0), (lam1, p1) = accepted
    mu1 = smallest(lam1, p1)
    if lam1 <= lam0:  # no increment was accepted: one state
        return (f"no increment was accepted; the tangent's smallest eigenvalue at the start is {mu1:.3g}: "
                "try more load_steps or max_iter"), None
    mu0 = smallest(lam0, p0)
    star = limit_point([(lam0, mu0), (lam1, mu1)])
    if star is not None and star - lam1 <= LIMIT_REACH * lam1 + LIMIT_REACH_ABS:
        return (f"the tangent's smallest eigenvalue falls from {mu0:.3g} (load factor {lam0:.6g}) to {mu1:.3g} "
                f"(load factor {lam1:.6g}) and extrapolates to zero near load factor {star:.4g}: a limit point, "
                "the largest load this model carries on its path (load stepping cannot pass it; a finer mesh "
                "moves a discretisation's limit, a real one is the structure's strength)"), star
    return (f"the tangent's smallest eigenvalue does not fall towards zero ({mu1:.3g} at load factor {lam1:.6g}, "
            f"{mu0:.3g} at {lam0:.6g}), so this is no limit point: the iterations diverge short of the next "
            "state; try more load_steps or max_iter"), None


def external_load(model, loads, t: float):
    """The scaled external load as a function of the state.

    Returns
    -------
    callable
        ``external(p, lam) -> (F, K)``: ``lam`` times the ANCF force of
        ``loads`` at time ``t`` and its stiffness ``dF/de`` (None for dead
        loads, whose force is evaluated once).
    """
    if loads.dead:
        F0 = loads.force(model.e0, t)
        return lambda p, lam: (lam * F0, None)

    def evaluate(p, lam):
        e = model.to_ancf(p)
        K = loads.stiffness(e, t)
        return lam * loads.force(e, t), (None if K is None else lam * K)
    return evaluate


def linearisation(model, K_load, free: np.ndarray):
    """The free residual and a lazy tangent solver at a state.

    The tangent goes straight into band storage on the free unknowns
    (reduced coordinates are numbered node by node, so it is banded); a load
    that couples different nodes breaks the band and takes the global sparse
    tangent and LU instead.

    Returns
    -------
    callable
        ``linearise(p, fext, Kext) -> (R_free, tangent)``; ``tangent(b)``
        solves the free tangent for ``b`` (one or more columns) and
        ``tangent.inertia()`` counts its negative and zero eigenvalues.
    """
    if K_load is not None and split_node_local(K_load, model.layout.ne)[1] is not None:
        def sparse(p, fext, Kext):
            R, K = model.reduced_residual(p, fext, Kext)
            return R[free], _Tangent(K[free][:, free])
        return sparse
    reduced = ReducedMap(model, free)
    kl, ku = reduced.assembler.kl, reduced.assembler.ku

    def banded(p, fext, Kext):
        r, S = model.reduced_forces(p, fext, Kext, reduced=reduced)
        return r, _Tangent(reduced.band(S), kl, ku)
    return banded


class _Tangent:
    """The free tangent at an iterate: factorised only if a Newton step needs it."""

    def __init__(self, K, kl=None, ku=None):
        self.K, self.kl, self.ku = K, kl, ku

    def __call__(self, b):
        if self.kl is None:
            return spla.splu(self.K.tocsc()).solve(b)
        return BandedLU(self.K.copy(), self.kl, self.ku).solve(b)

    def inertia(self) -> tuple[int, int]:
        """Negative and zero eigenvalue counts (the stability of an equilibrium)."""
        if self.kl is None:
            return dense_inertia(self.K.toarray())
        return band_inertia(self.K, self.kl, self.ku)


def newton_increment(model, external, p: np.ndarray, free: np.ndarray, linearise, lam: float, tol: float,
                     max_iter: int, fscale: float, out: dict | None = None) -> tuple[bool, int]:
    """Newton iterations at load factor ``lam``, in place on ``p``.

    ``external`` and ``linearise`` come from :func:`external_load` and
    :func:`linearisation`; convergence at ``|R_free| <= tol * fscale`` or a
    correction at round-off level.

    Returns
    -------
    (converged, iterations)
        ``out["tangent"]`` receives the tangent at the last iterate (for the inertia).
    """
    r0 = None
    out = {} if out is None else out
    for it in range(1, max_iter + 1):
        fext, Kext = external(p, lam)
        Rf, solve = linearise(p, fext, Kext)
        out["tangent"] = solve
        rn = np.linalg.norm(Rf)
        if not np.isfinite(rn):
            return False, it
        if r0 is None:
            r0 = rn
        if rn <= tol * fscale:
            return True, it - 1
        if it > 3 and rn > 1e6 * max(r0, tol * fscale):
            return False, it
        try:
            dp = solve(-Rf)
        except (np.linalg.LinAlgError, RuntimeError):  # splu: RuntimeError for a singular matrix
            return False, it
        if not np.all(np.isfinite(dp)):
            return False, it
        p[free] += dp
        # a correction at round-off level: 1e-12 of the coordinates (a 1e9 condition number, as in
        # slender beams, leaves residuals of 1e-8 N however many more iterations are made)
        if np.linalg.norm(dp) <= 1e-12 * max(np.linalg.norm(p[free]), 1.0):
            return True, it
    return False, max_iter
