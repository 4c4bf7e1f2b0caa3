"""Assemble docs/peer.md from the template and the JSON file of one benchmarks.exudyn_peer run.

    python -m benchmarks.exudyn_peer --steps 1e-3 2e-3 5e-3 --json peer.json
    python -m benchmarks.page.peer_page peer.json [--out docs/peer.md]

The tables are sections of the run's JSON ``report`` (what it printed,
kept by ``benchmarks.kernels.emit``); every number of the prose is
computed from the JSON results.
"""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

from benchmarks.kernels import report_section
from skfem_crbf.studies.pages.common import fill_file, sci, page_main

HERE = Path(__file__).resolve().parent
TITLES = {"thin": "thin pendulum", "thick": "thick pendulum", "cantilever": "large cantilever"}
KEYS = {"thin": "THIN", "thick": "THICK", "cantilever": "CANT"}


def fence(text: str) -> str:
    return "```text\n" + text + "\n```"


def table_fields(d: dict) -> dict:
    """The tables and head lines of every scene and of the modelling check."""
    out = {}
    for scene, key in KEYS.items():
        out[key + "_HEAD"] = fence(report_section(d, f"{scene}_head"))
        out[key + "_RUNS"] = report_section(d, f"{scene}_runs")
        out[key + "_RATIO"] = report_section(d, f"{scene}_ratio")
        if scene != "cantilever":
            out[key + "_TOL"] = _optional(d, f"{scene}_tol")
    out["CHECK"] = _optional(d, "check")
    return out


def _optional(d: dict, section: str) -> str:
    """The tolerance and modelling checks are skipped by ``--quick`` runs (a smoke test of the page)."""
    if section not in d.get("report", {}) and "--quick" in d["command"]:
        return "(not part of a `--quick` run)"
    return report_section(d, section)


def _scene(p: dict, t_end: float) -> str:
    return (f"E = {p['E'] / 1e6:g} MPa, nu = {p['nu']:g}, {p['length']:g} m, {p['width']:g} x {p['height']:g} m, "
            f"{t_end:g} s")


def run_fields(d: dict) -> dict:
    """Machine, code, settings and references of the run."""
    from skfem_crbf.elements.registry import element_spec
    m, sc = d["machine"], d["scenes"]
    total = sum(s.get("total_time_s", 0.0) for s in sc.values())
    pend_runs = [r for k in ("thin", "thick") if k in sc for r in sc[k]["runs"]]
    res = sorted({f"{r['element']} n={r['elements']}, h {1e3 * r['h']:g} ms" for r in pend_runs
                  if r["code"] == "exudyn" and r.get("resampled")})
    ref = d["reference_case"]
    exu_ref = sc["thin"]["exudyn_reference"]
    cant = sc["cantilever"]
    tol_ours, tol_exu = d["tolerances"][0]
    return {
        "MACHINE": (f"{m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, "
                    f"scipy {m['scipy']}, scikit-fem {m['scikit-fem']}"),
        "EXUDYN": d["exudyn_version"],
        "COMMIT": d["git"]["commit"][:7],
        "COMMAND_LINE": f"`{d['command']}`",
        "DIRTY": " (with uncommitted changes)" if d["git"].get("dirty") else "",
        "LOAD": f"{m['load_average_at_start'][0]:.2f} / {m['load_average_at_end'][0]:.2f}",
        "DURATION": f"about {total / 60:.0f} min of sweeps on this machine (--quick: about 30 s)",
        "STEPS": ", ".join(f"{1e3 * h:g}" for h in sorted({r["h"] for r in pend_runs})) + " ms",
        "RESAMPLED": ("runs resampled: " + "; ".join(res)) if res else "no run needed it",
        "PENDULUM_REPEATS": d["pendulum_repeats"], "CANTILEVER_REPEATS": d["cantilever_repeats"],
        "RHO_INF": f"{d['spectral_radius']:g}", "TOL_OURS": sci(tol_ours), "TOL_EXUDYN": sci(tol_exu),
        "DT_OUT_MS": f"{1e3 * d['dt_out_s']:g}",
        "REFERENCE_CASE": (f"{element_spec(ref['element']).display_name}, {ref['elements']} elements, "
                           f"h = {1e3 * ref['options']['h']:g} ms"),
        "EXU_REF": f"{exu_ref[2]} elements, h = {1e3 * exu_ref[3]:g} ms",
        "CANT_REF_OURS": cant["reference_elements"]["ours"], "CANT_REF_EXUDYN": cant["reference_elements"]["exudyn"],
        "THIN_SCENE": _scene(d["presets"]["thin"], d["t_end_s"]),
        "THICK_SCENE": _scene(d["presets"]["thick"], d["t_end_s"]),
        "LOAD_N": sci(cant["load_N"]), "LOAD_MN": f"{cant['load_N'] / 1e6:g}",
        "THRESHOLDS": ", ".join(f"{100 * t:g} %" for t in d["thresholds"]),
        "SHEAR_FACTOR": str(Fraction(d["shear_factor"]).limit_denominator(100)),
        "CANT_SLENDERNESS": f"{d['cantilever']['length'] / d['cantilever']['width']:g}",
        "THICK_E_MPA": f"{d['presets']['thick']['E'] / 1e6:g}",
    }


def meaning(d: dict) -> str:
    """The reading of the results: ratios at equal accuracy, targets met or not."""
    def rec(scene, y, thr):
        return next(r for r in d['scenes'][scene]['equal_accuracy'] if r['yardstick'] == y and r['threshold'] == thr)
    def val(scene, thr, kind, y='own'):
        v = rec(scene, y, thr)['ratios'][kind]
        return v['ratio'] if v and v['ratio'] is not None else None
    def rt(scene, thr, kind, y='own'):
        v = val(scene, thr, kind, y)
        return f"{v:.2f}x" if v is not None else 'n/r'
    def tolv(scene, kind):
        return [x['ratio'] for x in d['scenes'][scene]['tolerances'] if x['exudyn_element'] == kind]
    def who(scene, thr, kind=None, y='own'):
        r = rec(scene, y, thr)
        return f"`{r['ours']}`" if kind is None else f"`{r['ratios'][kind]['exudyn']}`"
    def met(v):
        return 'met' if v is not None and v <= 1.0 else '**not met**'
    def speed(v):
        """'1.8x faster' / '2.3x slower' (ratio = our time / Exudyn's)."""
        if v is None:
            return 'not comparable (n/r)'
        return f"{1 / v:.1f}x faster" if v < 1 else f"{v:.1f}x slower"
    def arrow(vals):
        return ' -> '.join(f"{v:.2f}x" for v in vals)
    def trend(vals):
        if len(vals) < 2:
            return ''
        return ("Exudyn's modified Newton gains more than ours" if vals[-1] > vals[0]
                else "ours gains more than Exudyn's")

    t1, t01 = val('thin', 0.01, 'ge3d'), val('thin', 0.001, 'ge3d')
    k1, k01 = val('thick', 0.01, 'ge3d'), val('thick', 0.001, 'ge3d')
    c1, c01 = val('cantilever', 0.01, 'ge3d'), val('cantilever', 0.001, 'ge3d')
    tt, tk = tolv('thin', 'ge3d'), tolv('thick', 'ge3d')
    planar = [v for v in (val('thin', 0.01, 'ge2d'), val('thin', 0.001, 'ge2d'),
                          val('thick', 0.01, 'ge2d'), val('thick', 0.001, 'ge2d')) if v is not None]
    text = f"""The ratio is *our time / Exudyn's time* at the same error against each
    code's own converged solution (the `own` rows); below 1 we are faster.

    * **Thin pendulum against the 3D geometrically exact beam (the issue's
      target: at most 1.0x).**  At 1 % our cheapest run ({who('thin', 0.01)})
      takes {rt('thin', 0.01, 'ge3d')} the time of Exudyn's cheapest `ge3d` run
      ({who('thin', 0.01, 'ge3d')}): target {met(t1)}.  At 0.1 % the ratio is
      {rt('thin', 0.001, 'ge3d')} ({who('thin', 0.001)} against
      {who('thin', 0.001, 'ge3d')}): {met(t01)}.  The same 1 % pair, rerun once
      at the default tolerances (first row of the tolerance table), gives
      {f"{tt[0]:.2f}x" if tt else 'n/a'}.
    * **Thick pendulum against `ge3d`:** {rt('thick', 0.01, 'ge3d')} at 1 % and
      {rt('thick', 0.001, 'ge3d')} at 0.1 % ({met(k1)} / {met(k01)}).
    * **Against Exudyn's planar beam `ge2d`**: thin {rt('thin', 0.01, 'ge2d')}
      (1 %) and {rt('thin', 0.001, 'ge2d')} (0.1 %), thick
      {rt('thick', 0.01, 'ge2d')} and {rt('thick', 0.001, 'ge2d')}{
      f": we are {min(planar):.1f}-{max(planar):.1f}x slower" if planar and min(planar) > 1 else ""}.  With
      3 coordinates per node and a resultant section law it costs a small
      fraction of Exudyn's own 3D beam at the same n (compare the `ge2d` and
      `ge3d` rows); ours is a 3D continuum beam.  The cables: thin, 1 %,
      `cable3d` {rt('thin', 0.01, 'cable3d')} and `cable2d`
      {rt('thin', 0.01, 'cable2d')}; being Euler-Bernoulli beams (no shear, no
      rotary inertia) they miss the thresholds wherever their columns show
      `n/r`.
    * **Large cantilever:** against `ge3d` {rt('cantilever', 0.01, 'ge3d')}
      (1 %, {speed(c1)}) and {rt('cantilever', 0.001, 'ge3d')} (0.1 %,
      {speed(c01)}); against `ge2d` {rt('cantilever', 0.01, 'ge2d')} and
      {rt('cantilever', 0.001, 'ge2d')}.  A static solve is a handful of
      Newton iterations in both codes; ours factorises the banded tangent of
      the continuum element (12 coordinates per node) in each of them.
    * **Newton tolerances.**  Loosening both codes' tolerances by 100x and
      10^4x changes the histories by far less than the thresholds (the
      `change` columns); the ratio against `ge3d` goes thin {arrow(tt)}, thick
      {arrow(tk)}: on the thin pendulum {trend(tt)}.  The target is judged
      at the default tolerances, as each code ships.
    * **Across codes.**  The cross rows compare both codes with one
      reference.  In the thin pendulum our ECM and Exudyn converge to the same
      history, and the `exudyn` rows give {rt('thin', 0.01, 'ge3d', 'exudyn')}
      (1 %) and {rt('thin', 0.001, 'ge3d', 'exudyn')} (0.1 %) against `ge3d`.
      Where the models differ by more than the threshold (GCM with nu = 0.3;
      the thick pendulum's large strains; the cantilever's Poisson and shear
      effects) a code cannot reach the other's reference, and a run that does
      lands there by a cancelling discretisation error.

    In short: against Exudyn's 3D geometrically exact beam we are
    {speed(t1)} on the thin pendulum at 1 % and {speed(t01)} at 0.1 %,
    {speed(k1)} / {speed(k01)} on the thick pendulum and {speed(c1)} /
    {speed(c01)} on the static cantilever; against Exudyn's planar elements,
    which solve the same planar motions with a fraction of the unknowns, see
    the `ge2d` and cable columns."""
    # the text is indented with the function body: give the page its own indentation back
    return "\n".join(line[4:] if line.startswith("    ") else line for line in text.splitlines())


def page(d: dict) -> str:
    """docs/peer.md from one run's JSON results."""
    fields = {**table_fields(d), **run_fields(d), "MEANING": meaning(d)}
    return fill_file(HERE / "peer_template.md", fields)


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "the --json file of benchmarks.exudyn_peer",
                     "docs/peer.md", lambda path: page(json.loads(path.read_text())))


if __name__ == "__main__":
    raise SystemExit(main())
