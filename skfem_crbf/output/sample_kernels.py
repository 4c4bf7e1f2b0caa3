"""Compiled kernels for what a dynamic run measures at every output sample.

A sample measures a handful of numbers from a few hundred coordinates;
NumPy's per-call cost (fancy indexing, einsum set-up) is then most of the
work, so the small loops run compiled instead.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.material import VOIGT_PAIRS

_PAIRS = np.array(VOIGT_PAIRS, dtype=np.int64)  # a compile-time constant for numba


def probe_strain(e: np.ndarray, element_dofs: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Voigt Green-Lagrange strain ``[xx, yy, zz, 2xy, 2xz, 2yz]`` at one point, averaged over elements.

    Parameters
    ----------
    e
        ANCF coordinates of the whole mesh.
    element_dofs : ndarray (3 nsh, k)
        ANCF indices of the k elements sharing the point (node by node, x y z).
    g : ndarray (k, 1, nsh, 3)
        Shape-function gradients at the point in each element, ``F = sum_a e_a g_a^T``.
    """
    out = np.empty(6)
    _probe_strain(np.ascontiguousarray(e, dtype=float), element_dofs, g, out)
    return out


def probe_strains(E: np.ndarray, element_dofs: np.ndarray, g: np.ndarray) -> np.ndarray:
    """:func:`probe_strain` of every row of ``E`` (k, n_e), a block of samples, in one call: (k, 6)."""
    E = np.ascontiguousarray(E, dtype=float)
    out = np.empty((E.shape[0], 6))
    _probe_strain_rows(E, element_dofs, g, out)
    return out


@njit(cache=True)
def _probe_strain_rows(E, dofs, g, out):
    for r in range(E.shape[0]):  # row by row, the sample's own kernel: the same numbers to the bit
        _probe_strain(E[r], dofs, g, out[r])


@njit(cache=True)
def _probe_strain(e, dofs, g, out):
    k = dofs.shape[1]
    nsh = g.shape[2]
    F = np.empty((3, 3))
    out[:] = 0.0
    for el in range(k):
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for a in range(nsh):
                    acc += e[dofs[3 * a + i, el]] * g[el, 0, a, j]
                F[i, j] = acc
        for v in range(6):
            i, j = _PAIRS[v, 0], _PAIRS[v, 1]
            c = F[0, i] * F[0, j] + F[1, i] * F[1, j] + F[2, i] * F[2, j]
            out[v] += 0.5 * (c - 1.0) if v < 3 else c
    for v in range(6):
        out[v] /= k
