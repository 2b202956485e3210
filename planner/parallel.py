"""An ordered, deterministic process-parallel map for the planner's embarrassingly parallel stages.

:func:`ordered_map` evaluates ``fn(item)`` for every item and returns the results in the items'
order, exactly as ``[fn(x) for x in items]`` would. With more than one worker, fewer than
``min_items`` items excepted, the work runs in child processes *forked* for this one call: ``fn``
(usually a closure over the site model, the reach model, the lattice, ...) and ``items`` are inherited
by the children, not pickled; only chunk bounds go out and results (numpy arrays, plain data) come
back over pipes. The children are gone when the call returns. Chunks are handed out on demand (an
idle worker gets the next one), so uneven items balance; the merge is in item order, so the result
does not depend on which worker finished first.

Why fork, and why a pool per call: the state a stage needs (coal shapes inside the site model,
lattices of hundreds of thousands of states, caches) is large and costly to pickle, and forked at the
moment of the call the children see exactly the parent's state. OMPL objects are never inherited: the
planner creates them locally inside each call (:class:`planner.reedsshepp.RSSpace`, the drive
searches), so a child makes its own. Coal and numpy hold no threads across a fork (OpenBLAS shuts its
threads down at fork). Where ``fork`` is not available (Windows), in a daemonic process (e.g. a
``multiprocessing.Pool`` worker) and in a process running other threads, the map runs in process.

Exceptions: the first item (in order) whose ``fn`` raises re-raises that exception in the parent, as
the in-process loop would. A worker that dies (killed, out of memory, a crash in native code) raises
:class:`WorkerError` naming its exit code, instead of hanging.

Counters: ``stats`` (e.g. :attr:`planner.clearance.SiteModel.stats`) is a dict of numbers that ``fn``
increments; each worker sends back what it added, and the parent adds it, so the figures read as if
the work had run in process.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait

from control.errors import LunarsweepError

#: largest default worker count (more rarely pays on the planner's stages)
MAX_DEFAULT_WORKERS = 4
#: below this many items the map runs in process (forking costs more than it saves)
MIN_ITEMS = 50
#: chunks per worker (load balance against per-chunk overhead)
CHUNKS_PER_WORKER = 8


class WorkerError(LunarsweepError):
    """A planner worker process died (or sent something unreadable) before finishing its work."""


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def default_workers() -> int:
    """The default worker count: the usable CPUs, at most :data:`MAX_DEFAULT_WORKERS`."""
    return min(MAX_DEFAULT_WORKERS, usable_cpus())


def fork_available() -> bool:
    """True where forking workers is possible and safe: the ``fork`` start method exists, this process
    is no daemon (those may not have children) and runs no other thread (a fork copies locks held by
    other threads: a child could wait on them forever)."""
    return (
        "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
        and threading.active_count() == 1
    )


def resolve_workers(workers: int | None) -> int:
    """``workers`` checked (>= 1), or :func:`default_workers` for None."""
    if workers is None:
        return default_workers()
    w = int(workers)
    if w < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    return w


def ordered_map(
    fn: Callable,
    items: Sequence,
    workers: int | None = 1,
    *,
    min_items: int = MIN_ITEMS,
    chunk: int | None = None,
    stats: dict | None = None,
    on_result: Callable[[int], None] | None = None,
) -> list:
    """``[fn(x) for x in items]``, in child processes when that pays.

    Args:
        fn: the function of one item; its results must pickle.
        items: the items (inherited by the children, never pickled).
        workers: process count; 1 (or None resolving to 1) runs in process.
        min_items: fewer items than this run in process.
        chunk: items per chunk (default: about :data:`CHUNKS_PER_WORKER` chunks per worker).
        stats: a dict of numbers ``fn`` increments; the workers' increments are added to it.
        on_result: called in the parent with each item's index, in order, as soon as every item
            up to it is done (progress messages).

    Raises:
        WorkerError: a worker process died.
        Exception: whatever ``fn`` raised on the first failing item.
    """
    n = len(items)

    def run(a: int, b: int) -> tuple[list, tuple | None]:
        res = []
        for i in range(a, b):
            try:
                res.append(fn(items[i]))
            except BaseException as exc:  # noqa: BLE001 - re-raised in the parent
                return res, (i, exc, traceback.format_exc())
        return res, None

    w = min(resolve_workers(workers), n)
    if w <= 1 or n < min_items or not fork_available():
        out = []
        for i, x in enumerate(items):
            out.append(fn(x))
            if on_result is not None:
                on_result(i)
        return out
    size = chunk or max(1, math.ceil(n / (w * CHUNKS_PER_WORKER)))
    bounds = [(a, min(n, a + size)) for a in range(0, n, size)]
    return _Pool(run, stats).run(bounds, w, on_result)


def map_slices(
    fn: Callable[[int, int], list],
    n: int,
    workers: int | None = 1,
    *,
    min_items: int = MIN_ITEMS,
    chunk: int | None = None,
    stats: dict | None = None,
) -> list:
    """``fn(0, n)`` computed as ``fn(a, b)`` over slices ``[a, b)`` of ``range(n)``, concatenated in order.

    For a vectorised ``fn`` whose result (a list of ``b - a`` entries) does not depend on how the
    range is cut (e.g. :meth:`planner.lattice.DriveLattice.connect` over a slice of poses); in process
    (one call ``fn(0, n)``) under the same conditions as :func:`ordered_map`.
    """
    w = min(resolve_workers(workers), n)
    if w <= 1 or n < min_items or not fork_available():
        return list(fn(0, n)) if n else []

    def run(a: int, b: int) -> tuple[list, tuple | None]:
        try:
            res = list(fn(a, b))
        except BaseException as exc:  # noqa: BLE001 - re-raised in the parent
            return [], (a, exc, traceback.format_exc())
        if len(res) != b - a:
            return [], (a, None, f"items {a}-{b - 1}: {len(res)} results for {b - a} items")
        return res, None

    size = chunk or max(1, math.ceil(n / (w * CHUNKS_PER_WORKER)))
    bounds = [(a, min(n, a + size)) for a in range(0, n, size)]
    return _Pool(run, stats).run(bounds, w, None)


class _Pool:
    """Forked workers for one :func:`ordered_map` call."""

    def __init__(self, run: Callable[[int, int], tuple[list, tuple | None]], stats: dict | None) -> None:
        self.run_chunk, self.stats = run, stats

    # ---------------------------------------------------------------- child side
    def _child(self, conn, parent_ends) -> None:
        for c in parent_ends:  # the parent's ends: EOF reaches us when the parent is gone
            c.close()
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
        stats = self.stats
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                return
            if msg is None:
                return
            a, b = msg
            before = dict(stats) if stats is not None else None
            res, err = self.run_chunk(a, b)
            delta = {k: stats[k] - before[k] for k in before} if stats is not None else None
            try:
                try:
                    conn.send((a, res, err, delta))
                except (OSError, EOFError):
                    raise
                except Exception as exc:  # an unpicklable result or exception
                    what = f"{type(exc).__name__}: {exc}"
                    text = f"items {a}-{b - 1}: the worker could not send its result: {what}"
                    conn.send((a, [], (a, None, text), delta))
            except (OSError, EOFError):  # the parent has gone (or given up on us): nothing to report to
                return

    # --------------------------------------------------------------- parent side
    def run(self, bounds: list[tuple[int, int]], n_workers: int, on_result) -> list:
        ctx = multiprocessing.get_context("fork")
        for stream in (sys.stdout, sys.stderr):  # a child must not flush the parent's buffered text
            try:
                stream.flush()
            except (AttributeError, ValueError, OSError):
                pass
        procs, conns = [], []
        ok = False
        try:
            for _ in range(n_workers):
                parent_end, child_end = ctx.Pipe()
                p = ctx.Process(target=self._child, args=(child_end, conns + [parent_end]), daemon=True)
                p.start()
                child_end.close()
                procs.append(p)
                conns.append(parent_end)
            out = self._drive(bounds, procs, conns, on_result)
            ok = True
            return out
        finally:
            for c in conns:
                if ok:
                    try:
                        c.send(None)
                    except (OSError, ValueError):
                        pass
                c.close()
            for p in procs:
                if not ok:  # an error or an interrupt: the rest of the work is not wanted
                    p.terminate()
                p.join(timeout=5.0)
                if p.is_alive():
                    p.kill()
                    p.join(timeout=5.0)

    def _drive(self, bounds, procs, conns, on_result) -> list:
        n = bounds[-1][1]
        results: list = [None] * n
        done = [False] * len(bounds)
        errors: dict[int, tuple] = {}
        todo = list(range(len(bounds)))[::-1]  # a stack: the next chunk is todo[-1]
        busy: dict[int, int] = {}  # worker -> chunk
        chunk_of = {a: ci for ci, (a, _b) in enumerate(bounds)}
        for wi, c in enumerate(conns):
            if todo:
                busy[wi] = todo.pop()
                c.send(bounds[busy[wi]])
        next_chunk = 0  # the first chunk not merged yet
        while next_chunk < len(bounds):
            ready = wait([conns[wi] for wi in busy] + [procs[wi].sentinel for wi in busy])
            for wi in list(busy):
                c, p = conns[wi], procs[wi]
                if c in ready or c.poll():
                    try:
                        a, res, err, delta = c.recv()
                    except (EOFError, OSError) as exc:
                        raise self._died(p, bounds[busy[wi]]) from exc
                    except Exception as exc:  # a result that does not unpickle
                        a0, b0 = bounds[busy[wi]]
                        raise WorkerError(f"a planner worker's result for items {a0}-{b0 - 1} cannot be "
                                          f"read: {type(exc).__name__}: {exc}") from exc
                    ci = chunk_of[a]
                    results[a : a + len(res)] = res
                    if err is not None:
                        errors[ci] = err
                    if delta and self.stats is not None:
                        for k, v in delta.items():
                            self.stats[k] += v
                    done[ci] = True
                    del busy[wi]
                    if todo and not errors:
                        busy[wi] = todo.pop()
                        c.send(bounds[busy[wi]])
                elif p.sentinel in ready:
                    raise self._died(p, bounds[busy[wi]])
            while next_chunk < len(bounds) and done[next_chunk]:
                a, b = bounds[next_chunk]
                if next_chunk in errors:
                    i, exc, text = errors[next_chunk]
                    if on_result is not None:
                        for j in range(a, i):
                            on_result(j)
                    if isinstance(exc, BaseException):
                        raise exc
                    raise WorkerError(f"a planner worker failed on {text}")
                if on_result is not None:
                    for j in range(a, b):
                        on_result(j)
                next_chunk += 1
        return results

    @staticmethod
    def _died(p, chunk: tuple[int, int]) -> WorkerError:
        p.join(timeout=1.0)
        code = p.exitcode
        how = f"was killed by signal {-code}" if code is not None and code < 0 else f"exited with code {code}"
        return WorkerError(
            f"a planner worker process (pid {p.pid}) {how} while working on items {chunk[0]}-{chunk[1] - 1}; "
            "rerun with --workers 1 to plan in one process"
        )


__all__ = [
    "MAX_DEFAULT_WORKERS",
    "MIN_ITEMS",
    "WorkerError",
    "default_workers",
    "fork_available",
    "map_slices",
    "ordered_map",
    "resolve_workers",
    "usable_cpus",
]
