"""Spin-up of a flexible beam on a hub (Simo & Vu-Quoc 1986, Part II), given by its section properties.

    python examples/spin_up.py [--element E] [--elements N] [--h H] [--step-tol TOL] [--omega W] [--t-end T]
                               [--out DIR]

L = 10 m, EA = 2.8e7 N, GA = 1e7 N, EI = GJ = 1.4e4 N m^2, rho A = 1.2 kg/m,
rho I = 6e-4 kg m, no gravity.  The root section is clamped to a hub turning
by ``theta(t) = (w/T)(t^2/2 + (T/2pi)^2 (cos(2 pi t/T) - 1))`` up to T = 15 s
and ``w (t - T/2)`` after (``SpinUp``).  Writes DIR/history.csv with
``t, tip_transverse, tip_axial``: the tip displacement in the hub frame
(e1 = (cos theta, sin theta, 0), e2 = (-sin theta, cos theta, 0)), every
0.01 s, and prints its extremes.

The continuum section (``continuum_section``) is a square 0.0775 m with E =
4.67 GPa, nu = 0 and k = 2 GA / EA = 0.714 on the ECM, which gives EA, GA, EI
and rho A, rho I exactly for every element (no Poisson ratio, so that the
rigid CRBF sections meet EA too); its torsion is 0.71 GJ (irrelevant in this planar motion).
CRBF elements use Euler angles: the rotation about the hub axis is their
last angle, which grows without a singularity (a rotation vector would meet
its own at 2 pi, long before the 90 rad this run turns).
"""
import argparse
from pathlib import Path

import numpy as np

from skfem_crbf import BeamSection, BeamSystem, beam_model_from_section, simulate
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.forces.time_functions import SpinUp
from skfem_crbf.model.motion import RigidRotation
from skfem_crbf.output.sensors import RotatingFrameDisplacement
from skfem_crbf.output.tables import write_csv

SECTION = BeamSection(EA=2.8e7, GA=1e7, EIy=1.4e4, EIz=1.4e4, GJ=1.4e4, rhoA=1.2, rhoIy=6e-4, rhoIz=6e-4)
L, T_SPIN = 10.0, 15.0


def spin_up(element: str = "ancf24", elements: int = 8, h: float = 1e-3, omega: float = 4.0,
            t_end: float = 30.0, dt_out: float = 0.01, progress: bool = False, integration: str = "full",
            compiled: bool | None = None, **options):
    """Run the spin-up; returns the :class:`~skfem_crbf.solvers.dynamic.DynamicResult`.

    ``compiled``: the integrator's compiled step (None: where the scene allows it); ``options`` go to the
    integrator (for example ``turn_matrix=False``).
    """
    rotation = {"rotation": "euler_xyz"} if ELEMENTS[element].has_rotation else {}
    m = beam_model_from_section(SECTION, L, elements, element, "ecm", integration=integration, **rotation)
    angle = SpinUp(T_SPIN, omega)
    names = [n for n in ("r", "r_y", "r_z", "theta") if any(x.startswith(n + "^") for x in m.layout.names(0))]
    hub = RigidRotation(m, 0, (0.0, 0.0, 1.0), angle, names=names)  # the clamp: position and section, not r_x
    system = BeamSystem(m, motions=[hub])
    tip = RotatingFrameDisplacement(elements, angle, (0.0, 0.0, 1.0), name="tip")
    return simulate(system, t_end, dt_out, sensors=[tip], h=h, rho_inf=0.9, progress=progress,
                    rotation_warning=False, compiled=compiled, **options)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--element", default="ancf24", choices=list(ELEMENTS), help="element type (default ancf24)")
    ap.add_argument("--elements", type=int, default=8, help="number of elements (default 8)")
    ap.add_argument("--h", type=float, default=1e-3, help="time step in s (default 1e-3)")
    ap.add_argument("--step-tol", type=float, default=None,
                    help="error-controlled steps instead: local position error per step below STEP_TOL x 10 m "
                         "(--h the first step; default: none, fixed steps)")
    ap.add_argument("--omega", type=float, default=4.0, help="final hub speed in rad/s (default 4; AeroBeams uses 6)")
    ap.add_argument("--t-end", type=float, default=30.0, help="end time in s (default 30)")
    ap.add_argument("--integration", default="full", choices=["full", "selective"],
                    help="integration option (default full; the linear elements need selective)")
    ap.add_argument("--out", default="spin_up", help="output folder (default spin_up)")
    args = ap.parse_args(argv)
    control = {} if args.step_tol is None else {"step_tol": args.step_tol}
    r = spin_up(args.element, args.elements, args.h, args.omega, args.t_end, progress=True,
                integration=args.integration, **control)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{"t": t, "tip_transverse": v, "tip_axial": u}
            for t, u, v in zip(r.times, r.history["tip_x"], r.history["tip_y"])]
    write_csv(out / "history.csv", rows, ["t", "tip_transverse", "tip_axial"])
    v = r.history["tip_y"]
    steps = f"step_tol = {args.step_tol:g} ({r.stats['steps']} steps)" if args.step_tol else f"h = {args.h:g} s"
    print(f"{args.element} x {args.elements}, {steps}, w = {args.omega:g} rad/s: tip transverse "
          f"displacement in the hub frame from {v.min():.4f} to {v.max():.4f} m "
          f"(at t = {r.times[np.argmin(v)]:.2f} s and {r.times[np.argmax(v)]:.2f} s); {r.wall_time_s:.1f} s wall")
    print(f"wrote {out / 'history.csv'}")
    return {"result": r, "times": r.times, "transverse": v, "axial": r.history["tip_x"]}


if __name__ == "__main__":
    main()
