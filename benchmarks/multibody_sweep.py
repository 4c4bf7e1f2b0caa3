"""Convergence of the multibody benchmark scenes (issue 13), for docs/multibody_results.md.

    python -m benchmarks.multibody_sweep --json FILE [--workers 2] [--quick]
    python -m benchmarks.page.multibody_page FILE

Spin-up (examples/spin_up.py, w = 4 rad/s, 0-30 s): every element at 4, 8
and 16 elements with 1 ms steps (ANCF24 also 32, the reference), ANCF24 at
8 elements also with 2 ms and 0.5 ms (step convergence).  CRBF elements use
Euler angles (the spin is their last angle; a rotation vector would meet
its singularity at 2 pi), the linear elements the selective integration
(they lock in bending with the full one).  Each run stores the tip's
transverse and axial displacement in the hub frame every 0.01 s and its
wall time.  ``--quick`` runs 3 s on smaller meshes (a smoke test of the
pipeline, not the documented result).  Also the tip-mass pendulum's stiff
limit and the double pendulum's energy, from their examples.  Flying
spaghetti (examples/flying_spaghetti.py, hat profile, rho_inf = 1, 0-15 s):
every element at 8 and 16 elements with 10 ms steps, CRBF18 also with 5 ms;
end positions, energy drift after the load and the momenta against the
load's impulses.
"""
from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks.kernels import example
from skfem_crbf.studies.versioning import code_version

LINEAR = ("linbeam18", "crbf12")
ELEMENTS = ("ancf24", "crbf18", "crbf14", "linbeam18", "crbf12")


def spin_up_cases(quick: bool) -> list[dict]:
    meshes, t_end = ((2, 4), 3.0) if quick else ((4, 8, 16), 30.0)
    cases = [dict(element=el, elements=n, h=1e-3, t_end=t_end) for el in ELEMENTS for n in meshes]
    cases.append(dict(element="ancf24", elements=4 if quick else 32, h=1e-3, t_end=t_end))
    cases += [dict(element="ancf24", elements=meshes[-1] if quick else 8, h=h, t_end=t_end) for h in (2e-3, 5e-4)]
    return cases


def run_spin_up(case: dict) -> dict:
    su = example("spin_up")
    options = {"integration": "selective"} if case["element"] in LINEAR else {}
    r = su.spin_up(case["element"], case["elements"], case["h"], 4.0, case["t_end"], **options)
    return {**case, **options, "t": r.times.tolist(), "transverse": r.history["tip_y"].tolist(),
            "axial": r.history["tip_x"].tolist(), "wall_time_s": r.wall_time_s, "steps": r.stats["steps"]}


def spaghetti_cases(quick: bool) -> list[dict]:
    meshes, t_end = ((4,), 6.0) if quick else ((8, 16), 15.0)
    cases = [dict(element=el, elements=n, h=0.01, t_end=t_end) for el in ELEMENTS for n in meshes]
    return cases + [dict(element="crbf18", elements=meshes[-1], h=0.005, t_end=t_end)]


def run_spaghetti(case: dict) -> dict:
    """One flying-spaghetti run (hat profile, rho_inf = 1): end positions, energy and momenta after the load."""
    fs = example("flying_spaghetti")
    integration = "selective" if case["element"] in LINEAR else "full"
    out = fs.main(["--element", case["element"], "--elements", str(case["elements"]), "--h", str(case["h"]),
                   "--t-end", str(case["t_end"]), "--integration", integration,
                   "--out", str(Path("/tmp") / f"multibody_spaghetti_{case['element']}_{case['elements']}")])
    L_after = np.asarray(out["angular_momentum_after_load"])
    return {**case, "integration": integration, "a_end": out["a_end"].tolist(), "b_end": out["b_end"].tolist(),
            "energy_drift": out["energy_drift"], "wall_time_s": out["wall_time_s"],
            "momentum_error": float(abs(out["momentum_after_load"][-1, 0] / out["linear_impulse"][0] - 1)),
            "angular_momentum_error": float(abs(L_after[-1] / out["angular_impulse"] - 1))}


def run_checks() -> dict:
    """The tip-mass pendulum's stiff limit and the double pendulum's energy (examples' own measures)."""
    tm = example("tip_mass_pendulum").main(["--elements", "4", "--stiff", "--t-end", "1.0", "--h", "1e-3",
                                            "--out", str(Path("/tmp") / "multibody_tip_mass")])
    out = {"tip_mass": {"distance_m": tm["distance"], "energy_drift": tm["energy_drift"]}, "double_pendulum": []}
    dp = example("double_pendulum")
    for el in ("ancf24", "crbf18"):
        _, r = dp.double_pendulum(el, 8, 2e-3, 2.0)
        E = r.history["energy_total"]
        out["double_pendulum"].append({"element": el, "elements": 8, "energy_variation": float(
            np.ptp(E) / np.abs(r.history["energy_potential"]).max()), "wall_time_s": r.wall_time_s})
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", required=True, help="result file")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--quick", action="store_true", help="short runs on small meshes (pipeline check)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        raise SystemExit("--workers must be >= 1")
    t0 = time.perf_counter()
    cases = spin_up_cases(args.quick)
    with ProcessPoolExecutor(args.workers) as pool:
        spaghetti = pool.map(run_spaghetti, spaghetti_cases(args.quick))
        runs = list(pool.map(run_spin_up, cases))
        spaghetti = list(spaghetti)
    result = {"code_version": code_version(), "quick": args.quick, "spin_up": runs, "spaghetti": spaghetti,
              "checks": run_checks(), "wall_time_s": time.perf_counter() - t0}
    Path(args.json).write_text(json.dumps(result))
    print(f"wrote {args.json} ({len(runs)} spin-up runs, {result['wall_time_s']:.0f} s)")


if __name__ == "__main__":
    main()
