"""The thin pendulum with a rigid tip sphere (mass = the beam's mass, radius 5 cm), from a scene file.

    python examples/tip_mass_pendulum.py [--element E] [--elements N] [--h H] [--t-end T] [--stiff] [--out DIR]

Builds the scene of ``examples/scenes/tip_mass_pendulum.json`` (the same
file ``skfem-crbf run`` takes) with the options changed, runs it into DIR
(history.csv with columns t, tip_x, tip_y, tip_z, sphere_x, ..., energies;
summary.json; frames.pvd with the sphere as a second block) and compares
the tip with a rigid compound pendulum (rod plus sphere).  ``--stiff``
makes the beam 10^5 times stiffer: then the two must agree.
"""
import argparse
import json
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from skfem_crbf.scenes.scene_file import load_scene, run_scene

SCENE = Path(__file__).resolve().parent / "scenes" / "tip_mass_pendulum.json"


def rigid_tip(times, L, h, m_beam, m_body, radius, g=9.81):
    """Tip (x, y) of the rigid rod with a sphere at its end, pinned at 0 and released horizontal.

    ``I_O theta'' = -g (m L / 2 + M L) cos(theta)`` with
    ``I_O = m (L^2 / 3 + h^2 / 12) + M (L^2 + 2 R^2 / 5)``.
    """
    I_O = m_beam * (L**2 / 3 + h**2 / 12) + m_body * (L**2 + 0.4 * radius**2)
    arm = g * (m_beam * L / 2 + m_body * L)
    sol = solve_ivp(lambda t, y: [y[1], -arm * np.cos(y[0]) / I_O], (0.0, float(times[-1])), [0.0, 0.0],
                    t_eval=times, rtol=1e-11, atol=1e-12)
    return L * np.cos(sol.y[0]), L * np.sin(sol.y[0])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--element", default="ancf24", help="element type (default ancf24)")
    ap.add_argument("--elements", type=int, default=16, help="number of elements (default 16)")
    ap.add_argument("--h", type=float, default=2e-3, help="time step in s (default 2e-3)")
    ap.add_argument("--t-end", type=float, default=2.0, help="end time in s (default 2)")
    ap.add_argument("--stiff", action="store_true", help="E x 1e5: the rigid-body limit")
    ap.add_argument("--out", default="tip_mass_pendulum", help="output folder (default tip_mass_pendulum)")
    args = ap.parse_args(argv)

    data = json.loads(SCENE.read_text())
    beam = data["beam"]
    beam.update(element=args.element, elements=args.elements)
    if beam["element"] in ("crbf18", "crbf14", "crbf12"):
        beam["rotation"] = "rotation_vector"  # the swing passes any Euler-angle singularity
    if args.stiff:
        beam["material"]["E"] *= 1e5
    data["simulation"].update(t_end=args.t_end)
    data["simulation"]["options"]["h"] = args.h
    scene = load_scene(data)
    result, failure = run_scene(scene, args.out, progress=False)
    if failure:
        raise SystemExit(f"run stopped: {failure}")

    body = data["bodies"][0]
    m_beam = beam["material"]["rho"] * beam["width"] * beam["height"] * beam["length"]
    x, y = rigid_tip(result.times, beam["length"], beam["width"], m_beam, body["mass"], body["sphere_radius"])
    dist = np.hypot(result.history["tip_x"] - x, result.history["tip_y"] - y)
    energy = result.history["energy_total"]
    drift = float(np.ptp(energy) / np.abs(result.history["energy_potential"]).max())
    print(f"{args.element} x {args.elements}, h = {args.h:g} s: largest distance of the tip from the rigid "
          f"pendulum's {dist.max():.3e} m; energy drift {drift:.2e} of the largest potential energy")
    print(f"wrote {Path(args.out) / 'history.csv'}, summary.json, frames.pvd")
    return {"distance": float(dist.max()), "energy_drift": drift, "result": result}


if __name__ == "__main__":
    main()
