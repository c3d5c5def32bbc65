"""Tests of imuavar.accuracy: EDF (NIST SP 1065, Greenhall & Riley 2004), chi-squared intervals, noise ID."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from allantools import ci as at_ci
from scipy import integrate, stats

from conftest import nist_1000_point
from imuavar import allan_variance
from imuavar.accuracy import (
    ONE_SIGMA,
    Interval,
    adev_spread,
    avar_covariance,
    chi2_interval,
    confidence_intervals,
    edf_greenhall,
    edf_simple,
    min_clusters,
    noise_id,
    percentage_error,
)
from imuavar.avar import cluster_sizes
from imuavar.model import NoiseModel, avar_model

# --------------------------------------------------------------------------------------------------------
# Stable32 reference for PHASE.DAT
# --------------------------------------------------------------------------------------------------------

# Stable32 1.60 output phase_dat_adev_octave.txt and phase_dat_oadev_octave.txt from allantools
# tests/phasedat at commit 599dc9ea133ea4852f97e5ed88e51dc11bbdae1f (LGPL-3.0), as kept in
# ../shared/reference/stable32-phasedat/. PHASE.DAT is 1001 phase points, the cumulative sum of the NIST
# SP 1065 1000-point frequency set; alpha = 0 (white FM), confidence factor 0.683.
# Columns: AF (m), # (terms), Min Sigma, Sigma, Max Sigma.
STABLE32_ADEV = [
    (1, 999, 2.8515e-01, 2.9223e-01, 2.9987e-01),
    (2, 499, 1.9787e-01, 2.0510e-01, 2.1319e-01),
    (4, 249, 1.4201e-01, 1.4943e-01, 1.5815e-01),
    (8, 124, 1.0254e-01, 1.1013e-01, 1.1971e-01),
    (16, 61, 5.6510e-02, 6.2381e-02, 7.0567e-02),
    (32, 30, 4.9153e-02, 5.6233e-02, 6.7635e-02),
    (64, 14, 2.7109e-02, 3.2550e-02, 4.3537e-02),
    (128, 6, 2.6481e-02, 3.3855e-02, 5.5744e-02),
]
STABLE32_OADEV = [
    (1, 999, 2.8515e-01, 2.9223e-01, 2.9987e-01),
    (2, 997, 1.9520e-01, 2.0102e-01, 2.0738e-01),
    (4, 993, 1.3931e-01, 1.4479e-01, 1.5098e-01),
    (8, 985, 1.0038e-01, 1.0570e-01, 1.1198e-01),
    (16, 969, 5.7696e-02, 6.1915e-02, 6.7217e-02),
    (32, 937, 4.3654e-02, 4.8082e-02, 5.4202e-02),
    (64, 873, 3.1755e-02, 3.6237e-02, 4.3377e-02),
    (128, 745, 2.3045e-02, 2.7674e-02, 3.7027e-02),
]
# Bounds that our Greenhall EDF + exact chi-squared do NOT give to the printed digits (10 of 32, all at
# EDF < 100; see test_stable32_bounds), as (estimator, m, "low"/"high") -> our bound minus Stable32's, in
# units of its 5th significant digit, measured with this code (imuavar 0.1, scipy 1.17) and recorded to 4
# decimals. Each is asserted to half that last decimal, so a change of any size to these bounds (0.5e-4 units,
# about 1e-9 relative) fails the test and must be looked at, instead of only "still differs".
STABLE32_INEXACT = {
    ("adev", 16, "high"): +1.7031, ("adev", 32, "high"): -2.9165, ("adev", 64, "high"): -0.8260,
    ("adev", 128, "high"): -6.8722, ("oadev", 16, "high"): +1.5035, ("oadev", 32, "high"): +1.8083,
    ("oadev", 64, "low"): +1.4718, ("oadev", 64, "high"): -4.2178, ("oadev", 128, "low"): +1.3271,
    ("oadev", 128, "high"): -5.5586,
}
STABLE32_INEXACT_TOL = 0.5e-4  # units of the 5th digit: half the recorded decimal


def _ulp5(value: float) -> float:
    """One unit in the last place of a value printed with 5 significant digits."""
    return 10.0 ** (math.floor(math.log10(abs(value))) - 4)


def _stable32_result(overlapping: bool):
    y = nist_1000_point()
    return allan_variance(y, 1.0, np.array([row[0] for row in STABLE32_ADEV]), overlapping=overlapping)


@pytest.mark.parametrize("name, rows, overlapping",
                         [("adev", STABLE32_ADEV, False), ("oadev", STABLE32_OADEV, True)])
def test_stable32_terms_and_sigma(name, rows, overlapping):
    res = _stable32_result(overlapping)
    np.testing.assert_array_equal(res.n_terms, [row[1] for row in rows])
    for dev, row in zip(res.adev, rows):
        assert abs(dev - row[3]) <= 0.5 * _ulp5(row[3]), (name, row[0], dev)


@pytest.mark.parametrize("name, rows, overlapping",
                         [("adev", STABLE32_ADEV, False), ("oadev", STABLE32_OADEV, True)])
def test_stable32_bounds(name, rows, overlapping):
    """Min/Max Sigma from Sigma with Greenhall's EDF (phase averaged, as published) and chi-squared.

    Stable32's bounds are reproduced only with its effective confidence levels, found from these files:
    0.68 (chi-squared probabilities 0.16/0.84) where EDF > 100, and erf(1/sqrt 2) = 0.682689 where
    EDF < 100, not the 0.683 its header prints. With them 22 of the 32 bounds agree to the printed digits;
    the other 10 (all with EDF < 100, mostly Max Sigma) differ by 0.8 to 6.9 units in the 5th digit, at most
    1.5e-4 relative, which corresponds to EDF differences of at most 0.1 %: Stable32's own chi-squared or
    EDF numerics, which are not published. Those 10 are listed as known deviations, each held at its own
    measured difference (STABLE32_INEXACT), so that any change to them fails. The simple SP 1065 formulas
    do not fit at all (ADEV: it is not an overlapping estimator).
    """
    res = _stable32_result(overlapping)
    edf = np.array([edf_greenhall(0, 2, int(m), res.n_samples + 1, overlapping=overlapping) for m in res.m])
    by_ci = {c: confidence_intervals(res, alpha=0, ci=c, phase_model="averaged") for c in (0.68, ONE_SIGMA)}
    for c, iv in by_ci.items():
        np.testing.assert_allclose(iv.edf, edf, rtol=1e-15)
        assert iv.ci == c
    for i, row in enumerate(rows):
        iv = by_ci[0.68 if edf[i] > 100 else ONE_SIGMA]
        for side, ours, printed in (("low", iv.adev_low[i], row[2]), ("high", iv.adev_high[i], row[4])):
            if (name, row[0], side) in STABLE32_INEXACT:
                # Known, reported deviation (see the docstring), held at its measured size.
                units = (ours - printed) / _ulp5(printed)
                assert abs(units - STABLE32_INEXACT[name, row[0], side]) <= STABLE32_INEXACT_TOL, \
                    (name, row[0], side, units)
            else:
                assert abs(ours - printed) <= 0.5 * _ulp5(printed), (name, row[0], side, ours)
    # At m = 1 (EDF 782) the printed 0.683 misses Min Sigma by 4 units in the 5th digit, 0.68 does not.
    iv683 = confidence_intervals(res, alpha=0, ci=0.683, phase_model="averaged")
    assert abs(iv683.adev_low[0] - rows[0][2]) > 3.5 * _ulp5(rows[0][2])
    # The point-sampled phase model (exact for i.i.d. rate samples) gives EDF 666, not what Stable32 used.
    sampled = confidence_intervals(res, alpha=0, ci=0.68, phase_model="sampled")
    assert abs(sampled.adev_low[0] - rows[0][2]) > 10 * _ulp5(rows[0][2])


# --------------------------------------------------------------------------------------------------------
# Greenhall EDF
# --------------------------------------------------------------------------------------------------------


def test_greenhall_matches_allantools_grid():
    """Every case of the published algorithm (1-4, with their J_max sub-cases) against allantools 2024.6."""
    compared = 0
    grid = itertools.product([2, 1, 0, -1, -2], [1, 2, 3], [1, 2, 3, 4, 8, 16, 33, 34, 64, 100, 256, 1000],
                             [60, 1001, 10001, 100001], [True, False], [False, True])
    for alpha, d, m, n, overlapping, modified in grid:
        if alpha + 2 * d <= 1 or n < (m / (1 if modified else m) + m * d):
            continue
        try:
            ref = at_ci.edf_greenhall(alpha, d, m, n, overlapping=overlapping, modified=modified)
        except NotImplementedError:  # allantools lacks Case 4 with ceil(r) <= d; tested below
            continue
        ours = edf_greenhall(alpha, d, m, n, overlapping=overlapping, modified=modified)
        # Same formulas, same order of operations: only rounding differs (cancellation in Eq. 8 at m = 1000
        # for flicker PM costs ~1e-16 m^2 = 1e-10).
        assert ours == pytest.approx(ref, rel=1e-9), (alpha, d, m, n, overlapping, modified)
        compared += 1
    assert compared > 1500


def _exact_edf(kernel: np.ndarray, step: int, n_terms: int) -> float:
    """Exact chi-squared EDF 2 E[v]^2 / Var[v] of v = mean of D_k^2, D_k = kernel applied at k*step to i.i.d.

    For Gaussian D, Var[sum D_i^2] = 2 sum_ij cov(D_i, D_j)^2, and cov depends only on the lag.
    """
    c = np.correlate(kernel, kernel, mode="full")
    centre = kernel.size - 1
    total = 0.0
    for k in range(-(n_terms - 1), n_terms):
        lag = abs(k) * step
        if lag <= centre:
            total += (n_terms - abs(k)) * c[centre + lag] ** 2
    return (n_terms * c[centre]) ** 2 / total


@pytest.mark.parametrize("overlapping", [True, False])
def test_greenhall_sampled_is_exact_for_iid_rate(overlapping):
    """White rate noise (i.i.d. y): 'sampled' phase gives the exact EDF wherever the lag sum is direct."""
    n_samples = 1000
    for m in [1, 2, 3, 4, 8, 16, 33, 64, 128, 333]:
        terms = (n_samples - 2 * m + 1) if overlapping else (n_samples // m - 1)
        if overlapping and 3 * m > 100:  # J > J_max: the algorithm switches to its Table 2 fit
            continue
        exact = _exact_edf(np.r_[-np.ones(m), np.ones(m)], 1 if overlapping else m, terms)
        ours = edf_greenhall(0, 2, m, n_samples + 1, overlapping=overlapping, phase_model="sampled")
        assert ours == pytest.approx(exact, rel=1e-12), m
    # N = 1001, m = 1: exact 2M^2/(3M-1) = 666.22 with M = 999; the published (phase-averaged) model 782.03.
    assert edf_greenhall(0, 2, 1, 1001, phase_model="sampled") == pytest.approx(2 * 999**2 / (3 * 999 - 1))
    assert edf_greenhall(0, 2, 1, 1001) == pytest.approx(782.0302990727, rel=1e-10)


@pytest.mark.parametrize("overlapping", [True, False])
def test_greenhall_white_pm_exact_including_few_terms(overlapping):
    """Case 4 (white PM) is exact; also for ceil(r) <= d, which allantools does not implement."""
    for m, n in [(1, 5), (1, 6), (2, 9), (3, 13), (4, 40), (5, 11), (7, 30), (16, 1001)]:
        S = m if overlapping else 1
        M = 1 + (S * (n - 1 - 2 * m)) // m
        kernel = np.zeros(2 * m + 1)
        kernel[[0, m, 2 * m]] = [1.0, -2.0, 1.0]
        exact = _exact_edf(kernel, m // S, M)
        assert edf_greenhall(2, 2, m, n, overlapping=overlapping) == pytest.approx(exact, rel=1e-12), (m, n)


def test_greenhall_rejects_bad_input():
    with pytest.raises(ValueError, match="filter length"):
        edf_greenhall(0, 2, 10, 20)
    with pytest.raises(ValueError, match="alpha"):
        edf_greenhall(-3, 2, 1, 100)
    with pytest.raises(ValueError, match="d must be"):
        edf_greenhall(0, 4, 1, 100)
    with pytest.raises(ValueError, match="phase_model"):
        edf_greenhall(0, 2, 1, 100, phase_model="counted")


# --------------------------------------------------------------------------------------------------------
# NIST SP 1065 simple formulas
# --------------------------------------------------------------------------------------------------------


def test_edf_simple_agrees_with_allantools_except_flicker_m1():
    for n, m, alpha in itertools.product([11, 101, 1001, 100001], [1, 2, 3, 5, 50], [2, 1, 0, -1, -2]):
        if n < 2 * m + 1 or (alpha == 1 and (n - 1) / (2 * m) <= 1):
            continue
        ours, ref = edf_simple(n, m, alpha), at_ci.edf_simple(n, m, alpha)
        if alpha == -1 and m == 1:
            # SP 1065 Table 5: 2 (N-2)^2 / (2.3 N - 4.9); allantools lacks the square, so the ratio is N - 2.
            assert ours == pytest.approx(2 * (n - 2) ** 2 / (2.3 * n - 4.9), rel=1e-15)
            assert ours / ref == pytest.approx(n - 2, rel=1e-12)
        else:
            assert ours == pytest.approx(ref, rel=1e-12), (n, m, alpha)
    # The squared form is the plausible one: at N = 1001 it gives 868.8 against Greenhall's 895.2, the same
    # order as every other case, while allantools' 0.87 is less than one degree of freedom from 1000 points.
    assert edf_simple(1001, 1, -1) > 100 and edf_greenhall(-1, 2, 1, 1001) > 100
    assert at_ci.edf_simple(1001, 1, -1) < 1


def test_edf_simple_standard_estimator():
    n = 1001
    for m in [1, 2, 5, 16, 100, 333]:
        M = (n - 1) // m - 1
        # White FM from i.i.d. rate: adjacent differences correlate -1/2, so edf = 2 M^2 / (3M - 1).
        assert edf_simple(n, m, 0, overlapping=False) == pytest.approx(2 * M**2 / (3 * M - 1), rel=1e-14)
        # White PM and random-walk FM: correlations vanish beyond the lags Greenhall's sum keeps, so equal.
        assert edf_simple(n, m, 2, overlapping=False) == pytest.approx(
            edf_greenhall(2, 2, m, n, overlapping=False), rel=1e-12)
        assert edf_simple(n, m, -2, overlapping=False) == pytest.approx(
            edf_greenhall(-2, 2, m, n, overlapping=False, phase_model="sampled"), rel=1e-12)
        # Flicker FM: the full lag sum, built here from allantools' independent sz (F = inf); ours stops at
        # lag 50, whose tail is below 1e-6 of the denominator.
        lags = np.arange(1, M)
        rho = np.array([at_ci.greenhall_sz(k, float("inf"), -1, 2) for k in lags]) / at_ci.greenhall_sz(
            0, float("inf"), -1, 2)
        full = M**2 / (M + 2 * np.sum((M - lags) * rho**2))
        assert edf_simple(n, m, -1, overlapping=False) == pytest.approx(full, rel=1e-6)
    with pytest.raises(ValueError, match="flicker PM"):
        edf_simple(n, 4, 1, overlapping=False)
    with pytest.raises(ValueError, match="no second difference"):
        edf_simple(10, 5, 0)
    with pytest.raises(ValueError, match="alpha"):
        edf_simple(100, 1, 3)


# --------------------------------------------------------------------------------------------------------
# chi-squared intervals
# --------------------------------------------------------------------------------------------------------


def test_chi2_interval_closed_form():
    edf = np.array([1.0, 4.2353, 20.0, 782.03])
    avar = np.array([2.0, 0.5, 1e-6, 3.0])
    iv = chi2_interval(avar, edf, ci=0.683)
    assert isinstance(iv, Interval)
    # Equal tails: each bound is the sigma^2 at which the estimate sits at the (1 +- ci)/2 quantile.
    np.testing.assert_allclose(stats.chi2.cdf(edf * avar / iv.low, edf), (1 + 0.683) / 2, rtol=1e-12)
    np.testing.assert_allclose(stats.chi2.cdf(edf * avar / iv.high, edf), (1 - 0.683) / 2, rtol=1e-12)
    # Ordering: the median-unbiased estimate avar*edf/median lies inside, and above avar (median < mean).
    median_unbiased = avar * edf / stats.chi2.median(edf)
    assert np.all(iv.low < avar) and np.all(avar < median_unbiased) and np.all(median_unbiased < iv.high)
    np.testing.assert_array_equal(iv.edf, edf)
    scalar = chi2_interval(1.0, 10.0)
    assert isinstance(scalar.low, float) and scalar.low < 1.0 < scalar.high


@pytest.mark.parametrize("edf", [1e4, 1e6])
def test_chi2_interval_large_edf(edf):
    """For large edf the interval is avar (1 -+ z sqrt(2/edf)); the next term is (4 z^2 + 2) / (3 edf).

    From the Cornish-Fisher expansion chi2_p = edf + z sqrt(2 edf) + 2 (z^2 - 1) / 3 + O(edf^-1/2); the bound
    adds 1/edf for the O(edf^-3/2) remainder.
    """
    ci = 0.683
    z = stats.norm.ppf((1 + ci) / 2)
    iv = chi2_interval(1.0, edf, ci)
    bound = ((4 * z**2 + 2) / 3 + 1) / edf
    assert abs(iv.low - (1 - z * math.sqrt(2 / edf))) < bound
    assert abs(iv.high - (1 + z * math.sqrt(2 / edf))) < bound


def test_chi2_interval_rejects_bad_input():
    with pytest.raises(ValueError, match="edf"):
        chi2_interval(1.0, 0.0)
    with pytest.raises(ValueError, match="ci"):
        chi2_interval(1.0, 5.0, ci=1.0)
    with pytest.raises(ValueError, match="avar"):
        chi2_interval(-1.0, 5.0)


# --------------------------------------------------------------------------------------------------------
# Monte Carlo
# --------------------------------------------------------------------------------------------------------


def test_coverage_white_fm_overlapping():
    """Coverage of the 68.3 % interval over 400 seeds, n = 1000, m = 1, 8, 32 (white rate noise).

    Tolerance: 3 binomial standard errors, 3 sqrt(0.683 * 0.317 / 400) = 0.070.
    """
    n, n_seeds, ci = 1000, 400, 0.683
    sizes = np.array([1, 8, 32])
    y = np.column_stack([np.random.default_rng(seed).standard_normal(n) for seed in range(n_seeds)])
    res = allan_variance(y, 1.0, sizes)
    iv = confidence_intervals(res, alpha=0, ci=ci)
    truth = 1.0 / sizes[:, None]  # unit-variance i.i.d. y at fs = 1: AVAR = sigma^2 / m
    coverage = np.mean((iv.avar_low <= truth) & (truth <= iv.avar_high), axis=1)
    tol = 3 * math.sqrt(ci * (1 - ci) / n_seeds)
    np.testing.assert_array_less(np.abs(coverage - ci), tol)


def test_monte_carlo_edf_white_fm():
    """The empirical EDF 2 mean^2 / var of 16000 overlapping AVARs matches the 'sampled' Greenhall EDF.

    Tolerance: 3 standard errors of the empirical EDF, whose relative SE is that of the sample variance,
    sqrt((kurtosis - 1) / R) ~ sqrt(2 / R) = 1.1 %. The published phase-averaged model (782.0 and 166.0
    against 666.2 and 181.9 at m = 1 and 8) is then about 8 SE away at both, and must be rejected there.
    """
    n, reps, chunk = 1000, 16000, 4000
    sizes = np.array([1, 8, 32])
    rng = np.random.default_rng(20260312)
    # allan_variance takes at most as many records (columns) as samples: blocks of n columns
    v = np.hstack([allan_variance(block[:, k:k + n], 1.0, sizes).avar
                   for block in (rng.standard_normal((n, chunk)) for _ in range(reps // chunk))
                   for k in range(0, chunk, n)])
    var = v.var(axis=1, ddof=1)
    edf_mc = 2 * v.mean(axis=1) ** 2 / var
    kurt = np.mean((v - v.mean(axis=1, keepdims=True)) ** 4, axis=1) / var**2
    se = edf_mc * np.sqrt((kurt - 1) / reps)
    sampled = np.array([edf_greenhall(0, 2, int(m), n + 1, phase_model="sampled") for m in sizes])
    averaged = np.array([edf_greenhall(0, 2, int(m), n + 1) for m in sizes])
    np.testing.assert_array_less(np.abs(edf_mc - sampled), 3 * se)
    assert np.all(np.abs(edf_mc - averaged)[:2] > 3 * se[:2])


def test_eq11_is_optimistic_for_standard_adev_at_k8():
    """NOTES.md: at K = 8 clusters the standard ADEV's spread is 0.305, Eq. (11) predicts 0.267.

    20000 seeded series of K m = 32 white samples (m = 4, 7 differences). Tolerance: 3 Monte Carlo standard
    errors of the standard deviation (delta method, sqrt((mu4 - s^4) / R) / (2 s)) plus 0.0005 for the
    rounding of the quoted 0.305.
    """
    m, k, reps = 4, 8, 20000
    y = np.random.default_rng(8).standard_normal((k * m, reps))
    # allan_variance takes at most as many records (columns) as samples: blocks of k m columns
    parts = [allan_variance(y[:, j:j + k * m], 1.0, np.array([m]), overlapping=False) for j in range(0, reps, k * m)]
    assert all(res.n_terms[0] == k - 1 for res in parts)
    ratio = np.sqrt(np.concatenate([res.avar[0] for res in parts]) * m)  # ADEV / true ADEV
    spread = ratio.std(ddof=1)
    mu4 = np.mean((ratio - ratio.mean()) ** 4)
    se = math.sqrt((mu4 - spread**4) / reps) / (2 * spread)
    assert abs(spread - 0.305) < 3 * se + 0.0005
    eq11 = percentage_error(k)
    assert eq11 == pytest.approx(0.2673, abs=5e-5)
    assert spread - eq11 > 10 * se  # Eq. (11) is optimistic: it assumes independent differences


# --------------------------------------------------------------------------------------------------------
# Noise identification
# --------------------------------------------------------------------------------------------------------


def _flicker(rng: np.random.Generator, n: int) -> np.ndarray:
    """Band-limited 1/f rate noise: white noise shaped by f**-1/2 in the FFT (DC removed)."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n)
    f[0] = 1.0
    spectrum *= f**-0.5
    spectrum[0] = 0.0
    return np.fft.irfft(spectrum, n)


def _simulated(seed: int, n: int) -> dict[int, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        0: rng.standard_normal(n),  # white FM (angle random walk)
        -1: _flicker(rng, n),  # flicker FM (bias instability)
        -2: np.cumsum(rng.standard_normal(n)),  # random-walk FM (rate random walk)
        2: np.diff(rng.standard_normal(n + 1)),  # white PM
        1: np.diff(_flicker(rng, n + 1)),  # flicker PM: differenced 1/f phase
    }


def test_noise_id_agrees_with_allantools():
    n = 2**14
    sizes = [1, 2, 4, 8, 16, 32, 64, 128, 256]
    for seed in range(2):
        for true_alpha, y in _simulated(seed, n).items():
            ours = noise_id(y, sizes)
            for i, m in enumerate(sizes):
                a_int, a_float, d, rho = at_ci.autocorr_noise_id(y, m, data_type="freq", dmin=0, dmax=2)
                assert ours.alpha[i] == min(max(a_int, -2), 2) and ours.d[i] == d, (true_alpha, m)
                assert ours.alpha_float[i] == pytest.approx(a_float, rel=1e-9, abs=1e-12)
                assert ours.rho[i] == pytest.approx(rho, rel=1e-9, abs=1e-12)
            assert ours.identified.all()


def test_noise_id_identifies_white_flicker_rw():
    n = 2**14
    for seed in range(3):
        sims = _simulated(seed, n)
        np.testing.assert_array_equal(noise_id(sims[0], [1, 4, 16, 64, 256]).alpha, 0)
        np.testing.assert_array_equal(noise_id(sims[-2], [1, 4, 16, 64, 256]).alpha, -2)
        np.testing.assert_array_equal(noise_id(sims[2], [1, 4, 16, 64]).alpha, 2)
        # Flicker FM is identified reliably only at small m: for m >> 1 the expected estimate is -1.446
        # (Greenhall's flicker-FM lag-1 correlation of second differences, -0.217), 0.05 from the -1.5
        # rounding boundary, so about half the seeds read -2 there.
        np.testing.assert_array_equal(noise_id(sims[-1], [1, 2, 4]).alpha, -1)


def test_noise_id_flicker_matches_theory_at_m1():
    """Band-limited 1/f: lag-1 correlation of its first difference r1 = int S cos(2 pi f) / int S, with
    S(f) = sin^2(pi f) / f on (0, 1/2); alpha = -2 (delta + 1), delta = r1 / (1 + r1) -> -1.295.

    Tolerance: 3 standard errors of the mean of alpha_float over 20 seeds.
    """
    S = lambda f: np.sin(np.pi * f) ** 2 / f  # noqa: E731
    r1 = integrate.quad(lambda f: S(f) * np.cos(2 * np.pi * f), 0, 0.5)[0] / integrate.quad(S, 0, 0.5)[0]
    expected = -2 * (r1 / (1 + r1) + 1)
    est = np.array([noise_id(_flicker(np.random.default_rng(s), 2**14), 1).alpha_float[0] for s in range(20)])
    assert abs(est.mean() - expected) < 3 * est.std(ddof=1) / math.sqrt(est.size)


def test_noise_id_shapes_and_errors():
    rng = np.random.default_rng(1)
    y = np.column_stack([rng.standard_normal(3000), np.cumsum(rng.standard_normal(3000))])
    ident = noise_id(y, [1, 10, 100, 200], fs=100.0)
    np.testing.assert_allclose(ident.tau, [0.01, 0.1, 1.0, 2.0])
    assert ident.alpha.shape == (4, 2)
    np.testing.assert_array_equal(ident.identified, [True, True, True, False])  # 3000 // 200 = 15 < 30
    np.testing.assert_array_equal(ident.alpha[:3], [[0, -2]] * 3)
    np.testing.assert_array_equal(ident.alpha[3], ident.alpha[2])  # carried over, flagged above
    assert np.isnan(ident.alpha_float[3]).all() and (ident.d[3] == -1).all()
    with pytest.raises(ValueError, match="constant"):
        noise_id(np.ones(100), 1)
    with pytest.raises(ValueError, match="averages"):
        noise_id(rng.standard_normal(50), 2)
    with pytest.raises(ValueError, match="non-finite value at sample index 3"):
        noise_id(np.r_[1.0, 2.0, 3.0, np.nan, np.ones(40)], 1)
    with pytest.raises(ValueError, match="fs"):
        noise_id(rng.standard_normal(100), 1, fs=0)


# --------------------------------------------------------------------------------------------------------
# confidence_intervals on an AllanResult
# --------------------------------------------------------------------------------------------------------


def test_confidence_intervals_two_axes_with_noise_id():
    rng = np.random.default_rng(3)
    n = 20000
    y = np.column_stack([rng.standard_normal(n), np.cumsum(rng.standard_normal(n)) * 1e-2])
    res = allan_variance(y, 100.0, "octave")
    iv = confidence_intervals(res, y=y)
    assert iv.edf.shape == res.avar.shape == iv.alpha.shape == iv.adev_low.shape
    small = res.m <= 64
    np.testing.assert_array_equal(iv.alpha[small, 0], 0)
    np.testing.assert_array_equal(iv.alpha[small, 1], -2)
    np.testing.assert_array_equal(iv.alpha_identified[:, 0], n // res.m >= 30)
    np.testing.assert_allclose(iv.adev_low, np.sqrt(iv.avar_low), rtol=1e-15)
    assert np.all(iv.avar_low < res.avar) and np.all(res.avar < iv.avar_high)
    for i, m in enumerate(res.m):
        for j in range(2):
            expected = edf_greenhall(int(iv.alpha[i, j]), 2, int(m), n + 1, phase_model="sampled")
            assert iv.edf[i, j] == expected


def test_confidence_intervals_methods_and_alpha_forms():
    y = np.random.default_rng(4).standard_normal(5000)
    std = allan_variance(y, 1.0, "octave", overlapping=False)
    eq11 = confidence_intervals(std, alpha=0, method="eq11")
    np.testing.assert_array_equal(eq11.edf, std.n_terms)
    simple = confidence_intervals(std, alpha=0, method="simple")
    np.testing.assert_allclose(simple.edf, [edf_simple(5001, int(m), 0, overlapping=False) for m in std.m])
    per_m = np.where(std.m < 16, 0, -1)
    mixed = confidence_intervals(std, alpha=per_m)
    np.testing.assert_array_equal(mixed.alpha, per_m)
    assert not mixed.alpha_identified.any()
    ov = allan_variance(np.column_stack([y, y]), 1.0, "octave")
    iv = confidence_intervals(ov, alpha=np.full(ov.avar.shape, -1))
    np.testing.assert_array_equal(iv.edf[:, 0], iv.edf[:, 1])
    with pytest.raises(ValueError, match="pass y"):
        confidence_intervals(std)
    with pytest.raises(ValueError, match="shape"):
        confidence_intervals(std, alpha=[0, 0])
    with pytest.raises(ValueError, match="alpha must be one of"):
        confidence_intervals(std, alpha=3)
    with pytest.raises(ValueError, match="method"):
        confidence_intervals(std, alpha=0, method="bootstrap")
    with pytest.raises(ValueError, match="y has shape"):
        confidence_intervals(std, y=y[:100])


# --------------------------------------------------------------------------------------------------------
# Covariance of the AVAR estimates at several cluster sizes
# --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("overlapping", [True, False])
@pytest.mark.parametrize(("coef", "alpha"), [("N", 0), ("K", -2), ("Q", 2)])
def test_covariance_diagonal_is_greenhall_edf(coef, alpha, overlapping):
    # For m <= 32 Greenhall & Riley's algorithm (phase_model="sampled") is an exact lag sum (J <= 100), and
    # so is ours for these compactly correlated terms: agreement to rounding.
    n, fs = 10_000, 1.0
    m = 2 ** np.arange(6)
    cov = avar_covariance(m, n, fs, overlapping=overlapping, **{coef: 0.3})
    edf = 2 * avar_model(m / fs, **{coef: 0.3}) ** 2 / np.diag(cov)
    greenhall = [edf_greenhall(alpha, 2, int(k), n + 1, overlapping=overlapping, phase_model="sampled")
                 for k in m]
    np.testing.assert_allclose(edf, greenhall, rtol=1e-9)


def test_covariance_matches_monte_carlo():
    n, fs, reps = 4096, 1.0, 400
    truth = NoiseModel(N=0.01, B=0.004, K=5e-4)
    curves = np.array([allan_variance(truth.simulate(n, fs, seed), fs).avar for seed in range(reps)])
    m = cluster_sizes(n, "octave")
    cov = avar_covariance(m, n, fs, N=truth.N, B=truth.B, K=truth.K)
    dev = curves - curves.mean(axis=0)
    var_emp = (dev**2).mean(axis=0) * reps / (reps - 1)
    # standard error of a sample variance from the sample's own fourth moment; 4 se bounds 12 points
    # jointly at about 1e-3 false-alarm probability
    se_var = np.sqrt(np.maximum((dev**4).mean(axis=0) - var_emp**2, 0.0) / reps)
    assert np.all(np.abs(var_emp - np.diag(cov)) <= 4 * se_var)
    # correlation of neighbouring cluster sizes where the estimates are nearly normal (EDF >= 30):
    # Fisher's z has standard error 1 / sqrt(reps - 3)
    edf = 2 * avar_model(m / fs, N=truth.N, B=truth.B, K=truth.K, fs=fs) ** 2 / np.diag(cov)
    rho_model = np.diag(cov, 1) / np.sqrt(np.diag(cov)[:-1] * np.diag(cov)[1:])
    rho_emp = np.array([np.corrcoef(curves[:, i], curves[:, i + 1])[0, 1] for i in range(m.size - 1)])
    ok = edf[1:] >= 30
    assert ok.sum() >= 5
    assert np.all(np.abs(np.arctanh(rho_emp[ok]) - np.arctanh(rho_model[ok])) <= 4 / math.sqrt(reps - 3))
    # and the model's mean is the exact (sampled) AVAR
    np.testing.assert_array_less(np.abs(curves.mean(axis=0) - truth.avar(m / fs, fs, n)),
                                 4 * np.sqrt(np.diag(cov) / reps))


def test_adev_spread_is_the_sd_of_a_chi_deviation():
    # sd of sqrt(X / k), X ~ chi2(k), by quadrature of the chi-squared density, as E[(r - 1)^2] - E[r - 1]^2
    # with r = sqrt(X / k) (no cancellation against 1): the Gamma-function form and, above k = 1e4, the
    # series must both match it (quadrature to 1e-10 relative; 1e-6 leaves room).
    def moments(k: float) -> tuple[float, float]:
        lo, hi = max(0.0, k - 40 * math.sqrt(2 * k)), k + 40 * math.sqrt(2 * k) + 40

        def moment(p: int) -> float:
            return integrate.quad(lambda x: (math.sqrt(x / k) - 1) ** p * stats.chi2.pdf(x, k), lo, hi,
                                  points=[k], limit=400, epsabs=0, epsrel=1e-10)[0]

        return moment(1), moment(2)

    for k in (1.0, 3.0, 40.0, 2.5e4):
        m1, m2 = moments(k)
        assert adev_spread(k) == pytest.approx(math.sqrt(m2 - m1**2), rel=1e-6), k
    edf = np.array([9999.0, 10001.0])
    assert np.all(np.abs(adev_spread(edf) * np.sqrt(2 * edf) - 1) < 1e-4)
    with pytest.raises(ValueError, match="edf must be finite and > 0"):
        adev_spread(0.0)


def test_eq11_closed_form_domain_and_types():
    # paper Eq. (11), sigma = 1 / sqrt(2 (K - 1)): K = 2 is the smallest K it holds for
    assert percentage_error(2) == pytest.approx(1 / math.sqrt(2), rel=1e-15)
    assert type(percentage_error(9)) is float
    k = np.array([2, 3, 51])
    np.testing.assert_allclose(percentage_error(k), 1 / np.sqrt(2 * (k - 1)), rtol=1e-15)
    assert isinstance(percentage_error(k), np.ndarray) and percentage_error(k).shape == (3,)
    for bad in (1, 1.5, [5, 1.9]):
        with pytest.raises(ValueError, match=r"^n_clusters must be >= 2 for Eq\. \(11\), got min 1"):
            percentage_error(bad)


@pytest.mark.parametrize("target", [0.5, 0.25, 0.2, 0.1, 0.05, 0.3, 0.123, 0.01, 0.7])
def test_min_clusters_is_the_smallest_k_meeting_the_target(target):
    # the definition: Eq. (11) at K meets the target (to rounding where the bound is an integer), at K - 1 not
    k = min_clusters(target)
    assert isinstance(k, int)
    assert percentage_error(k) <= target * (1 + 1e-12)
    assert k == 2 or percentage_error(k - 1) > target * (1 + 1e-12)


@pytest.mark.parametrize("target", [0.0, 1.0, -0.1, 1.5, math.nan, math.inf])
def test_min_clusters_rejects_a_target_outside_0_1(target):
    with pytest.raises(ValueError, match=rf"^target_error must be a fraction in \(0, 1\), got {target!r}$"):
        min_clusters(target)


def _spread_reference(edf: int) -> float:
    """sd of sqrt(X / edf), X ~ chi2(edf), for an even edf = 2n in 50-digit decimal arithmetic:
    c = E sqrt(X / edf) = sqrt(2 / edf) Gamma(n + 1/2) / Gamma(n), Gamma(n + 1/2) / Gamma(n) =
    (2n)! sqrt(pi) / (4**n n! (n - 1)!) exactly."""
    from decimal import Decimal, localcontext
    from fractions import Fraction

    n = edf // 2
    ratio = Fraction(math.factorial(2 * n), 4**n * math.factorial(n) * math.factorial(n - 1))
    with localcontext() as ctx:
        ctx.prec = 50
        pi = Decimal("3.14159265358979323846264338327950288419716939937510")
        c2 = Decimal(2) / Decimal(edf) * (Decimal(ratio.numerator) / Decimal(ratio.denominator)) ** 2 * pi
        return float((1 - c2).sqrt())


def test_adev_spread_matches_the_exact_gamma_ratio_on_both_sides_of_the_series_switch():
    # Below edf = 1e4 the Gamma-function form (its rounding ~1e-7 relative at 1e4), above it the series
    # 1/(2 e) - 1/(8 e**2) - 1/(16 e**3), whose truncation O(e**-4) is ~1e-12 relative there: the e**-2 and
    # e**-3 terms are 1e-5 and 1e-9 of the value at e = 1e4.
    for edf, rel in ((10, 1e-13), (400, 1e-10), (9998, 1e-6), (10002, 1e-11), (20000, 1e-12), (60000, 1e-13)):
        assert adev_spread(float(edf)) == pytest.approx(_spread_reference(edf), rel=rel, abs=0), edf
    spread = adev_spread(np.array([10.0, 20000.0]))
    assert isinstance(spread, np.ndarray) and spread.shape == (2,) and type(adev_spread(10.0)) is float
    np.testing.assert_allclose(spread, [_spread_reference(10), _spread_reference(20000)], rtol=1e-11)


def test_edf_simple_errors_name_the_argument_and_the_formula_domain():
    cases = [
        ((10, 0, 0), {}, ValueError, "m must be >= 1, got 0"),
        ((10, 1.5, 0), {}, ValueError, "m must be an integer, got 1.5"),
        ((10.5, 1, 0), {}, ValueError, "n (phase points) must be an integer, got 10.5"),
        ((10, 1, 0), {"overlapping": "no"}, TypeError, "overlapping must be True or False, got 'no' (str)"),
        # (N - 1) / (2m) = 1 exactly: ln of it is 0 and the formula's edf of 1 is outside its domain
        ((11, 5, 1), {}, ValueError, "SP 1065 flicker-PM formula needs (N - 1) / (2m) > 1, got N=11, m=5"),
        ((101, 3, 1), {"overlapping": False}, ValueError,
         "the standard-estimator EDF of flicker PM (alpha=1) depends on the high-frequency cutoff; use "
         "edf_greenhall(1, 2, m, n, overlapping=False)"),
    ]
    for args, kwargs, error, message in cases:
        with pytest.raises(error) as err:
            edf_simple(*args, **kwargs)
        assert str(err.value) == message
    assert edf_simple(13, 5, 1) > 1  # (N - 1) / (2m) = 1.2: inside the domain


def test_confidence_intervals_fields_dask_rate_and_messages_in_full():
    import dask.array as da

    y = np.random.default_rng(8).standard_normal((4096, 2))
    ov = allan_variance(y, 10.0, "octave")
    simple = confidence_intervals(ov, alpha=0, method="simple")
    np.testing.assert_array_equal(simple.tau, ov.tau)
    np.testing.assert_array_equal(simple.m, ov.m)
    assert (simple.method, simple.phase_model, simple.ci) == ("simple", "sampled", 0.683)
    expected = [edf_simple(4097, int(m), 0, overlapping=True) for m in ov.m]  # SP 1065 Table 5
    np.testing.assert_allclose(simple.edf, np.column_stack([expected, expected]), rtol=1e-15)
    averaged = confidence_intervals(ov, alpha=-1, phase_model="averaged")
    assert averaged.phase_model == "averaged"
    np.testing.assert_allclose(averaged.edf[:, 0], [edf_greenhall(-1, 2, int(m), 4097, phase_model="averaged")
                                                    for m in ov.m], rtol=1e-15)
    # the noise type identified from a dask array of the rate is that from the array itself
    from_numpy = confidence_intervals(ov, y=y)
    from_dask = confidence_intervals(ov, y=da.from_array(y, chunks=(1000, 2)))
    np.testing.assert_array_equal(from_dask.alpha, from_numpy.alpha)
    np.testing.assert_array_equal(from_dask.edf, from_numpy.edf)
    np.testing.assert_array_equal(from_dask.alpha_identified, from_numpy.alpha_identified)
    cases = [
        (([1.0],), {}, TypeError, "result must be an AllanResult (from imuavar.allan_variance) or a DeviationResult "
                                  "(from imuavar.hadamard_variance and the others), got list"),
        ((ov,), {"alpha": 0, "method": "x"}, ValueError, "method must be one of greenhall, simple, eq11, got 'x'"),
        ((ov,), {"alpha": 0, "phase_model": "x"}, ValueError,
         "phase_model must be 'averaged' or 'sampled', got 'x'"),
        ((ov,), {}, ValueError, "alpha is None, so the noise type must be identified from the data: pass y (the "
                                "rate samples the result came from) or give alpha explicitly"),
        ((ov,), {"y": y[:100]}, ValueError, "y has shape (100, 2) but the result is for 4096 samples x 2 axes"),
        ((ov,), {"alpha": 0.5}, ValueError, "alpha must hold integer power-law exponents, got [0.5]"),
        ((ov,), {"alpha": "a"}, ValueError, "alpha must hold integer power-law exponents, got ['a']"),
        ((ov,), {"alpha": 0, "ci": 0.0}, ValueError, "ci must be a confidence level in (0, 1), got 0.0"),
    ]
    for args, kwargs, error, message in cases:
        with pytest.raises(error) as err:
            confidence_intervals(*args, **kwargs)
        assert str(err.value) == message, kwargs


def test_noise_id_differences_at_most_dmax_and_the_dask_route():
    import dask.array as da

    rng = np.random.default_rng(12)
    # a triply integrated white rate (S_y ~ f**-6): still correlated after two differences, so the rule stops
    # at dmax (2 by default) with alpha limited to -2
    y3 = np.cumsum(np.cumsum(np.cumsum(rng.standard_normal(3000))))
    ident = noise_id(y3, [1, 2])
    assert ident.d.tolist() == [2, 2] and ident.alpha.tolist() == [-2, -2]
    assert noise_id(y3, [1], dmax=3).d.tolist() == [3]
    assert noise_id(rng.standard_normal(3000), [1], dmin=1).d.tolist() == [1]
    np.testing.assert_array_equal(ident.tau, [1.0, 2.0])  # tau = m / fs, fs = 1 Hz unless given
    np.testing.assert_array_equal(noise_id(y3, [1, 2], 4.0).tau, [0.25, 0.5])
    # a dask array is identified block by block, to the same result as in memory, 1-D or 2-D
    y = np.column_stack([rng.standard_normal(5000), np.cumsum(rng.standard_normal(5000))])
    for data in (y[:, 1], y):
        eager, lazy = noise_id(data, [1, 4, 16]), noise_id(da.from_array(data, chunks=1200), [1, 4, 16])
        assert lazy.alpha.shape == eager.alpha.shape == (3, *data.shape[1:])
        np.testing.assert_array_equal(lazy.alpha, eager.alpha)
        np.testing.assert_array_equal(lazy.d, eager.d)
        np.testing.assert_allclose(lazy.alpha_float, eager.alpha_float, rtol=1e-12)


def test_noise_id_messages_in_full():
    y = np.random.default_rng(2).standard_normal(100)
    assert noise_id(y, [1, 100]).identified.tolist() == [True, False]  # m = n is a size, if not identified
    cases = [(([],), {}, "m must be whole cluster sizes in samples, got []"),
             (([1.5],), {}, "m must be whole cluster sizes in samples, got [1.5]"),
             (([0, 3],), {}, "cluster sizes must lie in 1..100 (the number of samples), got 0..3"),
             (([1, 101],), {}, "cluster sizes must lie in 1..100 (the number of samples), got 1..101"),
             (([1],), {"dmin": -1}, "dmin must be >= 0, got -1"),
             (([1],), {"dmin": 2, "dmax": 1}, "dmax must be >= 2, got 1"),
             (([1],), {"min_points": 2}, "min_points must be >= 3, got 2"),
             (([4],), {"min_points": 30}, "no cluster size leaves 30 averages of the 100 samples (largest usable m is "
                                          "3); pass alpha explicitly")]
    for args, kwargs, message in cases:
        with pytest.raises(ValueError) as err:
            noise_id(y, *args, **kwargs)
        assert str(err.value) == message
    with pytest.raises(ValueError) as err:
        noise_id(np.ones(100), [1])
    assert str(err.value) == "noise_id: axis 0, m = 1: series is constant: its noise type is undefined"


def test_greenhall_hadamard_range_matches_allantools():
    # alpha = -3 and -4 exist only for d = 3 (the Hadamard variance): every case against allantools 2024.6
    compared = 0
    for alpha, m, n, overlapping, modified in itertools.product(
            [-3, -4], [1, 2, 3, 4, 8, 16, 33, 34, 100, 256], [60, 1001, 10001], [True, False], [False, True]):
        if n < (m / (1 if modified else m) + 3 * m):
            continue
        try:
            ref = at_ci.edf_greenhall(alpha, 3, m, n, overlapping=overlapping, modified=modified)
        except AssertionError:  # allantools' Table 2 lookup has no alpha = -4 row (the paper has: 1.302, 0.535)
            continue
        ours = edf_greenhall(alpha, 3, m, n, overlapping=overlapping, modified=modified)
        assert ours == pytest.approx(ref, rel=1e-9), (alpha, m, n, overlapping, modified)
        compared += 1
    assert compared > 100


def test_edf_errors_in_full():
    cases = [
        (lambda: edf_greenhall(-5, 3, 1, 100), "alpha=-5 is not covered for d=3: need -4 <= alpha <= 2 and alpha + "
                                               "2d > 1"),
        (lambda: edf_greenhall(3, 2, 1, 100), "alpha=3 is not covered for d=2: need -4 <= alpha <= 2 and alpha + "
                                              "2d > 1"),
        (lambda: edf_greenhall(-3, 2, 1, 100), "alpha=-3 is not covered for d=2: need -4 <= alpha <= 2 and alpha + "
                                               "2d > 1"),
        (lambda: edf_greenhall(0.5, 2, 1, 100), "alpha must be an integer, got 0.5"),
        (lambda: edf_greenhall(0, 2.5, 1, 100), "d must be an integer, got 2.5"),
        (lambda: edf_greenhall(0, 2, 0, 100), "m must be >= 1, got 0"),
        (lambda: edf_greenhall(0, 2, 1, 100.5), "n (phase points) must be an integer, got 100.5"),
        (lambda: edf_simple(100, 1, 3), "alpha must be one of [2, 1, 0, -1, -2] (power-law exponent of the rate "
                                        "PSD), got 3"),
        (lambda: edf_simple(100, 1, 0.5), "alpha must be an integer, got 0.5"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError) as err:
            call()
        assert str(err.value) == message
    for kwargs, message in (({"overlapping": 1}, "overlapping must be True or False, got 1 (int)"),
                            ({"modified": "no"}, "modified must be True or False, got 'no' (str)")):
        with pytest.raises(TypeError) as err:
            edf_greenhall(0, 2, 1, 100, **kwargs)
        assert str(err.value) == message
    assert edf_greenhall(-4, 3, 4, 1001) > 0 and edf_greenhall(2, 2, 1, 100) > 0  # both ends of the range


def test_noise_id_carries_the_largest_identified_type_to_sizes_too_large():
    import dask.array as da

    # white rate noise plus a slow random walk: white FM at m = 1, random-walk FM by m = 256; m = 1000 leaves
    # 20 averages (< 30) and takes the type of the largest identified size, m = 256
    rng = np.random.default_rng(3)
    y = rng.standard_normal(20000) + 0.05 * np.cumsum(rng.standard_normal(20000))
    for data in (y, da.from_array(y, chunks=6000)):
        ident = noise_id(data, [1, 16, 256, 1000])
        np.testing.assert_array_equal(ident.m, [1, 16, 256, 1000])
        assert ident.identified.tolist() == [True, True, True, False]
        assert ident.alpha[0] == 0 and ident.alpha[2] == -2 and ident.alpha[3] == ident.alpha[2]
        assert np.isnan(ident.rho[3]) and np.isnan(ident.alpha_float[3]) and ident.d[3] == -1
        assert np.all(np.isfinite(ident.rho[:3]))
    # a triply integrated rate is limited to alpha = -2 on the dask route too
    y3 = np.cumsum(np.cumsum(np.cumsum(rng.standard_normal(3000))))
    assert noise_id(da.from_array(y3, chunks=1000), [1]).alpha.tolist() == [-2]
    with pytest.raises(ValueError) as err:
        noise_id(da.from_array(np.ones(100, complex)), [1])
    assert str(err.value) == "y must be real rate data, got complex dtype complex128"
    with pytest.raises(ValueError) as err:
        noise_id(da.from_array(np.ones(100)), [1])
    assert str(err.value) == "noise_id: axis 0, m = 1: series is constant: its noise type is undefined"


def test_chi2_interval_of_a_zero_variance_and_its_fields():
    # a constant record's AVAR is 0: its interval is [0, 0] (non-negative input is allowed), negative is refused
    assert chi2_interval(0.0, 10.0) == Interval(0.0, 0.0, 10.0)
    iv = chi2_interval(2.0, 10.0, 0.9)
    assert isinstance(iv.edf, float) and iv.edf == 10.0 and iv.low < 2.0 < iv.high
    with pytest.raises(ValueError) as err:
        chi2_interval(-1.0, 10.0)
    assert str(err.value) == "avar must be finite and non-negative"
