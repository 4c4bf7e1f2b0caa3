"""Brute-force check of the advisor: every element and integration option at the paper's element counts.

    python -m benchmarks.advisor_sweep --json FILE [--charts docs/img] [--scenes ...] [--tols 0.01 0.001]
    python -m benchmarks.page.advisor_page FILE [--out docs/advisor_results.md]

For each scene the sweep runs all five elements with both integration
options (``full``, the paper's rules, and ``selective``) at the paper's
element counts (1, 5, 15, 25, 35, 45, 55; the linear elements also 75 and
95), one case at a time, measures each one's error against the fine ANCF24
reference and its wall time, and finds the cheapest configuration that
meets each tolerance, once among the ``full`` rows and once among all.
Then ``advise(..., verify=True)`` runs twice with fresh caches, with
``integration='full'`` and ``'both'``, and the tables compare: verified
error <= tol, the recommendation's time against the brute-force cheapest of
the same options (acceptance: at most 2x), the advisor's probe time against
the sweep of those options (acceptance: at most 1/5), and what the
selective option changes in the pick.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from skfem_crbf.elements.registry import ELEMENTS, element_spec
from skfem_crbf.forces.integration import INTEGRATIONS
from skfem_crbf.output.tables import markdown_table
from skfem_crbf.studies.advisor import SCENES, advise
from skfem_crbf.studies.advisor_models import error, evaluate, reference_value, scene_spec
from skfem_crbf.studies.versioning import code_version

COUNTS = (1, 5, 15, 25, 35, 45, 55)
#: a static solve takes milliseconds, where one timing is mostly the machine's noise: the sweep's rows and the
#: advised configuration are timed as the best of this many solves (the advisor's own probes, once each)
STATIC_REPEATS = 3
#: the linear elements (LINBEAM18 parent) converge slower: the paper runs them to 95 elements
LINEAR_EXTRA = (75, 95)
#: the advisor's option sets compared: the paper's rules only, and both options
OPTION_SETS = {"full": ("full",), "both": INTEGRATIONS}


def brute_force(scene: str, quantity: str, cache: Path) -> list[dict]:
    """Every element x option x count of ``scene``: ``element``, ``integration``, ``elements``, ``error``, ``time_s``."""
    kind, params = scene_spec(scene)
    ref = reference_value(kind, params, quantity, cache)
    if kind == "static":  # first-call costs (imports, compiled kernels) would bias the first timings
        for el in ELEMENTS:
            for integ in INTEGRATIONS:
                evaluate(kind, params, el, 2, quantity, cache, integration=integ)
    rows = []
    for el in ELEMENTS:
        counts = COUNTS + (LINEAR_EXTRA if element_spec(el).parent == "linbeam18" else ())
        for integ in INTEGRATIONS:
            for n in counts:
                value, wall, first = timed(kind, params, el, n, quantity, cache, integ)
                rows.append({"element": el, "integration": integ, "elements": n,
                             "error": error(kind, value, ref), "time_s": wall, "first_time_s": first})
                print(f"  {scene} {el} {integ} n={n}: error {rows[-1]['error']:.2e}, {wall:.3f} s", file=sys.stderr)
    return rows


def timed(kind, params, element, n, quantity, cache, integration) -> tuple:
    """``evaluate``'s (value, wall time, the first run's wall time); a static solve's time the best of
    ``STATIC_REPEATS`` (the first run's: what a sweep that runs each configuration once costs)."""
    value, first = evaluate(kind, params, element, n, quantity, cache, integration=integration)
    wall = first
    for _ in range(STATIC_REPEATS - 1 if kind == "static" else 0):
        wall = min(wall, evaluate(kind, params, element, n, quantity, cache, integration=integration)[1])
    return value, wall, first


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--quantity", default="tip", choices=["tip", "strain"])
    ap.add_argument("--tols", nargs="+", type=float, default=[0.01, 0.001])
    ap.add_argument("--json", default=None, help="the results (benchmarks.page.advisor_page makes the page of it)")
    ap.add_argument("--charts", default=None, metavar="DIR",
                    help="write the advisor's chart (both options, first tolerance) of each scene to "
                         "DIR/advisor_<scene>.png (the page shows them from docs/img)")
    args = ap.parse_args(argv)
    if args.charts:
        Path(args.charts).mkdir(parents=True, exist_ok=True)
    out = {"command": "python -m benchmarks.advisor_sweep " + " ".join(argv if argv is not None else sys.argv[1:]),
           "date": time.strftime("%Y-%m-%d %H:%M"), "code_version": code_version(), "quantity": args.quantity,
           "scenes": {}, "charts": []}
    for scene in args.scenes:
        cache = Path(tempfile.mkdtemp(prefix="advisor-sweep-"))
        kind, params = scene_spec(scene)
        rows = brute_force(scene, args.quantity, cache)
        sc = out["scenes"][scene] = {"sweep": rows, "advice": {},
                                     "sweep_time_s": {name: sum(r["first_time_s"] for r in rows
                                                                if r["integration"] in opts)
                                                      for name, opts in OPTION_SETS.items()}}
        for tol in args.tols:
            entry = sc["advice"][str(tol)] = {}
            for name, opts in OPTION_SETS.items():
                ok = [r for r in rows if r["error"] <= tol and r["integration"] in opts]
                chart = None
                if args.charts and name == "both" and tol == args.tols[0]:
                    chart = Path(args.charts) / f"advisor_{scene}.png"
                    out["charts"].append({"scene": scene, "tol": tol, "file": chart.name})
                adv = advise(scene, args.quantity, tol, verify=True, integration=name, chart=chart,
                             cache_dir=tempfile.mkdtemp(prefix="advisor-probes-"))
                entry[name] = {"advice": adv.as_dict(), "candidates": adv.candidates,
                               "cheapest": min(ok, key=lambda r: r["time_s"]) if ok else None,
                               # timed as the sweep's rows are (the verified run of a static scene: one solve)
                               "advised_time_s": timed(kind, params, adv.element, adv.elements, args.quantity,
                                                       cache, adv.integration)[1]
                               if kind == "static" else adv.verified_time_s}
    print(comparison_table(out))
    print(option_table(out))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


def _config(d: dict, n: bool = True) -> str:
    return f"{element_spec(d['element']).display_name} {d['integration']}" + (f" n={d['elements']}" if n else "")


def advised_time(entry: dict) -> float:
    """The advised configuration's time as the sweep's rows are timed (files of older runs: the verified run)."""
    return entry.get("advised_time_s", entry["advice"]["verified_time_s"])


def comparison_table(results: dict) -> str:
    """Per scene, tolerance and option set: the advice, its verified error and time against the sweep's cheapest."""
    body = []
    for scene, sc in results["scenes"].items():
        for tol, entry in sc["advice"].items():
            for name, e in entry.items():
                d, best, tol_f, sweep_time = e["advice"], e["cheapest"], float(tol), sc["sweep_time_s"][name]
                advised = advised_time(e)
                ratio = advised / best["time_s"] if best else float("nan")
                cheapest = [_config(best), f"{best['time_s']:.4f}", f"{ratio:.2f}"] if best else \
                    ["none meets it", "-", "-"]
                body.append([scene, f"{tol_f:g}", name, _config(d),
                             f"{d['verified_error']:.2e} {'ok' if d['verified_error'] <= tol_f else 'MISSED'}",
                             f"{advised:.4f}", *cheapest, f"{d['probe_time_s']:.2f}",
                             f"{sweep_time:.2f}", f"{d['probe_time_s'] / sweep_time:.2f}"])
    return markdown_table(["scene", "tol", "options", "advised", "verified error", "advised time (s)",
                           "cheapest in sweep", "its time (s)", "time ratio", "probe time (s)", "sweep time (s)",
                           "probe / sweep"], body, "lrllrrlrrrrr")


def option_table(results: dict) -> str:
    """Per scene and tolerance: the pick with ``full`` only beside the pick with both options."""
    body = []
    for scene, sc in results["scenes"].items():
        for tol, entry in sc["advice"].items():
            f, b = entry["full"]["advice"], entry["both"]["advice"]
            tf, tb = advised_time(entry["full"]), advised_time(entry["both"])
            same = (f["element"], f["integration"], f["elements"]) == (b["element"], b["integration"], b["elements"])
            body.append([scene, f"{float(tol):g}"]
                        + [x for d, t in ((f, tf), (b, tb)) for x in (_config(d), f"{d['predicted_error']:.2e}",
                                                                     f"{d['verified_error']:.2e}", f"{t:.4f}")]
                        + ["same pick" if same else f"{tb / tf:.2f}",
                           f"{len(entry['full']['candidates'])} / {len(entry['both']['candidates'])}",
                           f"{b['probe_time_s'] / f['probe_time_s']:.2f}"])
    return markdown_table(["scene", "tol", "full only: pick", "predicted error", "verified error", "time (s)",
                           "both: pick", "predicted error", "verified error", "time (s)",
                           "time both / full", "candidates full / both", "probe time both / full"], body,
                          "lrlrrrlrrrrrr")


if __name__ == "__main__":
    raise SystemExit(main())
