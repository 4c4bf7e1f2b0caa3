"""Output: sensors, sampled fields on the beam volume, VTK through meshio, off-screen renders,
CSV and Markdown tables. Imports: every layer up to solvers.
"""
from .fields import FIELDS, BeamGrid, beam_grid, von_mises
from .vtk import FrameWriter, beam_to_meshio, write_beam_vtu, write_pvd

__all__ = ["FIELDS", "BeamGrid", "beam_grid", "von_mises", "FrameWriter", "beam_to_meshio",
           "write_beam_vtu", "write_pvd", "render_static_png", "render_animation"]


def __getattr__(name):
    # pyvista/VTK take about a second to import: load them only for renders
    if name in ("render_static_png", "render_animation"):
        from . import render
        return getattr(render, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
