"""The discretised clamped block: St. Venant-Kirchhoff forms on triquadratic hexahedra.

The material is St. Venant-Kirchhoff (``S = lambda tr(E) I + 2 mu E``,
Green-Lagrange ``E``), so the tangent at ``u = 0`` is ordinary linear
elasticity and the full forms give the total-Lagrangian large-deflection
problem.

The finite element space is ``ElementVector(ElementHex2())`` on the block
mesh (27-node hexahedra; default ``intorder=4``, the 3x3x3 Gauss rule,
exact for the linear stiffness of these box elements).  The vector DOF
numbering of skfem is ``3 * scalar_dof + component``, so the operators are
built from the *scalar* ``ElementHex2`` basis: its gradients are evaluated
once and the element matrices are formed component block by component
block with batched matrix products.  This is the same discrete operator as
the plain vector ``BilinearForm`` (checked in the tests) but needs about a
tenth of the memory and is orders of magnitude faster than the
per-basis-pair Python loop of ``BilinearForm.assemble``.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementHex2, ElementVector, FacetBasis, LinearForm
from skfem.assembly import Dofs

from ..forces.material import Material
from ..scenes.paper import CANTILEVER
from .geometry import block_mesh, end_face_area

__all__ = ["SolidModel"]


class SolidModel:
    """Discretised clamped block; DOF vectors hold the free DOFs only.

    Parameters
    ----------
    mesh : tuple of int
        Element counts ``(nx, ny, nz)``.
    grading : float
        Element size ratio free end / clamp along x.
    intorder : int
        scikit-fem integration order of the cell and face rules.
    poisson : float
        Poisson's ratio; Young's modulus is the cantilever's.
    chunk_entries : int
        Element-matrix entries formed at once (bounds the memory).
    """

    def __init__(self, mesh: tuple[int, int, int], grading: float, intorder: int = 4,
                 poisson: float = CANTILEVER["nu"], chunk_entries: int = 20_000_000):
        self.mesh = block_mesh(mesh, grading)
        material = Material(CANTILEVER["E"], poisson)
        self.lam, self.mu = material.lam, material.mu

        self.sbasis = Basis(self.mesh, ElementHex2(), intorder=intorder)
        nsc = self.sbasis.N
        self.ndofs = 3 * nsc
        edofs = self.sbasis.element_dofs                       # (27, nel)
        # The vector space's own numbering must be the interleaved one the
        # block assembly assumes; Dofs() is pure numbering (no basis values).
        vdofs_skfem = Dofs(self.mesh, ElementVector(ElementHex2())).element_dofs
        vdofs = (3 * edofs[:, None, :] + np.arange(3)[None, :, None])
        if not np.array_equal(vdofs_skfem, vdofs.reshape(81, -1)):
            raise RuntimeError("unexpected ElementVector DOF numbering")
        self.vdofs = vdofs                                     # (27, 3, nel)
        self.nel = edofs.shape[1]

        # (27, 3, nel, nqp) reference-configuration gradients and weights.
        self.B = np.stack([self.sbasis.basis[i][0].grad for i in range(27)])
        self.dx = self.sbasis.dx

        clamp = self.sbasis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
        fixed = (3 * clamp[:, None] + np.arange(3)).ravel()
        self.free = np.setdiff1d(np.arange(self.ndofs), fixed)
        self.nfree = self.free.size
        # Constrained DOFs map to a dump slot ``nfree`` that is discarded.
        self.g2f = np.full(self.ndofs, self.nfree, dtype=np.int64)
        self.g2f[self.free] = np.arange(self.nfree)

        # Unit dead traction (resultant 1 N in -y) on the end face.
        end = self.mesh.facets_satisfying(lambda x: np.isclose(x[0], CANTILEVER["length"]))
        fb = FacetBasis(self.mesh, ElementHex2(), facets=end, intorder=intorder)
        area = end_face_area()
        fy = LinearForm(lambda v, w: -v / area).assemble(fb)
        fext = np.zeros(self.ndofs)
        fext[1::3] = fy
        self.fext = fext[self.free]

        self._build_pattern(chunk_entries)

    # -- sparsity -----------------------------------------------------------
    def _build_pattern(self, chunk_entries: int) -> None:
        # Element-major COO order (e, ia, jb); each entry is mapped once to its
        # CSR slot so every later assembly is a single bincount.
        ld = self.g2f[self.vdofs.reshape(81, -1)].T            # (nel, 81)
        n = self.nfree
        rows = np.repeat(ld, 81, axis=1).ravel()
        cols = np.tile(ld, (1, 81)).ravel()
        keep = (rows < n) & (cols < n)
        key = rows.astype(np.int64) * n + cols
        ukey, inv = np.unique(key[keep], return_inverse=True)
        self.coo2csr = np.full(key.size, ukey.size, dtype=np.int64)
        self.coo2csr[keep] = inv
        self.nnz = ukey.size
        r = ukey // n
        self.indices = (ukey % n).astype(np.int32)
        self.indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(r, minlength=n))]).astype(np.int64)
        self.chunk = max(1, chunk_entries // 6561)

    # -- kinematics and material --------------------------------------------
    def _element_values(self, u_free: np.ndarray) -> np.ndarray:
        u = np.zeros(self.ndofs)
        u[self.free] = u_free
        return u[self.vdofs]                                   # (27, 3, nel)

    def _def_grad(self, ue: np.ndarray, sl: slice) -> np.ndarray:
        H = np.einsum("iae,iJeq->aJeq", ue[:, :, sl], self.B[:, :, sl])
        return H + np.eye(3)[:, :, None, None]

    def _stress(self, F: np.ndarray) -> np.ndarray:
        """Second Piola-Kirchhoff stress, shape (3, 3, ne, nq)."""
        C = np.einsum("kIeq,kJeq->IJeq", F, F)
        E = 0.5 * (C - np.eye(3)[:, :, None, None])
        trE = E[0, 0] + E[1, 1] + E[2, 2]
        return self.lam * trE * np.eye(3)[:, :, None, None] + 2 * self.mu * E

    def _chunks(self):
        for s in range(0, self.nel, self.chunk):
            yield slice(s, min(s + self.chunk, self.nel))

    # -- residual and tangent -------------------------------------------------
    def internal_force(self, u_free: np.ndarray) -> np.ndarray:
        """Internal nodal forces ``int P : grad v dX`` on the free DOFs."""
        ue = self._element_values(u_free)
        out = np.zeros(self.nfree + 1)
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            P = np.einsum("aIeq,IJeq->aJeq", F, self._stress(F))
            fe = np.einsum("aJeq,iJeq,eq->iae", P, self.B[:, :, sl], self.dx[sl])
            out += np.bincount(self.g2f[self.vdofs[:, :, sl]].ravel(),
                               weights=fe.ravel(), minlength=self.nfree + 1)
        return out[:-1]

    def energy(self, u_free: np.ndarray, load: float) -> float:
        """Total potential energy ``int W(E) dX - load * f_ext . u``."""
        ue = self._element_values(u_free)
        w = 0.0
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            C = np.einsum("kIeq,kJeq->IJeq", F, F)
            E = 0.5 * (C - np.eye(3)[:, :, None, None])
            trE = E[0, 0] + E[1, 1] + E[2, 2]
            W = 0.5 * self.lam * trE**2 + self.mu * np.einsum("IJeq,IJeq->eq", E, E)
            w += float(np.sum(W * self.dx[sl]))
        return w - load * float(self.fext @ u_free)

    def residual(self, u_free: np.ndarray, load: float) -> np.ndarray:
        """Out-of-balance force ``f_int(u) - load * f_ext`` (free DOFs)."""
        return self.internal_force(u_free) - load * self.fext

    def tangent(self, u_free: np.ndarray) -> sp.csr_matrix:
        """Consistent tangent ``dR/du`` on the free DOFs (CSR, symmetric)."""
        ue = self._element_values(u_free)
        data = np.zeros(self.nnz + 1)
        I3 = np.eye(3)
        for sl in self._chunks():
            F = self._def_grad(ue, sl)
            S = self._stress(F)
            FFt = np.einsum("aIeq,bIeq->abeq", F, F)
            B = self.B[:, :, sl]
            ne, nq = B.shape[2], B.shape[3]
            Bt = B.transpose(2, 0, 1, 3).reshape(ne, 27, 3 * nq)   # (e, j, Lq)
            ke = np.empty((ne, 27, 3, 27, 3))
            for a in range(3):
                for b in range(a, 3):
                    # A[a,J,b,L] = d_ab S_JL + lam F_aJ F_bL + mu (FF^T)_ab d_JL
                    #              + mu F_aL F_bJ  (SVK material + geometric)
                    A = (self.lam * F[a][:, None] * F[b][None, :]
                         + self.mu * F[b][:, None] * F[a][None, :]
                         + self.mu * FFt[a, b] * I3[:, :, None, None])
                    if a == b:
                        A += S
                    X = np.einsum("iJeq,JLeq,eq->eiLq", B, A, self.dx[sl])
                    kab = np.matmul(X.reshape(ne, 27, 3 * nq), Bt.transpose(0, 2, 1))
                    ke[:, :, a, :, b] = kab
                    if b != a:
                        ke[:, :, b, :, a] = kab.transpose(0, 2, 1)
            s0, s1 = sl.start * 6561, sl.stop * 6561
            data += np.bincount(self.coo2csr[s0:s1], weights=ke.ravel(),
                                minlength=self.nnz + 1)
        return sp.csr_matrix((data[:-1], self.indices, self.indptr),
                             shape=(self.nfree, self.nfree))

    def min_det_F(self, u_free: np.ndarray) -> float:
        """Smallest ``det F`` over all quadrature points (inversion check)."""
        ue = self._element_values(u_free)
        return min(float(np.min(np.linalg.det(
            self._def_grad(ue, sl).transpose(2, 3, 0, 1)))) for sl in self._chunks())

    # -- point evaluation -----------------------------------------------------
    def point_value(self, u_free: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Displacement at physical point ``x`` evaluated element-locally.

        ``CellBasis.probes`` is avoided on purpose: on hexahedral meshes it
        allocates (3, npts, nelems) arrays.
        """
        p = self.mesh.p[:, self.mesh.t]                        # (3, 8, nel)
        tol = 1e-10 * CANTILEVER["length"]
        inside = np.all((p.min(axis=1) - tol <= x[:, None])
                        & (x[:, None] <= p.max(axis=1) + tol), axis=0)
        cand = np.flatnonzero(inside)
        if cand.size == 0:
            raise ValueError(f"point {x} is outside the mesh")
        k = int(cand[0])
        X = self.sbasis.mapping.invF(x[:, None, None], tind=np.array([k]))
        phi = np.array([float(np.ravel(ElementHex2().lbasis(X[:, 0, :], i)[0])[0])
                        for i in range(27)])
        ue = self._element_values(u_free)[:, :, k]             # (27, 3)
        return phi @ ue
