"""Convergence study of the 3D solid cross-check against the beam values.

Solves the clamped block (:func:`skfem_crbf.solid.solid_cantilever`) on a
family of meshes refined by the same factor in all three directions, for
the small load (linear elasticity) and the large load (St. Venant-Kirchhoff,
Newton with load steps), extrapolates the end-face centroid deflection by
Richardson, and compares it with the analytic value (Eq. 27), the paper's
commercial beam values and our ANCF24 ECM beam with 40 elements.

Run as ``python -m skfem_crbf.studies.solid_study --out DIR``; writes
``DIR/solid_convergence.csv`` (rewritten after every solve, so an
interrupted run keeps the finished ones) and ``DIR/solid_convergence.md``.
A last table repeats the middle mesh with Poisson's ratio 0 beside the beam
with nu = 0, which isolates the Poisson effects (docs/solid.md).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..kinematics.geometry import straight_beam
from ..forces.loads import point_load
from ..forces.material import Material
from ..model.beam import BeamModel
from ..solvers.static import solve_static

from ..output.tables import markdown_table, write_csv
from ..scenes.paper import (ANALYTIC_SMALL_TIP, CANTILEVER, COMMERCIAL_TIP, LARGE_LOAD, SMALL_LOAD,
                            solve_cantilever)
from ..solid import solid_cantilever
from ..solid.geometry import check_grading
from .static_tables import richardson_limit

#: Three meshes, each twice as fine as the last in x, y and z.
DEFAULT_MESHES = ((8, 2, 1), (16, 4, 2), (32, 8, 4))
#: Element size ratio free end / clamp along x: the stress concentration at
#: the clamped face converges faster with small elements there (docs/solid.md).
DEFAULT_GRADING = 4.0
#: ANCF24 ECM elements of the beam reference (the issue's acceptance value).
BEAM_ELEMENTS = 40
#: Acceptance of issue 5: the solid limit within 0.5 % of the target value.
TOLERANCE = 5e-3
COLUMNS = ["load_N", "kind", "label", "mesh", "dofs", "uy_m", "ux_m", "rel_diff_target",
           "newton_iterations", "wall_time_s"]


def _check_meshes(meshes) -> list[tuple[int, int, int]]:
    """At least three meshes, each a uniform refinement of the first."""
    meshes = [tuple(int(n) for n in m) for m in meshes]
    if len(meshes) < 3 or any(len(m) != 3 or min(m) < 1 for m in meshes):
        raise ValueError(f"need at least three meshes of three element counts >= 1, got {meshes}")
    base = meshes[0]
    for m in meshes[1:]:
        if len({a / b for a, b in zip(m, base)}) != 1 or m[0] <= base[0]:
            raise ValueError(f"mesh {m} is not a uniform refinement of {base} (Richardson needs "
                             "the same refinement factor in x, y and z)")
        base = m
    return meshes


def linear_beam_theory(load: float, shear_factor: float = 5 / 6) -> dict:
    """Tip deflections of linear beam theory for the paper's cantilever (m, along -y).

    Returns ``euler_bernoulli`` = ``-P L^3 / (3 E I)`` and ``timoshenko`` =
    that plus ``-P L / (k G A)``, the shear term with the shear correction
    factor ``k`` that the ECM beams use (``I = H W^3 / 12``, ``A = W H``,
    W = 0.5 m along the load).
    """
    E, nu, L, W, H = (CANTILEVER[k] for k in ("E", "nu", "length", "width", "height"))
    G = Material(E, nu).mu
    bending = -load * L**3 / (3 * E * H * W**3 / 12)
    return {"euler_bernoulli": bending, "timoshenko": bending - load * L / (shear_factor * G * W * H)}


def beam_tip_deflection(load: float, poisson: float, elements: int = BEAM_ELEMENTS) -> float:
    """Tip u_y of the ANCF24 ECM cantilever with Poisson's ratio ``poisson``.

    :func:`~skfem_crbf.scenes.paper.solve_cantilever` fixes the paper's nu = 0.3;
    the Poisson check needs the beam with other values.
    """
    E, L, W, H = (CANTILEVER[k] for k in ("E", "length", "width", "height"))
    beam = straight_beam(L, elements, W, H)
    model = BeamModel(beam, "ancf24", Material(E, poisson), "ecm")
    tip = beam.nnodes - 1
    result = solve_static(model, point_load(model, tip, (0.0, -load, 0.0)),
                          model.clamp(lambda x: np.isclose(x[0], 0.0)), load_steps=1 if load <= 1e6 else 4)
    return float(model.node_position(result.e, tip)[1] - beam.X[tip, 1])


def poisson_check(loads, mesh, grading: float, poissons=(0.3, 0.0)) -> list[dict]:
    """Solid against the ANCF24 ECM beam for several Poisson's ratios on one mesh.

    Returns rows ``load_N, poisson, mesh, solid_uy_m, beam_uy_m, rel_diff``.
    """
    rows = []
    for load in loads:
        for nu in poissons:
            solid = solid_cantilever(load, mesh, grading=grading, poisson=nu)["tip_displacement"][1]
            beam = beam_tip_deflection(load, nu)
            rows.append(dict(load_N=load, poisson=nu, mesh="x".join(map(str, mesh)), solid_uy_m=solid,
                             beam_uy_m=beam, rel_diff=solid / beam - 1.0))
    return rows


def _target(load: float, beam_uy: float) -> tuple[str, float]:
    # small load: the analytic value; large load: our converged ANCF24 ECM beam
    if load == SMALL_LOAD:
        return "analytic Eq. 27", ANALYTIC_SMALL_TIP
    return f"ANCF24 ECM {BEAM_ELEMENTS} el.", beam_uy


def _row(load, kind, label, uy, target, mesh="", dofs="", ux="", iters="", wall=""):
    return dict(load_N=load, kind=kind, label=label, mesh=mesh, dofs=dofs, uy_m=uy, ux_m=ux,
                rel_diff_target=uy / target - 1.0, newton_iterations=iters, wall_time_s=wall)


def run_solid_study(out_dir, meshes=DEFAULT_MESHES, grading: float = DEFAULT_GRADING,
                    loads=(SMALL_LOAD, LARGE_LOAD), progress: bool = True) -> dict:
    """Solve the solid on ``meshes`` for each load and write CSV + markdown.

    Parameters
    ----------
    out_dir
        Output folder (created if missing).
    meshes
        At least three ``(nx, ny, nz)``, each a uniform refinement of the
        previous one (same factor in all directions).
    grading
        Element size ratio free end / clamp along x.
    loads
        Tip loads in N; each must be ``SMALL_LOAD`` or ``LARGE_LOAD`` (the
        loads with published reference values).
    progress
        Show a progress bar on stderr.

    Returns
    -------
    dict
        ``rows`` (the CSV rows), ``summary`` (per load: ``limit``,
        ``order``, ``target``, ``target_label``, ``rel_diff``, ``passed``),
        ``csv`` and ``markdown`` paths and ``wall_time_s``.
    """
    meshes = _check_meshes(meshes)
    check_grading(grading)  # before any solve
    loads = [float(p) for p in loads]
    if not loads or any(p not in COMMERCIAL_TIP for p in loads):
        raise ValueError(f"loads must be among {sorted(COMMERCIAL_TIP)} (the paper's), got {loads}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = out / "solid_convergence.csv", out / "solid_convergence.md"
    t0 = time.perf_counter()
    rows, summary = [], {}
    with tqdm(total=len(loads) * (len(meshes) + 2), desc="solid cross-check", file=sys.stderr,
              disable=not progress) as bar:
        for load in loads:
            beam = solve_cantilever("ancf24", BEAM_ELEMENTS, load, "ecm")
            bar.update(1)
            label, target = _target(load, beam["tip_displacement"][1])
            solids = []
            for mesh in meshes:
                r = solid_cantilever(load, mesh, grading=grading)
                solids.append(r)
                rows.append(_row(load, "solid", "solid " + ("SVK Newton" if r["nonlinear"] else "linear"),
                                 r["tip_displacement"][1], target, "x".join(map(str, mesh)), r["dofs"],
                                 r["tip_displacement"][0], r["newton_iterations"], round(r["wall_time_s"], 3)))
                write_csv(csv_path, rows, COLUMNS)
                bar.update(1)
            limit, order = richardson_limit([m[0] for m in meshes], [r["tip_displacement"][1] for r in solids])
            rows.append(_row(load, "richardson", f"Richardson (order {order:.2f})", limit, target))
            rows.append(_row(load, "beam", f"ANCF24 ECM {BEAM_ELEMENTS} el. (ours)",
                             beam["tip_displacement"][1], target, ux=beam["tip_displacement"][0],
                             iters=beam["newton_iterations"], wall=round(beam["wall_time_s"], 3)))
            rows.append(_row(load, "commercial", "commercial beam (paper)", COMMERCIAL_TIP[load], target))
            if load == SMALL_LOAD:
                rows.append(_row(load, "analytic", "analytic Eq. 27 (paper)", ANALYTIC_SMALL_TIP, target))
                theory = linear_beam_theory(load)
                rows.append(_row(load, "theory", "Euler-Bernoulli P L^3/(3EI)", theory["euler_bernoulli"], target))
                rows.append(_row(load, "theory", "Timoshenko beam, k = 5/6", theory["timoshenko"], target))
            rel = limit / target - 1.0
            summary[load] = dict(limit=limit, order=order, target=target, target_label=label,
                                 rel_diff=rel, finest_rel_diff=solids[-1]["tip_displacement"][1] / target - 1,
                                 passed=abs(rel) <= TOLERANCE)
            write_csv(csv_path, rows, COLUMNS)
        # the middle mesh: converged enough to show the trend, fast enough to solve twice more
        poisson = poisson_check(loads, meshes[1], grading)
        bar.update(len(loads))
    wall = time.perf_counter() - t0
    md_path.write_text(solid_markdown(rows, summary, meshes, grading, wall, poisson))
    return dict(rows=rows, summary=summary, poisson=poisson, csv=csv_path, markdown=md_path,
                wall_time_s=wall)


def _fmt(value, spec):
    return "" if value == "" else format(value, spec)


def solid_markdown(rows: list[dict], summary: dict, meshes, grading: float, wall_time_s: float,
                   poisson: list[dict] = ()) -> str:
    """Markdown tables of a :func:`run_solid_study` result."""
    args = " ".join("x".join(map(str, m)) for m in meshes)
    lines = [f"Generated by `python -m skfem_crbf.studies.solid_study --out DIR --meshes {args} "
             f"--grading {grading:g}` in {wall_time_s:.0f} s. End-face centroid (L, 0, 0) "
             "deflection u_y; the relative difference is to the target value of each load.", ""]
    for load, s in summary.items():
        regime = "linear elasticity" if load == SMALL_LOAD else "St. Venant-Kirchhoff, Newton with load steps"
        cells = [(r["label"], r["mesh"], r["dofs"], f"{r['uy_m']:.6e}", _fmt(r["ux_m"], ".4e"),
                  f"{100 * r['rel_diff_target']:+.3f} %", r["newton_iterations"],
                  _fmt(r["wall_time_s"], ".2f")) for r in rows if r["load_N"] == load]
        lines += [f"#### P = {load:g} N ({regime}); target: {s['target_label']}", "",
                  markdown_table(["source", "mesh", "DOFs", "u_y (m)", "u_x (m)", "vs target", "Newton it.",
                                  "wall time (s)"], cells, "llrrrrrr")]
        verdict = "met" if s["passed"] else "NOT met"
        lines += ["", f"Acceptance: Richardson limit {s['limit']:.6e} m is {100 * s['rel_diff']:+.3f} % "
                  f"from the target (finest mesh {100 * s['finest_rel_diff']:+.3f} %); "
                  f"tolerance {100 * TOLERANCE:.1f} %: **{verdict}**.", ""]
    if poisson:
        cells = [(f"{r['load_N']:g}", f"{r['poisson']:g}", f"{r['solid_uy_m']:.6e}",
                  f"{r['beam_uy_m']:.6e}", f"{100 * r['rel_diff']:+.3f} %") for r in poisson]
        lines += [f"#### Poisson's ratio check: solid ({poisson[0]['mesh']}) against ANCF24 ECM "
                  f"{BEAM_ELEMENTS} el. with the same nu", "",
                  markdown_table(["P (N)", "nu", "solid u_y (m)", "beam u_y (m)", "solid / beam - 1"],
                                 cells, "rrrrr"), ""]
    return "\n".join(lines)


def _mesh_arg(text: str) -> tuple[int, int, int]:
    try:
        m = tuple(int(v) for v in text.lower().split("x"))
    except ValueError:
        m = ()
    if len(m) != 3 or min(m) < 1:
        raise argparse.ArgumentTypeError(f"mesh must look like 16x4x2, got {text!r}")
    return m


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and exit code 2, no usage dump
        self.exit(2, f"solid_study: error: {message}\n")


def main(argv=None) -> int:
    """Command line: ``python -m skfem_crbf.studies.solid_study --out DIR``."""
    p = _Parser(prog="python -m skfem_crbf.studies.solid_study",
                                description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--meshes", type=_mesh_arg, nargs="+", default=list(DEFAULT_MESHES),
                   metavar="NXxNYxNZ", help="at least three uniformly refined meshes "
                   "(default: 8x2x1 16x4x2 32x8x4)")
    p.add_argument("--grading", type=float, default=DEFAULT_GRADING,
                   help=f"element size ratio free end / clamp (default {DEFAULT_GRADING:g})")
    args = p.parse_args(argv)
    try:
        result = run_solid_study(args.out, args.meshes, args.grading)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"solid_study: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"solid_study: interrupted; finished solves are in {args.out}", file=sys.stderr)
        return 130
    print(Path(result["markdown"]).read_text())
    print(f"wrote {result['csv']} and {result['markdown']}")
    return 0 if all(s["passed"] for s in result["summary"].values()) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
