"""One BLAS thread for the analysis: its matrices are small (tens of cluster sizes) and its dot products short.

A threaded OpenBLAS call on a ~30 x 30 ``eigh`` or a 30,000-element ``dot`` costs more in waking and waiting
for threads than it saves, and far more when the cores are busy (measured: six wls fits 26 s with two
threads under load, 5.4 s with one). `single_blas_thread` limits every BLAS library loaded in the process
(numpy's and scipy's OpenBLAS) for the duration of a call, and restores the caller's setting afterwards.
`thread_map` runs independent pieces of such work (the axes of a log) side by side instead.

Work that holds the GIL (a Python loop, a fit, drawing a figure) cannot share the cores through threads:
`fork_call` and `forked_map` run it in forked copies of the process (on Linux, `can_fork`), which need not
pickle their inputs, only their results; `fork_call(..., shared=True)` hands its result to every process
forked after it too.
"""

from __future__ import annotations

import contextlib
import ctypes  # noqa: F401  (a forked child imports nothing: a half-done import on another thread would hang it)
import functools
import gc
import mmap
import os
import pickle
import signal
import struct
import sys
import tempfile
import threading
import traceback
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
    _start_deferred_imports()
    if workers <= 1 or len(items) <= 1:
        return [func(x) for x in items]
    from concurrent.futures import ThreadPoolExecutor

    with short_switch_interval(), ThreadPoolExecutor(max_workers=min(workers, len(items)),
                                                     thread_name_prefix="imuavar-axis") as pool:
        return list(pool.map(func, items))


# Python 3.12+ warns of forking a process with threads: a child could inherit a lock another thread held.
# `can_fork` allows a fork only beside this package's own threads, which hold none a child takes
warnings.filterwarnings("ignore", message=r"This process .* is multi-threaded", category=DeprecationWarning,
                        module=r"imuavar\._threads")


class Forked:
    """A call running in a forked copy of this process (`fork_call`): `result` waits for what it returned (or
    raises what it raised), `cancel` stops it."""

    def __init__(self, pid: int, read_end: int):
        self.pid: int | None = pid
        self._read_end: int | None = read_end

    def result(self):
        payload, received = None, False
        try:
            with os.fdopen(self._read_end, "rb") as pipe:
                self._read_end = None
                try:
                    payload, received = pickle.load(pipe), True
                except Exception:  # noqa: BLE001  (nothing, or a stream cut short: no result, said below)
                    pass
        except BaseException:  # an interrupt while waiting: the child is stopped, not left behind
            self.cancel()
            raise
        status = self._reap()
        if not received:
            raise _no_result(status)
        ok, value = payload
        if not ok:
            raise value
        return value

    def cancel(self) -> None:
        """Stop the child (if it runs) and reap it."""
        if self._read_end is not None:
            with suppress(OSError):
                os.close(self._read_end)
            self._read_end = None
        if self.pid is not None:
            with suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)
            self._reap()

    def _reap(self) -> int | None:
        pid, self.pid = self.pid, None
        if pid is None:
            return None
        try:
            return os.waitpid(pid, 0)[1]
        except ChildProcessError:  # reaped by someone else (SIGCHLD ignored): its message is what counts
            return None


class SharedForked(Forked):
    """A forked call whose result this process and every process forked from it later can receive
    (`fork_call` with ``shared``): the child writes it into an anonymous file that they all inherit, and its
    exit closes the pipe's only write end, which each receiver waits for. A receiver keeps the value, so a
    process forked after it has received inherits it. Only the process that started the call stops or
    reaps the child."""

    def __init__(self, pid: int, read_end: int, store: int):
        super().__init__(pid, read_end)
        self._store: int | None = store
        self._owner = os.getpid()
        self._outcome: tuple | None = None

    def result(self):
        if self._outcome is None:
            if self._read_end is None:
                raise RuntimeError("a forked worker process was stopped before its result")
            try:
                while os.read(self._read_end, 4096):  # nothing comes: the end of the file is the child's exit
                    pass
            except BaseException:
                self.cancel()
                raise
            payload = None
            with suppress(Exception):  # (nothing, or a file cut short by a dying child: no result)
                payload = _read_shared(self._store)
            status = self._close()
            if payload is None:  # kept, as a result is: every later call raises it too
                payload = (False, _no_result(status))
            self._outcome = payload
        ok, value = self._outcome
        if not ok:
            raise value
        return value

    def cancel(self) -> None:
        """Stop the child (from the process that started it) and close this process' ends."""
        if self.pid is not None and os.getpid() == self._owner:
            with suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)
        self._close()

    def _close(self) -> int | None:
        for name in ("_read_end", "_store"):
            fd = getattr(self, name)
            if fd is not None:
                with suppress(OSError):
                    os.close(fd)
                setattr(self, name, None)
        return self._reap() if os.getpid() == self._owner else None


def _no_result(status: int | None) -> RuntimeError:
    return RuntimeError("a forked worker process ended without a result"
                        + (f" (exit code {os.waitstatus_to_exitcode(status)})" if status is not None else ""))


def can_fork() -> bool:
    """Whether work can go to forked copies of this process (`fork_call`): on Linux (macOS' system libraries
    and Windows have no safe ``fork``), from the main thread, with no other threads than this package's own
    (named ``imuavar-...``) and tqdm's monitor, so that no lock a child needs (matplotlib's drawing lock, a
    stream's) can be held by a thread that does not exist in the child. Called from a thread of the caller's
    own, the work stays in this process."""
    if not (hasattr(os, "fork") and sys.platform.startswith("linux")):
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    return all(t is threading.current_thread() or t.name.startswith("imuavar-") or type(t).__name__ == "TMonitor"
               for t in threading.enumerate())


def fork_call(func: Callable[[], Any], shared: bool = False) -> Forked:
    """Start ``func()`` in a forked copy of this process and return at once (`Forked`; `can_fork` must hold).

    For work that holds the GIL (Python loops, drawing), which threads cannot run side by side. The child
    inherits everything (``func`` need not be picklable); what it returns must be, and is streamed back. It
    dies with this process, and leaves without running atexit handlers or flushing inherited buffers. An
    OSError from the fork itself (no memory or process to be had) is raised here. With ``shared`` the result
    can also be received in processes forked from this one while the call runs (`SharedForked`).

    Examples
    --------
    >>> fork_call(lambda: sum(range(10))).result()
    45
    >>> shared = fork_call(lambda: "for every process", shared=True)
    >>> forked_map(lambda _: shared.result(), range(2), workers=2) if can_fork() else ["for every process"] * 2
    ['for every process', 'for every process']
    """
    store = _anonymous_file() if shared else None
    read_end, write_end = os.pipe()
    parent = os.getpid()
    signals = {signal.SIGINT, signal.SIGTERM}
    # no interrupt between the fork and the child's own handling: it would unwind the caller's code in the child
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        pid = os.fork()
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        os.close(read_end)
        os.close(write_end)
        raise
    if pid == 0:
        code = 1
        try:
            os.close(read_end)
            # the collector would walk every inherited object, writing to the pages this process shares with
            # its parent, which the kernel then copies: those objects are left out of its collections
            gc.freeze()
            _deferred.clear()  # (the parent's to start, after forking)
            _die_with(parent)
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            if store is None:
                _child_run(func, write_end)
            else:
                _child_run(func, os.dup(store), shared=True)  # the pipe stays open until this process exits
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    forked = Forked(pid, read_end) if store is None else SharedForked(pid, read_end, store)
    try:  # an interrupt held back during the fork arrives here: the child is stopped, not lost with its pid
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    except BaseException:
        forked.cancel()
        raise
    return forked


def _anonymous_file() -> int:
    """A descriptor of an empty file in memory, gone when the last process holding it closes it."""
    try:
        return os.memfd_create("imuavar-shared", os.MFD_CLOEXEC)
    except (AttributeError, OSError):  # no memfd (an old kernel): an unlinked temporary file
        fd, path = tempfile.mkstemp(prefix="imuavar-shared-")
        os.unlink(path)
        return fd


def _die_with(parent: int) -> None:
    """Have the kernel kill this (forked) process when its parent dies (Linux ``PR_SET_PDEATHSIG``), so that no
    child outlives a killed run holding its output folder's lock; gone already if the parent is."""
    with suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)


def _child_run(func: Callable[[], Any], write_end: int, shared: bool = False) -> None:
    """A forked child's work (`fork_call`): its result streamed to the pipe (or laid out in the shared file,
    `_write_shared`), or the exception it raised (its text, with the child's traceback, where the exception
    itself cannot be sent)."""
    with os.fdopen(write_end, "wb") as pipe:
        try:
            outcome = (True, func())
        except BaseException as exc:  # noqa: BLE001  (every failure goes back to the parent)
            outcome = (False, _sendable(exc))
        if shared:
            _write_shared(pipe, outcome)
        else:
            pickle.dump(outcome, pipe, protocol=5)  # streamed: no second copy of a large result


def _sendable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a RuntimeError with its text and the child's traceback."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001  (an exception that cannot be sent)
        text = "".join(traceback.format_exception(exc)).rstrip()
        return RuntimeError(f"{type(exc).__name__}: {exc} (in a forked worker process:\n{text})")


_HEADER = struct.Struct("<QQ")  # the shared file's pickle length and buffer count; then each buffer's place
_ALIGN = 64


def _write_shared(file, value) -> None:
    """``value`` into a shared file (`SharedForked`): its pickle with the large arrays' memory out of band,
    each at an aligned offset, so that a receiver maps them instead of copying them (`_read_shared`)."""
    buffers: list[pickle.PickleBuffer] = []
    main = pickle.dumps(value, protocol=5, buffer_callback=buffers.append)
    raws = [b.raw() for b in buffers]
    offset = _HEADER.size * (1 + len(raws)) + len(main)
    places = []
    for raw in raws:
        offset = -(-offset // _ALIGN) * _ALIGN
        places.append((offset, raw.nbytes))
        offset += raw.nbytes
    file.write(_HEADER.pack(len(main), len(raws)) + b"".join(_HEADER.pack(*p) for p in places) + main)
    for (at, _), raw in zip(places, raws, strict=True):
        file.seek(at)
        file.write(raw)


def _read_shared(fd: int):
    """What `_write_shared` wrote: its arrays are read-only views of the file's pages, mapped, not copied (the
    mapping lives as long as they do)."""
    view = memoryview(mmap.mmap(fd, os.fstat(fd).st_size, access=mmap.ACCESS_READ))
    n_main, n_buffers = _HEADER.unpack_from(view, 0)
    places = [_HEADER.unpack_from(view, _HEADER.size * (1 + k)) for k in range(n_buffers)]
    start = _HEADER.size * (1 + n_buffers)
    if any(at + size > view.nbytes for at, size in places) or start + n_main > view.nbytes:
        raise EOFError("the shared file is cut short")
    return pickle.loads(view[start:start + n_main], buffers=[view[at:at + size] for at, size in places])


def forked_map(func: Callable[[Any], Any], items, workers: int) -> list:
    """``[func(x) for x in items]``, the items shared between this process and ``workers - 1`` forked copies of it.

    For work that holds the GIL, which threads cannot run side by side (an axis' fits, drawing and saving
    matplotlib figures). Each process takes the next item when it is free (`_Claims`), so a slow item does not
    hold up the ones behind it; the children's results come back through `fork_call`. Where `can_fork` does not
    hold (e.g. on another thread) or ``workers`` is 1, the items run here in order; where a fork fails (no
    memory or process to be had), the processes there are take the items.

    Examples
    --------
    >>> forked_map(abs, [-1, 2, -3], workers=2)
    [1, 2, 3]
    """
    items = list(items)
    workers = min(workers, len(items))
    if workers <= 1 or not can_fork():
        _start_deferred_imports()
        return [func(x) for x in items]
    _finish_imports()
    claims = _Claims(len(items))
    children: list[Forked] = []
    results: list = [None] * len(items)
    # while the children live, this process' collections leave the objects it shares with them alone too (see
    # fork_call), unless the caller freezes objects of its own
    freeze = gc.get_freeze_count() == 0
    if freeze:
        gc.freeze()
    try:
        for _ in range(1, workers):
            try:
                children.append(fork_call(functools.partial(_take, func, items, claims)))
            except OSError:  # no process to be had (memory, a process limit): the others take its items
                break
        started = _start_deferred_imports()
        with short_switch_interval() if started else contextlib.nullcontext():  # (see thread_map)
            taken = _take(func, items, claims)
        while children:
            taken += children.pop(0).result()
        for k, value in taken:
            results[k] = value
        return results
    finally:
        claims.close()
        for child in children:  # this process failed first: stop and reap the others
            child.cancel()
        if freeze:
            gc.unfreeze()


class _Claims:
    """The item numbers of a `forked_map`, each taken once by whichever process reads it next: runs of them,
    as fixed-size tokens, in a pipe whose write end is closed once they are in (Linux reads a pipe under
    its lock, so a read of one token returns a whole one; an empty pipe reads as its end)."""

    _TOKEN = struct.Struct("<qq")  # (first, past-last) item of a run
    _MAX_TOKENS = 256  # 4 KiB, one page: the least a pipe holds (Linux shrinks pipes to it when short of pages)

    def __init__(self, n_items: int):
        per_token = -(-n_items // self._MAX_TOKENS)
        tokens = b"".join(self._TOKEN.pack(k, min(k + per_token, n_items)) for k in range(0, n_items, per_token))
        self._read_end, write_end = os.pipe()
        try:
            os.write(write_end, tokens)
        finally:
            os.close(write_end)

    def take(self) -> range:
        """The next run of items (empty when none is left)."""
        token = os.read(self._read_end, self._TOKEN.size) if self._read_end is not None else b""
        return range(*self._TOKEN.unpack(token)) if token else range(0)

    def close(self) -> None:
        if self._read_end is not None:
            with suppress(OSError):
                os.close(self._read_end)
            self._read_end = None


def _take(func: Callable[[Any], Any], items: list, claims: _Claims) -> list[tuple[int, Any]]:
    """One process' share of a `forked_map`: ``(k, func(items[k]))`` for each item it takes."""
    done = []
    while run := claims.take():
        done += [(k, func(items[k])) for k in run]
    return done


def _finish_imports() -> None:
    """Wait for this package's background imports (`import_in_background`): a child forked during one would
    find that module half imported, its import lock held by a thread it does not have, and hang on using it."""
    for thread in threading.enumerate():
        if thread.name.startswith(_IMPORT_THREAD) and thread is not threading.current_thread():
            thread.join()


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


_IMPORT_THREAD = "imuavar-import-"
_deferred: list[str] = []  # modules to import once the next map of the axes has forked (`import_in_background`)


def import_in_background(module: str, *, after_fork: bool = False) -> threading.Thread | None:
    """Start importing ``module`` on a daemon thread and return the thread.

    For a module needed only at the end (matplotlib, for the plots): its import is mostly reading and
    compiling files, which overlaps the reading and analysis of a log. A failed import is left for the
    caller's own ``import``, which raises it where it belongs. With ``after_fork`` the import starts (and
    None is returned) when the next `forked_map` has forked its processes, or when a map that does not fork
    begins (`thread_map`): a process forked while it runs would have to wait for it (`_finish_imports`).

    Examples
    --------
    >>> import_in_background("json").join()
    """
    if after_fork:
        _deferred.append(module)
        return None
    import importlib

    def run() -> None:
        try:
            importlib.import_module(module)
        except Exception:  # noqa: BLE001  (the caller's import reports it)
            pass

    thread = threading.Thread(target=run, name=f"{_IMPORT_THREAD}{module}", daemon=True)
    thread.start()
    return thread


def _start_deferred_imports() -> bool:
    """Start the imports `import_in_background` deferred; whether there were any."""
    started = bool(_deferred)
    while _deferred:
        import_in_background(_deferred.pop(0))
    return started
