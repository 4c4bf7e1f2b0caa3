"""``history.csv``: sensor samples streamed to disk as a run goes."""
from __future__ import annotations

import csv
from pathlib import Path


def csv_header(units: dict[str, str]) -> list[str]:
    """Header cells ``name [unit]``, time first (``t [s]``)."""
    return ["t [s]"] + [f"{k} [{u}]" for k, u in units.items()]


class HistoryWriter:
    """Write one row per sample, flushed at once, so an interrupted or failed run keeps its history.

    Parameters
    ----------
    path
        The CSV file.
    units
        ``{column: unit}`` of the run's sensors (``DynamicResult.units``,
        or the union of the sensors' ``columns()``).
    """

    def __init__(self, path, units: dict[str, str]):
        self.path = Path(path)
        self.columns = list(units)
        self._fh = self.path.open("w", newline="")
        self._csv = csv.writer(self._fh)
        self._csv.writerow(csv_header(units))

    def write(self, t: float, row: dict) -> None:
        self._csv.writerow([repr(float(t))] + [repr(float(row[c])) for c in self.columns])
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_history(path) -> dict[str, list[float]]:
    """Columns of a ``history.csv`` by bare name (units stripped): ``{'t': [...], 'tip_x': [...]}``."""
    with Path(path).open(newline="") as fh:
        rows = list(csv.reader(fh))
    names = [h.split(" [")[0] for h in rows[0]]
    return {n: [float(r[i]) for r in rows[1:]] for i, n in enumerate(names)}
