"""Export a large-deflection cantilever for ParaView and render it off-screen.

Writes into OUT (default ``cantilever_out``):

* ``cantilever.vtu``: the deformed beam as 3D hexahedra (the W x H section
  placed with the element's own r_y, r_z) plus the centreline polyline,
  with displacement, eps_xx, eps_xy, eps_xz and von Mises point data;
* ``loading.pvd`` + ``loading_0000k.vtu``: the beam at growing load, one
  frame per load level (open the ``.pvd`` in ParaView and press play);
* ``cantilever.png`` (von Mises, undeformed outline in gray) and
  ``loading.gif`` (eps_xx over the load levels).

    python examples/cantilever_vtk.py [OUT] [--elements N]
"""
import argparse
from pathlib import Path

import numpy as np

from skfem_crbf import BeamModel, Material, point_load, solve_static, straight_beam
from skfem_crbf.output import FrameWriter, render_animation, render_static_png, write_beam_vtu


def main(argv=None) -> dict:
    """Run the load levels and write the files; returns the levels (N), tip u_y (m) and paths."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="cantilever_out", help="output folder")
    parser.add_argument("--elements", type=int, default=10, help="CRBF18 elements (default 10)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    beam = straight_beam(length=2.0, n_elements=args.elements, width=0.5, height=0.1)
    model = BeamModel(beam, "crbf18", Material(E=2.07e11, nu=0.3), model="ecm")
    tip = beam.nnodes - 1
    clamp = model.clamp(lambda x: np.isclose(x[0], 0.0))

    # Load levels up to the paper's large load; each solve starts from the
    # previous equilibrium, so one Newton increment per level is enough.
    levels = np.linspace(0.0, 6.25e7, 6)
    states, tips, p = [model.e0], [0.0], None
    with FrameWriter(out, model, stem="loading") as frames:
        frames.write(0.0, model.e0)
        for load in levels[1:]:
            result = solve_static(model, point_load(model, tip, (0.0, -load, 0.0)), clamp, p_start=p)
            p = result.p
            states.append(result.e)
            tips.append(float(model.node_position(result.e, tip)[1] - beam.X[tip, 1]))
            # the "time" of a frame is the load in MN: ParaView's time slider then reads as load
            frames.write(load / 1e6, result.e)
            print(f"P = {load / 1e6:5.1f} MN: tip u_y = {tips[-1]: .5f} m")

    vtu = write_beam_vtu(out / "cantilever.vtu", model, states[-1])
    png = render_static_png(out / "cantilever.png", model, states[-1], field="von_mises")
    gif = render_animation(out / "loading.gif", model, states, levels / 1e6, field="eps_xx", fps=3,
                           label="P = {t:.1f} MN")
    for path in (vtu, frames.pvd, png, gif):
        print("wrote", path)
    return dict(levels=levels, tips=np.array(tips), vtu=vtu, pvd=frames.pvd, png=png, gif=gif)


if __name__ == "__main__":
    main()
