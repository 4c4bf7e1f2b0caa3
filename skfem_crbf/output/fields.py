"""Field values of a beam state on a structured output grid.

Each element is sampled on a tensor grid of ``nx`` axial points (both ends
included) times ``ny x nz`` section points spanning the whole W x H
cross-section (corners included): ``y in [-W/2, W/2]`` along d2 and
``z in [-H/2, H/2]`` along d3.  The current position is the element's own
ANCF field ``r(x, y, z) = S(x, y, z) e`` at these points, so shear and
cross-section deformation (``r_y``, ``r_z``) show in the output.

Points at the same place in neighbouring elements (the end sections at
the nodes) are merged into one point.  Fields are averaged there: the
position is continuous, but strains and stresses can jump between elements
(LINBEAM18 especially).  The von Mises stress is averaged like the other
fields (it is not recomputed from the averaged strain).

If ``ny`` or ``nz`` is even, the section centroid is not a grid point; it
is then appended as one extra section point so that the centreline always
exists (the extra points belong to no hexahedron, only to the centreline).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from skfem import CellBasis

from ..forces.kernels import deformation_gradient, green_lagrange
from ..forces.quadrature import IntegrationRule, build_rule

#: Point-data fields computed by :meth:`BeamGrid.evaluate`, with their number of components.
FIELDS = {"position": 3, "displacement": 3, "eps_xx": 1, "eps_xy": 1, "eps_xz": 1, "von_mises": 1}


def _check_count(n, name, minimum=2) -> int:
    if isinstance(n, bool) or int(n) != n or n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n!r}")
    return int(n)


def von_mises(s: np.ndarray) -> np.ndarray:
    """Von Mises equivalent of Voigt stresses ``[s11, s22, s33, s12, s13, s23]`` (..., 6)."""
    d = (s[..., 0] - s[..., 1]) ** 2 + (s[..., 1] - s[..., 2]) ** 2 + (s[..., 2] - s[..., 0]) ** 2
    return np.sqrt(0.5 * d + 3.0 * (s[..., 3] ** 2 + s[..., 4] ** 2 + s[..., 5] ** 2))


@dataclass
class BeamGrid:
    """Merged output grid of a :class:`~skfem_crbf.model.beam.BeamModel`.

    Build it with :func:`beam_grid`; it depends only on the model's
    reference configuration, so one grid serves every state of a run.

    Attributes
    ----------
    model
        The beam model.
    nx, ny, nz
        Axial points per element, section points along y and along z.
    rule
        Shape values and pushed gradients at the element grid points
        (index ``i * nsec + j``, axial point i, section point j).
    point_ids : ndarray (nel, nx * nsec)
        Merged point index of every element grid point.
    counts : ndarray (npoints,)
        How many element grid points were merged into each point.
    section_y, section_z : ndarray (nsec,)
        Section coordinates of the section points (index ``jy * nz + jz``,
        then the centroid if it was appended).
    centroid : int
        Index of the section point y = z = 0.
    station_s : ndarray (nstations,)
        Arc length of each axial station (merged points are ordered by
        station, then section point: ``point = station * nsec + j``).
    hexahedra : ndarray (ncells, 8)
        VTK-ordered hexahedra (4 points at x, then 4 at x + dx; each face
        counter-clockwise in the y-z plane).
    lines : ndarray (nlines, 2)
        Centreline segments between consecutive axial points.
    hexahedron_element, line_element : ndarray
        Beam element of each hexahedron / centreline segment.
    reference : ndarray (npoints, 3)
        Reference positions of the merged points.
    node_station : ndarray (nnodes,)
        Axial station of each beam node.
    """

    model: object
    nx: int
    ny: int
    nz: int
    rule: IntegrationRule
    point_ids: np.ndarray
    counts: np.ndarray
    section_y: np.ndarray
    section_z: np.ndarray
    centroid: int
    station_s: np.ndarray
    hexahedra: np.ndarray
    lines: np.ndarray
    hexahedron_element: np.ndarray
    line_element: np.ndarray
    reference: np.ndarray = field(repr=False)
    node_station: np.ndarray = field(repr=False)

    @property
    def nsec(self) -> int:
        """Section points per axial station."""
        return self.section_y.size

    @property
    def npoints(self) -> int:
        return self.counts.size

    def point_index(self, node: int, y: float = 0.0, z: float = 0.0) -> int:
        """Merged point at beam node ``node`` and section coordinates (y, z).

        Raises ``ValueError`` if (y, z) is not a section point of the grid.
        """
        node = int(node)
        if not 0 <= node < self.model.beam.nnodes:
            raise ValueError(f"node must lie in [0, {self.model.beam.nnodes - 1}], got {node}")
        tol = 1e-9 * max(self.model.beam.width, self.model.beam.height)
        hit = np.nonzero((np.abs(self.section_y - y) <= tol) & (np.abs(self.section_z - z) <= tol))[0]
        if hit.size == 0:
            raise ValueError(f"(y, z) = ({y}, {z}) is not a section point; the grid has "
                             f"y in {np.unique(self.section_y).tolist()}, z in {np.unique(self.section_z).tolist()}")
        return int(self.node_station[node] * self.nsec + hit[0])

    def average(self, values: np.ndarray) -> np.ndarray:
        """Merge element grid values (nel, nx * nsec[, k]) into point values (npoints[, k])."""
        ids = self.point_ids.ravel()
        flat = values.reshape(ids.size, -1)
        # bincount per component: a handful of columns, each a vectorised scatter-add
        out = np.stack([np.bincount(ids, weights=flat[:, c], minlength=self.npoints)
                        for c in range(flat.shape[1])], axis=1) / self.counts[:, None]
        return out if values.ndim == 3 else out[:, 0]

    def evaluate(self, e: np.ndarray) -> dict[str, np.ndarray]:
        """All :data:`FIELDS` at the merged points for the ANCF vector ``e``.

        Returns
        -------
        dict
            ``position`` and ``displacement`` (npoints, 3); ``eps_xx``,
            ``eps_xy``, ``eps_xz`` (tensor components of the Green-Lagrange
            strain in the reference frame [t, d2, d3], i.e. half the
            engineering shear) and ``von_mises`` of ``S = D eps`` with the
            full elasticity matrix ``material.D()`` (npoints,).
        """
        m = self.model
        e = np.asarray(e, dtype=float)
        if e.shape != (m.n_e,):
            hint = " (a reduced vector p? pass model.to_ancf(p))" if e.shape == (m.n_p,) else ""
            raise ValueError(f"expected an ANCF vector of length {m.n_e}, got shape {e.shape}{hint}")
        E = m.element_coordinates(e)
        r = np.einsum("eka,eqa->eqk", E, self.rule.N)
        eps = green_lagrange(deformation_gradient(E, self.rule.g))
        S = eps @ m.material.D()
        position = self.average(r)
        return {
            "position": position,
            "displacement": position - self.reference,
            "eps_xx": self.average(eps[..., 0]),
            "eps_xy": self.average(0.5 * eps[..., 3]),
            "eps_xz": self.average(0.5 * eps[..., 4]),
            "von_mises": self.average(von_mises(S)),
        }


def beam_grid(model, nx: int = 4, ny: int = 3, nz: int = 3) -> BeamGrid:
    """Output grid of ``model`` with ``nx`` axial and ``ny x nz`` section points per element.

    Parameters
    ----------
    model
        A :class:`~skfem_crbf.model.beam.BeamModel`.
    nx
        Axial points per element including both ends (>= 2).
    ny, nz
        Section points along y (width W) and z (height H), both >= 2,
        equally spaced from edge to edge.
    """
    nx, ny, nz = (_check_count(n, name) for n, name in ((nx, "nx"), (ny, "ny"), (nz, "nz")))
    beam = model.beam
    mesh = beam.mesh
    nel, nnodes = mesh.nelements, beam.nnodes

    Y, Z = np.meshgrid(np.linspace(-beam.width / 2, beam.width / 2, ny),
                       np.linspace(-beam.height / 2, beam.height / 2, nz), indexing="ij")
    sy, sz = Y.ravel(), Z.ravel()
    if ny % 2 and nz % 2:
        centroid = (ny // 2) * nz + nz // 2
        sy[centroid] = sz[centroid] = 0.0  # exact zero, linspace leaves roundoff
    else:
        centroid = sy.size
        sy, sz = np.append(sy, 0.0), np.append(sz, 0.0)
    nsec = sy.size

    xi = np.linspace(0.0, 1.0, nx)
    basis = CellBasis(mesh, type(model.elem)(), quadrature=(xi[None, :], np.full(nx, 1.0 / nx)))
    rule = build_rule(basis, model.element_coordinates(model.e0), sy, sz, np.ones(nsec), model.material.D())

    # Axial stations: the element ends are the mesh nodes (shared), the
    # interior points belong to one element.  Stations are then sorted by
    # arc length so that the merged points run along the beam.
    station = np.empty((nel, nx), dtype=np.int64)
    station[:, 0], station[:, -1] = mesh.t[0], mesh.t[1]
    station[:, 1:-1] = nnodes + np.arange(nel * (nx - 2)).reshape(nel, nx - 2)
    s_el = np.asarray(basis.global_coordinates()[0])  # (nel, nx)
    s_station = np.empty(nnodes + nel * (nx - 2))
    s_station[station] = s_el
    s_station[:nnodes] = mesh.p[0]
    order = np.argsort(s_station, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    station = rank[station]

    point_ids = (station[:, :, None] * nsec + np.arange(nsec)).reshape(nel, nx * nsec)
    npoints = order.size * nsec
    counts = np.bincount(point_ids.ravel(), minlength=npoints).astype(float)

    # hexahedra: the 8 corners of grid cell (i, jy, jz) of every element
    i, jy, jz = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1), indexing="ij")
    i, jy, jz = i.ravel(), jy.ravel(), jz.ravel()
    corners = [(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1)]  # (di, djy, djz), counter-clockwise in y-z
    local = [(i + di) * nsec + (jy + dy) * nz + (jz + dz)
             for di in (0, 1) for _, dy, dz in corners]
    local = np.stack(local, axis=1)  # (cells per element, 8)
    # (y, z) counter-clockwise seen from +x has its normal along +x = t, so
    # with the right-handed frame [t, d2, d3] the face at x then the face at
    # x + dx is VTK's positive-volume order.
    hexahedra = point_ids[:, local].reshape(-1, 8)
    hexahedron_element = np.repeat(np.arange(nel), local.shape[0])

    seg = np.stack([np.arange(nx - 1), np.arange(1, nx)], axis=1) * nsec + centroid
    lines = point_ids[:, seg].reshape(nel * (nx - 1), 2)
    line_element = np.repeat(np.arange(nel), nx - 1)

    grid = BeamGrid(model, nx, ny, nz, rule, point_ids, counts, sy, sz, centroid, s_station[order],
                    hexahedra, lines, hexahedron_element, line_element,
                    reference=np.zeros((npoints, 3)), node_station=rank[:nnodes])
    grid.reference = grid.average(np.einsum("eka,eqa->eqk", model.element_coordinates(model.e0), rule.N))
    return grid
