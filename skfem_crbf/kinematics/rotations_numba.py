"""Compiled derivatives of the rotation parametrisations (same formulas as :mod:`skfem_crbf.kinematics.rotations`).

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
def _mul2(a, b, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def euler_xyz_derivatives(theta):
    """A = R_X(phi) R_Y(theta) R_Z(psi), dA/dtheta (m,3,3,3), d2A/dtheta2 (m,3,3,3,3).

    Every derivative is a product of three factors (each the rotation, its
    first or its second derivative about one axis); the left pairs
    ``X_0 Y_1`` are formed once and reused, and d2A is symmetric.
    """
    m = theta.shape[0]
    A = np.empty((m, 3, 3))
    dA = np.empty((m, 3, 3, 3))
    ddA = np.empty((m, 3, 3, 3, 3))
    F = np.empty((3, 3, 3, 3))  # F[order, n]: derivative of order 0..2 of factor n
    L = np.empty((3, 3, 3, 3))  # L[o0, o1] = F[o0, 0] F[o1, 1]
    out = np.empty((3, 3))
    for p in range(m):
        for n in range(3):
            c, s = np.cos(theta[p, n]), np.sin(theta[p, n])
            _axis(n, c, s, F[0, n])
            _axis(n, -s, c, F[1, n])     # derivative of (c, s) is (-s, c)
            F[1, n, n, n] = 0.0
            _axis(n, -c, -s, F[2, n])
            F[2, n, n, n] = 0.0
        for o0 in range(3):
            for o1 in range(3 - o0):
                _mul2(F[o0, 0], F[o1, 1], L[o0, o1])
        # orders (o0, o1, o2) of the three factors: A (0,0,0); dA/d angle n raises o_n by one
        _mul2(L[0, 0], F[0, 2], A[p])
        for n in range(3):
            _mul2(L[int(n == 0), int(n == 1)], F[int(n == 2), 2], out)
            dA[p, :, :, n] = out
            for k in range(n, 3):
                o0 = int(n == 0) + int(k == 0)
                o1 = int(n == 1) + int(k == 1)
                _mul2(L[o0, o1], F[int(n == 2) + int(k == 2), 2], out)
                for i in range(3):
                    for j in range(3):
                        ddA[p, i, j, n, k] = out[i, j]
                        ddA[p, i, j, k, n] = out[i, j]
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


#: constants of the rotation vector kernel (its quaternion product table and series), for callers in compiled code
def rotation_vector_constants():
    from .rotations import _C, _S_SER, _U_SER, _W_SER
    return _C, _S_SER, _U_SER, _W_SER


@njit(cache=True)
def derivatives_of_kind(kind, theta, C, s_ser, u_ser, w_ser):
    """A, dA, d2A of the parametrisation with ``compiled_kind`` ``kind`` (0 Euler XYZ, 1 rotation vector).

    A new parametrisation adds its kernel here and sets ``compiled_kind``
    (``C`` and the series are the rotation vector's constants, unused by the others).
    """
    if kind == 0:
        return euler_xyz_derivatives(theta)
    return rotation_vector_derivatives(theta, C, s_ser, u_ser, w_ser)


@njit(cache=True)
def singularity_of_kind(kind, theta):
    """``singularity_measure`` of one node's parameters (3,) for ``compiled_kind`` ``kind`` (as the classes')."""
    if kind == 0:
        return abs(np.cos(theta[1]))
    return 1.0 - np.sqrt(theta[0] ** 2 + theta[1] ** 2 + theta[2] ** 2) / (2.0 * np.pi)
