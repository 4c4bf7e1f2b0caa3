"""Roll-up with ``integration="selective"``: tip error / L against Euler-Bernoulli, five elements.

The beam of :func:`skfem_crbf.scenes.locking.rollup` (L = 10, EI = 100, ECM,
nu = 0, end moment ``f 2 pi EI / L``) at 8/16/32/64 elements, for the
thicknesses and moment fractions given.  A Newton failure prints ``failed``.
The chord correction of ``docs/theory.md`` (``forces/chord.py``) is what
makes the errors fall faster than L_e^2; the h = 0.1 rows end on a floor of
about 0.4 (kappa h)^2, the continuum's thickness effect.

Run from the repository root (about 50 s on one core for the default)::

    python -m benchmarks.rollup_selective [--h 0.1,0.01] [--f 0.05,0.25,1]
"""
from __future__ import annotations

import argparse
import time

from skfem_crbf.scenes.locking import rollup
from skfem_crbf.solvers.errors import StaticSolveError

ELEMENTS = ("ancf24", "crbf18", "crbf14", "linbeam18", "crbf12")
MESHES = (8, 16, 32, 64)


def table(hs, fs, meshes=MESHES, elements=ELEMENTS) -> list[list[str]]:
    """Rows ``[h, f, element, error at each mesh]`` (errors formatted, or ``failed``)."""
    rows = []
    for h in hs:
        for f in fs:
            for el in elements:
                row = [f"{h:g}", f"{f:g}", el]
                for n in meshes:
                    try:
                        row.append(f"{rollup(el, n, h, f, integration='selective')['error']:.1e}")
                    except StaticSolveError:
                        row.append("failed")
                rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", default="0.1,0.01", help="section sides, comma separated")
    ap.add_argument("--f", default="0.05,0.25,1", help="moment fractions, comma separated")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = table([float(x) for x in a.h.split(",")], [float(x) for x in a.f.split(",")])
    print("| h | f | element | " + " | ".join(f"{n} el." for n in MESHES) + " |")
    print("|---:|---:|---|" + "---:|" * len(MESHES))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print(f"\n{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
