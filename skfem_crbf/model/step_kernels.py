"""Compiled residual and iteration matrix of a beam system (the counterpart of ``BeamSystem.residual``).

The same equations as :meth:`skfem_crbf.model.system.BeamSystem.residual`,
written as numba loops over nodes and elements so that a whole Newton
iteration runs without Python (:mod:`skfem_crbf.solvers.genalpha_compiled`):

    e = f(p),  e'' = B p'' + gamma,  gamma = (d2e/dp2)[p', p']          (Eq. 11-15)
    R = M e'' + f_int(e) - F,        r = B^T R
    S = B^T (M + beta_p K) B + beta_p sum_i R_i d2e_i/dp2
        + B^T M (d2e/dp2)[beta_p p'' + 2 gamma_p p']

element by element from the parent's element arrays, the forces from the
Gram form (:mod:`skfem_crbf.forces.gram`, whose kernels it calls) and the
nodal maps from :func:`skfem_crbf.kinematics.maps.fill_node`.  ANCF meshes
(``identity``) skip the maps: p is e.  Arrays come from
:func:`skfem_crbf.model.step_data.step_data`; the NumPy path stays the
readable reference and the tests compare the two.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.gram import _FAST, _forces, _forces_and_tangent
from ..forces.node_loads_numba import node_load
from ..kinematics.layout import hessian_quadratic
from ..kinematics.maps import fill_node
from ..kinematics.rotations_numba import derivatives_of_kind


@njit(cache=True)
def _frames(d, P):
    """A, dA, d2A of every node (zeros where a node has no rotation), with the reference frames applied."""
    nn = P.shape[0]
    A = np.zeros((nn, 3, 3))
    dA = np.zeros((nn, 3, 3, 3))
    ddA = np.zeros((nn, 3, 3, 3, 3))
    for kd in range(2):
        idx = np.flatnonzero(d.kind == kd)
        if idx.size == 0:
            continue
        theta = np.empty((idx.size, 3))
        for c in range(idx.size):
            for i in range(3):
                theta[c, i] = P[idx[c], d.th[idx[c]] + i]
        Ak, dAk, ddAk = derivatives_of_kind(kd, theta, d.C, d.s_ser, d.u_ser, d.w_ser)
        for c in range(idx.size):
            k = idx[c]
            if not d.has_A0[k]:
                A[k], dA[k], ddA[k] = Ak[c], dAk[c], ddAk[c]
                continue
            for i in range(3):
                for j in range(3):
                    for l in range(3):
                        w = d.A0[k, i, l]
                        A[k, i, j] += w * Ak[c, l, j]
                        for n in range(3):
                            dA[k, i, j, n] += w * dAk[c, l, j, n]
                            for m in range(3):
                                ddA[k, i, j, n, m] += w * ddAk[c, l, j, n, m]
    return A, dA, ddA


@njit(cache=True)
def node_kinematics(d, p, pd, pdd):
    """Node-level ``P, P', P''`` (nnodes, s), ``e`` (nnodes, ne), ``B``, ``d2e/dp2`` and ``e''`` of all coordinates."""
    nn, s = d.padded.shape
    ne = 3 * d.codes.shape[1]
    P = np.zeros((nn, s))
    Pd = np.zeros((nn, s))
    Pdd = np.zeros((nn, s))
    for k in range(nn):
        for j in range(s):
            i = d.padded[k, j]
            if i >= 0:
                P[k, j], Pd[k, j], Pdd[k, j] = p[i], pd[i], pdd[i]
    A, dA, ddA = _frames(d, P)
    e = np.zeros((nn, ne))
    B = np.zeros((nn, ne, s))
    H = np.zeros((nn, ne, s, s))
    for k in range(nn):
        fill_node(P, k, d.codes[k], d.args[k], d.th[k], d.al[k], A, dA, ddA, e, B, H, True)
    edd = hessian_quadratic(H, Pd)  # gamma
    for k in range(nn):
        for a in range(ne):
            acc = 0.0
            for m in range(s):
                acc += B[k, a, m] * Pdd[k, m]
            edd[k, a] += acc
    return P, Pd, Pdd, e, B, H, edd


@njit(cache=True)
def _element_forces(d, e, tangent):
    nel = d.gather.shape[0]
    nsh = d.gather.shape[2]
    E = np.empty((nel, 3, nsh))
    for el in range(nel):
        for k in range(3):
            for a in range(nsh):
                E[el, k, a] = e[d.gather[el, k, a]]
    f = np.empty((nel, 3 * nsh))
    if tangent:
        K = np.empty((nel, 3 * nsh, 3 * nsh))
        _forces_and_tangent(E, d.E0, d.H, d.cls, d.pairs, d.index, d.translation, f, d.Hx, K)
    else:
        K = np.empty((1, 1, 1))
        _forces(E, d.E0, d.H, d.cls, d.pairs, d.translation, f)
    return f, K


@njit(cache=True, fastmath=_FAST)
def system_residual(d, p, pd, pdd, F, nl_scale, tangent, bp, gp, r, abT):
    """Residual ``r`` (n,) and, with ``tangent``, the iteration matrix into ``abT`` (see :mod:`skfem_crbf.model.band_lu`).

    ``p, pd, pdd`` are all reduced coordinates, velocities and accelerations
    (free and driven), ``F`` the dead loads' ANCF force, ``nl_scale`` the
    time factors of the node-local loads of ``d``.  Returns nothing; ``r``
    and ``abT`` are overwritten.
    """
    # numba does not hoist named-tuple fields out of loops: bind them once
    M_el, edofs, eslots, slots, t = d.M_el, d.edofs, d.eslots, d.slots, d.t
    nn, s = d.padded.shape
    nel, ne2 = edofs.shape
    nk = d.gather.shape[0]  # elastic elements; those after them carry a free body's mass only
    ne = ne2 // 2
    if d.identity:  # p is e
        e, edd = p, pdd
        B = np.zeros((1, 1, 1))
        H = np.zeros((1, 1, 1, 1))
        Pd = Pdd = np.zeros((1, 1))
    else:
        P, Pd, Pdd, en, B, H, eddn = node_kinematics(d, p, pd, pdd)
        e, edd = en.ravel(), eddn.ravel()
    f, K = _element_forces(d, e, tangent)
    R = -F  # a new array
    x = np.empty(ne2)
    for el in range(nel):
        for j in range(ne2):
            x[j] = edd[edofs[el, j]]
        for i in range(ne2):
            acc = f[el, i] if el < nk else 0.0
            for j in range(ne2):
                acc += M_el[el, i, j] * x[j]
            R[edofs[el, i]] += acc
    NB, loaded = _node_loads(d, e, nl_scale, tangent, bp, R, nn, ne)
    r[:] = 0.0
    for k in range(nn):
        for m in range(s):
            g = slots[k, m]
            if g < 0:
                continue
            if d.identity:
                r[g] += R[k * ne + m]
            else:
                acc = 0.0
                for a in range(ne):
                    acc += B[k, a, m] * R[k * ne + a]
                r[g] += acc
    if not tangent:
        return
    abT[:, :] = 0.0
    kv = d.kl + d.ku
    if d.identity:
        A = np.empty((ne2, ne2))
        for el in range(nel):
            for i in range(ne2):
                for j in range(ne2):
                    A[i, j] = M_el[el, i, j] + (bp * K[el, i, j] if el < nk else 0.0)
            for b in range(2):
                k = t[b, el]
                if loaded[k] and d.owner_element[k] == el and d.owner_slot[k] == b:
                    for i in range(ne):
                        for j in range(ne):
                            A[b * ne + i, b * ne + j] += NB[k, i, j]
            _scatter(eslots[el], A, abT, kv)
        return
    # mass times d(B q'' + gamma)/dq, dq' (node level), and the geometric blocks sum_i beta_p R_i d2e_i/dp2
    HX = np.zeros((nn, ne, s))
    G = np.zeros((nn, s, s))
    for k in range(nn):
        for a in range(ne):
            Rb = bp * R[k * ne + a]
            for m in range(s):
                acc = 0.0
                for n in range(s):
                    h = H[k, a, m, n]
                    acc += h * (bp * Pdd[k, n] + 2.0 * gp * Pd[k, n])
                    G[k, m, n] += Rb * h
                HX[k, a, m] = acc
        if loaded[k]:  # the loads' stiffness mapped, B^T (-beta_p dQ/de) B
            for m in range(s):
                for n in range(s):
                    acc = 0.0
                    for a in range(ne):
                        for c in range(ne):
                            acc += B[k, a, m] * NB[k, a, c] * B[k, c, n]
                    G[k, m, n] += acc
    # B and HX are mostly zeros (copied blocks, three rotation columns): products over their entries only
    nzB, cntB = _nonzeros(B)
    nzH, cntH = _nonzeros(HX)
    T = np.empty((ne2, 2 * s))
    S = np.empty((2 * s, 2 * s))
    for el in range(nel):
        T[:, :] = 0.0
        for b in range(2):
            k, o = t[b, el], b * ne
            for z in range(cntB[k]):
                a, c = nzB[k, z, 0], nzB[k, z, 1]
                w = B[k, a, c]
                for i in range(ne2):
                    T[i, b * s + c] += (M_el[el, i, o + a] + (bp * K[el, i, o + a] if el < nk else 0.0)) * w
            for z in range(cntH[k]):
                a, c = nzH[k, z, 0], nzH[k, z, 1]
                w = HX[k, a, c]
                for i in range(ne2):
                    T[i, b * s + c] += M_el[el, i, o + a] * w
        S[:, :] = 0.0
        for b in range(2):
            k = t[b, el]
            for z in range(cntB[k]):
                a, rr = nzB[k, z, 0], nzB[k, z, 1]
                w = B[k, a, rr]
                Srow, Trow = S[b * s + rr], T[b * ne + a]
                for c in range(2 * s):
                    Srow[c] += w * Trow[c]
            if d.owner_element[k] == el and d.owner_slot[k] == b:
                for rr in range(s):
                    for c in range(s):
                        S[b * s + rr, b * s + c] += G[k, rr, c]
        _scatter(eslots[el], S, abT, kv)


@njit(cache=True)
def _node_loads(d, e, nl_scale, tangent, bp, R, nn, ne):
    """Subtract the node-local loads' forces from R; their ``-beta_p dQ/de`` node blocks and which nodes have one."""
    NB = np.zeros((nn if tangent else 1, ne, ne))
    loaded = np.zeros(nn, dtype=np.bool_)
    x, Q, dQ = np.empty(9), np.empty(9), np.empty((9, 9))
    for l in range(d.nl_kind.size):
        k, off = d.nl_node[l], d.nl_off[l]
        for b in range(3):
            for i in range(3):
                x[3 * b + i] = e[k * ne + off[b] + i]
        node_load(d.nl_kind[l], x, d.nl_vec[l], d.nl_follow[l], nl_scale[l], Q, dQ, tangent)
        for b in range(3):
            for i in range(3):
                R[k * ne + off[b] + i] -= Q[3 * b + i]
        if tangent:
            loaded[k] = True
            for b in range(3):
                for c in range(3):
                    for i in range(3):
                        for j in range(3):
                            NB[k, off[b] + i, off[c] + j] -= bp * dQ[3 * b + i, 3 * c + j]
    return NB, loaded


@njit(cache=True)
def _nonzeros(X):
    """Positions (nnodes, ne s, 2) and counts of the nonzero entries of node blocks X (nnodes, ne, s)."""
    nn, ne, s = X.shape
    nz = np.empty((nn, ne * s, 2), dtype=np.int64)
    cnt = np.zeros(nn, dtype=np.int64)
    for k in range(nn):
        for a in range(ne):
            for c in range(s):
                if X[k, a, c] != 0.0:
                    nz[k, cnt[k], 0], nz[k, cnt[k], 1] = a, c
                    cnt[k] += 1
    return nz, cnt


@njit(cache=True)
def _scatter(dofs, S, abT, kv):
    """Add an element matrix into the band at the element's free indices ``dofs`` (-1: dropped)."""
    n2 = S.shape[0]
    for j in range(n2):
        gj = dofs[j]
        if gj < 0:
            continue
        row = abT[gj]
        for i in range(n2):
            gi = dofs[i]
            if gi >= 0:
                row[kv + gi - gj] += S[i, j]
