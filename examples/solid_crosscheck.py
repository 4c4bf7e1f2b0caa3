"""The cantilever as a 3D solid (scikit-fem quadratic hexahedra) beside the beam values.

Solves the clamped 2 x 0.5 x 0.1 m block under a uniform dead end traction,
linear for the small load and St. Venant-Kirchhoff with Newton load steps
for the large one, on a coarse mesh graded toward the clamp, and prints the
end-face centroid deflection beside the analytic value (Eq. 27), the
paper's commercial beam and ANCF24 ECM with 40 elements.

    python examples/solid_crosscheck.py                    # 16 x 4 x 2 elements, a few seconds
    python examples/solid_crosscheck.py --mesh 32 8 4      # over a minute

The converged study (three meshes and a Richardson limit) is
``python -m skfem_crbf.studies.solid_study --out DIR``, see docs/solid.md.
"""
import argparse

from skfem_crbf.scenes.paper import ANALYTIC_SMALL_TIP, COMMERCIAL_TIP, LARGE_LOAD, SMALL_LOAD, solve_cantilever
from skfem_crbf.solid import solid_cantilever


def main(argv=None) -> dict:
    """Solve both loads; returns ``{load: {solid, nonlinear, dofs, references}}`` (u_y in m)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", type=int, nargs=3, default=[16, 4, 2], metavar=("NX", "NY", "NZ"))
    parser.add_argument("--grading", type=float, default=4.0,
                        help="element size at the free end / at the clamp (default 4)")
    args = parser.parse_args(argv)
    out = {}
    for load in (SMALL_LOAD, LARGE_LOAD):
        solid = solid_cantilever(load, tuple(args.mesh), grading=args.grading)
        beam = solve_cantilever("ancf24", 40, load, "ecm")["tip_displacement"][1]
        uy = solid["tip_displacement"][1]
        kind = "St. Venant-Kirchhoff" if solid["nonlinear"] else "linear"
        print(f"P = {load:.3g} N ({kind}, {solid['dofs']} DOFs, {solid['wall_time_s']:.1f} s): "
              f"solid u_y = {uy:.6e} m")
        refs = {"ANCF24 ECM 40 el.": beam, "commercial beam": COMMERCIAL_TIP[load]}
        if load == SMALL_LOAD:
            refs["analytic Eq. 27"] = ANALYTIC_SMALL_TIP
        for name, value in refs.items():
            print(f"    {name:18s} {value:.6e} m   solid / it - 1 = {uy / value - 1:+.3%}")
        out[load] = dict(solid=uy, nonlinear=bool(solid["nonlinear"]), dofs=solid["dofs"], references=refs)
    return out


if __name__ == "__main__":
    main()
