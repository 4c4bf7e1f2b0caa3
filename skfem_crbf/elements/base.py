"""Shared machinery of the beam parent bases.

A parent basis is a scalar scikit-fem element on :class:`skfem.MeshLine1`
(the arc-length coordinate ``x`` of the straight element configuration)
whose local functions are products

    S_a(x, y, z) = phi_a(x) * c_a(y, z),   c_a in {1, y, z},

so that the position field is ``r = sum_a S_a e_a`` with 3-vectors ``e_a``
(paper Eq. 4 and 21, ``S = [S_1 I, S_2 I, ...]``).  scikit-fem sees the
axial factor ``phi_a`` only; the cross-section factor ``c_a`` is the
``section`` attribute, evaluated by :mod:`skfem_crbf.forces.quadrature`.
Wrap the element in ``skfem.ElementVector(elem, 3)`` for the 3-component
DOF numbering: per node the DOFs are then ``[r, r_x, r_y, r_z]`` (ANCF24)
or ``[r, r_y, r_z]`` (LINBEAM18), three components each, exactly the
paper's nodal vector ``e^k``.
"""
from __future__ import annotations

import numpy as np
from skfem.element import Element, DiscreteField
from skfem.refdom import RefLine

# 1-D shape functions on the reference interval xi in [0, 1]:
# name -> (value, d/dxi, d2/dxi2, scaled by the element length l)
_AXIAL = {
    "hermite_value_0": (lambda s: 1 - 3 * s**2 + 2 * s**3,
                        lambda s: -6 * s + 6 * s**2,
                        lambda s: -6 + 12 * s, False),
    "hermite_slope_0": (lambda s: s - 2 * s**2 + s**3,
                        lambda s: 1 - 4 * s + 3 * s**2,
                        lambda s: -4 + 6 * s, True),
    "hermite_value_1": (lambda s: 3 * s**2 - 2 * s**3,
                        lambda s: 6 * s - 6 * s**2,
                        lambda s: 6 - 12 * s, False),
    "hermite_slope_1": (lambda s: -s**2 + s**3,
                        lambda s: -2 * s + 3 * s**2,
                        lambda s: -2 + 6 * s, True),
    "linear_0": (lambda s: 1 - s, lambda s: -np.ones_like(s),
                 lambda s: np.zeros_like(s), False),
    "linear_1": (lambda s: s, lambda s: np.ones_like(s),
                 lambda s: np.zeros_like(s), False),
}


class ElementLineBeam(Element):
    """Scalar two-node beam parent element on ``MeshLine1``.

    Subclasses set ``dofnames`` (one per nodal coordinate kind), ``axial``
    (the 1-D function of each kind at node 0 and node 1) and ``section``
    (the cross-section factor of each kind).  Slope functions are
    multiplied by the element length so that the ``r_x`` DOF is the
    physical derivative and is shared C1-continuously between elements
    of different lengths.
    """

    refdom = RefLine
    dim = 1
    axial: tuple = ()
    section: tuple = ()

    def __init__(self):
        nk = len(self.dofnames)
        self.nodal_dofs = nk
        self.doflocs = np.array([[0.0]] * nk + [[1.0]] * nk)

    @property
    def nshape(self) -> int:
        """Number of local scalar shape functions (2 nodes x kinds)."""
        return 2 * self.nodal_dofs

    def local_functions(self):
        """Yield ``(axial_name, section_factor)`` for each local function."""
        for node in (0, 1):
            for kind in range(self.nodal_dofs):
                yield f"{self.axial[kind]}_{node}", self.section[kind]

    def gbasis(self, mapping, X, i, tind=None):
        if not 0 <= i < self.nshape:
            self._index_error()
        name, _ = list(self.local_functions())[i]
        f, df, ddf, scaled = _AXIAL[name]
        length = mapping.DF(X, tind)[0, 0]  # (nel, nqp), |dx/dxi|
        xi = np.broadcast_to(X[0], length.shape)
        scale = length if scaled else 1.0
        value = f(xi) * scale
        grad = df(xi) / length * scale
        hess = ddf(xi) / length**2 * scale
        return (DiscreteField(value=value, grad=grad[None],
                              hess=hess[None, None]),)
