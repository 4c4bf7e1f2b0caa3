"""Snap-through of a shallow clamped arch, followed past its limit load by arc-length continuation.

    python examples/snap_through.py [--element E] [--elements N] [--load P] [--arc-length L] [--out DIR]

The arch of :mod:`skfem_crbf.scenes.arch`: radius R = 100 over 2 x 0.2 rad
(span 39.7, rise 1.99), square section 1 x 1, E = 1e7, nu = 0 (ECM),
clamped at both ends, under a dead point load P downward at the crown.  Load
control (:func:`~skfem_crbf.solvers.static.solve_static`) can only raise the
load: it jumps over the snap or stops at the limit point.  :func:`trace_path` makes
the load factor an unknown and follows the symmetric path through the limit
(the largest load it carries), the fall of the load, its minimum and the rise
on the snapped side.  The tangent's negative eigenvalues show that this arch
loses stability a little before the limit, at a bifurcation onto an
asymmetric path: a real arch, never quite symmetric, snaps there.  Writes
DIR/path.csv with the load, the crown's downward deflection and the negative
eigenvalues at every point (and DIR/path.png), and prints the turning loads
and where stability changes.
"""
import argparse
from pathlib import Path

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.output.tables import write_csv
from skfem_crbf.scenes.arch import shallow_arch
from skfem_crbf.solvers.continuation import trace_path


def snap_through(element: str = "ancf24", elements: int = 20, load: float = 2e4, arc_length: float = 0.2,
                 **options) -> dict:
    """Trace the arch's path up to the crown load ``load``; returns the load and crown deflection at every point."""
    m, crown_load, fixed, crown = shallow_arch(element, elements, load)
    options = {"max_arc": 2.0, **options}  # steps of at most 0.4: the turning loads to 1e-3
    path = trace_path(m, crown_load, fixed, arc_length=arc_length, **options)
    y0 = m.node_position(m.e0, crown)[1]
    deflection = np.array([y0 - m.node_position(m.to_ancf(q), crown)[1] for q in path.states])
    return {"path": path, "load": load * path.load_factors, "deflection": deflection,
            "turning_loads": [load * x for x in path.limit_points], "model": m}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--element", default="ancf24", choices=list(ELEMENTS), help="element type (default ancf24)")
    ap.add_argument("--elements", type=int, default=20, help="number of elements, even (default 20)")
    ap.add_argument("--load", type=float, default=2e4, help="crown load at the path's end (default 2e4)")
    ap.add_argument("--arc-length", type=float, default=0.2, help="first increment's length (default 0.2)")
    ap.add_argument("--out", default="snap_through_out", help="output directory")
    args = ap.parse_args(argv)
    r = snap_through(args.element, args.elements, args.load, args.arc_length)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "path.csv", [{"load": float(p), "crown_deflection": float(w), "negative_eigenvalues": int(k)}
                                 for p, w, k in zip(r["load"], r["deflection"], r["path"].negative_eigenvalues)])
    print(f"{args.element}, {args.elements} elements: {r['path'].message}; {len(r['load'])} points")
    for p, kind in zip(r["turning_loads"], r["path"].limit_kinds):
        print(f"  the load turns at {p:.1f} (a {kind})")
    for a, b, na, nb in r["path"].stability_changes:
        print(f"  negative eigenvalues {na} -> {nb} between loads {a * args.load:.1f} and {b * args.load:.1f}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    stable = np.asarray(r["path"].negative_eigenvalues) == 0
    ax.plot(r["deflection"], r["load"], "-", color="0.6")
    ax.plot(r["deflection"][stable], r["load"][stable], "o", ms=3, label="stable")
    ax.plot(r["deflection"][~stable], r["load"][~stable], "x", ms=4, label="unstable")
    ax.set_xlabel("crown deflection")
    ax.set_ylabel("crown load P")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "path.png", dpi=120)
    plt.close(fig)
    return r


if __name__ == "__main__":
    main()
