"""Where scene jobs run: this process, spawned worker processes, or a Dask cluster.

Every scene job is a pure function of (job, knowledge, settings), so results
are identical whatever runs them (same order, same values); each runner hands
``collect(index, result)`` every result as it arrives.
"""

from __future__ import annotations

import contextlib
import functools

from analogy.constants import LIMITS
from analogy.errors import BadValueError, shown, whole_number

from .scenejob import run_scene

EXECUTORS: tuple[str, ...] = ("local", "dask")


#: Seconds a Dask scheduler has to accept a connection and answer who it is (distributed's own
#: default, 30 s, is spent in full retrying a closed port; a refused connection fails at once here).
SCHEDULER_TIMEOUT_S = 10.0


def check_executor(executor: str, scheduler) -> str:
    """``executor`` if valid with ``scheduler`` (Dask needs one, local takes none); else BadValueError.

    A scheduler address is checked before any work (:func:`check_scheduler`)."""
    if executor not in EXECUTORS:
        raise BadValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if executor == "dask":
        if scheduler is None:
            raise BadValueError("--executor dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
        distributed = _import_distributed()
        if not isinstance(scheduler, distributed.Client):
            check_scheduler(scheduler)
    elif scheduler is not None:
        raise BadValueError("--scheduler is for --executor dask")
    return executor


def check_scheduler(address, timeout: float = SCHEDULER_TIMEOUT_S) -> None:
    """BadValueError unless a Dask scheduler answers at ``address`` (``tcp://HOST:PORT``, ``tls://...``) within
    ``timeout`` seconds: a malformed address, a closed port (at once) and a listener that is no
    scheduler (after ``timeout``) are refused before a Client is made, whose failure would leave
    its event loop waiting at exit."""
    import asyncio
    import socket

    from distributed.comm import connect, parse_address, parse_host_port

    where = f"the Dask scheduler {shown(address)}"
    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            return  # in-process (inproc://) and other transports: the Client's own timeout
        host, port = parse_host_port(location)
    except (TypeError, ValueError) as exc:
        raise BadValueError(f"{where} is not an address like tcp://127.0.0.1:8786 ({exc})") from None
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise BadValueError(f"cannot reach {where}: {exc.strerror or exc}") from None

    async def identity():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            await comm.close()

    try:
        asyncio.get_running_loop()
        return  # called from async code (a notebook's loop): the connection was made, the Client says the rest
    except RuntimeError:
        pass
    try:
        reply = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (OSError, TimeoutError, asyncio.TimeoutError, ValueError) as exc:
        raise BadValueError(f"{where} did not answer as a Dask scheduler within {timeout:g} s "
                            f"({type(exc).__name__}{': ' + str(exc) if str(exc) else ''})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise BadValueError(f"{where} answered, but not as a Dask scheduler")


def check_workers(workers) -> int:
    """``workers`` if it is a whole number from 1 to LIMITS.workers, else BadValueError."""
    return whole_number("workers", workers, 1, LIMITS.workers)


def run_local(jobs, knowledge, settings, collect) -> None:
    """Run the jobs one after the other in this process."""
    for job in jobs:
        collect(*run_scene(job, knowledge, settings))


#: In a spawned pool worker only: the work its initializer was given (:func:`_spawned_pool`), which
#: :func:`_call` applies to each item. Set once per worker process, never in the parent.
_WORKER: dict = {}


def _worker_init(work) -> None:
    """Pool workers ignore Ctrl-C (the parent catches it and terminates them) and keep ``work``."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER["work"] = work


def _call(item):
    """The worker's ``work(item)``."""
    return _WORKER["work"](item)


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
def _spawned_pool(processes: int, work):
    """A pool of ``processes`` spawned workers that ignore Ctrl-C and apply ``work`` to what they are sent
    (map :func:`_call` over the items); terminated if the block raises (Ctrl-C in the parent included),
    else closed; always joined.

    ``work`` (with the knowledge it carries: 60 kB pickled for the shipped knowledge) goes to each worker
    once, when it starts, and the tasks carry only their items. With the knowledge in every task, one task
    nearly filled the 64 kB pipe to the workers, and Pool.terminate hung once in the test suite: its task
    thread was blocked writing a task to that pipe, with the workers gone, while terminate joined it
    (a known race of Pool.terminate, cpython issues 78178 and 96995; small tasks fit the pipe)."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    with _sigint_ignored():  # spawned children start with Ctrl-C ignored, before the initializer runs
        pool = context.Pool(processes=processes, initializer=_worker_init, initargs=(work,))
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
    with _spawned_pool(min(workers, len(items)), work) as pool:
        yield from pool.imap(_call, items, chunksize=1)


def run_pool(jobs, knowledge, settings, workers, collect) -> None:
    """Run the jobs in ``workers`` spawned processes; ``collect`` each result as it arrives."""
    task = functools.partial(run_scene, knowledge=knowledge, settings=settings)
    with _spawned_pool(min(workers, len(jobs)), task) as pool:
        for index, result in pool.imap_unordered(_call, jobs, chunksize=1):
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
        client = distributed.Client(scheduler, set_as_default=False, timeout=SCHEDULER_TIMEOUT_S) if own else scheduler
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
