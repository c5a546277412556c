"""Executors: one interface, chunked process pool, problems shipped by reference, order-free solves."""
import os
import pickle
import threading

import numpy as np
import pytest

import optdesign as od
from optdesign import execution, registry, sampling
from optdesign.drivers.local import StartBlocks
from optdesign.drivers.multistart import start_points


class Square:
    def __call__(self, x):
        if x == 13:
            raise ValueError("thirteen is unlucky")
        return x * x


class WhereAmI:
    """Reports the worker process and the identity of the compiled problem it holds."""

    def __init__(self, cp):
        self.cp = cp

    def __call__(self, x):
        return os.getpid(), id(self.cp), self.cp.name


class Counter:
    def __init__(self):
        self.n = 0

    def update(self, k):
        self.n += k


@pytest.fixture(scope="module")
def pool():
    ex = execution.get_executor("process", workers=2)
    yield ex
    ex.close()


def test_get_executor_names_and_errors():
    assert execution.get_executor(None).name == "serial"
    assert execution.get_executor("serial", workers=1).name == "serial"
    ex = execution.get_executor("process", workers=3)
    assert ex.name == "process" and ex.workers == 3
    ex.close()  # never started: nothing to stop
    custom = execution.SerialExecutor()
    assert execution.get_executor(custom) is custom
    assert execution.owns("process") and execution.owns(None) and not execution.owns(custom)
    for kw, words in [(dict(executor="threads"), "unknown executor 'threads'"),
                      (dict(executor="serial", workers=4), "needs executor 'process' or 'dask'"),
                      (dict(executor="process", scheduler="tcp://h:1"), "needs executor 'dask'"),
                      (dict(executor="process", workers=0), "positive integer"),
                      (dict(executor="dask", workers=2, scheduler="tcp://h:1"), "give one of them"),
                      (dict(executor=42), "executor must be one of")]:
        with pytest.raises(od.InputError, match=words):
            execution.get_executor(**kw)


def test_chunks_partition_the_units():
    for n, w in [(1, 2), (7, 2), (100, 2), (2000, 2), (2000, 8), (33, 1)]:
        parts = execution.chunks(n, w)
        flat = [i for c in parts for i in c]
        assert flat == list(range(n))
        assert max(len(c) for c in parts) <= execution.MAX_CHUNK
        if n >= 16 * w:  # enough chunks to balance the workers, unless capped by MAX_CHUNK
            assert len(parts) >= 4 * w or max(len(c) for c in parts) == execution.MAX_CHUNK
    assert [len(c) for c in execution.chunks(10, 2, chunksize=4)] == [4, 4, 2]


def test_process_map_yields_every_unit_once(pool):
    bar = Counter()
    got = dict(pool.map(Square(), [i for i in range(40) if i != 13], progress=bar))
    assert sorted(got) == list(range(39)) and bar.n == 39
    items = [i for i in range(40) if i != 13]
    assert all(got[k] == items[k] ** 2 for k in got)


def test_process_map_raises_a_unit_exception_after_its_finished_units(pool):
    seen = []
    with pytest.raises(ValueError, match="unlucky"):
        for i, v in pool.map(Square(), list(range(20)), progress=None):
            seen.append(i)
    # chunks of 2: unit 12 shares unit 13's chunk and is delivered before the exception
    assert 12 in seen and 13 not in seen


def test_problem_travels_by_reference_and_is_built_once_per_worker(pool):
    problem = registry.load("crosstube-sea")
    cp = od.compile(problem)
    cp.solver("sqp")  # a built solver must not be pickled
    blob = execution.dumps(WhereAmI(cp))
    assert len(blob) < 2000
    out = [v for _, v in pool.map(WhereAmI(cp), list(range(60)))]
    assert {name for _, _, name in out} == {"crosstube-sea"}
    per_worker = {}
    for pid, ident, _ in out:
        per_worker.setdefault(pid, set()).add(ident)
    assert os.getpid() not in per_worker
    assert all(len(ids) == 1 for ids in per_worker.values())  # one compiled problem per worker


def _hand_built():
    p = od.Problem("hand-built")
    x = p.variable("x", lower=-2, upper=3)
    y = p.variable("y", lower=-2, upper=3)
    p.minimize((x - 1) ** 2 + 10 * (y - x**2) ** 2 + 0.1 * od_sin(3 * x))
    p.subject_to(x + y <= 2.5, name="sum")
    return p


def od_sin(v):
    import casadi as ca

    return ca.sin(v)


def test_problem_without_source_is_pickled_and_gives_identical_answers(pool):
    problem = _hand_built()
    cp = od.compile(problem)
    pts = start_points(cp, 24, "lhs", 5)
    unit = StartBlocks(cp, cp.param_vector(), "sqp", 0, pts)
    serial = [unit(i) for i in range(len(pts))]
    spawned = dict(pool.map(unit, list(range(len(pts)))))
    for i, r in enumerate(serial):
        assert r.x == spawned[i].x and r.f == spawned[i].f and r.status == spawned[i].status


def test_unpicklable_problem_is_refused_clearly():
    problem = _hand_built()
    problem.metadata["callback"] = lambda v: v
    cp = od.compile(problem)
    with pytest.raises(od.InputError, match="cannot be sent to worker processes.*registry.load"):
        execution.dumps(StartBlocks(cp, cp.param_vector(), "sqp", 0, [cp.reference_x]))


def test_problem_changed_after_loading_is_caught_in_the_worker(pool):
    problem = registry.load("crosstube-sea")
    x1 = problem.symbol("x1")
    problem.subject_to(x1 <= 0.04, name="extra")
    with pytest.raises(od.InputError, match="differs from the one in the main process"):
        list(pool.map(WhereAmI(od.compile(problem)), [0, 1]))


def test_each_thread_gets_its_own_copy():
    """Dask workers may run several threads: never one solver shared between threads."""
    problem = registry.load("crosstube-sea")
    blob = execution.dumps(WhereAmI(od.compile(problem)))
    ids = []

    def run():
        (_, (_, ident, _)), = execution._run_chunk("tok-threads", blob, [(0, 0)])[0]
        ids.append(ident)

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(ids) == 2 and ids[0] != ids[1]


def test_sqp_answers_do_not_depend_on_solve_order():
    """qpOASES warm-starts from the previous solve; every solve must start from a fresh memory."""
    cp = od.compile(registry.load("crosstube-sea"))
    pts = start_points(cp, 30, "lhs", 1)
    pv = cp.param_vector()
    forward = [cp.solve_nlp(x, pv, method="sqp").x for x in pts]
    backward = [cp.solve_nlp(x, pv, method="sqp").x for x in pts[::-1]][::-1]
    alone = od.compile(registry.load("crosstube-sea")).solve_nlp(pts[17], pv, method="sqp").x
    assert all(np.array_equal(a, b) for a, b in zip(forward, backward))
    assert np.array_equal(alone, forward[17])


def test_unit_seed_validation():
    assert sampling.unit_seed(1, 2).entropy == [1, 2]
    with pytest.raises(od.InputError, match="non-negative integer"):
        sampling.unit_seed(None, 0)
    with pytest.raises(od.InputError):
        sampling.unit_seed(1, -1)


def test_pickled_payload_is_plain_pickle():
    blob = execution.dumps(Square())
    assert isinstance(pickle.loads(blob), Square)


def test_dask_at_a_scheduler_address_with_threaded_workers():
    """A running cluster (here one worker with two threads) gives the serial answer."""
    import logging

    from distributed import LocalCluster

    problem = registry.load("crosstube-sea")
    serial = od.multistart(problem, starts=16, seed=3, history=False)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        remote = od.multistart(problem, starts=16, seed=3, history=False, scheduler=cluster.scheduler_address)
    assert [(r.x, r.f, r.status) for r in remote.runs] == [(r.x, r.f, r.status) for r in serial.runs]


def _closed_port() -> int:
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    return port


def test_unreachable_scheduler_fails_fast_with_a_clear_message(tmp_path, capsys):
    import time

    from optdesign import cli

    address = f"tcp://127.0.0.1:{_closed_port()}"
    t0 = time.perf_counter()
    with pytest.raises(od.InputError) as err:
        execution.get_executor("dask", scheduler=address)
    assert time.perf_counter() - t0 < 5.0
    msg = str(err.value)
    assert address in msg and "dask scheduler" in msg and "dask worker" in msg and "\n" not in msg
    with pytest.raises(od.InputError, match="malformed"):
        execution.check_scheduler("tcp://127.0.0.1:notaport")
    # through the command line: exit 2, one line, nothing stored
    store = tmp_path / "s.sqlite"
    t0 = time.perf_counter()
    code = cli.main(["multistart", "crosstube-sea", "--starts", "4", "--executor", "dask", "--scheduler", address,
                     "--store", str(store), "--out", str(tmp_path / "out"), "--quiet"])
    err_text = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - t0 < 8.0
    assert err_text.count("\n") == 1 and address in err_text and "Traceback" not in err_text
    assert not store.exists()


class Overlap:
    """Measures how many threads are inside the unit at once."""

    inside = 0
    most = 0
    guard = threading.Lock()

    def __call__(self, x):
        import time

        with Overlap.guard:
            Overlap.inside += 1
            Overlap.most = max(Overlap.most, Overlap.inside)
        time.sleep(0.02)
        with Overlap.guard:
            Overlap.inside -= 1
        return x


class ThreadSafeOverlap(Overlap):
    thread_safe = True


@pytest.mark.parametrize("cls, most", [(Overlap, 1), (ThreadSafeOverlap, 2)])
def test_threads_of_one_worker_run_casadi_units_one_at_a_time(cls, most):
    # two threads building CasADi expressions at once segfault (about 1 run in 10 on crosstube-sea),
    # so the units of one worker process are serialised unless they declare thread_safe
    payload = execution.dumps(cls())
    token = f"overlap-{cls.__name__}"
    Overlap.most = 0
    results = []
    threads = [threading.Thread(target=lambda: results.append(execution._run_chunk(token, payload,
                                                                                    list(enumerate(range(5))))))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(err is None and [v for _, v in out] == list(range(5)) for out, err in results)
    assert Overlap.most == most
