"""Reading scene-file values: each one checked, with its key path in the message.

A scene file is JSON; every error says where, e.g.
``scene.loads[1].force: expected 3 numbers, got [0, 1]``.
"""
from __future__ import annotations

import math

from ..forces.time_functions import Constant, PiecewiseLinear, Ramp, SpinUp


class SceneError(ValueError):
    """A scene file or scene dict that cannot be built (the message names the key)."""


_MISSING = object()


def _kind(value) -> str:
    return "null" if value is None else type(value).__name__


def get(d: dict, key: str, path: str, default=_MISSING):
    """``d[key]``, or ``default``; a SceneError naming ``path.key`` if it is missing and required."""
    if key in d:
        return d[key]
    if default is _MISSING:
        raise SceneError(f"{path}.{key}: missing (required)")
    return default


def table(value, path: str, keys: set[str] | None = None) -> dict:
    """A JSON object; with ``keys`` no key outside them (a typo would be silently ignored otherwise)."""
    if not isinstance(value, dict):
        raise SceneError(f"{path}: expected an object {{...}}, got {_kind(value)}")
    if keys is not None:
        unknown = sorted(set(value) - keys)
        if unknown:
            raise SceneError(f"{path}: unknown key {unknown[0]!r}; allowed: {', '.join(sorted(keys))}")
    return value


def items(value, path: str) -> list:
    """A JSON list (None: empty)."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise SceneError(f"{path}: expected a list [...], got {_kind(value)}")
    return value


def number(value, path: str, low: float | None = None, positive: bool = False) -> float:
    """A finite real (not a bool), optionally > 0 or >= low."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"{path}: expected a finite number, got {value!r}")
    if positive and not value > 0:
        raise SceneError(f"{path}: must be > 0, got {value!r}")
    if low is not None and value < low:
        raise SceneError(f"{path}: must be >= {low}, got {value!r}")
    return float(value)


def switch(value, path: str, none: bool = False) -> bool | None:
    """true or false (an integrator's on/off option such as turn_matrix); null too where ``none``."""
    if value is None and none:
        return None
    if not isinstance(value, bool):
        raise SceneError(f"{path}: expected true or false{' or null' if none else ''}, got {value!r}")
    return value


def count(value, path: str) -> int:
    """A positive integer."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SceneError(f"{path}: expected a positive integer, got {value!r}")
    return value


def vector(value, path: str, n: int = 3) -> list[float]:
    """``n`` finite numbers."""
    if not isinstance(value, list) or len(value) != n:
        raise SceneError(f"{path}: expected {n} numbers, got {value!r}")
    return [number(x, f"{path}[{i}]") for i, x in enumerate(value)]


def choice(value, path: str, options) -> str:
    """One of ``options``."""
    if not isinstance(value, str) or value not in options:
        raise SceneError(f"{path}: expected one of {', '.join(map(str, options))}, got {value!r}")
    return value


def text(value, path: str) -> str:
    if not isinstance(value, str) or not value:
        raise SceneError(f"{path}: expected a non-empty string, got {value!r}")
    return value


def node(value, path: str, nnodes: int, length: float) -> int:
    """A node: an index (negative counts from the end), ``"root"``, ``"tip"`` or ``{"s": arc length}``."""
    if value == "root":
        return 0
    if value == "tip":
        return nnodes - 1
    if isinstance(value, dict):
        s = number(get(table(value, path, {"s"}), "s", path), f"{path}.s")
        if not -1e-12 * length <= s <= length * (1 + 1e-12):
            raise SceneError(f"{path}.s: arc length {s!r} is outside the beam [0, {length:g}]")
        k = round(s / length * (nnodes - 1))
        if abs(k * length / (nnodes - 1) - s) > 1e-9 * length:
            raise SceneError(f"{path}.s: no node at arc length {s!r} (nodes every {length / (nnodes - 1):g})")
        return int(k)
    if isinstance(value, bool) or not isinstance(value, int) or not -nnodes <= value < nnodes:
        raise SceneError(f"{path}: expected a node index in 0..{nnodes - 1}, 'root', 'tip' or "
                         f"{{\"s\": arc length}}, got {value!r}")
    return value % nnodes


TIME_FUNCTIONS = {
    "constant": ({"value"}, lambda d, p: Constant(number(get(d, "value", p), f"{p}.value"))),
    "ramp": ({"t0", "t1", "value"},
             lambda d, p: Ramp(number(get(d, "t0", p), f"{p}.t0"), number(get(d, "t1", p), f"{p}.t1"),
                               number(get(d, "value", p, 1.0), f"{p}.value"))),
    "table": ({"t", "values"},
              lambda d, p: PiecewiseLinear([number(x, f"{p}.t[{i}]") for i, x in enumerate(items(get(d, "t", p),
                                                                                                   f"{p}.t"))],
                                           [number(x, f"{p}.values[{i}]")
                                            for i, x in enumerate(items(get(d, "values", p), f"{p}.values"))])),
    "spin_up": ({"T", "omega"}, lambda d, p: SpinUp(number(get(d, "T", p), f"{p}.T", positive=True),
                                                    number(get(d, "omega", p), f"{p}.omega"))),
}


def time_function(value, path: str):
    """A time function: a number (constant) or ``{"type": "ramp" | "table" | "spin_up" | "constant", ...}``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Constant(number(value, path))
    d = table(value, path)
    kind = choice(get(d, "type", path), f"{path}.type", TIME_FUNCTIONS)
    keys, build = TIME_FUNCTIONS[kind]
    table(d, path, keys | {"type"})
    try:
        return build(d, path)
    except SceneError:
        raise
    except ValueError as exc:
        raise SceneError(f"{path}: {exc}") from None
