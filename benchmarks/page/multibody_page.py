"""Assemble docs/multibody_results.md (and its two charts) from one benchmarks.multibody_sweep run.

    python -m benchmarks.multibody_sweep --json multibody.json
    python -m benchmarks.page.multibody_page multibody.json [--out docs/multibody_results.md]
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS, element_spec
from skfem_crbf.output.charts import pyplot, save_chart
from skfem_crbf.studies.pages.common import fill_file, page_main, rows_table

HERE = Path(__file__).resolve().parent


def nrmse(run: dict, ref: dict) -> float:
    """RMS difference of the transverse histories over the reference's RMS (common samples)."""
    n = min(len(run["transverse"]), len(ref["transverse"]))
    a, b = np.asarray(run["transverse"][:n]), np.asarray(ref["transverse"][:n])
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


def _label(run: dict) -> str:
    return element_spec(run["element"]).display_name


def reference(runs: list) -> dict:
    """The finest ANCF24 run at the nominal step (1 ms)."""
    cands = [r for r in runs if r["element"] == "ancf24" and r["h"] == 1e-3]
    return max(cands, key=lambda r: r["elements"])


def spin_rows(runs: list, ref: dict) -> list:
    rows = []
    order = list(ELEMENTS)
    for r in sorted((r for r in runs if r["h"] == 1e-3 and r is not ref),
                    key=lambda r: (order.index(r["element"]), r["elements"])):
        v = np.asarray(r["transverse"])
        rows.append({"element": _label(r), "integration": r.get("integration", "full"), "elements": r["elements"],
                     "min": float(v.min()), "t_min": float(r["t"][int(np.argmin(v))]), "nrmse": nrmse(r, ref),
                     "wall": r["wall_time_s"], "per_step": 1e3 * r["wall_time_s"] / r["steps"]})
    return rows


def agreement(runs: list, ref: dict) -> str:
    """The largest NRMSE between the finest runs of any two elements (the issue's 1 % criterion)."""
    finest = {}
    for r in runs:
        if r["h"] == 1e-3 and r is not ref and r["elements"] >= finest.get(r["element"], {"elements": 0})["elements"]:
            finest[r["element"]] = r
    worst, pair = 0.0, None
    names = sorted(finest)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            e = max(nrmse(finest[a], finest[b]), nrmse(finest[b], finest[a]))
            if e > worst:
                worst, pair = e, (a, b)
    n = sorted({r["elements"] for r in finest.values()})
    verdict = "meets" if worst <= 0.01 else "misses"
    return (f"At their finest meshes ({', '.join(map(str, n))} elements) the largest NRMSE between any two "
            f"elements is {worst:.2%} ({element_spec(pair[0]).display_name} against "
            f"{element_spec(pair[1]).display_name}), which {verdict} the issue's 1 %.")


def charts(runs: list, ref: dict, img: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    finest = {}
    for r in runs:
        if r["h"] == 1e-3 and r is not ref and r["elements"] >= finest.get(r["element"], {"elements": 0})["elements"]:
            finest[r["element"]] = r
    ax.plot(ref["t"], ref["transverse"], "k-", lw=2.5, alpha=0.4, label=f"reference ({_label(ref)} x {ref['elements']})")
    for r in finest.values():
        ax.plot(r["t"], r["transverse"], lw=1, label=f"{_label(r)} x {r['elements']}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tip transverse displacement in the hub frame (m)")
    ax.set_title("spin-up, w = 4 rad/s")
    save_chart(fig, ax, img / "multibody_spin_up.png")
    fig, ax = plt.subplots(figsize=(6, 4))
    meshes = set()
    styles = ["o-", "s--", "^-.", "v:", "D-"]
    for k, el in enumerate(e for e in ELEMENTS if any(r["element"] == e for r in runs)):
        rs = sorted((r for r in runs if r["element"] == el and r["h"] == 1e-3 and r is not ref),
                    key=lambda r: r["elements"])
        meshes |= {r["elements"] for r in rs}
        # elements of one parent coincide nearly: distinct markers and dashes keep both visible
        ax.loglog([r["elements"] for r in rs], [max(nrmse(r, ref), 1e-6) for r in rs], styles[k % len(styles)],
                  label=_label(rs[0]), markersize=7 - k, alpha=0.85)
    ax.set_xticks(sorted(meshes))
    ax.set_xticklabels([str(n) for n in sorted(meshes)])
    ax.minorticks_off()
    ax.set_xlabel("elements")
    ax.set_ylabel("NRMSE against the reference (-)")
    ax.set_title("spin-up: mesh convergence (1 ms steps)")
    save_chart(fig, ax, img / "multibody_spin_up_convergence.png")


def spaghetti_text(runs: list) -> str:
    """The flying spaghetti's end positions and conservation errors, and the spread between elements."""
    if not runs:
        return "(this sweep ran no flying spaghetti)"
    order = list(ELEMENTS)
    rows = [{"element": _label(r), "integration": r["integration"], "elements": r["elements"], "h": 1e3 * r["h"],
             "a": f"({r['a_end'][0]:.4f}, {r['a_end'][1]:.4f})", "b": f"({r['b_end'][0]:.4f}, {r['b_end'][1]:.4f})",
             "energy": r["energy_drift"], "p": r["momentum_error"], "l": r["angular_momentum_error"],
             "wall": r["wall_time_s"]}
            for r in sorted(runs, key=lambda r: (order.index(r["element"]), r["elements"], -r["h"]))]
    finest = max(r["elements"] for r in runs)
    ends = np.array([r["a_end"][:2] + r["b_end"][:2] for r in runs if r["elements"] == finest and r["h"] == 0.01])
    spread = float(np.max(np.ptp(ends, axis=0)))
    table = rows_table(rows, ["element", "integration", "elements", "h", "a", "b", "energy", "p", "l", "wall"],
                       {"h": "g", "energy": ".1e", "p": ".1e", "l": ".1e", "wall": ".0f"},
                       header=["element", "integration", "elements", "h (ms)", f"A at {runs[0]['t_end']:g} s",
                               f"B at {runs[0]['t_end']:g} s", "energy drift after 5 s", "momentum / impulse - 1",
                               "angular momentum / impulse - 1", "wall (s)"])
    return (f"{table}\n\nAt {finest} elements the end coordinates of the five elements lie within {spread:.3f} of "
            "each other (largest spread of any coordinate of A or B).")


def checks_text(checks: dict) -> str:
    tm = checks["tip_mass"]
    lines = [f"Tip-mass pendulum, stiff limit (ANCF24, 4 elements, 1 ms, 1 s): the tip's largest distance from the "
             f"rigid compound pendulum is {tm['distance_m']:.2e} m (issue: within 0.5 % of L = 1 m); energy drift "
             f"{tm['energy_drift']:.1e} of the largest potential energy.", ""]
    rows = [{"element": element_spec(d["element"]).display_name, "elements": d["elements"],
             "energy": d["energy_variation"], "wall": d["wall_time_s"]} for d in checks["double_pendulum"]]
    lines.append("Double pendulum (`examples/double_pendulum.py`, 2 s, 2 ms steps, rho_inf = 1); the joint is one "
                 "set of coordinates, so it holds exactly:")
    lines.append("")
    lines.append(rows_table(rows, ["element", "elements", "energy", "wall"], {"energy": ".1e", "wall": ".1f"},
                            header=["element", "elements per member", "energy variation / max potential",
                                    "wall time (s)"]))
    return "\n".join(lines)


def page(results: dict, img: Path) -> str:
    runs = results["spin_up"]
    ref = reference(runs)
    charts(runs, ref, img)
    step_mesh = next(r["elements"] for r in runs if r["h"] != 1e-3)
    steps = sorted((r for r in runs if r["element"] == "ancf24" and r["elements"] == step_mesh), key=lambda r: -r["h"])
    finest_step = steps[-1]
    step_rows = [{"h": 1e3 * r["h"], "nrmse": nrmse(r, ref), "step": nrmse(r, finest_step), "wall": r["wall_time_s"]}
                 for r in steps]
    return fill_file(HERE / "multibody_template.md", {
        "version": results["code_version"], "wall": f"{results['wall_time_s'] / 60:.0f} min",
        "t_end": f"{runs[0]['t_end']:g}", "reference": f"{_label(ref)} with {ref['elements']} elements and 1 ms steps",
        "spin_table": rows_table(spin_rows(runs, ref), ["element", "integration", "elements", "min", "t_min", "nrmse",
                                                        "wall", "per_step"],
                                 {"min": ".4f", "t_min": ".2f", "nrmse": ".2e", "wall": ".0f", "per_step": ".2f"},
                                 header=["element", "integration", "elements", "min transverse (m)", "at t (s)",
                                         "NRMSE vs reference", "wall (s)", "ms per step"]),
        "agreement": agreement(runs, ref), "step_mesh": str(step_mesh),
        "step_table": rows_table(step_rows, ["h", "nrmse", "step", "wall"],
                                 {"h": "g", "nrmse": ".2e", "step": ".2e", "wall": ".0f"},
                                 header=["h (ms)", "NRMSE vs reference", f"NRMSE vs h = {1e3 * finest_step['h']:g} ms, "
                                         "same mesh", "wall (s)"]),
        "checks": checks_text(results["checks"]), "spaghetti": spaghetti_text(results.get("spaghetti", []))})


def main(argv=None) -> int:
    return page_main(argv, __doc__.splitlines()[0], "the --json file of benchmarks.multibody_sweep", "docs/multibody_results.md",
                     lambda path, img: page(json.loads(path.read_text()), img), charts=True)


if __name__ == "__main__":
    raise SystemExit(main())
