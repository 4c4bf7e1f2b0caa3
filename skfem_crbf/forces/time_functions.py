"""Functions of time for loads and prescribed motions: value and first two derivatives.

A time function is callable (its value) and has ``d1(t)``, ``d2(t)``;
prescribed motions need all three so that positions, velocities and
accelerations of the driven coordinates are consistent (a rheonomic
constraint, not a jump).  Loads need only the value
(:func:`skfem_crbf.forces.loads.scaled`).
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

#: kinds of compiled time functions, the first entry of their ``compiled_record()`` (see :func:`evaluate`)
CONSTANT, SPIN_UP, RAMP, TABLE = 0, 1, 2, 3


@runtime_checkable
class TimeFunction(Protocol):
    """The protocol: ``f(t)``, ``d1(t)``, ``d2(t)`` (value, first and second derivative).

    A function may also have ``compiled_record() -> (kind, *numbers)`` (a
    kind of :func:`evaluate`); loads it scales and motions it drives then
    run inside the compiled time step's loop.
    """

    def __call__(self, t: float) -> float:
        """The value at t."""

    def d1(self, t: float) -> float:
        """The first derivative at t."""

    def d2(self, t: float) -> float:
        """The second derivative at t."""


class _FromRecord:
    """Value and derivatives of a function from its record through :func:`evaluate`.

    One formula per function for Python and the compiled time step (which
    evaluates the same record); ``compiled_record`` lives here beside the
    three, so that a subclass that changes one of them has no record of
    its own and stays in Python.
    """

    def _set(self, *record) -> None:
        self._record = tuple(float(x) for x in record)
        self._numbers = np.array(self._record)

    def __call__(self, t):
        return evaluate(self._numbers, 0, float(t))[0]

    def d1(self, t):
        return evaluate(self._numbers, 0, float(t))[1]

    def d2(self, t):
        return evaluate(self._numbers, 0, float(t))[2]

    def compiled_record(self) -> tuple:
        return self._record


class Constant(_FromRecord):
    """``f(t) = c``."""

    def __init__(self, c: float = 1.0):
        self.c = float(c)
        self._set(CONSTANT, self.c)


class Ramp(_FromRecord):
    """0 before ``t0``, linear to ``value`` at ``t1``, constant after."""

    def __init__(self, t0: float, t1: float, value: float = 1.0):
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
            raise ValueError(f"a ramp needs finite t0 < t1, got {t0!r}, {t1!r}")
        self.t0, self.t1, self.value = float(t0), float(t1), float(value)
        self._set(RAMP, self.t0, self.t1, self.value)


class PiecewiseLinear(_FromRecord):
    """Linear interpolation of a table ``(times, values)``, constant outside it."""

    def __init__(self, times, values):
        self.times, self.values = np.asarray(times, float), np.asarray(values, float)
        if self.times.ndim != 1 or self.times.shape != self.values.shape or self.times.size < 2 \
                or not np.all(np.diff(self.times) > 0) or not np.all(np.isfinite(self.values)):
            raise ValueError("a piecewise-linear table needs increasing finite times and as many finite values")
        self._set(TABLE, self.times.size, *self.times.tolist(), *self.values.tolist())


class SpinUp(_FromRecord):
    """The smooth spin-up angle of Simo & Vu-Quoc (1986, Part II).

    ``theta = (w/T) (t^2/2 + (T/2pi)^2 (cos(2 pi t/T) - 1))`` for t <= T and
    ``w (t - T/2)`` after: the angular velocity rises from 0 to ``w`` with
    zero angular acceleration at both ends.
    """

    def __init__(self, T: float = 15.0, omega: float = 4.0):
        if not (np.isfinite(T) and T > 0 and np.isfinite(omega)):
            raise ValueError(f"spin-up needs T > 0 and a finite omega, got {T!r}, {omega!r}")
        self.T, self.omega = float(T), float(omega)
        self._set(SPIN_UP, self.T, self.omega)


@njit(cache=True)
def spin_up_angle(T, w, t):
    """``(theta, theta', theta'')`` of :class:`SpinUp` at t (one formula for Python and the compiled step)."""
    if t <= T:
        return (w / T * (0.5 * t * t + (T / (2 * np.pi)) ** 2 * (np.cos(2 * np.pi * t / T) - 1.0)),
                w / T * (t - T / (2 * np.pi) * np.sin(2 * np.pi * t / T)), w / T * (1.0 - np.cos(2 * np.pi * t / T)))
    return w * (t - 0.5 * T), w, 0.0


def pack_records(records) -> tuple[np.ndarray, np.ndarray]:
    """``(offsets, numbers)``: the records one after another in ``numbers``, record i from ``offsets[i]``."""
    sizes = [len(r) for r in records]
    offsets = np.cumsum([0] + sizes).astype(np.int64)
    numbers = np.array([x for r in records for x in r], dtype=float)
    return offsets, numbers


@njit(cache=True)
def evaluate(numbers, start, t):
    """``(f, f', f'')`` at t of the record at ``numbers[start]`` (:func:`pack_records`), as the classes compute them."""
    kind = int(numbers[start])
    if kind == CONSTANT:
        return numbers[start + 1], 0.0, 0.0
    if kind == SPIN_UP:
        return spin_up_angle(numbers[start + 1], numbers[start + 2], t)
    if kind == RAMP:
        t0, t1, value = numbers[start + 1], numbers[start + 2], numbers[start + 3]
        x = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        return value * x, (value / (t1 - t0) if t0 < t < t1 else 0.0), 0.0
    n = int(numbers[start + 1])  # TABLE
    xs, ys = numbers[start + 2:start + 2 + n], numbers[start + 2 + n:start + 2 + 2 * n]
    k = np.searchsorted(xs, t, side="right") - 1
    d1 = 0.0 if k < 0 or k >= n - 1 else (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
    return np.interp(t, xs, ys), d1, 0.0
