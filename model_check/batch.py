"""Many independent jobs, one function mapped over items on a ``concurrent.futures`` executor
(issue 15 section 6; spec/experiment.md section 6).

In this process (``jobs=1``), on a pool of ``jobs`` processes, or on a Dask cluster
(``dask=ADDRESS``, the optional extra ``help-alliance[dask]``). The results come back in the
order of the items, whoever computed them, so what a caller writes does not depend on where it
ran. ``fn`` and the items must pickle: a module-level function, or a ``functools.partial`` of
one.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import importlib
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from reference.errors import InputError

T = TypeVar("T")
R = TypeVar("R")

CONNECT_SECONDS = 10
"""How long ``--dask`` waits for its scheduler before it says it cannot reach it."""


class BatchUnavailable(InputError):
    """The executor asked for cannot be had: dask missing, a scheduler out of reach (exit 2)."""


def refuse_both(jobs: int, dask: str | None) -> None:
    """``--jobs`` and ``--dask`` name two places to run: a cluster's workers are its jobs."""
    if dask is not None and jobs != 1:
        raise BatchUnavailable(
            f"--jobs {jobs}: expected no --jobs with --dask (the cluster's workers run the jobs)"
        )


def mapped(
    fn: Callable[[T], R],
    items: Sequence[T],
    jobs: int = 1,
    dask: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[R]:
    """``[fn(x) for x in items]``, computed where asked; ``progress(done)`` after each result."""
    tell = progress or (lambda _: None)
    if dask is None and jobs == 1:
        results = []
        for x in items:
            results.append(fn(x))
            tell(len(results))
        return results
    with _executor(jobs, dask) as pool:
        pending = {pool.submit(fn, x): k for k, x in enumerate(items)}
        found: dict[int, R] = {}
        for future in concurrent.futures.as_completed(pending):
            found[pending[future]] = future.result()
            tell(len(found))
    return [found[k] for k in range(len(items))]


@contextlib.contextmanager
def _executor(jobs: int, dask: str | None) -> Iterator[concurrent.futures.Executor]:
    """The executor, shut down at the end. On an error or Ctrl-C the jobs not yet done are
    cancelled: an executor's own exit would wait for every one of them."""
    if dask is None:
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=jobs, initializer=_worker)
        try:
            yield pool
        finally:
            pool.shutdown(cancel_futures=True)
        return
    with dask_client(dask) as client:
        cluster = client.get_executor()
        finished = False
        try:
            yield cluster
            finished = True
        finally:
            cluster.shutdown(wait=finished)


def _worker() -> None:
    """A pool process leaves Ctrl-C to the process that started it, which cancels the rest,
    and ends quietly on SIGTERM and SIGHUP: the handlers it was forked with are the command
    line's, which would say "stopped" once per process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


@contextlib.contextmanager
def dask_client(address: str) -> Iterator[Any]:
    """A ``distributed.Client`` of the scheduler at ``address``, or one line saying why not.
    (Typed ``Any``: distributed, an optional extra, has no annotations for strict mypy.)"""
    try:
        distributed: Any = importlib.import_module("distributed")
    except ImportError:
        raise BatchUnavailable(
            f"--dask {address}: this needs dask: pip install 'help-alliance[dask]'"
        ) from None
    try:
        # Reached once first: a Client that fails to connect is left half made, and its
        # finaliser then waits 20 s at exit and prints a traceback.
        asyncio.run(_reach(address))
    except Exception as e:  # unreachable, malformed, or something else answering there
        raise BatchUnavailable(
            f"--dask {address}: cannot reach a Dask scheduler there: {str(e).splitlines()[0]}"
        ) from None
    with distributed.Client(address, timeout=CONNECT_SECONDS) as client:
        yield client


async def _reach(address: str) -> None:
    comm: Any = importlib.import_module("distributed.comm")
    comm = await comm.connect(address, timeout=CONNECT_SECONDS)
    await comm.close()
