"""VTK export through meshio: one ``.vtu`` per state and ParaView time series.

File layout
-----------
Each ``.vtu`` holds one unstructured grid with two cell blocks sharing the
same points:

* ``hexahedron`` cells: the beam as a 3D solid spanning the W x H section,
  the points placed with the ANCF position field r(x, y, z) (so shear and
  section deformation are visible);
* ``line`` cells: the centreline (y = z = 0) as a chain of segments.

Mixed cell types in one file are plain VTK: meshio, pyvista (one
``UnstructuredGrid`` whose ``n_cells`` counts both kinds) and ParaView read
them back, and a time series needs one file per frame only.  In ParaView,
*Extract Cells By Type* (or a *Threshold* on the ``cell_kind`` cell data:
0 = hexahedron, 1 = line) separates the two.

Point data: ``position``, ``displacement``, ``eps_xx``, ``eps_xy``,
``eps_xz``, ``von_mises`` (see :mod:`skfem_crbf.output.fields`) plus any
``point_data_extra``.  Cell data: ``element`` (beam element index) and
``cell_kind``.
"""
from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .fields import BeamGrid, beam_grid


def _grid(model, grid: BeamGrid | None, nx: int, ny: int, nz: int) -> BeamGrid:
    if grid is None:
        return beam_grid(model, nx, ny, nz)
    if grid.model is not model:
        raise ValueError("grid was built for a different model")
    return grid


def _extra(point_data_extra, npoints: int, reserved) -> dict:
    out = {}
    for name, values in (point_data_extra or {}).items():
        if name in reserved:
            raise ValueError(f"point_data_extra name {name!r} clashes with a built-in field")
        a = np.asarray(values)
        if a.ndim not in (1, 2) or a.shape[0] != npoints:
            raise ValueError(f"point_data_extra[{name!r}] must have shape ({npoints},) or "
                             f"({npoints}, k) (one value per grid point), got {a.shape}")
        out[name] = a
    return out


def _finite_state(e) -> np.ndarray:
    """``e`` as a float array, or a ValueError if it is not numbers or not finite (NaN in, NaN out)."""
    try:
        a = None if e is None else np.asarray(e, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 1:
        raise ValueError(f"the state e must be a 1-D array of numbers (an ANCF vector), got {type(e).__name__}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"the state e has {int(np.sum(~np.isfinite(a)))} NaN or infinite entries; "
                         "nothing written")
    return a


def _finite_fields(e: np.ndarray, fields: dict) -> dict:
    """``fields``, or a ValueError naming the first one with NaN or infinite values.

    ParaView would draw such a file without complaint (or not at all); a
    state so large that its strains overflow is refused here instead.
    """
    for name, values in fields.items():
        bad = ~np.isfinite(values)
        if bad.any():
            raise ValueError(f"field {name!r} is not finite at {int(bad.reshape(len(values), -1).any(axis=1).sum())} "
                             f"of {len(values)} points (the state is too large: its strains overflow, "
                             f"max |e| = {float(np.max(np.abs(e))):.3g}); nothing written")
    return fields


def beam_to_meshio(model, e: np.ndarray, point_data_extra: dict | None = None, *,
                   grid: BeamGrid | None = None, nx: int = 4, ny: int = 3, nz: int = 3) -> meshio.Mesh:
    """The deformed beam ``e`` (ANCF vector) as a :class:`meshio.Mesh`.

    A state with NaN or infinite entries, or one so large that a field
    overflows, is refused with a ValueError.

    Parameters
    ----------
    model
        A :class:`~skfem_crbf.model.beam.BeamModel`.
    e
        ANCF nodal coordinates (``model.to_ancf(p)`` for reduced ones).
    point_data_extra
        Further point data, name -> array with one row per grid point
        (``grid.npoints``).
    grid
        A prebuilt :func:`~skfem_crbf.output.fields.beam_grid` of ``model``
        (saves rebuilding it for every state); else built from nx, ny, nz.
    nx, ny, nz
        Axial points per element and section points along y and z.
    """
    grid = _grid(model, grid, nx, ny, nz)
    e = _finite_state(e)
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported by the check below
        fields = _finite_fields(e, grid.evaluate(e))
    point_data = dict(fields)
    point_data.update(_extra(point_data_extra, grid.npoints, fields))
    cells = [("hexahedron", grid.hexahedra), ("line", grid.lines)]
    cell_data = {"element": [grid.hexahedron_element, grid.line_element],
                 "cell_kind": [np.zeros(len(grid.hexahedra), np.int32), np.ones(len(grid.lines), np.int32)]}
    return meshio.Mesh(fields["position"], cells, point_data=point_data, cell_data=cell_data)


def write_beam_vtu(path, model, e: np.ndarray, point_data_extra: dict | None = None, *,
                   grid: BeamGrid | None = None, nx: int = 4, ny: int = 3, nz: int = 3) -> Path:
    """Write the deformed beam as a ``.vtu`` file (solid hexahedra + centreline).

    Parameters are those of :func:`beam_to_meshio`; returns the path written.
    """
    path = Path(path)
    if path.suffix.lower() != ".vtu":
        raise ValueError(f"write_beam_vtu writes .vtu files, got {str(path)!r}")
    meshio.write(path, beam_to_meshio(model, e, point_data_extra, grid=grid, nx=nx, ny=ny, nz=nz),
                 file_format="vtu")
    return path


def bodies_to_meshio(bodies, e: np.ndarray) -> meshio.Mesh:
    """Rigid bodies at ANCF state ``e`` as vertices at their centres of mass, with mass, radius and axes."""
    points = np.array([b.position(e) for b in bodies])
    axes = np.array([b.axes(e) for b in bodies])  # (n, 3, 3), columns a1, a2, a3
    data = {"mass": np.array([b.mass for b in bodies]),
            "radius": np.array([b.radius or 0.0 for b in bodies]),
            **{f"a{i + 1}": axes[:, :, i] for i in range(3)}}
    return meshio.Mesh(points, [("vertex", np.arange(len(bodies))[:, None])], point_data=data)


def write_pvd(path, files, times, parts=()) -> Path:
    """Write a ParaView collection (``.pvd``) of ``files`` at ``times``.

    ``parts``: further lists of files, one per time like ``files`` (e.g. the
    rigid bodies), listed as parts 1, 2, ... of the same time steps
    (ParaView shows them as blocks of one dataset).  The file is written
    to a temporary name and renamed, so a reader (or a crash) never sees a
    half-written collection.
    """
    path = Path(path)
    rows = [f'    <DataSet timestep={quoteattr(repr(float(t)))} group="" part="{k}" '
            f'file={quoteattr(os.path.relpath(f, path.parent))}/>'
            for k, series in enumerate([files, *parts]) for f, t in zip(series, times)]
    text = "\n".join(['<?xml version="1.0"?>',
                      '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                      "  <Collection>", *rows, "  </Collection>", "</VTKFile>", ""])
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


class FrameWriter:
    """Write a time series of beam states for ParaView.

    Every :meth:`write` adds ``<stem>_00000.vtu``, ``<stem>_00001.vtu``, ...
    to ``directory`` and rewrites ``<stem>.pvd`` so that an interrupted run
    keeps every frame written so far.  Files of an earlier run with the
    same stem are overwritten.  Usable as a context manager.

    Parameters
    ----------
    directory
        Output folder (created if missing).
    model
        The :class:`~skfem_crbf.model.beam.BeamModel` of all states.
    stem
        File name stem.
    nx, ny, nz
        Output grid (see :func:`~skfem_crbf.output.fields.beam_grid`).
    bodies
        Rigid bodies of the scene (:func:`~skfem_crbf.model.bodies.tip_body`):
        each frame also writes ``<stem>_bodies_00000.vtu``, one vertex per
        body at its centre of mass (point data ``mass``, ``radius``, the
        section axes ``a1``, ``a2``, ``a3``), part 1 of the collection; in
        ParaView a *Glyph* filter (sphere, scaled by ``radius``) draws them.
    """

    def __init__(self, directory, model, stem: str = "frames", *, nx: int = 4, ny: int = 3, nz: int = 3,
                 bodies=()):
        if not stem or os.sep in stem or (os.altsep and os.altsep in stem):
            raise ValueError(f"stem must be a plain file name stem, got {stem!r}")
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.model, self.stem = model, stem
        self.grid = beam_grid(model, nx, ny, nz)
        self.pvd = self.directory / f"{stem}.pvd"
        self.files: list[Path] = []
        self.times: list[float] = []
        self.bodies = list(bodies)
        self.body_files: list[Path] = []
        self.closed = False

    def write(self, t: float, e: np.ndarray, point_data_extra: dict | None = None) -> Path:
        """Write the state ``e`` (ANCF vector) at time ``t``; returns the ``.vtu`` path."""
        if self.closed:
            raise ValueError("FrameWriter is closed")
        t = float(t)
        if not np.isfinite(t):
            raise ValueError(f"time must be finite, got {t}")
        path = self.directory / f"{self.stem}_{len(self.files):05d}.vtu"
        write_beam_vtu(path, self.model, e, point_data_extra, grid=self.grid)
        if self.bodies:
            body_path = self.directory / f"{self.stem}_bodies_{len(self.files):05d}.vtu"
            meshio.write(body_path, bodies_to_meshio(self.bodies, _finite_state(e)), file_format="vtu")
            self.body_files.append(body_path)
        self.files.append(path)
        self.times.append(t)
        self._write_pvd()
        return path

    def _write_pvd(self):
        write_pvd(self.pvd, self.files, self.times, [self.body_files] if self.bodies else ())

    def close(self) -> None:
        """Finish the series (the ``.pvd`` is already complete after each frame)."""
        if not self.closed:
            self._write_pvd()
            self.closed = True

    def __enter__(self) -> "FrameWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
