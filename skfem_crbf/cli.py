"""The ``skfem-crbf`` command line."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .elements.registry import ELEMENTS, element_spec
from .solvers.dynamic import INTEGRATORS
from .forces.integration import INTEGRATIONS
from .forces.material import MODELS
from .output.fields import FIELDS
from .kinematics.rotations import ROTATIONS


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump, exit code 2
        raise _CliError(message)


class _CliError(Exception):
    pass


def _writable_dir(path: str) -> Path:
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
        return {"h": args.h, "rho_inf": args.rho_inf}
    return {"rtol": args.rtol, "atol": args.atol}


def cmd_pendulum(args) -> int:
    from .output.record import record_run
    from .scenes.paper import paper_sensors, pendulum_system
    out = _writable_dir(args.out)
    if args.frame_every < 1:
        raise _CliError("--frame-every must be a positive integer")
    system = pendulum_system(args.element, args.elements, args.preset, args.gravity_axis, args.model,
                             args.rotation, integration=args.integration)
    name = element_spec(args.element).display_name
    summary = {"element": args.element, "elements": args.elements, "preset": args.preset,
               "gravity_axis": args.gravity_axis, "integration": args.integration}
    result, failure = record_run(system, out, args.t_end, args.dt_out, args.integrator, paper_sensors(system),
                                 _integrator_options(args), args.frame_every, vtk=not args.no_vtk,
                                 gif=args.gif, png=args.png, field=args.field, progress=not args.quiet,
                                 summary=summary, title=name)
    if failure is not None:
        t = float(result.times[-1]) if result.times.size else 0.0
        print(f"skfem-crbf: error: {failure}; results up to t = {t:.4g} s are in {out}", file=sys.stderr)
        return 1
    print(f"{name} n={args.elements} {args.preset} pendulum, {args.integrator}: "
          f"{result.stats['steps']} steps, {result.wall_time_s:.2f} s; wrote {out / 'history.csv'}")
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
    return out


def cmd_convergence(args) -> int:
    from .studies.dynamics import convergence_study
    out = _writable_dir(args.out)
    rows = convergence_study(out, args.preset, _counts(args.counts), tuple(args.integrators), args.t_end)
    worst = max((r for r in rows if r["completed"]), key=lambda r: r["nrmse_tip_x"], default=None)
    print(f"wrote {out / f'convergence_{args.preset}.csv'} ({len(rows)} cases) and charts"
          + (f"; largest tip-X NRMSE {worst['nrmse_tip_x']:.3g} ({worst['element']} n={worst['elements']})"
             if worst else ""))
    return 0


def cmd_cpu_times(args) -> int:
    from .studies.dynamics import cpu_time_study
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
    adv = advise(args.scene, args.quantity, args.tol, verify=args.verify, cache_dir=args.cache, chart=chart)
    if args.json:
        print(json.dumps(adv.as_dict()))
        return 0
    unit = "relative error" if args.scene.startswith("cantilever") else "NRMSE"
    print(f"{args.scene}, {args.quantity} within {args.tol:g} ({unit}):")
    print(f"  use {element_spec(adv.element).display_name} with {adv.elements} elements ({adv.integrator}): predicted "
          f"error {adv.predicted_error:.2e}, predicted time {adv.predicted_time_s:.2f} s")
    if adv.runner_up:
        r = adv.runner_up
        print(f"  runner-up: {element_spec(r['element']).display_name} with {r['elements']} elements: "
              f"{r['predicted_error']:.2e}, {r['predicted_time_s']:.2f} s")
    print(f"  probes took {adv.probe_time_s:.1f} s" + (f"; chart {chart}" if chart else ""))
    if adv.verified_error is not None:
        print(f"  verified against fine ANCF24: error {adv.verified_error:.2e} in {adv.verified_time_s:.2f} s")
    return 0


def cmd_sweep(args) -> int:
    from .studies.sweep import run_sweep
    from .studies.cases import DEFAULTS
    try:
        cases = json.loads(Path(args.cases).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise _CliError(f"cannot read cases file {args.cases!r}: {exc}") from None
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise _CliError(f"{args.cases}: expected a JSON list of case objects with keys from {sorted(DEFAULTS)}")
    out = _writable_dir(args.out)
    results = run_sweep(cases, out, workers=args.workers, timed=args.timed, dask=args.dask)
    done = sum(r["completed"] for r in results)
    print(f"{len(results)} cases ({done} completed) in {out}"
          + (" (timed: one case at a time, no two timed runs share a core)" if args.timed else ""))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="skfem-crbf", description="Spatial ANCF and ANCF/CRBF beam elements "
                "(Kulkarni & Shabana) on scikit-fem.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    c = sub.add_parser("cantilever", help="the paper's static cantilever (section 7.1)")
    c.add_argument("--element", choices=list(ELEMENTS), default="ancf24")
    c.add_argument("--elements", type=int, default=10)
    c.add_argument("--load", type=float, default=6.25e4, help="tip load in N along -y (default 62500)")
    c.add_argument("--model", choices=list(MODELS), default="gcm")
    c.add_argument("--load-steps", type=int, default=None, help="initial load increments")
    c.add_argument("--axial-points", type=int, default=None)
    c.add_argument("--section-points", type=int, nargs=2, default=None, metavar=("NY", "NZ"))
    c.add_argument("--rotation", choices=list(ROTATIONS), default=None,
                   help="rotation parameters of CRBF nodes (default: the element's, euler_xyz)")
    c.add_argument("--integration", choices=list(INTEGRATIONS), default="full",
                   help="full: the paper's rules; selective: locking-free (default: full)")
    c.add_argument("--branch", choices=["primary", "buckled"], default="primary",
                   help="past a critical load: the primary (unstable) or the buckled equilibrium (default: primary)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--vtk", default=None, metavar="FILE.vtu", help="write the deformed beam")
    c.add_argument("--png", default=None, metavar="FILE.png", help="render the deformed beam")
    c.add_argument("--field", choices=list(FIELDS), default="eps_xx", help="field to colour the render with")
    c.add_argument("--warp", type=float, default=1.0, help="displacement magnification of the render")
    c.set_defaults(func=cmd_cantilever)

    t = sub.add_parser("tables", help="Tables 2-5 beside the paper's values")
    t.add_argument("--out", required=True)
    t.add_argument("--tables", nargs="+", choices=["table2", "table3", "table4", "table5"],
                   default=["table2", "table3", "table4", "table5"])
    t.set_defaults(func=cmd_tables)

    r = sub.add_parser("paper", help="reproduce the paper's results into a report")
    r.add_argument("--out", required=True)
    g = r.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="a few minutes on 2 cores (default)")
    g.add_argument("--full", action="store_true", help="the whole study")
    r.set_defaults(func=cmd_paper)

    d = sub.add_parser("pendulum", help="the paper's pendulum under gravity (sections 7.2-7.3)")
    d.add_argument("--element", choices=list(ELEMENTS), default="ancf24")
    d.add_argument("--elements", type=int, default=5)
    d.add_argument("--preset", choices=["thin", "thick"], default="thin")
    d.add_argument("--integrator", choices=list(INTEGRATORS), default="genalpha")
    d.add_argument("--t-end", type=float, default=2.0)
    d.add_argument("--dt-out", type=float, default=0.01, help="output interval (s)")
    d.add_argument("--gravity-axis", choices=["y", "z"], default="y")
    d.add_argument("--model", choices=list(MODELS), default=None, help="elastic model (preset's default)")
    d.add_argument("--rotation", choices=list(ROTATIONS), default=None,
                   help="rotation parameters of CRBF nodes (default: the element's, euler_xyz)")
    d.add_argument("--integration", choices=list(INTEGRATIONS), default="full",
                   help="full: the paper's rules; selective: locking-free (default: full)")
    d.add_argument("--h", type=float, default=2e-3, help="generalized-alpha step (s)")
    d.add_argument("--rho-inf", type=float, default=0.8, help="generalized-alpha spectral radius")
    d.add_argument("--rtol", type=float, default=1e-6, help="Adams relative tolerance")
    d.add_argument("--atol", type=float, default=1e-8, help="Adams absolute tolerance")
    d.add_argument("--out", required=True, help="output folder (history.csv, summary.json, frames.pvd)")
    d.add_argument("--no-vtk", action="store_true", help="do not write VTK frames")
    d.add_argument("--frame-every", type=int, default=5, help="write every n-th sample as a frame")
    d.add_argument("--gif", action="store_true", help="render pendulum.gif of the frames")
    d.add_argument("--png", action="store_true", help="render pendulum.png of the last state")
    d.add_argument("--field", choices=list(FIELDS), default="eps_xx", help="field to colour renders with")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=cmd_pendulum)

    v = sub.add_parser("convergence", help="pendulum convergence against ANCF24 (Figs. 4-17)")
    v.add_argument("--preset", choices=["thin", "thick"], default="thin")
    v.add_argument("--counts", nargs="+", default=None, metavar="ELEMENT=N1,N2",
                   help="meshes per element (default: the paper's ranges)")
    v.add_argument("--integrators", nargs="+", choices=list(INTEGRATORS), default=["genalpha"])
    v.add_argument("--t-end", type=float, default=2.0)
    v.add_argument("--out", required=True)
    v.set_defaults(func=cmd_convergence)

    u = sub.add_parser("cpu-times", help="Tables 6-7: time of the 2 s pendulum, ours next to the paper's")
    u.add_argument("--presets", nargs="+", choices=["thick", "thin"], default=["thick", "thin"])
    u.add_argument("--elements", nargs="+", type=int, default=[1, 5, 15, 25, 35, 45, 55])
    u.add_argument("--integrator", choices=list(INTEGRATORS), default="genalpha")
    u.add_argument("--out", required=True)
    u.set_defaults(func=cmd_cpu_times)

    b = sub.add_parser("stability", help="where methods fail: -Z pendulum, stable steps, drift, locking")
    b.add_argument("--out", required=True)
    b.add_argument("--parts", nargs="+", choices=["a", "b", "c", "d"], default=["a", "b", "c", "d"])
    b.add_argument("--quick", action="store_true", help="coarser meshes and shorter runs")
    b.set_defaults(func=cmd_stability)

    a = sub.add_parser("advise", help="recommend element, mesh and integrator for a tolerance")
    a.add_argument("--scene", required=True,
                   help="cantilever-small, cantilever-large, pendulum-thin, pendulum-thick or a JSON scene file")
    a.add_argument("--quantity", choices=["tip", "strain"], default="tip")
    a.add_argument("--tol", type=float, default=0.01)
    a.add_argument("--verify", action="store_true", help="run the recommendation against a fine ANCF24")
    a.add_argument("--cache", default=None, help="folder for the probe runs (reused when given again)")
    a.add_argument("--chart", default=None, metavar="FILE.png", help="speed-against-accuracy chart of the probes")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_advise)

    w = sub.add_parser("sweep", help="run a list of pendulum cases (resumable; local processes or Dask)")
    w.add_argument("--cases", required=True, help="JSON list of case objects")
    w.add_argument("--out", required=True, help="result folder: one file per finished case")
    w.add_argument("--workers", type=int, default=2)
    w.add_argument("--timed", action="store_true", help="one case at a time (comparable wall times)")
    w.add_argument("--dask", default=None, metavar="ADDRESS", help="Dask scheduler address, or 'local'")
    w.set_defaults(func=cmd_sweep)

    s = sub.add_parser("solid-cantilever", help="3D solid cross-check (scikit-fem quadratic hexahedra)")
    s.add_argument("--load", type=float, default=6.25e4)
    s.add_argument("--mesh", type=int, nargs=3, default=[16, 4, 2], metavar=("NX", "NY", "NZ"))
    s.add_argument("--grading", type=float, default=4.0,
                   help="element size ratio free end / clamp (the docs' study uses 4)")
    s.add_argument("--load-steps", type=int, default=5)
    s.add_argument("--intorder", type=int, default=4)
    s.add_argument("--poisson", type=float, default=0.3)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_solid)
    return p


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
            parser.print_help()
            return 2
        return args.func(args)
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
