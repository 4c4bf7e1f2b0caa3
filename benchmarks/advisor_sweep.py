"""Brute-force check of the advisor: every element at the paper's element counts, per scene and tolerance.

    python -m benchmarks.advisor_sweep --json FILE [--scenes ...] [--tols 0.01 0.001]
    python -m benchmarks.page.advisor_page FILE [--out docs/advisor_results.md]

For each scene the sweep runs all five elements at the paper's element
counts (1, 5, 15, 25, 35, 45, 55; the linear elements also 75 and 95),
one case at a time, measures each one's error against the fine ANCF24
reference and its wall time, and finds the cheapest configuration that
meets each tolerance.  Then ``advise(..., verify=True)`` runs with a fresh
cache, and the table compares: verified error <= tol, the recommendation's
time against the brute-force cheapest (acceptance: at most 2x), and the
advisor's probe time against the whole sweep (acceptance: at most 1/5).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from skfem_crbf.elements.registry import ELEMENTS, element_spec
from skfem_crbf.output.tables import markdown_table
from skfem_crbf.studies.advisor import SCENES, _error, _evaluate, _scene, advise, reference_value
from skfem_crbf.studies.versioning import code_version

COUNTS = (1, 5, 15, 25, 35, 45, 55)
#: the linear elements (LINBEAM18 parent) converge slower: the paper runs them to 95 elements
LINEAR_EXTRA = (75, 95)


def brute_force(scene: str, quantity: str, cache: Path) -> list[dict]:
    kind, params = _scene(scene)
    ref = reference_value(kind, params, quantity, cache)
    rows = []
    for el in ELEMENTS:
        counts = COUNTS + (LINEAR_EXTRA if element_spec(el).parent == "linbeam18" else ())
        for n in counts:
            value, wall = _evaluate(kind, params, el, n, quantity, cache)
            rows.append({"element": el, "elements": n, "error": _error(kind, value, ref), "time_s": wall})
            print(f"  {scene} {el} n={n}: error {rows[-1]['error']:.2e}, {wall:.3f} s", file=sys.stderr)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--quantity", default="tip", choices=["tip", "strain"])
    ap.add_argument("--tols", nargs="+", type=float, default=[0.01, 0.001])
    ap.add_argument("--json", default=None, help="the results (benchmarks.page.advisor_page makes the page of it)")
    args = ap.parse_args(argv)
    out = {"command": "python -m benchmarks.advisor_sweep " + " ".join(argv if argv is not None else sys.argv[1:]),
           "date": time.strftime("%Y-%m-%d %H:%M"), "code_version": code_version(), "quantity": args.quantity,
           "scenes": {}}
    for scene in args.scenes:
        cache = Path(tempfile.mkdtemp(prefix="advisor-sweep-"))
        rows = brute_force(scene, args.quantity, cache)
        sweep_time = sum(r["time_s"] for r in rows)
        out["scenes"][scene] = {"sweep": rows, "sweep_time_s": sweep_time, "advice": {}}
        for tol in args.tols:
            ok = [r for r in rows if r["error"] <= tol]
            best = min(ok, key=lambda r: r["time_s"]) if ok else None
            adv = advise(scene, args.quantity, tol, verify=True,
                         cache_dir=tempfile.mkdtemp(prefix="advisor-probes-"))
            out["scenes"][scene]["advice"][str(tol)] = {"advice": adv.as_dict(), "cheapest": best}
    print(comparison_table(out))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


def comparison_table(results: dict) -> str:
    """Per scene and tolerance: the advice, its verified error and time against the sweep's cheapest."""
    body = []
    for scene, sc in results["scenes"].items():
        sweep_time = sc["sweep_time_s"]
        for tol, entry in sc["advice"].items():
            d, best, tol = entry["advice"], entry["cheapest"], float(tol)
            ratio = d["verified_time_s"] / best["time_s"] if best else float("nan")
            cheapest = ([f"{element_spec(best['element']).display_name} n={best['elements']}",
                         f"{best['time_s']:.3f}", f"{ratio:.2f}"] if best else ["none meets it", "-", "-"])
            body.append([scene, f"{tol:g}", f"{element_spec(d['element']).display_name} n={d['elements']}",
                         f"{d['verified_error']:.2e} {'ok' if d['verified_error'] <= tol else 'MISSED'}",
                         f"{d['verified_time_s']:.3f}", *cheapest, f"{d['probe_time_s']:.2f}",
                         f"{sweep_time:.2f}", f"{d['probe_time_s'] / sweep_time:.2f}"])
    return markdown_table(["scene", "tol", "advised", "verified error", "advised time (s)", "cheapest in sweep",
                           "its time (s)", "time ratio", "probe time (s)", "sweep time (s)", "probe / sweep"],
                          body, "lrlrrlrrrrr")


if __name__ == "__main__":
    raise SystemExit(main())
