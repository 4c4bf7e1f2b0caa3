"""Stability of static equilibria: the inertia of the tangent, the critical load and its mode.

An equilibrium is stable where the tangent on the free coordinates is
positive definite.  Its inertia (the number of negative eigenvalues) comes
from pivot-free LDL^T factorisations of the band, shifted by plus and minus
a small multiple of its largest entry (Sylvester's law of inertia), as
commercial codes report "negative pivots" at every converged increment; it
costs O(n b^2), far less than one Newton iteration.  For a non-symmetric
tangent (follower loads) the symmetric part is used.

Where load stepping gives up, :func:`smallest_eigenvalue` and
:func:`limit_point` tell a limit point (the tangent turning singular as the
load grows) from iterations that diverge at a regular tangent.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit


@njit(cache=True)
def _ldl_band(ab, kl, ku, shift=0.0):
    """Negative and zero pivots of (the symmetric part of a gbtrf-stored band matrix) + ``shift`` I, by LDL^T."""
    n = ab.shape[1]
    b = max(kl, ku)
    # symmetric part in lower band storage: L[d, j] = A_sym[j + d, j]
    L = np.zeros((b + 1, n))
    for j in range(n):
        for d in range(0, b + 1):
            i = j + d
            if i >= n:
                break
            lo = ab[kl + ku + i - j, j] if i - j <= kl else 0.0  # A[i, j]
            up = ab[kl + ku + j - i, i] if i - j <= ku else 0.0  # A[j, i]
            L[d, j] = 0.5 * (lo + up)
        L[0, j] += shift
    D = np.zeros(n)
    scale = 0.0
    for j in range(n):
        scale = max(scale, abs(L[0, j]))
    neg = 0
    zero = 0
    dmin = np.inf
    for j in range(n):
        dj = L[0, j]
        for k in range(max(0, j - b), j):
            l = L[j - k, k]
            dj -= l * l * D[k]
        D[j] = dj
        if abs(dj) <= 1e-14 * scale:
            zero += 1
            dj = 1e-300 if dj >= 0 else -1e-300
            D[j] = dj
        elif dj < 0:
            neg += 1
        dmin = min(dmin, dj / scale)
        for d in range(1, b + 1):
            i = j + d
            if i >= n:
                break
            s = L[d, j]
            for k in range(max(0, i - b), j):
                s -= L[i - k, k] * L[j - k, k] * D[k]
            L[d, j] = s / dj
    return neg, zero, dmin


def band_inertia(ab: np.ndarray, kl: int, ku: int) -> tuple[int, int]:
    """``(negative, zero)`` eigenvalue counts of the symmetric part of a band matrix.

    Zero means below ``1e-12`` times the largest entry in size.
    The counts come from two factorisations, of the matrix shifted by
    plus and minus that bound (the negative pivots of ``K + s I`` count the
    eigenvalues below -s, those of ``K - s I`` the ones below s): a
    pivot-free LDL^T of a (nearly) singular matrix meets a (nearly) zero
    pivot and, dividing by it, miscounts the pivots after it, while the
    shifted matrices have no eigenvalue near zero.
    """
    ab = np.ascontiguousarray(ab, dtype=float)
    s = 1e-12 * float(np.max(np.abs(ab), initial=0.0))
    if not np.isfinite(s):
        raise ValueError("stability: the tangent has entries that are not finite")
    if s == 0.0:
        return 0, int(ab.shape[1])  # the zero matrix
    below = _ldl_band(ab, int(kl), int(ku), s)[0]
    return int(below), int(_ldl_band(ab, int(kl), int(ku), -s)[0] - below)


def dense_inertia(K: np.ndarray) -> tuple[int, int]:
    """The same for a dense matrix (the sparse path of statics)."""
    w = np.linalg.eigvalsh(0.5 * (K + K.T))
    tiny = np.abs(w) <= 1e-12 * max(np.abs(w).max(), 1e-300)
    return int(np.sum((w < 0) & ~tiny)), int(np.sum(tiny))


def describe_mode(model, free: np.ndarray, mode: np.ndarray) -> dict:
    """Where a mode moves the beam: shares of its nodal translation along the beam's own axes and its twist.

    ``translation_share`` splits the squared nodal translations into axial,
    d2 and d3 parts; ``twist_share`` is the share of the section twist
    (rotation about the axis, times half the section width) in the whole.
    A lateral-torsional mode of a beam loaded along d2 moves along d3 and
    twists; a column's flexural mode moves along d3 (or d2) without twist.
    The mode's reduced coordinates are mapped to ANCF ones with B at the
    reference: a description of its shape, and the shares depend on the
    scaling of the reduced coordinates (rotation parameters against gradients).
    """
    dp = np.zeros(model.n_p)
    dp[free] = mode
    e0, B = model.layout.evaluate(model.p0)
    de = B @ dp
    names = model.elem.dofnames
    ne = model.layout.ne
    frames = model.beam.frames
    u = np.array([frames[k].T @ model.node_position(de, k) for k in range(model.beam.nnodes)])
    iy = 3 * names.index("r_y")
    twist = np.array([frames[k][:, 2] @ de[k * ne + iy:k * ne + iy + 3] for k in range(model.beam.nnodes)])
    trans = (u**2).sum(axis=0)
    tw = float((twist**2).sum()) * (0.5 * max(model.beam.width, model.beam.height)) ** 2
    total = trans.sum() + tw
    share = trans / total if total > 0 else trans
    twist_share = tw / total if total > 0 else 0.0
    axis = ("axial", "in the load plane (d2)", "out of the load plane (d3)")[int(np.argmax(share))]
    label = f"lateral-torsional ({axis} with twist)" if axis.startswith("out") and twist_share > 1e-3 \
        else f"flexural, {axis}" if not axis.startswith("axial") else axis
    return {"translation_share": dict(zip(("axial", "d2", "d3"), np.round(share, 4).tolist())),
            "twist_share": round(float(twist_share), 4), "label": label}


def smallest_eigenvalue(K) -> float:
    """The smallest modulus of the eigenvalues of a square (sparse or dense) matrix.

    The tangent of a nonconservative load (a dead moment in 3D) is not
    symmetric, so the general eigenproblem is solved: densely up to 400
    unknowns, by shift-invert about zero above.  A matrix that cannot be
    factorised there is singular: 0; an eigensolver that does not converge
    gives NaN (undetermined).
    """
    n = K.shape[0]
    if n <= 400:
        dense = K.toarray() if sp.issparse(K) else np.asarray(K, dtype=float)
        return float(np.min(np.abs(np.linalg.eigvals(dense)), initial=np.inf))
    try:
        w = spla.eigs(sp.csc_matrix(K), k=1, sigma=0.0, which="LM", return_eigenvectors=False)
    except spla.ArpackNoConvergence:
        return float("nan")
    except RuntimeError:  # splu of the shift-invert: an exactly singular matrix
        return 0.0
    return float(np.abs(w[0]))


def limit_point(states) -> float | None:
    """The load factor at which the tangent's smallest eigenvalue extrapolates to zero, if it falls.

    ``states``: ``(load factor, smallest eigenvalue modulus)`` at the last
    two accepted increments.  At a limit point of the load (the most the
    structure carries on its path) the tangent turns singular, so a falling
    smallest eigenvalue extrapolated linearly in the load factor marks where
    load stepping must stop; ``None`` where it does not fall.
    """
    (lam0, mu0), (lam1, mu1) = states
    if not (mu1 < mu0 and lam1 > lam0):
        return None
    return lam1 + mu1 * (lam1 - lam0) / (mu0 - mu1)
