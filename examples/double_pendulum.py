"""A flexible double pendulum: two thick-pendulum beams, pinned to the ground and hinged to each other.

    python examples/double_pendulum.py [--element E] [--elements N] [--h H] [--t-end T] [--out DIR]

Each member is the paper's thick pendulum (L = 2 m, 0.1 x 0.1 m, E = 2 MPa,
nu = 0, rho = 5400 kg/m^3, ECM), both along +X at the start, released from
rest under gravity 9.81 m/s^2 along -Y.  The ground pin fixes the first
node's position; the joint between the members is eliminated
(``skfem_crbf.kinematics.joints``): the members share the joint node's
position (a spherical joint, which acts as a hinge about Z in this planar
motion) or, for CRBF elements with Euler angles, also the first two
angles (a true revolute joint about the section's z axis).  ``N`` elements
per member.  Writes DIR/history.csv (columns t, a_x, a_y, a_z: the joint,
b_x, b_y, b_z: the free end, and the energies) and prints the energy balance.
"""
import argparse
from pathlib import Path

import numpy as np

from skfem_crbf import BeamModel, BeamSystem, Material, gravity, simulate
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.kinematics.geometry import join_beams, straight_beam
from skfem_crbf.kinematics.joints import Joint
from skfem_crbf.output.sensors import Energy, NodePosition
from skfem_crbf.output.tables import write_csv

L, W, MATERIAL = 2.0, 0.1, Material(2e6, 0.0, 5400.0)


def double_pendulum(element: str = "ancf24", elements: int = 8, h: float = 2e-3, t_end: float = 2.0,
                    rho_inf: float = 1.0, progress: bool = False, compiled: bool | None = None):
    """Build and run the scene; returns ``(system, result)``.

    ``compiled``: the integrator's compiled step (None: where the scene allows it).
    """
    beam = join_beams(straight_beam(L, elements, W, W), straight_beam(L, elements, W, W, origin=(L, 0.0, 0.0)))
    (_, joint_a), (joint_b, tip) = beam.members
    crbf = ELEMENTS[element].has_rotation
    options = {"rotation": "euler_xyz"} if crbf else {}
    if element in ("linbeam18", "crbf12"):
        options["integration"] = "selective"  # the linear elements lock in bending with full integration
    m = BeamModel(beam, element, MATERIAL, "ecm", joints=[Joint("revolute" if crbf else "spherical", joint_a,
                                                                 joint_b)], **options)
    system = BeamSystem(m, m.spherical_joint(0), loads=gravity(m, (0.0, -9.81, 0.0)))
    result = simulate(system, t_end, 0.01, sensors=[NodePosition(joint_a, "a"), NodePosition(tip, "b"), Energy()],
                      h=h, rho_inf=rho_inf, progress=progress, rotation_warning=False, compiled=compiled)
    return system, result


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--element", default="ancf24", choices=list(ELEMENTS), help="element type (default ancf24)")
    ap.add_argument("--elements", type=int, default=8, help="elements per member (default 8)")
    ap.add_argument("--h", type=float, default=2e-3, help="time step in s (default 2e-3)")
    ap.add_argument("--t-end", type=float, default=2.0, help="end time in s (default 2)")
    ap.add_argument("--out", default="double_pendulum", help="output folder (default double_pendulum)")
    args = ap.parse_args(argv)
    system, r = double_pendulum(args.element, args.elements, args.h, args.t_end, progress=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    columns = ["t"] + list(r.history)
    write_csv(out / "history.csv", [dict(t=t, **{k: v[i] for k, v in r.history.items()})
                                    for i, t in enumerate(r.times)], columns)
    E = r.history["energy_total"]
    scale = np.abs(r.history["energy_potential"]).max()
    print(f"{args.element} x {args.elements} per member, h = {args.h:g} s: free end at "
          f"({r.history['b_x'][-1]:.4f}, {r.history['b_y'][-1]:.4f}) m at t = {r.times[-1]:g} s; total energy "
          f"varies by {np.ptp(E) / scale:.2e} of the largest potential energy; {r.wall_time_s:.1f} s wall")
    print(f"wrote {out / 'history.csv'}")
    return {"result": r, "energy_variation": float(np.ptp(E) / scale)}


if __name__ == "__main__":
    main()
