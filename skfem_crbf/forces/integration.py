"""Integration options of the elastic energy: ``full`` (the paper's) and ``selective`` (locking-free).

The energy density ``1/2 eps^T D eps`` is split into strain groups, each
integrated along the axis with the rule that does not lock:

=============  ==================  ===========================  ===================
group          Voigt rows          ANCF24 parent                LINBEAM18 parent
=============  ==================  ===========================  ===================
axial          xx                  Gauss (the axial default)    Gauss (default)
shear          2xy, 2xz            centreline: Simpson (nodes   1 point (mid-element)
                                   and middle); linear part
                                   over the section: middle
transverse     yy, zz, 2yz (+ xx   2-point Lobatto (the nodes)  2-point Lobatto,
               coupling)           on the section axes          on the section axes
=============  ==================  ===========================  ===================

plus the rotation-chord correction of :mod:`skfem_crbf.forces.chord`
(:func:`selective_correction`), which makes the bending energy exact to
O(dtheta^4) in the rotation dtheta between the nodal sections.

*Shear of the cubic parent.*  2 eps_xy = r_x . r_y + y r_y,x . r_y +
z r_z,x . r_y is linear over the section.  Simpson's points keep the
centreline part; the linear part (the twist, and the gradient of the section
stretch y r_y,x . r_y, which is (cos dtheta - 1) / l at the nodes of a bent
element with linear r_y, a spurious stiffening of order dtheta^2) goes to the
middle as the volume rule minus the centreline rule there (exact, since the
section rule integrates y^2 and z^2 exactly; positive semi-definite).

*Transverse terms at the nodes.*  The section vectors r_y, r_z are
interpolated linearly between the nodes, so between two nodal sections that
differ by a rotation dtheta they shrink to about cos(dtheta/2): a spurious
transverse strain of order dtheta^2/8 whose energy grows like
(l^2 kappa / h)^2 against bending (curvature-thickness locking; Gerstmayr,
Matikainen & Mikkola 2008; Nachbagauer 2014).  At the nodes the
interpolation is exact (CRBF sections are rigid there), so these terms are
sampled there only, as assumed-strain "tying points".

*Section axes at the nodes.*  The volume rules take the strain along the
reference frame R0, the tangent dX/dx first.  On a curved reference the
chord of a linear element is not normal to the nodal sections (it is off by
half the element's angle, dalpha / 2), so R0's yy and 2yz at a node mix in
the shear of the chord with the section, weighted by tan(dalpha / 2): the
shear the mid-point rule keeps out.  LINBEAM18 gives way by deforming its
nodal sections; the rigid sections of CRBF12 cannot, and it locks (its
energy grows like (l^2 / (R h))^2 against bending on an arc of radius R).
The nodal rule therefore takes its strains along :func:`section_axes`: xx
along the tangent, yy, zz, 2yz along an orthonormal pair of the reference
section, so that these involve r_y, r_z only and vanish on rigid sections.
Where the section is normal to the tangent (straight beams; the centreline
of ANCF24 on an arc) the axes are R0.

*Transverse shear of the linear parents at mid-element.*  With r_x constant
and r_y linear along a LINBEAM18 element, bending forces shear at every
Gauss point but the middle one (the shear locking of linear Timoshenko
elements); one point samples the shear where it is exact, as in selective
reduced integration of Timoshenko beams.

*Coupling without loss of positivity.*  With a = {xx}, b = {yy, zz, 2yz}
the density is split by static condensation

    eps^T D eps = eps_a^T (D_aa - D_ab D_bb^+ D_ba) eps_a
                  + (eps_b + D_bb^+ D_ba eps_a)^T D_bb (eps_b + D_bb^+ D_ba eps_a),

the first part (E for an isotropic D: no Poisson coupling) on the axial
rule, the second on the nodes; both are positive semi-definite where D is.
The ECM's centreline term ``Dv`` (the Poisson coupling of the normal
strains) goes to the nodes whole: r_y and r_z do not vary over the section,
so there the nodal volume term ``E (eps_yy^2 + eps_zz^2)`` and ``Dv`` add up
to ``D_normal - E e_xx e_xx^T`` at the centreline, which is positive
semi-definite (its Schur complement on xx is E - E = 0).

Both nodal parts share the section axes, so this holds on them too.  Each
part is an ordinary (rule, D) pair, so the Gram form integrates the option
once and it costs nothing per evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import CellBasis

from .chord import chord_correction
from .quadrature import axial_intorder

INTEGRATIONS = ("full", "selective")

AXIAL, SHEAR, TRANSVERSE = (0,), (3, 4), (1, 2, 5)


def section_axes(J0: np.ndarray) -> np.ndarray:
    """Strain axes of the transverse group: the tangent and an orthonormal pair of the section plane.

    Parameters
    ----------
    J0 : ndarray (..., 3, 3)
        Reference Jacobians ``[dX/dx, dX/dy, dX/dz]`` at the points.

    Returns
    -------
    ndarray (..., 3, 3)
        Columns ``t`` (along ``dX/dx``), ``a2`` (along ``dX/dy``) and ``a3``
        (``dX/dz`` made orthogonal to ``a2``), unit vectors.  ``a2``, ``a3``
        span the reference section, so the strains yy, zz, 2yz along them
        involve r_y and r_z only; ``t`` is orthogonal to them only where the
        section is normal to the centreline, so the shear rows 2xy, 2xz are
        not strains on these axes (see :func:`energy_rules`).
    """
    J0 = np.asarray(J0, dtype=float)
    t = J0[..., :, 0] / np.linalg.norm(J0[..., :, 0], axis=-1, keepdims=True)
    a2 = J0[..., :, 1] / np.linalg.norm(J0[..., :, 1], axis=-1, keepdims=True)
    a3 = J0[..., :, 2] - np.sum(J0[..., :, 2] * a2, axis=-1, keepdims=True) * a2
    a3 = a3 / np.linalg.norm(a3, axis=-1, keepdims=True)
    return np.stack([t, a2, a3], axis=-1)


FRAMES = {"tangent": None, "section": section_axes}


@dataclass(frozen=True)
class AxialRule:
    """A rule along the element axis on the reference interval [0, 1].

    ``frame`` names the axes its strain components are taken along:
    ``'tangent'``, the orthonormal reference frame R0 (tangent first) of
    :func:`~skfem_crbf.forces.quadrature.build_rule`, or ``'section'``
    (:func:`section_axes`).
    """

    kind: str  # "gauss", "lobatto" (the two nodes) or "midpoint"
    points: int
    frame: str = "tangent"

    def __post_init__(self):
        if self.frame not in FRAMES:
            raise ValueError(f"unknown strain frame {self.frame!r}; choose from {', '.join(FRAMES)}")

    @property
    def axes(self):
        """``axes(J0)`` for :func:`~skfem_crbf.forces.quadrature.build_rule`, None for R0."""
        return FRAMES[self.frame]

    def basis(self, mesh, elem) -> CellBasis:
        """The scalar scikit-fem basis of ``elem`` evaluated at this rule's points."""
        if self.kind == "gauss":  # scikit-fem's own Gauss-Legendre rule, as the full integration uses
            return CellBasis(mesh, elem, intorder=axial_intorder(self.points))
        return CellBasis(mesh, elem, quadrature=self.quadrature())

    def quadrature(self):
        """``(X, W)``: points (1, n) and weights (n,) on [0, 1] for scikit-fem (Lobatto, midpoint)."""
        if self.kind == "lobatto" and self.points == 2:
            return np.array([[0.0, 1.0]]), np.array([0.5, 0.5])
        if self.kind == "lobatto" and self.points == 3:  # Simpson's rule
            return np.array([[0.0, 0.5, 1.0]]), np.array([1.0, 4.0, 1.0]) / 6.0
        if self.kind == "midpoint":
            return np.array([[0.5]]), np.array([1.0])
        raise ValueError(f"unknown axial rule {self.kind!r}")


def _embed(D, rows):
    out = np.zeros((6, 6))
    ix = np.ix_(rows, rows)
    out[ix] = D[ix]
    return out


def split_groups(D: np.ndarray):
    """``(D_axial, D_shear, D_transverse)`` with ``D = D_axial + D_shear + D_transverse`` (see module doc)."""
    D = np.asarray(D, dtype=float)
    a, s, b = list(AXIAL), list(SHEAR), list(TRANSVERSE)
    if np.any(D[np.ix_(s, a + b)]):
        raise ValueError("selective integration needs shear rows uncoupled from the normal strains "
                         "(true for isotropic materials)")
    Dbb, Dab = D[np.ix_(b, b)], D[np.ix_(a, b)]
    C = np.linalg.pinv(Dbb, rcond=1e-12, hermitian=True) @ Dab.T  # D_bb^+ D_ba
    D_axial = np.zeros((6, 6))
    D_axial[0, 0] = D[0, 0] - float((Dab @ C).item())
    D_trans = _embed(D, a + b)
    D_trans[0, 0] -= D_axial[0, 0]
    return D_axial, _embed(D, s), D_trans


def energy_rules(parent: str, model: str, D_parts, integration: str, axial_points: int,
                 centerline_points: int):
    """The (axial rule, section, D) triples of the elastic energy.

    Parameters
    ----------
    parent
        ``'ancf24'`` or ``'linbeam18'``.
    model
        ``'gcm'`` or ``'ecm'``.
    D_parts
        ``[D]`` (GCM) or ``[D0, Dv]`` (ECM volume and centreline).
    integration
        ``'full'`` or ``'selective'``.
    axial_points, centerline_points
        Gauss points of the volume and the ECM centreline rules.

    Returns
    -------
    list of (AxialRule, section, D)
        ``section`` is ``'volume'`` or ``'centerline'``; the first entry is
        always the full volume Gauss rule (mass and gravity use it).
    """
    if integration not in INTEGRATIONS:
        raise ValueError(f"unknown integration {integration!r}; choose from {', '.join(INTEGRATIONS)}")
    sections = ["volume", "centerline"][:len(D_parts)]
    points = {"volume": axial_points, "centerline": centerline_points}
    if integration == "full":
        return [(AxialRule("gauss", points[s]), s, D) for s, D in zip(sections, D_parts)]
    mid = AxialRule("midpoint", 1)
    out = []
    nodes = AxialRule("lobatto", 2, "section")
    for s, D in zip(sections, D_parts):
        if s == "centerline":  # the ECM's Poisson coupling: it involves transverse strains throughout
            if np.any(D):
                out.append((nodes, s, D))
            continue
        gauss = AxialRule("gauss", points[s])
        D_axial, D_shear, D_trans = split_groups(D)
        parts = [(gauss, s, D_axial), (nodes, s, D_trans)]
        if parent == "linbeam18":
            parts.insert(1, (mid, s, D_shear))
        else:  # centreline shear on Simpson's points, its linear part over the section at the middle
            parts[1:1] = [(AxialRule("lobatto", 3), "centerline", D_shear), (mid, s, D_shear),
                          (mid, "centerline", -D_shear)]
        out.extend(p for p in parts if np.any(p[2]))
    # the tangent is not normal to the section axes on a curved linear element: no shear there
    if any(r[0].frame == "section" and np.any(r[2][list(SHEAR)]) for r in out):  # pragma: no cover
        raise RuntimeError("a rule on the section axes must not carry transverse shear")
    # one Gauss volume rule with the axial and the shear part first (mass, gravity), merged when they share it
    main = AxialRule("gauss", axial_points)
    on_main = [r[0] == main and r[1] == "volume" for r in out]
    first = (main, "volume", sum((r[2] for r, m in zip(out, on_main) if m), np.zeros((6, 6))))
    return [first] + [r for r, m in zip(out, on_main) if not m]


def selective_correction(parent: str, dofnames, D_parts, integration: str, section, lengths, E0):
    """The :class:`~skfem_crbf.forces.chord.ChordCorrection` of ``selective`` (None for ``full``).

    Its modulus is the axial group's (``D_axial[0, 0]`` of the volume part
    ``D_parts[0]``), the one the element's bending energy is integrated with;
    ``section`` is the volume's section rule.
    """
    if integration != "selective":
        return None
    return chord_correction(parent, dofnames, float(split_groups(D_parts[0])[0][0, 0]), section, lengths, E0)
