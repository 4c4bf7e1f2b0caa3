"""Regenerate the result pages of ``docs/`` from the studies (no number in them is typed by hand).

    python -m skfem_crbf.studies.docs_pages --docs docs [--pages validation dynamics] [--render-only]

Each page is a Markdown template (``skfem_crbf/studies/pages/templates``)
filled from a JSON results file: the page's module collects its results
into ``<work>/<page>.json`` (run caches in ``<work>/cases``, so a rerun only
recomputes what is missing; default ``.skfem-crbf-docs``), copies its
charts to ``docs/img`` and renders the page from that file alone.
``--render-only`` skips the runs and renders from the JSON files there.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .pages import dynamics, locking, stability, validation
from .pages import common

PAGES = {"validation": validation, "dynamics": dynamics, "stability": stability, "locking": locking}


def make_page(name: str, docs: Path, work: Path, render_only: bool = False) -> Path:
    """Collect (unless ``render_only``) and render one page; returns the page's path."""
    if name not in PAGES:
        raise ValueError(f"unknown page {name!r}; choose from {', '.join(PAGES)}")
    return common.make_page(PAGES[name], name, docs, work, render_only)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--docs", default="docs")
    p.add_argument("--work", default=".skfem-crbf-docs")
    p.add_argument("--pages", nargs="+", choices=list(PAGES), default=list(PAGES))
    p.add_argument("--render-only", action="store_true", help="render from the JSON files of --work")
    args = p.parse_args(argv)
    Path(args.docs).mkdir(parents=True, exist_ok=True)
    for name in args.pages:
        print(f"wrote {make_page(name, Path(args.docs), Path(args.work), args.render_only)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
