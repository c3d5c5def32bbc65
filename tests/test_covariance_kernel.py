"""The AVAR-estimate covariance kernel against the exact quadratic-form covariance of a short record."""

from __future__ import annotations

import numpy as np

from imuavar.accuracy import avar_covariance
from imuavar.accuracy._covariance import _kernel

FS = 10.0


def _exact_cov(m, n, overlapping, N, Q):
    """Cov(avar_i, avar_j) = 2 tr(A_i S A_j S) for the phase x (covariance S) of white rate noise N plus white
    phase noise Q (the quantization term), avar_i = x' A_i x the estimator at cluster size m_i."""
    k = np.arange(n + 1)
    s = N**2 / FS * np.minimum.outer(k, k) + Q**2 * np.eye(n + 1)
    forms = []
    for mi in m:
        starts = np.arange(0, n + 1 - 2 * mi, 1 if overlapping else mi)
        d = np.zeros((starts.size, n + 1))
        d[np.arange(starts.size), starts] = 1.0
        d[np.arange(starts.size), starts + mi] = -2.0
        d[np.arange(starts.size), starts + 2 * mi] = 1.0
        forms.append(d.T @ d / (2.0 * (mi / FS) ** 2 * starts.size))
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


def test_the_prefetched_kernel_is_the_one_the_fit_uses(monkeypatch):
    """characterize starts the kernel of its grid on a thread (`prefetch_kernel`); the fits must find that
    kernel, not build another (a grid or term count computed differently would only waste the thread's work)."""
    import threading

    from imuavar import characterize
    from imuavar.accuracy import _covariance
    from imuavar.simulate import mpu9250

    built_on = []
    build = _covariance._CovarianceKernel.build.__func__

    def recording_build(cls, *args, **kwargs):
        built_on.append(threading.current_thread().name)
        return build(cls, *args, **kwargs)

    monkeypatch.setattr(_covariance._CovarianceKernel, "build", classmethod(recording_build))
    sim = mpu9250(2**13, 100.0, seed=3)
    _covariance._cached_kernel.cache_clear()
    characterize(sim.data[:, [3, 4]], sim.fs, columns=("gx", "gy"))
    info = _covariance._cached_kernel.cache_info()
    assert built_on == ["imuavar-covariance-kernel"]  # built once, on the prefetch thread
    assert info.misses == 1 and info.hits >= 2  # and found by both axes' fits
