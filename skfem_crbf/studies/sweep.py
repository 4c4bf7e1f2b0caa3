"""Run many cases through a ``concurrent.futures`` executor, resumable and cluster-ready.

Every finished case is its own result file (:func:`~skfem_crbf.studies.cases.run_case`
with a cache folder), so a rerun skips finished cases and an interrupted
sweep loses only the cases that were running.  Local processes are the
default; ``dask=ADDRESS`` sends the cases to a Dask ``distributed``
scheduler instead (``'local'`` starts a two-worker ``LocalCluster``).

Timed sweeps (CPU-time tables, the advisor's probes) run their cases one
at a time in this process, so that no two timed runs share a core.
"""
from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .cases import case_key, normalize, run_case


def _run(case: dict, cache_dir: str) -> dict:
    r = run_case(case, cache_dir)
    # history arrays travel back to the parent; they are small (samples x outputs)
    return r


def _label(i: int, case: dict) -> str:
    """``case 3 (ancf24 n=5 genalpha)``: cases are counted from 1, as a reader counts them."""
    return f"case {i + 1} ({case['element']} n={case['elements']} {case['integrator']})"


def check_cases(cases) -> list[dict]:
    """The normalized cases, or a ValueError naming the first bad one (``case 3: options: ...``)."""
    if not isinstance(cases, (list, tuple)):
        raise ValueError(f"cases must be a list of case objects, got {type(cases).__name__}")
    out = []
    for i, c in enumerate(cases):
        try:
            out.append(normalize(c))
        except ValueError as exc:
            raise ValueError(f"case {i + 1}: {exc}") from None
    return out


def pending(cases, cache_dir) -> list[dict]:
    """Cases without a result file in ``cache_dir``."""
    cache = Path(cache_dir)
    return [c for c in cases if not (cache / f"{case_key(c)}.npz").exists()]


def run_sweep(cases, cache_dir, workers: int = 2, timed: bool = False, dask: str | None = None,
              progress: bool = True) -> list[dict]:
    """Run ``cases`` (list of case dicts) and return their results in the same order.

    Parameters
    ----------
    cases
        Case parameter dicts (see :data:`~skfem_crbf.studies.cases.DEFAULTS`).
    cache_dir
        Result folder; finished cases found there are not rerun.
    workers
        Local worker processes (ignored with ``timed`` or ``dask``).
    timed
        Run the missing cases one after the other in this process: their
        wall times are then comparable (no two runs share a core).
    dask
        Address of a Dask scheduler (``'tcp://host:8786'``), or ``'local'``
        for a ``LocalCluster`` of ``workers`` single-threaded workers.
    """
    cases = check_cases(cases)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    cache = str(Path(cache_dir))
    Path(cache).mkdir(parents=True, exist_ok=True)
    todo = pending(cases, cache)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), desc="sweep cases", file=sys.stderr, leave=False)
    try:
        index = {id(c): i for i, c in enumerate(cases)}
        if todo and (timed or (workers <= 1 and dask is None)):
            for c in todo:
                _reported(lambda: run_case(c, cache), index[id(c)], c)
                if bar is not None:
                    bar.update(1)
        elif todo:
            executor, cleanup = _executor(workers, dask)
            try:
                futures = {executor.submit(_run, c, cache): c for c in todo}
                for fut in as_completed(futures):
                    c = futures[fut]
                    _reported(fut.result, index[id(c)], c)  # re-raise worker errors here, not silently
                    if bar is not None:
                        bar.update(1)
            finally:
                cleanup()
    finally:
        if bar is not None:
            bar.close()
    return [run_case(c, cache) for c in cases]  # all cached now: cheap reads


def _reported(run, i: int, case: dict):
    """``run()``, with a ValueError of the case (a value only the run can judge) naming the case."""
    try:
        return run()
    except ValueError as exc:
        raise ValueError(f"{_label(i, case)}: {exc}") from None


def _executor(workers: int, dask: str | None):
    if dask is None:
        ex = ProcessPoolExecutor(max_workers=workers)
        return ex, lambda: ex.shutdown(wait=True, cancel_futures=True)
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - optional dependency
        raise RuntimeError("the Dask path needs the 'distributed' package: pip install distributed") from None
    if dask == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        cluster, client = None, Client(dask)
    ex = client.get_executor()

    def cleanup():
        client.close()
        if cluster is not None:
            cluster.close()
    return ex, cleanup
