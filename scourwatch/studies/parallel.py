"""The one parallel map of every study, sweep, campaign and soak: ``fn`` over ``args`` in order,
in this process, in forked workers with one BLAS thread each, or on a Dask scheduler.

One BLAS thread per worker: n processes × all-core BLAS pools spin against each other (measured
8 s a pass instead of 0.5 s on 2 cores; two campaigns with two threads each ran at half speed)."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

__all__ = ["imap", "map_list", "one_blas_thread", "workers_for"]


def one_blas_thread() -> None:
    """Limit this process's BLAS/OpenMP pools to one thread (a worker's initializer)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def workers_for(n_items: int, workers: int | None) -> int:
    """The worker processes worth starting for ``n_items`` (default: one per core)."""
    return max(1, min(workers or os.cpu_count() or 1, n_items))


def imap(
    fn: Callable[[Any], Any],
    args: Iterable[Any],
    workers: int | None = None,
    scheduler: str | None = None,
    isolate: bool = False,
) -> Iterator[Any]:
    """``fn(a)`` for each ``a``, yielded in the order of ``args`` as each becomes available.

    ``scheduler``: the address of a Dask distributed scheduler (the 'cluster' extra); else forked
    workers (``fn`` is pickled by name, so a module-level function or a ``functools.partial`` of
    one; ``args`` are pickled), or this process when one worker would do (``isolate``: never in
    this process, for jobs that change process state, such as a whole graph with its rclpy)."""
    items = list(args)
    if scheduler:
        yield from _on_dask(fn, items, scheduler)
        return
    n = workers_for(len(items), workers)
    if n == 1 and not isolate:
        yield from (fn(a) for a in items)
        return
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=one_blas_thread) as pool:
        yield from pool.map(fn, items, chunksize=1)


def map_list(
    fn: Callable[[Any], Any],
    args: Iterable[Any],
    workers: int | None = None,
    scheduler: str | None = None,
    done: Callable[[int], None] | None = None,
) -> list[Any]:
    """``imap`` as a list; ``done(k)`` hears the count of results so far (progress)."""
    out = []
    for r in imap(fn, args, workers, scheduler):
        out.append(r)
        if done is not None:
            done(len(out))
    return out


def _on_dask(fn: Callable[[Any], Any], items: list[Any], scheduler: str) -> Iterator[Any]:
    try:
        from distributed import Client
    except ImportError:
        raise RuntimeError(
            "--scheduler needs the 'cluster' extra: pip install 'scourwatch[cluster]'"
        ) from None
    with Client(scheduler, timeout="30s") as client:
        for f in client.map(fn, items, pure=False):
            yield f.result()
