"""Where scene jobs run: this process, spawned worker processes, or a Dask cluster.

Every scene job is a pure function of (job, knowledge, settings), so results
are identical whatever runs them (same order, same values); each runner hands
``collect(index, result)`` every result as it arrives.
"""

from __future__ import annotations

import contextlib
import functools

from analogy.errors import BadValueError

from .scenejob import run_scene

EXECUTORS: tuple[str, ...] = ("local", "dask")


def check_executor(executor: str, scheduler) -> str:
    """``executor`` if valid with ``scheduler`` (Dask needs one, local takes none); else BadValueError."""
    if executor not in EXECUTORS:
        raise BadValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if executor == "dask":
        if scheduler is None:
            raise BadValueError("--executor dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
        _import_distributed()
    elif scheduler is not None:
        raise BadValueError("--scheduler is for --executor dask")
    return executor


def check_workers(workers) -> int:
    """``workers`` if it is a whole number >= 1, else BadValueError."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise BadValueError(f"workers must be a whole number >= 1, got {workers!r}")
    return workers


def run_local(jobs, knowledge, settings, collect) -> None:
    """Run the jobs one after the other in this process."""
    for job in jobs:
        collect(*run_scene(job, knowledge, settings))


def _worker_init() -> None:
    """Pool workers ignore Ctrl-C: the parent catches it and terminates them."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT inside the block (main thread only; elsewhere a no-op): children inherit it."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _spawned_pool(processes: int):
    """A pool of ``processes`` spawned workers that ignore Ctrl-C; terminated if the block raises
    (Ctrl-C in the parent included), else closed; always joined."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    with _sigint_ignored():  # spawned children start with Ctrl-C ignored, before the initializer runs
        pool = context.Pool(processes=processes, initializer=_worker_init)
    try:
        yield pool
    except BaseException:
        pool.terminate()
        raise
    else:
        pool.close()
    finally:
        pool.join()


def ordered_map(work, items, workers: int):
    """``work(item)`` for each of ``items``, results in order: here, or in ``workers`` spawned processes
    (Ctrl-C in the parent ends them; ``work`` must be picklable, e.g. a module-level function or partial)."""
    if workers <= 1 or len(items) <= 1:
        for item in items:
            yield work(item)
        return
    with _spawned_pool(min(workers, len(items))) as pool:
        yield from pool.imap(work, items, chunksize=1)


def run_pool(jobs, knowledge, settings, workers, collect) -> None:
    """Run the jobs in ``workers`` spawned processes; ``collect`` each result as it arrives."""
    task = functools.partial(run_scene, knowledge=knowledge, settings=settings)
    with _spawned_pool(min(workers, len(jobs))) as pool:
        for index, result in pool.imap_unordered(task, jobs, chunksize=1):
            collect(index, result)


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise BadValueError(
            "--executor dask needs dask and distributed, which are not installed: pip install 'dask[distributed]' "
            "(or analogy[dask])"
        ) from None
    return distributed


def run_dask(jobs, knowledge, settings, scheduler, collect) -> None:
    """Run the jobs on a Dask cluster (``scheduler``: an address or a distributed.Client)."""
    distributed = _import_distributed()
    own = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler, set_as_default=False) if own else scheduler
    except (OSError, ValueError, TimeoutError) as exc:
        raise BadValueError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
    futures = []
    try:
        shared = client.scatter(knowledge, broadcast=True)
        futures = [client.submit(run_scene, job, shared, settings, pure=False) for job in jobs]
        for future in distributed.as_completed(futures, loop=client.loop):
            index, result = future.result()
            collect(index, result)
    except BaseException:
        if futures:
            client.cancel(futures)
        raise
    finally:
        if own:
            client.close()
