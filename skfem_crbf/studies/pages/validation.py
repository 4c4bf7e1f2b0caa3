"""``docs/validation.md``: every cell of the paper's Tables 2-5 beside ours."""
from __future__ import annotations

from pathlib import Path

from ...elements.registry import element_spec
from ...scenes.paper import CANTILEVER, LARGE_LOAD, SMALL_LOAD
from ..static_tables import column_summary, run_static_tables, static_tables_markdown
from .common import fill, machine_stamp, number_range, sci, stamp

TABLES = ("table2", "table3", "table4", "table5")
CHARTS: tuple = ()


def collect(work: Path) -> dict:
    """Solve every cell (about a minute); the rows and the scene's parameters."""
    return {"info": machine_stamp(), "cantilever": dict(CANTILEVER), "loads": [SMALL_LOAD, LARGE_LOAD],
            "rows": run_static_tables(TABLES)}


def _large(row, loads) -> bool:
    return row["load"] == max(loads)


def render(results: dict) -> str:
    """The page's Markdown from :func:`collect`'s results."""
    c, loads, rows = results["cantilever"], results["loads"], results["rows"]
    scene = (f"E = {sci(c['E'])} Pa, nu = {c['nu']:g}, L = {c['length']:g} m, {c['width']:g} m along the load "
             f"direction y by {c['height']:g} m, tip loads {sci(min(loads))} N and {sci(max(loads))} N along -y")
    steps = sorted({r["load_steps"] for r in rows})
    load_steps = ("one load increment" if steps == [1]
                  else f"{'/'.join(str(s) for s in steps)} load increments")
    # cells the formulation reproduces: the small load, and the large load without rotation parameters
    exact = [r for r in rows if not _large(r, loads) or not element_spec(r["element"]).has_rotation]
    crbf_large = [s for s in column_summary(rows) if element_spec(s["element"]).has_rotation
                  and any(_large(r, loads) for r in rows if r["table"] == s["table"])]
    exact_elements = sorted({r["element"] for r in exact if _large(r, loads)}, key=list(
        dict.fromkeys(r["element"] for r in rows)).index)
    return fill("validation", {
        "stamp": stamp(results["info"]),
        "scene": scene,
        "load_steps": load_steps,
        "exact_elements": "/".join(element_spec(e).display_name for e in exact_elements),
        "worst_exact": f"{max(r['rel_diff'] for r in exact):.1e}",
        "c_range": number_range([v for s in crbf_large for v in s["diff_times_n"]], ".2f"),
        "tables": static_tables_markdown(rows),
    })
