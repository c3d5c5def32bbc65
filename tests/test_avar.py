"""The AVAR estimators against published values, allantools, and closed-form truths."""

from __future__ import annotations

import allantools
import numpy as np
import pytest

from conftest import SHARED, nist_1000_point
from imuavar import (
    VARIANTS,
    allan_variance,
    cluster_sizes,
    hadamard_variance,
    min_clusters,
    overlapping_avar,
    percentage_error,
    segmented_avar,
    standard_avar,
    variable_time_avar,
    variable_time_overlapping_avar,
)

# NIST SP 1065 (Riley 2008), Table 31 (10-point frequency set) and section 12.5 (1000-point set).
NIST_10_POINT = np.array([892, 809, 823, 798, 671, 644, 883, 903, 677], dtype=float)


def assert_to_printed_digits(actual, printed, half_unit):
    """Each value within half a unit of the last printed digit of the published one."""
    actual, printed, half_unit = (np.broadcast_to(np.asarray(v, dtype=float), np.shape(printed))
                                  for v in (actual, printed, half_unit))
    bad = np.abs(actual - printed) > half_unit
    assert not bad.any(), f"got {actual[bad]}, published {printed[bad]} (tolerance {half_unit[bad]})"


def test_nist_10_point_set():
    adev = allan_variance(NIST_10_POINT, 1.0, [1, 2], overlapping=False).adev
    oadev = allan_variance(NIST_10_POINT, 1.0, [1, 2], overlapping=True).adev
    assert_to_printed_digits(adev, [91.22945, 115.8082], [0.5e-5, 0.5e-4])
    assert_to_printed_digits(oadev, [91.22945, 85.95287], 0.5e-5)


def test_nist_1000_point_set():
    y = nist_1000_point()
    adev = allan_variance(y, 1.0, [1, 10, 100], overlapping=False).adev
    oadev = allan_variance(y, 1.0, [1, 10, 100], overlapping=True).adev
    # Published to 7 significant digits: half a unit in the last printed digit.
    assert_to_printed_digits(adev, [2.922319e-1, 9.965736e-2, 3.897804e-2], [0.5e-7, 0.5e-8, 0.5e-8])
    assert_to_printed_digits(oadev, [2.922319e-1, 9.159953e-2, 3.241343e-2], [0.5e-7, 0.5e-8, 0.5e-8])


def _phase_dat_frequency() -> np.ndarray:
    path = SHARED / "reference" / "stable32-phasedat" / "PHASE.DAT"
    if not path.exists():
        pytest.skip(f"Stable32 reference PHASE.DAT not found at {path}")
    return np.diff(np.loadtxt(path))


# Stable32 1.60 outputs for PHASE.DAT (allantools tests/phasedat, commit 599dc9ea133ea4852f97e5ed88e51dc11bbdae1f),
# files phase_dat_adev_octave.txt and phase_dat_oadev_octave.txt: AF, number of terms, Sigma.
STABLE32_ADEV_OCTAVE = [
    (1, 999, 2.9223e-01), (2, 499, 2.0510e-01), (4, 249, 1.4943e-01), (8, 124, 1.1013e-01),
    (16, 61, 6.2381e-02), (32, 30, 5.6233e-02), (64, 14, 3.2550e-02), (128, 6, 3.3855e-02),
]
STABLE32_OADEV_OCTAVE = [
    (1, 999, 2.9223e-01), (2, 997, 2.0102e-01), (4, 993, 1.4479e-01), (8, 985, 1.0570e-01),
    (16, 969, 6.1915e-02), (32, 937, 4.8082e-02), (64, 873, 3.6237e-02), (128, 745, 2.7674e-02),
]
# phase_dat_adev.txt and phase_dat_oadev.txt (every AF): a few non-octave sizes.
STABLE32_ADEV_ALL = [(3, 332, 1.7276e-01), (10, 99, 9.9657e-02)]
STABLE32_OADEV_ALL = [(3, 995, 1.6445e-01), (10, 981, 9.1600e-02), (243, 515, 1.1588e-02),
                      (247, 507, 1.1195e-02)]


@pytest.mark.parametrize("overlapping, table", [
    (False, STABLE32_ADEV_OCTAVE + STABLE32_ADEV_ALL),
    (True, STABLE32_OADEV_OCTAVE + STABLE32_OADEV_ALL),
])
def test_stable32_phase_dat(overlapping, table):
    y = _phase_dat_frequency()
    m, terms, sigma = (np.array(c) for c in zip(*table))
    order = np.argsort(m)
    res = allan_variance(y, 1.0, m[order], overlapping=overlapping)
    np.testing.assert_array_equal(res.n_terms, terms[order])
    # Stable32 prints 5 significant digits: within half a unit of the last one.
    assert_to_printed_digits(res.adev, sigma[order], 0.5 * 10.0 ** (np.floor(np.log10(sigma[order])) - 4))


@pytest.mark.parametrize("grid", ["octave", "decade", "log", "variable-time"])
@pytest.mark.parametrize("overlapping", [True, False])
def test_agrees_with_allantools(grid, overlapping, rng):
    fs = 100.0
    y = rng.normal(size=20_000) + 0.05 * np.cumsum(rng.normal(size=20_000)) / 100
    res = allan_variance(y, fs, grid, overlapping=overlapping)
    reference = allantools.oadev if overlapping else allantools.adev
    taus, dev, _, ns = reference(y, rate=fs, data_type="freq", taus=res.tau)
    # allantools drops sizes with a single difference (its remove_small_ns); compare where both report.
    keep = np.isin(res.tau, taus)
    np.testing.assert_array_equal(keep, res.n_terms > 1)
    np.testing.assert_array_equal(ns, res.n_terms[keep])
    np.testing.assert_allclose(res.adev[keep], dev, rtol=1e-9)


@pytest.mark.parametrize("grid", ["octave", "decade"])
def test_named_grids_match_allantools_grids(grid):
    n = 20_000
    taus, *_ = allantools.oadev(np.zeros(n) + np.arange(n) % 7, rate=1.0, data_type="freq", taus=grid)
    ours = cluster_sizes(n, grid)
    np.testing.assert_array_equal(ours, taus[taus <= (n - 1) // 2])


def test_multi_axis_equals_each_axis(rng):
    y = rng.normal(size=(5000, 3)) * [1.0, 2.0, 0.5] + [0.0, 9.81, -3.0]
    both = allan_variance(y, 10.0, "decade")
    assert both.avar.shape == (both.m.size, 3)
    for j in range(3):
        np.testing.assert_allclose(both.axis(j).avar, allan_variance(y[:, j], 10.0, "decade").avar, rtol=1e-12)


def test_constant_gives_zero():
    for y in (np.full(1000, 9.81), np.full(1000, 14684, dtype=np.int16)):
        for overlapping in (True, False):
            assert np.all(allan_variance(y, 100.0, "log", overlapping=overlapping).avar == 0.0)


def test_overlapping_equals_standard_at_m1(rng):
    y = rng.normal(size=1001)
    a = allan_variance(y, 1.0, [1], overlapping=True)
    b = allan_variance(y, 1.0, [1], overlapping=False)
    assert a.n_terms[0] == b.n_terms[0] == 1000
    np.testing.assert_allclose(a.avar, b.avar, rtol=1e-14)


def test_scaling_and_offset(rng):
    y = rng.normal(size=4000)
    base = allan_variance(y, 50.0, "octave")
    np.testing.assert_allclose(allan_variance(3.5 * y, 50.0, "octave").avar, 3.5**2 * base.avar, rtol=1e-12)
    # Offset invariance, also at an accelerometer-z offset that a naive phase would lose digits on.
    np.testing.assert_allclose(allan_variance(y + 9.81, 50.0, "octave").avar, base.avar, rtol=1e-12)
    # y + 1e6 rounds every sample to the float64 spacing at 1e6 (1.2e-10, error <= 5.8e-11): for unit-variance
    # noise that moves each second difference by <= 2.3e-10 absolute, i.e. the AVAR by well under 1e-8 relative.
    np.testing.assert_allclose(allan_variance(y + 1e6, 50.0, "octave").avar, base.avar, rtol=1e-8)


def test_raw_integer_counts_match_float(rng):
    counts = np.round(14684 + 30 * rng.normal(size=10_000)).astype(np.int16)
    a = allan_variance(counts, 100.0, "log")
    b = allan_variance(counts.astype(float), 100.0, "log")
    np.testing.assert_array_equal(a.avar, b.avar)
    taus, dev, *_ = allantools.oadev(counts.astype(float), rate=100.0, data_type="freq", taus=a.tau)
    np.testing.assert_allclose(a.adev, dev, rtol=1e-9)


def test_white_noise_is_unbiased_over_seeds():
    # Overlapping AVAR of white noise of coefficient N is an unbiased estimate of N**2 / tau (IEEE Std 952 Table
    # C.1). The seed mean must agree within 4 standard errors of that mean (estimated from the seeds themselves).
    fs, noise_n, n, seeds = 100.0, 0.02, 4096, 200
    m = np.array([1, 4, 16, 64, 256])
    est = np.array([
        allan_variance(np.random.default_rng(s).normal(scale=noise_n * np.sqrt(fs), size=n), fs, m).avar
        for s in range(seeds)
    ])
    truth = noise_n**2 / (m / fs)
    stderr = est.std(axis=0, ddof=1) / np.sqrt(seeds)
    assert np.all(np.abs(est.mean(axis=0) - truth) < 4 * stderr)


def test_variable_time_grid_of_the_paper():
    # Paper Section 2: n = 3,240,000 and a 25 % target give K = 9, a largest cluster of 360,000 samples,
    # IMAX = 18 and therefore 19 cluster sizes 2**0 .. 2**18.
    n = 3_240_000
    assert min_clusters(0.25) == 9
    assert n // min_clusters(0.25) == 360_000
    sizes = cluster_sizes(n, "variable-time", target_error=0.25)
    np.testing.assert_array_equal(sizes, 2 ** np.arange(19))
    assert sizes[-1] == 262_144 <= 360_000 < 2**19
    assert percentage_error(9) == pytest.approx(0.25, rel=1e-15)
    # The paper's "0.04 %": Eq. (11) with K = n clusters (m = 1).
    assert percentage_error(n) == pytest.approx(3.93e-4, rel=1e-3)


def test_variable_time_grid_edges():
    assert min_clusters(0.1) == 51  # 1 + 1 / (2 * 0.01) = 51 exactly
    sizes = cluster_sizes(9 * 2**5, "variable-time", target_error=0.25)
    assert sizes[-1] == 2**5  # n / 2**5 = 9 clusters exactly is admissible
    with pytest.raises(ValueError, match="9 clusters"):
        cluster_sizes(8, "variable-time", target_error=0.25)


def test_variants_are_named_and_callable(rng):
    y = rng.normal(size=(2**14, 2))
    results = {name: f(y, 100.0) for name, f in VARIANTS.items()}
    assert {r.method for r in results.values()} == set(VARIANTS)
    vt, vto = results["variable-time"], results["variable-time-overlapping"]
    np.testing.assert_array_equal(vt.m, vto.m)
    assert not vt.overlapping and vto.overlapping
    np.testing.assert_array_equal(vto.n_terms, 2**14 - 2 * vto.m + 1)
    np.testing.assert_array_equal(vt.n_terms, 2**14 // vt.m - 1)


@pytest.mark.parametrize("y, fs, m, message", [
    (np.array([]), 1.0, "octave", "empty"),
    (np.array([1.0, 2.0]), 1.0, "octave", "at least 3"),
    (np.r_[np.zeros(10), np.nan, np.zeros(5)], 1.0, "octave", "sample index 10"),
    (np.r_[np.zeros(7), np.inf], 1.0, "octave", "sample index 7"),
    (np.zeros((4, 4, 4)), 1.0, "octave", "3-D"),
    (np.zeros(100), 0.0, "octave", "fs must be a positive"),
    (np.zeros(100), -5.0, "octave", "fs must be a positive"),
    (np.zeros(100), 1.0, [1, 50], "m=50 is beyond"),
    (np.zeros(100), 1.0, [0, 2], "must be >= 1"),
    (np.zeros(100), 1.0, [1.5], "whole numbers"),
    (np.zeros(100), 1.0, "weekly", "unknown grid"),
    (np.zeros(100), 1.0, ["a"], "whole numbers"),
    (np.zeros(100), 1.0, [1, 1, 2], "strictly increasing"),
    (np.zeros(100), 1.0, [4, 2], r"m\[0\] = 4, m\[1\] = 2"),
    (np.zeros(100, dtype=complex), 1.0, "octave", "complex"),
])
def test_bad_input_names_the_problem(y, fs, m, message):
    with pytest.raises(ValueError, match=message):
        allan_variance(y, fs, m)


def test_axis_out_of_range():
    res = allan_variance(np.random.default_rng(0).normal(size=(100, 2)), 1.0)
    with pytest.raises(ValueError, match="axis 2 is out of range"):
        res.axis(2)
    with pytest.raises(ValueError, match="axis -1 is out of range"):
        res.axis(-1)


def test_nan_in_second_axis_names_axis():
    y = np.zeros((20, 3))
    y[12, 2] = np.nan
    with pytest.raises(ValueError, match="sample index 12, axis 2"):
        allan_variance(y, 1.0)


# ---------------------------------------------------------------------------------- every field of a result
def _fields(res) -> dict:
    return {k: getattr(res, k) for k in ("tau", "m", "avar", "n_terms", "method", "fs", "n_samples",
                                         "overlapping", "grid")}


def _assert_same(a, b) -> None:
    # the AVAR of a column of a 2-D array may be summed in another order than the 1-D copy's: to 1e-9
    # relative, the route bound of tests/test_properties.py; every other field exactly
    fa, fb = _fields(a), _fields(b)
    for k in fa:
        if k == "avar":
            np.testing.assert_allclose(fa[k], fb[k], rtol=1e-9, atol=0)
        elif isinstance(fa[k], np.ndarray):
            np.testing.assert_array_equal(fa[k], fb[k], err_msg=k)
        else:
            assert fa[k] == fb[k] and type(fa[k]) is type(fb[k]), k


def test_every_field_of_each_variant_and_of_an_axis():
    y = np.random.default_rng(5).normal(size=(3000, 2))
    fs = 50.0
    expect = {  # variant: (method, overlapping, grid)
        "standard": (standard_avar(y, fs), "standard", False, "octave"),
        "overlapping": (overlapping_avar(y, fs), "overlapping", True, "octave"),
        "variable-time": (variable_time_avar(y, fs), "variable-time", False, "variable-time"),
        "variable-time-overlapping": (variable_time_overlapping_avar(y, fs), "variable-time-overlapping", True,
                                      "variable-time"),
    }
    for name, (res, method, overlapping, grid) in expect.items():
        assert (res.method, res.overlapping, res.grid, res.fs, res.n_samples) == (method, overlapping, grid, fs,
                                                                                 3000), name
        np.testing.assert_array_equal(res.tau, res.m / fs)
        _assert_same(res, allan_variance(y, fs, grid, overlapping=overlapping))
        for j in range(2):  # an axis is the 1-D result of that column, every field
            _assert_same(res.axis(j), allan_variance(y[:, j], fs, grid, overlapping=overlapping))
    # explicit sizes, the default fs (1 Hz) and the variable-time target passed on
    _assert_same(standard_avar(y[:, 0], m=[1, 3]), allan_variance(y[:, 0], 1.0, [1, 3], overlapping=False))
    _assert_same(overlapping_avar(y[:, 0], m=[1, 3]), allan_variance(y[:, 0], 1.0, [1, 3]))
    assert allan_variance(y[:, 0], m=[1, 3]).grid == "explicit"
    np.testing.assert_array_equal(allan_variance(y[:, 0]).tau, allan_variance(y[:, 0]).m)
    for variant in (variable_time_avar, variable_time_overlapping_avar):
        np.testing.assert_array_equal(variant(y[:, 0], fs, target_error=0.1).m,
                                      cluster_sizes(3000, "variable-time", target_error=0.1))
    np.testing.assert_array_equal(variable_time_avar(y[:, 0]).m, cluster_sizes(3000, "variable-time"))


def test_segmented_result_fields():
    y = np.random.default_rng(6).normal(size=1000)
    for overlapping, method in ((True, "overlapping"), (False, "standard")):
        res = segmented_avar(y, 20.0, [(0, 400), (400, 1000)], "octave", overlapping=overlapping)
        assert (res.method, res.overlapping, res.grid, res.fs, res.n_samples) == (method, overlapping, "octave",
                                                                                 20.0, 1000)
        np.testing.assert_array_equal(res.tau, res.m / 20.0)
        assert res.n_terms.dtype == np.int64
    # a segment shorter than 3 samples holds no difference; the grid is the longest segment's
    res = segmented_avar(y, 1.0, [(0, 2), (2, 1000)], "all")
    np.testing.assert_array_equal(res.m, np.arange(1, 499))
    np.testing.assert_array_equal(res.n_terms, 998 - 2 * res.m + 1)
    # a non-finite sample is refused (its index is counted from the segment's start: see the report)
    bad = y.copy()
    bad[700] = np.nan
    with pytest.raises(ValueError, match="non-finite value at sample index"):
        segmented_avar(bad, 1.0, [(0, 400), (400, 1000)])


@pytest.mark.parametrize("call, message", [
    (lambda: cluster_sizes(2), "need at least 3 samples to form one Allan difference, got n=2"),
    (lambda: cluster_sizes(100, m_max=0), "n=100 samples are too few for this statistic: no cluster size fits"),
    (lambda: cluster_sizes(100, "log", per_decade=0), "per_decade must be >= 1, got 0"),
    (lambda: cluster_sizes(100, "weekly"),
     "unknown grid 'weekly'; expected one of octave, decade, log, all, variable-time or an array of sizes"),
    (lambda: cluster_sizes(8, "variable-time", target_error=0.25),
     r"n=8 samples cannot give the 9 clusters that a 25% target needs \(paper Eq. 11\)"),
    (lambda: allan_variance(np.zeros(100), 1.0, []), "m is an empty list of cluster sizes"),
    (lambda: allan_variance(np.zeros(100), 1.0, [1.5, 2]), r"cluster sizes m must be whole numbers of samples, "
                                                            r"got \[1.5 2. \]..."),
    (lambda: allan_variance(np.zeros(100), 1.0, [1, 2, 2]),
     r"cluster sizes must be strictly increasing \(each result lines up with its m\): m\[1\] = 2, m\[2\] = 2"),
    (lambda: allan_variance(np.zeros(100), 1.0, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5]),
     r"cluster sizes m must be whole numbers of samples, got \[1. 2. 3. 4. 5.\]...$"),
    (lambda: allan_variance(np.zeros(100), 1.0, [1, 2, 50]),
     r"cluster size m=50 is beyond what 100 samples allow: the largest is floor\(\(n-1\)/2\) = 49"),
    (lambda: hadamard_variance(np.zeros(100), 1.0, [1, 40]),  # a statistic's own largest size and rule
     r"cluster size m=40 is beyond what 100 samples allow: the largest is floor\(\(n-1\)/3\) = 33"),
    (lambda: allan_variance(np.zeros(100), 1.0, overlapping=1), "overlapping must be True or False"),
    (lambda: allan_variance(np.zeros(100), 1.0, "log", per_decade=2.5), "per_decade must be an integer"),
    (lambda: segmented_avar(np.zeros(100), 1.0, []), "segments is empty"),
    (lambda: segmented_avar(np.zeros(100), 1.0, [(0, 50), (50, 50)]),
     r"segment \(50, 50\) is empty, overlaps the one before, or is beyond the 100 samples"),
    (lambda: allan_variance(np.ones((100, 2)), 1.0).axis(2),
     r"axis 2 is out of range: the result has 2 axis\(es\), 0..1"),
])
def test_error_messages_in_full(call, message):
    with pytest.raises((ValueError, TypeError), match="^" + message):
        call()


def test_sizes_as_a_scalar_or_whole_floats():
    y = np.random.default_rng(8).normal(size=500)
    _assert_same(allan_variance(y, 2.0, 4), allan_variance(y, 2.0, [4]))
    _assert_same(allan_variance(y, 2.0, np.array([1.0, 4.0])), allan_variance(y, 2.0, [1, 4]))


def test_defaults():
    # the documented defaults: octave grid, 10 points per decade, a 25 % target, fs = 1 Hz
    np.testing.assert_array_equal(cluster_sizes(1000), cluster_sizes(1000, "octave"))
    np.testing.assert_array_equal(cluster_sizes(2001, "log"), cluster_sizes(2001, "log", per_decade=10))
    np.testing.assert_array_equal(cluster_sizes(2001, "variable-time"),
                                  cluster_sizes(2001, "variable-time", target_error=0.25))
    y = np.random.default_rng(7).normal(size=2001)
    for variant in (standard_avar, overlapping_avar, variable_time_avar, variable_time_overlapping_avar):
        assert variant(y).fs == 1.0
    np.testing.assert_array_equal(allan_variance(y, 1.0, "log").m, cluster_sizes(2001, "log", per_decade=10))
    np.testing.assert_array_equal(allan_variance(y, 1.0, "log", per_decade=3).m,
                                  cluster_sizes(2001, "log", per_decade=3))
    seg = segmented_avar(y, 1.0, [(0, 1000), (1000, 2001)], "variable-time")
    np.testing.assert_array_equal(seg.m, cluster_sizes(1001, "variable-time", target_error=0.25))
    seg = segmented_avar(y, 1.0, [(0, 1000), (1000, 2001)], "log", per_decade=3)
    np.testing.assert_array_equal(seg.m, cluster_sizes(1001, "log", per_decade=3))


def test_grid_edges():
    # n = 3 is the smallest record (one standard, two overlapping differences at m = 1)
    np.testing.assert_array_equal(cluster_sizes(3, "octave"), [1])
    np.testing.assert_array_equal(cluster_sizes(3, "all"), [1])
    np.testing.assert_array_equal(cluster_sizes(7, "all"), [1, 2, 3])
    # log: floor(log10(m_max) * per_decade) + 1 points from 1 to m_max, rounded and deduplicated
    np.testing.assert_array_equal(cluster_sizes(2001, "log", per_decade=2), [1, 3, 10, 32, 100, 316, 1000])
    np.testing.assert_array_equal(cluster_sizes(2001, "log", per_decade=1), [1, 10, 100, 1000])
    np.testing.assert_array_equal(cluster_sizes(5, "log", per_decade=1), [1, 2])  # at least its two ends
    np.testing.assert_array_equal(cluster_sizes(11, "log", per_decade=1), [1, 5])  # and no more than them
    # decade: 1, 2, 4 x 10**k up to m_max
    np.testing.assert_array_equal(cluster_sizes(2001, "decade"), [1, 2, 4, 10, 20, 40, 100, 200, 400, 1000])
    # variable-time: the largest i with n / 2**i >= K_min (paper Eq. 12), exactly at the edge
    k = min_clusters(0.25)
    for n in (k, 2 * k - 1, 2 * k, 8 * k, 8 * k + 1, 16 * k - 1):
        sizes = cluster_sizes(n, "variable-time", target_error=0.25)
        assert n // sizes[-1] >= k and n // (2 * sizes[-1]) < k, n
    # overflow of the squared differences is named with the largest sample and its axis
    big = np.zeros((100, 2))
    big[37, 1] = 1e200
    with pytest.raises(ValueError, match=r"overflows \(\|y\| = 1e\+200 at sample index 37, axis 1\)"):
        allan_variance(big, 1.0)


def _overlapping_sums_direct(y, sizes, stop):
    """sum over k < min(stop, n - 2m + 1) of (W[k+m] - W[k])**2, W[k] = y[k] + ... + y[k+m-1] (NIST SP 1065
    Eq. 10 in window sums), from an exact integer prefix sum."""
    c = np.concatenate([[0], np.cumsum(y)])
    out = []
    for m in sizes:
        w = c[m:] - c[:-m]
        d = w[m:] - w[:-m]
        out.append(float(np.sum(d[:stop].astype(np.float64) ** 2)))
    return np.array(out)


@pytest.mark.parametrize("stop", [None, 1, 37, 500, 1000, 5000])
def test_sums_with_a_stop_sum_the_differences_starting_before_it(stop):
    # the chunked route's blocks: differences starting before `stop`, the rest of the record a halo
    from imuavar.avar import _octave_overlapping_sumsq, _overlapping_sumsq

    y = np.random.default_rng(9).integers(-1000, 1000, size=2000)  # integers: the reference is exact
    log_sizes = np.array([1, 3, 10, 31, 100, 316, 999])
    want = _overlapping_sums_direct(y, log_sizes, stop)
    np.testing.assert_allclose(_overlapping_sumsq(y.astype(float), log_sizes, stop=stop), want, rtol=1e-12)
    octave = 2 ** np.arange(10)
    want = _overlapping_sums_direct(y, octave, stop)
    np.testing.assert_allclose(_octave_overlapping_sumsq(y.astype(float), octave.size, stop), want, rtol=1e-12)
    np.testing.assert_allclose(_overlapping_sumsq(y.astype(float), octave, stop=stop), want, rtol=1e-12)


@pytest.mark.parametrize("stop", [None, 5000, 40_000, 70_000])
def test_sums_with_a_stop_across_chunks_and_sizes_longer_than_a_chunk(stop):
    from imuavar.avar import _CHUNK, _octave_overlapping_sumsq, _overlapping_sumsq

    y = np.random.default_rng(10).integers(-1000, 1000, size=100_000)
    sizes = np.array([1, 1000, _CHUNK + 1, 40_000])  # the last two above the chunk length
    np.testing.assert_allclose(_overlapping_sumsq(y.astype(float), sizes, stop=stop),
                               _overlapping_sums_direct(y, sizes, stop), rtol=1e-12)
    octave = 2 ** np.arange(16)  # blocks of 8192 differences: the stop falls in a later block
    np.testing.assert_allclose(_octave_overlapping_sumsq(y.astype(float), octave.size, stop),
                               _overlapping_sums_direct(y, octave, stop), rtol=1e-12)


def test_target_error_must_be_a_real_number_named_in_the_message():
    with pytest.raises(TypeError) as err:
        allan_variance(np.zeros(100), m="variable-time", target_error="25 %")
    assert str(err.value) == "target_error must be a real number, got '25 %' (str)"
