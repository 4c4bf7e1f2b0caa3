"""``docs/validation.md``: every cell of the paper's Tables 2-5 beside ours."""
from __future__ import annotations

from pathlib import Path

from ...elements.registry import element_spec
from ...scenes.paper import CANTILEVER, LARGE_LOAD, SMALL_LOAD
from ..static_tables import column_summary, run_static_tables, static_tables_markdown
from ...output.tables import markdown_table
from .common import fill, machine_stamp, number_range, sci, stamp

TABLES = ("table2", "table3", "table4", "table5")
CHARTS: tuple = ()


def collect(work: Path) -> dict:
    """Solve every cell (about a minute); the rows and the scene's parameters."""
    return {"info": machine_stamp(), "cantilever": dict(CANTILEVER), "loads": [SMALL_LOAD, LARGE_LOAD],
            "rows": run_static_tables(TABLES),
            "selective_rows": run_static_tables(TABLES, integration="selective")}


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
        **_selective(rows, results["selective_rows"], loads),
    })


def _selective(rows, sel, loads) -> dict:
    """The same cells with ``integration="selective"`` beside ``full`` (docs/theory.md, locking)."""
    pairs = list(zip(rows, sel))
    body = [[r["table"], element_spec(r["element"]).display_name, r["model"].upper(), r["elements"],
             f"{r['ours']:.7g}", f"{s['ours']:.7g}", f"{s['ours'] / r['ours'] - 1:+.2e}",
             f"{s['ours'] / r['paper'] - 1:+.2e}"] for r, s in pairs]
    table = markdown_table(["table", "element", "model", "n", "full (m)", "selective (m)", "selective / full - 1",
                            "selective / paper - 1"], body, "llllrrrr")

    def finest(parent, model, large):
        group = [(r, s) for r, s in pairs if element_spec(r["element"]).parent == parent and r["model"] == model
                 and _large(r, loads) == large]
        r, s = max(group, key=lambda x: x[0]["elements"])
        return s["ours"] / r["ours"] - 1, r["elements"]

    linear = [(r, s) for r, s in pairs if element_spec(r["element"]).parent == "linbeam18" and r["model"] == "ecm"
              and not _large(r, loads)]
    coarse = min(linear, key=lambda x: x[0]["elements"])
    fine = max(linear, key=lambda x: x[0]["elements"])
    d_ecm, n_ecm = finest("ancf24", "ecm", True)
    d_gcm, n_gcm = finest("ancf24", "gcm", True)
    return {"selective_table": table,
            "linear_coarse_n": coarse[0]["elements"], "linear_coarse_full": f"{coarse[0]['ours']:.5g}",
            "linear_coarse_sel": f"{coarse[1]['ours']:.5g}", "linear_fine_n": fine[0]["elements"],
            "linear_fine_full": f"{fine[0]['ours']:.5g}",
            "large_ecm_diff": f"{d_ecm:+.1e}", "large_ecm_n": n_ecm,
            "large_gcm_diff": f"{d_gcm:+.1e}", "large_gcm_n": n_gcm}
