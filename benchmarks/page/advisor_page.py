"""Assemble docs/advisor_results.md from the JSON file of one benchmarks.advisor_sweep run.

    python -m benchmarks.advisor_sweep --json advisor.json
    python -m benchmarks.page.advisor_page advisor.json [--out docs/advisor_results.md]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from benchmarks.advisor_sweep import comparison_table
from skfem_crbf.studies.pages.common import fill_file

HERE = Path(__file__).resolve().parent


def page(results: dict) -> str:
    """docs/advisor_results.md from the sweep's results."""
    return fill_file(HERE / "advisor_template.md", {"command": results["command"], "date": results["date"],
                                                    "table": comparison_table(results)})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", help="the --json file of benchmarks.advisor_sweep")
    ap.add_argument("--out", default="docs/advisor_results.md")
    args = ap.parse_args(argv)
    Path(args.out).write_text(page(json.loads(Path(args.json).read_text())))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
