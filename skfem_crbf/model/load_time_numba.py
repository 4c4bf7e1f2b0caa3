"""Time-scaled loads compiled: the dead loads' force and the node-local loads' factors at a step's time.

A load scaled in time (:func:`~skfem_crbf.forces.loads.scaled`) by
functions with a compiled form (every time function of
:mod:`skfem_crbf.forces.time_functions`) is evaluated inside the compiled
step's loop, so that such a scene (the flying spaghetti's force and moment
profiles) runs whole output intervals in one call instead of returning to
Python at every step for the load's value.  The sums and products are
those of :meth:`~skfem_crbf.solvers.genalpha_compiled.CompiledStep.force`
and ``scales``, term by term in the same order.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..forces.loads import TimeScaled
from ..forces.time_functions import evaluate, pack_records
from .step_data import time_record


def load_time_arrays(dead, node, e0: np.ndarray):
    """``(F_parts, part_off, node_off, fn_off, numbers)`` of the loads, or None if one cannot be compiled.

    ``dead`` and ``node`` as :func:`~skfem_crbf.model.step_data.split_loads`
    gives them (``(load, factors)``; a factor is a ``TimeScaled._factor``).
    ``F_parts`` (k, n_e) holds each dead load's force; dead load ``i`` is
    scaled by the time functions ``part_off[i]:part_off[i + 1]`` of the
    packed records (``fn_off``, ``numbers``), node-local load ``l`` by those
    at ``node_off[l]:node_off[l + 1]`` (after the dead loads').
    """
    dead = [_unwrapped(load, factors) for load, factors in dead]
    if not all(getattr(load, "steady", False) for load, _ in [*dead, *node]):
        return None  # a load that itself depends on time: Python evaluates it
    records = []

    def offsets(group):
        off = [len(records)]
        for _, factors in group:
            records.extend(time_record(factor.__self__.fn) for factor in factors)
            off.append(len(records))
        return np.asarray(off, dtype=np.int64)
    part_off, node_off = offsets(dead), offsets(node)
    if any(r is None for r in records):
        return None
    F_parts = np.array([load.force(e0, 0.0) for load, _ in dead], dtype=float).reshape(len(dead), e0.size)
    fn_off, numbers = pack_records(records)
    return F_parts, part_off, node_off, fn_off[:-1].copy(), (numbers if numbers.size else np.zeros(1))


def _unwrapped(load, factors):
    """A dead load scaled in time (split_loads keeps it whole, it is dead) as its load and all its factors."""
    while isinstance(load, TimeScaled):
        load, factors = load.load, (load._factor,) + tuple(factors)
    return load, factors


@njit(cache=True)
def loads_at(F_parts, part_off, node_off, fn_off, numbers, t, F, nl_scale):
    """The dead loads' force ``F`` and the node-local loads' factors ``nl_scale`` at time t (in place)."""
    F[:] = 0.0
    for i in range(F_parts.shape[0]):
        s = 1.0
        for j in range(part_off[i], part_off[i + 1]):
            s *= evaluate(numbers, fn_off[j], t)[0]
        for k in range(F.size):
            F[k] += s * F_parts[i, k]
    for l in range(nl_scale.size):
        s = 1.0
        for j in range(node_off[l], node_off[l + 1]):
            s *= evaluate(numbers, fn_off[j], t)[0]
        nl_scale[l] = s
