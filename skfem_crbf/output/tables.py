"""Tables: one CSV writer and one Markdown table for every study, benchmark and page."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Iterable, Sequence


def write_csv(path, rows: Sequence[dict], columns: Sequence[str] | None = None) -> Path:
    """Write ``rows`` (dicts) to ``path`` as CSV, atomically (a half-written file never remains).

    Parameters
    ----------
    path
        Target file.
    rows
        One dict per row; missing keys are left empty.
    columns
        Column order (default: the keys of the first row).
    """
    path = Path(path)
    if columns is None:
        if not rows:
            raise ValueError(f"{path}: no rows and no columns to write")
        columns = list(rows[0])
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
    return path


def markdown_table(header: Sequence[str], rows: Iterable[Sequence], align: str | None = None) -> str:
    """A GitHub Markdown table of already formatted cells.

    ``align`` is one character per column, ``l`` or ``r`` (default: left).
    """
    header = [str(h) for h in header]
    align = align or "l" * len(header)
    if len(align) != len(header):
        raise ValueError("one alignment character per column")
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(rule) + "|"]
    for row in rows:
        row = [str(c) for c in row]
        if len(row) != len(header):
            raise ValueError(f"row {row} has {len(row)} cells, the header {len(header)}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
