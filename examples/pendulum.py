"""The paper's thin pendulum (section 7.2): one run, its history, its frames, and a rigid-bar check.

    python examples/pendulum.py [ELEMENT] [ELEMENTS] [T_END] [OUT]

Prints the tip position at a few times and the energy balance, writes
OUT/history.csv and OUT/frames.pvd (open in ParaView), and compares the
time to the first vertical crossing with the rigid bar's (a flexible
beam falls faster: its tip whips ahead).
"""
import csv
import sys
from pathlib import Path

import numpy as np
from scipy.special import ellipk

from skfem_crbf import BeamModel, Material, straight_beam
from skfem_crbf.output import FrameWriter
from skfem_crbf.solvers.dynamic import simulate
from skfem_crbf.model.system import BeamSystem

element = sys.argv[1] if len(sys.argv) > 1 else "crbf18"
n = int(sys.argv[2]) if len(sys.argv) > 2 else 10
t_end = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
out = Path(sys.argv[4] if len(sys.argv) > 4 else "pendulum_out")
out.mkdir(parents=True, exist_ok=True)

L, W, g = 1.0, 0.02, 9.81
beam = straight_beam(length=L, n_elements=n, width=W, height=W)
rotation = "euler_xyz" if element in ("ancf24", "linbeam18") else "rotation_vector"
model = BeamModel(beam, element, Material(E=2e7, nu=0.3, rho=7200.0), "gcm", rotation=rotation)
system = BeamSystem(model, model.spherical_joint(0), gravity=(0.0, -g, 0.0))

with FrameWriter(out, model) as frames, open(out / "history.csv", "w", newline="") as fh:
    writer = csv.writer(fh)
    writer.writerow(["t", "tip_x", "tip_y", "energy_total"])

    def sample(t, row, q, v):
        writer.writerow([t, row["tip_x"], row["tip_y"], row["energy_total"]])
        if round(t / 0.01) % 5 == 0:
            frames.write(t, system.ancf(q))

    result = simulate(system, t_end=t_end, dt_out=0.01, integrator="genalpha", callback=sample)

h = result.history
print(f"{element} n={n}: {result.stats['steps']} steps in {result.wall_time_s:.2f} s")
for t in (0.25, 0.5, 0.75, 1.0):
    if t <= t_end + 1e-9:
        k = int(round(t / 0.01))
        print(f"t = {t:.2f} s: tip at ({L + h['tip_x'][k]:+.4f}, {h['tip_y'][k]:+.4f}) m")
swing = np.ptp(h["energy_gravity"])
print(f"energy balance: max |E - E0| = {np.abs(h['energy_total'] - h['energy_total'][0]).max():.3e} J "
      f"of a gravitational swing of {swing:.3e} J")
x = L + h["tip_x"]
k = np.nonzero(x < 0)[0]
if k.size:
    k = k[0]
    t_cross = result.times[k - 1] + (result.times[k] - result.times[k - 1]) * x[k - 1] / (x[k - 1] - x[k])
    rigid = np.sqrt((L**2 / 3 + W**2 / 12) / (g * L / 2)) * ellipk(0.5)
    print(f"tip crosses the vertical at t = {t_cross:.4f} s (rigid bar: {rigid:.4f} s)")
