"""Inverted elements: a state whose deformation gradient has det F <= 0 somewhere.

Saint Venant-Kirchhoff energy is a function of the Green strain only, so it
cannot tell a fibre compressed to stretch 0.5 from one turned inside out to
-0.5: both have the same energy and can both be equilibria.  Past the
material's compressive limit (stretch 1/sqrt 3, where the nominal stress of
a bar peaks) a load-stepping Newton can jump to such an inverted state and
converge there, which is no physical answer.  The static solver screens each
accepted state with :func:`inverted_elements`, as the solid solver does.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.kernels_numba import gradient_at


def smallest_jacobians(model, e: np.ndarray) -> np.ndarray:
    """Smallest det F of each element over the points of its volume integration rule.

    F is the deformation gradient in the element's local orthonormal reference
    frame (the rule's pushed gradients), so det F is the ratio of current to
    reference volume: 1 at the reference, <= 0 where the element is inverted.
    The rule's class data are used as they are (one row per class of equal
    elements), so a mesh of any size expands nothing.
    """
    rule = model.volume_rule
    g = rule.classes().g  # (classes, nq, nsh, 3), or one row per element
    E = model.element_coordinates(np.asarray(e, dtype=float))
    cls = np.arange(g.shape[0]) if rule.cls is None else np.asarray(rule.cls, dtype=np.int64)
    return _smallest_det(np.ascontiguousarray(E[:cls.size]), np.ascontiguousarray(g), cls)


def inverted_elements(model, e: np.ndarray) -> np.ndarray:
    """Indices of the elements with det F <= 0 at some point of the volume rule (empty if none)."""
    return np.flatnonzero(~(smallest_jacobians(model, e) > 0.0))  # NaN counts as inverted


@njit(cache=True)
def _smallest_det(E, g, cls):
    """min over q of det(sum_a E[e, :, a] g[cls[e], q, a, :]) for every element e."""
    nel, nq = E.shape[0], g.shape[1]
    out = np.empty(nel)
    F = np.empty((3, 3))
    for el in range(nel):
        c = cls[el]
        low = np.inf
        for q in range(nq):
            gradient_at(E, g, el, c, q, F)
            d = (F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
                 - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
                 + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]))
            if d != d:  # NaN: kept, it counts as inverted
                low = d
                break
            if d < low:
                low = d
        out[el] = low
    return out
