"""The flying spaghetti: a free beam thrown by a force and a moment at one end (Simo & Vu-Quoc 1988, planar).

    python examples/flying_spaghetti.py [--element E] [--elements N] [--h H] [--profile hat|step]
                                        [--t-end T] [--integration full|selective] [--out DIR]

L = 10 from A = (6, 0, 0) to B = (0, 8, 0), EA = GA = 1e4, EI = 500,
rho A = 1, rho I = 10, no gravity and no supports.  At A a dead force
(8, 0, 0) p(t) and a dead moment (0, 0, -80) p(t): ``--profile hat``
(default) p = t / 2.5 up to 2.5 s and back to 0 at 5 s, ``--profile step``
p = 1 up to 2.5 s and 0 after.  Generalized-alpha with rho_inf = 1 (no
numerical damping) over 0-15 s.  Writes DIR/history.csv with
``t, a_x, a_y, a_z, b_x, b_y, b_z`` (the positions of A and B, m) every
0.01 s and prints the end positions, the energy drift after the load is
off and the momenta against the impulses of the load.

The section (``SECTION``, mapped by ``continuum_section``): a square of
side sqrt(12 EI / EA) = 0.775 m with E = 1.67e4, nu = 0 and k = 2 GA / EA = 2
on the ECM, which gives EA, GA, EIy = EIz and rho A exactly for every element
(a Poisson ratio would stiffen the rigid CRBF sections axially, 1.75 EA with
the nu = -0.58 that k = 5/6 implies); the rotary
inertias rho Iy = rho Iz = 10 (200 times the homogeneous square's 0.05)
are set by the section mass rule.  GJ = 500 is given but not matched (the
linear section field twists with k G (Iy + Iz) = 1000); torsion and the
out-of-plane bending stay unloaded in this planar motion.  The section's
z axis is the global z (``NORMAL``), so the CRBF elements' in-plane
rotation is their last Euler angle: the tumbling beam turns by several
revolutions without meeting the Euler singularity, which a rotation
vector would at 2 pi.

The CRBF elements' sections are rigid, as in Simo & Vu-Quoc's beam;
ANCF24 and LINBEAM18 sections deform (0.1-1 % stretch under the
centrifugal load of the 200-fold rotary inertia).  The nodal moment's
generalized forces exert exactly its torque on any section
(``NodalMoment``), so every element receives the moment's angular impulse
(``momenta`` measures it).
"""
import argparse
from pathlib import Path

import numpy as np

from skfem_crbf import (BeamSection, BeamSystem, beam_model_from_section, nodal_moment, point_load,
                        scaled, simulate)
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.forces.time_functions import PiecewiseLinear
from skfem_crbf.output.sensors import Energy, NodePosition
from skfem_crbf.output.tables import write_csv

SECTION = BeamSection(EA=1e4, GA=1e4, EIy=500, EIz=500, GJ=500, rhoA=1.0, rhoIy=10, rhoIz=10)
A, B = np.array([6.0, 0.0, 0.0]), np.array([0.0, 8.0, 0.0])
L = float(np.linalg.norm(B - A))
#: the section's y axis: in the plane, so that its z axis is (direction x NORMAL) = +z
NORMAL = (-0.8, -0.6, 0.0)
FORCE, MOMENT = np.array([8.0, 0.0, 0.0]), np.array([0.0, 0.0, -80.0])
T_LOAD = 5.0  # the load is off after this time (both profiles)
COLUMNS = ["t", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z"]
#: the step drops within 2e-6 s around 2.5 s: the trapezoidal rule (rho_inf = 1) then sees half the
#: load at 2.5 s and integrates the impulse 2.5 s x (8, 0, 0) exactly whatever the step
PROFILES = {"hat": PiecewiseLinear([0.0, 2.5, 5.0], [0.0, 1.0, 0.0]),
            "step": PiecewiseLinear([0.0, 2.5 - 1e-6, 2.5 + 1e-6], [1.0, 1.0, 0.0])}


def impulse(profile: str) -> float:
    """``int_0^5 p dt`` (s) of a profile: 2.5 for both."""
    p = PROFILES[profile]
    return float(np.sum(np.diff(p.times) * (p.values[1:] + p.values[:-1]) / 2))


def momenta(system, q, v, t: float = 0.0):
    """Linear momentum (3,) and angular momentum about the origin (3,) of the beam.

    With ``r = sum_a N_a e_a`` (every nodal vector e_a a 3-vector) the mass
    matrix has the blocks ``M_ab I`` and ``P = sum_a (M e')_a`` over the
    position vectors (their shape functions add up to 1),
    ``L = sum_a e_a x (M e')_a`` over all nodal vectors: the momenta that
    the translation and rotation invariance of the energy conserve
    (Noether), section mass rule included.
    """
    e, ed = system.velocities(q, v, t)
    me = (system.M @ ed).reshape(-1, 3)
    names = system.model.elem.dofnames
    position = np.arange(me.shape[0]) % len(names) == names.index("r")
    return me[position].sum(axis=0), np.cross(e.reshape(-1, 3), me).sum(axis=0)


class Momentum:
    """Sensor: linear momentum ``p_x, p_y, p_z`` (N s) and angular momentum ``l_x, l_y, l_z`` (N m s)."""

    def columns(self) -> dict:
        return {**{f"p_{a}": "N s" for a in "xyz"}, **{f"l_{a}": "N m s" for a in "xyz"}}

    def measure(self, system, q, v, t) -> dict:
        return dict(zip(self.columns(), np.concatenate(momenta(system, q, v, t))))


def spaghetti_system(element: str = "ancf24", elements: int = 8, profile: str = "hat",
                     integration: str = "full", section: BeamSection = SECTION) -> BeamSystem:
    """The free beam with its two loads at A (node 0); ``section``: other section data than the paper's."""
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; choose from {', '.join(PROFILES)}")
    rotation = {"rotation": "euler_xyz"} if ELEMENTS[element].has_rotation else {}
    m = beam_model_from_section(section, L, elements, element, "ecm", origin=A, direction=(B - A) / L,
                                normal=NORMAL, integration=integration, **rotation)
    p = PROFILES[profile]
    loads = [scaled(point_load(m, 0, FORCE), p), scaled(nodal_moment(m, 0, MOMENT), p)]
    return BeamSystem(m, loads=loads)


def flying_spaghetti(element: str = "ancf24", elements: int = 8, h: float = 0.01, profile: str = "hat",
                     t_end: float = 15.0, integration: str = "full", rho_inf: float = 1.0,
                     dt_out: float = 0.01, progress: bool = False, compiled: bool | None = None,
                     section: BeamSection = SECTION, **options):
    """Run the flying spaghetti; returns ``(system, result)`` (a :class:`~skfem_crbf.solvers.dynamic.DynamicResult`).

    ``compiled``: the integrator's compiled step (None: where the scene allows it); ``options`` go to the
    integrator (for example ``turn_matrix=False``).
    """
    system = spaghetti_system(element, elements, profile, integration, section)
    sensors = [NodePosition(0, "a"), NodePosition(elements, "b"), Energy(), Momentum()]
    result = simulate(system, t_end, dt_out, sensors=sensors, h=h, rho_inf=rho_inf, progress=progress,
                      rotation_warning=False, compiled=compiled, **options)
    return system, result


def angular_impulse(times, a_x, a_y, profile: str) -> float:
    """``int (r_A x F + M)_z dt`` (N m s) over the recorded path of A (trapezoidal rule on the samples)."""
    p = np.array([PROFILES[profile](t) for t in times])
    torque = (a_x * FORCE[1] - a_y * FORCE[0] + MOMENT[2]) * p
    return float(np.sum(np.diff(times) * (torque[1:] + torque[:-1]) / 2))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--element", default="ancf24", choices=list(ELEMENTS), help="element type (default ancf24)")
    ap.add_argument("--elements", type=int, default=8, help="number of elements (default 8)")
    ap.add_argument("--h", type=float, default=0.01, help="time step in s (default 0.01)")
    ap.add_argument("--profile", default="hat", choices=list(PROFILES), help="load profile p(t) (default hat)")
    ap.add_argument("--t-end", type=float, default=15.0, help="end time in s (default 15)")
    ap.add_argument("--integration", default="full", choices=["full", "selective"],
                    help="strain integration (default full; selective for LINBEAM18 / CRBF12, which lock)")
    ap.add_argument("--rho-inf", type=float, default=1.0, help="generalized-alpha rho_inf (default 1: no damping)")
    ap.add_argument("--out", default="flying_spaghetti", help="output folder (default flying_spaghetti)")
    args = ap.parse_args(argv)
    system, r = flying_spaghetti(args.element, args.elements, args.h, args.profile, args.t_end,
                                 args.integration, args.rho_inf, progress=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    hist = r.history
    rows = [dict(zip(COLUMNS, values)) for values in
            zip(r.times, *(hist[c] for c in COLUMNS[1:]))]
    write_csv(out / "history.csv", rows, COLUMNS)

    a_end = np.array([hist[f"a_{c}"][-1] for c in "xyz"])
    b_end = np.array([hist[f"b_{c}"][-1] for c in "xyz"])
    res = {"result": r, "system": system, "times": r.times, "a_end": a_end, "b_end": b_end,
           "t_end": float(r.times[-1]), "wall_time_s": r.wall_time_s,
           "linear_impulse": FORCE * impulse(args.profile),
           "angular_impulse": angular_impulse(r.times, hist["a_x"], hist["a_y"], args.profile)}
    print(f"{args.element} x {args.elements} ({args.integration}), h = {args.h:g} s, profile {args.profile}: "
          f"at t = {res['t_end']:g} s A = ({a_end[0]:.4f}, {a_end[1]:.4f}), B = ({b_end[0]:.4f}, {b_end[1]:.4f}); "
          f"{r.wall_time_s:.1f} s wall")
    after = r.times >= T_LOAD - 1e-9
    if after.sum() >= 2:
        energy = hist["energy_total"][after]
        res["energy_after_load"] = float(energy[0])
        res["energy_drift"] = float(np.max(np.abs(energy - energy[0])) / abs(energy[0]))
        res["momentum_after_load"] = np.column_stack([hist[f"p_{c}"][after] for c in "xyz"])
        res["angular_momentum_after_load"] = hist["l_z"][after]
        print(f"after the load (t >= {T_LOAD:g} s): energy {energy[0]:.4f} J, drift {res['energy_drift']:.2e}; "
              f"momentum ({hist['p_x'][-1]:.6f}, {hist['p_y'][-1]:.2e}) N s against the impulse "
              f"({res['linear_impulse'][0]:g}, 0); angular momentum {hist['l_z'][-1]:.4f} N m s against "
              f"{res['angular_impulse']:.4f}")
    print(f"wrote {out / 'history.csv'}")
    return res


if __name__ == "__main__":
    main()
