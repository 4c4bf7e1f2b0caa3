"""The analysis of benchmarks.exudyn_peer: equal-accuracy ratios, the winners, and the streams of runs.

Pure functions of run dicts (no Exudyn, no timing), so that a test can
check them on a few synthetic runs.  A run is a dict with ``code``
(``'ours'`` or ``'exudyn'``), ``element``, ``elements``, ``h`` (None for a
static solve), ``model`` and ``integration`` (None for Exudyn),
``time_s``, ``completed`` and, once :func:`add_errors` ran, ``errors``
(yardstick -> error).
"""
from __future__ import annotations

import sys

import numpy as np

from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.forces.integration import INTEGRATIONS

KINDS = ("ge3d", "cable3d", "ge2d", "cable2d")
THRESHOLDS = (1e-2, 1e-3)
#: issue 15's targets for time ours / Exudyn at equal accuracy: the 3D elements 1.0x, the planar ones 2x
TARGETS = {"ge3d": 1.0, "cable3d": 1.0, "ge2d": 2.0, "cable2d": 2.0}
MODELS = ("gcm", "ecm")
#: a stream below the largest threshold stops when twice in a row it got no lower than this times its best
FLOOR_GAIN = 0.8


def config_name(r: dict) -> str:
    """``ancf24 ECM selective`` for ours (element, model, integration option), the element kind for Exudyn."""
    if r["code"] == "exudyn":
        return r["element"]
    return f"{r['element']} {r['model'].upper()} {r['integration']}"


def label(r: dict) -> str:
    step = f", h {1e3 * r['h']:g} ms" if r.get("h") else ""
    return f"{config_name(r)} n={r['elements']}{step}"


def job_of(r) -> tuple:
    """(code, element, elements, h, model, integration): what identifies a run."""
    return (r["code"], r["element"], r["elements"], r.get("h"), r.get("model"), r.get("integration"))


def own_yardstick(run: dict) -> str:
    return "exudyn" if run["code"] == "exudyn" else f"ours-{run['model']}"


def add_errors(runs, references: dict, error) -> None:
    """``run['errors'][name]`` = error(run, reference) for every reference, plus 'own'."""
    for r in runs:
        r["errors"] = {name: (error(r, ref) if r["completed"] else float("inf")) for name, ref in references.items()}
        r["errors"]["own"] = r["errors"][own_yardstick(r)]


def cheapest(runs, yardstick, threshold):
    ok = [r for r in runs if r["errors"][yardstick] < threshold]
    return min(ok, key=lambda r: r["time_s"]) if ok else None


def summary(r: dict | None, yardstick: str = "own") -> dict | None:
    if r is None:
        return None
    return {"job": list(job_of(r)), "label": label(r), "time_s": r["time_s"], "error": r["errors"][yardstick]}


def ratio_rows(runs, yardsticks):
    """Per yardstick and threshold: our cheapest run below it and ours / Exudyn for every Exudyn element."""
    ours = [r for r in runs if r["code"] == "ours"]
    rows, records = [], []
    for y in yardsticks:
        for thr in THRESHOLDS:
            best = cheapest(ours, y, thr)
            cells, rec = [], {"yardstick": y, "threshold": thr, "ours": summary(best, y), "ratios": {}}
            for kind in KINDS:
                peer = cheapest([r for r in runs if r["element"] == kind], y, thr)
                where = peer and f"n={peer['elements']}" + (f", {1e3 * peer['h']:g} ms" if peer.get("h") else "")
                rec["ratios"][kind] = peer and {"ratio": best and best["time_s"] / peer["time_s"],
                                                "exudyn": summary(peer, y)}
                cells.append("n/r" if peer is None else f"- ({where})" if best is None
                             else f"{best['time_s'] / peer['time_s']:.2f}x ({where})")
            rows.append([y, f"{100 * thr:g} %", label(best) if best else "not reached"] + cells)
            records.append(rec)
    return rows, records


def configurations(runs) -> list[str]:
    """Our configurations among ``runs``: element order of the registry, then model, then option."""
    order = {(el, m, o): i for i, (el, m, o) in enumerate((el, m, o) for el in ELEMENTS for m in MODELS
                                                          for o in INTEGRATIONS)}
    keys = {(r["element"], r["model"], r["integration"]) for r in runs if r["code"] == "ours"}
    return [f"{el} {m.upper()} {o}" for el, m, o in sorted(keys, key=order.get)]


def equal_accuracy(runs, picks=(), thresholds=THRESHOLDS) -> list[dict]:
    """The comparison at each threshold, every run against its own code's converged solution.

    Per threshold: Exudyn's cheapest run of each element below it
    (``exudyn``), each configuration of ours with its cheapest run below it
    and the ratios (or, if none is below it, its closest run), the best of
    ours, and each advisor pick (a job of ``runs``) with whether it met the
    threshold.  A ratio is our time over Exudyn's; None where an Exudyn
    element has no run below the threshold.
    """
    ours = [r for r in runs if r["code"] == "ours"]
    by_job = {job_of(r): r for r in runs}
    out = []
    for thr in thresholds:
        peers = {k: cheapest([r for r in runs if r["code"] == "exudyn" and r["element"] == k], "own", thr)
                 for k in KINDS}

        def ratios(r):
            return {k: (r["time_s"] / p["time_s"] if p is not None else None) for k, p in peers.items()}
        rows = []
        for name in configurations(runs):
            mine = [r for r in ours if config_name(r) == name]
            best = cheapest(mine, "own", thr)
            closest = min(mine, key=lambda r: (r["errors"]["own"], r["time_s"]))
            rows.append({"configuration": name, "run": summary(best), "ratios": best and ratios(best),
                         "closest": None if best else summary(closest)})
        best = cheapest(ours, "own", thr)
        advisor = []
        for p in picks:
            if p["threshold"] != thr:
                continue
            r = by_job.get(tuple(p["job"])) if p.get("job") else None
            advisor.append({"model": p["model"], "failed": p.get("failed"), "run": summary(r),
                            "met": r is not None and r["errors"]["own"] < thr, "ratios": r and ratios(r),
                            "predicted_error": p.get("predicted_error")})
        out.append({"threshold": thr, "exudyn": {k: summary(p) for k, p in peers.items()}, "configurations": rows,
                    "best": summary(best), "best_ratios": best and ratios(best), "advisor": advisor})
    return out


def ratio_cell(v) -> str:
    return "n/r" if v is None else f"{v:.2f}x"


def verdict(kind: str, ratio) -> str:
    """'met' / 'not met' against :data:`TARGETS`, or why there is no ratio."""
    if ratio is None:
        return f"no {kind} run below the threshold"
    return "met" if ratio <= TARGETS[kind] else "not met"


def winner_text(title: str, rec: dict, unit: str = "s") -> str:
    """The sentence of one scene and threshold: which of ours wins, where it is ahead or behind, the advisor."""
    thr = f"{100 * rec['threshold']:g} %"
    best, ratios = rec["best"], rec["best_ratios"]
    if best is None:
        return f"**{title}, {thr}:** no run of ours is below the threshold."
    parts = [f"{k} {ratio_cell(ratios[k])} (target {TARGETS[k]:g}x: {verdict(k, ratios[k])})" for k in KINDS]
    ahead = [k for k in KINDS if ratios[k] is not None and ratios[k] <= 1.0]
    behind = [k for k in KINDS if ratios[k] is not None and ratios[k] > 1.0]
    side = "; ".join(s for s in (f"ahead of {', '.join(ahead)}" if ahead else "",
                                 f"behind {', '.join(behind)}" if behind else "") if s)
    mine = best["label"].rsplit(" n=", 1)[0]
    others = sorted((c for c in rec["configurations"] if c["run"] and c["configuration"] != mine),
                    key=lambda c: c["run"]["time_s"])
    second = (f"; the next configuration, `{others[0]['run']['label']}`, takes "
              f"{others[0]['run']['time_s'] / best['time_s']:.2f}x its time" if others else "")
    text = (f"**{title}, {thr}:** of ours `{best['label']}` wins ({best['time_s']:.3g} {unit}, error "
            f"{100 * best['error']:.3g} %{second}); against Exudyn's cheapest run below {thr} it takes "
            + ", ".join(parts) + (f": {side}." if side else "."))
    for a in rec["advisor"]:
        if a["failed"]:
            text += f"  The advisor ({a['model'].upper()}) gave no pick: {a['failed']}."
            continue
        run = a["run"]
        text += (f"  The advisor's pick ({a['model'].upper()}) `{run['label']}` has error {100 * run['error']:.3g} % "
                 f"({'met' if a['met'] else '**missed the tolerance**'}), {run['time_s']:.3g} {unit}, "
                 f"{run['time_s'] / best['time_s']:.2f}x the winner's time; ge3d {ratio_cell(a['ratios']['ge3d'])}.")
    return text


def scale_times(table: list[dict], factor: float) -> list[dict]:
    """A copy of :func:`equal_accuracy`'s records with every run time times ``factor`` (e.g. 1e3: ms)."""
    import copy
    out = copy.deepcopy(table)
    for rec in out:
        for r in [rec["best"], *rec["exudyn"].values(), *(c["run"] for c in rec["configurations"]),
                  *(c["closest"] for c in rec["configurations"]), *(a["run"] for a in rec["advisor"])]:
            if r is not None:
                r["time_s"] *= factor
    return out


# ---------------------------------------------------------------- streams
class Stream:
    """The runs of one configuration at one time step, on ever finer meshes (``counts``).

    At one time step a finer mesh costs more, so no mesh finer than the
    first one whose error is below the smallest threshold can be the
    cheapest below any threshold: the stream stops there.  It also stops
    when, below the largest threshold, its error has twice in a row not
    fallen under :data:`FLOOR_GAIN` times its best so far (a floor: the time
    step's error, or the element's own limit), or at the end of ``counts``.
    A stream with a coarser step ``after`` starts at the mesh where that one
    first came below the largest threshold (coarser meshes are above it at
    any step: their error is the mesh's), or at its first mesh if that one
    never did.
    """

    def __init__(self, key: tuple, counts, after: Stream | None = None, thresholds=THRESHOLDS):
        self.key, self.counts, self.after, self.thresholds = key, tuple(counts), after, thresholds
        self.start = 0 if after is None else None
        self.errors, self.first_below, self.done, self.stalls = [], None, not counts, 0

    def ready(self) -> bool:
        if self.done:
            return False
        if self.start is None:
            a = self.after
            if a.first_below is None and not a.done:
                return False
            n0 = a.first_below if a.first_below is not None else self.counts[0]
            self.start = next((i for i, n in enumerate(self.counts) if n >= n0), len(self.counts) - 1)
        return True

    def job(self) -> tuple:
        code, element, h, model, integration = self.key
        return (code, element, self.counts[self.start + len(self.errors)], h, model, integration)

    def record(self, error: float) -> None:
        n = self.counts[self.start + len(self.errors)]
        best = min(self.errors, default=np.inf)
        self.errors.append(error)
        if error < max(self.thresholds) and self.first_below is None:
            self.first_below = n
        self.stalls = self.stalls + 1 if error < max(self.thresholds) and error > FLOOR_GAIN * best else 0
        self.done = (error < min(self.thresholds) or self.stalls >= 2
                     or self.start + len(self.errors) >= len(self.counts))


def step_streams(code, element, model, integration, counts, steps) -> list[Stream]:
    """One stream per step, coarsest step first, each after the coarser one."""
    out = []
    for h in sorted(steps, key=lambda h: -(h or 0)):
        out.append(Stream((code, element, h, model, integration), counts, out[-1] if out else None))
    return out


def screen(streams, solve, error, fixed=()) -> tuple[list, dict]:
    """The first sweep: run the streams (and the ``fixed`` jobs), the two codes in turn.

    The next run is of the code that has used less time so far, so that
    load from other processes falls on both.  Returns the jobs in the order
    run and their results.
    """
    streams = list(streams) + [Stream(tuple(j[:2]) + tuple(j[3:]), [j[2]]) for j in fixed]
    for s in streams[-len(fixed):] if fixed else ():
        s.thresholds = (0.0,)  # a fixed job runs whatever its error
    clock, turn, order, results = {"exudyn": 0.0, "ours": 0.0}, {"exudyn": 0, "ours": 0}, [], {}
    while True:
        ready = {c: [s for s in streams if s.key[0] == c and s.ready()] for c in clock}
        codes = [c for c in clock if ready[c]]
        if not codes:
            return order, results
        code = min(codes, key=clock.get)
        s = ready[code][turn[code] % len(ready[code])]
        turn[code] += 1
        job = s.job()
        if job not in results:
            results[job] = solve(job)
            order.append(job)
            clock[code] += results[job]["time_s"]
            print(f"  screen: {label(results[job]):44s} {results[job]['time_s']:8.4f} s", file=sys.stderr, flush=True)
        s.record(error(results[job]))


def sweeps(order, first: dict, solve, timed: int, first_timed: bool) -> list[dict]:
    """``timed`` sweeps over ``order`` (the screening sweep ``first`` is one of them if ``first_timed``).

    Returns one run per job: the first run's results with ``time_s`` the
    smallest and ``time_median_s`` the median of its timed solves.
    """
    samples = {j: [first[j]] if first_timed else [] for j in order}
    for sweep in range(timed - int(first_timed)):
        for j in order:
            r = solve(j)
            samples[j].append(r)
            print(f"  sweep {sweep + 1}: {label(r):44s} {r['time_s']:8.4f} s", file=sys.stderr, flush=True)
    runs = []
    for j in order:
        r = dict(first[j])
        times = [x["time_s"] for x in samples[j]]
        r.update(time_s=float(np.min(times)), time_median_s=float(np.median(times)), repeats=len(times))
        if all("setup_s" in x for x in samples[j]):  # the set-up, timed with every solve: its best too
            r["setup_s"] = float(np.min([x["setup_s"] for x in samples[j]]))
        runs.append(r)
    return runs


def with_setup(runs) -> list[dict]:
    """Copies of the runs that carry a set-up time (``setup_s``), timed with it: ``time_s`` = set-up + solve."""
    return [{**r, "time_s": r["time_s"] + r["setup_s"]} for r in runs if "setup_s" in r]


