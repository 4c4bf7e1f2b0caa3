"""Compiled derivatives of the rotation parametrisations (same formulas as :mod:`skfem_crbf.rotations`).

The NumPy versions spend most of their time in Python overhead of many
small (m, 3, 3) products; these loops do the same arithmetic per node.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _axis(axis, c, s, R):
    # rotation about a coordinate axis, R = I + s K + (1 - c) K^2
    for i in range(3):
        for j in range(3):
            R[i, j] = 0.0
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R[axis, axis] = 1.0
    R[i, i] = c
    R[j, j] = c
    R[j, i] = s
    R[i, j] = -s


@njit(cache=True)
def _mul3(a, b, c, out):
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                for l in range(3):
                    acc += a[i, k] * b[k, l] * c[l, j]
            out[i, j] = acc


@njit(cache=True)
def euler_xyz_derivatives(theta):
    """A = R_X(phi) R_Y(theta) R_Z(psi), dA/dtheta (m,3,3,3), d2A/dtheta2 (m,3,3,3,3)."""
    m = theta.shape[0]
    A = np.empty((m, 3, 3))
    dA = np.empty((m, 3, 3, 3))
    ddA = np.empty((m, 3, 3, 3, 3))
    R = np.empty((3, 3, 3))    # R[n] factor n
    dR = np.empty((3, 3, 3))   # d R[n] / d angle_n
    ddR = np.empty((3, 3, 3))
    out = np.empty((3, 3))
    f = np.empty((3, 3, 3))
    for p in range(m):
        for n in range(3):
            c, s = np.cos(theta[p, n]), np.sin(theta[p, n])
            _axis(n, c, s, R[n])
            _axis(n, -s, c, dR[n])     # derivative of (c, s) is (-s, c)
            dR[n, n, n] = 0.0
            _axis(n, -c, -s, ddR[n])
            ddR[n, n, n] = 0.0
        _mul3(R[0], R[1], R[2], out)
        A[p] = out
        for n in range(3):
            for k in range(3):
                f[k] = dR[k] if k == n else R[k]
            _mul3(f[0], f[1], f[2], out)
            dA[p, :, :, n] = out
            for k2 in range(3):
                for j in range(3):
                    if j == n and j == k2:
                        f[j] = ddR[j]
                    elif j == n or j == k2:
                        f[j] = dR[j]
                    else:
                        f[j] = R[j]
                _mul3(f[0], f[1], f[2], out)
                ddA[p, :, :, n, k2] = out
    return A, dA, ddA


@njit(cache=True)
def _horner(c, x):
    acc = 0.0
    for k in range(c.size - 1, -1, -1):
        acc = acc * x + c[k]
    return acc


@njit(cache=True)
def rotation_vector_derivatives(psi, C, s_ser, u_ser, w_ser):
    """A, dA, d2A of the rotation vector through the unit quaternion (see ``RotationVector``)."""
    m = psi.shape[0]
    A = np.zeros((m, 3, 3))
    dA = np.zeros((m, 3, 3, 3))
    ddA = np.zeros((m, 3, 3, 3, 3))
    q = np.empty(4)
    dq = np.empty((4, 3))
    ddq = np.empty((4, 3, 3))
    dAdq = np.empty((3, 3, 4))
    for p in range(m):
        x0, x1, x2 = psi[p, 0], psi[p, 1], psi[p, 2]
        ps = (x0, x1, x2)
        phi2 = x0 * x0 + x1 * x1 + x2 * x2
        phi = np.sqrt(phi2)
        if phi < 1.0:  # series: the closed forms cancel catastrophically near 0
            s, u, w = _horner(s_ser, phi2), _horner(u_ser, phi2), _horner(w_ser, phi2)
        else:
            sn, cs = np.sin(phi / 2), np.cos(phi / 2)
            g = phi / 2 * cs - sn
            s, u, w = sn / phi, g / phi**3, -sn / (4 * phi**3) - 3 * g / phi**5
        q[0] = np.cos(phi / 2)
        for i in range(3):
            q[i + 1] = s * ps[i]
            dq[0, i] = -0.5 * s * ps[i]
            for j in range(3):
                d = 1.0 if i == j else 0.0
                dq[i + 1, j] = s * d + u * ps[i] * ps[j]
                ddq[0, i, j] = -0.5 * (s * d + u * ps[i] * ps[j])
        for k in range(3):
            for i in range(3):
                for j in range(3):
                    t = (ps[j] if k == i else 0.0) + (ps[i] if k == j else 0.0) + (ps[k] if i == j else 0.0)
                    ddq[k + 1, i, j] = u * t + w * ps[i] * ps[j] * ps[k]
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for a in range(4):
                    da = 0.0
                    for b in range(4):
                        acc += q[a] * q[b] * C[a, b, i, j]
                        da += C[a, b, i, j] * q[b]
                    dAdq[i, j, a] = 2.0 * da
                A[p, i, j] = acc
                for n in range(3):
                    acc = 0.0
                    for a in range(4):
                        acc += dAdq[i, j, a] * dq[a, n]
                    dA[p, i, j, n] = acc
                    for r in range(3):
                        acc = 0.0
                        for a in range(4):
                            acc += dAdq[i, j, a] * ddq[a, n, r]
                            for b in range(4):
                                acc += 2.0 * C[a, b, i, j] * dq[a, n] * dq[b, r]
                        ddA[p, i, j, n, r] = acc
    return A, dA, ddA
