"""The ``skfem-crbf`` command line."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .elements.registry import ELEMENTS, element_spec
from .solvers.dynamic import STEP_LIMIT
from .studies import cli_checks as checks


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", checks.DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, no usage dump, exit code 2
        raise _CliError(message)


class _CliError(Exception):
    pass


def _writable_dir(path: str) -> Path:
    if not str(path).strip():
        raise _CliError("the output folder must not be empty: give a folder name (use '.' for this one)")
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".skfem-crbf-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise _CliError(f"cannot write to output folder {path!r}: {exc.strerror or exc}") from None
    return p


def _public(d: dict) -> dict:
    return {k: v for k, v in d.items() if not k.startswith("_")}


def cmd_cantilever(args) -> int:
    from .scenes.paper import solve_cantilever
    options = {"rotation": args.rotation, "integration": args.integration}
    if args.axial_points is not None:
        options["axial_points"] = args.axial_points
    if args.section_points is not None:
        options["section_points"] = tuple(args.section_points)
    from .scenes.paper import CANTILEVER
    checks.check_beam(args.element, args.elements, args.axial_points, args.section_points)
    checks.warn_tiny_load(args.load, CANTILEVER)
    r = solve_cantilever(args.element, args.elements, args.load, args.model,
                         load_steps=args.load_steps, critical=True, branch=args.branch, **options)
    if args.vtk or args.png:
        from .output.vtk import write_beam_vtu
        if args.vtk:
            write_beam_vtu(args.vtk, r["_model"], r["_result"].e)
        if args.png:
            from .output.render import render_static_png
            render_static_png(args.png, r["_model"], r["_result"].e, field=args.field, warp=args.warp)
    if args.json:
        print(json.dumps(_public(r)))
    else:
        ux, uy, uz = r["tip_displacement"]
        print(f"{element_spec(args.element).display_name} {args.model.upper()} n={args.elements} P={args.load:g} N: "
              f"tip u = [{ux:.6e}, {uy:.9e}, {uz:.3e}] m, {r['newton_iterations']} Newton iterations, "
              f"{r['wall_time_s']:.3f} s")
        if r["branch"] == "buckled":
            print(f"  buckled branch (stable), past the critical load {r['critical_load_N']:.4g} N")
        elif not r["stable"]:
            print(f"  unstable equilibrium: {r['negative_eigenvalues']} negative eigenvalue(s) of the tangent; "
                  f"critical load {r['critical_load_N']:.4g} N, mode {r['buckling_mode']['label']}")
    return 0


def cmd_tables(args) -> int:
    from .studies.static_tables import run_static_tables, write_static_tables
    out = _writable_dir(args.out)
    rows = run_static_tables(args.tables, progress=_progress_printer(args.tables))
    paths = write_static_tables(rows, out)
    print(f"wrote {paths['csv']} and {paths['markdown']}")
    return 0


def _progress_printer(tables):
    from .studies.paper_data import static_cells
    from tqdm import tqdm
    bar = tqdm(total=sum(len(static_cells(t)) for t in tables), desc="cantilever cells",
               file=sys.stderr, leave=False)

    def step(row):
        bar.update(1)
        if bar.n == bar.total:
            bar.close()
    return step


def cmd_paper(args) -> int:
    from .studies.report import write_report
    out = _writable_dir(args.out)
    path = write_report(out, full=args.full)
    print(f"wrote {path}")
    return 0


def cmd_solid(args) -> int:
    from .solid import solid_cantilever
    if args.load_steps < 1 or args.intorder < 1:
        raise _CliError("--load-steps and --intorder must be positive integers")
    if not 1e-2 <= args.grading <= 1e2:  # beyond, the graded elements degenerate (zero Jacobian)
        raise _CliError(f"--grading must lie between 0.01 and 100 (element size ratio), got {args.grading:g}")
    checks.check_solid(args.mesh)
    r = solid_cantilever(args.load, mesh=tuple(args.mesh), grading=args.grading, load_steps=args.load_steps,
                         intorder=args.intorder, poisson=args.poisson)
    if args.json:
        print(json.dumps(r))
    else:
        print(f"solid cantilever P={args.load:g} N, mesh {args.mesh}: end-face centroid u = "
              f"{r['tip_displacement']} m ({r['wall_time_s']:.2f} s)")
    return 0


def _integrator_options(args) -> dict:
    """The chosen integrator's options from the command line (each integrator has its own)."""
    if args.integrator == "genalpha":
        out = {"h": args.h, "rho_inf": args.rho_inf}
        if getattr(args, "step_tol", None) is not None:  # the commands with --step-tol
            out["step_tol"] = args.step_tol
        if getattr(args, "numpy_step", False):
            out["compiled"] = False
        return out
    return {"rtol": args.rtol, "atol": args.atol}


def cmd_pendulum(args) -> int:
    from .output.record import record_run
    from .scenes.paper import paper_sensors, pendulum_system
    if args.frame_every < 1:
        raise _CliError("--frame-every must be a positive integer")
    if args.step_tol is not None and args.integrator != "genalpha":
        raise _CliError("--step-tol controls generalized-alpha's steps; adams has --rtol and --atol")
    fixed = args.integrator == "genalpha" and args.step_tol is None  # error-controlled steps choose their number
    samples = checks.check_steps(args.t_end, args.dt_out, args.h if fixed else None, args.max_steps)
    checks.check_beam(args.element, args.elements, samples=samples)
    out = _writable_dir(args.out)
    system = pendulum_system(args.element, args.elements, args.preset, args.gravity_axis, args.model,
                             args.rotation, integration=args.integration)
    name = element_spec(args.element).display_name
    summary = {"element": args.element, "elements": args.elements, "preset": args.preset,
               "gravity_axis": args.gravity_axis, "integration": args.integration}
    options = _integrator_options(args)
    if args.max_steps != STEP_LIMIT:
        options["step_limit"] = args.max_steps
    result, failure = record_run(system, out, args.t_end, args.dt_out, args.integrator, paper_sensors(system),
                                 options, args.frame_every, vtk=not args.no_vtk,
                                 gif=args.gif, png=args.png, field=args.field, progress=not args.quiet,
                                 summary=summary, title=name)
    if failure is not None:
        t = float(result.times[-1]) if result.times.size else 0.0
        print(f"skfem-crbf: error: {failure}; results up to t = {t:.4g} s are in {out}", file=sys.stderr)
        return 1
    print(f"{name} n={args.elements} {args.preset} pendulum, {args.integrator}: "
          f"{result.stats['steps']} steps, {result.wall_time_s:.2f} s; wrote {out / 'history.csv'}")
    return 0


def cmd_run(args) -> int:
    from .scenes.scene_file import load_scene, run_scene
    scene = load_scene(args.scene)
    if args.t_end is not None:
        if not args.t_end > 0:
            raise _CliError(f"--t-end must be > 0, got {args.t_end!r}")
        scene.t_end = float(args.t_end)
    checks.check_steps(scene.t_end, scene.dt_out, scene.options.get("h") if scene.integrator == "genalpha" else None,
                       args.max_steps, names=("simulation.t_end", "simulation.dt_out", "simulation.options.h"),
                       fix="choose a larger dt_out or h, a shorter t_end or raise --max-steps")
    if args.max_steps != STEP_LIMIT:
        scene.options["step_limit"] = args.max_steps
    out = _writable_dir(args.out)
    result, failure = run_scene(scene, out, progress=not args.quiet, frame_every=args.frame_every,
                                vtk=not args.no_vtk)
    if failure is not None:
        t = float(result.times[-1]) if result.times.size else 0.0
        print(f"skfem-crbf: error: {failure}; results up to t = {t:.4g} s are in {out}", file=sys.stderr)
        return 1
    print(f"{scene.title}: {result.stats['steps']} steps, {result.wall_time_s:.2f} s; wrote {out / 'history.csv'}")
    return 0


def _counts(spec: list[str] | None):
    """``--counts ancf24=1,5,25 crbf12=5,95`` -> {element: [n, ...]}."""
    if not spec:
        return None
    out = {}
    for item in spec:
        name, _, ns = item.partition("=")
        if name not in ELEMENTS or not ns:
            raise _CliError(f"--counts takes ELEMENT=N1,N2,... with ELEMENT in {', '.join(ELEMENTS)}; got {item!r}")
        try:
            out[name] = [int(n) for n in ns.split(",")]
        except ValueError:
            raise _CliError(f"--counts: element counts must be integers, got {ns!r}") from None
        if min(out[name]) < 1:
            raise _CliError("--counts: element counts must be positive")
        for n in out[name]:
            checks.check_beam(name, n)
    return out


def cmd_convergence(args) -> int:
    from .studies.dynamics import convergence_study
    counts = _counts(args.counts)
    # the cases' output interval and step
    checks.check_steps(args.t_end, 0.01, 2e-3, STEP_LIMIT, ("--t-end", "0.01 s", "2 ms"), "choose a shorter --t-end")
    out = _writable_dir(args.out)
    from .kinematics.checks import check_real
    from .solvers.step_control import STEP_TOL_RANGE
    for tol in args.step_tols:  # before any case runs
        check_real(tol, "--step-tol", *STEP_TOL_RANGE)
    rows = convergence_study(out, args.preset, counts, tuple(args.integrators), args.t_end,
                             step_tols=tuple(args.step_tols))
    worst = max((r for r in rows if r["completed"]), key=lambda r: r["nrmse_tip_x"], default=None)
    print(f"wrote {out / f'convergence_{args.preset}.csv'} ({len(rows)} cases) and charts"
          + (f"; largest tip-X NRMSE {worst['nrmse_tip_x']:.3g} ({worst['element']} n={worst['elements']})"
             if worst else ""))
    return 0


def cmd_cpu_times(args) -> int:
    from .studies.dynamics import cpu_time_study
    for n in args.elements:
        if n < 1:
            raise _CliError(f"--elements: element counts must be integers >= 1, got {n}")
        for el in ELEMENTS:
            checks.check_beam(el, n)
    out = _writable_dir(args.out)
    cpu_time_study(out, tuple(args.presets), tuple(args.elements), args.integrator)
    print(f"wrote {out / 'cpu_times.md'}, {out / 'cpu_times.csv'} and charts")
    return 0


def cmd_stability(args) -> int:
    from .studies.stability import run_stability_study
    out = _writable_dir(args.out)
    run_stability_study(out, tuple(args.parts), args.quick)
    print(f"wrote the stability study (CSV and PNG) into {out}")
    return 0


def cmd_advise(args) -> int:
    from .studies.advisor import advise
    chart = None
    if args.chart:
        chart = Path(args.chart)
        _writable_dir(str(chart.parent if str(chart.parent) else "."))
    adv = advise(args.scene, args.quantity, args.tol, verify=args.verify, cache_dir=args.cache, chart=chart,
                 integration=args.integration, t_end=args.t_end)
    if args.json:
        print(json.dumps(adv.as_dict()))
        return 0

    def mesh(c):  # several members: the count of each
        return " + ".join(map(str, c["mesh"])) if len(c.get("mesh") or ()) > 1 else str(c["elements"])
    unit = "relative error" if args.scene.startswith("cantilever") else "NRMSE"
    print(f"{args.scene}, {args.quantity} within {args.tol:g} ({unit}):")
    print(f"  use {element_spec(adv.element).display_name} with {mesh(adv.candidates[0])} elements, "
          f"{adv.integration} integration ({adv.integrator}): predicted error {adv.predicted_error:.2e}, "
          f"predicted time {adv.predicted_time_s:.2f} s")
    if adv.runner_up:
        r = adv.runner_up
        print(f"  runner-up: {element_spec(r['element']).display_name} with {mesh(r)} elements, "
              f"{r['integration']} integration: {r['predicted_error']:.2e}, {r['predicted_time_s']:.2f} s")
    skipped = {}  # scene files: what could not run it (other skips are the pruning's, in --json)
    for s in adv.skipped:
        if s["reason"].startswith(("cannot run", "a probe run")):
            skipped.setdefault((s["element"], s["reason"]), []).append(s["integration"])
    for (el, why), options in skipped.items():
        print(f"  skipped {element_spec(el).display_name} ({', '.join(options)}): {why}")
    print(f"  probes took {adv.probe_time_s:.1f} s" + (f"; chart {chart}" if chart else ""))
    if adv.verified_error is not None:
        print(f"  verified against fine {element_spec(adv.reference).display_name}: error "
              f"{adv.verified_error:.2e} in {adv.verified_time_s:.2f} s")
    return 0


def cmd_sweep(args) -> int:
    from .studies.sweep import run_sweep
    try:
        cases = checks.read_cases(args.cases)
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    for i, c in enumerate(cases):
        try:
            samples = checks.check_steps(c["t_end"], c["dt_out"], c["options"].get("h", 2e-3)
                                         if c["integrator"] == "genalpha" else None, STEP_LIMIT,
                                         ("t_end", "dt_out", "options.h"), "choose a larger dt_out or h, or a "
                                         "shorter t_end")
            checks.check_beam(c["element"], c["elements"], samples=samples)
        except ValueError as exc:
            raise ValueError(f"{args.cases}: case {i + 1}: {exc}") from None
    out = _writable_dir(args.out)
    results = run_sweep(cases, out, workers=args.workers, timed=args.timed, dask=args.dask)
    done = sum(r["completed"] for r in results)
    print(f"{len(results)} cases ({done} completed) in {out}"
          + (" (timed: one case at a time, no two timed runs share a core)" if args.timed else ""))
    return 0


COMMANDS = {"cantilever": cmd_cantilever, "tables": cmd_tables, "paper": cmd_paper, "pendulum": cmd_pendulum,
            "convergence": cmd_convergence, "cpu-times": cmd_cpu_times, "stability": cmd_stability,
            "advise": cmd_advise, "run": cmd_run, "sweep": cmd_sweep, "solid-cantilever": cmd_solid}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser: options in :mod:`skfem_crbf.studies.cli_parser`, commands here."""
    from .studies.cli_parser import build_parser as arguments
    return arguments(_Parser, COMMANDS)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"skfem-crbf: warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings
    with warnings.catch_warnings():  # restores showwarning: the one-line form is for this command only
        warnings.showwarning = _one_line_warning
        return _run(argv)


def _run(argv) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            raise _CliError(f"choose a command: {', '.join(COMMANDS)} (skfem-crbf COMMAND --help)")
        return args.func(args)
    except SystemExit as exc:  # --help and --version print and end here
        return exc.code if isinstance(exc.code, int) else 0
    except MemoryError as exc:  # beyond the up-front estimates
        print(f"skfem-crbf: error: out of memory ({str(exc).splitlines()[0] if str(exc) else 'MemoryError'}); "
              "use a smaller mesh or fewer quadrature points", file=sys.stderr)
        return 1
    except _CliError as exc:
        print(f"skfem-crbf: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("skfem-crbf: interrupted; finished results are on disk", file=sys.stderr)
        return 130
    except (ValueError, OSError, RuntimeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"skfem-crbf: error: {msg}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
