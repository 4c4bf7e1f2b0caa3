"""Quadrature: scikit-fem's axial Gauss rule times a cross-section rule.

The volume rule of a beam element is the tensor product of the axial
Gauss-Legendre rule that scikit-fem's ``CellBasis`` evaluates on
``MeshLine1`` and a Gauss rule over the rectangular W x H cross-section.
The ECM centreline rule (Eq. 26, second term) takes the same axial points
at y = z = 0 with weight W*H.

Defaults (the paper's tables are reproduced with them):

* ANCF24: 5 axial points, 3 x 3 over the section, 5 on the centreline.
* LINBEAM18: 3 axial points (the minimum that reproduces Tables 3/5),
  3 x 3 over the section, 3 on the centreline.

Reduced rules (e.g. 3 axial x 2 x 2) are cheaper; for the large-load
cantilever they change the tip value by up to about 7e-4 relative, see
``docs/validation.md``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..kinematics.checks import check_count

DEFAULT_AXIAL_POINTS = {"ancf24": 5, "linbeam18": 3}
DEFAULT_SECTION_POINTS = (3, 3)


def axial_intorder(npoints: int) -> int:
    """scikit-fem integration order whose Gauss rule has ``npoints`` points."""
    if int(npoints) != npoints or npoints < 1:
        raise ValueError(f"number of axial quadrature points must be a positive integer, got {npoints}")
    return 2 * int(npoints) - 1


@lru_cache(maxsize=None)
def _leggauss(n: int):
    # numpy computes the rule from an eigenproblem each call; models are built often (sweeps, advisor)
    x, w = np.polynomial.legendre.leggauss(n)
    x.flags.writeable = w.flags.writeable = False
    return x, w


def section_rule(width: float, height: float, ny: int = 3, nz: int = 3):
    """Tensor Gauss-Legendre rule on [-W/2, W/2] x [-H/2, H/2].

    Returns
    -------
    y, z, w : ndarray
        Points and weights, ``w.sum() == width * height``.
    """
    for name, n in (("ny", ny), ("nz", nz)):
        if int(n) != n or n < 1:
            raise ValueError(f"section quadrature {name} must be a positive integer, got {n}")
    gy, wy = _leggauss(int(ny))
    gz, wz = _leggauss(int(nz))
    Y, Z = np.meshgrid(gy * width / 2, gz * height / 2, indexing="ij")
    W = np.outer(wy * width / 2, wz * height / 2)
    return Y.ravel(), Z.ravel(), W.ravel()


def centerline_rule(width: float, height: float):
    """The ECM centreline 'rule': the point y = z = 0 with weight W*H."""
    return np.zeros(1), np.zeros(1), np.array([width * height])


@dataclass
class IntegrationRule:
    """Precomputed data of one integration rule over all elements.

    Attributes
    ----------
    N : ndarray (nel, nq, nsh)
        Scalar shape functions S_a at the points.
    g : ndarray (nel, nq, nsh, 3)
        ``J0^-1 R0``-pushed gradients: ``F = sum_a e_a g_a^T`` is the
        deformation gradient in the local orthonormal reference frame R0.
    w : ndarray (nel, nq)
        Physical weights ``w_x l * w_yz * det J0``.
    D : ndarray (6, 6)
        Elasticity matrix used with this rule.
    """

    N: np.ndarray
    g: np.ndarray
    w: np.ndarray
    D: np.ndarray


def section_factors(kinds, y, z):
    """Cross-section factors c_a(y, z) and their gradients for each kind."""
    c = np.empty((len(kinds), y.size))
    dc = np.zeros((len(kinds), y.size, 2))
    for a, k in enumerate(kinds):
        if k == "1":
            c[a] = 1.0
        elif k == "y":
            c[a] = y
            dc[a, :, 0] = 1.0
        elif k == "z":
            c[a] = z
            dc[a, :, 1] = 1.0
        else:
            raise ValueError(f"unknown section factor {k!r}")
    return c, dc


def translation_coefficients(elem) -> np.ndarray:
    """t with ``sum_a t_a S_a = 1``: the rigid translation of an element of a parent basis.

    The position functions (DOF name ``r``, section factor 1) of the two
    nodes sum to one for both parents (Hermite H1 + H3, linear N1 + N2), so
    t is 1 on them and 0 on the gradient functions, exactly; the first local
    function is node 0's position.
    """
    return np.array([1.0 if name == "r" else 0.0 for _node in (0, 1) for name in elem.dofnames])


def relative_to_first_node(E: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Nodal matrices (nel, 3, nsh) with each element's first nodal position subtracted.

    A rigid translation (``t`` from :func:`translation_coefficients`): strains
    are unchanged, and the entries stay of the element's size, not of its
    distance from the origin.
    """
    return E - E[:, :, :1] * t[None, None, :]


def build_rule(basis, E0: np.ndarray, y, z, wyz, D: np.ndarray) -> IntegrationRule:
    """Tensor the scikit-fem axial rule of ``basis`` with a section rule.

    Parameters
    ----------
    basis
        Scalar ``CellBasis`` of a parent element (``ElementLineBeam``).
    E0 : ndarray (nel, 3, nsh)
        Reference nodal coordinates per element (X = S e0, Eq. 25).
    y, z, wyz
        Section points and weights (``section_rule`` or ``centerline_rule``).
    D
        Elasticity matrix to store with the rule.
    """
    elem = basis.elem
    nsh = elem.nshape
    kinds = [s for _, s in elem.local_functions()]
    phi = np.array([np.asarray(basis.basis[a][0]) for a in range(nsh)])  # (nsh, nel, nqa)
    dphi = np.array([basis.basis[a][0].grad[0] for a in range(nsh)])
    c, dc = section_factors(kinds, np.asarray(y), np.asarray(z))  # (nsh, ns), (nsh, ns, 2)
    nel, nqa = phi.shape[1:]
    ns = c.shape[1]
    N = np.einsum("aeq,as->eqsa", phi, c)
    dN = np.empty((nel, nqa, ns, nsh, 3))
    dN[..., 0] = np.einsum("aeq,as->eqsa", dphi, c)
    dN[..., 1] = np.einsum("aeq,as->eqsa", phi, dc[..., 0])
    dN[..., 2] = np.einsum("aeq,as->eqsa", phi, dc[..., 1])
    N = N.reshape(nel, nqa * ns, nsh)
    dN = dN.reshape(nel, nqa * ns, nsh, 3)
    # J0 from positions relative to each element's first node: the gradient of a
    # constant vanishes, and far from the origin this keeps J0 (and g) exact to
    # the element's own size instead of to the distance from the origin
    t = translation_coefficients(elem)
    if not np.allclose(N @ t, 1.0, rtol=0, atol=1e-12):  # pragma: no cover - true for both parents
        raise RuntimeError("the position functions of the parent basis do not sum to one")
    J0 = np.einsum("eka,eqaj->eqkj", relative_to_first_node(E0, t), dN)
    detJ0 = np.linalg.det(J0)
    if np.any(~np.isfinite(detJ0)) or np.any(detJ0 <= 0):
        bad = np.unique(np.nonzero(~(detJ0 > 0))[0])
        raise ValueError(
            f"reference configuration is degenerate or inverted (det J0 <= 0) in elements {bad.tolist()[:10]}; "
            "check the cross-section axes and that the beam is not curved more tightly than its section")
    # Strain is measured in the local orthonormal frame R0 of the reference
    # (Gram-Schmidt of J0, tangent first), so that D0 of the ECM stays
    # aligned with the beam axis whatever the beam's direction.
    Q, Rr = np.linalg.qr(J0)
    Q = Q * np.sign(np.diagonal(Rr, axis1=-2, axis2=-1))[..., None, :]
    T = np.linalg.solve(J0, Q)  # J0^-1 R0
    g = np.einsum("eqak,eqkj->eqaj", dN, T)
    wq = (basis.dx[:, :, None] * np.asarray(wyz)[None, None, :]).reshape(nel, nqa * ns)
    return IntegrationRule(N=N, g=g, w=wq * detJ0, D=np.asarray(D, dtype=float))


#: largest number of Gauss points per direction a rule may have (beyond it only memory grows)
MAX_RULE_POINTS = 50


def check_rule_points(axial_points, section_points, centerline_points):
    """The quadrature counts of a model checked (None keeps the element's default)."""
    if axial_points is not None:
        axial_points = check_count(axial_points, "the axial quadrature points (axial_points)",
                                   maximum=MAX_RULE_POINTS)
    if centerline_points is not None:
        centerline_points = check_count(centerline_points, "the centreline quadrature points (centerline_points)",
                                        maximum=MAX_RULE_POINTS)
    if not isinstance(section_points, (tuple, list, np.ndarray)) or len(section_points) != 2:
        raise ValueError(f"section_points must be two counts (ny, nz), got {section_points!r}")
    section_points = tuple(check_count(n, "the section quadrature points (section_points)",
                                       maximum=MAX_RULE_POINTS) for n in section_points)
    return axial_points, section_points, centerline_points
