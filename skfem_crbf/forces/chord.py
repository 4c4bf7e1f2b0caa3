"""The rotation-chord correction of ``integration="selective"``: bending energy exact to O(dtheta^4).

The section vectors r_y, r_z are interpolated linearly, so the bending strain
``r_x . r_y,x`` of an element whose nodal sections differ by the rotation
dtheta measures the chord ``|r_y,x| = 2 sin(dtheta / 2) / l`` of that
rotation, not the arc dtheta / l.  Per element, in uniform bending (sections
normal to the centreline, ``s = 1 - cos dtheta``),

    linear parents:  U = E I s / l                        = (E I / 2 l) dtheta^2 (1 - dtheta^2 / 12),
    cubic parent:    U = E I s (1 - dtheta^2 / 12) / l    = (E I / 2 l) dtheta^2 (1 - dtheta^2 / 6),

(on the cubic parent the Gauss points also see the angle between the Hermite
tangent r_x(x) and the chord of r_y: the mean of cos^2 over the element), so
the element is too soft by O(dtheta^2) whatever its thickness: a moment turns
each element dtheta^2 / 6 (linear) or dtheta^2 / 3 (cubic) too far.  Since
``dtheta^2 / 2 = s + s^2 / 6 + O(s^3)``, the term

    U_c = beta (E I / l) (chi - chi_0)^2,     beta = 1/6 (linear parents), 1/3 (cubic parent),

restores ``(E I / 2 l) dtheta^2 (1 + O(dtheta^4))``.  ``chi`` is the chord of
the rotation of one bending plane, linear in the Gram matrix of the nodal
vectors, with ``s_k = |e_k^(2) - e_k^(1)|^2 / 2`` (k = x, y, z: the nodal
r_x, r_y, r_z; a rotation by phi about the unit axis n gives
``s_k = (1 - cos phi)(1 - n_k^2)``):

    cubic parent (r_x at the nodes):  chi_z = (s_y - s_z + s_x) / 2 = (1 - cos phi) n_z^2,
                                      chi_y = (s_z - s_y + s_x) / 2 = (1 - cos phi) n_y^2,
    linear parents (no r_x):          chi_z = s_y,   chi_y = s_z,

``chi_z`` with I_z = int y^2 dA (bending about the section's z axis),
``chi_y`` with I_y.  On the cubic parent a twist (n = e_x) leaves chi
unchanged, so torsion keeps its own measure; the linear parents cannot tell a
twist from bending at this order (no axial vector at the nodes), and the term
adds ``beta E (I_y + I_z) (1 - cos phi)^2 / l`` to their torsion.  U_c is a
positive quadratic form in the Gram entries (a term of the Gram form, so it
costs nothing per evaluation) and is of fourth order in the displacement at a
straight reference: it changes neither the reference tangent nor the linear
results there.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: beta of U_c per parent (module doc)
BETA = {"ancf24": 1.0 / 3.0, "linbeam18": 1.0 / 6.0}


def _local(dofnames, name: str, node: int) -> int:
    return node * len(dofnames) + list(dofnames).index(name)


def chord_matrices(dofnames) -> np.ndarray:
    """Symmetric V_t (2, nsh, nsh) with ``chi_t = sum_ab V_t[a, b] e_a . e_b`` (chi_z, chi_y)."""
    nsh = 2 * len(dofnames)

    def s(name):  # s_k = |e_k(node 1) - e_k(node 0)|^2 / 2
        a, b = _local(dofnames, name, 0), _local(dofnames, name, 1)
        V = np.zeros((nsh, nsh))
        V[a, a] = V[b, b] = 0.5
        V[a, b] = V[b, a] = -0.5
        return V
    if "r_x" in dofnames:
        sx, sy, sz = s("r_x"), s("r_y"), s("r_z")
        return np.array([(sy - sz + sx) / 2, (sz - sy + sx) / 2])
    return np.array([s("r_y"), s("r_z")])


@dataclass(frozen=True)
class ChordCorrection:
    """``U_c = sum_t k_t / 2 (chi_t - chi_t0)^2`` per element (module doc).

    Attributes
    ----------
    V : ndarray (nt, nsh, nsh)
        Symmetric coefficient matrices of the chords (:func:`chord_matrices`).
    k : ndarray (nel, nt)
        Stiffnesses ``2 beta E I_t / l`` per element.
    E0 : ndarray (nel, 3, nsh)
        Reference nodal matrices (chi_t0; chi involves no position, so no shift is needed).
    """

    V: np.ndarray
    k: np.ndarray
    E0: np.ndarray

    def gram_rows(self, pairs: np.ndarray) -> np.ndarray:
        """v_t (nt, m) with ``chi_t = v_t . u`` on the distinct Gram entries u of ``pairs``."""
        a, b = pairs[:, 0], pairs[:, 1]
        return self.V[:, a, b] * np.where(a == b, 1.0, 2.0)

    def hessian(self, pairs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``sum_t k_t v_t v_t^T`` of the elements ``rows``, (len(rows), m, m): U_c's part of the Gram form's H."""
        v = self.gram_rows(pairs)
        return np.einsum("et,ti,tj->eij", self.k[rows], v, v)

    def _chi(self, E):
        D = E - self.E0  # chi - chi_0 = tr(V (D^T E + E0^T D)): no cancellation near the reference
        dG = np.einsum("eka,ekb->eab", D, E) + np.einsum("eka,ekb->eab", self.E0, D)
        return np.einsum("tab,eab->et", self.V, dG)

    def energy(self, E: np.ndarray) -> np.ndarray:
        """U_c per element (nel,)."""
        return 0.5 * np.einsum("et,et->e", self.k, self._chi(E) ** 2)

    def forces(self, E: np.ndarray, tangent: bool = True):
        """dU_c/de (nel, 3 nsh) and, if ``tangent``, d2U_c/de2 (nel, 3 nsh, 3 nsh); local order 3 a + k."""
        nel, _, nsh = E.shape
        c = self.k * self._chi(E)  # (nel, nt)
        J = 2.0 * np.einsum("eka,tab->etbk", E, self.V).reshape(nel, -1, 3 * nsh)  # d chi_t / de
        f = np.einsum("et,etn->en", c, J)
        if not tangent:
            return f
        K = np.einsum("et,etm,etn->emn", self.k, J, J)
        K += np.einsum("et,tab,kl->eakbl", 2.0 * c, self.V, np.eye(3)).reshape(nel, 3 * nsh, 3 * nsh)
        return f, K


def chord_correction(parent: str, dofnames, E_axial: float, section, lengths, E0) -> ChordCorrection:
    """The correction of a model on ``parent`` (``'ancf24'`` or ``'linbeam18'``).

    Parameters
    ----------
    E_axial
        Modulus of the axial group (``D_axial[0, 0]`` of
        :func:`~skfem_crbf.forces.integration.split_groups`, E for an isotropic material).
    section
        ``(y, z, w)``: the volume's section rule, so that I_z = sum w y^2 is the
        inertia of the element's own bending energy.
    lengths
        Element lengths l (nel,) in the arc-length mesh.
    E0
        Reference nodal matrices (nel, 3, nsh).
    """
    y, z, w = (np.asarray(a, dtype=float) for a in section)
    inertia = np.array([np.sum(w * y * y), np.sum(w * z * z)])  # chi_z with I_z, chi_y with I_y
    k = 2.0 * BETA[parent] * E_axial * inertia[None, :] / np.asarray(lengths, dtype=float)[:, None]
    return ChordCorrection(V=chord_matrices(dofnames), k=np.ascontiguousarray(k),
                           E0=np.ascontiguousarray(E0, dtype=float))
