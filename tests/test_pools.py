"""Shared worker pools: one per (kind, workers) and program, borrowed by the executors of every study,
owned by the registry (a driver's close returns it), stopped by close_pools and at exit. (While a
local Dask cluster starts, this process solves units itself: tests/test_reliability.py checks that
the answers are the serial ones either way.)"""
import os

import optdesign as od
from optdesign import execution, registry


class Pid:
    def __call__(self, x):
        return os.getpid()


def pids(executor, n=24):
    return {v for _, v in executor.map(Pid(), list(range(n)))}


def test_studies_borrow_one_process_pool_and_the_registry_owns_it():
    execution.close_pools()
    first = execution.get_executor("process", workers=2)
    assert pids(first)
    seen = set(first._pool.executor._processes)          # every worker of the pool (by pid)
    assert len(seen) == 2
    first.close()                                      # a driver's close: the pool goes back, still running
    again = execution.get_executor("process", workers=2)
    assert pids(again) <= seen and os.getpid() not in seen   # (a quick worker may take every chunk)
    problem = registry.load("crosstube-sea")
    serial = od.multistart(problem, starts=12, seed=2, history=False)
    parallel = od.multistart(problem, starts=12, seed=2, history=False, executor="process", workers=2)
    assert [(r.x, r.f) for r in parallel.runs] == [(r.x, r.f) for r in serial.runs]
    assert pids(again) <= seen                          # the study ran on the same workers and left them up
    private = execution.ProcessExecutor(workers=2)      # built directly: its own pool, stopped by its close
    assert not pids(private) & seen
    private.close()
    execution.close_pools()
    fresh = execution.get_executor("process", workers=2)
    assert not pids(fresh) & seen                       # close_pools stopped the shared workers
    fresh.close()


def test_a_local_dask_cluster_is_shared_too():
    execution.close_pools()
    a = execution.get_executor("dask", workers=2)
    workers = set(a.client().scheduler_info()["workers"])
    a.close()
    b = execution.get_executor("dask", workers=2)
    assert set(b.client().scheduler_info()["workers"]) == workers
    assert os.getpid() not in pids(b)                  # a running cluster computes every unit
    b.close()
    execution.close_pools()
