"""Seeded fuzz of bad and extreme input: a one-line error that names the input, or a correct result.

Each case has its own seed (family, index); ``--fuzz-cases 3000`` runs more (the same first ones), a third with
no bad input.  ``clean``: a ValueError (TypeError: wrong kind of object) or solver failure from a ``raise`` of
skfem_crbf with a message; command line: exit 1 or 2 and one ``skfem-crbf: error:`` line.  ``ok``: finite and
passing the family's oracle (static scale invariance, orthonormal frames, energy balance, VTK read back).
Asserted absent: ``traceback``, ``silent`` (fails its oracle) and ``hang`` (over its wall-time budget).
"""
import contextlib
import csv
import io
import json
import linecache
import math
import re
import signal
import time
import warnings
from importlib.metadata import version
from pathlib import Path

import meshio
import numpy as np
import pytest

import skfem_crbf
from skfem_crbf import (ELEMENTS, BeamModel, BeamSystem, Material, arc_beam, ecm_split, gravity, nodal_moment,
                        point_load, simulate, solve_static, straight_beam, write_beam_vtu)
from skfem_crbf.cli import build_parser, main
from skfem_crbf.kinematics.rotations import ROTATIONS
from skfem_crbf.scenes.paper import pendulum_system, solve_cantilever
from skfem_crbf.solvers.errors import IntegrationError, StaticSolveError
from skfem_crbf.studies.advisor import _scene
from skfem_crbf.studies.cases import normalize

SEED, PACKAGE = 20261215, str(Path(skfem_crbf.__file__).parent)
HARD_LIMIT, CLI_BUDGET = 60.0, 10.0  # s: an alarm ends a case that hangs; the soft budget is per case
NAN, INF, EL = float("nan"), float("inf"), list(ELEMENTS)
NUMBERS = [0, -1, -0.0, 1e-300, 1e300, NAN, INF, -INF, True, False, None, "1", "abc", [1.0], (1, 2), {}, 1 + 2j,
           np.float64(NAN), np.array([1.0, 2.0]), 2.5, 10 ** 6, 5e-324, -1e300]
COUNTS = [0, -1, 2.5, True, None, "3", 1e9, 10 ** 12, NAN, INF, [2], np.int64(-3), 1.5, 1e-300]
VECTORS = [(0, 0, 0), (NAN, 0, 0), (1, 2), (1, 2, 3, 4), "abc", None, [[1, 2, 3]], (1e300, 1e300, 1e300),
           (1e-320, 0, 0), (True, False, True), ({}, 1, 2), (INF, 1, 1), 7.0]
NAMES = ["", "ANCF24", "x", None, 3, ["ancf24"], {"a": 1}, "ancf24 ", "gcm ", "y ", "thin\n"]
INDICES = [[0.5], [-1], [10 ** 6], [[0, 1], [2]], "a", None, [True, False], [NAN], [1e300], [[0], [1, 2]], 0.5]
ARGS = ["0", "-1", "nan", "inf", "-inf", "1e-300", "1e300", "abc", "", "1.5", "1000000000", "True", "0x10", "1e"]
RATES, _rate = (0.0, 0.0, 0.3, 0.6, 1.0, 1.5), [1.0]  # per case: how often its inputs are bad


def pick(rng, pool):
    return pool[int(rng.integers(len(pool)))]


def maybe(rng, valid, pool, p=0.3):
    """``valid``, or with probability ``p`` (times the case's rate) a value from ``pool``."""
    return pick(rng, pool) if rng.random() < p * _rate[0] else valid


def finite(*values, ok=True, why=""):
    """Assert that every value is finite (and ``ok``, else ``why``)."""
    for v in values:
        a = np.asarray(v, dtype=float)
        assert np.all(np.isfinite(a)), f"non-finite result {a.ravel()[:4]}"
    assert ok, why


# ------------------------------------------------------------------ API families: (call, oracle, budget, what)
def api_material(rng, tmp):
    args = [maybe(rng, float(10 ** rng.uniform(3, 12)), NUMBERS + [1e-200, 1e200]),
            maybe(rng, float(rng.uniform(-0.9, 0.49)), NUMBERS + [0.5, -1.0]), maybe(rng, 7800.0, NUMBERS)]
    k2 = maybe(rng, 5 / 6, NUMBERS, 0.1)

    def check(r):
        finite(r[0].lam, r[0].mu, *r[1], ok=np.linalg.eigvalsh(r[0].D()).min() > 0, why="D not positive definite")
    return lambda: (lambda m: (m, ecm_split(m, k2)))(Material(*args)), check, 2.0, (args, k2)


def api_geometry(rng, tmp):
    L, n = maybe(rng, float(10 ** rng.uniform(-3, 3)), NUMBERS), maybe(rng, int(rng.integers(1, 5)), COUNTS)
    W, H = maybe(rng, 0.1, NUMBERS), maybe(rng, 0.05, NUMBERS, 0.2)
    kw = {k: maybe(rng, v, VECTORS, 0.2) for k, v in zip(("origin", "direction", "normal"),
                                                           ((0.0, 0.0, 0.0), *map(tuple, rng.normal(size=(2, 3)))))}
    arc = dict(center=kw["origin"], start=kw["direction"], plane_normal=kw["normal"]) if rng.random() < 0.3 else None
    angle = maybe(rng, 1.0, NUMBERS)
    call = (lambda: arc_beam(L, angle, n, W, H, **arc)) if arc else (lambda: straight_beam(L, n, W, H, **kw))

    def check(b):
        finite(b.X, b.frames)
        F = b.frames
        assert np.abs(np.einsum("nki,nkj->nij", F, F) - np.eye(3)).max() < 1e-12, "frames not orthonormal"
        assert np.all(np.linalg.det(F) > 0), "frames not right-handed"
        if not arc:
            assert abs(np.linalg.norm(b.X[-1] - b.X[0]) / b.length - 1) < 1e-12, "end points not a length apart"
    return call, check, 2.0, (L, n, W, H, arc or kw)


def api_model(rng, tmp):
    beam = straight_beam(1.0, int(rng.integers(1, 3)), 0.1, 0.05)
    kw = {k: maybe(rng, v, pool, 0.15) for k, v, pool in (
        ("element", pick(rng, EL), NAMES), ("model", "gcm", NAMES), ("rotation", None, NAMES),
        ("axial_points", None, COUNTS + [100000]), ("section_points", (3, 3), [(0, 3), (2,), "ab", None, (2.5, 2)]),
        ("integration", "full", NAMES), ("k2", 5 / 6, NUMBERS), ("kernel", "gram", NAMES),
        ("rotation_frame", "reference", NAMES))}
    material = maybe(rng, Material(1e9, 0.3, 1000.0), [None, 1e9, "steel"], 0.1)

    def check(m):
        M = m.mass_matrix().toarray()
        finite(m.e0, m.p0, M, ok=np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max(), why="mass matrix not symmetric")
    return lambda: BeamModel(beam, material=material, **kw), check, 3.0, kw


def _small_model(rng, rho=1000.0):
    return BeamModel(straight_beam(1.0, int(rng.integers(1, 3)), 0.1, 0.05), pick(rng, EL), Material(1e9, 0.3, rho))


def api_loads(rng, tmp):
    """Loads, systems (fixed DOFs and loads) and VTK files of extreme states on a small model."""
    m = _small_model(rng, maybe(rng, 1000.0, [0.0], 0.1))
    node, vec = maybe(rng, m.beam.nnodes - 1, COUNTS + INDICES), maybe(rng, (0.0, -1.0, 0.0), VECTORS)
    kind, follower = pick(rng, ["point", "gravity", "moment", "system", "vtk"]), maybe(rng, False, [1, None, "yes"])
    fixed = maybe(rng, m.spherical_joint(0), INDICES + [list(range(m.n_p)), []], 0.5)
    loads = maybe(rng, gravity(m, (0, -9.81, 0)), [None, "gravity", [1, 2], 3.0], 0.2)
    e = pick(rng, [m.e0 * 10.0 ** rng.uniform(-300, 300), m.e0 + rng.normal(size=m.n_e) * 10.0 ** rng.uniform(-3, 2),
                   np.full(m.n_e, NAN), m.e0[:5], "abc", None, m.p0, m.e0 * 1e200, m.e0 * 1e-300])
    path = maybe(rng, tmp / f"b{rng.integers(1e9)}.vtu", [tmp / "x.txt", "/proc/forbidden/x.vtu", ""], 0.15)
    call = {"point": lambda: point_load(m, node, vec), "gravity": lambda: gravity(m, vec),
            "moment": lambda: nodal_moment(m, node, vec, follower=follower),
            "system": lambda: BeamSystem(m, fixed, loads), "vtk": lambda: meshio.read(write_beam_vtu(path, m, e))}[kind]
    check = {"system": lambda s: finite(s.M.data), "vtk": lambda mesh: finite(mesh.points, *mesh.point_data.values())
             }.get(kind, lambda load: finite(load.force(m.e0, 0.0)))
    return call, check, 2.0, (kind, node, vec, fixed, loads, type(e).__name__, str(path))


def api_static(rng, tmp):
    """Scale invariance: lengths x a, E x b, load x b a^2: displacements x a (below buckling, 3.5e7 N: one answer)."""
    el, n, model, P0 = pick(rng, EL), int(rng.integers(1, 3)), pick(rng, ["gcm", "ecm"]), 10 ** rng.uniform(2, 7.3)
    a, b = (1.0, 1.0) if rng.random() < 0.2 else (float(10 ** rng.uniform(-4, 4)), float(10 ** rng.uniform(-9, 9)))

    def solve(a, b, **kw):
        m = BeamModel(straight_beam(2 * a, n, 0.5 * a, 0.1 * a), el, Material(2e11 * b, 0.3), model)
        tip, fixed = m.beam.nnodes - 1, kw.pop("fixed", m.clamp(lambda x: np.isclose(x[0], 0.0)))
        r = solve_static(m, point_load(m, tip, [0.0, -P0 * b * a * a, 0.0]), fixed, **kw)
        return r, (m.node_position(r.e, tip) - m.node_position(m.e0, tip)) / a
    nan_start = np.full(BeamModel(straight_beam(1, n, 0.1, 0.1), el, Material(1, 0.3)).n_p, NAN)  # the right size
    kw = {k: v for k, v in zip(("fixed", "load_steps", "p_start"), (maybe(rng, None, INDICES, 0.15), maybe(
        rng, None, COUNTS, 0.1), maybe(rng, None, VECTORS + [nan_start], 0.1))) if v is not None}

    def check(result):
        r, u = result
        finite(r.p, r.e, u)
        try:
            ref = solve(1.0, 1.0)[1]
        except StaticSolveError:
            return  # the reference fails as well: nothing to compare
        assert np.abs(u - ref).max() <= 1e-6 * np.abs(ref).max() + 1e-12, \
            f"scaled solution {u[1]:.9e} differs from the reference {ref[1]:.9e} (a={a:.3g}, b={b:.3g})"
    return lambda: solve(a, b, **kw), check, 5.0, (el, n, model, P0, a, b, list(kw))


def api_dynamics(rng, tmp):
    integ = maybe(rng, pick(rng, ["genalpha", "adams"]), NAMES, 0.1)
    opts = {"genalpha": [("h", 2e-3, NUMBERS + [1e-9, 0.02]), ("rho_inf", 0.8, NUMBERS + [1.5]),
                         ("tol", 1e-9, NUMBERS + [0.0, 1e-30]), ("max_iter", 12, COUNTS),
                         ("h_min", None, NUMBERS + [0.0]), ("rebuild_rate", 0.3, NUMBERS)],
            "adams": [("rtol", 1e-6, NUMBERS + [1e-300]), ("atol", 1e-8, NUMBERS + [1e-300]),
                      ("max_step", 0.0, NUMBERS), ("max_steps", 2_000_000, COUNTS), ("min_step", 0.0, NUMBERS)]}
    options = {k: maybe(rng, v, pool, 1.0) for k, v, pool in opts.get(integ if isinstance(integ, str) else "", [])
               if rng.random() < 0.2}
    options.update({"foo": 1.0} if rng.random() < 0.05 * _rate[0] else {})
    t_end, dt_out = maybe(rng, 0.02, NUMBERS + [1e6, 1e-300], 0.2), maybe(rng, 0.01, NUMBERS + [1e-300, 1, 0.005], 0.2)
    extra = {k: pick(rng, pool) for k, pool in (("v0", VECTORS), ("p_start", VECTORS), ("blowup", NUMBERS),
             ("step_limit", COUNTS + [10]), ("sensors", [3, [1], "x"]), ("callback", [3, "x"]))
             if rng.random() < _rate[0] / 25}
    system = pendulum_system(pick(rng, EL), 1, pick(rng, ["thin", "thick"]))

    def check(r):
        finite(r.times, r.q, r.v, *r.history.values())
        E, swing = r.history["energy_total"], max(float(np.ptp(r.history["energy_potential"])), 1e-15)
        assert np.abs(E - E[0]).max() <= 0.05 * swing, f"energy changes {np.ptp(E):.3g} J, swing {swing:.3g} J"
    return lambda: simulate(system, t_end, dt_out, integ, **extra, **options), check, 5.0, \
        (integ, t_end, dt_out, options, list(extra))


CASE_POOL = {"preset": ["thick", "medium", None, 3, {"E": 1}, {"E": "x", "nu": 0.3}], "element": NAMES,
             "elements": COUNTS + [None], "integrator": NAMES, "t_end": NUMBERS, "dt_out": NUMBERS,
             "gravity_axis": NAMES, "model": NAMES, "rotation": NAMES,
             "options": ["x", None, [], {"foo": 1}, {"rtol": 1e-3}, {"h": -1}, {"h": "a"}, {"h": None}, {"h": True}]}
SCENE = {"E": 2e6, "nu": 0.0, "rho": 5400.0, "length": 2.0, "width": 0.1, "height": 0.1, "model": "gcm"}
SCENES = ['"x"', "[1]", "null", "{}", '{"kind": "cantilever"}', "{", "", "\x00\xff", "3", json.dumps(SCENE),
          json.dumps({**SCENE, "E": -1}), json.dumps({**SCENE, "rho": 0, "length": "2", "model": "x"}),
          json.dumps({**SCENE, "foo": 1})]


def _random_case(rng):
    case = {"preset": "thick", "element": pick(rng, EL), "elements": 1, "t_end": 0.02, "dt_out": 0.01}
    case.update({k: pick(rng, pool) for k, pool in CASE_POOL.items() if rng.random() < 0.12 * _rate[0]})
    return {**case, "foo": 1} if rng.random() < 0.03 * _rate[0] else case


def api_cases(rng, tmp):
    """Sweep cases (normalize) and advisor scene files (_scene)."""
    if rng.random() < 0.35:
        path, text = tmp / f"scene{rng.integers(1e9)}.json", pick(rng, SCENES)
        path.write_bytes(text.encode("latin-1"))
        arg = maybe(rng, str(path), [None, 3, str(tmp), "nope", "pendulum-thin"], 0.15)
        return lambda: _scene(arg), lambda r: normalize({"preset": r[1]["preset"]}), 1.0, text[:40]
    case = _random_case(rng) if rng.random() < 0.9 else pick(rng, [None, "case", [1], 3])

    def check(c):
        assert isinstance(c["elements"], int) and c["elements"] >= 1 and isinstance(c["options"], dict)
        assert 0 < c["dt_out"] <= c["t_end"] and math.isfinite(c["t_end"])
    return lambda: normalize(case), check, 1.0, case


def api_scenes(rng, tmp):
    """The paper's scenes: solve_cantilever and pendulum_system."""
    if rng.random() < 0.5:
        kw = {k: maybe(rng, v, pool, 0.15) for k, v, pool in (
            ("element", pick(rng, EL), NAMES), ("elements", int(rng.integers(1, 3)), COUNTS),
            ("load", float(10 ** rng.uniform(2, 7)), NUMBERS), ("model", "gcm", NAMES), ("load_steps", None, COUNTS),
            ("branch", "primary", NAMES), ("direction", (1.0, 0.0, 0.0), VECTORS),
            ("normal", (0.0, 1.0, 0.0), VECTORS))}
        return lambda: solve_cantilever(**kw), lambda r: finite(r["tip_displacement"]), 5.0, kw
    kw = {k: maybe(rng, v, pool, 0.15) for k, v, pool in (
        ("element", pick(rng, EL), NAMES), ("elements", 1, COUNTS), ("preset", "thin", CASE_POOL["preset"]),
        ("gravity_axis", "y", NAMES), ("model", None, NAMES), ("rotation", None, NAMES))}
    return lambda: pendulum_system(**kw), lambda s: finite(s.p_ref), 3.0, kw


# ------------------------------------------------------------------ command-line families: argv
def _dir(rng, tmp):
    return maybe(rng, str(tmp / f"o{rng.integers(1e9)}"), ["", "/proc/forbidden/dir", str(tmp / "afile"), " "], 0.1)


def _override(rng, argv, options, p):
    for opt, pool in options.items():
        if rng.random() < p * _rate[0]:
            v = pick(rng, pool)
            argv += [opt] + (list(v) if isinstance(v, tuple) else [v])
    return argv


def cli_cantilever(rng, tmp):
    return _override(rng, ["cantilever", "--elements", "2"], {
        "--element": NAMES[:3] + EL, "--elements": ARGS + ["1", "3"], "--load": ARGS + ["6.25e7", "-1e4", "1e-12"],
        "--model": ["x", "ecm"], "--load-steps": ["0", "-1", "1.5", "3", "1000000"],
        "--axial-points": ARGS + ["2", "50", "100000"], "--section-points": [("0", "3"), ("100000", "100000"), ("2",)],
        "--rotation": ["x"] + list(ROTATIONS), "--integration": ["selective", "x"], "--branch": ["buckled", "x"],
        "--json": [()], "--vtk": [str(tmp / "c.vtu"), str(tmp / "c.txt"), "", "/proc/forbidden/c.vtu"]}, 0.2)


def cli_pendulum(rng, tmp):
    argv = ["pendulum", "--out", _dir(rng, tmp), "--quiet", "--t-end", "0.02", "--elements", "1"]
    return _override(rng, argv + (["--no-vtk"] if rng.random() < 0.7 else []), {
        "--element": EL + ["x"], "--elements": ARGS + ["2"], "--preset": ["thick", "x"], "--integrator": ["adams", "x"],
        "--t-end": ARGS + ["1e6", "0.01"], "--dt-out": ARGS + ["0.005", "0.03"], "--gravity-axis": ["z", "x"],
        "--model": ["ecm", "x"], "--rotation": list(ROTATIONS) + ["x"], "--integration": ["selective"],
        "--h": ARGS + ["1e-9", "0.01"], "--rho-inf": ARGS + ["1", "0.5"], "--rtol": ARGS + ["1e-12"],
        "--atol": ARGS + ["1e-20"], "--max-steps": ARGS + ["10", "3"], "--frame-every": ARGS + ["1"],
        "--out": ["", "/proc/forbidden/dir", str(tmp / "afile")]}, 0.12)


def cli_sweep(rng, tmp):
    path, r = tmp / f"cases{rng.integers(1e9)}.json", rng.random()
    text = pick(rng, ["", "{", "null", '"x"', "{}", "3", "[1, 2]", "\x00\xff\xfe"]) if r < 0.15 else \
        json.dumps([_random_case(rng) for _ in range(int(rng.integers(1, 4)))], default=str)
    path.write_bytes(text.encode("latin-1"))
    argv = ["sweep", "--cases", maybe(rng, str(path), ["", "/nonexistent.json", str(tmp)], 0.05)]
    argv += ["--out", _dir(rng, tmp)] + (["--timed"] if rng.random() < 0.7 else ["--workers"])
    return argv + ([] if argv[-1] == "--timed" else [pick(rng, ["0", "-1", "1", "abc", "2.5", "2"])])


def cli_misc(rng, tmp):
    scene = tmp / f"scene{rng.integers(1e9)}.json"
    scene.write_bytes(pick(rng, SCENES).encode("latin-1"))  # advise: a valid scene gets a bad tolerance or quantity
    return pick(rng, [
        "", "--version", "--help", "frobnicate", "cantilever --elements", "tables --out=", "pendulum --no", "sweep -x",
        "tables --tables table9 --out {D}", "paper --quick --full --out {D}", "stability --parts e --out {D}",
        "cpu-times --elements {A} --out {D}", "convergence --counts {C} --out {D}", "solid-cantilever --mesh {M}",
        "convergence --t-end {A} --counts x=1 --out {D}", "solid-cantilever --mesh 2 1 1 --poisson {P}",
        "solid-cantilever --mesh 2 1 1 --load-steps 1 --grading {A}", "advise --scene {S} --tol {T}",
        "advise --scene nope", "advise --scene {S} --quantity x", "advise --scene {S} --quantity TIP --chart /proc/x",
    ]).format(A=pick(rng, ARGS) or "-", D=_dir(rng, tmp) or "/proc/forbidden/x", S=scene,
              C=pick(rng, ["ancf24=0", "ancf25=1", "ancf24=", "ancf24=1.5", "=1", "ancf24=a"]),
              M=" ".join(pick(rng, ["0", "-1", "2", "1", "100000", "a"]) for _ in range(3)),
              P=pick(rng, ["0.49", "0.5", "nan", "-1"]), T=pick(rng, ["0", "2", "nan", "-1", "abc"])).split()


def cli_run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def cli_check(argv):
    def check(result):
        rc, out, err = result
        shown = [x for x in (ln.split("\r")[-1].strip() for ln in err.split("\n"))  # as a terminal shows them
                 if x and not x.startswith("skfem-crbf: warning: ")]
        assert rc == 0 or (rc in (1, 2) and len(shown) == 1 and shown[0].startswith("skfem-crbf: error: ")
                           and len(shown[0]) > 25), f"exit {rc}, not one error line: {shown[:3]}"
        assert rc != 0 or not shown, f"exit 0 with stderr {shown[:2]}"
        assert not re.search(r"\b(nan|inf|infinity)\b", out, re.I), f"non-finite output {out[:200]!r}"  # ok or not
        if argv[:1] == ["pendulum"] and rc == 0:
            with open(Path(argv[len(argv) - argv[::-1].index("--out")]) / "history.csv") as fh:  # the last --out
                finite([[float(x) for x in row] for row in list(csv.reader(fh))[1:]])
    return check


def _deliberate(exc) -> bool:
    """An exception of ours: raised by a ``raise`` of skfem_crbf with a message (or an OSError naming its file)."""
    tb = exc.__traceback__
    while tb.tb_next is not None:
        tb = tb.tb_next
    name = tb.tb_frame.f_code.co_filename  # where it was raised
    return (isinstance(exc, OSError) and bool(exc.filename)) or (
        isinstance(exc, (ValueError, TypeError, StaticSolveError, IntegrationError)) and bool(str(exc).strip())
        and name.startswith(PACKAGE) and linecache.getline(name, tb.tb_lineno).strip().startswith("raise"))


class _Hang(BaseException):
    """Raised by the alarm in a case that runs past HARD_LIMIT."""


def run_one(family, rng, tmp):
    """(outcome, detail) of one case."""
    _rate[0], cli = pick(rng, RATES), family.startswith("cli_")
    made = FAMILIES[family][0](rng, tmp)
    call, check, budget, what = ((lambda: cli_run(made)), cli_check(made), CLI_BUDGET, made) if cli else made
    old = signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(_Hang()))
    signal.setitimer(signal.ITIMER_REAL, HARD_LIMIT)
    t0, error, result = time.perf_counter(), None, None
    try:  # warnings (overflow in NumPy, element rotation) are not outcomes
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = call()
    except (Exception, _Hang) as exc:  # noqa: BLE001 - classifying every outcome is the point
        error = exc
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    elapsed, what = time.perf_counter() - t0, repr(what)[:200]
    if isinstance(error, _Hang) or elapsed > budget:
        return "hang", f"{elapsed:.1f} s > {budget} s: {what}"
    if error is not None:  # the command line must catch everything itself
        return ("clean", "") if not cli and _deliberate(error) else \
            ("traceback", f"{type(error).__name__}: {str(error)[:150]} <- {what}")
    try:
        check(result)
    except Exception as exc:  # noqa: BLE001 - an oracle that fails, or cannot run (no history.csv)
        return ("traceback" if cli and "error line" in str(exc) else "silent"), f"{str(exc)[:200]} <- {what}"
    return ("clean" if cli and result[0] else "ok"), ""


FAMILIES = {f.__name__: (f, w) for f, w in [
    (api_material, 1), (api_geometry, 2), (api_model, 2), (api_loads, 3), (api_static, 3), (api_dynamics, 3),
    (api_cases, 3), (api_scenes, 2), (cli_cantilever, 2), (cli_pendulum, 2), (cli_sweep, 1), (cli_misc, 3)]}


@pytest.mark.parametrize("family", list(FAMILIES))
def test_fuzz(family, fuzz_cases, tmp_path, capsys):
    n = max(1, round(fuzz_cases * FAMILIES[family][1] / sum(w for _, w in FAMILIES.values())))
    (tmp_path / "afile").write_text("a file, not a folder")
    counts, problems = {}, []
    for i in range(n):
        outcome, detail = run_one(family, np.random.default_rng([SEED, list(FAMILIES).index(family), i]), tmp_path)
        counts[outcome] = counts.get(outcome, 0) + 1
        if outcome in ("traceback", "silent", "hang"):
            problems.append(f"{family}#{i} {outcome}: {detail}")
    with capsys.disabled():
        print(f"\n{family}: {n} cases, " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    assert not problems, f"{len(problems)} of {n} cases:\n" + "\n".join(problems[:25])


@pytest.mark.parametrize("argv, code, words", [
    ("", 2, "choose a command"), ("cpu-times --elements 0 --out {d}", 2, "got 0"), ("pendulum --out=", 2, "folder"),
    ("cantilever --elements 1000000000", 1, "GB of memory"), ("cantilever --axial-points 100000", 1, "GB of memory"),
    ("sweep --cases {d}/c.json --out {d} --workers 0", 2, "--workers"), ("advise --scene {d}/c.json", 1, "JSON object"),
    ("pendulum --dt-out 1e-300 --out {d}", 1, "--max-steps"), ("pendulum --h 1e-9 --out {d}", 1, "--max-steps"),
    ("pendulum --t-end 1e6 --out {d}", 1, "--max-steps"), ("pendulum --integrator adams --atol 1e-300 --out {d}", 1,
                                                            "atol"),
    ("sweep --cases {d}/c.json --out {d}", 2, "c.json: case 2: options: must be an object")])
def test_the_reported_failures_are_one_line_errors(argv, code, words, tmp_path, cli_error):
    """The failures the first fuzz found (hangs, memory errors, silent exits) end in their one-line error, fast."""
    (tmp_path / "c.json").write_text(json.dumps([{"elements": 1}, {"options": "fast"}]))
    t0 = time.perf_counter()
    assert words in cli_error(argv.replace("{d}", str(tmp_path)).split(), code)
    assert time.perf_counter() - t0 < 10.0


def test_version_and_every_option_has_help_and_default(capsys):
    assert main(["--version"]) == 0 and capsys.readouterr().out.strip() == f"skfem-crbf {version('skfem-crbf')}"
    commands = build_parser()._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        for action in (a for a in sub._actions if a.option_strings and a.dest != "help"):
            assert action.help, f"{name} {action.option_strings[0]} has no help"
            if not action.required and action.default is not False:  # flags are off unless given
                assert "default" in sub._get_formatter()._get_help_string(action), (name, action.dest)
    assert all(k in commands["sweep"].format_help() for k in ("dt_out", "options", "gravity_axis"))
