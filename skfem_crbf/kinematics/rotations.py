"""Rotation parameters behind one small interface.

A parametrisation maps parameters ``theta`` (m, size) to rotation matrices
``A = [a1 a2 a3]`` and gives the first and second derivatives of A with
respect to the parameters.  Those two derivatives are all the nodal maps
need: ``B`` (Eq. 10, 13, 18, 24), the quadratic-velocity vector ``gamma``
(Eq. 11, 13, 19, 24) and the geometric tangent term follow from them in
:mod:`skfem_crbf.kinematics.maps`, whatever the parametrisation.  ``G`` (``omega = G
theta'``, Eq. 9) is kept for monitoring singularities and for tests that
check ``dA/dtheta_n a_j = -skew(a_j) G[:, n]``.
"""
from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RotationParametrisation(Protocol):
    """What a nodal map needs of rotation parameters (register a new one in :data:`ROTATIONS`).

    ``theta`` arrays have shape (m, size).
    """

    #: name used by ``BeamModel(rotation=...)`` and the CLI's ``--rotation``
    name: str
    #: number of parameters (the nodal maps need 3)
    size: int
    #: value of :meth:`singularity_measure` below which solvers stop
    singularity_threshold: float
    #: optional: the branch of :func:`~skfem_crbf.kinematics.rotations_numba.derivatives_of_kind`
    #: and :func:`~skfem_crbf.kinematics.rotations_numba.singularity_of_kind` that computes
    #: :meth:`derivatives` and :meth:`singularity_measure` in compiled code (the compiled time
    #: step needs it; without it a model of this parametrisation integrates on the NumPy path)
    compiled_kind: int

    def matrix(self, theta: np.ndarray) -> np.ndarray:
        """Rotation matrices A, (m, 3, 3)."""

    def derivatives(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (m, 3, 3), dA/dtheta (m, 3, 3, size) and d2A/dtheta2 (m, 3, 3, size, size)."""

    def G(self, theta: np.ndarray) -> np.ndarray:
        """``omega = G theta'`` (m, 3, size), omega in the global frame."""

    def singularity_measure(self, theta: np.ndarray) -> np.ndarray:
        """Per node a number in [0, 1] that vanishes at the parametrisation's singularity."""

    def from_matrix(self, A: np.ndarray) -> np.ndarray:
        """Parameters of rotation matrices (m, 3, 3)."""

_K = np.zeros((3, 3, 3))  # _K[i] = skew(e_i)
_K[0, 2, 1], _K[0, 1, 2] = 1.0, -1.0
_K[1, 0, 2], _K[1, 2, 0] = 1.0, -1.0
_K[2, 1, 0], _K[2, 0, 1] = 1.0, -1.0


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrices ``v~`` with ``v~ u = v x u``, shape (..., 3, 3)."""
    return np.einsum("...i,ijk->...jk", v, _K)


def rotation_about(K: np.ndarray, angle: float) -> np.ndarray:
    """``exp(angle K) = I + sin K + (1 - cos) K^2`` (Rodrigues) for ``K = skew(unit axis)``, (3, 3)."""
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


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
    compiled_kind = 0
    axes = (0, 1, 2)
    #: |cos theta| below which a solver stops (G is then nearly singular)
    singularity_threshold = 0.05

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
        """A, dA/dtheta and d2A/dtheta2 (compiled; :meth:`derivatives_numpy` is the reference).

        Returns
        -------
        A : (m, 3, 3)
        dA : (m, 3, 3, size), ``dA[..., n] = dA/dtheta_n``
        ddA : (m, 3, 3, size, size)
        """
        from .rotations_numba import euler_xyz_derivatives
        return euler_xyz_derivatives(np.ascontiguousarray(np.atleast_2d(theta), dtype=float))

    def derivatives_numpy(self, theta: np.ndarray):
        """NumPy version of :meth:`derivatives` (readable reference, used by the tests)."""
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


def _series_coefficients(nterms: int = 14):
    # sin(phi/2)/phi = sum_k a_k phi^(2k),  a_k = (-1)^k / (2^(2k+1) (2k+1)!)
    from math import factorial
    return np.array([(-1) ** k / (2 ** (2 * k + 1) * factorial(2 * k + 1)) for k in range(nterms)])


_A = _series_coefficients()
_K2 = np.arange(_A.size)
#: series of s = sin(phi/2)/phi, u = s'/phi and w = u'/phi in powers of phi^2
_S_SER = _A
_U_SER = (2 * _K2 * _A)[1:]
_W_SER = (2 * _K2 * (2 * _K2 - 2) * _A)[2:]


def _poly(coeffs, x):
    return np.polynomial.polynomial.polyval(x, coeffs)


def _s_u_w(phi):
    """s = sin(phi/2)/phi, u = s'(phi)/phi, w = u'(phi)/phi; series below 1 (cancellation)."""
    phi2 = phi * phi
    small = phi < 1.0
    s, u, w = _poly(_S_SER, phi2), _poly(_U_SER, phi2), _poly(_W_SER, phi2)
    if not np.all(small):
        f = phi[~small]
        sn, cs = np.sin(f / 2), np.cos(f / 2)
        g = f / 2 * cs - sn
        s[~small] = sn / f
        u[~small] = g / f**3
        w[~small] = -sn / (4 * f**3) - 3 * g / f**5
    return s, u, w


# A(q) = sum_ab q_a q_b C_ab for a unit quaternion q = [q0, qv]:
# A = (q0^2 - qv.qv) I + 2 qv qv^T + 2 q0 skew(qv)
_C = np.zeros((4, 4, 3, 3))
_C[0, 0] = np.eye(3)
for _k in range(3):
    _C[_k + 1, _k + 1] = -np.eye(3)
    _C[0, _k + 1] = _C[_k + 1, 0] = _K[_k]
    for _l in range(3):
        _C[_k + 1, _l + 1, _k, _l] += 1.0
        _C[_k + 1, _l + 1, _l, _k] += 1.0


class RotationVector:
    """Rotation vector ``psi`` (exponential map): A = exp(skew(psi)), relative to the reference.

    Regular for ``|psi| < 2 pi``, i.e. for every orientation up to a full
    turn away from the parameters' origin: unlike Euler angles it has no
    singular orientation within that range, so a frame may turn through
    any axis and angle below 360 degrees.  It is evaluated through the unit
    quaternion ``q = [cos(|psi|/2), sin(|psi|/2) psi/|psi|]``, in which A
    is quadratic, with series expansions near ``psi = 0``.  At ``|psi| > pi``
    the same rotation is also given by ``psi (1 - 2 pi/|psi|)``
    (re-parametrisation rule); the solvers do not switch automatically
    but stop with a clear error when a node gets within
    :attr:`singularity_threshold` of ``|psi| = 2 pi``.
    """

    name = "rotation_vector"
    size = 3
    compiled_kind = 1
    singularity_threshold = 0.05

    def quaternion(self, psi: np.ndarray):
        """q (m, 4), dq/dpsi (m, 4, 3), d2q/dpsi2 (m, 4, 3, 3)."""
        psi = np.atleast_2d(psi)
        m = psi.shape[0]
        phi = np.linalg.norm(psi, axis=1)
        s, u, w = _s_u_w(phi)
        q = np.empty((m, 4))
        q[:, 0] = np.cos(phi / 2)
        q[:, 1:] = s[:, None] * psi
        dq = np.empty((m, 4, 3))
        dq[:, 0] = -0.5 * s[:, None] * psi
        eye = np.eye(3)
        pp = psi[:, :, None] * psi[:, None, :]
        dq[:, 1:] = s[:, None, None] * eye + u[:, None, None] * pp
        ddq = np.empty((m, 4, 3, 3))
        ddq[:, 0] = -0.5 * (s[:, None, None] * eye + u[:, None, None] * pp)
        # d2 qv_k / dpsi_i dpsi_j = u (d_ki psi_j + d_kj psi_i + d_ij psi_k) + w psi_i psi_j psi_k
        t = (np.einsum("ki,mj->mkij", eye, psi) + np.einsum("kj,mi->mkij", eye, psi)
             + np.einsum("ij,mk->mkij", eye, psi))
        ddq[:, 1:] = u[:, None, None, None] * t + w[:, None, None, None] * np.einsum("mi,mj,mk->mkij", psi, psi, psi)
        return q, dq, ddq

    def matrix(self, psi: np.ndarray) -> np.ndarray:
        q = self.quaternion(psi)[0]
        return np.einsum("ma,mb,abij->mij", q, q, _C)

    def derivatives(self, psi: np.ndarray):
        """A, dA/dpsi (m, 3, 3, 3) and d2A/dpsi2 (m, 3, 3, 3, 3), by the chain rule through q (compiled)."""
        from .rotations_numba import rotation_vector_derivatives
        return rotation_vector_derivatives(np.ascontiguousarray(np.atleast_2d(psi), dtype=float),
                                           _C, _S_SER, _U_SER, _W_SER)

    def derivatives_numpy(self, psi: np.ndarray):
        """NumPy version of :meth:`derivatives` (readable reference, used by the tests)."""
        q, dq, ddq = self.quaternion(psi)
        A = np.einsum("ma,mb,abij->mij", q, q, _C)
        dAdq = 2.0 * np.einsum("mb,abij->mija", q, _C)  # (m, 3, 3, 4)
        dA = np.einsum("mija,man->mijn", dAdq, dq)
        ddA = (2.0 * np.einsum("abij,man,mbp->mijnp", _C, dq, dq)
               + np.einsum("mija,manp->mijnp", dAdq, ddq))
        return A, dA, ddA

    def G(self, psi: np.ndarray) -> np.ndarray:
        """``omega = G psi'`` (global frame), from ``skew(omega) = A' A^T``."""
        A, dA, _ = self.derivatives(psi)
        W = np.einsum("mijn,mkj->mikn", dA, A)
        return np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)

    def singularity_measure(self, psi: np.ndarray) -> np.ndarray:
        """``1 - |psi| / (2 pi)``: the parametrisation degenerates where it vanishes."""
        return 1.0 - np.linalg.norm(np.atleast_2d(psi), axis=1) / (2 * np.pi)

    def from_matrix(self, A: np.ndarray) -> np.ndarray:
        """Rotation vectors of rotation matrices (m, 3, 3), |psi| <= pi."""
        from scipy.spatial.transform import Rotation
        return Rotation.from_matrix(np.asarray(A).reshape(-1, 3, 3)).as_rotvec()


#: name -> class of a :class:`RotationParametrisation`
ROTATIONS = {"euler_xyz": EulerXYZ, "rotation_vector": RotationVector}


def get_rotation(name: str) -> RotationParametrisation:
    """Rotation parametrisation by name (``'euler_xyz'``, ``'rotation_vector'``)."""
    try:
        return ROTATIONS[name]()
    except (KeyError, TypeError):  # TypeError: an unhashable name (a list)
        raise ValueError(f"unknown rotation parametrisation {name!r}; choose from {sorted(ROTATIONS)}") from None
