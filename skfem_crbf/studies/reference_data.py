"""Regenerate the stored coarse pendulum reference used by the regression test.

    python -m skfem_crbf.studies.reference_data --out tests/data/pendulum_reference.json

Each element runs the thick pendulum with 3 elements for 0.5 s
(generalized-alpha, 2 ms).  The thick beam, not the thin one: a coarse thin
beam is locally unstable while it whips (perturbations grow about 3x per
step for a while), so round-off from a reordered sum would move it.  The test reruns the same cases and compares;
regenerate only after a change that is *meant* to alter results, and say
so in the commit.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..elements.registry import ELEMENTS

CASES = [{"preset": "thick", "element": el, "elements": 3, "integrator": "genalpha", "t_end": 0.5,
          "dt_out": 0.02, "options": {"h": 2e-3}} for el in ELEMENTS]
KEYS = ("tip_x", "tip_y", "eps_xx", "eps_xy", "energy_total")


def compute() -> list[dict]:
    from .cases import run_case
    out = []
    for case in CASES:
        r = run_case(case)
        out.append({"case": case, "times": r["times"].tolist(),
                    **{k: r["history"][k].tolist() for k in KEYS}})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(compute(), indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
