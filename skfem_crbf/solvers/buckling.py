"""The critical load of a static equilibrium that has turned unstable, and its buckling mode."""
from __future__ import annotations

import numpy as np

from ..forces.loads import scaled, total_load
from .errors import StaticSolveError
from .stability import describe_mode
from .static import StaticResult, solve_static


def critical_load(model, loads, fixed, result: StaticResult, rtol: float = 1e-3, **options) -> dict:
    """Bisect the load factor at which the tangent's negative-eigenvalue count first changes.

    Parameters
    ----------
    model, loads, fixed
        As given to :func:`~skfem_crbf.solvers.static.solve_static`.
    result
        Its result; its load history brackets the change (the reference,
        load factor 0, counts as stable).
    rtol
        Width of the final bracket relative to the critical load factor.
    options
        Passed on to ``solve_static`` for the solves inside the bracket.

    Returns
    -------
    dict
        ``load_factor`` (the upper end of the bracket: the first unstable
        factor found), ``bracket``, ``solves`` and ``mode`` (the tangent's
        lowest eigenvector there, described by :func:`describe_mode`).
        Raises ``ValueError`` if the result is stable throughout.
    """
    counts = [0] + list(result.negative_eigenvalues)
    factors = [0.0] + list(result.history)
    change = next((i for i in range(1, len(counts)) if counts[i] != counts[i - 1]), None)
    if change is None:
        raise ValueError("the tangent's inertia does not change along the load history: no critical load")
    lo, hi = factors[change - 1], factors[change]
    base = total_load(loads)
    fixed = np.unique(np.asarray(fixed, dtype=int))
    free = np.setdiff1d(np.arange(model.n_p), fixed)
    p_lo, p_hi = (model.p0 if change == 1 else None), result.p if change == len(counts) - 1 else None
    solves = 0

    def solve_at(lam, p_start):
        nonlocal solves
        solves += 1
        return solve_static(model, scaled(base, lambda t, c=lam: c), fixed, p_start=p_start, **options)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        try:
            r = solve_at(mid, p_lo)
        except StaticSolveError:
            break  # the bracket cannot be narrowed further: report it as it is
        if r.negative_eigenvalues[-1] == counts[change - 1]:
            lo, p_lo = mid, r.p
        else:
            hi, p_hi = mid, r.p
    if p_hi is None:
        p_hi = solve_at(hi, p_lo).p
    mode = _lowest_mode(model, base, free, p_hi, hi, options.get("t", 0.0))
    return {"load_factor": hi, "bracket": [lo, hi], "solves": solves,
            "mode": describe_mode(model, free, mode)}


def _lowest_mode(model, loads, free, p, lam, t):
    e = model.to_ancf(p)
    K_load = loads.stiffness(e, t)
    _, K = model.reduced_residual(p, lam * loads.force(e, t), None if K_load is None else lam * K_load)
    K = K.toarray()[np.ix_(free, free)]
    w, V = np.linalg.eigh(0.5 * (K + K.T))
    return V[:, 0]


def buckled_branch(model, loads, fixed, result: StaticResult, amplitudes=(0.01, 0.05, 0.2),
                   **options) -> StaticResult:
    """Follow the buckled branch: perturb an unstable equilibrium along its lowest mode and solve again.

    The state is moved along the tangent's lowest eigenvector so that the
    largest nodal translation is ``amplitude`` times the beam length, and
    the full load is solved from there; the amplitudes are tried in turn,
    each on both sides, until the solve lands on a stable equilibrium.

    Raises
    ------
    StaticSolveError
        If no perturbation leads to a stable equilibrium.
    """
    if result.stable:
        raise ValueError("the equilibrium is stable: there is no buckled branch to follow")
    base = total_load(loads)
    fixed = np.unique(np.asarray(fixed, dtype=int))
    free = np.setdiff1d(np.arange(model.n_p), fixed)
    mode = _lowest_mode(model, base, free, result.p, 1.0, options.get("t", 0.0))
    dp = np.zeros(model.n_p)
    dp[free] = mode
    de = model.layout.evaluate(model.p0)[1] @ dp
    reach = max(np.abs(model.node_position(de, k)).max() for k in range(model.beam.nnodes))
    length = float(np.ptp(model.beam.mesh.p[0]))
    options.setdefault("load_steps", 1)
    for amplitude in amplitudes:
        for sign in (1.0, -1.0):
            try:
                res = solve_static(model, base, fixed, p_start=result.p + sign * amplitude * length / reach * dp,
                                   **options)
            except StaticSolveError:
                continue
            if res.stable:
                return res
    raise StaticSolveError(f"no stable buckled equilibrium found from perturbations of {amplitudes} L along the "
                           "buckling mode", p=result.p, load_factor=1.0)
