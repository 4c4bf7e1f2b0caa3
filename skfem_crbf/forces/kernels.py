"""Green-Lagrange strain, elastic energy, forces and tangent of a parent basis.

Everything works on compact per-element arrays and is vectorised over all
elements and quadrature points (no Python loop over either):

* ``E``: nodal matrices, shape (nel, 3, nsh): column a is the 3-vector e_a
  that multiplies the scalar shape function S_a (paper Eq. 4, 21);
* a :class:`~skfem_crbf.forces.quadrature.IntegrationRule` with the pushed
  gradients g, weights w and the elasticity matrix D.

Local DOF order of the element vectors and matrices is ``3 a + k``
(shape function a, component k), the order of scikit-fem's
``ElementVector(elem, 3).element_dofs``.
"""
from __future__ import annotations

import numpy as np

from .material import VOIGT_PAIRS

_PI = np.array([p[0] for p in VOIGT_PAIRS])
_PJ = np.array([p[1] for p in VOIGT_PAIRS])


def deformation_gradient(E: np.ndarray, g: np.ndarray) -> np.ndarray:
    """F = sum_a e_a g_a^T at every point, shape (nel, nq, 3, 3)."""
    return np.einsum("eka,eqaj->eqkj", E, g)


def green_lagrange(F: np.ndarray) -> np.ndarray:
    """Voigt Green-Lagrange strain [xx, yy, zz, 2xy, 2xz, 2yz] (Eq. 25), (..., 6)."""
    C = np.einsum("...ki,...kj->...ij", F, F)
    eps = C[..., _PI, _PJ].copy()
    eps[..., :3] -= 1.0
    eps[..., :3] *= 0.5
    return eps


def voigt_to_tensor(s: np.ndarray) -> np.ndarray:
    """Symmetric 3x3 tensor from Voigt stress [s11, s22, s33, s12, s13, s23]."""
    S = np.empty(s.shape[:-1] + (3, 3))
    S[..., 0, 0], S[..., 1, 1], S[..., 2, 2] = s[..., 0], s[..., 1], s[..., 2]
    S[..., 0, 1] = S[..., 1, 0] = s[..., 3]
    S[..., 0, 2] = S[..., 2, 0] = s[..., 4]
    S[..., 1, 2] = S[..., 2, 1] = s[..., 5]
    return S


def strain_energy(E: np.ndarray, rules, backend: str = "numba", correction=None) -> np.ndarray:
    """Elastic energy per element, U = 1/2 sum w eps^T D eps (Eq. 25/26), (nel,).

    ``correction``: the :class:`~skfem_crbf.forces.chord.ChordCorrection` of
    ``integration="selective"`` (added), or None.
    """
    extra = 0.0 if correction is None else correction.energy(E)
    if backend == "numba":
        from . import kernels_numba as nb
        U = np.zeros(E.shape[0])
        E = np.ascontiguousarray(E)
        for rule in rules:
            nb.energy(E, rule.g, rule.w, rule.D, U)
        return U + extra
    if backend != "numpy":
        raise ValueError(f"unknown kernel backend {backend!r}")
    U = 0.0
    for rule in rules:
        eps = green_lagrange(deformation_gradient(E, rule.g))
        U = U + 0.5 * np.einsum("eqi,ij,eqj,eq->e", eps, rule.D, eps, rule.w)
    return U + extra


def _strain_operator(F: np.ndarray, g: np.ndarray) -> np.ndarray:
    """d eps / d e in Voigt form, shape (nel, nq, 6, nsh, 3).

    ``d eps_ij = 1/2 (g_ai F_ki + g_aj F_ki...)``: the row of pair (i, j)
    is ``F[:, i] g_a[j] + F[:, j] g_a[i]`` (engineering shear), halved on
    the diagonal.
    """
    # Bf[e, q, i, j, a, k] = F[k, i] * g[a, j]
    Bf = np.einsum("eqki,eqaj->eqijak", F, g)
    B = Bf[:, :, _PI, _PJ] + Bf[:, :, _PJ, _PI]
    B[:, :, :3] *= 0.5
    return B


def internal_forces(E: np.ndarray, rules, tangent: bool = True, backend: str = "numba", correction=None):
    """Internal force f = dU/de and tangent K = d2U/de2 per element.

    The generalized elastic force of the paper is ``Q_e = -f``.
    ``backend='numba'`` runs the compiled kernels of
    :mod:`skfem_crbf.forces.kernels_numba`; ``'numpy'`` the vectorised reference
    below (same results to round-off).  ``correction``: as in :func:`strain_energy`.

    Returns
    -------
    f : ndarray (nel, 3 nsh)
    K : ndarray (nel, 3 nsh, 3 nsh), only if ``tangent``
    """
    nel, _, nsh = E.shape
    n = 3 * nsh
    f = np.zeros((nel, nsh, 3))
    K = np.zeros((nel, n, n)) if tangent else None
    if backend == "numba":
        from . import kernels_numba as nb
        E = np.ascontiguousarray(E)
        for rule in rules:
            if tangent:
                nb.forces_and_tangent(E, rule.g, rule.w, rule.D, f, K)
            else:
                nb.forces(E, rule.g, rule.w, rule.D, f)
        return _corrected(f.reshape(nel, n), K, E, correction, tangent)
    if backend != "numpy":
        raise ValueError(f"unknown kernel backend {backend!r}")
    for rule in rules:
        F = deformation_gradient(E, rule.g)
        eps = green_lagrange(F)
        s = eps @ rule.D  # D symmetric
        S = voigt_to_tensor(s)
        P = F @ S  # first Piola-Kirchhoff stress
        f += np.einsum("eqkj,eqaj,eq->eak", P, rule.g, rule.w)
        if tangent:
            nq = F.shape[1]
            B = _strain_operator(F, rule.g).reshape(nel, nq, 6, n)
            DB = np.einsum("vw,eqwn->eqvn", rule.D, B)
            Bw = B * rule.w[:, :, None, None]
            K += np.einsum("eqvm,eqvn->emn", Bw, DB, optimize=True)
            # geometric (initial stress) part: (g_a . S g_b) I3
            Kg = np.einsum("eqai,eqij,eqbj,eq->eab", rule.g, S, rule.g, rule.w)
            K += np.einsum("eab,kl->eakbl", Kg, np.eye(3)).reshape(nel, n, n)
    return _corrected(f.reshape(nel, n), K, E, correction, tangent)


def _corrected(f, K, E, correction, tangent):
    if correction is not None:
        out = correction.forces(E, tangent)
        f = f + (out[0] if tangent else out)
        K = K + out[1] if tangent else K
    return (f, K) if tangent else f


def consistent_mass(rule, rho: float, scale: np.ndarray | None = None) -> np.ndarray:
    """Element mass matrices int rho S^T S dV, shape (nel, 3 nsh, 3 nsh).

    ``scale`` (nsh,), optional: factors s_a of the shape functions in the
    mass only, ``M_ab = s_a s_b int rho S_a S_b dV`` (the section mass rule
    of :func:`~skfem_crbf.forces.section.section_mass_scale`).
    """
    nel, _, nsh = rule.N.shape
    m = rho * np.einsum("eqa,eqb,eq->eab", rule.N, rule.N, rule.w)
    if scale is not None:
        m = m * np.outer(scale, scale)
    return np.einsum("eab,kl->eakbl", m, np.eye(3)).reshape(nel, 3 * nsh, 3 * nsh)


def body_force(rule, density_times_g: np.ndarray) -> np.ndarray:
    """Element generalized forces int S^T b dV of a uniform body force b (3,)."""
    nel, _, nsh = rule.N.shape
    s = np.einsum("eqa,eq->ea", rule.N, rule.w)
    return np.einsum("ea,k->eak", s, np.asarray(density_times_g, float)).reshape(nel, 3 * nsh)
