"""Microseconds per element of the elastic force and tangent, raw and mapped.

For each element type and elastic model (GCM, ECM) and for 5, 55 and 400
elements this times

* the raw per-element kernels on the compact (nel, 3, nsh) nodal matrices
  (force only; force + tangent): the models' default
  ``BeamModel.element_forces`` (the Gram form, ``skfem_crbf.forces.gram``) and the
  point-by-point ``skfem_crbf.forces.kernels.internal_forces`` (``--backend``), and
* the full mapped reduced residual ``BeamModel.reduced_residual`` (force
  only; force + tangent), i.e. kernel + assembly + the CRBF nodal map
  (``B^T f``, ``B^T K B`` and the geometric term),

and reports the time per call divided by the number of elements, plus the
log-log growth of each time from 5 to 400 elements (1.0 is linear).  The
numba JIT is warmed up first.  Each case is timed in three sweeps over all
cases (median of >= 15 calls per sweep); the smallest of the three
medians is reported, which keeps load from other processes out of the
table (all sweeps' medians are in the JSON file).

Run from the repository root::

    python -m benchmarks.kernels [--json FILE] [--quick] [--elements 5 55 400] [--rounds 3]

This module also holds the small helpers the other benchmarks share
(machine information, timing, tables, the JSON file).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.output.tables import markdown_table
from skfem_crbf.studies.versioning import code_version

MODELS = ("gcm", "ecm")


# ----------------------------------------------------------------- helpers
def load_average():
    try:
        return os.getloadavg()
    except OSError:
        return None


def machine_info() -> dict:
    """CPU model, core count, Python / numpy / numba / scipy / scikit-fem versions, BLAS threads.

    The load average is the one recorded when the benchmark started
    (:func:`common_arguments`), or now if it was not recorded.
    """
    import numba
    import scipy
    import skfem
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average_at_start": _START.get("load", load_average()),
        "load_average_at_end": load_average(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "scikit-fem": getattr(skfem, "__version__", "unknown"),
        "blas_threads_env": {k: os.environ[k] for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                        "MKL_NUM_THREADS") if k in os.environ},
    }


def git_state() -> dict:
    """Commit of the checkout and whether the working tree had uncommitted changes."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        run = lambda *a: subprocess.run(["git", *a], cwd=root, capture_output=True, text=True,
                                        check=True).stdout.strip()
        return {"commit": run("rev-parse", "HEAD"), "dirty": bool(run("status", "--porcelain"))}
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}


def command_line() -> str:
    """The command that is running, as typed (``python -m benchmarks.NAME ...``)."""
    main = sys.modules["__main__"]
    spec = getattr(main, "__spec__", None)
    head = ["python", "-m", spec.name] if spec is not None else ["python", sys.argv[0]]
    return " ".join(head + sys.argv[1:])


def median_time(fn, repeats: int = 15, min_total: float = 0.2, max_repeats: int = 400) -> dict:
    """Median (and min) wall time of ``fn()`` in seconds after one warm-up call.

    At least ``repeats`` calls; more (up to ``max_repeats``) until the
    calls add up to ``min_total`` seconds, so that fast calls are not
    judged on a handful of samples.
    """
    fn()
    times = []
    t_start = time.perf_counter()
    while len(times) < repeats or (time.perf_counter() - t_start < min_total and len(times) < max_repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median": float(np.median(times)), "min": float(np.min(times)), "repeats": len(times)}


def growth(n, t) -> float:
    """Log-log slope of time against element count between the first and last entry."""
    return float(np.log(t[-1] / t[0]) / np.log(n[-1] / n[0]))


def cell(v) -> str:
    """A table cell: floats to about four significant digits, the rest as printed."""
    if isinstance(v, float):
        return f"{v:.4g}" if abs(v) < 1e-3 or abs(v) >= 1e5 else f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"
    return str(v)


def number_table(headers, rows) -> str:
    """A Markdown table of ``rows`` (lists of str/float/int), numbers formatted by :func:`cell`."""
    return markdown_table(headers, [[cell(v) for v in r] for r in rows])


#: what a benchmark printed, by section: the JSON file keeps it for the pages
_REPORT: dict = {}


def emit(section: str, text: str = "") -> None:
    """Print ``text`` and keep it under ``section`` of the JSON file's ``report``.

    The result pages take a benchmark's tables from its JSON file, never
    from its printed output.
    """
    print(text)
    _REPORT[section] = f"{_REPORT[section]}\n{text}" if section in _REPORT else text


def report_section(results: dict, section: str) -> str:
    """A section of a benchmark's JSON ``report`` (:func:`emit`), with a clear error if it is not there."""
    try:
        return results["report"][section].strip()
    except KeyError:
        raise KeyError(f"the benchmark's JSON file has no report section {section!r} "
                       f"(it has {sorted(results.get('report', {}))}); rerun the benchmark") from None


#: git state and load average when the benchmark started (the tree can change while it runs)
_START: dict = {}


def common_arguments(description: str) -> argparse.ArgumentParser:
    """The ``--json`` and ``--quick`` options; also records the git state and load at the start."""
    _START.update(git=git_state(), load=load_average(), code_version=code_version())
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--json", metavar="FILE", help="write the results to this JSON file")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    return parser


def write_json(path, payload: dict) -> None:
    """Write ``payload`` with the machine information and command line to ``path``."""
    if not path:
        return
    payload = {"command": command_line(), "machine": machine_info(), "git": _START.get("git") or git_state(),
               "code_version": _START.get("code_version") or code_version(), **payload, "report": dict(_REPORT)}
    with open(path, "w") as f:
        json.dump(payload, f, indent=1)
    print(f"\nwrote {path}")


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def example(name: str):
    """The module ``examples/<name>.py`` (examples/ is no package), for the benchmarks that time an example."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_page(path, page: str) -> None:
    """Write a generated markdown ``page`` to ``path``, or print it where no path is given."""
    if not path:
        print(page)
        return
    with open(path, "w") as f:
        f.write(page)
    print(f"wrote {path}")


def warm_up_jit() -> None:
    """Compile (or load from numba's cache) the force and tangent kernels once."""
    from skfem_crbf.scenes.paper import cantilever_model
    for element in ("ancf24", "linbeam18"):
        m = cantilever_model(element, 2, "ecm")
        m.internal_force(m.e0, tangent=False)
        m.internal_force(m.e0)


def deformed_state(model, scale: float = 1e-2, seed: int = 0) -> np.ndarray:
    """Reduced coordinates near the reference (a reproducible generic state)."""
    rng = np.random.default_rng(seed)
    return model.p0 + scale * rng.standard_normal(model.n_p)


# -------------------------------------------------------------- benchmark
COLUMNS = ("kernel_force", "kernel_tangent", "points_force", "points_tangent", "mapped_force", "mapped_tangent")


def element_case(element: str, model_name: str, n: int, backend: str = "numba"):
    """Description and the four timed calls of one element type, model and mesh size."""
    from skfem_crbf.forces.kernels import internal_forces
    from skfem_crbf.scenes.paper import cantilever_model
    m = cantilever_model(element, n, model_name)
    p = deformed_state(m)
    E = m.element_coordinates(m.to_ancf(p))
    fext = np.zeros(m.n_e)
    calls = {
        "kernel_force": lambda: m.element_forces(E, tangent=False),
        "kernel_tangent": lambda: m.element_forces(E, tangent=True),
        "points_force": lambda: internal_forces(E, m.rules, tangent=False, backend=backend),
        "points_tangent": lambda: internal_forces(E, m.rules, tangent=True, backend=backend),
        "mapped_force": lambda: m.reduced_residual(p, fext, tangent=False),
        "mapped_tangent": lambda: m.reduced_residual(p, fext, tangent=True),
    }
    info = {"element": element, "model": model_name, "elements": n, "n_p": m.n_p,
            "points_per_element": int(sum(r.w.shape[1] for r in m.rules))}
    return info, calls


def main(argv=None):
    parser = common_arguments(__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[5, 55, 400],
                        help="mesh sizes (default 5 55 400)")
    parser.add_argument("--backend", default="numba", choices=("numba", "numpy"),
                        help="backend of the point-by-point kernel columns")
    parser.add_argument("--rounds", type=int, default=None,
                        help="sweeps over all cases (default 3, --quick 1); each reported time is the "
                             "smallest of the sweeps' medians, which filters out load from other processes")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else 15
    rounds = args.rounds or (1 if args.quick else 3)
    warm_up_jit()
    cases = [element_case(element, model_name, n, args.backend)
             for element in ELEMENTS for model_name in MODELS for n in args.elements]
    medians = [{c: [] for c in COLUMNS} for _ in cases]
    for _ in range(rounds):
        for (info, calls), med in zip(cases, medians):
            for c, fn in calls.items():
                med[c].append(median_time(fn, repeats=repeats)["median"])
            print(".", end="", flush=True, file=sys.stderr)
    print(file=sys.stderr)
    rows = []
    for (info, _), med in zip(cases, medians):
        row = dict(info)
        for c in COLUMNS:
            row[c + "_s"] = min(med[c])
            row[c + "_round_medians_s"] = med[c]
            row[c + "_us_per_element"] = min(med[c]) / info["elements"] * 1e6
        rows.append(row)
    headers = ["element", "model", "n", "points/el", "kernel f", "kernel f+K", "points f", "points f+K",
               "mapped R", "mapped R+K"]
    emit("kernels", f"us per element (best of {rounds} sweeps' medians of >= {repeats} calls): raw kernel (Gram form, "
         "the default), point-by-point kernel, mapped reduced residual incl. assembly (default kernel):\n")
    emit("kernels", number_table(headers, [[r["element"], r["model"], r["elements"], r["points_per_element"]]
                                           + [r[c + "_us_per_element"] for c in COLUMNS] for r in rows]))
    growths = []
    ns = sorted(set(args.elements))
    if len(ns) > 1:
        for element in ELEMENTS:
            for model_name in MODELS:
                sel = {r["elements"]: r for r in rows if r["element"] == element and r["model"] == model_name}
                growths.append({"element": element, "model": model_name, "from": ns[0], "to": ns[-1],
                                **{c: growth(ns, [sel[k][c + "_s"] for k in ns]) for c in COLUMNS}})
        emit("kernels", f"\ngrowth of the time per call from {ns[0]} to {ns[-1]} elements "
             "(log-log slope; 1 = linear):\n")
        emit("kernels", number_table(["element", "model", "kernel f", "kernel f+K", "points f", "points f+K",
                                      "mapped R", "mapped R+K"],
                                     [[g["element"], g["model"]] + [g[c] for c in COLUMNS] for g in growths]))
    write_json(args.json, {"backend": args.backend, "repeats": repeats, "rounds": rounds,
                           "results": rows, "growth": growths})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
