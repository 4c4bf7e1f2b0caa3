"""The paper's thin pendulum (section 7.2): one run, its history, its frames, and a rigid-bar check.

    python examples/pendulum.py [ELEMENT] [ELEMENTS] [T_END] [OUT]

Prints the tip position at a few times and the energy balance, writes
OUT/history.csv and OUT/frames.pvd (open in ParaView), and compares the
time to the first vertical crossing with the rigid bar's (a flexible
beam falls faster: its tip whips ahead).
"""
import argparse
from pathlib import Path

import numpy as np
from scipy.special import ellipk

from skfem_crbf import ELEMENTS, BeamModel, BeamSystem, FrameWriter, Material, gravity, simulate, straight_beam
from skfem_crbf.output.sensors import Energy, NodeDisplacement
from skfem_crbf.output.tables import write_csv

L, W, G = 1.0, 0.02, 9.81  # length and square section (m), gravity (m/s^2)
DT_OUT = 0.01


def rigid_quarter_swing() -> float:
    """Time for the rigid bar released horizontal to reach the vertical (s).

    A compound pendulum from 90 degrees: ``sqrt(k^2 / (g d)) K(1/2)`` with
    ``k^2 = L^2/3 + W^2/12`` about the pivot and ``d = L/2``.
    """
    return float(np.sqrt((L**2 / 3 + W**2 / 12) / (G * L / 2)) * ellipk(0.5))


def vertical_crossing(times: np.ndarray, x: np.ndarray) -> float | None:
    """First time the tip's x passes the pivot, linearly interpolated between samples (None if never)."""
    k = np.nonzero(x < 0)[0]
    if not k.size:
        return None
    k = k[0]
    return float(times[k - 1] + (times[k] - times[k - 1]) * x[k - 1] / (x[k - 1] - x[k]))


def main(argv=None) -> dict:
    """Run the pendulum; returns the tip crossing time, the rigid bar's, the energy balance and paths."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("element", nargs="?", default="crbf18", choices=list(ELEMENTS))
    parser.add_argument("elements", nargs="?", type=int, default=10)
    parser.add_argument("t_end", nargs="?", type=float, default=1.0, help="end time (s)")
    parser.add_argument("out", nargs="?", default="pendulum_out", help="output folder")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    beam = straight_beam(length=L, n_elements=args.elements, width=W, height=W)
    # ANCF24 and LINBEAM18 nodes carry no rotation parameters; the CRBF nodes use the rotation vector
    rotation = None if args.element in ("ancf24", "linbeam18") else "rotation_vector"
    model = BeamModel(beam, args.element, Material(E=2e7, nu=0.3, rho=7200.0), "gcm", rotation=rotation)
    system = BeamSystem(model, model.spherical_joint(0), loads=gravity(model, (0.0, -G, 0.0)))
    sensors = [NodeDisplacement(beam.nnodes - 1, "tip"), Energy()]

    with FrameWriter(out, model) as frames:
        def every_fifth_sample(t, row, q, v):
            if round(t / DT_OUT) % 5 == 0:
                frames.write(t, system.ancf(q))

        result = simulate(system, t_end=args.t_end, dt_out=DT_OUT, integrator="genalpha",
                          sensors=sensors, callback=every_fifth_sample)
    h = result.history
    csv = write_csv(out / "history.csv", [dict(t=t, tip_x=x, tip_y=y, energy_total=e) for t, x, y, e in
                                          zip(result.times, h["tip_x"], h["tip_y"], h["energy_total"])])

    print(f"{args.element} n={args.elements}: {result.stats['steps']} steps in {result.wall_time_s:.2f} s")
    tips = {}
    for t in (0.25, 0.5, 0.75, 1.0):
        if t <= args.t_end + 1e-9:
            k = int(round(t / DT_OUT))
            tips[t] = (L + h["tip_x"][k], h["tip_y"][k])
            print(f"t = {t:.2f} s: tip at ({tips[t][0]:+.4f}, {tips[t][1]:+.4f}) m")
    swing = float(np.ptp(h["energy_potential"]))
    drift = float(np.abs(h["energy_total"] - h["energy_total"][0]).max())
    print(f"energy balance: max |E - E0| = {drift:.3e} J of a gravitational swing of {swing:.3e} J")
    t_cross, rigid = vertical_crossing(result.times, L + h["tip_x"]), rigid_quarter_swing()
    if t_cross is not None:
        print(f"tip crosses the vertical at t = {t_cross:.4f} s (rigid bar: {rigid:.4f} s)")
    return dict(t_cross=t_cross, rigid=rigid, energy_drift=drift, energy_swing=swing, tips=tips,
                samples=len(result.times), history=csv, pvd=frames.pvd)


if __name__ == "__main__":
    main()
