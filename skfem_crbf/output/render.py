"""Off-screen images and animations of beam states with pyvista.

Rendering runs headless through VTK's EGL window and Mesa's software
OpenGL; on Debian it needs ``libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri``
(no X server, no Xvfb).  The GIF frames are assembled with Pillow (a
dependency of matplotlib), so pyvista's ``open_gif`` and its imageio
dependency are not needed.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

# Without a display, select VTK's EGL window before VTK creates one (the X
# window would fail or warn); with a display, leave the user's choice alone.
_HEADLESS = sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
if _HEADLESS:
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

from .fields import FIELDS, BeamGrid, beam_grid  # noqa: E402

if _HEADLESS:
    pv.OFF_SCREEN = True

_LABELS = {"position": "|r| [m]", "displacement": "|u| [m]", "eps_xx": "eps_xx", "eps_xy": "eps_xy",
           "eps_xz": "eps_xz", "von_mises": "von Mises S [Pa]"}
_BACKGROUND = "white"


def _check_field(field: str) -> str:
    if field not in FIELDS:
        raise ValueError(f"unknown field {field!r}; available fields: {', '.join(FIELDS)}")
    return field


def _solid(grid: BeamGrid, points: np.ndarray) -> pv.UnstructuredGrid:
    return pv.UnstructuredGrid({pv.CellType.HEXAHEDRON: grid.hexahedra}, points)


def _scalars(values: np.ndarray) -> np.ndarray:
    # vector fields are shown by their magnitude
    return np.linalg.norm(values, axis=1) if values.ndim == 2 else values


def _camera(plotter: pv.Plotter, grid: BeamGrid, bounds: np.ndarray) -> None:
    """Look at the beam's x-y plane (the bending plane of a cantilever loaded along -y).

    The view direction is the section axis d3 of the first node, tilted a
    little towards +x and +y so that the tip section and the upper face
    read as 3D.
    """
    t, d2, d3 = grid.model.beam.frames[0].T
    lo, hi = bounds
    centre = 0.5 * (lo + hi)
    size = float(np.linalg.norm(hi - lo))
    view = d3 + 0.25 * t + 0.3 * d2
    view /= np.linalg.norm(view)
    plotter.camera_position = [tuple(centre + 2.0 * size * view), tuple(centre), tuple(d2)]
    plotter.reset_camera(bounds=np.column_stack([lo, hi]).ravel())
    cam = plotter.camera
    cam.zoom(1.25)
    # move the picture a little left, clear of the scalar bar on the right
    forward = np.subtract(cam.focal_point, cam.position)
    right = np.cross(forward, cam.up)
    shift = 0.07 * size * right / np.linalg.norm(right)
    cam.focal_point = tuple(np.add(cam.focal_point, shift))
    cam.position = tuple(np.add(cam.position, shift))


def _add_scene(plotter: pv.Plotter, grid: BeamGrid, solid: pv.UnstructuredGrid, reference: pv.PolyData,
               field: str, clim) -> None:
    plotter.add_mesh(reference, color="gray", line_width=1.5, opacity=0.8, name="reference")
    plotter.add_mesh(solid, scalars=field, cmap="coolwarm" if field.startswith("eps") else "viridis",
                     clim=clim, show_edges=True, edge_color="#404040", line_width=0.5,
                     ambient=0.35, diffuse=0.75, specular=0.0,
                     scalar_bar_args=dict(title=_LABELS[field], vertical=True, position_x=0.87,
                                          position_y=0.15, height=0.7, width=0.06, fmt="%.3g",
                                          color="black", title_font_size=16, label_font_size=14),
                     name="beam")


def _reference_edges(grid: BeamGrid, scale: float = 1.0) -> pv.PolyData:
    """Outline of the undeformed beam: the four corner edges and the section at every node."""
    ny, nz, nsec = grid.ny, grid.nz, grid.nsec
    corners = np.array([0, (ny - 1) * nz, ny * nz - 1, nz - 1])  # counter-clockwise in (y, z)
    nst = grid.station_s.size
    along = np.arange(nst - 1)[:, None] * nsec + corners  # (nst - 1, 4)
    segments = [np.stack([along, along + nsec], axis=-1).reshape(-1, 2)]
    ring = grid.node_station[:, None] * nsec + corners
    segments.append(np.stack([ring, np.roll(ring, -1, axis=1)], axis=-1).reshape(-1, 2))
    seg = np.concatenate(segments)
    lines = np.column_stack([np.full(len(seg), 2), seg]).ravel()
    return pv.PolyData(_magnify_section(grid, grid.reference, scale), lines=lines)


def _bounds(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Box (2, 3) around the drawn points and the undeformed outline."""
    return np.array([np.minimum(points.min(0), reference.min(0)),
                     np.maximum(points.max(0), reference.max(0))])


#: slender beams are drawn with the section magnified to at least this fraction of the length
MIN_SECTION_FRACTION = 0.04


def section_scale_for(model, section_scale: float | None = None) -> float:
    """Drawing magnification of the cross-section: given, or automatic for slender beams.

    A 2 cm section on a 1 m pendulum is a line on screen and its colours
    cannot be seen; by default the section is drawn at least
    :data:`MIN_SECTION_FRACTION` of the beam length wide (the positions of
    the centreline and the field values are not changed).
    """
    if section_scale is not None:
        if not (np.isfinite(section_scale) and section_scale > 0):
            raise ValueError(f"section_scale must be a finite factor > 0, got {section_scale!r}")
        return float(section_scale)
    beam = model.beam
    length = float(np.ptp(beam.mesh.p[0]))
    return max(1.0, MIN_SECTION_FRACTION * length / max(beam.width, beam.height))


def _magnify_section(grid: BeamGrid, points: np.ndarray, scale: float) -> np.ndarray:
    """Points with each station's section spread about its centroid by ``scale``."""
    if scale == 1.0:
        return points
    P = points.reshape(-1, grid.section_y.size, 3)
    centre = P[:, grid.centroid:grid.centroid + 1, :]
    return (centre + scale * (P - centre)).reshape(points.shape)


def _scale_note(scale: float) -> str:
    return f"  (section drawn x{scale:.3g})" if scale != 1.0 else ""


def _symmetric_clim(field: str, values: np.ndarray):
    lo, hi = float(values.min()), float(values.max())
    if field.startswith("eps"):
        # strains have a sign: centre the diverging map on zero
        m = max(abs(lo), abs(hi)) or 1.0
        return (-m, m)
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def render_static_png(path, model, e: np.ndarray, field: str = "eps_xx", window_size=(1200, 700), *,
                      grid: BeamGrid | None = None, title: str | None = None, warp: float = 1.0,
                      section_scale: float | None = None) -> Path:
    """Render the deformed beam ``e`` coloured by ``field`` to a PNG file.

    Parameters
    ----------
    path
        Output ``.png``.
    model
        A :class:`~skfem_crbf.model.beam.BeamModel`.
    e
        ANCF nodal coordinates.
    field
        One of :data:`~skfem_crbf.output.fields.FIELDS`; vector fields are
        shown by their magnitude.
    window_size
        Image size in pixels (width, height).
    grid
        Prebuilt output grid (default: :func:`beam_grid` with its defaults).
    title
        Text in the upper left corner (default: the element's name).
    warp
        Displacement magnification of the drawn shape (the colours are the
        true field values); e.g. ``warp=200`` makes the 0.8 mm tip
        deflection of the small-load cantilever visible.
    section_scale
        Magnification of the drawn cross-section (default:
        :func:`section_scale_for`, automatic for slender beams).

    Returns
    -------
    Path
        The file written.  The undeformed beam is drawn as gray outline.
    """
    _check_field(field)
    if not (np.isfinite(warp) and warp > 0):
        raise ValueError(f"warp must be a finite factor > 0, got {warp!r}")
    grid = beam_grid(model) if grid is None else grid
    values = grid.evaluate(e)
    scale = section_scale_for(model, section_scale)
    shape = _magnify_section(grid, grid.reference + warp * values["displacement"], scale)
    reference = _reference_edges(grid, scale)
    solid = _solid(grid, shape)
    solid.point_data[field] = _scalars(values[field])
    plotter = pv.Plotter(off_screen=True, window_size=tuple(window_size))
    try:
        plotter.set_background(_BACKGROUND)
        _add_scene(plotter, grid, solid, reference, field, _symmetric_clim(field, solid.point_data[field]))
        if title is None:
            title = getattr(model, "display_name", "") + (f"  (shape x{warp:g})" if warp != 1 else "")
        title += _scale_note(scale)
        plotter.add_text(title, position="upper_left", font_size=12, color="black")
        _camera(plotter, grid, _bounds(shape, reference.points))
        path = Path(path)
        plotter.screenshot(str(path))
    finally:
        plotter.close()
    return path


def render_animation(path, model, states, times, field: str = "eps_xx", window_size=(1000, 600), *,
                     fps: float = 10.0, clim=None, grid: BeamGrid | None = None,
                     label: str = "t = {t:.4g} s", section_scale: float | None = None) -> Path:
    """Write an animated GIF of a sequence of ANCF states.

    The camera and the colour range are fixed over all frames (computed
    from every state first), so the motion is not hidden by rescaling.

    Parameters
    ----------
    path
        Output ``.gif``.
    model
        A :class:`~skfem_crbf.model.beam.BeamModel`.
    states
        Sequence (or 2D array, one row per frame) of ANCF vectors.
    times
        Time of each state, shown in the frame.
    field
        One of :data:`~skfem_crbf.output.fields.FIELDS`.
    window_size
        Frame size in pixels.
    fps
        Frames per second.
    clim
        Colour range (min, max); default: the range over all frames.
    grid
        Prebuilt output grid.
    label
        Frame caption after the element name, formatted with ``t`` (the
        frame's entry of ``times``); e.g. ``"P = {t:.1f} MN"`` for a load
        series.
    section_scale
        Magnification of the drawn cross-section (default: automatic for
        slender beams, :func:`section_scale_for`).
    """
    from PIL import Image

    _check_field(field)
    states = [np.asarray(s, float) for s in states]
    times = [float(t) for t in times]
    if not states or len(states) != len(times):
        raise ValueError(f"need one time per state and at least one state, got {len(states)} states "
                         f"and {len(times)} times")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    try:
        label.format(t=0.0)
    except (KeyError, IndexError, ValueError) as exc:
        raise ValueError(f"label must be a format string using only {{t}}, got {label!r}") from exc
    grid = beam_grid(model) if grid is None else grid
    frames = [grid.evaluate(s) for s in states]
    scale = section_scale_for(model, section_scale)
    positions = np.stack([_magnify_section(grid, f["position"], scale) for f in frames])
    reference = _reference_edges(grid, scale)
    scalars = np.stack([_scalars(f[field]) for f in frames])
    clim = _symmetric_clim(field, scalars) if clim is None else tuple(clim)

    solid = _solid(grid, positions[0])
    solid.point_data[field] = scalars[0]
    plotter = pv.Plotter(off_screen=True, window_size=tuple(window_size))
    images = []
    try:
        plotter.set_background(_BACKGROUND)
        _add_scene(plotter, grid, solid, reference, field, clim)
        caption = plotter.add_text("", position="upper_left", font_size=12, color="black")
        _camera(plotter, grid, _bounds(positions.reshape(-1, 3), reference.points))
        for t, pts, val in zip(times, positions, scalars):
            # update the arrays in place: the actors, camera and colour map stay
            solid.points[:] = pts
            solid.point_data[field][:] = val
            solid.Modified()
            caption.SetText(2, f"{getattr(model, 'display_name', '')}  {label.format(t=t)}{_scale_note(scale)}")
            plotter.render()
            images.append(Image.fromarray(plotter.screenshot(return_img=True)))
    finally:
        plotter.close()
    path = Path(path)
    # one shared adaptive palette keeps the colours from flickering between frames
    palette = images[len(images) // 2].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    gif = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    gif[0].save(path, format="GIF", save_all=True, append_images=gif[1:],
                duration=max(int(round(1000 / fps)), 20), loop=0)
    return path
