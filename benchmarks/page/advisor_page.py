"""Assemble docs/advisor_results.md from the JSON file of one benchmarks.advisor_sweep run.

    python -m benchmarks.advisor_sweep --json advisor.json
    python -m benchmarks.page.advisor_page advisor.json [--out docs/advisor_results.md]
"""
from __future__ import annotations

import json
from pathlib import Path

from benchmarks.advisor_sweep import comparison_table
from skfem_crbf.studies.pages.common import fill_file, page_main

HERE = Path(__file__).resolve().parent


def page(results: dict) -> str:
    """docs/advisor_results.md from the sweep's results."""
    return fill_file(HERE / "advisor_template.md", {"command": results["command"], "date": results["date"],
                                                    "table": comparison_table(results)})


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "the --json file of benchmarks.advisor_sweep",
                     "docs/advisor_results.md", lambda path: page(json.loads(path.read_text())))


if __name__ == "__main__":
    raise SystemExit(main())
