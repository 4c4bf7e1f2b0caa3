"""VTK files, ParaView time series and off-screen renders of beam states.

The files are read back with meshio and pyvista (two independent readers);
field values are checked against numbers that do not go through the output
grid: the model's own tip displacement, the ANCF nodal gradients, the
linear-beam bending strain M c / (E I), the closed-form von Mises stress of
uniaxial states and the block volume L W H.
"""
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from skfem_crbf.output import FrameWriter, beam_grid, von_mises, write_beam_vtu
from skfem_crbf.scenes.paper import CANTILEVER, SMALL_LOAD, solve_cantilever

L, W, H, E_MOD, NU = (CANTILEVER[k] for k in ("length", "width", "height", "E", "nu"))
NEL = 4
# default output grid: 4 axial points per element, 3 x 3 section points
NX, NY, NZ = 4, 3, 3
N_POINTS = (NEL * (NX - 1) + 1) * NY * NZ
N_HEX = NEL * (NX - 1) * (NY - 1) * (NZ - 1)
N_LINES = NEL * (NX - 1)


@pytest.fixture(scope="module")
def cantilever():
    r = solve_cantilever("crbf18", NEL, SMALL_LOAD, "gcm")
    return r["_model"], r["_result"].e


@pytest.fixture(scope="module")
def vtu(cantilever, tmp_path_factory):
    model, e = cantilever
    return write_beam_vtu(tmp_path_factory.mktemp("vtu") / "beam.vtu", model, e)


def _point_at(points, x):
    """Index of the one row of ``points`` equal to ``x`` (to 1e-12 m)."""
    hit = np.nonzero(np.all(np.abs(points - x) < 1e-12, axis=1))[0]
    assert hit.size == 1, f"{hit.size} points at {x}"
    return int(hit[0])


def _node_gradients(model, e, node):
    """r, r_y, r_z of a node straight from the ANCF vector (no shape functions)."""
    names = model.elem.dofnames
    k = len(names)
    nodal = e[node * 3 * k:(node + 1) * 3 * k].reshape(k, 3)
    return nodal[names.index("r")], nodal[names.index("r_y")], nodal[names.index("r_z")]


def test_vtu_meshio_counts_and_tip_displacement(cantilever, vtu):
    model, e = cantilever
    m = meshio.read(vtu)
    assert m.points.shape == (N_POINTS, 3)
    assert {c.type: len(c.data) for c in m.cells} == {"hexahedron": N_HEX, "line": N_LINES}
    assert set(m.point_data) >= {"displacement", "eps_xx", "eps_xy", "eps_xz", "von_mises"}
    reference = m.points - m.point_data["displacement"]
    tip = model.beam.nnodes - 1
    i = _point_at(reference, [L, 0.0, 0.0])
    u_model = model.node_position(e, tip) - model.beam.X[tip]
    np.testing.assert_allclose(m.point_data["displacement"][i], u_model, rtol=0, atol=1e-12)
    # the centreline polyline runs through the section centroids y = z = 0
    line = next(c.data for c in m.cells if c.type == "line")
    np.testing.assert_allclose(reference[np.unique(line)][:, 1:], 0.0, atol=1e-12)


def test_vtu_pyvista_cells_and_volume(vtu):
    pv = pytest.importorskip("pyvista")
    g = pv.read(vtu)
    assert (g.n_points, g.n_cells) == (N_POINTS, N_HEX + N_LINES)
    types = np.asarray(g.celltypes)
    assert np.sum(types == pv.CellType.HEXAHEDRON) == N_HEX
    assert np.sum(types == pv.CellType.LINE) == N_LINES
    # VTK's positive-volume corner order: the undeformed hexahedra fill the
    # block L x W x H exactly, and the deformed ones are not inverted
    hexa = g.extract_cells(np.nonzero(types == pv.CellType.HEXAHEDRON)[0])
    volume = hexa.compute_cell_sizes(length=False, area=False)["Volume"]
    assert np.all(volume > 0)
    hexa.points = hexa.points - hexa.point_data["displacement"]
    volume0 = hexa.compute_cell_sizes(length=False, area=False)["Volume"]
    assert abs(volume0.sum() / (L * W * H) - 1) < 1e-12


def test_corner_position_is_the_ancf_section_field(cantilever):
    """At a node r(y, z) = r + y r_y + z r_z (Eq. 3), evaluated from the nodal values alone."""
    model, e = cantilever
    f = beam_grid(model).evaluate(e)
    reference = f["position"] - f["displacement"]
    tip = model.beam.nnodes - 1
    r, ry, rz = _node_gradients(model, e, tip)
    for y, z in ((W / 2, H / 2), (-W / 2, H / 2), (-W / 2, -H / 2)):
        i = _point_at(reference, [L, y, z])
        np.testing.assert_allclose(f["position"][i], r + y * ry + z * rz, rtol=0, atol=1e-12)


def test_bending_strain_matches_linear_beam():
    """ECM (no Poisson locking): eps_xx at mid-span = +-M c / (E I), M = P L / 2.

    Mid-span, not the clamp: the ANCF clamp also fixes r_y and r_z, which
    suppresses shear and section warping in the first element, so the
    clamp fibre strain approaches M c / (E I) only as about 1 - 0.5 / n
    (0.875 at 4 elements).  Measured mid-span error: 3e-5; tolerance 1e-3.
    """
    r = solve_cantilever("crbf18", NEL, SMALL_LOAD, "ecm")
    model, e = r["_model"], r["_result"].e
    grid = beam_grid(model)
    eps = grid.evaluate(e)["eps_xx"]
    expected = SMALL_LOAD * (L / 2) * (W / 2) / (E_MOD * H * W**3 / 12)
    mid = NEL // 2
    assert abs(eps[grid.point_index(mid, W / 2, 0.0)] / expected - 1) < 1e-3
    assert abs(eps[grid.point_index(mid, -W / 2, 0.0)] / -expected - 1) < 1e-3


def test_von_mises_closed_forms():
    s = 123.0
    states = np.array([[s, 0, 0, 0, 0, 0],       # uniaxial stress: |s|
                       [0, 0, -s, 0, 0, 0],
                       [0, 0, 0, s, 0, 0],       # pure shear: sqrt(3) s
                       [s, s, s, 0, 0, 0]])      # hydrostatic: 0
    np.testing.assert_allclose(von_mises(states), [s, s, np.sqrt(3) * s, 0.0], rtol=1e-14, atol=1e-12)


def test_von_mises_at_the_clamp_is_uniaxial_strain(cantilever):
    """At the clamp r_x, r_y, r_z are fixed, so eps = (eps_xx, 0, ...):
    S = (lam + 2 mu, lam, lam) eps_xx and von Mises = 2 mu |eps_xx| = E / (1 + nu) |eps_xx|."""
    model, e = cantilever
    grid = beam_grid(model)
    f = grid.evaluate(e)
    for y in (W / 2, -W / 2):
        i = grid.point_index(0, y, H / 2)
        assert abs(f["eps_xx"][i]) > 1e-5
        assert abs(f["von_mises"][i] / (E_MOD / (1 + NU) * abs(f["eps_xx"][i])) - 1) < 1e-6


def test_point_data_extra_and_bad_input(cantilever, tmp_path):
    model, e = cantilever
    extra = np.arange(N_POINTS, dtype=float)
    m = meshio.read(write_beam_vtu(tmp_path / "x.vtu", model, e, {"ids": extra}))
    np.testing.assert_array_equal(m.point_data["ids"], extra)
    with pytest.raises(ValueError, match="shape"):
        write_beam_vtu(tmp_path / "y.vtu", model, e, {"ids": extra[:-1]})
    with pytest.raises(ValueError, match="clashes"):
        write_beam_vtu(tmp_path / "y.vtu", model, e, {"eps_xx": extra})
    with pytest.raises(ValueError, match=".vtu"):
        write_beam_vtu(tmp_path / "y.vtk", model, e)
    with pytest.raises(ValueError, match="reduced vector"):
        write_beam_vtu(tmp_path / "y.vtu", model, model.p0)


def _states(model, e, n):
    """n states from the reference to e (a stand-in for a time history)."""
    return [model.e0 + s * (e - model.e0) for s in np.linspace(0.0, 1.0, n)]


def test_frame_writer_pvd_time_series(cantilever, tmp_path):
    pv = pytest.importorskip("pyvista")
    model, e = cantilever
    times = [0.0, 0.05, 0.1]
    with FrameWriter(tmp_path, model) as w:
        for t, s in zip(times, _states(model, e, 3)):
            w.write(t, s)
    reader = pv.get_reader(str(tmp_path / "frames.pvd"))
    assert reader.time_values == pytest.approx(times, abs=1e-15)
    reader.set_active_time_value(times[-1])
    last = reader.read()[0]
    assert (last.n_points, last.n_cells) == (N_POINTS, N_HEX + N_LINES)
    tip = model.beam.nnodes - 1
    i = _point_at(last.points - last.point_data["displacement"], [L, 0.0, 0.0])
    np.testing.assert_allclose(last.point_data["displacement"][i],
                               model.node_position(e, tip) - model.beam.X[tip], atol=1e-12)
    # the first frame is the reference: zero displacement everywhere (meshio reads each frame)
    first = meshio.read(tmp_path / "frames_00000.vtu")
    assert np.abs(first.point_data["displacement"]).max() < 1e-14


def test_interrupted_run_keeps_written_frames(cantilever, tmp_path):
    pv = pytest.importorskip("pyvista")
    model, e = cantilever
    w = FrameWriter(tmp_path, model)
    for t, s in zip([0.0, 0.5], _states(model, e, 2)):
        w.write(t, s)
    # not closed, as after Ctrl-C: the collection on disk is complete XML
    sets = ET.parse(tmp_path / "frames.pvd").getroot().findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.0, 0.5]
    assert all((tmp_path / d.get("file")).is_file() for d in sets)
    assert pv.get_reader(str(tmp_path / "frames.pvd")).time_values == pytest.approx([0.0, 0.5])
    assert not list(tmp_path.glob("*.tmp"))


def _not_blank(rgb, background=(255, 255, 255)):
    """Fraction of non-background pixels and number of distinct colours."""
    rgb = np.asarray(rgb)[..., :3]
    fraction = np.any(rgb != np.array(background), axis=-1).mean()
    return fraction, len(np.unique(rgb.reshape(-1, 3), axis=0))


def test_render_static_png_is_not_blank(cantilever, tmp_path):
    pytest.importorskip("pyvista")
    from PIL import Image
    from skfem_crbf.output import render_static_png
    model, e = cantilever
    path = render_static_png(tmp_path / "beam.png", model, e, window_size=(600, 350), warp=200.0)
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape == (350, 600, 3)
    fraction, colours = _not_blank(img)
    assert fraction > 0.02 and colours > 50
    # the diverging eps_xx map shows tension (red) and compression (blue)
    r, g, b = (img[..., k].astype(int) for k in range(3))
    assert np.sum((r - b > 80) & (r > 150)) > 100 and np.sum((b - r > 80) & (b > 150)) > 100


def test_render_animation_gif_frames(cantilever, tmp_path):
    pytest.importorskip("pyvista")
    from PIL import Image
    from skfem_crbf.output import render_animation
    model, e = cantilever
    path = render_animation(tmp_path / "anim.gif", model, _states(model, e, 3), [0.0, 0.1, 0.2],
                            field="displacement", window_size=(400, 240))
    with Image.open(path) as gif:
        assert gif.n_frames == 3
        frames = []
        for k in range(3):
            gif.seek(k)
            frames.append(np.asarray(gif.convert("RGB")))
    assert all(_not_blank(f)[0] > 0.02 for f in frames)
    assert np.any(frames[0] != frames[2])


def test_slender_beams_are_drawn_with_a_magnified_section():
    # the thin pendulum's 2 cm section is drawn at least 4 % of its 1 m length; the centreline stays put
    import numpy as np
    from skfem_crbf.output.fields import beam_grid
    from skfem_crbf.output.render import MIN_SECTION_FRACTION, _magnify_section, section_scale_for
    from skfem_crbf.scenes.paper import pendulum_system
    m = pendulum_system("ancf24", 4, "thin").model
    scale = section_scale_for(m)
    assert scale == pytest.approx(MIN_SECTION_FRACTION * 1.0 / 0.02)
    grid = beam_grid(m)
    pts = _magnify_section(grid, grid.reference, scale).reshape(-1, grid.section_y.size, 3)
    ref = grid.reference.reshape(pts.shape)
    np.testing.assert_allclose(pts[:, grid.centroid], ref[:, grid.centroid])
    width = np.ptp(pts[0, :, 1])
    assert width == pytest.approx(scale * 0.02)
    with pytest.raises(ValueError, match="section_scale"):
        section_scale_for(m, 0.0)
