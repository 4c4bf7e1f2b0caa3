"""Assemble docs/advisor_results.md from the JSON file of one benchmarks.advisor_sweep run.

    python -m benchmarks.advisor_sweep --json advisor.json --charts docs/img
    python -m benchmarks.page.advisor_page advisor.json [--out docs/advisor_results.md]
"""
from __future__ import annotations

import json
from pathlib import Path

from benchmarks.advisor_sweep import advised_time, comparison_table, option_table
from skfem_crbf.studies.pages.common import fill_file, page_main

HERE = Path(__file__).resolve().parent


def summary(results: dict) -> str:
    """One sentence of counts: where the option changes the pick, and whether every pick met its tolerance."""
    entries = [(float(tol), e) for sc in results["scenes"].values() for tol, e in sc["advice"].items()]
    changed = [e for _, e in entries if (e["full"]["advice"]["element"], e["full"]["advice"]["integration"],
                                         e["full"]["advice"]["elements"]) !=
               (e["both"]["advice"]["element"], e["both"]["advice"]["integration"], e["both"]["advice"]["elements"])]
    selective = sum(e["both"]["advice"]["integration"] == "selective" for _, e in entries)
    faster = sum(advised_time(e["both"]) < advised_time(e["full"]) for e in changed)
    met = sum(e[k]["advice"]["verified_error"] <= tol for tol, e in entries for k in ("full", "both"))
    return (f"With both options the advisor picks `selective` in {selective} of the {len(entries)} scene and "
            f"tolerance pairs; its pick differs from the `full`-only pick in {len(changed)}, and the verified run "
            f"of the new pick is faster in {faster} of those. {met} of the {2 * len(entries)} advised runs meet "
            f"their tolerance.")


def acceptance(results: dict) -> str:
    """One sentence: how many rows of the comparison table meet each acceptance bound."""
    rows = [(float(tol), sc, name, e) for sc in results["scenes"].values() for tol, entry in sc["advice"].items()
            for name, e in entry.items()]
    met = sum(e["advice"]["verified_error"] <= tol for tol, _, _, e in rows)
    ratios = [advised_time(e) / e["cheapest"]["time_s"] for _, _, _, e in rows if e["cheapest"]]
    probes = [e["advice"]["probe_time_s"] / sc["sweep_time_s"][name] for _, sc, name, e in rows]
    return (f"Met: the tolerance in {met} of {len(rows)} rows, the time ratio at most 2 in "
            f"{sum(r <= 2 for r in ratios)} of {len(ratios)} (largest {max(ratios, default=float('nan')):.2f}), "
            f"probe / sweep at most 0.2 in {sum(p <= 0.2 for p in probes)} of {len(probes)} "
            f"(largest {max(probes, default=float('nan')):.2f}).")


def charts(results: dict) -> str:
    """The advisor's charts written by the sweep (``--charts docs/img``), one per scene."""
    items = results.get("charts", [])
    if not items:
        return "(the sweep ran without `--charts`: no charts)"
    return "\n\n".join(f"![{c['scene']}, tol {c['tol']:g}: probes and predictions](img/{c['file']})" for c in items)


def page(results: dict) -> str:
    """docs/advisor_results.md from the sweep's results."""
    return fill_file(HERE / "advisor_template.md", {"command": results["command"], "date": results["date"],
                                                    "table": comparison_table(results),
                                                    "acceptance": acceptance(results),
                                                    "options": option_table(results), "summary": summary(results),
                                                    "charts": charts(results)})


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "the --json file of benchmarks.advisor_sweep",
                     "docs/advisor_results.md", lambda path: page(json.loads(path.read_text())))


if __name__ == "__main__":
    raise SystemExit(main())
