"""Tables 2-5: the cantilever tip displacements beside the paper's values.

The large-load CRBF cells of Tables 4 and 5 are not reproduced by the
formulation as specified: the paper's values are stiffer by an amount that
falls like 1/n (see ``docs/validation.md``).  This module therefore also
reports ``(paper - ours) * n`` and Richardson-extrapolated limits of both
columns.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..elements.registry import element_spec
from ..output.tables import markdown_table, write_csv
from .paper_data import static_cells
from ..scenes.paper import solve_cantilever

TABLE_TITLES = {
    "table2": "Table 2: small load (62.5 kN), higher-order elements",
    "table3": "Table 3: small load (62.5 kN), linear elements",
    "table4": "Table 4: large load (62.5 MN), higher-order elements",
    "table5": "Table 5: large load (62.5 MN), linear elements",
}


def run_static_tables(tables=("table2", "table3", "table4", "table5"), progress=None, **options):
    """Solve every cell of the given tables.

    Returns a list of dicts with ``table, element, model, elements, load,
    paper, ours, rel_diff, newton_iterations, load_steps, wall_time_s``.
    """
    cells = [c for t in tables for c in static_cells(t)]
    rows = []
    for table, element, model, n, load, paper in cells:
        r = solve_cantilever(element, n, load, model, **options)
        ours = r["tip_displacement"][1]
        rows.append(dict(table=table, element=element, model=model, elements=n, load=load,
                         paper=paper, ours=ours, rel_diff=abs(ours / paper - 1.0),
                         newton_iterations=r["newton_iterations"], load_steps=r["load_steps"],
                         wall_time_s=r["wall_time_s"]))
        if progress is not None:
            progress(rows[-1])
    return rows


def observed_order(n, ratio: float, lo: float = 0.05, hi: float = 8.0, default: float = 1.0) -> float:
    """Order p of three meshes ``n1 < n2 < n3`` from ``ratio = d12 / d23`` of successive differences.

    Solves ``(n1^-p - n2^-p)/(n2^-p - n3^-p) = ratio`` by bisection on
    [lo, hi]; ``default`` if there is no root there.
    """
    n1, n2, n3 = (float(x) for x in n)

    def g(p):
        return (n1**-p - n2**-p) / (n2**-p - n3**-p) - ratio

    if g(lo) * g(hi) > 0:
        return default
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def richardson_extrapolate(n2: float, n3: float, u2, u3, order: float):
    """``u3 + (u3 - u2) / ((n3/n2)^order - 1)`` (scalars or arrays)."""
    return u3 + (u3 - u2) / ((float(n3) / float(n2)) ** order - 1.0)


def richardson_limit(n, u, order: float | None = None):
    """Extrapolated limit of ``u(n)`` from its last three (or two) entries.

    With three meshes ``n1 < n2 < n3`` the observed order p solves
    ``(u2 - u1)/(u3 - u2) = (n1^-p - n2^-p)/(n2^-p - n3^-p)`` (bisection,
    :func:`observed_order`); the limit is then
    ``u3 + (u3 - u2) / ((n3/n2)^p - 1)``.  With ``order`` given, only the
    last two entries are used.

    Returns
    -------
    limit, order
    """
    n = np.asarray(n, float)
    u = np.asarray(u, float)
    if order is None:
        u1, u2, u3 = u[-3:]
        order = observed_order(n[-3:], (u2 - u1) / (u3 - u2))
    return richardson_extrapolate(n[-2], n[-1], u[-2], u[-1], order), order


def column_summary(rows):
    """Per (table, element, model) column: worst rel. diff, limits, (paper-ours)*n."""
    cols = {}
    for r in rows:
        cols.setdefault((r["table"], r["element"], r["model"]), []).append(r)
    out = []
    for (table, element, model), rs in cols.items():
        rs = sorted(rs, key=lambda r: r["elements"])
        n = [r["elements"] for r in rs]
        ours = [r["ours"] for r in rs]
        paper = [r["paper"] for r in rs]
        lim_ours, p_ours = richardson_limit(n, ours)
        lim_paper, p_paper = richardson_limit(n, paper)
        out.append(dict(table=table, element=element, model=model,
                        max_rel_diff=max(r["rel_diff"] for r in rs),
                        limit_ours=lim_ours, order_ours=p_ours,
                        limit_paper=lim_paper, order_paper=p_paper,
                        limit_rel_diff=abs(lim_ours / lim_paper - 1.0),
                        diff_times_n=[(pa - o) * k for pa, o, k in zip(paper, ours, n)]))
    return out


def write_static_tables(rows, out_dir: Path) -> dict:
    """Write ``static_tables.csv`` and ``static_tables.md``; return the file paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = write_csv(out_dir / "static_tables.csv", rows)
    md_path = out_dir / "static_tables.md"
    md_path.write_text(static_tables_markdown(rows))
    return {"csv": csv_path, "markdown": md_path}


def static_tables_markdown(rows) -> str:
    """Markdown: each table with ours, the paper's and the relative difference."""
    lines = []
    for table in dict.fromkeys(r["table"] for r in rows):
        body = [[element_spec(r["element"]).display_name, r["model"].upper(), r["elements"],
                 f"{r['ours']:.9g}", f"{r['paper']:.9g}", f"{r['rel_diff']:.2e}"]
                for r in rows if r["table"] == table]
        lines += [f"### {TABLE_TITLES[table]}", "",
                  markdown_table(["element", "model", "n", "ours (m)", "paper (m)", "rel. diff"], body, "llrrrr"),
                  ""]
    body = [[s["table"], element_spec(s["element"]).display_name, s["model"].upper(), f"{s['max_rel_diff']:.2e}",
             f"{s['limit_ours']:.7g}", f"{s['limit_paper']:.7g}", f"{s['limit_rel_diff']:.1e}",
             ", ".join(f"{v:.3g}" for v in s["diff_times_n"])] for s in column_summary(rows)]
    lines += ["### Column summary: worst cell and Richardson-extrapolated limits", "",
              markdown_table(["table", "element", "model", "worst rel. diff", "limit ours", "limit paper",
                              "limits rel. diff", "(paper - ours) x n (m), per mesh"], body, "lllrrrrl"), ""]
    return "\n".join(lines)
