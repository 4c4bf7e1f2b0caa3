"""Per-step cost of the multibody machinery (issue 13's speed line), printed, not tested.

    python -m benchmarks.multibody_speed [--repeat 3]

Times, best of ``--repeat``:

* the thin pendulum (8 ANCF24, 1 ms steps, 2 s) through the public API of
  any version of the package (so that the same script, run on an older
  checkout with ``PYTHONPATH=<checkout>``, measures what the load protocol,
  the sensors and the monitors added per step);
* the spin-up (examples/spin_up.py: 8 ANCF24, 1 ms, a prescribed hub
  rotation, 30 s), with this version only.

It prints milliseconds per step and per Newton iteration (the spin-up has
more iterations per step than the pendulum: the hub drives it).
"""
from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import skfem_crbf


def thin_pendulum(repeat: int) -> dict:
    from skfem_crbf.solvers.dynamic import simulate
    try:
        from skfem_crbf.scenes.paper import pendulum_system
    except ImportError:  # versions before the layered package (e.g. d16f249, issue 13's base)
        from skfem_crbf.scenes import pendulum_system
    best = None
    for _ in range(repeat):
        s = pendulum_system("ancf24", 8, "thin")
        t = time.perf_counter()
        r = simulate(s, 2.0, 0.01, h=1e-3)
        wall = time.perf_counter() - t
        best = wall if best is None else min(best, wall)
    return {"wall_s": best, "steps": r.stats["steps"], "iterations": r.stats["newton_iterations"]}


def spin_up(repeat: int) -> dict | None:
    path = Path(__file__).resolve().parents[1] / "examples" / "spin_up.py"
    try:
        spec = importlib.util.spec_from_file_location("spin_up_example", path)
        su = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(su)
    except (ImportError, AttributeError, FileNotFoundError):  # an older package: no multibody scene
        return None
    best = None
    for _ in range(repeat):
        r = su.spin_up("ancf24", 8, 1e-3, 4.0, 30.0)
        best = r if best is None or r.wall_time_s < best.wall_time_s else best
    return {"wall_s": best.wall_time_s, "steps": best.stats["steps"], "iterations": best.stats["newton_iterations"]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per scene, best kept (default 3)")
    args = ap.parse_args(argv)
    print(f"skfem_crbf from {Path(skfem_crbf.__file__).parent}")
    for name, res in (("thin pendulum, 8 ANCF24, 1 ms, 2 s", thin_pendulum(args.repeat)),
                      ("spin-up, 8 ANCF24, 1 ms, 30 s", spin_up(args.repeat))):
        if res is None:
            print(f"{name}: not available in this version")
            continue
        print(f"{name}: {res['wall_s']:.2f} s, {res['steps']} steps, {res['iterations']} Newton iterations: "
              f"{1e3 * res['wall_s'] / res['steps']:.3f} ms per step, "
              f"{1e3 * res['wall_s'] / res['iterations']:.3f} ms per iteration")


if __name__ == "__main__":
    main()
