"""2000-start multistart (IPOPT on crosstube-sea, a few ms per solve): serial against the process
executor with 2 workers and a local Dask cluster with 2 workers.

* warm: the executors as a program gets them after its first parallel study
  (``od.multistart(..., executor="process", workers=2)``: the shared pool of
  :mod:`optdesign.execution`, its workers running and their problem compiled), each side run once
  before the timing, then the three alternate ``repeats`` times (medians);
* cold: each side in a fresh process, timed after its imports: loading the problem, compiling it
  and, for the parallel executors, starting the workers (which import optdesign and compile the
  problem themselves) are all inside the timing -- what one ``optdesign multistart --executor
  NAME --workers 2`` pays.

``ratio`` is the slower executor's warm speed-up over serial; every figure is reported.
``cpu_capacity`` calibrates the machine: two CPU loops in two processes against one alone (2.0 on
an idle 2-core machine; on a shared one it bounds any speed-up).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import alternate, fresh, spread  # noqa: E402

METHOD = "ipopt"
KINDS = ("serial", "process", "dask")


def multistart(problem, n, kind):
    import optdesign as od

    kw = {} if kind == "serial" else {"executor": kind, "workers": 2}
    return od.multistart(problem, starts=n, seed=0, method=METHOD, history=False, progress=False, **kw)


def cold(kind: str, n: int) -> dict:
    """One multistart in this (fresh) process: problem load, compile and worker start included."""
    t0 = time.perf_counter()
    import optdesign  # noqa: F401 - imports are not timed
    from optdesign import registry

    t1 = time.perf_counter()
    res = multistart(registry.load("crosstube-sea"), n, kind)
    return {"seconds": time.perf_counter() - t1, "import_s": t1 - t0,
            "answers": [[r.f, r.status] for r in res.runs]}


def _burn(_=None) -> float:
    t0 = time.perf_counter()
    x = 0
    for i in range(5_000_000):
        x += i
    return time.perf_counter() - t0


def parallel_capacity(workers: int = 2) -> float:
    """How many cores the machine gives us now: ``workers`` x (one CPU loop alone / the same loop
    run in ``workers`` processes at once). 2.0 on an idle 2-core machine; less when shared."""
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(workers) as pool:
        pool.map(_burn, range(workers))  # workers started
        alone = min(_burn() for _ in range(2))
        together = max(pool.map(_burn, range(workers)))
    return workers * alone / together


def _same(a, b) -> bool:
    return all(r.x == q.x and r.f == q.f and r.status == q.status for r, q in zip(a.runs, b.runs))


def run(quick: bool = False) -> dict:
    from optdesign import registry

    n = 2000                      # --quick: the same starts (worker start-up weighs on fewer), one repeat
    repeats = 1 if quick else 3
    problem = registry.load("crosstube-sea")
    capacity = [parallel_capacity(2)]
    for kind in KINDS:
        multistart(problem, 20, kind)  # warm: solvers built, pools started and their workers compiled
    timed = alternate({kind: (lambda kind=kind: multistart(problem, n, kind)) for kind in KINDS}, repeats)
    capacity.append(parallel_capacity(2))
    colds = {kind: fresh("benchmarks.bench_parallel", "cold", kind, n) for kind in KINDS}
    capacity.append(parallel_capacity(2))
    serial = timed["serial"][2]
    identical = all(_same(serial, timed[k][2]) for k in KINDS) and all(
        c["answers"] == colds["serial"]["answers"] for c in colds.values())
    warm = {k: timed["serial"][0] / timed[k][0] for k in ("process", "dask")}
    cold_speedup = {k: colds["serial"]["seconds"] / colds[k]["seconds"] for k in ("process", "dask")}
    warm_spread = {k: spread([s / p for s, p in zip(timed["serial"][1], timed[k][1])]) for k in ("process", "dask")}
    worst = min(warm, key=warm.get)
    cap = sorted(capacity)[len(capacity) // 2]
    return {
        "name": "parallel_speedup_2_workers",
        "ours": n / timed[worst][0], "baseline": n / timed["serial"][0], "ratio": warm[worst],
        "ratio_spread": warm_spread[worst], "ratio_cold": min(cold_speedup.values()), "unit": "starts/s",
        "target": 1.6, "target_cold": 1.4,
        "speedup_process_warm": warm["process"], "speedup_dask_warm": warm["dask"],
        "speedup_process_cold": cold_speedup["process"], "speedup_dask_cold": cold_speedup["dask"],
        "target_process_cold": 1.4, "target_dask_cold": 1.3,
        "speedup_spread_warm": warm_spread,
        **{f"seconds_{k}_warm": timed[k][0] for k in KINDS}, **{f"seconds_{k}_cold": colds[k]["seconds"] for k in KINDS},
        "identical_answers": identical, "cpu_capacity": cap, "cpu_capacity_samples": capacity,
        "ms_per_start_serial": 1e3 * timed["serial"][0] / n,
        "notes": (f"{n} LHS starts (seed 0), IPOPT on crosstube-sea, 2 workers; warm = median of {repeats} alternated "
                  f"runs with the shared pools running: process {warm['process']:.2f}x, dask {warm['dask']:.2f}x "
                  f"(the table shows the slower, {worst}); cold = fresh processes, problem load, compile and worker "
                  f"start included: process {cold_speedup['process']:.2f}x (target 1.4), dask "
                  f"{cold_speedup['dask']:.2f}x (target 1.3); the same answers on every executor: {identical}. "
                  f"cpu_capacity {cap:.2f} (2 x one CPU loop alone / two at once, median of samples between the runs) "
                  "bounds any speed-up on a shared machine"),
    }


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
