"""The fast paths of `imuavar analyze` give what the straightforward computations give.

Each test holds the plain formula (the code the fast path replaced) as its oracle and states the tolerance
from the rounding the two differ by.
"""

from __future__ import annotations

import dataclasses
import errno
import os
import sys

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from imuavar.avar import _overlapping_sumsq


def _reference_sumsq(y: np.ndarray, sizes) -> np.ndarray:
    """Overlapping sums of squared second differences in extended precision (the definition, SP 1065 Eq. 14)."""
    phase = np.concatenate(([0.0], np.cumsum(y.astype(np.longdouble))))
    out = []
    for m in sizes:
        d = phase[2 * m:] - 2 * phase[m:-m] + phase[:-2 * m]
        out.append(float((d * d).sum()))
    return np.array(out)


@pytest.mark.parametrize("kind", ["white", "random walk"])
def test_overlapping_kernel_matches_extended_precision(kind):
    # sizes on both sides of the kernel's chunk (2**15 positions): the in-chunk and the strided visiting order
    rng = np.random.default_rng(3)
    n = 150_000
    y = rng.normal(size=n) if kind == "white" else 0.01 * rng.normal(size=n) + 1e-3 * np.cumsum(rng.normal(size=n))
    y = y - y.mean()
    sizes = np.array([1, 2, 3, 7, 100, 5000, 32768, 32769, 40000, 74999])
    ours = _overlapping_sumsq(y, sizes)
    # each window sum is accurate to about one rounding of its own size; over sums of >= 2 terms, 1e-12
    np.testing.assert_allclose(ours, _reference_sumsq(y, sizes), rtol=1e-12)


@pytest.mark.parametrize("stop", [None, 97_001])
def test_sizes_formed_block_by_block_together_give_the_same_sums_to_the_bit(monkeypatch, stop):
    # the small sizes visit each block once for all of them; each size must still add its blocks in the same
    # order as on its own, so the sums cannot differ by a single rounding
    import imuavar.avar as avar

    rng = np.random.default_rng(5)
    y = rng.normal(size=140_000) + 1e-4 * np.cumsum(rng.normal(size=140_000))
    y = y - y.mean()
    sizes = np.array([1, 2, 3, 5, 8, 100, 4096, 8192, 8193, 20_000, 40_000])
    assert sizes[0] <= avar._CACHED_SIZE < sizes[-1]  # the premise: some sizes take each route
    together = _overlapping_sumsq(y, sizes, stop=stop)
    monkeypatch.setattr(avar, "_CACHED_SIZE", 0)
    np.testing.assert_array_equal(together, _overlapping_sumsq(y, sizes, stop=stop))


def test_single_blas_thread_limits_and_restores():
    from imuavar._threads import single_blas_thread

    before = [(i["filepath"], i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas"]
    with single_blas_thread():
        inside = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    after = [(i["filepath"], i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas"]
    assert inside == {1}
    assert after == before


# ---------------------------------------------------------------------------------- noise identification
def _noise_id_reference(y: np.ndarray, m: int, dmax: int) -> tuple[int, float, int, float]:
    """Riley & Greenhall's procedure as first written: reshape-mean clusters, np.polyfit detrend."""
    n_avg = y.size // m
    x = y[: n_avg * m].reshape(n_avg, m).mean(axis=1)
    t = np.arange(n_avg)
    x = x - np.polyval(np.polyfit(t, x, 1), t)
    d = 0
    while True:
        dev = x - x.mean()
        r1 = float(dev[:-1] @ dev[1:]) / float(dev @ dev)
        delta = r1 / (1.0 + r1)
        if delta < 0.25 or d >= dmax:
            return min(max(int(-round(2 * delta) - 2 * d), -2), 2), -2.0 * (delta + d), d, delta
        x = np.diff(x)
        d += 1


def _power_law(alpha: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """Rate noise with PSD ~ f**alpha (FFT-shaped white noise), plus an offset and a drift."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n)
    f[0] = f[1]
    y = np.fft.irfft(spectrum * f ** (alpha / 2.0), n)
    return y / y.std() + 5.0 + 1e-4 * np.arange(n) / n


@pytest.mark.parametrize("alpha", [-2, -1, 0, 1, 2])
def test_noise_id_equals_reference(alpha):
    from imuavar.accuracy import noise_id
    from imuavar.avar import cluster_sizes

    rng = np.random.default_rng(10 + alpha)
    n = 60_001  # no cluster size of the log grid divides it, so every m drops a remainder
    y = np.column_stack([_power_law(alpha, n, rng), _power_law(alpha, n, rng)])
    sizes = cluster_sizes(n, "log")
    for dmax in (2, 3):
        ident = noise_id(y, sizes, 100.0, dmax=dmax)
        for j in range(2):
            for i in np.flatnonzero(ident.identified):
                a, a_f, d, delta = _noise_id_reference(np.ascontiguousarray(y[:, j]), int(sizes[i]), dmax)
                assert (ident.alpha[i, j], ident.d[i, j]) == (a, d), (alpha, dmax, j, sizes[i])
                # the two differ by the rounding of cluster sums and of the line fit (measured <= 2e-14)
                assert ident.alpha_float[i, j] == pytest.approx(a_f, abs=1e-9)
                assert ident.rho[i, j] == pytest.approx(delta, abs=1e-9)


def test_noise_id_repeat_is_unaffected_by_mutation_and_sees_new_data():
    from imuavar.accuracy import noise_id

    rng = np.random.default_rng(4)
    y = np.cumsum(rng.standard_normal(20_000))
    first = noise_id(y, [1, 10, 100])
    expected = first.alpha.copy()
    first.alpha[:] = 7  # the caller's arrays are its own
    np.testing.assert_array_equal(noise_id(y, [1, 10, 100]).alpha, expected)
    y[:] = rng.standard_normal(y.size)  # same array, new content
    np.testing.assert_array_equal(noise_id(y, [1, 10, 100]).alpha, 0)


@pytest.mark.parametrize("n", [3, 10, 1001])
def test_detrending_and_lag1_autocorrelation_are_their_definitions(n):
    # _detrended is the residual of np.polyfit(t, x, 1) (its docstring), _lag1_acf Riley & Greenhall's Eq. (2),
    # the lag-1 autocorrelation about the mean, here of series whose mean (5) is as large as their spread and
    # has a line on it. Sums of x**2 less n xbar**2 cancel (1 + 5**2) / 1 in 26: about 26 n roundings, < 1e-11
    from imuavar.accuracy._noise_id import _detrended, _lag1_acf

    rng = np.random.default_rng(n)
    t = np.arange(n)
    x = 5.0 + 0.01 * t + rng.standard_normal(n)
    np.testing.assert_allclose(_detrended(x), x - np.polyval(np.polyfit(t, x, 1), t), rtol=0, atol=1e-12)
    dev = x - x.mean()
    assert _lag1_acf(x) == pytest.approx(float(dev[:-1] @ dev[1:]) / float(dev @ dev), rel=1e-11, abs=0)


# ---------------------------------------------------------------------------------- AVAR covariance kernel
def test_covariance_kernel_terms_at_once_equal_term_by_term():
    """`_unit_covariances` sums the same nine G(t) values as `_second_difference_cov`, merged and reordered.

    Tolerance: a sum of at most nine terms is within 9 eps of the sum of their magnitudes in either order,
    and each G(t) within a few eps of itself, so the two agree to 32 eps * sum |w_p w_q G(t_pq)| per node.
    """
    from imuavar.accuracy._covariance import (
        _STRUCTURE_TERMS,
        _lag_nodes,
        _second_difference_cov,
        _structure,
        _unit_covariances,
    )
    from imuavar.avar import cluster_sizes, n_terms

    n, fs = 200_000, 100.0
    m = cluster_sizes(n, "log")
    counts = n_terms(n, m, True)
    ww = np.abs(np.outer([1.0, -2.0, 1.0], [1.0, -2.0, 1.0]))
    for i in range(0, m.size, 3):
        for j in range(i, m.size, 4):
            mi, mj = int(m[i]), int(m[j])
            h, _ = _lag_nodes(mi, mj, int(counts[i]), int(counts[j]), 1, 1, True)
            ours = _unit_covariances(h, mi, mj, fs)
            t = (h[:, None, None] + np.array([0.0, mj, 2.0 * mj])[None, None, :]
                 - np.array([0.0, mi, 2.0 * mi])[None, :, None]) / fs
            for k, name in enumerate(_STRUCTURE_TERMS):
                bound = 32 * np.finfo(float).eps * np.einsum("pq,hpq->h", ww, np.abs(_structure(name, t)))
                diff = np.abs(ours[:, k] - _second_difference_cov(h, mi, mj, fs, name))
                assert np.all(diff <= bound), (name, mi, mj)


def test_covariance_matrix_unchanged_for_a_five_term_model():
    """End to end on the analysis grid of 3.24M samples: the covariance the wls fit whitens with, against
    the term-by-term kernel (1e-9 of sqrt(C_ii C_jj); measured 2e-11: the K sums' rounding at long lags)."""
    from imuavar.accuracy import _covariance as cov
    from imuavar.avar import cluster_sizes, n_terms

    n, fs = 3_240_000, 100.0
    m = cluster_sizes(n, "log")[::4]
    counts = n_terms(n, m, True)
    kernel = cov._CovarianceKernel.build(m, counts, n, fs, True, True)
    unit = np.column_stack([cov._second_difference_cov(kernel.h, kernel.mi, kernel.mj, fs, name)
                            for name in cov._STRUCTURE_TERMS])
    weighted = unit * kernel.w[:, None]
    cross = kernel._pair_sums(weighted[:, :, None] * unit[:, None, :])
    reference = dataclasses.replace(kernel, unit=unit, cross=cross, linear=kernel._pair_sums(weighted),
                                    _gm_cache={})
    c = np.array([1e-6, 1e-4, 1e-3, 1e-5]) ** 2
    ours, theirs = kernel.covariance(c, ramp=1e-12), reference.covariance(c, ramp=1e-12)
    scale = np.sqrt(np.outer(np.diag(theirs), np.diag(theirs)))
    assert np.max(np.abs(ours - theirs) / scale) < 1e-9


def test_axis_threads_run_with_a_short_switch_interval_and_give_the_callers_back():
    import sys
    import threading

    from imuavar._threads import _SWITCH_INTERVAL, short_switch_interval, thread_map

    before = sys.getswitchinterval()
    seen = thread_map(lambda _: sys.getswitchinterval(), range(4), workers=2)
    assert max(seen) <= _SWITCH_INTERVAL < before and sys.getswitchinterval() == before
    # a caller's shorter interval is kept, not lengthened
    sys.setswitchinterval(_SWITCH_INTERVAL / 5)
    try:
        kept = thread_map(lambda _: sys.getswitchinterval(), range(2), workers=2)
        assert kept == pytest.approx([_SWITCH_INTERVAL / 5] * 2, rel=0.02)  # (CPython keeps microseconds)
    finally:
        sys.setswitchinterval(before)
    # overlapping contexts of two threads: the interval comes back when the last one exits
    entered, release = threading.Event(), threading.Event()

    def other():
        with short_switch_interval():
            entered.set()
            release.wait(5)

    worker = threading.Thread(target=other)
    worker.start()
    entered.wait(5)
    with short_switch_interval():
        pass
    assert sys.getswitchinterval() <= _SWITCH_INTERVAL
    release.set()
    worker.join()
    assert sys.getswitchinterval() == before


linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked_map forks on Linux only")


@pytest.fixture
def forking(monkeypatch):
    """forked_map forks whatever threads earlier tests left in this process (its thread rule is tested on
    its own, in `test_nothing_is_forked_from_another_thread_or_beside_a_callers_thread`)."""
    from imuavar import _threads

    monkeypatch.setattr(_threads, "can_fork", lambda: True)


@linux_only
@pytest.mark.parametrize("workers", [2, 3])
def test_forked_map_runs_items_in_other_processes_and_keeps_their_order(workers, forking, tmp_path):
    """Each process takes the next item when it is free: while one waits on item 0 (until another process has
    run an item), the others take the rest; the results keep the items' order."""
    import threading
    import time

    from imuavar._threads import forked_map

    lock = threading.Lock()  # a closure over a lock cannot be pickled: the children inherit it by the fork
    marker = tmp_path / "another process ran an item"

    def where(x):
        if x == 0:
            deadline = time.monotonic() + 30
            while not marker.exists() and time.monotonic() < deadline:
                time.sleep(0.005)
        else:
            marker.write_text(str(os.getpid()))
        with lock:
            return x * x, os.getpid(), marker.exists()

    out = forked_map(where, range(7), workers)
    assert [v for v, _, _ in out] == [x * x for x in range(7)]
    pids = [p for _, p, _ in out]
    assert out[0][2], "item 0 held up the items behind it"
    assert pids[1] != pids[0] and 2 <= len(set(pids)) <= workers
    assert any(p != os.getpid() for p in pids)


@linux_only
def test_forked_map_raises_a_childs_exception_and_reports_a_child_that_died(forking):
    from imuavar._threads import fork_call, forked_map

    def full(x):
        if x == 1:
            raise OSError(errno.ENOSPC, f"could not write figure {x}")
        return x

    with pytest.raises(OSError, match="could not write figure 1") as info:
        forked_map(full, [0, 1], 2)
    assert info.value.errno == errno.ENOSPC

    with pytest.raises(RuntimeError, match=r"ended without a result \(exit code 3\)"):
        fork_call(lambda: os._exit(3)).result()


@linux_only
def test_forked_map_stops_and_reaps_its_children_when_this_process_fails(tmp_path, forking):
    import time

    from imuavar._threads import forked_map

    here = os.getpid()

    def task(x):  # (by process, not item: each process takes whichever item is next)
        if os.getpid() == here:
            while not (tmp_path / "child").exists():
                time.sleep(0.01)
            raise ValueError("the parent's own share failed")
        (tmp_path / "child").write_text(str(os.getpid()))
        time.sleep(60)

    with pytest.raises(ValueError, match="own share failed"):
        forked_map(task, [0, 1], 2)
    with pytest.raises(ProcessLookupError):  # killed and reaped: no such process, not even a zombie
        os.kill(int((tmp_path / "child").read_text()), 0)


@linux_only
def test_forked_map_runs_a_share_here_when_no_process_can_be_forked(monkeypatch, forking):
    from imuavar import _threads

    def no_fork():
        raise OSError(12, "Cannot allocate memory")

    monkeypatch.setattr(_threads.os, "fork", no_fork)
    assert _threads.forked_map(lambda x: (x, os.getpid()), [1, 2, 3], 2) == [(x, os.getpid()) for x in (1, 2, 3)]


@linux_only
def test_nothing_is_forked_from_another_thread_or_beside_a_callers_thread():
    """A child inherits the locks other threads hold (matplotlib's drawing lock): from a thread of the caller's
    own, or beside one, the work stays in this process."""
    import threading

    from imuavar._threads import can_fork, forked_map

    seen = []
    worker = threading.Thread(target=lambda: seen.append((can_fork(), forked_map(lambda x: os.getpid(), [0, 1], 2))))
    worker.start()
    worker.join()
    assert seen == [(False, [os.getpid()] * 2)]
    release = threading.Event()
    other = threading.Thread(target=release.wait, name="a-callers-thread")
    other.start()
    try:
        assert not can_fork() and forked_map(lambda x: os.getpid(), [0, 1], 2) == [os.getpid()] * 2
    finally:
        release.set()
        other.join()


@linux_only
def test_a_failed_fork_closes_its_pipe_and_a_reaped_child_still_gives_its_result(monkeypatch, forking):
    import signal

    from imuavar import _threads

    def open_fds():
        return len(os.listdir("/proc/self/fd"))

    before = open_fds()
    with monkeypatch.context() as patch:
        patch.setattr(_threads.os, "fork", lambda: (_ for _ in ()).throw(OSError(11, "Resource unavailable")))
        for _ in range(3):
            with pytest.raises(OSError):
                _threads.fork_call(lambda: 1)
    assert open_fds() == before
    previous = signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the kernel reaps children itself
    try:
        assert _threads.forked_map(abs, [-1, 2, -3], 2) == [1, 2, 3]
    finally:
        signal.signal(signal.SIGCHLD, previous)


class _TwoArguments(Exception):
    """An exception pickle cannot rebuild (its __init__ takes two arguments, its args hold one) nor send (a lock
    among its attributes, which libraries that pickle exceptions by their __dict__, tblib, cannot send either)."""

    def __init__(self, what, detail):
        import threading

        super().__init__(f"{what}: {detail}")
        self.lock = threading.Lock()


@linux_only
def test_a_childs_exception_that_cannot_be_rebuilt_comes_back_as_its_text_and_traceback():
    from imuavar._threads import fork_call

    def fails():
        raise _TwoArguments("adev_accel", "custom error")

    with pytest.raises(RuntimeError, match=r"_TwoArguments: adev_accel: custom error \(in a forked worker") as info:
        fork_call(fails).result()
    assert "in fails" in str(info.value)  # the child's traceback


@linux_only
def test_a_forked_child_dies_with_its_parent(tmp_path):
    """A run killed outright (SIGKILL, SIGTERM) leaves no child behind holding its output folder's lock."""
    import subprocess
    import time

    script = (f"import os, time\nfrom imuavar._threads import fork_call\n"
              f"child = fork_call(lambda: time.sleep(60))\n"
              f"open({str(tmp_path / 'pid')!r}, 'w').write(str(child.pid))\ntime.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", script])
    try:
        for _ in range(500):
            if (tmp_path / "pid").exists() and (tmp_path / "pid").read_text():
                break
            time.sleep(0.01)
        child = int((tmp_path / "pid").read_text())
        parent.kill()
        parent.wait()
        for _ in range(500):
            try:
                with open(f"/proc/{child}/stat") as stat:
                    if stat.read().rsplit(")", 1)[1].split()[0] == "Z":  # dead, not yet reaped by init
                        break
            except FileNotFoundError:
                break
            time.sleep(0.01)
        else:
            raise AssertionError("the forked child outlived its parent")
    finally:
        parent.kill()


@linux_only
def test_a_shared_forked_result_reaches_every_process_forked_after_it(forking):
    """`fork_call(..., shared=True)`: the result reaches this process and processes forked while the call
    runs, each receiving its own copy; one forked after this process has received it inherits it; a child
    that dies leaves every receiver a RuntimeError, not a hang; only the starting process stops the child."""
    import time

    from imuavar._threads import fork_call

    payload = np.arange(300_000, dtype=float)  # 2.4 MB: more than a pipe holds
    shared = fork_call(lambda: payload * 2.0, shared=True)
    receiver = fork_call(lambda: (os.getpid(), float(shared.result().sum())))  # receives before this process
    pid, total = receiver.result()
    assert pid != os.getpid() and total == float(payload.sum() * 2.0)
    np.testing.assert_array_equal(shared.result(), payload * 2.0)
    assert not shared.result().flags.writeable  # a view of the shared file's pages, not a copy
    assert shared.pid is None  # reaped by this process, which started it
    assert fork_call(lambda: float(shared.result()[-1])).result() == payload[-1] * 2.0  # inherited

    dying = fork_call(lambda: os._exit(4), shared=True)
    assert "ended without a result" in fork_call(lambda: _raised(dying.result)).result()
    with pytest.raises(RuntimeError, match=r"ended without a result \(exit code 4\)"):
        dying.result()  # the status only the starting process can reap
    with pytest.raises(RuntimeError, match=r"ended without a result"):
        dying.result()  # and again: kept

    slow = fork_call(lambda: time.sleep(60), shared=True)
    fork_call(slow.cancel).result()  # a receiver's cancel closes its own ends only
    os.kill(slow.pid, 0)  # still running
    slow.cancel()
    assert slow.pid is None
    with pytest.raises(RuntimeError, match="stopped before its result"):
        slow.result()


def _raised(call) -> str:
    try:
        call()
    except RuntimeError as exc:
        return str(exc)
    return ""


@linux_only
def test_an_import_after_the_fork_starts_in_this_process_only_once_the_children_are_forked(forking, tmp_path,
                                                                                           monkeypatch):
    """`import_in_background(after_fork=True)`: no child is forked while the import runs (it would inherit a
    half-imported module); the import starts here after `forked_map` has forked, or at a map that does not
    fork."""
    import sys

    from imuavar import _threads

    (tmp_path / "imuavar_probe_module.py").write_text(
        "import os, pathlib\npathlib.Path(os.environ['PROBE_LOG']).open('a').write(f'{os.getpid()}\\n')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PROBE_LOG", str(tmp_path / "imported"))
    monkeypatch.delitem(sys.modules, "imuavar_probe_module", raising=False)
    assert _threads.import_in_background("imuavar_probe_module", after_fork=True) is None
    assert not (tmp_path / "imported").exists()
    seen = _threads.forked_map(lambda k: ("imuavar_probe_module" in sys.modules, os.getpid()), range(4), 2)
    for thread in [t for t in __import__("threading").enumerate() if t.name.startswith("imuavar-import-")]:
        thread.join()
    assert (tmp_path / "imported").read_text().split() == [str(os.getpid())]
    assert not any(imported for imported, pid in seen if pid != os.getpid())
    monkeypatch.delitem(sys.modules, "imuavar_probe_module")
    _threads.import_in_background("imuavar_probe_module", after_fork=True)
    _threads.thread_map(abs, [-1], workers=1)
    for thread in [t for t in __import__("threading").enumerate() if t.name.startswith("imuavar-import-")]:
        thread.join()
    assert len((tmp_path / "imported").read_text().split()) == 2


@linux_only
def test_the_axes_progress_bar_counts_the_axes_of_forked_processes_when_they_return(forking, capsys):
    from imuavar._axes import AxisProgress
    from imuavar._threads import fork_call

    bar = AxisProgress(3, enabled=True)
    bar.update(1)
    fork_call(lambda: bar.update(1)).result()  # drawn by no one
    assert bar._bar.n == 1
    bar.close()
    assert bar._bar.n == 3 and "3/3" in capsys.readouterr().err


@linux_only
def test_forked_processes_leave_the_objects_they_share_out_of_their_collections(forking):
    """A forked child freezes what it inherited (its collector would otherwise write to every shared page,
    which the kernel then copies), and so does this process while `forked_map`'s children live; afterwards
    this process' objects are collected again, and a caller's own frozen objects stay frozen."""
    import gc

    from imuavar._threads import fork_call, forked_map

    assert gc.get_freeze_count() == 0
    assert fork_call(gc.get_freeze_count).result() > 0
    here = os.getpid()
    counts = forked_map(lambda k: (os.getpid() == here, gc.get_freeze_count()), range(2), 2)
    assert all(count > 0 for _, count in counts)
    assert gc.get_freeze_count() == 0
    gc.freeze()
    try:
        forked_map(abs, [-1, 2], 2)
        assert gc.get_freeze_count() > 0  # the caller's freeze is left as it was (not undone)
    finally:
        gc.unfreeze()


@linux_only
@pytest.mark.parametrize("shared", [False, True])
def test_an_interrupt_that_arrives_during_the_fork_leaves_no_child_behind(monkeypatch, forking, shared):
    """Interrupts are held back during the fork and arrive as it returns: the child just forked is then stopped
    and reaped, not lost with its pid (a process left running, then a zombie, and its pipe's end open here)."""
    import signal
    import threading

    from imuavar import _threads

    real_fork, forked = os.fork, []

    def fork_with_an_interrupt():  # a Ctrl-C pressed while the fork runs: pending until the mask is restored
        pid = real_fork()
        if pid:
            forked.append(pid)  # (to this thread: another would take a signal sent to the process at once)
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        return pid

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are set from the main thread only")
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # (a test runner may handle SIGINT itself)
    try:
        _interrupt_during_fork(monkeypatch, _threads, fork_with_an_interrupt, real_fork, forked, shared)
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupt_during_fork(monkeypatch, _threads, fork_with_an_interrupt, real_fork, forked, shared):
    import time

    monkeypatch.setattr(_threads.os, "fork", fork_with_an_interrupt)
    before = len(os.listdir("/proc/self/fd"))
    with pytest.raises(KeyboardInterrupt):
        _threads.fork_call(lambda: time.sleep(60), shared=shared)
    monkeypatch.setattr(_threads.os, "fork", real_fork)
    assert len(os.listdir("/proc/self/fd")) == before
    with pytest.raises(ProcessLookupError):  # stopped and reaped: no such process, not even a zombie
        os.kill(forked[0], 0)


@linux_only
def test_run_axes_in_processes_leaves_no_kernel_build_pending(monkeypatch, forking):
    """In forked processes the kernel's task is not run (each process receives the forked build itself); one
    that no fit of this process claimed is cancelled at the end: its forked child stopped and reaped, nothing
    left pending in the cache."""
    from imuavar import _axes
    from imuavar.accuracy import _covariance

    monkeypatch.setattr(_axes, "can_fork", lambda: True)
    _covariance._KERNELS.clear()
    tasks = _covariance.kernel_tasks(np.array([1, 2, 4]), 400, 100.0, fork=True)
    child = tasks[0].build.forked
    pid = child.pid
    assert _axes.run_axes([lambda: 1, lambda: 2], 2, kernel=tasks) == [1, 2]
    assert not _covariance._KERNELS._building and child.pid is None
    with pytest.raises(ProcessLookupError):  # reaped: no such process, not even a zombie
        os.kill(pid, 0)
