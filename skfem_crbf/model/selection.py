"""Node and DOF selection of a :class:`~skfem_crbf.model.beam.BeamModel` (clamps, joints, loads, sensors).

scikit-fem's manner: a selection is a function of the arc-length coordinate
(``lambda x: np.isclose(x[0], 0.0)``, through ``mesh.facets_satisfying``)
or node indices; the DOFs of a node are named after its nodal map.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


def select_nodes(model, where) -> np.ndarray:
    """Node indices selected like scikit-fem's ``basis.get_dofs(where)``.

    ``where`` is a callable of the arc-length coordinate (``lambda x:
    np.isclose(x[0], 0)``), a node index or a list of node indices.
    """
    if callable(where):
        dofs = model._dofs.get_facet_dofs(model.beam.mesh.facets_satisfying(where)).all()
        nodes = np.unique(dofs // model.layout.ne)
        if nodes.size == 0:
            length = float(np.ptp(model.beam.mesh.p[0]))
            raise ValueError(f"the selection {getattr(where, '__name__', where)!r} picks no node: it is a "
                             f"function of the arc length x[0], which runs from 0 to {length:g} "
                             "(e.g. lambda x: np.isclose(x[0], 0.0)); or give node indices")
        return nodes
    try:
        raw = np.asarray(where)
    except (TypeError, ValueError):  # ragged nesting
        raw = np.asarray([], dtype=float)
    if raw.dtype.kind not in "iu" or raw.size == 0 or raw.ndim > 1:
        raise ValueError("a node selection is a function of the arc length (lambda x: np.isclose(x[0], 0.0)), "
                         f"a node index or a non-empty list of them, got {where!r}")
    nodes = np.atleast_1d(raw.astype(int))
    n = model.beam.nnodes + len(model.free_bodies)  # beam nodes, then free bodies' nodes
    if nodes.min() < 0 or nodes.max() >= n:
        raise ValueError(f"node indices must lie in [0, {n - 1}], got {nodes.tolist()}")
    return nodes


def select_dofs(model, where, names=None) -> np.ndarray:
    """Reduced DOF indices of the selected nodes, optionally only some names.

    Names are those of the node's map, e.g. ``'r^1'``, ``'r_x^2'``,
    ``'theta^3'``, ``'alpha'``; a name without component (``'r'``)
    selects all its components, and ``'section'`` the cross-section's
    coordinates whatever the element (``r_y``, ``r_z`` or ``theta``).
    Every name must exist on every selected node (a clamp that silently
    missed a coordinate would be a pin).
    """
    out = []
    key = None if names is None else tuple(names)
    for k in select_nodes(model, where):
        m = model.layout.maps[k]
        try:
            sel, missing, bare = _slots(tuple(m.names), key)
        except TypeError:  # names that are not strings: the same rule, without the cache
            sel, missing, bare = _slots.__wrapped__(tuple(m.names), key)
        if missing:
            raise ValueError(f"node {k} ({m.name}) has no DOF {', '.join(missing)}; it has "
                             f"{', '.join(sorted(bare))} ('section' names its cross-section for any element)")
        out.extend(model.layout.node_dofs(k)[list(sel)])
    out = np.array(out, dtype=int)
    if len(set(out.tolist())) == out.size:  # nothing listed twice: what the line below gives
        return out
    return out[np.sort(np.unique(out, return_index=True)[1])]  # tied nodes share indices: list them once


@lru_cache(maxsize=256)
def _slots(mnames: tuple, names: tuple | None):
    """``(slots, missing, bare names)`` of ``names`` among a node's DOF names ``mnames`` (all for None)."""
    bare = {n.split("^")[0] for n in mnames}
    if names is None:
        return tuple(range(len(mnames))), (), tuple(bare)
    wanted = [x for n in names for x in (("r_y", "r_z", "theta") if n == "section" else (n,))
              if n != "section" or x in bare]
    missing = tuple(n for n in wanted if n not in mnames and n not in bare)
    sel = tuple(i for i, n in enumerate(mnames) if n in wanted or n.split("^")[0] in wanted)
    return sel, missing, tuple(bare)
