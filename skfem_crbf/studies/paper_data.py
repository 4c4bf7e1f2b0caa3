"""The paper's Tables 2-7 as data (a copy shipped in the package)."""
from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

from ..elements.registry import element_for_paper_label



@lru_cache(maxsize=1)
def paper_tables() -> dict:
    """Tables 2-7 of Kulkarni & Shabana as a dict (see ``data/paper_tables.json``)."""
    with resources.files("skfem_crbf").joinpath("data/paper_tables.json").open() as f:
        return json.load(f)


def static_cells(table: str | None = None):
    """Rows ``(table, element, model, elements, load, paper_tip_uy)`` of Tables 2-5."""
    out = []
    for name, tab in paper_tables()["static"].items():
        if table is not None and name != table:
            continue
        for c in tab["cells"]:
            out.append((name, element_for_paper_label(c["element"]), c["model"].lower(), int(c["elements"]),
                        float(tab["load_N"]), float(c["tip_uy_m"])))
    return out
