"""Tests of imuavar.fit: noise terms from the AVAR curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats

from imuavar import allan_variance, edf_greenhall, fit_noise, noise_id
from imuavar.avar import AllanResult, cluster_sizes, n_terms
from imuavar.fit import (
    NoiseFit,
    NoiseFits,
    avar_covariance,
    avar_model,
)
from imuavar.simulate import (
    NoiseModel,
    mpu9250,
)

TERMS = ("Q", "N", "B", "K", "R")
# Unit conversions are a product of two or three float64 factors: a few ulps.
CONVERSION_RTOL = 1e-12


def curve(avar: np.ndarray, n: int, fs: float, m: np.ndarray | None = None, overlapping: bool = True
          ) -> AllanResult:
    """An AllanResult holding a given curve on the octave grid of n samples."""
    m = cluster_sizes(n, "octave") if m is None else np.asarray(m, dtype=np.int64)
    return AllanResult(tau=m / fs, m=m, avar=np.asarray(avar, dtype=float), n_terms=n_terms(n, m, overlapping),
                       method="overlapping" if overlapping else "standard", fs=fs, n_samples=n,
                       overlapping=overlapping, grid="octave")


def model_curve(n: int, fs: float, fs_model: float | None = None, **coefs) -> AllanResult:
    m = cluster_sizes(n, "octave")
    return curve(avar_model(m / fs, fs=fs_model, **coefs), n, fs, m)


def theory_se(n: int, fs: float, names: tuple[str, ...], **truth) -> dict[str, float]:
    """Standard error of each squared coefficient of the GLS fit at the truth (octave overlapping grid)."""
    m = cluster_sizes(n, "octave")
    tau = m / fs
    cov = avar_covariance(m, n, fs, **truth)
    x = np.column_stack([avar_model(tau, fs=fs, **{k: 1.0}) for k in names])
    info = x.T @ np.linalg.solve(cov, x)
    return dict(zip(names, np.sqrt(np.diag(np.linalg.inv(info))), strict=True))


# ------------------------------------------------------------------------------------ exact curves
@pytest.mark.parametrize("sampling", ["point", "integral"])
def test_wls_recovers_noise_free_curve(sampling):
    n, fs = 2**22, 100.0
    truth = dict(Q=2e-4, N=7e-3, B=4e-3, K=3e-4, R=2e-6)
    res = model_curve(n, fs, fs if sampling == "point" else None, **truth)
    fit = fit_noise(res, sampling=sampling)
    # the data lie exactly in the model: only float64 rounding of a least-squares solve remains. This checks
    # the solver and the result (coefficients, intervals, predict), not the weights (any weighting recovers
    # a noise-free curve: see the closed forms below) nor the model (the curve is made with the same basis;
    # tests/test_model.py checks it against closed forms and the simulator)
    for k, v in truth.items():
        assert getattr(fit, k) == pytest.approx(v, rel=1e-9), k
        assert fit.terms[k].low <= getattr(fit, k) <= fit.terms[k].high
    assert fit.chi2 == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(fit.predict(res.tau), res.avar, rtol=1e-9)


@pytest.mark.parametrize(("term", "value"), [("Q", 3e-4), ("N", 7e-3), ("B", 4e-3), ("K", 1e-4), ("R", 2e-6)])
def test_slopes_read_single_terms_exactly(term, value):
    # IEEE Std 952 read-off points: a pure term's slope line passes through its coefficient at sqrt(3), 1, 3,
    # sqrt(2) s, and a pure plateau is 0.6643 B.
    fit = fit_noise(model_curve(2**20, 100.0, None, **{term: value}), "slopes", unit="deg/s")
    assert getattr(fit, term) == pytest.approx(value, rel=1e-12)
    for other in TERMS:
        if other != term:
            assert math.isnan(getattr(fit, other))
            assert "no neighbouring points with an ADEV slope" in fit.terms[other].note


def test_slopes_reports_missing_region():
    fit = fit_noise(model_curve(2**20, 100.0, None, N=7e-3, B=4e-3), "slopes")
    assert math.isnan(fit.K) and math.isnan(fit.R) and math.isnan(fit.Q)
    assert "+0.5 +- 0.125" in fit.terms["K"].note
    assert any(note.startswith("K:") for note in fit.notes)
    # the local ADEV slope -1/2 / (1 + b tau / N**2) (b the plateau) stays within 0.125 of -1/2 up to
    # tau* = N**2 / (3 b); the run of segments ends in the octave around it
    lo, hi = fit.terms["N"].tau_range
    tau_star = 7e-3**2 / (3 * avar_model(1.0, B=4e-3))
    assert lo == pytest.approx(0.01) and tau_star / 2 <= hi <= 2 * tau_star


def test_wls_drops_unsupported_terms():
    fit = fit_noise(model_curve(2**20, 100.0, 100.0, N=7e-3, B=4e-3))
    for k in ("Q", "K", "R"):
        t = fit.terms[k]
        assert math.isnan(t.value) and t.low == 0.0 and t.high >= 0.0
        assert t.note.startswith("dropped")
    assert fit.active == ("N", "B")
    assert fit.N == pytest.approx(7e-3, rel=1e-9) and fit.B == pytest.approx(4e-3, rel=1e-9)


# ---------------------------------------------------------------------------- the weights, closed forms
# On a one-term curve the generalised least-squares estimate of c = coefficient**2 is c itself, and its
# variance is 1 / (x' C**-1 x), x = avar / c the term's curve and C the covariance of the AVAR points the
# weights assume. These pin the weights, which a noise-free fit (any weighting recovers it) does not.
# abs=0: pytest.approx's default absolute tolerance, 1e-12, exceeds these variances (u**4).
def _edf_points(alpha: int, m: np.ndarray, n: int) -> np.ndarray:
    return np.array([edf_greenhall(alpha, 2, int(mi), n + 1, overlapping=True, phase_model="sampled") for mi in m])


def test_diagonal_weights_are_the_chi_square_variance_of_each_point():
    # A chi-square estimate with edf degrees of freedom has variance 2 avar**2 / edf (Greenhall & Riley 2004):
    # for white rate noise (alpha = 0 at every tau) var(c) = c**2 * 2 / sum(edf)
    n, fs, N = 2**16, 100.0, 7e-3
    fit = fit_noise(model_curve(n, fs, fs, N=N), covariance="diagonal", terms=("N",))
    edf = _edf_points(0, cluster_sizes(n, "octave"), n)
    assert fit.active == ("N",)
    assert fit.coef_cov[0, 0] == pytest.approx(N**4 * 2 / edf.sum(), rel=1e-9, abs=0)


def test_diagonal_weights_take_the_noise_type_identified_in_the_data():
    # with y the EDF of each point is that of the noise type noise_id finds in the samples (fit_noise's y), not
    # the fitted model's: a random walk's samples (alpha near -2) under a white-noise curve (alpha 0)
    n, fs, N = 2**16, 100.0, 7e-3
    y = np.cumsum(np.random.default_rng(3).standard_normal(n))
    res = model_curve(n, fs, fs, N=N)
    alpha = noise_id(y, res.m, fs).alpha
    assert np.all(alpha < 0)  # the data's noise type is not the model's at any point
    fit = fit_noise(res, y=y, covariance="diagonal", terms=("N",), tau_range=None)
    edf = np.array([edf_greenhall(int(a), 2, int(mi), n + 1, overlapping=True, phase_model="sampled")
                    for a, mi in zip(alpha, res.m, strict=True)])
    assert fit.coef_cov[0, 0] == pytest.approx(N**4 * 2 / edf.sum(), rel=1e-9, abs=0)


def test_diagonal_weights_of_a_gauss_markov_term_take_its_type_on_either_side_of_its_time():
    # with covariance="diagonal" each point's EDF is that of the dominant term's noise type; a Gauss-Markov
    # term is a random walk (alpha -2) below its correlation time and white (0) above it (model.dominant_alpha).
    # The coefficient covariance at the fitted time is (X' W X)**-1, W = edf / (2 avar**2), to the weights'
    # convergence (1e-6)
    n, fs, N, sigma, t_c = 2**16, 100.0, 7e-3, 0.02, 1.0
    res = model_curve(n, fs, fs, N=N, gm_sigma=sigma, gm_tau=t_c)
    fit = fit_noise(res, terms=("N",), gauss_markov=True, covariance="diagonal", tau_range=None)
    t_fit = fit.terms["GM_tau"].value
    assert fit.active == ("N", "GM") and t_fit == pytest.approx(t_c, rel=2e-4)
    x = np.column_stack([avar_model(res.tau, fs=fs, N=1.0), avar_model(res.tau, fs=fs, gm_sigma=1.0, gm_tau=t_fit)])
    gm_rules = x[:, 1] * fit.terms["GM_sigma"].value ** 2 > x[:, 0] * fit.N**2
    alpha = np.where(gm_rules, np.where(res.tau > t_fit, 0, -2), 0)
    assert np.any(gm_rules & (res.tau < t_fit))  # the premise: a random-walk point
    edf = np.array([edf_greenhall(int(a), 2, int(mi), n + 1, overlapping=True, phase_model="sampled")
                    for a, mi in zip(alpha, res.m, strict=True)])
    w = edf / (2.0 * res.avar**2)
    np.testing.assert_allclose(fit.coef_cov, np.linalg.inv(x.T @ (w[:, None] * x)), rtol=1e-5, atol=0)


def test_model_weights_are_the_estimators_covariance():
    n, fs, N = 2**16, 100.0, 7e-3
    res = model_curve(n, fs, fs, N=N)
    fit = fit_noise(res, terms=("N",))
    x = res.avar / N**2
    cov = avar_covariance(res.m, n, fs, N=N)
    assert fit.coef_cov[0, 0] == pytest.approx(1 / (x @ np.linalg.solve(cov, x)), rel=1e-9, abs=0)


def test_ramp_weight_is_that_of_a_random_walk_point_of_the_same_size():
    # fit._wls: a deterministic ramp's AVAR R**2 tau**2 / 2 is given the variance of a random-walk-FM point
    # (alpha = -2) of the same size, 2 avar**2 / edf; so var(R**2) = R**4 * 2 / sum(edf)
    n, fs, R = 2**16, 100.0, 1e-3
    fit = fit_noise(model_curve(n, fs, fs, R=R), terms=("R",))
    edf = _edf_points(-2, cluster_sizes(n, "octave"), n)
    assert fit.coef_cov[0, 0] == pytest.approx(R**4 * 2 / edf.sum(), rel=1e-9, abs=0)


# ------------------------------------------------------------------------------------ noisy data
def test_wls_on_simulated_record_within_derived_error():
    # A record where all of N, B, K are resolved; each estimate within 4 theoretical standard errors of
    # the GLS fit at the truth (se of c mapped to the coefficient by dc = 2 v dv).
    n, fs = 2**18, 100.0
    truth = NoiseModel(N=5e-3, B=3e-3, K=4e-3)
    se = theory_se(n, fs, ("N", "B", "K"), N=truth.N, B=truth.B, K=truth.K)
    for seed in range(3):
        res = allan_variance(truth.simulate(n, fs, seed), fs)
        fit = fit_noise(res, unit="deg/s", terms=("N", "B", "K"))
        slopes = fit_noise(res, "slopes", unit="deg/s")
        for k in ("N", "B", "K"):
            v = getattr(truth, k)
            assert abs(getattr(fit, k) - v) <= 4 * se[k] / (2 * v), (seed, k)
        assert abs(fit.N / truth.N - 1) < 0.03
        # the slope line through the white region is pulled up by the flicker floor; the fit is not
        assert abs(fit.N / truth.N - 1) < abs(slopes.N / truth.N - 1)


def test_mpu9250_fast():
    # 2**19 samples (1.5 h): N within 3 % (its se is about 0.1 %), B within 4 theoretical se.
    sim = mpu9250(n_samples=2**19, seed=3)
    cols = [0, 3]
    res = allan_variance(sim.data[:, cols], sim.fs)
    names = [sim.columns[j] for j in cols]
    fits = fit_noise(res, unit=[sim.units[c] for c in names])
    for name, fit in zip(names, fits, strict=True):
        truth = sim.models[name]
        se = theory_se(sim.n_samples, sim.fs, ("N", "B", "K"), N=truth.N, B=truth.B, K=truth.K)
        assert abs(fit.N / truth.N - 1) < 0.03
        assert abs(fit.B - truth.B) <= 4 * se["B"] / (2 * truth.B)


@pytest.mark.slow
def test_mpu9250_full_record():
    # Issue 4: on the 3,240,000-sample record N within 3 % and B within 25 % on every axis. K: the theoretical
    # standard error of this simulator's assumed K at this length is 16-42 % depending on the axis, so a
    # single record cannot promise 25 %; each axis is checked against 3 theoretical se, and the 25 % level
    # against the median over 50 seeds in scripts/validate_fit.py.
    sim = mpu9250(seed=0)
    res = allan_variance(sim.data, sim.fs)
    fits = fit_noise(res, unit=[sim.units[c] for c in sim.columns])
    for name, fit in zip(sim.columns, fits, strict=True):
        truth = sim.models[name]
        se = theory_se(sim.n_samples, sim.fs, ("N", "B", "K"), N=truth.N, B=truth.B, K=truth.K)
        assert abs(fit.N / truth.N - 1) < 0.03, name
        assert abs(fit.B / truth.B - 1) < 0.25, name
        k_hat = 0.0 if math.isnan(fit.K) else fit.K
        assert abs(k_hat**2 - truth.K**2) <= 3 * se["K"], name


def test_noise_id_path_and_scale():
    n, fs = 2**16, 100.0
    truth = NoiseModel(N=5e-3, B=3e-3)
    counts = truth.simulate(n, fs, 1) * 131.0
    res = allan_variance(counts, fs)
    direct = fit_noise(allan_variance(counts / 131.0, fs), unit="deg/s")
    scaled = fit_noise(res, unit="deg/s", scale=1 / 131.0)
    assert scaled.N == pytest.approx(direct.N, rel=1e-9)
    with_y = fit_noise(res, unit="deg/s", scale=1 / 131.0, y=counts)
    assert with_y.N == pytest.approx(direct.N, rel=0.01)
    with pytest.raises(ValueError, match="y has shape"):
        fit_noise(res, y=counts[:-1])


def test_gauss_markov_term():
    n, fs = 2**18, 100.0
    truth = NoiseModel(N=2e-3, gm_sigma=0.02, gm_tau=5.0)
    res = allan_variance(truth.simulate(n, fs, 7), fs)
    fit = fit_noise(res, terms=("N",), gauss_markov=True)
    sig, t_c = fit.terms["GM_sigma"], fit.terms["GM_tau"]
    assert sig.low <= sig.value <= sig.high and t_c.low <= t_c.value <= t_c.high
    # 4 of the reported standard errors (half the 68 % interval widths)
    assert abs(math.log(t_c.value / 5.0)) <= 4 * 0.5 * math.log(t_c.high / t_c.low)
    assert abs(sig.value - 0.02) <= 4 * 0.5 * (sig.high - sig.low)
    assert fit.N == pytest.approx(2e-3, rel=0.03)


def test_diagonal_covariance_option():
    # within 4 standard errors of the diagonally weighted estimator at the truth: the sandwich
    # (X'WX)^-1 X'W C W X (X'WX)^-1 with W = diag(C)^-1, C the true covariance (it ignores the correlations,
    # so its se, 0.28 % of N here, exceeds the GLS one)
    n, fs = 2**16, 100.0
    truth = {"N": 5e-3, "B": 3e-3}
    res = allan_variance(NoiseModel(**truth).simulate(n, fs, 2), fs)
    fit = fit_noise(res, covariance="diagonal")
    assert fit.covariance == "diagonal"
    m = cluster_sizes(n, "octave")
    cov = avar_covariance(m, n, fs, **truth)
    x = np.column_stack([avar_model(m / fs, fs=fs, **{k: 1.0}) for k in truth])
    xw = x / np.diag(cov)[:, None]
    bread = np.linalg.inv(x.T @ xw)
    se = np.sqrt(np.diag(bread @ xw.T @ cov @ xw @ bread))
    for (k, v), se_c in zip(truth.items(), se, strict=True):
        assert abs(getattr(fit, k) - v) <= 4 * se_c / (2 * v), k


# --------------------------------------------------------------------------------------- outputs
def test_multi_axis_container_and_frames():
    n, fs = 2**16, 100.0
    data = np.column_stack([NoiseModel(N=2e-3, B=3e-3).simulate(n, fs, 1),
                            NoiseModel(N=7e-3, B=4e-3).simulate(n, fs, 2)])
    res = allan_variance(data, fs)
    fits = fit_noise(res, unit=["m/s^2", "deg/s"])
    assert isinstance(fits, NoiseFits) and len(fits) == 2
    assert [f.axis for f in fits] == [0, 1]
    single = fit_noise(res, axis=1, unit=["m/s^2", "deg/s"])
    assert isinstance(single, NoiseFit) and single.N == fits[1].N
    frame = fits.to_frame()
    assert list(frame.columns) == ["axis", "term", "value", "low", "high", "unit", "method", "tau_min",
                                   "tau_max", "note"]
    assert len(frame) == 10
    quoted = fits[1].to_frame("quoted").drop_duplicates("term").set_index("term")
    assert quoted.loc["N", "unit"] == "deg/sqrt(h)"
    assert quoted.loc["N", "value"] == pytest.approx(60 * fits[1].N, rel=CONVERSION_RTOL)
    assert quoted.loc["B", "value"] == pytest.approx(3600 * fits[1].B, rel=CONVERSION_RTOL)
    accel = fits[0].to_frame("quoted")
    assert set(accel.loc[accel["term"] == "N", "unit"]) == {"m/s/sqrt(h)", "ug/sqrt(Hz) two-sided (IEEE N)",
                                                            "ug/sqrt(Hz) one-sided (datasheet) = sqrt(2) N"}
    si = fits[1].to_frame("si").set_index("term")
    assert si.loc["N", "value"] == pytest.approx(fits[1].N * math.pi / 180, rel=CONVERSION_RTOL)
    with pytest.raises(ValueError, match="no physical unit"):
        fit_noise(res, axis=0).to_frame("si")


# ------------------------------------------------------------------------------------- bad input
def test_bad_curves_raise_clear_errors():
    n, fs = 2**16, 100.0
    good = model_curve(n, fs, fs, N=7e-3, B=4e-3)
    bad = good.avar.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"not finite \(nan\) at tau index 3 \(tau = 0.08 s\)"):
        fit_noise(curve(bad, n, fs))
    bad[3] = -1.0
    with pytest.raises(ValueError, match="negative"):
        fit_noise(curve(bad, n, fs), "slopes")
    constant = allan_variance(np.full(1000, 3.0), fs)
    with pytest.raises(ValueError, match="zero at every tau: a constant signal"):
        fit_noise(constant)
    m = np.array([1, 2, 4])
    with pytest.raises(ValueError, match="3 points, fewer than the 5 parameters"):
        fit_noise(curve(avar_model(m / fs, N=1.0), n, fs, m))
    with pytest.raises(ValueError, match="slope method needs at least 2"):
        fit_noise(curve(avar_model(m[:1] / fs, N=1.0), n, fs, m[:1]), "slopes")
    two_axes = curve(np.column_stack([good.avar, good.avar * 0]), n, fs)
    with pytest.raises(ValueError, match=r"avar\[:, 1\] is zero at every tau"):
        fit_noise(two_axes)
    for kwargs, message in (({"method": "ols"}, "method must be"), ({"terms": ("X",)}, "terms must be"),
                            ({"unit": "deg"}, "unknown rate unit"), ({"scale": -1.0}, "scale must be"),
                            ({"sampling": "x"}, "sampling must be"), ({"tau_range": (10.0, 1e9)}, None)):
        if message is None:
            assert fit_noise(good, **kwargs).notes[0].startswith("fitted")
        else:
            with pytest.raises(ValueError, match=message):
                fit_noise(good, **kwargs)


def test_coefficients_never_negative_on_random_curves():
    # Curves far from the model (random terms, 0-3 decades of log-normal scatter, short grids, ramp-only
    # curves) must give non-negative coefficients with low <= value <= high, or NaN with a reason, or a
    # ValueError that names the problem; never another exception.
    rng = np.random.default_rng(5)
    for _ in range(40):
        n, fs = int(rng.choice([1000, 2**14, 2**20])), float(rng.choice([1.0, 100.0]))
        m = cluster_sizes(n, "octave")
        k = int(rng.integers(max(1, m.size - 6), m.size + 1))
        m = m[:k] if rng.random() < 0.5 else m[-k:]
        coefs = {t: (10 ** rng.uniform(-8, 0) if rng.random() < 0.6 else 0.0) for t in TERMS}
        coefs["R"] = coefs["R"] or (1e-3 if rng.random() < 0.2 else 0.0)
        avar = avar_model(m / fs, **coefs) * np.exp(rng.normal(0, rng.choice([0.0, 0.1, 1.0, 3.0]), m.size))
        for method, kwargs in (("wls", {}), ("wls", {"covariance": "diagonal"}), ("slopes", {})):
            try:
                fit = fit_noise(curve(avar, n, fs, m), method, **kwargs)
            except ValueError as err:
                assert "fewer than" in str(err) or "at least 2" in str(err)
                continue
            for t in fit.term_list:
                if math.isnan(t.value):
                    assert t.note
                elif math.isnan(t.low):  # a misfit's intervals are withheld, and said so
                    assert math.isnan(t.high) and "not a result" in t.note and fit.window.misfit
                else:
                    assert 0 <= t.low <= t.value <= t.high


def test_ramp_only_curve():
    # a deterministic ramp has no variance of its own; the fit must still weigh the curve and recover R
    fit = fit_noise(model_curve(2**16, 100.0, 100.0, R=1e-3))
    assert fit.R == pytest.approx(1e-3, rel=1e-9)
    assert fit.active == ("R",)


def test_minimum_method_reads_b_at_the_curves_lowest_point():
    # paper Section 5: B = min ADEV / sqrt(2 ln 2 / pi), wherever the minimum lies; with white noise and rate
    # random walk still adding there it is an upper bound on B. Its interval is the chi-squared one of that
    # point with the EDF of the noise type there (flicker FM, alpha = -1, on a plateau).
    from imuavar.accuracy import chi2_interval
    from imuavar.model import BI_FACTOR

    n, fs = 2**20, 100.0
    res = model_curve(n, fs, None, N=7e-3, B=4e-3, K=1e-4)
    fit = fit_noise(res, "minimum", unit="deg/s")
    i = int(np.argmin(res.adev))
    assert 0 < i < res.tau.size - 1  # a turning point inside the curve
    assert fit.B == pytest.approx(res.adev[i] / BI_FACTOR, rel=1e-15) and fit.B > 4e-3
    b = fit.terms["B"]
    assert b.tau_range == (res.tau[i], res.tau[i]) and b.unit == "deg/s"
    assert b.note == f"minimum at tau = {res.tau[i]:g} s, alpha = -1"
    edf = edf_greenhall(-1, 2, int(res.m[i]), n + 1, phase_model="sampled")
    interval = chi2_interval(res.avar[i], edf, 0.683)
    assert (b.low, b.high) == pytest.approx((math.sqrt(interval.low) / BI_FACTOR,
                                             math.sqrt(interval.high) / BI_FACTOR), rel=1e-12)
    for other, unit in (("Q", "deg/s*s"), ("N", "deg/s/sqrt(Hz)"), ("K", "deg/s/sqrt(s)"), ("R", "deg/s/s")):
        t = fit.terms[other]
        assert all(math.isnan(x) for x in (t.value, t.low, t.high, *t.tau_range)) and t.unit == unit
        assert t.note == "not read: the minimum read-off gives B only"
    assert (fit.method, fit.active, fit.covariance, fit.dof) == ("minimum", ("B",), "none", 0)
    assert math.isnan(fit.chi2) and fit.coef_cov.shape == (0, 0)
    assert fit.notes == fit_noise(res, "slopes", unit="deg/s").notes[:len(fit.notes)]
    np.testing.assert_array_equal(fit.model_avar, fit.predict(res.tau))
    # a flat curve (B alone): the read-off is B itself
    assert fit_noise(model_curve(n, fs, None, B=4e-3), "minimum").B == pytest.approx(4e-3, rel=1e-12)
    with pytest.raises(ValueError) as err:
        fit_noise(res, "minimum", terms=("N", "K"))
    assert str(err.value) == "method 'minimum' reads only the bias instability: terms must include 'B'"


def test_gauss_markov_time_of_a_noise_free_curve_to_the_optimiser_tolerance():
    # the profiled correlation time is refined by a bounded search to 1e-4 in ln T: on the exact curve of
    # white noise plus a Gauss-Markov term it is the truth to that tolerance, and so is its sigma
    res = model_curve(2**18, 100.0, 100.0, N=2e-3, gm_sigma=0.02, gm_tau=5.0)
    fit = fit_noise(res, terms=("N",), gauss_markov=True, tau_range=None)
    assert fit.terms["GM_tau"].value == pytest.approx(5.0, rel=2e-4)
    assert fit.terms["GM_sigma"].value == pytest.approx(0.02, rel=2e-4)
    assert fit.N == pytest.approx(2e-3, rel=1e-6)
    t_c = fit.terms["GM_tau"]
    assert t_c.low < 5.0 < t_c.high and t_c.unit == "s"
    assert t_c.note == "interval where the profiled chi**2 rises by 1; the other intervals carry its error"
    assert t_c.tau_range == fit.terms["GM_sigma"].tau_range
    # the parameters: N, GM_sigma and its correlation time
    assert (fit.method, fit.active, fit.dof) == ("wls", ("N", "GM"), res.tau.size - 3)
    np.testing.assert_allclose(fit.model_avar, res.avar, rtol=2e-4)  # to the optimiser tolerance, as above


@pytest.mark.parametrize("gm_tau", [0.011, 500.0])
def test_gauss_markov_time_is_searched_from_the_first_tau_to_the_last(gm_tau):
    # the profile's grid spans the curve's taus: a correlation time between the first two taus or between
    # the last two is found as well, to the optimiser's 1e-4 in ln T
    res = model_curve(2**18, 100.0, 100.0, N=2e-3, gm_sigma=0.02, gm_tau=gm_tau)
    assert res.tau[0] < gm_tau < res.tau[1] or res.tau[-2] < gm_tau < res.tau[-1]
    fit = fit_noise(res, terms=("N",), gauss_markov=True, tau_range=None)
    assert fit.terms["GM_tau"].value == pytest.approx(gm_tau, rel=2e-4)
    assert fit.terms["GM_sigma"].value == pytest.approx(0.02, rel=2e-4)


@pytest.mark.parametrize("gm_tau", [0.05, 100.0])
def test_gauss_markov_time_interval_is_where_the_profiled_chi2_rises_by_one(gm_tau):
    # fit/_wls.py: each end of T's interval is where chi2(T), the generalised least squares of N**2 and
    # sigma**2 at a fixed T with the fit's weights, exceeds its minimum by 1; recomputed here from avar_model and
    # avar_covariance at the fitted model (its T at 16 per decade, GM_WEIGHT_STEPS_PER_DECADE), which the
    # weights equal to their convergence, 1e-6. Ends far from T on a weak term: below tau[0] * e**3 for T =
    # 0.05 s, above tau[-1] * e**-3 for T = 100 s
    n, fs = 2**18, 100.0
    sigma = {0.05: 5e-3, 100.0: 2e-3}[gm_tau]
    res = model_curve(n, fs, fs, N=2e-3, gm_sigma=sigma, gm_tau=gm_tau)
    fit = fit_noise(res, terms=("N",), gauss_markov=True, tau_range=None)
    t_c, n_fit, s_fit = fit.terms["GM_tau"], fit.N, fit.terms["GM_sigma"].value
    t_w = 10 ** (round(math.log10(t_c.value) * 16) / 16)
    cov = avar_covariance(res.m, n, fs, N=n_fit, gm_sigma=s_fit, gm_tau=t_w)

    def excess(t):
        x = np.column_stack([avar_model(res.tau, fs=fs, N=1.0), avar_model(res.tau, fs=fs, gm_sigma=1.0, gm_tau=t)])
        c = np.linalg.solve(x.T @ np.linalg.solve(cov, x), x.T @ np.linalg.solve(cov, res.avar))
        r = res.avar - x @ c
        assert np.all(c > 0)  # the non-negative fit is the unconstrained one
        return float(r @ np.linalg.solve(cov, r)) - fit.chi2 - 1.0

    assert t_c.low < gm_tau < t_c.high
    assert excess(t_c.low) == pytest.approx(0.0, abs=1e-4) and excess(t_c.high) == pytest.approx(0.0, abs=1e-4)
    assert all(excess(t) < 0 for t in np.geomspace(t_c.low, t_c.high, 12)[1:-1])
    assert t_c.low < res.tau[0] * math.e**3 if gm_tau < 1 else t_c.high > res.tau[-1] * math.e**-3


def test_model_weights_with_flicker_are_the_estimators_long_range_covariance():
    # the flicker term's covariance reaches far in lag (the kernel's long-range sums): the fit's coefficient
    # covariance is the GLS one, (X' C**-1 X)**-1, with C the covariance of the AVAR estimates at the truth
    n, fs, N, B = 2**16, 100.0, 7e-3, 4e-3
    res = model_curve(n, fs, fs, N=N, B=B)
    fit = fit_noise(res, terms=("N", "B"), tau_range=None)
    assert fit.N == pytest.approx(N, rel=1e-6) and fit.B == pytest.approx(B, rel=1e-6)
    x = np.column_stack([avar_model(res.tau, fs=fs, N=1.0), avar_model(res.tau, fs=fs, B=1.0)])
    cov = avar_covariance(res.m, n, fs, N=N, B=B)
    np.testing.assert_allclose(fit.coef_cov, np.linalg.inv(x.T @ np.linalg.solve(cov, x)), rtol=1e-6, atol=0)


def test_wls_on_the_whole_curve_drops_and_flags_terms_the_data_do_not_support():
    # tau_range=None: the generalised least squares of fit/_wls.py on every point (the default "auto" window
    # fits in fit/_window.py). An exact N + B curve: N and B recovered, Q, K and R put at 0 by the
    # non-negative fit, dropped with a 68 % upper bound each
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, B=4e-3)
    fit = fit_noise(res, tau_range=None)
    assert fit.active == ("N", "B") and fit.window.chosen == "whole curve" and fit.dof == res.tau.size - 2
    assert fit.method == "wls" and fit.covariance == "model"
    np.testing.assert_allclose(fit.model_avar, res.avar, rtol=1e-9)
    assert fit.N == pytest.approx(7e-3, rel=1e-9) and fit.B == pytest.approx(4e-3, rel=1e-9)
    for name in ("N", "B"):
        t = fit.terms[name]
        assert t.low < t.value < t.high and t.tau_range[0] <= t.tau_range[1]
    notes = []
    for name in ("Q", "K", "R"):
        t = fit.terms[name]
        assert math.isnan(t.value) and t.low == 0.0 and 0 < t.high < math.inf
        # the bound is the row's high, in the row's unit: no number in the fit's input unit beside it
        assert t.note == ("dropped: the best non-negative fit puts it at 0 (the data do not support it); "
                          "[low, high] = [0, its 68 % upper bound]")
        assert t.resolved and t.doubt == ""  # dropped, not kept: NaN, not marked as a kept term's doubt
        assert all(math.isnan(x) for x in t.tau_range)  # a dropped term rests on no taus (Term.tau_range)
        notes.append(f"{name}: {t.note}")
    assert fit.notes == tuple(notes)
    # a rate random walk far below the others: kept but flagged at min_z = 0, dropped at min_z = 3
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, B=4e-3, K=3e-6)
    kept = fit_noise(res, tau_range=None, terms=("N", "B", "K"))
    k = kept.terms["K"]
    assert kept.active == ("N", "B", "K") and k.value == pytest.approx(3e-6, rel=1e-6)
    assert math.isnan(k.tau_range[0]) and k.low <= k.value <= k.high
    z = (k.value**2) / math.sqrt(kept.coef_cov[2, 2])
    assert k.z == pytest.approx(z, rel=1e-6) and z < 2 and not k.resolved
    assert k.doubt == f"not resolved: {z:.2f} standard errors from 0 (< 2)"
    assert k.note == f"contributes < 20 % of the AVAR at every tau; {k.doubt}"
    assert kept.notes == (f"K: {k.note}",)
    assert all(kept.terms[t].resolved and kept.terms[t].z > 2 for t in ("N", "B"))
    # the flag survives a change of unit (the console's and the files' quoted rows carry it)
    assert k.scaled(3600.0, "u/h").z == k.z and not k.scaled(3600.0, "u/h").resolved
    dropped = fit_noise(res, tau_range=None, terms=("N", "B", "K"), min_z=3.0)
    k = dropped.terms["K"]
    assert dropped.active == ("N", "B") and math.isnan(k.value) and k.low == 0.0
    assert k.note == (f"dropped: not resolved, its squared coefficient is {z:.2f} standard errors from 0 (< min_z = "
                      "3); [low, high] = [0, its 68 % upper bound]")
    # one term at a time, down to two terms; the last term is never dropped by min_z (fit_noise's min_z)
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, K=3e-6)
    two = fit_noise(res, tau_range=None, terms=("N", "K"), min_z=1e6)
    assert two.active == ("N",) and math.isnan(two.K) and two.terms["K"].note.startswith("dropped: not resolved")
    one = fit_noise(res, tau_range=None, terms=("N",), min_z=1e6)
    assert one.active == ("N",) and not one.terms["N"].note.startswith("dropped")


def test_min_z_drops_a_term_beside_a_gauss_markov_term_with_its_bound():
    # the 68 % upper bound of a term min_z drops is that of the model with the Gauss-Markov term at its fitted
    # correlation time: K, 0.00 standard errors from 0 here, dropped with a finite bound, N and GM kept
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, K=3e-6, gm_sigma=0.02, gm_tau=1.0)
    fit = fit_noise(res, terms=("N", "K"), gauss_markov=True, tau_range=None, min_z=3.0)
    k = fit.terms["K"]
    assert fit.active == ("N", "GM") and math.isnan(k.value) and k.low == 0.0 and 0 < k.high < math.inf
    assert k.note.startswith("dropped: not resolved") and k.note.endswith("[0, its 68 % upper bound]")


def test_wls_on_the_whole_curve_drops_an_unsupported_gauss_markov_term_with_its_time():
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, B=4e-3)
    fit = fit_noise(res, tau_range=None, terms=("N", "B"), gauss_markov=True, unit="deg/s")
    sigma, t_c = fit.terms["GM_sigma"], fit.terms["GM_tau"]
    assert fit.active == ("N", "B") and fit.N == pytest.approx(7e-3, rel=1e-9)
    assert (fit.terms["N"].unit, fit.terms["B"].unit) == ("deg/s/sqrt(Hz)", "deg/s")  # units.term_unit's examples
    assert math.isnan(sigma.value) and sigma.low == 0.0 and 0 < sigma.high < math.inf and sigma.unit == "deg/s"
    assert sigma.note == ("dropped: the best non-negative fit puts it at 0 (the data do not support it); "
                          "[low, high] = [0, its 68 % upper bound]")
    assert all(math.isnan(x) for x in (t_c.value, t_c.low, t_c.high, *t_c.tau_range))
    assert (t_c.unit, t_c.note) == ("s", sigma.note)
    assert fit.notes == (f"GM_sigma: {sigma.note}",)


def test_wls_on_the_whole_curve_too_few_points_and_a_misfit():
    res = model_curve(2**16, 100.0, 100.0, N=7e-3, B=4e-3)
    three = curve(res.avar[:3], 2**16, 100.0, res.m[:3])
    for kwargs, model in (({"terms": ("N", "B"), "gauss_markov": True}, "N, B, GM and its correlation time"),
                          ({"terms": ("N", "B", "K", "R")}, "N, B, K, R")):
        with pytest.raises(ValueError) as err:
            fit_noise(three, tau_range=None, **kwargs)
        assert str(err.value) == (f"the curve has 3 points, fewer than the 4 parameters of the model ({model}); "
                                  "use more cluster sizes or fewer terms")
    # a curve the model cannot describe: the misfit is said, with its chi-squared test
    wavy = curve(res.avar * (1 + 0.5 * np.sin(np.arange(res.m.size))), 2**16, 100.0, res.m)
    fit = fit_noise(wavy, tau_range=None, terms=("N", "B"))
    p = scipy.stats.chi2.sf(fit.chi2, fit.dof)
    assert fit.dof == res.m.size - 2 and p < 1e-3
    assert fit.notes == (f"model misfit: chi2 = {fit.chi2:.1f} for {fit.dof} degrees of freedom (p = {p:.1e}); the "
                         "intervals assume the model is right and are not inflated",)
    # the chi-squared test needs a degree of freedom: one is enough (three points, two terms), none has no test
    # (three points: N, a Gauss-Markov term and its time), however large the chi-squared left
    one = fit_noise(curve(res.avar[6:9] * np.array([1.0, 1.3, 1.0]), 2**16, 100.0, res.m[6:9]), tau_range=None,
                    terms=("N", "B"))
    p = scipy.stats.chi2.sf(one.chi2, 1)
    assert one.active == ("N", "B") and one.dof == 1 and p < 1e-3
    assert one.notes[-1] == (f"model misfit: chi2 = {one.chi2:.1f} for 1 degrees of freedom (p = {p:.1e}); the "
                             "intervals assume the model is right and are not inflated")
    gm = model_curve(2**16, 100.0, 100.0, N=7e-3, B=4e-3, gm_sigma=0.02, gm_tau=0.05)
    none = fit_noise(curve(gm.avar[:3], 2**16, 100.0, gm.m[:3]), terms=("N",), gauss_markov=True, tau_range=None)
    assert none.active == ("N", "GM") and none.dof == 0 and none.chi2 > 0
    assert not any(note.startswith("model misfit") for note in none.notes)


def test_wls_weights_of_white_noise_and_a_ramp_are_the_covariance_plus_the_ramps_random_walk_variance():
    # fit/_wls.py: the weights are the estimators' covariance at the model (which has the ramp's cross term
    # 4 mu_i mu_j Cov(d_i, d_j) with the white noise) plus, for the ramp's own AVAR, the variance of a
    # random-walk-FM point of the same size; the coefficient covariance is then (X' C**-1 X)**-1
    n, fs, N, R = 2**16, 100.0, 7e-3, 1e-3
    res = model_curve(n, fs, fs, N=N, R=R)
    fit = fit_noise(res, terms=("N", "R"), tau_range=None)
    assert fit.N == pytest.approx(N, rel=1e-9) and fit.R == pytest.approx(R, rel=1e-9)
    ramp = R**2 * res.tau**2 / 2
    cov = avar_covariance(res.m, n, fs, N=N, R=R) + np.diag(2 * ramp**2 / _edf_points(-2, res.m, n))
    x = np.column_stack([avar_model(res.tau, fs=fs, N=1.0), avar_model(res.tau, fs=fs, R=1.0)])
    np.testing.assert_allclose(fit.coef_cov, np.linalg.inv(x.T @ np.linalg.solve(cov, x)), rtol=1e-6, atol=0)


@pytest.mark.parametrize("scale", [1e-3, 1e-6])
def test_intervals_do_not_depend_on_the_unit_of_the_data(scale):
    """The same curve in a unit ``scale`` times larger (AVAR x scale**2): every value and bound scales by
    ``scale``. A tactical gyro's K**2 (1e-11 (deg/s)**2/s here after scaling) is smaller than brentq's default
    absolute tolerance (2e-12), which put its bounds anywhere within it (a lower bound equal to the estimate)."""
    n, fs = 2**20, 100.0
    base = model_curve(n, fs, N=0.03, B=0.004, K=3e-4, R=2e-6)
    noisy = base.avar * np.exp(np.random.default_rng(3).normal(0.0, 0.05, base.avar.size))
    fits = [fit_noise(curve(noisy * f**2, n, fs, base.m), "wls") for f in (1.0, scale)]
    for one, scaled in zip(fits[0].term_list, fits[1].term_list, strict=True):
        for attr in ("value", "low", "high"):
            a, b = getattr(one, attr), getattr(scaled, attr) / scale
            # the root finder's tolerance is 1e-6 of the interval: bounds agree to a few 1e-6
            assert b == pytest.approx(a, rel=1e-5, abs=0.0, nan_ok=True), (one.name, attr)
