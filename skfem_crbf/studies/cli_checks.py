"""Up-front checks of the command line: memory and step estimates, argument types, the help format.

A run that cannot finish (more memory than the machine has, billions of
time steps) is refused before it starts, with the estimate and the option
that changes it, instead of ending in a ``MemoryError`` deep inside NumPy
or running for days.  The estimates were measured (peak resident memory of
``solve_cantilever(critical=True)`` and of a pendulum run, 200 to 2000
elements, 45 to 5000 quadrature points per element): about 70 kB per
element plus 0.8 kB per quadrature point, and the Gauss rule's eigenproblem
``16 n^2`` bytes for ``n`` points.
"""
from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np

from ..kinematics.checks import check_memory

#: peak memory of a beam model and its solve (bytes): fixed, per element, per quadrature point
BASE_BYTES, ELEMENT_BYTES, POINT_BYTES = 2e8, 8e4, 8e2
#: one output sample of a run kept in memory (a row of ~15 sensor values)
SAMPLE_BYTES = 1e3
#: one quadratic hexahedron of the solid cross-check, assembly and sparse LU (measured 0.54 MB)
SOLID_ELEMENT_BYTES = 6e5


class DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends in its default, unless the help text already says it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text.lower() or action.default in (None, argparse.SUPPRESS) \
                or isinstance(action, (argparse._StoreTrueAction, argparse._VersionAction, argparse._HelpAction)):
            return text
        return super()._get_help_string(action)


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return n


def beam_bytes(element: str, elements: int, axial_points=None, section_points=None, samples: float = 0) -> float:
    """Estimated peak memory (bytes) of a beam model of ``elements`` elements, its solve and its samples."""
    from ..elements.registry import element_spec
    from ..forces.quadrature import DEFAULT_AXIAL_POINTS, DEFAULT_SECTION_POINTS
    ax = DEFAULT_AXIAL_POINTS[element_spec(element).parent] if axial_points is None else axial_points
    ny, nz = DEFAULT_SECTION_POINTS if section_points is None else section_points
    points = float(ax) * ny * nz + ax  # volume rule and the ECM centreline
    rules = 16.0 * max(ax, ny, nz) ** 2  # numpy's Gauss rule: an n x n eigenproblem
    return BASE_BYTES + float(elements) * (ELEMENT_BYTES + points * POINT_BYTES) + rules + samples * SAMPLE_BYTES


def check_beam(element: str, elements, axial_points=None, section_points=None, samples: float = 0) -> None:
    """Memory check of a beam run (element counts below 1 are left to the library's message)."""
    if elements < 1 or (axial_points is not None and axial_points < 1) or \
            (section_points is not None and min(section_points) < 1):
        return
    check_memory(beam_bytes(element, elements, axial_points, section_points, samples),
                 f"{elements} {element} elements" + (f" with {axial_points} axial points" if axial_points else "")
                 + (f" and {section_points[0]} x {section_points[1]} section points" if section_points else ""),
                 "use fewer elements or quadrature points")


def check_steps(t_end: float, dt_out: float, h: float | None, limit: int,
                names=("--t-end", "--dt-out", "--h"),
                fix="choose a larger --dt-out or --h, a shorter --t-end or raise --max-steps") -> float:
    """Output samples of a run; a ValueError if they or the steps ``t_end / h`` exceed ``limit``.

    ``names`` are how the message calls t_end, dt_out and h, ``fix`` what to do.
    """
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x) and x > 0
               for x in (t_end, dt_out)):
        return 0.0  # the library names the bad value
    with np.errstate(over="ignore"):
        samples = t_end / dt_out
        steps = t_end / h if isinstance(h, (int, float)) and np.isfinite(h) and h > 0 else 0.0
    t, d, hh = names
    for count, what in ((samples, f"output samples ({t} / {d})"), (steps, f"time steps ({t} / {hh})")):
        if not count <= limit:
            raise ValueError(f"{count:.3g} {what} exceed the limit of {limit}: {fix}")
    return samples


def check_solid(mesh) -> None:
    """Memory check of the solid cross-check's hexahedral mesh."""
    if min(mesh) >= 1:
        check_memory(1e8 + float(np.prod(np.asarray(mesh, float))) * SOLID_ELEMENT_BYTES,
                     f"a {' x '.join(map(str, mesh))} solid mesh", "use a coarser --mesh")


def warn_tiny_load(load: float, scene: dict) -> None:
    """Warn when the tip load deflects the cantilever below the round-off of its coordinates.

    The linear estimate ``P L^3 / (3 E I)`` (bending about z, the section's
    W along the load) against 64 machine epsilons of the length: below it the
    solver's answer is round-off (often no deflection at all), which would
    otherwise look like a bug.
    """
    if not np.isfinite(load) or load == 0:
        return
    inertia = scene["height"] * scene["width"] ** 3 / 12.0
    deflection = abs(load) * scene["length"] ** 3 / (3.0 * scene["E"] * inertia)
    floor = 64 * np.finfo(float).eps * scene["length"]
    if deflection < floor:
        warnings.warn(f"the load {load:g} N deflects the tip by about {deflection:.2g} m (P L^3 / 3EI), below "
                      f"the round-off of the coordinates ({floor:.1g} m): the computed deflection is round-off "
                      "(it may be zero)", RuntimeWarning, stacklevel=2)


def read_cases(path: str) -> list[dict]:
    """The checked, normalized cases of a sweep file, or a ValueError naming the file, case and key."""
    from .sweep import check_cases
    try:
        cases = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read cases file {path!r}: {exc}") from None
    if not isinstance(cases, list):
        raise ValueError(f"{path}: expected a JSON list of case objects, got {json.dumps(cases)[:40]}")
    try:
        return check_cases(cases)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def cases_help() -> str:
    """The case format for the ``sweep`` help: every key, its type and default."""
    from ..elements.registry import ELEMENTS
    from ..kinematics.rotations import ROTATIONS
    from .cases import DEFAULTS, KEY_TYPES
    from ..solvers.dynamic import INTEGRATORS, integrator_options
    options = "; ".join(f"{name}: {', '.join(integrator_options(name))}" for name in INTEGRATORS)
    types = {**KEY_TYPES, "element": "one of " + ", ".join(ELEMENTS),
             "rotation": "null or one of " + ", ".join(ROTATIONS), "options": f"object of numbers ({options})"}
    keys = "; ".join(f"{k} ({types[k]}, default {json.dumps(v)})" for k, v in DEFAULTS.items())
    example = '[{"preset": "thick", "element": "crbf12", "elements": 3, "t_end": 0.5}]'
    return f"JSON list of case objects, e.g. {example}; keys: {keys}"
