"""The planner's process-parallel map (planner/parallel.py) and plans that do not depend on the worker count.

The map is checked against its definition, ``[fn(x) for x in items]`` (order, values, the first
failing item's exception, counters), and for the failure a pool must not hide: a worker that dies
raises :class:`WorkerError` instead of hanging. The plan check forces every parallel stage on (the
size thresholds patched down) on a generated field and compares the plan text with the in-process one.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

import planner.parallel as par
from planner.fieldgen import benchmark_field
from planner.parallel import WorkerError, map_slices, ordered_map
from planner.planfile import dumps_plan

needs_fork = pytest.mark.skipif(not par.fork_available(), reason="no fork start method here")


@needs_fork
@pytest.mark.parametrize("n, workers, chunk", [(50, 2, None), (137, 2, 1), (200, 3, 7), (61, 4, None)])
def test_ordered_map_equals_the_loop(n, workers, chunk):
    rng = np.random.default_rng(n)
    data = rng.normal(size=(n, 5))  # inherited by the workers, not sent

    def fn(i):
        return {"i": i, "pid": os.getpid(), "v": data[i] * 3.0 + i}

    seen = []
    out = ordered_map(fn, range(n), workers, chunk=chunk, on_result=seen.append)
    assert [r["i"] for r in out] == list(range(n))
    assert seen == list(range(n))
    for i, r in enumerate(out):
        np.testing.assert_array_equal(r["v"], data[i] * 3.0 + i)
    pids = {r["pid"] for r in out}
    assert os.getpid() not in pids  # the work ran in the children
    assert 1 < len(pids) <= workers


def test_in_process_when_one_worker_or_small():
    pid = os.getpid()
    for items, workers in ((range(200), 1), (range(10), 4)):
        out = ordered_map(lambda i: (i, os.getpid()), items, workers)
        assert out == [(i, pid) for i in items]
    assert map_slices(lambda a, b: list(range(a, b)), 30, 2) == list(range(30))


@needs_fork
def test_map_slices_concatenates_in_order():
    out = map_slices(lambda a, b: [(i, os.getpid()) for i in range(a, b)], 500, 2, min_items=1, chunk=33)
    calls = {p for _i, p in out}
    assert [i for i, _p in out] == list(range(500))
    assert os.getpid() not in calls


@needs_fork
def test_counters_are_added_back():
    stats = {"calls": 0, "seconds": 0.0}

    def fn(i):
        stats["calls"] += 1
        stats["seconds"] += 0.25
        return i

    ordered_map(fn, range(120), 2, stats=stats)
    assert stats == {"calls": 120, "seconds": 30.0}


class _Boom(ValueError):
    pass


@needs_fork
def test_first_failing_item_raises_its_exception():
    def fn(i):
        if i in (66, 67, 118):
            raise _Boom(f"item {i}")
        return i

    with pytest.raises(_Boom, match="item 66"):
        ordered_map(fn, range(150), 2, chunk=5)


@needs_fork
def test_dead_worker_is_an_error_not_a_hang():
    def fn(i):
        if i == 80:
            os.kill(os.getpid(), signal.SIGKILL)
        return i

    with pytest.raises(WorkerError, match="killed by signal 9"):
        ordered_map(fn, range(120), 2)
    # and the map still works afterwards (nothing left behind)
    assert ordered_map(lambda i: i * i, range(60), 2) == [i * i for i in range(60)]


@needs_fork
def test_plan_does_not_depend_on_workers(monkeypatch):
    import planner.plan as plan_mod
    import planner.planbuild as build_mod
    import planner.reachtable as reach_mod
    from planner.plan import plan_scenario

    sc = benchmark_field(60)
    one = plan_scenario(sc, seed=0, workers=1)
    runs = []
    real_run = par._Pool.run

    def counted(self, bounds, n_workers, on_result):
        runs.append((len(bounds), n_workers))
        return real_run(self, bounds, n_workers, on_result)

    monkeypatch.setattr(par._Pool, "run", counted)
    monkeypatch.setattr(reach_mod, "REACH_MIN_PANELS", 2)
    monkeypatch.setattr(plan_mod, "CONNECT_MIN_POSES", 2)
    monkeypatch.setattr(plan_mod, "DRIVE_MIN_LEGS", 2)
    monkeypatch.setattr(build_mod, "BUILD_MIN_STANCES", 2)
    two = plan_scenario(sc, seed=0, workers=2)
    # reach table, lattice junctions, drives and plan build all went through the pool
    assert len(runs) >= 4 and all(w == 2 for _n, w in runs)
    one["summary"]["planning_time"] = two["summary"]["planning_time"] = 0.0
    assert dumps_plan(one) == dumps_plan(two)


def test_in_process_while_another_thread_runs():
    import threading

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        out = ordered_map(lambda i: os.getpid(), range(100), 2)
    finally:
        stop.set()
        t.join()
    assert set(out) == {os.getpid()}  # a fork could copy a lock the other thread holds: not forked


def test_cli_reports_a_dead_worker(monkeypatch, tmp_path, capsys):
    import planner.plan as plan_mod

    msg = "a planner worker process (pid 1) was killed by signal 9 while working on items 0-9"

    def dies(*_a, **_k):
        raise WorkerError(msg)

    monkeypatch.setattr(plan_mod, "plan_scenario", dies)
    rc = plan_mod.plan_command("scenarios/vsat_pair.yaml", tmp_path / "out", workers=2)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert err == [f"plan: {msg}"]
