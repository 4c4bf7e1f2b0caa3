"""What :func:`~skfem_crbf.solvers.dynamic.simulate` keeps of a run: the sensors' values at every sample.

Samples come one by one (:meth:`Recorder.sample`) or as a block of many
(:meth:`Recorder.block`, where the compiled step ran several output
intervals in one call).  A block is measured by each sensor's
``measure_block`` where it has one and stored as columns; without a
callback it never makes a dictionary per sample, which on a coarse mesh
cost as much as the steps.  The history is the same either way, to the bit
(``tests/test_sample_blocks.py``).
"""
from __future__ import annotations

from itertools import chain
from typing import Callable, Sequence

import numpy as np

from ..model.step_data import compiled_by


class Recorder:
    """The samples of one run: times, the sensors' columns, the states if kept; the callback of each.

    ``callback(t, row, q, v)`` is called after each sample, in order, as :func:`simulate` documents.
    """

    def __init__(self, system, sensors: Sequence, units: dict, keep_states: bool = False,
                 callback: Callable | None = None):
        self.system, self.sensors, self.units = system, list(sensors), units
        self.keep_states, self.callback = keep_states, callback
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self._parts: list[dict] = []  # per sample a row {column: value}, per block {column: [values]}
        self._by_block = [_block_method(sensor) for sensor in self.sensors]

    def sample(self, t: float, q: np.ndarray, v: np.ndarray, measured=None) -> None:
        """Record one sample; ``measured``: per sensor its values here if a block measured them, else None."""
        row = {}
        for j, sensor in enumerate(self.sensors):
            values = None if measured is None else measured[j]
            row.update(sensor.measure(self.system, q, v, t) if values is None else values)
        self._parts.append({k: (row[k],) for k in self.units})
        self.times.append(t)
        if self.keep_states:
            self.states.append(q.copy())
        if self.callback is not None:
            self.callback(t, row, q, v)

    def block(self, block, monitor) -> None:
        """Record a :class:`~skfem_crbf.solvers.samples.SampleBlock`, watched by the rotation ``monitor``."""
        values = [None if fn is None else {k: np.asarray(x).tolist() for k, x in fn(self.system, block).items()}
                  for fn in self._by_block]
        turns = monitor.turns_of_block(block.e)  # the coordinates are shared with the sensors
        times = block.t.tolist()
        if self.callback is None and all(v is not None for v in values):
            monitor.take_block(turns, times, stacklevel=5)  # the warning names simulate's caller
            columns = {}
            for v in values:
                columns.update(v)
            self._parts.append({k: columns[k] for k in self.units})
            self.times.extend(times)
            if self.keep_states:
                self.states.extend(q.copy() for q in block.q)
            return
        for j, t in enumerate(times):
            monitor.take(turns[j], t, stacklevel=5)
            self.sample(t, block.q[j], block.v[j], [None if v is None else {k: x[j] for k, x in v.items()}
                                                    for v in values])

    def history(self) -> dict[str, np.ndarray]:
        """Every column over the samples recorded so far."""
        return {k: np.array(list(chain.from_iterable(p[k] for p in self._parts))) for k in self.units}


def _block_method(sensor):
    """The sensor's ``measure_block``, if the class that gives it also gives its ``measure``, else None.

    A subclass that changes ``measure`` but inherits ``measure_block``
    would be measured by its parent's formula on the block path.
    """
    if getattr(type(sensor), "measure_block", None) is None or \
            not compiled_by(type(sensor), "measure_block", ("measure",)):
        return None
    return sensor.measure_block
