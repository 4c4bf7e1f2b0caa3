"""Input checks shared by every layer: one ValueError that names the input and what it must be.

Wrong types would otherwise reach NumPy deep inside a computation and come
back as messages about ufuncs or array shapes; booleans would pass as the
numbers 0 and 1.  Each check returns the value converted (float, int or an
index array) so callers use what was checked.
"""
from __future__ import annotations

import math
import numbers
from pathlib import Path

import numpy as np

#: peak memory of a beam model and its solve per element (bytes, measured: 70 to 100 kB
#: with the default quadrature; see :mod:`skfem_crbf.studies.cli_checks`)
ELEMENT_BYTES = 1e5
#: models below this estimate skip the memory check (1,000 elements)
SMALL_MODEL_BYTES = 1e8


def _is_real(value) -> bool:
    # bool is an int subclass: True would silently be a length of 1 m
    return isinstance(value, (numbers.Real, np.floating, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_real(value, name: str, low: float | None = None, high: float | None = None,
               low_open: bool = False) -> float:
    """``value`` as a finite float in ``[low, high]`` (``(low, high]`` with ``low_open``).

    Raises
    ------
    ValueError
        Naming ``name`` if ``value`` is not a real number (bool, str, None,
        arrays are refused), not finite or out of range.
    """
    if not _is_real(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):  # v is a Python float: math's test, without NumPy's scalar dispatch
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if low is not None and (v < low or (low_open and v == low)):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low:g}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high:g}, got {value!r}")
    return v


def check_positive(value, name: str, high: float | None = None) -> float:
    """``value`` as a finite float > 0 (and <= ``high``)."""
    return check_real(value, name, 0.0, high, low_open=True)


def check_count(value, name: str, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int >= ``minimum`` (integral floats such as 4.0 are accepted, 2.5 and True are not)."""
    if not _is_real(value) or not math.isfinite(float(value)) or int(value) != value:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    n = int(value)
    if n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if maximum is not None and n > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {value!r}")
    return n


def check_dofs(fixed, n: int, name: str = "fixed") -> np.ndarray:
    """DOF indices ``fixed`` as a sorted, duplicate-free int64 array of entries in ``[0, n - 1]``.

    Accepts a sequence or array of integers (an empty one fixes nothing);
    refuses fractional, boolean, negative and out-of-range entries, which
    NumPy would otherwise truncate, mask or wrap around.
    """
    try:
        a = np.asarray(fixed)
    except (TypeError, ValueError):  # ragged nesting
        raise ValueError(f"{name} must be a list of DOF indices, got {fixed!r}") from None
    if a.size == 0:
        return np.zeros(0, dtype=np.int64)
    if a.ndim > 1 or a.dtype == bool or a.dtype.kind not in "iuf" or \
            (a.dtype.kind == "f" and not (np.all(np.isfinite(a)) and np.all(a == np.round(a)))):
        raise ValueError(f"{name} must be integer DOF indices, got {_short(fixed)}")
    a = a.ravel()
    lo, hi = a.min(), a.max()  # compared before the cast: 1e300 would wrap around in int64
    if lo < 0 or hi >= n:
        bad = lo if lo < 0 else hi
        bad = int(bad) if abs(bad) < 1e15 else f"{bad:g}"
        raise ValueError(f"{name}: DOF index {bad} is out of range; the model has {n} reduced "
                         f"coordinates (indices 0 to {n - 1})")
    a = a.astype(np.int64)
    if a.size == 1 or (a[1:] > a[:-1]).all():  # sorted, no repeats (the usual joint or clamp): unique already
        return a
    return np.unique(a)


def check_vector(x, n: int, name: str) -> np.ndarray:
    """``x`` as a float vector of ``n`` finite entries (e.g. a state of n reduced coordinates)."""
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {n} numbers, got {_short(x)}") from None
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be {n} finite numbers, got shape {a.shape}"
                         + ("" if a.shape != (n,) else " with NaN or inf"))
    return a


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def available_memory() -> float | None:
    """Bytes this process may still allocate (MemAvailable, or the cgroup's limit), None if unknown."""
    avail = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                avail.append(float(line.split()[1]) * 1024)
    except OSError:
        pass
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit != "max":
            avail.append(float(limit) - float(Path("/sys/fs/cgroup/memory.current").read_text()))
    except (OSError, ValueError):
        pass
    return min(avail) if avail else None


def check_memory(need: float, what: str, fix: str) -> None:
    """A ValueError if ``need`` bytes exceed what the machine has available (a MemoryError or the
    kernel's out-of-memory kill deep inside NumPy otherwise)."""
    have = available_memory()
    if have is not None and need > have:
        raise ValueError(f"{what} would need about {need / 1e9:.3g} GB of memory, {have / 1e9:.3g} GB are "
                         f"available; {fix}")
