"""One BLAS thread for the analysis: its matrices are small (tens of cluster sizes) and its dot products short.

A threaded OpenBLAS call on a ~30 x 30 ``eigh`` or a 30,000-element ``dot`` costs more in waking and waiting
for threads than it saves, and far more when the cores are busy (measured: six wls fits 26 s with two
threads under load, 5.4 s with one). `single_blas_thread` limits every BLAS library loaded in the process
(numpy's and scipy's OpenBLAS) for the duration of a call, and restores the caller's setting afterwards.
`thread_map` runs independent pieces of such work (the axes of a log) side by side instead.

Work that holds the GIL (a Python loop, drawing a figure) cannot share the cores through threads: `fork_call`
and `forked_map` run it in forked copies of the process (on Linux, `can_fork`), which need not pickle their
inputs, only their results.
"""

from __future__ import annotations

import functools
import os
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

_controller = None


def _get_controller():
    global _controller
    if _controller is None:
        import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS, so that the controller sees it)
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()  # scanning the loaded libraries costs ms; once per process
    return _controller


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Context in which BLAS runs on one thread (numpy's and scipy's libraries); restored on exit.

    Examples
    --------
    >>> import numpy as np
    >>> with single_blas_thread():
    ...     lam = np.linalg.eigvalsh(np.eye(3))
    >>> lam.tolist()
    [1.0, 1.0, 1.0]
    """
    with _get_controller().limit(limits=1, user_api="blas"):
        yield


def with_single_blas_thread(func: F) -> F:
    """Decorator: run ``func`` inside `single_blas_thread`."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_blas_thread():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


# CPython's GIL switch interval while axes run side by side (its default is 5 ms)
_SWITCH_INTERVAL = 0.0005
_switch_lock = threading.Lock()
_switch_users = 0
_switch_saved = 0.0


@contextmanager
def short_switch_interval(interval: float = _SWITCH_INTERVAL) -> Iterator[None]:
    """Context in which the interpreter's GIL switch interval (`sys.setswitchinterval`) is at most ``interval``
    seconds; the caller's value is restored when the last such context (of any thread) exits.

    A thread that releases the GIL for each numpy call on a block of samples (the Allan variance's 32,768-
    sample blocks, the noise identification's cluster series) must wait for the GIL at the end of every call
    while another thread runs Python code (a fit, the window search, an import); it gets it only when that
    thread is made to yield, after the switch interval. At 5 ms the block loops crawl beside a fit: measured
    on ``imuavar analyze mpu9250-sim`` (two axis threads), 10.5 s at 5 ms, 9.8 s at 1 ms, 9.7 s at 0.5 ms.

    Examples
    --------
    >>> import sys
    >>> before = sys.getswitchinterval()
    >>> with short_switch_interval(0.0005):
    ...     inside = sys.getswitchinterval()
    >>> inside <= 0.0005, sys.getswitchinterval() == before
    (True, True)
    """
    global _switch_users, _switch_saved
    with _switch_lock:
        if _switch_users == 0:
            _switch_saved = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, _switch_saved))
        _switch_users += 1
    try:
        yield
    finally:
        with _switch_lock:
            _switch_users -= 1
            if _switch_users == 0:
                sys.setswitchinterval(_switch_saved)


def thread_map(func: Callable[[Any], Any], items, workers: int) -> list:
    """``[func(x) for x in items]``, on ``workers`` threads when more than one (the order is kept).

    For work that spends its time in numpy and scipy calls on large arrays, which release the GIL; while the
    threads run, the GIL switch interval is short (`short_switch_interval`).

    Examples
    --------
    >>> thread_map(abs, [-1, 2, -3], workers=2)
    [1, 2, 3]
    """
    items = list(items)
    if workers <= 1 or len(items) <= 1:
        return [func(x) for x in items]
    from concurrent.futures import ThreadPoolExecutor

    with short_switch_interval(), ThreadPoolExecutor(max_workers=min(workers, len(items)),
                                                     thread_name_prefix="imuavar-axis") as pool:
        return list(pool.map(func, items))


class Forked:
    """A call running in a forked copy of this process (`fork_call`): `result` waits for what it returned (or
    raises what it raised), `cancel` stops it."""

    def __init__(self, pid: int, read_end: int):
        self.pid, self._read_end = pid, read_end

    def result(self):
        import pickle

        try:
            with os.fdopen(self._read_end, "rb") as pipe:
                message = pipe.read()
        finally:
            self._read_end = None
            _, status = os.waitpid(self.pid, 0)
            self.pid = None
        if not message:
            raise RuntimeError("a forked worker process ended without a result (exit code "
                               f"{os.waitstatus_to_exitcode(status)})")
        ok, payload = pickle.loads(message)
        if not ok:
            raise payload
        return payload

    def cancel(self) -> None:
        if self.pid is None:
            return
        if self._read_end is not None:
            with suppress(OSError):
                os.close(self._read_end)
        with suppress(OSError):
            os.kill(self.pid, 9)
        with suppress(OSError):
            os.waitpid(self.pid, 0)
        self.pid = None


def can_fork() -> bool:
    """Whether work can go to forked copies of this process (`fork_call`): on Linux only, where ``fork`` is the
    platform's way (macOS' system libraries and Windows have none that is safe)."""
    return hasattr(os, "fork") and sys.platform.startswith("linux")


def fork_call(func: Callable[[], Any]) -> Forked:
    """Start ``func()`` in a forked copy of this process and return at once (`Forked`; `can_fork` must hold).

    For work that holds the GIL (Python loops, drawing), which threads cannot run side by side. The child
    inherits everything (``func`` need not be picklable); what it returns must be. It leaves without running
    atexit handlers or flushing inherited buffers.

    Examples
    --------
    >>> fork_call(lambda: sum(range(10))).result()
    45
    """
    read_end, write_end = os.pipe()
    with warnings.catch_warnings():
        # Python 3.12+ warns of forking a process with threads (BLAS workers, an import, tqdm's monitor): a child
        # could inherit a lock one of them held. The children here run numpy code or draw figures and write
        # files, which take none of those locks
        warnings.filterwarnings("ignore", "This process .* is multi-threaded", DeprecationWarning)
        pid = os.fork()
    if pid == 0:
        try:
            os.close(read_end)
            _child_run(func, write_end)
        finally:
            os._exit(0)
    os.close(write_end)
    return Forked(pid, read_end)


def _child_run(func: Callable[[], Any], write_end: int) -> None:
    """A forked child's work (`fork_call`): its result, or the exception it raised, pickled to the pipe."""
    import pickle

    try:
        message = pickle.dumps((True, func()))
    except BaseException as exc:  # noqa: BLE001  (every failure goes back to the parent)
        try:
            message = pickle.dumps((False, exc))
        except Exception:  # noqa: BLE001  (an exception that cannot be pickled: its text)
            message = pickle.dumps((False, RuntimeError(f"{type(exc).__name__}: {exc}")))
    with os.fdopen(write_end, "wb") as pipe:
        pipe.write(message)


def forked_map(func: Callable[[Any], Any], items, workers: int) -> list:
    """``[func(x) for x in items]``, the items shared between this process and ``workers - 1`` forked copies of it.

    For work that holds the GIL, which threads cannot run side by side (drawing and saving matplotlib
    figures). Items go to the processes in turn (item ``k`` to process ``k % workers``), each child's share
    through `fork_call`. Where `can_fork` does not hold or ``workers`` is 1, the items run here in order; a
    share whose fork fails (no memory or process to be had) runs here too.

    Examples
    --------
    >>> forked_map(abs, [-1, 2, -3], workers=2)
    [1, 2, 3]
    """
    items = list(items)
    workers = min(workers, len(items))
    if workers <= 1 or not can_fork():
        return [func(x) for x in items]
    children: list[tuple[int, Forked]] = []
    results: list = [None] * len(items)
    here = [0]
    try:
        for w in range(1, workers):
            try:
                children.append((w, fork_call(functools.partial(_share, func, items[w::workers]))))
            except OSError:  # no process to be had (memory, a process limit): that share runs here
                here.append(w)
        for w in here:
            results[w::workers] = _share(func, items[w::workers])
        while children:
            w, child = children.pop(0)
            results[w::workers] = child.result()
        return results
    finally:
        for _, child in children:  # this process failed first: stop and reap the others
            child.cancel()


def _share(func: Callable[[Any], Any], items: list) -> list:
    return [func(x) for x in items]


#: Extra working memory (bytes) allowed for analysing axes side by side: a column's analysis holds about 16
#: column-sized temporaries, so a 20-million-row log (160 MB per column) is analysed one axis at a time and
#: its peak stays within 3x the data.
_PARALLEL_MEMORY = 512 * 2**20


def axis_workers(n_rows: int, n_axes: int) -> int:
    """Threads for analysing ``n_axes`` columns of ``n_rows`` samples: one per core (at most one per axis)
    while the extra memory stays within `_PARALLEL_MEMORY` (`cores` counts them).

    Examples
    --------
    >>> axis_workers(20_000_000, 6)
    1
    """
    by_memory = 1 + _PARALLEL_MEMORY // (16 * 8 * max(n_rows, 1))
    return int(max(1, min(cores(), n_axes, by_memory)))


def cores() -> int:
    """The cores this process may run on; ``OMP_NUM_THREADS``, when set, caps it (a dask worker of
    `imuavar.fleet` has it at 1, so a fleet's processes do not each start threads or processes)."""
    count = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    cap = os.environ.get("OMP_NUM_THREADS", "").strip()
    if cap.isdigit() and int(cap) > 0:
        count = min(count, int(cap))
    return count


def import_in_background(module: str) -> threading.Thread:
    """Start importing ``module`` on a daemon thread and return the thread.

    For a module needed only at the end (matplotlib, for the plots): its import is mostly reading and
    compiling files, which overlaps the reading and analysis of a log. A failed import is left for the
    caller's own ``import``, which raises it where it belongs.

    Examples
    --------
    >>> import_in_background("json").join()
    """
    import importlib

    def run() -> None:
        try:
            importlib.import_module(module)
        except Exception:  # noqa: BLE001  (the caller's import reports it)
            pass

    thread = threading.Thread(target=run, name=f"imuavar-import-{module}", daemon=True)
    thread.start()
    return thread
