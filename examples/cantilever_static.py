"""The paper's static cantilever (section 7.1) with all five elements.

Builds each beam with the scikit-fem-style API (mesh, element, material,
clamp, load, solve) and prints the tip deflection beside the paper's
Tables 2-5 (enhanced continuum mechanics, ECM).

    python examples/cantilever_static.py                     # small load, Tables 2-3
    python examples/cantilever_static.py --large             # large load, Tables 4-5
    python examples/cantilever_static.py --element crbf18    # one element type

For the large load the CRBF elements come out about 0.4 % (20 elements)
and 0.1 % (80 elements) more flexible than the paper's cells; the gap
falls like 1/n (see ``skfem_crbf/studies/static_tables.py``).
"""
import argparse

import numpy as np

from skfem_crbf import BeamModel, Material, point_load, solve_static, straight_beam
from skfem_crbf.studies.paper_data import static_cells

# element -> (paper table for the small load, for the large load, elements)
CASES = {"ancf24": ("table2", "table4", 20), "crbf18": ("table2", "table4", 20),
         "crbf14": ("table2", "table4", 20), "linbeam18": ("table3", "table5", 80),
         "crbf12": ("table3", "table5", 80)}


def tip_deflection(element: str, n: int, load: float) -> float:
    """Tip u_y of the clamped 2 m x 0.5 m x 0.1 m cantilever under a dead tip load."""
    beam = straight_beam(length=2.0, n_elements=n, width=0.5, height=0.1)
    model = BeamModel(beam, element, Material(E=2.07e11, nu=0.3), model="ecm")
    tip = beam.nnodes - 1
    clamp = model.clamp(lambda x: np.isclose(x[0], 0.0))
    # the large load needs a few increments to stay in Newton's basin
    result = solve_static(model, point_load(model, tip, (0.0, -load, 0.0)), clamp,
                          load_steps=1 if load < 1e6 else 4)
    return float(model.node_position(result.e, tip)[1] - beam.X[tip, 1])


def main(argv=None) -> dict:
    """Run the cantilever; returns ``{element: {elements, load, ours, paper}}`` (tip u_y in m)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--large", action="store_true", help="P = 62.5 MN instead of 62.5 kN")
    parser.add_argument("--element", nargs="+", choices=list(CASES), default=list(CASES),
                        help="element types to run (default: all five)")
    args = parser.parse_args(argv)
    rows = {}
    print(f"{'element':10s} {'n':>4s} {'ours (m)':>14s} {'paper (m)':>14s} {'rel. diff':>10s}")
    for element in args.element:
        small_table, large_table, n = CASES[element]
        table = large_table if args.large else small_table
        _, _, _, _, load, paper = next(c for c in static_cells(table)
                                       if c[1] == element and c[2] == "ecm" and c[3] == n)
        ours = tip_deflection(element, n, load)
        rows[element] = dict(elements=n, load=load, ours=ours, paper=paper)
        print(f"{element:10s} {n:4d} {ours:14.6e} {paper:14.6e} {ours / paper - 1:+10.2e}")
    return rows


if __name__ == "__main__":
    main()
