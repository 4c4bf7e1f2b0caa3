"""Why our flying-spaghetti ends differ from Exudyn's: the continuum's constitutive law, measured.

Every element of ours models a Saint Venant-Kirchhoff continuum with plane sections; Exudyn's
``ObjectBeamGeometricallyExact2D`` has Reissner's law, linear in its strains.  The two differ at
O((kappa h)^2).  For a rigid section with no axial force, the zero first-Piola force
``int lambda S dA = 0`` with fibre stretch ``lambda = a - y kappa`` gives ``(a^2 - 1) / 2 = -(kappa h)^2 / 8``
(square section): bending shortens the centreline, where Reissner's beam keeps its length.  Two
measurements, both on the spaghetti's section (``examples/flying_spaghetti.py``):

* statics: the beam clamped, an end moment M: the centreline strain and the curvature over M / EI of
  ours (a circle fitted through the nodes) against that closed form (with the section's turn per
  reference length, k = a / R) and the Reissner circle;
* dynamics: EA multiplied by c = 1, 10, 100 in both codes (GA, EI, rho A, rho I kept), so that
  (kappa h)^2 ~ h^2 = 12 EI / EA falls as 1 / c: if the law is the cause, every distance between the
  codes falls as 1 / c too.

Run by ``python -m benchmarks.exudyn_multibody MB.json --gap ...`` (about 1.5 min); alone:
``python -m benchmarks.spaghetti_gap`` prints the figures.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.kernels import example  # noqa: E402

ELEMENTS = ("crbf18", "ancf24")
SCALES = (1.0, 10.0, 100.0)


def _circle(P: np.ndarray) -> tuple[float, float]:
    """Radius and arc length of the circle fitted (least squares) through the node positions P (n, 2)."""
    x, y = P[:, 0], P[:, 1]
    c = np.linalg.lstsq(np.column_stack([2 * x, 2 * y, np.ones_like(x)]), x**2 + y**2, rcond=None)[0]
    R = float(np.sqrt(c[2] + c[0] ** 2 + c[1] ** 2))
    angle = np.unwrap(np.arctan2(y - c[1], x - c[0]))
    return R, float(abs(angle[-1] - angle[0]) * R)


def statics(n: int = 64, moments=(40.0, 80.0)) -> list:
    """The clamped spaghetti beam under an end moment: strain, curvature and tip against the closed forms."""
    from skfem_crbf import beam_model_from_section, nodal_moment
    from skfem_crbf.elements.registry import ELEMENTS as REGISTRY
    from skfem_crbf.forces.section import continuum_section
    from skfem_crbf.scenes.locking import ROLLUP, rollup_continuum
    from skfem_crbf.solvers.static import solve_static
    fs = example("flying_spaghetti")
    sec, L = fs.SECTION, fs.L
    if ROLLUP["length"] != L:  # rollup_continuum's tip is in the roll-up's units
        raise ValueError(f"the roll-up reference has L = {ROLLUP['length']}, the spaghetti {L}")
    h = continuum_section(sec, "ecm").height
    out = []
    for M in moments:
        kappa = M / sec.EIz
        circle_tip = np.array([np.sin(kappa * L), 1 - np.cos(kappa * L)]) / kappa
        f = M * L / (2 * np.pi * sec.EIz)  # rollup_continuum's load: nu = 0 and a square, so EI cancels
        continuum = {kind: float(np.linalg.norm(rollup_continuum(h, f, kind)[:2] - circle_tip))
                     for kind in ("rigid", "deforming")}
        for el in ELEMENTS:
            rotation = {"rotation": "euler_xyz"} if REGISTRY[el].has_rotation else {}
            m = beam_model_from_section(sec, L, n, el, "ecm", origin=(0, 0, 0), direction=(1, 0, 0),
                                        normal=(0, 1, 0), **rotation)
            res = solve_static(m, nodal_moment(m, n, (0.0, 0.0, M)), m.clamp(0), load_steps=4)
            P = np.array([m.node_position(res.e, k)[:2] for k in range(n + 1)])
            R, s = _circle(P)
            a = s / L
            k = a / R  # the section's turn per reference length, which the closed form takes
            out.append({"M": M, "element": el, "elements": n, "kappa": kappa, "h": h,
                        "green_strain": 0.5 * (a * a - 1.0), "closed_form": -(k * h) ** 2 / 8,
                        "curvature_ratio": sec.EIz / (R * M),
                        "tip_to_circle": float(np.linalg.norm(P[-1] - circle_tip)),
                        "continuum_to_circle": continuum[
                            "rigid" if REGISTRY[el].has_rotation else "deforming"]})
    return out


def scaling(n: int = 64, h: float = 0.005, scales=SCALES) -> list:
    """End distances between the codes with EA scaled by c in both (hat profile, 15 s)."""
    from benchmarks.exudyn_multibody import SPAGHETTI, exudyn_spaghetti
    fs = example("flying_spaghetti")
    out = []
    for c in scales:
        ex = exudyn_spaghetti(n, h, section=dict(SPAGHETTI, EA=SPAGHETTI["EA"] * c))
        base = fs.SECTION
        sec = replace(base, EA=base.EA * c)
        row = {"scale": c, "h_section": float(np.sqrt(12 * base.EIz / (base.EA * c))), "exudyn": ex, "ours": {}}
        for el in ELEMENTS:
            _, r = fs.flying_spaghetti(el, n, h, section=sec)
            hist = r.history
            a, b = [hist["a_x"][-1], hist["a_y"][-1]], [hist["b_x"][-1], hist["b_y"][-1]]
            row["ours"][el] = {"a_end": [float(x) for x in a], "b_end": [float(x) for x in b],
                               "distance": max(float(np.hypot(*np.subtract(a, ex["a_end"]))),
                                               float(np.hypot(*np.subtract(b, ex["b_end"])))),
                               "angular_impulse": fs.angular_impulse(np.asarray(r.times), np.asarray(hist["a_x"]),
                                                                     np.asarray(hist["a_y"]), "hat")}
        out.append(row)
    return out


def run() -> dict:
    return {"statics": statics(), "scaling": scaling()}


def render(gap: dict) -> list:
    """The page's paragraph and tables on the gap."""
    st = {(r["M"], r["element"]): r for r in gap["statics"]}
    top = max(r["M"] for r in gap["statics"])
    rows = ["### Why the ends differ: the constitutive law", "",
            "Every element of ours models a Saint Venant-Kirchhoff continuum; Exudyn's beam has Reissner's "
            "law, linear in its strains. They differ at O((kappa h)^2). With no axial force a rigid section "
            "bends with a shorter centreline, (a^2 - 1) / 2 = -(k h)^2 / 8 for a square of side h, k the "
            "section's turn per reference length "
            "(`benchmarks/spaghetti_gap.py` derives it), and its curvature is no longer M / EI, while the "
            "Reissner beam bends into the circle of radius EI / M at its length. The spaghetti's section "
            f"(h = {gap['statics'][0]['h']:.4f} m) clamped under an end moment; the last column is the plane-section "
            "continuum of the element's kind of section (`rollup_continuum`: rigid for CRBF, deforming for "
            "ANCF24):", "",
            "| M (N m) | element | Green strain of the centreline | closed form (rigid section, k = a / R) | "
            "curvature 1 / R x EI / M | tip to the Reissner circle (m) | its continuum's tip to the circle (m) |",
            "|---|---|---|---|---|---|---|"]
    for r in gap["statics"]:
        rows.append(f"| {r['M']:g} | {r['element'].upper()} ({r['elements']} el.) | {r['green_strain']:.3e} | "
                    f"{r['closed_form']:.3e} | {r['curvature_ratio']:.4f} | {r['tip_to_circle']:.2e} | "
                    f"{r['continuum_to_circle']:.2e} |")
    rows += ["", "In flight the load's moment and force move end A by millimetres that the Reissner beam does "
             "not have, and with them the angular impulse the dead force gives the beam; after the load the "
             "beam tumbles with it. If the law is the cause, the distances fall with (kappa h)^2 ~ "
             "h^2 = 12 EI / EA: both codes again, with EA multiplied by c (GA, EI, rho A and rho I kept), "
             f"{gap['scaling'][0]['exudyn']['elements']} elements, h = "
             f"{1e3 * gap['scaling'][0]['exudyn']['h']:g} ms:", "",
             "| c | section h (m) | " + " | ".join(f"{el.upper()} to Exudyn (m)" for el in ELEMENTS)
             + " | angular impulse, ours - Exudyn (N m s) |", "|---|---|" + "---|" * (len(ELEMENTS) + 1)]
    for r in gap["scaling"]:
        ex = r["exudyn"]
        imp = ", ".join(f"{el.upper()} {r['ours'][el]['angular_impulse'] - ex['angular_impulse']:+.1e}"
                        for el in ELEMENTS)
        rows.append(f"| {r['scale']:g} | {r['h_section']:.4f} | "
                    + " | ".join(f"{r['ours'][el]['distance']:.1e}" for el in ELEMENTS) + f" | {imp} |")
    first, last = gap["scaling"][0], gap["scaling"][-1]
    fall = {el: first["ours"][el]["distance"] / last["ours"][el]["distance"] for el in ELEMENTS}
    rows += ["", f"From c = {first['scale']:g} to {last['scale']:g} the distances fall by "
             + ", ".join(f"{fall[el]:.0f}x ({el.upper()})" for el in ELEMENTS)
             + f", against {last['scale'] / first['scale']:.0f}x for the law's terms. The scaling alone would not "
             "single the law out: other terms vanish with h as well (the section mass rule's factor and the "
             "sections' own modes change with it, and any error in proportion to 1 / EA would fall alike). The "
             "statics above does: each element meets the closed form and its own continuum, and the linear "
             "law's answer is the circle. Why the "
             "element families differ from each other this script does not measure; the likely second source is "
             "that ANCF24's and LINBEAM18's sections stretch under the centrifugal load of the 200-fold rotary "
             "inertia, which adds to the beam's rotary inertia, slows its tumbling and so offsets part of the "
             "impulse excess, while the CRBF sections are rigid. "
             f"At M = {top:g} the statics shows the same split between the two kinds "
             f"of section: tip {st[(top, 'crbf18')]['tip_to_circle']:.2e} m (CRBF18) and "
             f"{st[(top, 'ancf24')]['tip_to_circle']:.2e} m (ANCF24) from the circle, where their continua lie "
             f"{st[(top, 'crbf18')]['continuum_to_circle']:.2e} and {st[(top, 'ancf24')]['continuum_to_circle']:.2e}"
             " m from it. Neither is a defect: they are the distance "
             "between two beam theories, which vanishes as the section gets thin.", ""]
    return rows


if __name__ == "__main__":
    for line in render(run()):
        print(line)
