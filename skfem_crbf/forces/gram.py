"""Elastic forces and tangent from the Gram matrix of the nodal vectors.

With the Saint-Venant-Kirchhoff law of the paper (Eq. 25, 26) and shape
functions fixed in the reference configuration, the Green-Lagrange strain
at every quadrature point is *linear* in the Gram matrix ``G = E^T E`` of
an element's nodal vectors (``E``: 3 x nsh, column a = e_a):

    C_ij = sum_ab g_ai g_bj G_ab,      eps = L_q u - eps_0,

where ``u`` holds the nsh (nsh + 1) / 2 distinct entries of ``G``.  The
elastic energy of an element is therefore the quadratic form

    U = 1/2 u^T H u - b^T u + U_0,     H = sum_q w_q L_q^T D L_q,

whose ``H`` and ``b`` are integrated once, over every rule of the model
(GCM: the volume; ECM: volume + centreline), before any solve.  The
reference configuration is stress-free, so ``dU/du = H (u - u_0)``, and
forces and tangent cost the same whatever the quadrature:

    f = 2 E P,   P = sym(dU/dG),
    K = J^T H J + 2 P (x) I_3,   J = du/de.

This is the precomputation of the ANCF invariants of Garcia-Vallejo,
Mayo, Escalona and Dominguez (Nonlinear Dynamics 35, 2004) written for
any parent basis.  It gives the same numbers as the point-by-point kernels
of :mod:`skfem_crbf.forces.kernels` (tested to round-off) at a fraction of the
cost: about 1 700 multiply-adds per ANCF24 force instead of 10 000 with
the 5 x 3 x 3 rule.

Round-off: ``G`` is rotation invariant but not translation invariant, so
each element's nodal positions are first shifted to its first node
(``translation``: the coefficients of the constant field, sum_a t_a S_a
= 1); strain and forces are unchanged by the shift, and the entries of
``G`` stay of the order of the element size, wherever the beam is.  The
change ``u - u_0`` is formed from the nodal displacements ``D = E - E_0``
as ``D^T E + E_0^T D``, not as a difference of two Gram matrices, so that
small strains near the reference keep the precision of the displacement.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .quadrature import LRUCache, relative_to_first_node

#: reassociation lets numba vectorise the small dot products; no NaN/inf assumptions
_FAST = {"reassoc", "contract"}


@dataclass
class GramForm:
    """Precomputed quadratic form of the elastic energy of every element.

    Attributes
    ----------
    H : ndarray (ncls, m, m)
        Hessian of U with respect to the distinct Gram entries u, one per
        class of elements with the same reference geometry.
    cls : ndarray (nel,) of int
        Class of each element (``H[cls[e]]`` is element e's form).
    E0 : ndarray (nel, 3, nsh)
        Reference nodal matrices, shifted like the current ones (see above):
        ``dU/du = H (u - u_0)``.
    pairs : ndarray (m, 2)
        Shape-function pairs (a <= b) of the entries of u.
    index : ndarray (nsh, nsh)
        Position of the pair (a, b) in u.
    translation : ndarray (nsh,)
        Coefficients t of the constant field (sum_a t_a S_a = 1).
    Hx : ndarray (ncls, m, nsh, nsh)
        ``H[c, i, (a, b)]`` laid out by (a, b), doubled where a == b: the
        rows the tangent kernel reads contiguously.
    """

    H: np.ndarray
    cls: np.ndarray
    E0: np.ndarray
    pairs: np.ndarray
    index: np.ndarray
    translation: np.ndarray
    Hx: np.ndarray

    @property
    def nsh(self) -> int:
        return self.index.shape[0]


def strain_map(g: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """L_q: Voigt strain per distinct Gram entry, shape (nel, nq, 6, m).

    ``eps_v = c_v (C_ij - delta_ij)`` with c = 1/2 on the diagonal and 1
    for the engineering shears; ``C_ij = sum_{a<=b} u_ab (g_ai g_bj +
    g_bi g_aj) / (1 + delta_ab)``.
    """
    from .material import VOIGT_PAIRS
    ga, gb = g[:, :, pairs[:, 0], :], g[:, :, pairs[:, 1], :]  # (nel, nq, m, 3)
    scale = np.where(pairs[:, 0] == pairs[:, 1], 0.5, 1.0)
    L = np.empty(g.shape[:2] + (6, pairs.shape[0]))
    for v, (i, j) in enumerate(VOIGT_PAIRS):
        cv = 0.5 if i == j else 1.0
        L[:, :, v] = cv * scale * (ga[..., i] * gb[..., j] + gb[..., i] * ga[..., j])
    return L


#: forms of recently built models, keyed by their rules' classes
_FORM_CACHE = LRUCache(32)


def clear_cache() -> None:
    """Forget every cached form (for tests and memory)."""
    _FORM_CACHE.clear()


def gram_form(rules, E0: np.ndarray, translation: np.ndarray, correction=None) -> GramForm:
    """Integrate the quadratic form of the elastic energy over ``rules``.

    Parameters
    ----------
    rules
        The model's :class:`~skfem_crbf.forces.quadrature.IntegrationRule` list
        (their contributions add: ECM volume + centreline).
    E0
        Reference nodal matrices (nel, 3, nsh), stress-free by construction
        of the rules (``F(E0) = R0``).
    translation
        Coefficients of the constant field of the parent basis
        (:func:`skfem_crbf.forces.quadrature.translation_coefficients`).
    correction
        :class:`~skfem_crbf.forces.chord.ChordCorrection` of ``integration="selective"``
        (a quadratic form in the Gram entries itself), or None.

    Everything but ``E0`` is computed on one element per class of the rules
    (the classes of equal elements of :func:`~skfem_crbf.forces.quadrature.class_rule`),
    and shared with later models of the same rules.
    """
    t = np.asarray(translation, dtype=float)
    E0s = relative_to_first_node(np.asarray(E0, dtype=float), t)
    nel = E0s.shape[0]
    own = rules[0].cls
    if any(r.cls is not own and not np.array_equal(r.cls, own) for r in rules):
        raise ValueError("the rules of one form must share their element classes")
    ecls = np.arange(nel) if own is None else own
    keys = [r.key for r in rules]
    ck = None if None in keys else (tuple((k, r.D.tobytes()) for k, r in zip(keys, rules)), t.tobytes(),
                                    None if correction is None else (correction.V.tobytes(), correction.k.tobytes()))
    data = _FORM_CACHE.get(ck)
    if data is None:
        first = np.unique(ecls, return_index=True)[1]  # classes are numbered in order of first appearance
        data = _class_form([r.classes() for r in rules], E0s[first], ecls, correction, first)
        _FORM_CACHE.put(ck, data)
    H, Hx, gcls, pairs, index = data
    return GramForm(H=H, cls=gcls[ecls], E0=np.ascontiguousarray(E0s), pairs=pairs, index=index, translation=t, Hx=Hx)


def _class_form(rules, E0s: np.ndarray, ecls: np.ndarray, correction=None, first=None):
    """``(H, Hx, cls, pairs, index)`` of rules with one row per class, ``cls`` per class row.

    ``E0s`` are the shifted reference nodal matrices of the rows, ``ecls``
    the row of every element (to name elements in the error), ``first``
    the element of each row (for the ``correction``'s stiffness).
    """
    nsh = rules[0].g.shape[2]
    pairs = np.array([(a, b) for a in range(nsh) for b in range(a, nsh)], dtype=np.int64)
    index = np.empty((nsh, nsh), dtype=np.int64)
    index[pairs[:, 0], pairs[:, 1]] = index[pairs[:, 1], pairs[:, 0]] = np.arange(len(pairs))
    eps0 = np.array([0.5, 0.5, 0.5, 0.0, 0.0, 0.0])
    cls, reps = geometry_classes(rules)
    H = 0.0
    b = 0.0
    for rule in rules:
        g, w = rule.g[reps], rule.w[reps]
        L = strain_map(g, pairs)
        DL = np.einsum("vw,eqwm->eqvm", rule.D, L)
        ncl, nq, _, m = L.shape
        Lw = (L * w[:, :, None, None]).reshape(ncl, nq * 6, m)
        H = H + np.matmul(Lw.transpose(0, 2, 1), DL.reshape(ncl, nq * 6, m))
        b = b + np.einsum("v,eqvm,eq->em", eps0, DL, w)
    u0 = np.einsum("eka,ekb->eab", E0s, E0s)[:, pairs[:, 0], pairs[:, 1]]
    if correction is not None:  # its own reference chords: b gets H_c u0, so the check below holds
        Hc = correction.hessian(pairs, first[reps])
        H = H + Hc
        b = b + np.einsum("emn,en->em", Hc, u0[reps])
    # dU/du vanishes at the reference: checks rules and E0 belong together (per element,
    # relative to its own coefficients, so that tiny elements beside large ones are judged fairly)
    res = np.abs(np.einsum("emn,en->em", H[cls], u0) - b[cls]).max(axis=1)
    bad = np.flatnonzero(~(res <= 1e-8 * np.abs(b[cls]).max(axis=1)))
    if bad.size:
        bad = np.flatnonzero(np.isin(ecls, bad))
        raise ValueError(f"the reference configuration is not stress-free under these rules in elements "
                         f"{bad.tolist()[:10]}: an element far shorter than its section (e.g. 1e-5 of it) makes "
                         "its energy form ill-conditioned; merge it with a neighbour or use "
                         "BeamModel(..., kernel='points')")
    Hx = H[:, :, index].copy()
    diag = np.arange(nsh)
    Hx[:, :, diag, diag] *= 2.0
    # shared between models (not marked read-only: numba would compile the kernels again for that type)
    return np.ascontiguousarray(H), np.ascontiguousarray(Hx), cls.astype(np.int64), pairs, index


def geometry_classes(rules, digits: int = 12):
    """Group elements whose rules agree to ``digits`` digits of the largest entry.

    The form depends only on the pushed gradients and weights (the element
    geometry in its own frame): a uniform straight or circular mesh has one
    class, so H is integrated once and stays in cache during the solve.
    Members of a class differ from its representative by at most
    ``10**-digits`` of the largest gradient / weight (round-off of the mesh
    coordinates).  Returns ``(cls, reps)``: class per element, one element
    per class.
    """
    keys = []
    for rule in rules:
        for x in (rule.g, rule.w):
            scale = np.abs(x).max()
            keys.append(np.round(x.reshape(x.shape[0], -1) / (scale if scale > 0 else 1.0), digits))
    key = np.ascontiguousarray(np.concatenate(keys, axis=1)) + 0.0  # + 0.0: -0.0 -> 0.0
    first: dict = {}
    cls = np.array([first.setdefault(row.tobytes(), len(first)) for row in key], dtype=np.int64)
    reps = np.unique(cls, return_index=True)[1]
    return cls, reps


def internal_forces(E: np.ndarray, form: GramForm, tangent: bool = True):
    """Internal force f = dU/de and tangent K per element (as :func:`skfem_crbf.forces.kernels.internal_forces`).

    Returns
    -------
    f : ndarray (nel, 3 nsh)
    K : ndarray (nel, 3 nsh, 3 nsh), only if ``tangent``
    """
    nel, _, nsh = E.shape
    if E.shape != form.E0.shape:
        raise ValueError(f"nodal matrices of shape {E.shape} do not fit the form's {form.E0.shape}")
    E = np.ascontiguousarray(E, dtype=float)
    f = np.empty((nel, 3 * nsh))
    if not tangent:
        _forces(E, form.E0, form.H, form.cls, form.pairs, form.translation, f)
        return f
    K = np.empty((nel, 3 * nsh, 3 * nsh))
    _forces_and_tangent(E, form.E0, form.H, form.cls, form.pairs, form.index, form.translation, f, form.Hx, K)
    return f, K


def strain_energy(E: np.ndarray, form: GramForm) -> np.ndarray:
    """Elastic energy per element, ``U = 1/2 (u - u0)^T H (u - u0)`` (Eq. 25 / 26), (nel,).

    A positive quadratic form of the accurately formed ``u - u0``: no
    cancellation between large terms, unlike ``1/2 eps^T D eps`` with
    ``eps = (C - I) / 2`` near the reference.
    """
    if E.shape != form.E0.shape:
        raise ValueError(f"nodal matrices of shape {E.shape} do not fit the form's {form.E0.shape}")
    return strain_energies(np.asarray(E)[None], form)[0]


def strain_energies(E: np.ndarray, form: GramForm) -> np.ndarray:
    """:func:`strain_energy` of k meshes' nodal matrices E (k, nel, 3, nsh), (k, nel): a block of samples.

    The same compiled loop for one mesh or many, so that a sample's energy
    does not depend on the block it is measured in.
    """
    if E.shape[1:] != form.E0.shape:
        raise ValueError(f"nodal matrices of shape {E.shape[1:]} do not fit the form's {form.E0.shape}")
    U = np.empty(E.shape[:2])
    _energies(np.ascontiguousarray(E, dtype=float), form.E0, form.H, form.cls, form.pairs, form.translation, U)
    return U


@njit(cache=True, fastmath=_FAST)
def _energies(Ek, E0, H, cls, pairs, t, U):
    nsh = Ek.shape[3]
    m = pairs.shape[0]
    Es = np.empty((3, nsh))
    D = np.empty((3, nsh))
    du = np.empty(m)
    P = np.empty((nsh, nsh))
    for k in range(Ek.shape[0]):
        E = Ek[k]
        for e in range(E.shape[0]):
            _stress(E, E0, e, H, cls[e], pairs, t, Es, D, du, P)
            # P holds H du with the off-diagonal entries halved: undo that for the dot product
            acc = 0.0
            for i in range(m):
                a, c = pairs[i, 0], pairs[i, 1]
                acc += du[i] * (P[a, a] if a == c else 2.0 * P[a, c])
            U[k, e] = 0.5 * acc


@njit(cache=True, fastmath=_FAST)
def _stress(E, E0, e, H, c_e, pairs, t, Es, D, du, P):
    """Shifted nodal matrix Es of element e and P = sym(dU/dG) = sym(H (u - u0))."""
    nsh = E.shape[2]
    for k in range(3):
        c = E[e, k, 0]  # node 0's position (relative_to_first_node)
        for a in range(nsh):
            Es[k, a] = E[e, k, a] - c * t[a]
            D[k, a] = Es[k, a] - E0[e, k, a]
    m = pairs.shape[0]
    for i in range(m):
        a, c = pairs[i, 0], pairs[i, 1]
        acc = 0.0
        for k in range(3):
            acc += D[k, a] * Es[k, c] + E0[e, k, a] * D[k, c]
        du[i] = acc
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += H[c_e, i, j] * du[j]
        a, c = pairs[i, 0], pairs[i, 1]
        if a == c:
            P[a, a] = acc
        else:
            P[a, c] = P[c, a] = 0.5 * acc


@njit(cache=True, fastmath=_FAST)
def _add_force(Es, P, f, e):
    nsh = P.shape[0]
    for a in range(nsh):
        for k in range(3):
            acc = 0.0
            for d in range(nsh):
                acc += Es[k, d] * P[a, d]
            f[e, 3 * a + k] = 2.0 * acc


@njit(cache=True, fastmath=_FAST)
def _forces(E, E0, H, cls, pairs, t, f):
    nsh = E.shape[2]
    Es = np.empty((3, nsh))
    D = np.empty((3, nsh))
    du = np.empty(pairs.shape[0])
    P = np.empty((nsh, nsh))
    for e in range(E.shape[0]):
        _stress(E, E0, e, H, cls[e], pairs, t, Es, D, du, P)
        _add_force(Es, P, f, e)


@njit(cache=True, fastmath=_FAST)
def _forces_and_tangent(E, E0, H, cls, pairs, index, t, f, Hx, K):
    nsh = E.shape[2]
    m = pairs.shape[0]
    n = 3 * nsh
    Es = np.empty((3, nsh))
    D = np.empty((3, nsh))
    du = np.empty(m)
    P = np.empty((nsh, nsh))
    HJ = np.empty((m, n))
    for e in range(E.shape[0]):
        _stress(E, E0, e, H, cls[e], pairs, t, Es, D, du, P)
        _add_force(Es, P, f, e)
        # HJ = H du/de: column (c, l) of du/de has Es[l, d] in row (c, d), 2 Es[l, c] in row (c, c);
        # Hx[i, c, d] = H[i, (c, d)] (x 2 on the diagonal) holds those rows contiguously
        ce = cls[e]
        for i in range(m):
            for c in range(nsh):
                s0 = s1 = s2 = 0.0
                for d in range(nsh):
                    h = Hx[ce, i, c, d]
                    s0 += h * Es[0, d]
                    s1 += h * Es[1, d]
                    s2 += h * Es[2, d]
                HJ[i, 3 * c], HJ[i, 3 * c + 1], HJ[i, 3 * c + 2] = s0, s1, s2
        # K = J^T HJ + 2 P (x) I3 (the second term: the derivative of J, weighted by dU/du)
        for a in range(nsh):
            for k in range(3):
                r = 3 * a + k
                for col in range(n):
                    K[e, r, col] = 0.0
                for c in range(nsh):
                    K[e, r, 3 * c + k] = 2.0 * P[a, c]
            for d in range(nsh):
                row = index[a, d]
                two = 2.0 if d == a else 1.0
                for k in range(3):
                    j = two * Es[k, d]
                    r = 3 * a + k
                    for col in range(n):
                        K[e, r, col] += j * HJ[row, col]
