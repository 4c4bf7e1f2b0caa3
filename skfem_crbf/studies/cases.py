"""One pendulum run as a *case*: parameters in, history and timings out, cached on disk.

A case is a plain dict of parameters (scene preset, element, number of
elements, integrator and its options).  :func:`run_case` stores every
finished case as its own ``.npz`` file named by its parameters, so a study
that is rerun skips the cases it already has and an interrupted study
loses nothing but the case that was running.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .versioning import code_version

DEFAULTS = {"preset": "thin", "element": "ancf24", "elements": 5, "integrator": "genalpha",
            "t_end": 2.0, "dt_out": 0.01, "gravity_axis": "y", "model": None, "rotation": None,
            "options": {}}


#: what each case key holds (the ``sweep`` command's help prints it)
KEY_TYPES = {"preset": "'thin', 'thick' or a scene object (E, nu, rho, length, width, height, model)",
             "element": "element name", "elements": "integer >= 1", "integrator": "'genalpha' or 'adams'",
             "t_end": "number > 0 (s)", "dt_out": "number in (0, t_end] (s)", "gravity_axis": "'y' or 'z'",
             "model": "null, 'gcm' or 'ecm'", "rotation": "null or a rotation parametrisation name",
             "options": "object of the integrator's options (numbers)"}


def normalize(case: dict) -> dict:
    """Fill defaults and check names, types and values, so equal runs get equal keys.

    Raises
    ------
    ValueError
        Naming the key, e.g. ``options: must be an object, got 'fast'``.
    """
    from ..elements.registry import ELEMENTS
    from ..forces.material import MODELS
    from ..kinematics.checks import check_count, check_positive
    from ..kinematics.rotations import ROTATIONS
    from ..solvers.dynamic import INTEGRATORS
    if not isinstance(case, dict):
        raise ValueError(f"a case must be an object with keys from {sorted(DEFAULTS)}, got {case!r}")
    unknown = set(case) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown case parameters {sorted(unknown, key=str)}; known: {sorted(DEFAULTS)}")
    out = {**DEFAULTS, **case}
    _check_preset(out["preset"])
    _choice(out["element"], "element", ELEMENTS)
    out["elements"] = check_count(out["elements"], "elements:")
    _choice(out["integrator"], "integrator", INTEGRATORS)
    check_positive(out["t_end"], "t_end:")
    if check_positive(out["dt_out"], "dt_out:") > out["t_end"]:
        raise ValueError(f"dt_out: must not exceed t_end = {out['t_end']!r}, got {out['dt_out']!r}")
    _choice(out["gravity_axis"], "gravity_axis", ("y", "z"))
    for key, names in (("model", MODELS), ("rotation", ROTATIONS)):
        if out[key] is not None:
            _choice(out[key], key, names)
    out["options"] = dict(sorted(_check_options(out["options"], out["integrator"]).items()))
    return out


def _choice(value, key, names):
    if not isinstance(value, str) or value not in names:
        raise ValueError(f"{key}: must be one of {', '.join(map(repr, names))}, got {value!r}")


def _check_preset(preset):
    from ..forces.material import MODELS
    from ..kinematics.checks import check_real
    from ..scenes.paper import PENDULUM
    if isinstance(preset, str):
        return _choice(preset, "preset", PENDULUM)
    if not isinstance(preset, dict):
        raise ValueError(f"preset: must be 'thin', 'thick' or a scene object, got {preset!r}")
    keys = set(PENDULUM["thin"])
    if set(preset) != keys:
        raise ValueError(f"preset: a scene object needs exactly the keys {sorted(keys)}; "
                         f"missing {sorted(keys - set(preset))}, unknown {sorted(set(preset) - keys, key=str)}")
    for key in sorted(keys - {"model"}):
        check_real(preset[key], f"preset: {key}:")
    _choice(preset["model"], "preset: model", MODELS)


def _check_options(options, integrator):
    from ..kinematics.checks import check_real
    from ..solvers.dynamic import integrator_options, integrator_switches, switch_allows_none
    if not isinstance(options, dict):
        raise ValueError(f"options: must be an object, got {options!r}")
    known = integrator_options(integrator)
    switches = integrator_switches(integrator)
    for key, value in options.items():
        if key not in known:
            raise ValueError(f"options: integrator {integrator!r} has no option {key!r}; it takes {', '.join(known)}")
        if key in switches:  # an on/off option (turn_matrix; compiled, whose null is its automatic choice)
            if not isinstance(value, bool) and not (value is None and switch_allows_none(integrator, key)):
                raise ValueError(f"options: {key}: must be true or false, got {value!r}")
        elif value is not None:  # None: the integrator's default (e.g. h_min)
            check_real(value, f"options: {key}:")
    return options


def case_key(case: dict) -> str:
    """File-name key: readable prefix plus a hash of every parameter and of the code version."""
    c = normalize(case)
    blob = json.dumps({**c, "code": code_version()}, sort_keys=True, default=str)
    digest = hashlib.sha1(blob.encode()).hexdigest()[:10]
    name = c["preset"] if isinstance(c["preset"], str) else "scene"
    return f"{name}-{c['element']}-n{c['elements']}-{c['integrator']}-{digest}"


def run_case(case: dict, cache_dir=None, progress: bool = False) -> dict:
    """Run (or load) one pendulum case.

    Returns a dict with the normalized ``case``, ``times``, ``history``
    (dict of arrays), ``stats``, ``wall_time_s``, ``completed``, ``message``
    and ``cached`` (True if it came from ``cache_dir``).  A failed run is a
    result too (``completed`` False, history up to the failure).
    """
    from ..scenes.paper import run_pendulum
    from ..solvers.dynamic import IntegrationError
    c = normalize(case)
    path = None
    if cache_dir is not None:
        path = Path(cache_dir) / f"{case_key(c)}.npz"
        if path.exists():
            with np.load(path, allow_pickle=False) as f:
                meta = json.loads(str(f["meta"]))
                hist = {k[2:]: f[k] for k in f.files if k.startswith("h_")}
                return {**meta, "times": f["times"], "history": hist, "cached": True}
    try:
        _, res = run_pendulum(c["element"], c["elements"], c["preset"], c["t_end"], c["dt_out"],
                              c["integrator"], c["gravity_axis"], c["model"], c["rotation"],
                              progress=progress, rotation_warning=False, **c["options"])
    except IntegrationError as exc:
        res = exc.result
    meta = {"case": c, "stats": res.stats, "wall_time_s": res.wall_time_s, "completed": res.completed,
            "message": res.message}
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, meta=json.dumps(meta, default=str), times=res.times,
                 **{f"h_{k}": v for k, v in res.history.items()})
        tmp.replace(path)  # atomic: a half-written file never looks finished
    return {**meta, "times": res.times, "history": res.history, "cached": False}


def nrmse(x: np.ndarray, ref: np.ndarray) -> float:
    """Normalized RMS error ``sqrt(mean((x - ref)^2)) / (max(ref) - min(ref))``.

    Both histories must be sampled at the same times; a run that stopped
    early (shorter ``x``) has infinite error.
    """
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    if x.shape != ref.shape:
        return float("inf")
    span = float(np.ptp(ref))
    if span == 0.0:
        raise ValueError("reference history is constant; the normalized RMS error is undefined")
    return float(np.sqrt(np.mean((x - ref) ** 2)) / span)
