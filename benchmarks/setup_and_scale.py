"""Set-up time at 40 elements and the growth of time and memory per step up to 10,000 elements.

Part 1, set-up.  The wall time of ``pendulum_system(element, 40, 'thin')``
(``BeamModel`` + ``BeamSystem``: rules, Gram form, scatter, mass, gravity)
for ANCF24, CRBF18 and LINBEAM18: the first call of the process (cold
caches, numba already compiled) and the best of the next ``--repeats``
calls (``time.perf_counter``).

Part 2, scale.  A pendulum at 25, 100, 400, 1600 and 10,000 elements,
``--scene cable`` (default: the thin pendulum's material and section with
1 cm elements, so that the 10,000-element mesh is a 100 m cable and every
mesh has the same element shape) or ``--scene thin`` (the paper's 1 m
thin pendulum: ever shorter, stiffer elements, and more Newton iterations
per step, as the mesh is refined):

* set-up time (one call),
* time per generalized-alpha step (``--steps`` steps at h = 1 ms, best
  of ``--runs`` runs, ``DynamicResult.wall_time_s`` / steps), the Newton
  iterations per step and the time per Newton iteration,
* memory per element: ``tracemalloc``'s traced size of the model alone
  and of the model + system after construction (what stays allocated,
  divided by the element count), and the traced peak of one run of the
  steps (the integrator's working arrays), in separate runs from the
  timing (tracemalloc slows allocations down).  tracemalloc counts the
  Python and NumPy allocations, not numba's or LAPACK's workspaces.

plus the log-log slopes from the smallest to the largest mesh (issue 15's
target for the step: at most 1.1).

Run from the repository root::

    python -m benchmarks.setup_and_scale [--json FILE] [--quick] [--elements 25 100 400 1600 10000]

and ``python -m benchmarks.page.scale_page FILE`` writes docs/scale.md from the JSON file.
"""
from __future__ import annotations

import gc
import time
import tracemalloc

import numpy as np

from skfem_crbf.output.tables import markdown_table

from .kernels import common_arguments, emit as emit_section, write_json

SETUP_ELEMENTS = ("ancf24", "crbf18", "linbeam18")
SETUP_MESH = 40
SCALE_MESHES = (25, 100, 400, 1600, 10000)
STEP_H = 1e-3
SLOPE_TARGET = 1.1
CABLE_ELEMENT_LENGTH = 0.01


def build(element: str, n: int, scene: str = "thin"):
    from skfem_crbf.scenes.paper import PENDULUM, pendulum_system
    if scene == "cable":
        return pendulum_system(element, n, dict(PENDULUM["thin"], length=CABLE_ELEMENT_LENGTH * n))
    return pendulum_system(element, n, "thin")


def setup_times(element: str, n: int, repeats: int) -> dict:
    t0 = time.perf_counter()
    build(element, n)
    first = time.perf_counter() - t0
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        build(element, n)
        best = min(best, time.perf_counter() - t0)
    return {"first_ms": 1e3 * first, "best_ms": 1e3 * best}


def step_time(system, steps: int, runs: int) -> tuple:
    """Best time per step over ``runs`` runs, and the Newton iterations per step."""
    from skfem_crbf.solvers.dynamic import simulate
    best, its = np.inf, 0.0
    for _ in range(runs):
        res = simulate(system, steps * STEP_H, dt_out=steps * STEP_H, h=STEP_H)
        best = min(best, res.wall_time_s / res.stats["steps"])
        its = res.stats["newton_iterations"] / res.stats["steps"]
    return best, its


def clear_caches() -> None:
    """Empty the set-up caches, so that a model's shared arrays count in its memory."""
    from skfem_crbf.model.caches import clear_setup_caches
    clear_setup_caches()


def memory(element: str, n: int, steps: int, scene: str) -> dict:
    """Traced bytes of the model, of model + system, and the peak of one run above that (caches empty)."""
    from skfem_crbf.solvers.dynamic import simulate
    clear_caches()
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    system = build(element, n, scene)
    gc.collect()
    built = tracemalloc.get_traced_memory()[0] - base
    model_only = _model_bytes(system.model)
    tracemalloc.reset_peak()
    now = tracemalloc.get_traced_memory()[0]
    simulate(system, steps * STEP_H, dt_out=steps * STEP_H, h=STEP_H)
    peak = tracemalloc.get_traced_memory()[1] - now
    tracemalloc.stop()
    return {"model_B_per_el": model_only / n, "system_B_per_el": built / n, "run_peak_B_per_el": peak / n}


def _model_bytes(model) -> float:
    """Traced bytes of a new model like ``model`` (a new beam of the same geometry: no shared arrays)."""
    from skfem_crbf.kinematics.geometry import straight_beam
    from skfem_crbf.model.beam import BeamModel
    b = model.beam
    clear_caches()
    gc.collect()
    before = tracemalloc.get_traced_memory()[0]
    m = BeamModel(straight_beam(b.length, b.mesh.nelements, b.width, b.height), model.element,
                  model.material, model.model)
    gc.collect()
    size = tracemalloc.get_traced_memory()[0] - before
    del m
    return size


def emit(section: str, title: str, header, rows, align: str) -> None:
    emit_section(section, f"\n### {title}\n\n" + markdown_table(header, rows, align))


def slope(x, y) -> float:
    return float(np.log(y[-1] / y[0]) / np.log(x[-1] / x[0]))


def main(argv=None) -> dict:
    ap = common_arguments(__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=list(SCALE_MESHES))
    ap.add_argument("--element", default="ancf24", help="element of the scale part")
    ap.add_argument("--scene", default="cable", choices=("cable", "thin"), help="pendulum of the scale part")
    ap.add_argument("--repeats", type=int, default=30, help="timed set-up calls after the first (best of)")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    if args.quick:
        args.repeats, args.runs, args.elements = 10, 1, [25, 100, 400]
    from skfem_crbf.solvers.dynamic import simulate
    simulate(build(args.element, 5), 3 * STEP_H, dt_out=3 * STEP_H, h=STEP_H)  # numba compiles here

    setup = {el: setup_times(el, SETUP_MESH, args.repeats) for el in SETUP_ELEMENTS}
    rows = [[el, f"{s['first_ms']:.1f}", f"{s['best_ms']:.2f}"] for el, s in setup.items()]
    emit("setup", f"Set-up of pendulum_system(element, {SETUP_MESH}, 'thin') (ms)",
         ["element", "first call", f"best of {args.repeats}"], rows, "lrr")

    scale = []
    for n in args.elements:
        t0 = time.perf_counter()
        system = build(args.element, n, args.scene)
        t_setup = time.perf_counter() - t0
        t_step, its = step_time(system, args.steps, args.runs)
        del system
        mem = memory(args.element, n, args.steps, args.scene)
        scale.append({"elements": n, "setup_s": t_setup, "step_s": t_step, "newton_per_step": its,
                      "iteration_s": t_step / its, **mem})
        print(f"  n = {n}: set-up {t_setup:.3f} s, step {1e3 * t_step:.3f} ms, {its:.2f} iterations", flush=True)
    ns = [r["elements"] for r in scale]
    rows = [[r["elements"], f"{r['setup_s']:.4f}", f"{1e3 * r['step_s']:.3f}",
             f"{1e6 * r['step_s'] / r['elements']:.2f}", f"{r['newton_per_step']:.2f}",
             f"{1e3 * r['iteration_s']:.3f}", f"{r['model_B_per_el']:.0f}",
             f"{r['system_B_per_el']:.0f}", f"{r['run_peak_B_per_el']:.0f}"] for r in scale]
    emit("scale", f"Pendulum ({args.scene}) {args.element}, genalpha h = {STEP_H:g} s, {args.steps} steps "
         "(memory: tracemalloc, bytes per element)",
         ["elements", "set-up (s)", "step (ms)", "step per element (us)", "Newton its/step",
          "iteration (ms)", "model B/el", "model+system B/el", "run peak B/el"], rows, "rrrrrrrrr")
    slopes = {"setup_s": slope(ns, [r["setup_s"] for r in scale]),
              "step_s": slope(ns, [r["step_s"] for r in scale]),
              "iteration_s": slope(ns, [r["iteration_s"] for r in scale]),
              "system_B": slope(ns, [r["system_B_per_el"] * r["elements"] for r in scale])}
    emit("slopes", "Log-log slopes, first to last mesh", ["quantity", "slope", "target"],
         [["set-up time", f"{slopes['setup_s']:.3f}", ""],
          ["time per step", f"{slopes['step_s']:.3f}", f"<= {SLOPE_TARGET}"],
          ["time per Newton iteration", f"{slopes['iteration_s']:.3f}", ""],
          ["model+system memory", f"{slopes['system_B']:.3f}", ""]], "lrr")
    out = {"setup_40": setup, "scale": scale, "slopes": slopes, "element": args.element, "scene": args.scene,
           "steps": args.steps, "h": STEP_H, "slope_target": SLOPE_TARGET, "setup_mesh": SETUP_MESH}
    write_json(args.json, out)
    return out


if __name__ == "__main__":
    main()
