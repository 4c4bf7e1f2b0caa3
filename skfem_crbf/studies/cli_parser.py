"""The arguments of the ``skfem-crbf`` command line: every option with its help text and default.

The commands themselves are in :mod:`skfem_crbf.cli`, which passes its
parser class (one-line errors) and the command functions to
:func:`build_parser`.
"""
from __future__ import annotations

import argparse

from ..elements.registry import ELEMENTS
from ..forces.integration import INTEGRATIONS
from ..forces.material import MODELS
from ..kinematics.rotations import ROTATIONS
from ..output.fields import FIELDS
from ..solvers.dynamic import INTEGRATORS, STEP_LIMIT
from .cli_checks import cases_help, positive_int


#: ``pendulum --elements``: ANCF24 on the thin pendulum within 1 % NRMSE of tip X (the advisor: 14)
PENDULUM_ELEMENTS = 15


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("skfem-crbf")
    except PackageNotFoundError:  # pragma: no cover - run from a source tree without installing
        return "(version unknown: the package is not installed)"


def _beam_options(c, model: str | None) -> None:
    c.add_argument("--element", choices=list(ELEMENTS), default="ancf24", help="element type")
    c.add_argument("--model", choices=list(MODELS), default=model, help="elastic model: gcm (Eq. 25) or ecm "
                   "(Eq. 26)" + ("" if model else " (default: the preset's, gcm)"))
    c.add_argument("--rotation", choices=list(ROTATIONS), default=None,
                   help="rotation parameters of CRBF nodes (default: the element's, euler_xyz)")
    c.add_argument("--integration", choices=list(INTEGRATIONS), default="full",
                   help="full: the paper's rules; selective: locking-free")


def build_parser(parser_class, commands: dict) -> argparse.ArgumentParser:
    """The ``skfem-crbf`` parser of ``parser_class``; ``commands`` maps each command name to its function."""
    p = parser_class(prog="skfem-crbf", description="Spatial ANCF and ANCF/CRBF beam elements "
                "(Kulkarni & Shabana) on scikit-fem.")
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = p.add_subparsers(dest="command", parser_class=parser_class, metavar="COMMAND")

    c = sub.add_parser("cantilever", help="the paper's static cantilever (section 7.1)")
    _beam_options(c, "gcm")
    c.add_argument("--elements", type=int, default=10, help="number of elements")
    c.add_argument("--load", type=float, default=6.25e4, help="tip load in N along -y")
    c.add_argument("--load-steps", type=int, default=None, help="initial load increments (default: 1)")
    c.add_argument("--axial-points", type=int, default=None,
                   help="Gauss points along each element (default: 5 for ANCF24, 3 for LINBEAM18)")
    c.add_argument("--section-points", type=int, nargs=2, default=None, metavar=("NY", "NZ"),
                   help="Gauss points over the cross-section (default: 3 3)")
    c.add_argument("--branch", choices=["primary", "buckled"], default="primary",
                   help="past a critical load: the primary (unstable) or the buckled equilibrium")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--vtk", default=None, metavar="FILE.vtu", help="write the deformed beam (default: none)")
    c.add_argument("--png", default=None, metavar="FILE.png", help="render the deformed beam (default: none)")
    c.add_argument("--field", choices=list(FIELDS), default="eps_xx", help="field to colour the render with")
    c.add_argument("--warp", type=float, default=1.0, help="displacement magnification of the render")
    c.set_defaults(func=commands["cantilever"])

    t = sub.add_parser("tables", help="Tables 2-5 beside the paper's values")
    t.add_argument("--out", required=True, help="output folder (CSV and Markdown)")
    t.add_argument("--tables", nargs="+", choices=["table2", "table3", "table4", "table5"],
                   default=["table2", "table3", "table4", "table5"], help="which tables")
    t.set_defaults(func=commands["tables"])

    r = sub.add_parser("paper", help="reproduce the paper's results into a report")
    r.add_argument("--out", required=True, help="output folder of the report")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="a few minutes on 2 cores (the default)")
    g.add_argument("--full", action="store_true", help="the whole study")
    r.set_defaults(func=commands["paper"])

    d = sub.add_parser("pendulum", help="the paper's pendulum under gravity (sections 7.2-7.3)")
    _beam_options(d, None)
    d.add_argument("--elements", type=int, default=PENDULUM_ELEMENTS,
                   help="number of elements (default: %(default)s, a round count just above the 14 ANCF24 "
                   "elements that `skfem-crbf advise --scene pendulum-thin --tol 0.01` finds for 1 %% NRMSE of "
                   "tip X with full rules)")
    d.add_argument("--preset", choices=["thin", "thick"], default="thin", help="the paper's beam")
    d.add_argument("--integrator", choices=list(INTEGRATORS), default="genalpha", help="time integrator")
    d.add_argument("--t-end", type=float, default=2.0, help="end time (s)")
    d.add_argument("--dt-out", type=float, default=0.01, help="output interval (s)")
    d.add_argument("--gravity-axis", choices=["y", "z"], default="y", help="gravity along minus this axis")
    d.add_argument("--h", type=float, default=2e-3, help="generalized-alpha step (s)")
    d.add_argument("--rho-inf", type=float, default=0.8, help="generalized-alpha spectral radius")
    d.add_argument("--step-tol", type=float, default=None,
                   help="generalized-alpha error-controlled steps: local position error per step below "
                        "STEP_TOL * beam length, --h the first step (default: none, fixed steps of --h)")
    d.add_argument("--numpy-step", action="store_true",
                   help="generalized-alpha steps on the NumPy reference path instead of the compiled step")
    d.add_argument("--rtol", type=float, default=1e-6, help="Adams relative tolerance")
    d.add_argument("--atol", type=float, default=1e-8, help="Adams absolute tolerance")
    d.add_argument("--max-steps", type=positive_int, default=STEP_LIMIT,
                   help="refuse (or stop) a run of more integration steps or output samples")
    d.add_argument("--out", required=True, help="output folder (history.csv, summary.json, frames.pvd)")
    d.add_argument("--no-vtk", action="store_true", help="do not write VTK frames")
    d.add_argument("--frame-every", type=int, default=5, help="write every n-th sample as a frame")
    d.add_argument("--gif", action="store_true", help="render pendulum.gif of the frames")
    d.add_argument("--png", action="store_true", help="render pendulum.png of the last state")
    d.add_argument("--field", choices=list(FIELDS), default="eps_xx", help="field to colour renders with")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=commands["pendulum"])

    v = sub.add_parser("convergence", help="pendulum convergence against ANCF24 (Figs. 4-17)")
    v.add_argument("--preset", choices=["thin", "thick"], default="thin", help="the paper's beam")
    v.add_argument("--counts", nargs="+", default=None, metavar="ELEMENT=N1,N2",
                   help="meshes per element (default: the paper's ranges)")
    v.add_argument("--integrators", nargs="+", choices=list(INTEGRATORS), default=["genalpha"],
                   help="time integrators")
    v.add_argument("--step-tol", dest="step_tols", nargs="+", type=float, default=[], metavar="STEP_TOL",
                   help="also run generalized-alpha with error-controlled steps at each tolerance (one more "
                        "series per tolerance in the CSV and the charts)")
    v.add_argument("--t-end", type=float, default=2.0, help="end time (s)")
    v.add_argument("--out", required=True, help="output folder (CSV, charts, cached cases)")
    v.set_defaults(func=commands["convergence"])

    u = sub.add_parser("cpu-times", help="Tables 6-7: time of the 2 s pendulum, ours next to the paper's")
    u.add_argument("--presets", nargs="+", choices=["thick", "thin"], default=["thick", "thin"], help="beams")
    u.add_argument("--elements", nargs="+", type=int, default=[1, 5, 15, 25, 35, 45, 55], help="meshes")
    u.add_argument("--integrator", choices=list(INTEGRATORS), default="genalpha", help="time integrator")
    u.add_argument("--out", required=True, help="output folder (Markdown, CSV, charts)")
    u.set_defaults(func=commands["cpu-times"])

    b = sub.add_parser("stability", help="where methods fail: -Z pendulum, stable steps, drift, locking")
    b.add_argument("--out", required=True, help="output folder (CSV and PNG)")
    b.add_argument("--parts", nargs="+", choices=["a", "b", "c", "d"], default=["a", "b", "c", "d"],
                   help="which parts of the study")
    b.add_argument("--quick", action="store_true", help="coarser meshes and shorter runs")
    b.set_defaults(func=commands["stability"])

    a = sub.add_parser("advise", help="recommend element, mesh, integration option and integrator for a tolerance")
    a.add_argument("--scene", required=True, help="cantilever-small, cantilever-large, pendulum-thin, "
                   "pendulum-thick, a scene file of `skfem-crbf run` (docs/multibody.md) or a JSON file of "
                   "pendulum parameters (one object: E, nu, rho, length, width, height, model)")
    a.add_argument("--quantity", default="tip", help="the quantity to get right: tip or strain for the named "
                   "scenes; for a scene file a sensor column (tip_y) or a sensor's prefix (tip: all its columns)")
    a.add_argument("--tol", type=float, default=0.01, help="target error, in (0, 1)")
    a.add_argument("--integration", choices=[*INTEGRATIONS, "both"], default="both",
                   help="integration options to consider: full (the paper's rules), selective (locking-free) "
                   "or both")
    a.add_argument("--verify", action="store_true", help="run the recommendation against a fine ANCF24")
    a.add_argument("--cache", default=None, help="folder for the probe runs, reused when given again "
                   "(default: a temporary folder)")
    a.add_argument("--chart", default=None, metavar="FILE.png",
                   help="speed-against-accuracy chart of the probes (default: none)")
    a.add_argument("--t-end", type=float, default=None, help="scene files: end time in s of every probe and "
                   "of the advice (default: the scene's; the advice holds for that horizon)")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.set_defaults(func=commands["advise"])

    r = sub.add_parser("run", help="run a scene file (JSON: beams, bodies, joints, loads, motions, sensors; "
                       "docs/multibody.md)")
    r.add_argument("scene", help="the scene file, e.g. examples/scenes/double_pendulum.json")
    r.add_argument("--out", required=True, help="output folder (history.csv, summary.json, frames.pvd)")
    r.add_argument("--t-end", type=float, default=None, help="end time in s (default: the scene's)")
    r.add_argument("--max-steps", type=positive_int, default=STEP_LIMIT,
                   help="refuse (or stop) a run of more integration steps or output samples")
    r.add_argument("--no-vtk", action="store_true", help="do not write VTK frames")
    r.add_argument("--frame-every", type=positive_int, default=5, help="write every n-th sample as a frame")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=commands["run"])

    w = sub.add_parser("sweep", help="run a list of pendulum cases (resumable; local processes or Dask)")
    w.add_argument("--cases", required=True, help=cases_help())
    w.add_argument("--out", required=True, help="result folder: one file per finished case")
    w.add_argument("--workers", type=positive_int, default=2, help="local worker processes")
    w.add_argument("--timed", action="store_true", help="one case at a time (comparable wall times)")
    w.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, or 'local' (default: local processes)")
    w.set_defaults(func=commands["sweep"])

    s = sub.add_parser("solid-cantilever", help="3D solid cross-check (scikit-fem quadratic hexahedra)")
    s.add_argument("--load", type=float, default=6.25e4, help="tip load in N along -y")
    s.add_argument("--mesh", type=int, nargs=3, default=[16, 4, 2], metavar=("NX", "NY", "NZ"),
                   help="hexahedra along x, y, z")
    s.add_argument("--grading", type=float, default=4.0,
                   help="element size ratio free end / clamp (the docs' study uses 4)")
    s.add_argument("--load-steps", type=int, default=5, help="load increments of the nonlinear solve")
    s.add_argument("--intorder", type=int, default=4, help="scikit-fem integration order")
    s.add_argument("--poisson", type=float, default=0.3, help="Poisson ratio")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=commands["solid-cantilever"])
    return p
