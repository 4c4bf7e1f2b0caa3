"""Rotation parameters behind one small interface.

A parametrisation maps parameters ``theta`` (m, size) to rotation matrices
``A = [a1 a2 a3]`` and gives the first and second derivatives of A with
respect to the parameters.  Those two derivatives are all the nodal maps
need: ``B`` (Eq. 10, 13, 18, 24), the quadratic-velocity vector ``gamma``
(Eq. 11, 13, 19, 24) and the geometric tangent term follow from them in
:mod:`skfem_crbf.maps`, whatever the parametrisation.  ``G`` (``omega = G
theta'``, Eq. 9) is kept for monitoring singularities and for tests that
check ``dA/dtheta_n a_j = -skew(a_j) G[:, n]``.
"""
from __future__ import annotations

import numpy as np

_K = np.zeros((3, 3, 3))  # _K[i] = skew(e_i)
_K[0, 2, 1], _K[0, 1, 2] = 1.0, -1.0
_K[1, 0, 2], _K[1, 2, 0] = 1.0, -1.0
_K[2, 1, 0], _K[2, 0, 1] = 1.0, -1.0


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrices ``v~`` with ``v~ u = v x u``, shape (..., 3, 3)."""
    return np.einsum("...i,ijk->...jk", v, _K)


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """exp(angle K_axis) = I + sin K + (1 - cos) K^2 (Rodrigues)."""
    K = _K[axis]
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


class EulerXYZ:
    """Euler angles ``(phi, theta, psi)``: rotations about X, then Y, then Z.

    ``A = R_X(phi) R_Y(theta) R_Z(psi)`` (paper Eq. 8) and
    ``G = [[1, 0, s_theta], [0, c_phi, -s_phi c_theta], [0, s_phi, c_phi c_theta]]``
    (Eq. 9), singular where ``cos(theta) = 0``.
    """

    name = "euler_xyz"
    size = 3
    axes = (0, 1, 2)

    def _factors(self, theta):
        R = [_axis_rotation(ax, theta[:, n]) for n, ax in enumerate(self.axes)]
        dR = [_K[ax] @ R[n] for n, ax in enumerate(self.axes)]
        ddR = [_K[ax] @ dR[n] for n, ax in enumerate(self.axes)]
        return R, dR, ddR

    def matrix(self, theta: np.ndarray) -> np.ndarray:
        """Rotation matrices, shape (m, 3, 3)."""
        R, _, _ = self._factors(np.atleast_2d(theta))
        return R[0] @ R[1] @ R[2]

    def derivatives(self, theta: np.ndarray):
        """A, dA/dtheta and d2A/dtheta2.

        Returns
        -------
        A : (m, 3, 3)
        dA : (m, 3, 3, size), ``dA[..., n] = dA/dtheta_n``
        ddA : (m, 3, 3, size, size)
        """
        theta = np.atleast_2d(theta)
        R, dR, ddR = self._factors(theta)
        m = theta.shape[0]
        dA = np.empty((m, 3, 3, 3))
        ddA = np.empty((m, 3, 3, 3, 3))
        for n in range(3):
            f = [dR[k] if k == n else R[k] for k in range(3)]
            dA[..., n] = f[0] @ f[1] @ f[2]
            for k in range(3):
                if k == n:
                    g = [ddR[j] if j == n else R[j] for j in range(3)]
                else:
                    g = [dR[j] if j in (n, k) else R[j] for j in range(3)]
                ddA[..., n, k] = g[0] @ g[1] @ g[2]
        return R[0] @ R[1] @ R[2], dA, ddA

    def G(self, theta: np.ndarray) -> np.ndarray:
        """``omega = G theta'`` with omega in the global frame (Eq. 9)."""
        theta = np.atleast_2d(theta)
        phi, th = theta[:, 0], theta[:, 1]
        G = np.zeros((theta.shape[0], 3, 3))
        G[:, 0, 0] = 1.0
        G[:, 0, 2] = np.sin(th)
        G[:, 1, 1] = np.cos(phi)
        G[:, 1, 2] = -np.sin(phi) * np.cos(th)
        G[:, 2, 1] = np.sin(phi)
        G[:, 2, 2] = np.cos(phi) * np.cos(th)
        return G

    def singularity_measure(self, theta: np.ndarray) -> np.ndarray:
        """|cos theta| per node: G is singular where it vanishes."""
        return np.abs(np.cos(np.atleast_2d(theta)[:, 1]))

    def from_matrix(self, A: np.ndarray) -> np.ndarray:
        """Parameters of rotation matrices (m, 3, 3), theta in [-pi/2, pi/2]."""
        A = np.asarray(A).reshape(-1, 3, 3)
        phi = np.arctan2(-A[:, 1, 2], A[:, 2, 2])
        th = np.arctan2(A[:, 0, 2], np.hypot(A[:, 1, 2], A[:, 2, 2]))
        psi = np.arctan2(-A[:, 0, 1], A[:, 0, 0])
        return np.column_stack([phi, th, psi])


ROTATIONS = {"euler_xyz": EulerXYZ}


def get_rotation(name: str):
    """Rotation parametrisation by name (``'euler_xyz'``)."""
    try:
        return ROTATIONS[name]()
    except KeyError:
        raise ValueError(f"unknown rotation parametrisation {name!r}; choose from {sorted(ROTATIONS)}") from None
