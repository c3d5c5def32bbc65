"""The AVAR-estimate covariance kernel against the exact quadratic-form covariance of a short record."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from imuavar.accuracy import avar_covariance
from imuavar.accuracy._covariance import _kernel

FS = 10.0


def _estimator_forms(m, n, overlapping):
    """The quadratic forms A_i of the AVAR estimator, avar_i = x' A_i x over the n + 1 phase points x."""
    forms = []
    for mi in m:
        starts = np.arange(0, n + 1 - 2 * mi, 1 if overlapping else mi)
        d = np.zeros((starts.size, n + 1))
        d[np.arange(starts.size), starts] = 1.0
        d[np.arange(starts.size), starts + mi] = -2.0
        d[np.arange(starts.size), starts + 2 * mi] = 1.0
        forms.append(d.T @ d / (2.0 * (mi / FS) ** 2 * starts.size))
    return forms


def _exact_cov(m, n, overlapping, N, Q):
    """Cov(avar_i, avar_j) = 2 tr(A_i S A_j S) for the phase x (covariance S) of white rate noise N plus white
    phase noise Q (the quantization term), avar_i = x' A_i x the estimator at cluster size m_i."""
    k = np.arange(n + 1)
    s = N**2 / FS * np.minimum.outer(k, k) + Q**2 * np.eye(n + 1)
    forms = _estimator_forms(m, n, overlapping)
    return np.array([[2.0 * np.trace(a @ s @ b @ s) for b in forms] for a in forms])


M, N_SAMPLES = np.array([1, 2, 3, 5, 8]), 120


def test_kernel_equals_the_exact_covariance_of_white_rate_and_phase_noise():
    # Cov(d_k, d_l) is piecewise cubic in the lag for Q and N, so the lag nodes make the kernel exact here
    exact = _exact_cov(M, N_SAMPLES, True, N=0.3, Q=0.05)
    cov = avar_covariance(M, N_SAMPLES, FS, overlapping=True, N=0.3, Q=0.05)
    np.testing.assert_allclose(cov, exact, rtol=1e-9)


def test_standard_estimator_kernel_exact_on_the_diagonal_and_to_its_edge_effect_off_it():
    # the standard estimator's lag multiplicities are exact to within one cluster at the record's ends
    # (`_lag_nodes`): off the diagonal the error is below 1 / (fewer of the two numbers of differences)
    exact = _exact_cov(M, N_SAMPLES, False, N=0.3, Q=0.05)
    cov = avar_covariance(M, N_SAMPLES, FS, overlapping=False, N=0.3, Q=0.05)
    np.testing.assert_allclose(np.diag(cov), np.diag(exact), rtol=1e-9)
    n_terms = N_SAMPLES // M - 1
    assert np.all(np.abs(cov / exact - 1) <= 1.0 / np.minimum.outer(n_terms, n_terms))


def test_window_kernel_is_the_sub_matrix():
    m = np.array([1, 2, 4, 8, 16, 32])
    n_terms = 5000 - 2 * m + 1
    kernel = _kernel(tuple(m.tolist()), tuple(n_terms.tolist()), 5000, FS, True, True)
    c = np.array([1e-6, 1e-3, 2e-4, 1e-5])
    for gm in (None, (1e-4, 3.7)):
        np.testing.assert_array_equal(kernel.window(2, 4).covariance(c, 1e-9, gm),
                                      kernel.covariance(c, 1e-9, gm)[2:5, 2:5])


def _exact_cov_terms(m, n, overlapping, structure, ramp=0.0):
    """Cov(avar_i, avar_j) = 2 tr(A_i S A_j S) + 4 mu' A_i S A_j mu for a phase x of mean mu and generalised
    covariance S_kl = -G(t_k - t_l) / 2 (G the phase's structure function E (x(t) - x(0))**2 of the noise
    terms; only the second-difference forms A, which annihilate constants and lines, see S), mu the phase of
    a rate ramp R t, R t**2 / 2."""
    t = np.arange(n + 1) / FS
    s = -0.5 * structure(t[:, None] - t[None, :])
    mu = ramp * t**2 / 2
    forms = _estimator_forms(m, n, overlapping)
    return np.array([[2.0 * np.trace(a @ s @ b @ s) + 4.0 * mu @ a @ s @ b @ mu for b in forms] for a in forms])


# Structure functions E (x(t) - x(0))**2 of the phase x = int y of each rate term (IEEE Std 952 Annex C): white
# rate N**2 |t|; rate random walk -K**2 |t|**3 / 6 (a generalised one: only increments of second order see it);
# flicker rate -(B**2 / pi) t**2 ln|t| (generalised, up to a quadratic that second differences remove);
# white phase (quantization) 2 Q**2 for t != 0; Gauss-Markov rate of variance s2, correlation time T:
# 2 s2 T**2 (|t| / T - 1 + exp(-|t| / T)), the double integral of s2 exp(-|u - v| / T).
def _structure(t, Q=0.0, N=0.0, B=0.0, K=0.0, gm_sigma=0.0, gm_tau=1.0):
    at = np.abs(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        flicker = np.where(at > 0, t * t * np.log(np.where(at > 0, at, 1.0)), 0.0)
    return (2 * Q**2 * (at > 0) + N**2 * at - B**2 / np.pi * flicker - K**2 * at**3 / 6
            + 2 * gm_sigma**2 * gm_tau**2 * (at / gm_tau - 1 + np.exp(-at / gm_tau)))


ALL_TERMS = {"Q": 0.05, "N": 0.3, "B": 0.1, "K": 0.05, "R": 0.7, "gm_sigma": 0.2, "gm_tau": 0.37}


@pytest.mark.parametrize("terms, rtol", [
    ({"N": 0.3, "R": 0.7}, 1e-9), ({"N": 0.3, "gm_sigma": 0.2, "gm_tau": 0.37}, 1e-9), ({"N": 0.3, "B": 0.1}, 1e-9),
    # The ramp's cross term 4 mu_i mu_j C sums the flicker and Gauss-Markov covariances C themselves, not their
    # squares: outside the exactly summed window (32 lags) the Gauss-Legendre integral stands for the lattice
    # sum to the midpoint rule's sum of C'' / 24, ~1e-5 of it for C ~ lag**-2 (3e-5 measured with B and R).
    (ALL_TERMS, 1e-4),
])
@pytest.mark.parametrize("overlapping", [True, False])
def test_kernel_with_every_term_equals_the_exact_covariance(terms, rtol, overlapping):
    # The overlapping estimator's lag sums are exact (Q, N, K: piecewise cubic) or summed to quadrature
    # accuracy (B, Gauss-Markov); the standard estimator's are exact on the diagonal and to its edge effect of
    # one cluster off it. 121 samples: the standard estimator's n // m - 1 differences are not n / m - 1 at
    # m = 2, 5, 7, 8.
    m, n = np.array([1, 2, 3, 5, 7, 8]), 121
    ramp = terms.get("R", 0.0)
    structure = {k: v for k, v in terms.items() if k != "R"}
    exact = _exact_cov_terms(m, n, overlapping, lambda t: _structure(t, **structure), ramp)
    cov = avar_covariance(m, n, FS, overlapping=overlapping, **terms)
    if overlapping:
        np.testing.assert_allclose(cov, exact, rtol=rtol)
    else:
        np.testing.assert_allclose(np.diag(cov), np.diag(exact), rtol=rtol)
        n_terms = n // m - 1
        assert np.all(np.abs(cov / exact - 1) <= 1.0 / np.minimum.outer(n_terms, n_terms))


def test_structure_functions_reproduce_each_term_avar():
    # the test's structure functions and the package's (`_covariance._structure`, unit coefficient) against
    # the noise model's AVAR (IEEE Std 952 Table 1 and the Gauss-Markov term): Var d / (2 tau**2) with
    # Var d = -1/2 sum_pq D_p D_q G((q - p) tau), D = (1, -2, 1)
    from imuavar.accuracy._covariance import _structure as package_structure
    from imuavar.model import avar_model

    d = np.array([1.0, -2.0, 1.0])
    coefs = (("Q", 0.05, {}), ("N", 0.3, {}), ("B", 0.1, {}), ("K", 0.05, {}), ("GM", 0.2, {"gm_tau": 0.37}))
    for tau in (0.1, 1.0, 7.3):
        lags = (np.arange(3)[None, :] - np.arange(3)[:, None]) * tau
        for term, value, extra in coefs:
            name = "gm_sigma" if term == "GM" else term
            want = float(avar_model(tau, **{name: value}, **extra))
            ours = -0.5 * d @ _structure(lags, **{name: value}, **extra) @ d / (2 * tau**2)
            package = -0.5 * value**2 * d @ package_structure(term, lags, extra.get("gm_tau")) @ d / (2 * tau**2)
            assert ours == pytest.approx(want, rel=1e-12), (term, tau)
            assert package == pytest.approx(want, rel=1e-12), (term, tau)
    with pytest.raises(ValueError, match="^R$"):
        package_structure("R", lags)


def test_covariance_sizes_at_the_limits_and_errors():
    # the largest cluster size of 120 samples is 59 (two clusters need 2 m + 1 <= 120 phase points)
    exact = _exact_cov_terms(np.array([59]), 120, True, lambda t: _structure(t, N=0.3))
    np.testing.assert_allclose(avar_covariance([59], 120, FS, N=0.3), exact, rtol=1e-9)
    # the standard estimator has a single difference there (120 // 59 - 1): its one lag is the whole sum
    exact = _exact_cov_terms(np.array([59]), 120, False, lambda t: _structure(t, N=0.3))
    np.testing.assert_allclose(avar_covariance([59], 120, FS, overlapping=False, N=0.3), exact, rtol=1e-9)
    for m in ([60], [0, 3], [], [[1, 2]]):
        with pytest.raises(ValueError) as err:
            avar_covariance(m, 120, FS, N=0.3)
        assert str(err.value) == f"m must be 1-D cluster sizes in 1..floor((n_samples-1)/2), got {m!r}"
    with pytest.raises(TypeError, match=r"^overlapping must be True or False, got 'no' \(str\)$"):
        avar_covariance([1], 120, FS, overlapping="no", N=0.3)


def _lattice_cov(m, n, overlapping, structure, ramp=0.0):
    """The covariance as the estimator's double sum over difference positions, done lag by lag with each lag's
    exact multiplicity: sum_h count(h) [2 C(h)**2 + 4 mu_i mu_j C(h)] / (4 tau_i**2 tau_j**2 n_i n_j), C(h) =
    Cov(d_0(m_i), d_h(m_j)) = -1/2 sum_pq D_p D_q G(h + q m_j - p m_i), mu = R tau**2. No quadrature, no tail."""
    tau = m / FS
    n_terms = (n - 2 * m + 1) if overlapping else (n // m - 1)
    d = np.array([1.0, -2.0, 1.0])
    out = np.empty((m.size, m.size))
    for i in range(m.size):
        for j in range(m.size):
            mi, mj, ni, nj = m[i], m[j], n_terms[i], n_terms[j]
            if overlapping:
                h = np.arange(-(ni - 1), nj)
                count = np.minimum(ni, nj - h) - np.maximum(0, -h)
            else:
                h, count = np.unique(np.subtract.outer(np.arange(nj) * mj, np.arange(ni) * mi), return_counts=True)
            t = (h[:, None, None] + np.arange(3)[None, None, :] * mj - np.arange(3)[None, :, None] * mi) / FS
            c = -0.5 * np.einsum("p,q,hpq->h", d, d, structure(t))
            s = 2 * count @ c**2 + 4 * ramp**2 * tau[i] ** 2 * tau[j] ** 2 * (count @ c)
            out[i, j] = s / (4 * tau[i] ** 2 * tau[j] ** 2 * ni * nj)
    return out


@pytest.mark.parametrize("terms, rtol", [
    ({"Q": 0.05, "N": 0.3, "K": 0.05, "R": 0.7}, 1e-8),  # piecewise cubic: exact but for rounding in long sums
    # flicker: its C**2 ~ lag**-4 summed to 64 (m_i + m_j) lags past the support, the rest ~(128)**-3 / 3 = 2e-7
    ({"N": 0.3, "B": 0.1}, 1e-6),
    # a Gauss-Markov time of 3.7 samples: the tail left out is exp(-2 * 128 / 3.7) of the sum
    ({"N": 0.3, "gm_sigma": 0.2, "gm_tau": 0.37}, 1e-9),
])
def test_kernel_quadrature_on_a_long_record_equals_the_lattice_sum(terms, rtol):
    # 4,000 samples: the lag range far outgrows the exactly summed windows, so the Gauss-Legendre pieces between
    # the breakpoints carry most of the sum
    m, n = np.array([1, 2, 3, 4, 8, 16, 32, 64, 100]), 4000
    structure = {k: v for k, v in terms.items() if k != "R"}
    exact = _lattice_cov(m, n, True, lambda t: _structure(t, **structure), terms.get("R", 0.0))
    np.testing.assert_allclose(avar_covariance(m, n, FS, overlapping=True, **terms), exact, rtol=rtol)
    if "B" not in terms:
        exact = _lattice_cov(m, n, False, lambda t: _structure(t, **structure), terms.get("R", 0.0))
        np.testing.assert_allclose(np.diag(avar_covariance(m, n, FS, overlapping=False, **terms)), np.diag(exact),
                                   rtol=rtol)


@pytest.mark.parametrize("workers", [1, 2])
def test_the_prefetched_kernel_is_the_one_the_fit_uses(monkeypatch, tmp_path, workers):
    """characterize builds the kernel of its grid before the fits need it: with the axes in forked processes
    (where they can fork) in a process of its own, which every axis process receives, else on one thread beside
    the axes' work (`prefetch_kernel`); the fits must find that kernel, not build another (a grid or term count
    computed differently would only waste that work)."""
    from imuavar import characterization, characterize
    from imuavar._threads import can_fork
    from imuavar.accuracy import _covariance
    from imuavar.simulate import mpu9250

    builds = tmp_path / "builds"  # every process' builds, a pid per line
    build = _covariance._CovarianceKernel.build.__func__

    def recording_build(cls, *args, **kwargs):
        with builds.open("a") as fh:
            fh.write(f"{os.getpid()}\n")
        return build(cls, *args, **kwargs)

    monkeypatch.setattr(_covariance._CovarianceKernel, "build", classmethod(recording_build))
    monkeypatch.setattr(characterization, "axis_workers", lambda n_rows, n_axes: workers)
    sim = mpu9250(2**13, 100.0, seed=3)
    _covariance._KERNELS.clear()
    result = characterize(sim.data[:, [3, 4]], sim.fs, columns=("gx", "gy"))
    pids = [int(p) for p in builds.read_text().split()]
    assert len(pids) == 1 and sorted(result.fits) == ["gx", "gy"]  # one build for both axes' fits
    assert (pids[0] != os.getpid()) == (workers > 1 and can_fork())
    assert _covariance._KERNELS.misses == 1 and _covariance._KERNELS.hits >= 1  # received (or built) once here


def test_a_kernel_received_from_a_fork_or_built_here_after_the_fork_failed_is_the_same():
    """The kernel a forked process builds is the one this process would build, to the bit; a forked process
    that dies leaves the build to this process."""
    import sys

    from imuavar.accuracy import _covariance

    if not sys.platform.startswith("linux"):
        pytest.skip("fork_call forks on Linux only")
    m, n, fs = np.array([1, 2, 4, 8, 16, 32]), 2000, 100.0
    terms = dict(N=1e-3, B=1e-4, K=1e-5, gm_sigma=1e-4, gm_tau=0.2)
    _covariance._KERNELS.clear()
    reference = _covariance.avar_covariance(m, n, fs, **terms)
    _covariance._KERNELS.clear()
    tasks = _covariance.kernel_tasks(m, n, fs, fork=True)
    assert len(tasks) == 1 and _covariance.kernel_tasks(m, n, fs, fork=True) == []  # being built: no second
    tasks[0]()
    np.testing.assert_array_equal(_covariance.avar_covariance(m, n, fs, **terms), reference)
    _covariance._KERNELS.clear()
    real = _covariance._lag_nodes
    try:
        _covariance._lag_nodes = lambda *a, **k: os._exit(7)  # the child inherits this and dies
        tasks = _covariance.kernel_tasks(m, n, fs, fork=True)
    finally:
        _covariance._lag_nodes = real
    tasks[0]()
    assert _covariance._KERNELS.misses == 1
    np.testing.assert_array_equal(_covariance.avar_covariance(m, n, fs, **terms), reference)
    # no process to be had (the fork itself fails): built here
    from imuavar import _threads

    _covariance._KERNELS.clear()
    real_fork = _threads.os.fork
    try:
        _threads.os.fork = lambda: (_ for _ in ()).throw(OSError(12, "Cannot allocate memory"))
        tasks = _covariance.kernel_tasks(m, n, fs, fork=True)
    finally:
        _threads.os.fork = real_fork
    tasks[0]()
    np.testing.assert_array_equal(_covariance.avar_covariance(m, n, fs, **terms), reference)


@pytest.mark.parametrize("overlapping", [True, False])
def test_prefetched_kernel_is_the_one_the_covariance_then_uses(overlapping):
    # prefetch_kernel builds, on a thread, the kernel that avar_covariance of the same grid finds in the cache
    from imuavar.accuracy._covariance import _KERNELS, prefetch_kernel

    m, n, fs = np.array([1, 2, 4, 8, 16]), 1000, 100.0
    _KERNELS.clear()
    prefetch_kernel(m, n, fs, overlapping=overlapping).join()
    built = (_KERNELS.misses, _KERNELS.hits)
    cov = avar_covariance(m, n, fs, overlapping=overlapping, N=1e-3, B=1e-4)  # with B: the long-range kernel
    assert (built[0], _KERNELS.misses, _KERNELS.hits - built[1]) == (1, 1, 1)
    np.testing.assert_allclose(np.diag(cov) > 0, True)


@pytest.mark.parametrize("mi, mj, ni, nj, overlapping", [
    (6, 9, 400, 300, False), (4, 10, 700, 250, False),  # the standard estimator's coarse lattices, g = 3 and 2
    (100, 499, 801, 3, True),  # the last size of a 1,000-sample record: the lowest breakpoints' windows below its lags
    (499, 499, 1, 1, True),  # one difference each (998 samples): a single lag, h = 0
])
def test_lag_nodes_reproduce_the_lattice_sum_they_stand_for(mi, mj, ni, nj, overlapping):
    """The lags of a pair lie on the lattice g Z (g = gcd(s_i, s_j), steps s = 1 overlapping, s = m standard)
    with multiplicity count(h) = (g / (s_i s_j)) * overlap(h) (`_lag_nodes`); its nodes must reproduce that
    lattice sum of a smooth f: exactly over the windows summed point by point, and over the long stretches
    (several Gauss-Legendre gaps in one pair) to within the midpoint rule's error, bounded by
    g**2 / 24 * sum |F''| over the lattice (F = count * f, its second difference at the lattice's step)."""
    from imuavar.accuracy._covariance import _TAIL, _lag_nodes

    si, sj = (1, 1) if overlapping else (mi, mj)
    g = math.gcd(si, sj)
    h, weight = _lag_nodes(mi, mj, ni, nj, si, sj, True)

    def f(lag):  # smooth, slowly varying on the lattice (scale 300 lags), no kink of its own
        return 1.0 / (1.0 + ((lag - 40.0) / 300.0) ** 2)

    bps = [p * mi - q * mj for p in range(3) for q in range(3)]
    lo = max(-(ni - 1) * si, min(bps) - _TAIL * (mi + mj))
    hi = min((nj - 1) * sj, max(bps) + _TAIL * (mi + mj))
    lattice = np.arange(-(-lo // g), hi // g + 1) * float(g)
    count = (g / (si * sj)) * np.clip(np.minimum(ni * si, nj * sj - lattice) - np.maximum(0.0, -lattice), 0, None)
    F = count * f(lattice)
    bound = g**2 / 24 * np.sum(np.abs(np.diff(F, 2)) / g**2)
    assert bound < 1e-4 * F.sum()  # the test's own premise: the midpoint rule is close here
    assert abs(np.sum(weight * f(h)) - F.sum()) <= 2 * bound


def _cache_key(m, n, overlapping=True, long_range=True):
    """A `_KernelCache` key as `avar_covariance` forms it: sizes, their numbers of differences, n, fs, flags."""
    m = np.asarray(m)
    n_terms = (n - 2 * m + 1) if overlapping else (n // m - 1)
    return tuple(m.tolist()), tuple(n_terms.tolist()), n, FS, overlapping, long_range


def test_kernel_cache_builds_each_grid_once_and_keeps_the_last_used():
    # `_KernelCache`: a kernel by grid, built once (a miss) and returned from the cache (a hit, also right after
    # its build), the `size` most recently used kept; `cache_clear` (the name by which the mutation runs' plugin
    # empties caches) forgets them and the counts
    from imuavar.accuracy._covariance import _CovarianceKernel, _KernelCache

    cache = _KernelCache(size=2)
    keys = [_cache_key([1, 2, 4], n) for n in (200, 201, 202)]
    first = cache.get(keys[0])
    assert cache.get(keys[0]) is first and (cache.misses, cache.hits) == (1, 2)
    second = cache.get(keys[1])
    assert cache.get(keys[0]) is first  # now the most recently used of the two
    cache.get(keys[2])  # a third grid: the least recently used one (keys[1]) goes
    assert (cache.misses, cache.hits) == (3, 5)
    assert cache.get(keys[0]) is first and cache.get(keys[2]) is cache.get(keys[2])
    assert (cache.misses, cache.hits) == (3, 8)
    assert cache.get(keys[1]) is not second and cache.misses == 4
    m, n_terms, n, fs, overlapping, long_range = keys[1]
    c = np.array([1e-4, 1e-3, 1e-4, 1e-5])
    built = _CovarianceKernel.build(np.array(m), np.array(n_terms), n, fs, overlapping, long_range)
    np.testing.assert_array_equal(cache.get(keys[1]).covariance(c, 1e-6, (1e-4, 0.3)),
                                  built.covariance(c, 1e-6, (1e-4, 0.3)))
    cache.cache_clear()
    assert (cache.misses, cache.hits) == (0, 0)
    assert cache.get(keys[0]) is not first and (cache.misses, cache.hits) == (1, 1)


@pytest.mark.parametrize("fork", [False, True, "fails"])
@pytest.mark.parametrize("how", ["task", "clear"])
def test_a_kernel_build_no_one_began_is_dropped_and_its_fork_stopped(monkeypatch, fork, how):
    # A task's build dropped before it ran (`_KernelTask.cancel`, or `_KernelCache.clear`) leaves nothing pending:
    # its forked process (if one could be forked) is killed and reaped, a waiter is released, the grid can be
    # asked for again, and the dropped task, called late, builds nothing. A build that has run is not undone by a
    # late cancel.
    import sys

    from imuavar import _threads
    from imuavar.accuracy._covariance import _KernelCache

    if fork and not sys.platform.startswith("linux"):
        pytest.skip("fork_call forks on Linux only")
    cache, key = _KernelCache(), _cache_key([1, 2, 4], 200)
    with monkeypatch.context() as patch:
        if fork == "fails":  # no process to be had: the task builds here
            patch.setattr(_threads.os, "fork", lambda: (_ for _ in ()).throw(OSError(11, "Resource unavailable")))
        tasks = cache.tasks(key, fork=bool(fork))
        assert len(tasks) == 1 and cache.tasks(key, fork=bool(fork)) == []  # being built: no second task
    build = tasks[0].build
    assert (build.forked is not None) == (fork is True)
    tasks[0].cancel() if how == "task" else cache.clear()
    assert build.done.is_set() and (build.forked is None or build.forked.pid is None)
    tasks[0]()
    assert (cache.misses, cache.hits) == (0, 0)
    again = cache.tasks(key, fork=fork is True)
    assert len(again) == 1
    again[0]()
    again[0].cancel()
    assert cache.get(key) is not None and (cache.misses, cache.hits) == (1, 1)  # built by the task, then found


@pytest.mark.parametrize("overlapping", [True, False])
def test_a_forked_build_is_the_kernel_of_its_estimator(overlapping):
    # the kernel a task receives from its forked process is the one avar_covariance builds here, for either
    # estimator (with B: the long-range kernel the tasks build), and avar_covariance then finds it built
    import sys

    from imuavar.accuracy import _covariance

    if not sys.platform.startswith("linux"):
        pytest.skip("fork_call forks on Linux only")
    m, n, terms = [1, 2, 4, 8], 300, dict(N=1e-3, B=1e-4, overlapping=overlapping)
    _covariance._KERNELS.clear()
    reference = avar_covariance(m, n, FS, **terms)
    _covariance._KERNELS.clear()
    (task,) = _covariance.kernel_tasks(m, n, FS, overlapping=overlapping, fork=True)
    task()
    np.testing.assert_array_equal(avar_covariance(m, n, FS, **terms), reference)
    assert (_covariance._KERNELS.misses, _covariance._KERNELS.hits) == (1, 1)


def test_the_prefetch_thread_is_one_of_the_packages_own(monkeypatch):
    # `imuavar._threads.can_fork` forks beside the package's own threads only, those named "imuavar-...": a
    # kernel built on its thread (`prefetch_kernel`) must not keep the axes' work from forked processes
    import threading

    from imuavar import _threads
    from imuavar.accuracy import _covariance

    release, build = threading.Event(), _covariance._CovarianceKernel.build.__func__

    def held(cls, *args, **kwargs):
        release.wait(30)
        return build(cls, *args, **kwargs)

    monkeypatch.setattr(_covariance._CovarianceKernel, "build", classmethod(held))
    _covariance._KERNELS.clear()
    could = _threads.can_fork()
    thread = _covariance.prefetch_kernel([1, 2, 4], 200, FS)
    try:
        assert thread.is_alive() and thread.name.startswith("imuavar-")
        assert _threads.can_fork() == could
    finally:
        release.set()
        thread.join()
    assert _covariance._KERNELS.misses == 1


def test_a_failed_kernel_build_is_reported_to_the_caller_and_not_kept(monkeypatch):
    # A build that fails in a task is kept for the fit (no kernel cached, nothing left pending); the fit asking
    # for the kernel builds it itself and raises what went wrong; once the cause is gone the kernel is built.
    from imuavar.accuracy import _covariance

    build = _covariance._CovarianceKernel.build

    def fails(*args, **kwargs):
        raise MemoryError("no room for the lag nodes")

    cache, key = _covariance._KernelCache(), _cache_key([1, 2, 4], 200)
    monkeypatch.setattr(_covariance._CovarianceKernel, "build", fails)
    (task,) = cache.tasks(key)
    task()  # (a task never raises: its failure is the fit's to report)
    assert cache.misses == 0 and len(cache.tasks(key)) == 1  # not built, not pending: a new task is made
    with pytest.raises(MemoryError, match="^no room for the lag nodes$"):
        cache.get(key)
    monkeypatch.setattr(_covariance._CovarianceKernel, "build", build)
    assert cache.get(key) is not None and cache.misses == 1


def test_every_lag_between_the_exact_windows_is_summed():
    # Overlapping cluster sizes of 64-67 samples put their breakpoints 64-67 lags apart, so between two exactly
    # summed windows (32 lags each side) lie 0, 1, 2 or 3 lags (`_lag_nodes`' gaps): each one must be summed.
    # Q, N and K: the lattice sum itself, to rounding.
    m, n, terms = np.array([64, 65, 66, 67]), 600, {"Q": 0.05, "N": 0.3, "K": 0.05}
    exact = _lattice_cov(m, n, True, lambda t: _structure(t, **terms))
    np.testing.assert_allclose(avar_covariance(m, n, FS, overlapping=True, **terms), exact, rtol=1e-8)
