"""Strain at a material point of the beam (e.g. the centre, for the paper's Figs. 6-11)."""
from __future__ import annotations

import numpy as np
from skfem import CellBasis

from ..forces.kernels import deformation_gradient, green_lagrange
from ..forces.quadrature import build_rule


class StrainProbe:
    """Green-Lagrange strain at arc length ``s`` and section point (y, z).

    The strain is measured in the local reference frame of the beam (x
    along the axis).  If ``s`` falls on a node shared by two elements the
    two one-sided values are averaged (the linear elements' r_x, and so
    their strain, jumps at nodes).

    Parameters
    ----------
    model
        :class:`~skfem_crbf.model.beam.BeamModel`.
    s
        Arc length in [0, L] (the mesh coordinate).
    y, z
        Section coordinates along d2 and d3 (default: the centroid).
    """

    def __init__(self, model, s: float, y: float = 0.0, z: float = 0.0):
        mesh = model.beam.mesh
        x0, x1 = mesh.p[0, mesh.t[0]], mesh.p[0, mesh.t[1]]
        lo, hi = np.minimum(x0, x1), np.maximum(x0, x1)
        tol = 1e-10 * float(np.ptp(mesh.p[0]))
        elems = np.nonzero((lo - tol <= s) & (s <= hi + tol))[0]
        if elems.size == 0:
            raise ValueError(f"probe arc length {s!r} is outside the beam [{lo.min()}, {hi.max()}]")
        if abs(y) > model.beam.width / 2 or abs(z) > model.beam.height / 2:
            raise ValueError(f"probe point (y, z) = ({y}, {z}) lies outside the cross-section")
        E0 = model.element_coordinates(model.e0)
        g = []
        for el in elems:
            xi = np.clip((s - x0[el]) / (x1[el] - x0[el]), 0.0, 1.0)
            basis = CellBasis(mesh, type(model.elem)(), quadrature=(np.array([[xi]]), np.array([1.0])),
                              elements=np.array([el]))
            g.append(build_rule(basis, E0[[el]], [y], [z], [1.0], model.material.D()).g)
        self.elements = elems
        self.s, self.y, self.z = float(s), float(y), float(z)
        self._g = np.concatenate(g, axis=0)  # (k, 1, nsh, 3)
        self._element_dofs = model.element_dofs[:, elems]

    def strain(self, e: np.ndarray) -> np.ndarray:
        """Voigt Green-Lagrange strain ``[xx, yy, zz, 2xy, 2xz, 2yz]`` of ANCF state ``e``."""
        n, k = self._element_dofs.shape
        E = e[self._element_dofs].reshape(n // 3, 3, k).transpose(2, 1, 0)
        return green_lagrange(deformation_gradient(E, self._g))[:, 0].mean(axis=0)
