"""The automatic fit of one axis (`imuavar.fit._auto.fit_real`) on exact curves and short records: each term's
value, unit, tau range and interval by its stated rule, the Gauss-Markov and filter terms, the user's tau range,
the misfit rule's widening and withholding, spectral lines taken out or left in."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from _exact import (
    EXACT_FS,
    EXACT_N,
    _brackets_root,
    _exact_curve,
    _gls_se,
    _outside_band,
)
from imuavar import allan_variance
from imuavar.fit._auto import fit_real
from imuavar.fit._window import choose_window
from imuavar.model import avar_model
from imuavar.sensor_effects import SensorEffects
from imuavar.simulate import NoiseModel

FS = 100.0
# the sensor of test_tau_window.py
BASE = NoiseModel(N=0.035, B=35.0 / 3600.0, K=1e-3)


def test_auto_fit_of_an_exact_curve_reports_each_term_by_its_stated_rules():
    """On the exact AVAR of N, B and K the automatic fit keeps every point and recovers the truth; each kept
    term's interval is the set of squared values x with |c - x| <= se(x) (se of the GLS fit with the
    estimators' covariance at x), its tau range is where it makes up 20 % of the model; the terms the data do
    not support are dropped with [0, the 68 % upper bound x = se(x)]; each unit is the documented one."""
    from imuavar.model import avar_model

    truth = {"N": 7e-3, "B": 4e-3, "K": 3e-4}
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, **truth))
    real = fit_real(res, None, "deg/s")
    fit = real.fit
    tau = res.tau
    units = {"Q": "deg/s*s", "N": "deg/s/sqrt(Hz)", "B": "deg/s", "K": "deg/s/sqrt(s)", "R": "deg/s/s"}
    assert [t.name for t in fit.term_list] == list(units)
    assert {t.name: t.unit for t in fit.term_list} == units
    total = avar_model(tau, fs=EXACT_FS, **truth)
    names = list(truth)
    for name, value in truth.items():
        term = fit.terms[name]
        assert term.value == pytest.approx(value, rel=1e-9) and term.note == ""
        share = avar_model(tau, fs=EXACT_FS, **{name: value}) / total
        assert term.tau_range == (tau[share >= 0.2].min(), tau[share >= 0.2].max())
        c = value**2

        def se(x, name=name):
            return _gls_se(res, names, {**truth, name: math.sqrt(x)}, name)

        assert _brackets_root(lambda x, se=se, c=c: x - c - se(x), term.high**2)
        assert _brackets_root(lambda x, se=se, c=c: -(c - x - se(x)), term.low**2)
    for name in ("Q", "R"):
        term = fit.terms[name]
        assert math.isnan(term.value) and term.low == 0.0 and math.isnan(term.tau_range[0])
        assert term.note == "dropped: the best non-negative fit puts it at 0; [low, high] = [0, its 68 % upper bound]"
        trial = [*names, name]
        assert _brackets_root(lambda x, name=name, trial=trial: x - _gls_se(res, trial, {**truth, name: math.sqrt(x)},
                                                                            name), term.high**2)
    assert (fit.method, fit.unit, fit.active, fit.covariance, fit.estimator, fit.sampling) == (
        "wls", "deg/s", ("N", "B", "K"), "model", "overlapping", "point")
    assert (fit.dof, fit.fs, fit.n_samples) == (tau.size - 3, EXACT_FS, EXACT_N)
    np.testing.assert_array_equal(fit.tau, tau)
    np.testing.assert_allclose(fit.model_avar, res.avar, rtol=1e-9)
    cov = np.array([[_gls_se(res, names, truth, a) for a in names]])
    np.testing.assert_allclose(np.sqrt(np.diag(fit.coef_cov)), cov[0], rtol=1e-6)
    window = fit.window
    assert (window.chosen, window.left_out, window.modelled, window.misfit, window.outside_band) == (
        "auto", (), (), False, False)
    assert (window.tau_min, window.tau_max, window.intervals, window.findings) == (tau[0], tau[-1], "as fitted", ())
    assert window.birge == pytest.approx(math.sqrt(fit.chi2 / fit.dof), rel=1e-12) and window.filter_c == 0.0
    assert real.findings == () and not real.window.gauss_markov and fit.notes == ()  # its messages: findings
    # without samples no filter signature is looked for and no spectral feature found
    assert real.signature.filtered is False and math.isnan(real.signature.lag1)
    assert math.isnan(real.signature.standard_error) and real.features.features == ()
    assert (real.features.fs, real.features.n_samples) == (EXACT_FS, EXACT_N)
    assert math.isnan(real.features.false_alarm)
    assert (window.feature_avar, window.feature_freqs, window.feature_power) == ((), (), ())
    # the curve has no hump: the screened likelihood-ratio statistic is the chi2 drop of nothing
    assert abs(real.window.gm_delta_chi2) < 1e-9


def test_auto_fit_terms_not_fitted_and_terms_too_small_to_read():
    """Terms left out of ``terms`` are "not fitted" (NaN, in their unit); a kept term that makes up less than
    20 % of the model everywhere has no tau range, and one within 2 standard errors of 0 says by how many."""
    from imuavar.model import avar_model

    truth = {"N": 7e-3, "K": 2e-6}
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, **truth))
    fit = fit_real(res, None, None, terms=("N", "K")).fit
    for name, unit in (("Q", "u*s"), ("B", "u"), ("R", "u/s")):
        term = fit.terms[name]
        assert (term.unit, term.note) == (unit, "not fitted")
        assert all(math.isnan(v) for v in (term.value, term.low, term.high, *term.tau_range))
    k = fit.terms["K"]
    assert k.value == pytest.approx(truth["K"], rel=1e-6) and k.unit == "u/sqrt(s)"
    share = avar_model(res.tau, fs=EXACT_FS, K=truth["K"]) / res.avar
    assert share.max() < 0.2 and math.isnan(k.tau_range[0]) and math.isnan(k.tau_range[1])
    z = truth["K"] ** 2 / _gls_se(res, ["N", "K"], truth, "K")
    assert z < 2.0
    assert k.z == pytest.approx(z, rel=1e-6) and not k.resolved and fit.terms["N"].resolved
    assert k.note == f"contributes < 20 % of the AVAR at every tau; not resolved: {z:.2f} standard errors from 0 (< 2)"


def test_auto_fit_gauss_markov_term_by_the_likelihood_ratio_test_or_asked_for():
    """A Gauss-Markov hump on an exact N + K curve: the likelihood-ratio test adds the term (its statistic is
    the drop in chi2 from the fit without it, above the 1 % quantile of chi2(2)); its sigma and correlation
    time are the truth to the optimiser's 1e-4 in ln T. Asked for on a curve without a hump, it is dropped."""
    from imuavar._distributions import chi2_isf
    from imuavar.model import avar_model

    truth = {"N": 7e-3, "K": 3e-4, "gm_sigma": 0.004, "gm_tau": 20.0}
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, **truth))
    real = fit_real(res, None, "deg/s")
    without = fit_real(res, None, "deg/s", gauss_markov=False)
    fit, window = real.fit, real.window
    assert window.gauss_markov and not without.window.gauss_markov and window.first == without.window.first == 0
    assert ("note", "no Gauss-Markov term, as asked for (--gauss-markov off)") in without.findings
    assert window.gm_delta_chi2 == pytest.approx(without.fit.chi2 - fit.chi2, rel=1e-6)
    assert window.gm_delta_chi2 > chi2_isf(0.01, 2)
    assert real.findings == (("note", "a first-order Gauss-Markov term added (likelihood-ratio test: chi2 lower "
                                      f"by {window.gm_delta_chi2:.1f})"),)
    assert fit.window.modelled == ("a first-order Gauss-Markov term",) and fit.active == ("N", "K", "GM")
    assert fit.window.findings == real.findings
    # the parameters: N, K, GM_sigma, its correlation time, and the filter term where the fit keeps it
    assert fit.dof == window.dof == res.tau.size - 4 - (fit.window.filter_c > 0)
    # exact: every window start gives the same N, with the Gauss-Markov term in both nested fits
    assert window.stability_moves == 0 and window.stability_stat < 1e-6
    sigma, t_c = fit.terms["GM_sigma"], fit.terms["GM_tau"]
    assert (sigma.unit, t_c.unit) == ("deg/s", "s") and [t.name for t in fit.term_list][-2:] == ["GM_sigma", "GM_tau"]
    assert t_c.value == pytest.approx(truth["gm_tau"], rel=2e-4) and t_c.low < t_c.value < t_c.high
    assert sigma.value == pytest.approx(truth["gm_sigma"], rel=2e-4) and sigma.low < sigma.value < sigma.high
    share = avar_model(res.tau, gm_sigma=truth["gm_sigma"], gm_tau=truth["gm_tau"]) / res.avar
    assert sigma.tau_range == t_c.tau_range == (res.tau[share >= 0.2].min(), res.tau[share >= 0.2].max())
    assert t_c.note == "interval where the profiled chi**2 rises by 1; the other intervals carry its error"
    assert fit.N == pytest.approx(truth["N"], rel=1e-6) and fit.K == pytest.approx(truth["K"], rel=1e-4)
    for name in ("Q", "B", "R"):  # dropped beside the Gauss-Markov term: bounded at its correlation time
        term = fit.terms[name]
        assert term.note.startswith("dropped: the best non-negative fit puts it at 0") and 0 < term.high < math.inf
    # the stability step with the term: the third point 0.75 % low moves the start by two, and the window's
    # chi2 is that of the fit with the term from there
    from dataclasses import replace

    low = res.avar.copy()
    low[2] *= 1 - 0.0075
    moved = fit_real(replace(res, avar=low), None, None)
    assert (moved.window.first, moved.window.stability_moves, moved.window.gauss_markov) == (2, 2, True)
    assert moved.window.chi2 == pytest.approx(moved.fit.chi2, rel=1e-6)
    # asked for, the term is in the model the leave-out test judges: N + a hump is described from the first point,
    # while N + K alone leaves the hump's rise out (and the window is then too short to test for the hump)
    hump = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, gm_sigma=0.02, gm_tau=5.0))
    assert fit_real(hump, None, None, terms=("N", "K"), gauss_markov=True).window.first == 0
    assert fit_real(hump, None, None, terms=("N", "K")).window.first > 0
    # asked for where there is no hump: the non-negative fit puts it at 0; without a correlation time there
    # is no upper bound for its sigma
    plain = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, K=3e-4))
    forced = fit_real(plain, None, "deg/s", terms=("N", "K"), gauss_markov=True)
    assert forced.findings == (("note", "a first-order Gauss-Markov term fitted, as asked for (--gauss-markov on)"),)
    sigma, t_c = forced.fit.terms["GM_sigma"], forced.fit.terms["GM_tau"]
    why = ("dropped: the best non-negative fit puts it at 0; [low, high] = [0, no upper bound: no correlation "
           "time to bound it at]")
    assert (sigma.unit, sigma.low, sigma.note, t_c.unit, t_c.note) == ("deg/s", 0.0, why, "s", why)
    assert all(math.isnan(v) for v in (*sigma.tau_range, *t_c.tau_range))
    assert all(math.isnan(v) for v in (sigma.value, sigma.high, t_c.value, t_c.low, t_c.high))
    assert forced.fit.active == ("N", "K") and forced.fit.N == pytest.approx(7e-3, rel=1e-9)


@pytest.mark.parametrize("share", [0.09, 1e-7])
def test_auto_fit_filter_term_reported_only_when_resolved(share):
    """An exact N + K curve with a negative 1/tau**2 term -3 F**2 / tau**2 that lowers the first point by
    `share`: F**2 is fitted (`FitWindow.filter_c`, whether resolved or not); the finding names the share at the
    window's first tau, and only a filter term 2 standard errors from 0 is reported as modelled."""
    from imuavar.model import avar_model

    def white(tau):
        return avar_model(tau, fs=EXACT_FS, N=7e-3, K=3e-4)

    tau0 = EXACT_FS**-1
    f2 = share * float(white(tau0)) * tau0**2 / 3.0
    res = _exact_curve(lambda tau: white(tau) - 3.0 * f2 / tau**2)
    real = fit_real(res, None, None)
    fit = real.fit
    assert fit.active == ("N", "K") and fit.window.filter_c == pytest.approx(f2, rel=1e-6)
    if share > 0.01:
        assert fit.window.modelled == ("a low-pass filter's negative 1/tau**2 term",)
        assert real.findings == (("note", "the curve's 1/tau**2 term is negative (a low-pass filter's signature, "
                                          f"modelled): at tau = {tau0:.3g} s the AVAR is {share:.1%} below the "
                                          "white-noise line"),)
    else:
        assert fit.window.modelled == () and real.findings == ()


def test_auto_fit_in_the_users_tau_range():
    """``tau_range`` is inclusive at both ends; the points outside it are named with their tau range and
    count; a range holding no tau is refused."""
    from imuavar.model import avar_model

    truth = {"N": 7e-3, "B": 4e-3, "K": 3e-4}
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, **truth))
    tau = res.tau
    real = fit_real(res, None, None, tau_range=(tau[2], tau[-3]))
    window, fit = real.window, real.fit
    assert (window.first, window.last, window.tau_min, window.tau_max) == (2, tau.size - 3, tau[2], tau[-3])
    assert math.isnan(window.penalty) and np.isnan(window.score).all() and not window.gauss_markov
    assert window.chi2 == pytest.approx(fit.chi2, abs=1e-12) and window.dof == fit.dof == tau.size - 4 - 3
    np.testing.assert_array_equal(fit.tau, tau[2:-2])
    assert fit.window.chosen == "tau_range" and real.findings == ()
    assert fit.window.left_out == (
        f"tau {tau[0]:.3g}-{tau[1]:.3g} s (2 points): below tau_range (the user's --tau-min)",
        f"tau {tau[-2]:.4g}-{tau[-1]:.4g} s (2 points): above tau_range (the user's --tau-max)")
    for name, value in truth.items():
        assert getattr(fit, name) == pytest.approx(value, rel=1e-9)
    one = fit_real(res, None, None, tau_range=(tau[1], tau[-2])).fit.window
    assert one.left_out == (f"tau {tau[0]:.3g}-{tau[0]:.3g} s (1 points): below tau_range (the user's --tau-min)",
                            f"tau {tau[-1]:.4g}-{tau[-1]:.4g} s (1 points): above tau_range (the user's --tau-max)")
    # the Gauss-Markov term asked for is fitted in the user's range too
    assert fit_real(res, None, None, tau_range=(tau[2], tau[-3]), gauss_markov=True).window.gauss_markov
    with pytest.raises(ValueError, match=re.escape(f"tau_range (100000.0, 1000000.0) s contains none of the "
                                                   f"curve's tau ({tau[0]:g}..{tau[-1]:g} s)")):
        fit_real(res, None, None, tau_range=(1e5, 1e6))


def test_auto_fit_misfit_widens_or_withholds_the_intervals():
    """A misfit by the chi-squared test alone widens each 68 % interval about its value by the Birge ratio
    (the lower end kept >= 0); a model outside the data's band withholds them (NaN, and a note); terms
    without a value are left as they are."""
    from dataclasses import replace

    from imuavar.fit._auto import _final_fit
    from imuavar.fit._window import make_curve

    base = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, B=4e-3, K=3e-4))
    for point, factor, outside in ((5, 1.03, False), (0, 1.05, True)):
        avar = base.avar.copy()
        avar[point] *= factor
        res = replace(base, avar=avar)
        real = fit_real(res, None, None, tau_range=(0.0, math.inf))
        report = real.misfit
        assert report.misfit and report.outside_band == outside
        last = res.tau.size - 1
        plain, *_ = _final_fit(make_curve(res, avar), 0, last, False, None, res.method)
        for got, fitted in zip(real.fit.term_list, plain.term_list, strict=True):
            if not math.isfinite(fitted.value):
                assert got == fitted
            elif outside:
                note = "; ".join(x for x in (fitted.note, "MISFIT: the model leaves the data's band; not a result")
                                 if x)
                assert math.isnan(got.low) and math.isnan(got.high) and got.note == note
                assert got.value == fitted.value
            else:
                f = report.birge
                assert got.low == pytest.approx(max(fitted.value - f * (fitted.value - fitted.low), 0.0), rel=1e-12)
                assert got.high == pytest.approx(fitted.value + f * (fitted.high - fitted.value), rel=1e-12)
        if outside:
            message = (f"MISFIT: {report.describe()}; the fitted values are not a result and their intervals are "
                       "withheld")
            assert real.fit.window.intervals == "withheld"
        else:
            assert report.birge > 1.0
            message = (f"MISFIT: {report.describe()}; the 68 % intervals are widened by the Birge ratio "
                       f"{report.birge:.2f}")
            assert real.fit.window.intervals == f"widened by the Birge ratio {report.birge:.3g}"
        assert real.findings[-1] == ("warning", message)
        assert report.outside == _outside_band(res, real)
        assert (real.fit.window.misfit, real.fit.window.outside_band) == (True, outside)
        assert real.fit.window.outside_tau == report.outside and real.fit.window.p_value == report.p_value
        # the user's window is judged with the model fitted in it (no Gauss-Markov term unless asked for)
        assert (real.window.chi2, real.window.dof) == (pytest.approx(real.fit.chi2, rel=1e-6), real.fit.dof)


def test_auto_fit_band_ignores_an_imprecise_long_tau_point():
    """The last point but one (a few EDF) four times the model lies outside its 99 % band, but points below 30
    EDF are left to the chi-squared test: it is not reported outside."""
    from dataclasses import replace

    base = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, B=4e-3, K=3e-4))
    avar = base.avar.copy()
    avar[-2] *= 4.0
    res = replace(base, avar=avar)
    real = fit_real(res, None, None, tau_range=(0.0, math.inf))
    assert real.misfit.outside == _outside_band(res, real) == ()
    assert _outside_band(res, real, min_edf=0.0) == (float(res.tau[-2]),)


@pytest.mark.parametrize("amplitude", [0.05, 3.0])
def test_auto_fit_takes_spectral_lines_out_or_leaves_them_in(amplitude):
    """A 0.56 Hz line in white noise + B + K (2**16 samples): found in the periodogram, its AVAR is taken out
    of the curve before the fit and carried in the window (the fit's curve is the measured one less it); the
    stability test only tests where the line is under 1 % of the curve. A line so strong that taking it out
    would leave less than 5 % of the curve somewhere is left in, with a note; such a line also correlates the
    samples, which the reason for leaving out points names."""
    from imuavar.accuracy import noise_id
    from imuavar.sensor_effects import Sinusoid
    from imuavar.signatures import filter_signature, spectral_features

    y = SensorEffects(BASE, lines=(Sinusoid(0.56, amplitude),)).simulate(2**16, FS, 5).y
    res = allan_variance(y, FS, "octave")
    tau = res.tau
    real = fit_real(res, y, None)
    fit, window = real.fit, real.window
    keep = slice(window.first, window.last + 1)
    found = spectral_features(y, FS, min_share=0.01, tau=tau, avar=res.avar)
    assert found.features
    assert real.signature == filter_signature(y)
    if amplitude < 1:
        assert real.features.features == found.features
        f_avar = found.avar(tau)
        np.testing.assert_array_equal(real.feature_avar, f_avar)
        np.testing.assert_allclose(fit.avar, res.avar[keep] - f_avar[keep], rtol=1e-12)
        assert fit.window.feature_avar == tuple(f_avar[keep])
        assert fit.window.feature_freqs == tuple(found.freqs) and fit.window.feature_power == tuple(found.excess)
        assert real.misfit.outside == _outside_band(res, real)
        share = f_avar / res.avar
        k = int(np.argmax(share))
        assert real.findings[0] == ("note", f"spectral lines/narrow humps at {found.describe()} modelled from the "
                                            f"periodogram (up to {share[k]:.0%} of the AVAR, at tau = {tau[k]:.3g} "
                                            "s) and taken out of the curve before the fit")
        assert fit.window.modelled[0] == (f"spectral lines/narrow humps at {found.describe()} (their AVAR from the "
                                          "periodogram, taken out of the curve)")
        alpha = np.asarray(noise_id(y, res.m, FS).alpha)
        # the user's range with samples: the noise types from the samples are cut to it
        cut = fit_real(res, y, None, tau_range=(tau[0], tau[-3]))
        assert (cut.window.first, cut.window.last) == (0, tau.size - 3)
        again = choose_window(res, res.avar - f_avar, alpha_data=alpha, stabilise=f_avar < 0.01 * res.avar)
        assert (again.first, again.stability_moves, again.chi2) == (window.first, window.stability_moves, window.chi2)
    else:
        assert np.any(res.avar - found.avar(tau) <= 0.05 * res.avar)
        assert real.features.features == () and not np.any(real.feature_avar)
        np.testing.assert_array_equal(fit.avar, res.avar[keep])
        assert (fit.window.feature_avar, fit.window.feature_freqs, fit.window.feature_power) == ((), (), ())
        assert real.findings[0] == ("note", f"spectral features at {found.describe()} left in the curve: taking them "
                                            "out would leave less than 5 % of it at some tau")
        assert real.signature.filtered and window.first > 0
        assert real.findings[1] == ("note", f"fitted tau {window.tau_min:.3g}-{window.tau_max:.4g} s; the "
                                            f"{window.first} shortest taus ({tau[0]:.3g}-{tau[window.first - 1]:.3g}"
                                            " s) left out: the model cannot describe them (leave-out test, chi2 "
                                            f"drop per point > {window.penalty:.1f}); {real.signature.describe()}")


@pytest.mark.parametrize(("sigma", "gm_tau", "unbounded"), [(0.003, 0.3, ""), (0.001, 0.3, "lower and upper sides"),
                                                        (0.01, 1200.0, "upper side"), (0.00155, 0.1, "lower side")])
def test_auto_fit_gauss_markov_time_interval_bounded_or_not(sigma, gm_tau, unbounded):
    """The correlation time's interval is where the profiled chi2 rises by 1; where it never does between a
    twentieth of the first tau and 20 times the last (a weak term; a correlation time near the longest tau on
    its upper side; on its lower side a term a little too weak at the shortest correlation time profiled, 10
    tau_min, whose interval closes from sigma = 0.0016 on) the note says on which side, and the interval is
    open there (0 or inf)."""
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, K=3e-4, gm_sigma=sigma, gm_tau=gm_tau))
    t_c = fit_real(res, None, None, terms=("N", "K"), gauss_markov=True).fit.terms["GM_tau"]
    assert t_c.value == pytest.approx(gm_tau, rel=2e-4)
    base = "interval where the profiled chi**2 rises by 1; the other intervals carry its error"
    assert t_c.note == (base + f"; it never does on the {unbounded}: unbounded there" if unbounded else base)
    assert (t_c.low == 0.0) == ("lower" in unbounded) and (t_c.high == math.inf) == ("upper" in unbounded)
    assert 0.0 <= t_c.low < gm_tau < t_c.high


def test_auto_fit_leaves_in_a_line_under_one_percent_of_the_curve():
    """A 20 Hz line of amplitude 0.03 in white noise + B + K (2**16 samples) stands out of the periodogram, but
    its AVAR stays under 1 % of the curve at every tau: it is not taken out of the curve."""
    from imuavar.sensor_effects import Sinusoid
    from imuavar.signatures import spectral_features

    y = SensorEffects(BASE, lines=(Sinusoid(20.0, 0.03),)).simulate(2**16, FS, 5).y
    res = allan_variance(y, FS, "octave")
    found = spectral_features(y, FS)
    assert found.features and np.max(found.avar(res.tau) / res.avar) < 0.01
    real = fit_real(res, y, None)
    assert real.features.features == () and not np.any(real.feature_avar)
    assert real.fit.window.feature_freqs == () and not any("spectral" in msg for _, msg in real.findings)


def test_auto_fit_does_not_move_the_start_past_a_point_the_features_shape(monkeypatch):
    """The stability step's curve of test_window_rule.py (exact N + B + K, the third point 0.75 % low: the start
    moves two points later) with a line at the Nyquist frequency taken out of it: the line's AVAR is 2 % of the
    curve at the first tau and 0 at every longer one (a mean over an even number of samples of an alternating
    sequence). A point where the features taken out make up 1 % or more carries their subtraction's error, so
    the start is not moved past it: it stays at the first point, whose pair's excess over sampling still widens
    N's interval. (The features are given, as `spectral_features` would report such a line.)"""
    from dataclasses import replace

    from imuavar.fit import _auto
    from imuavar.model import avar_from_line_spectrum
    from imuavar.signatures import SpectralFeature, SpectralFeatures

    truth = NoiseModel(N=7e-3, B=4e-3, K=3e-4)
    base = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=truth.N, B=truth.B, K=truth.K))
    avar = base.avar.copy()
    avar[2] *= 1 - 0.0075
    alpha = truth.dominant_alpha(base.tau, EXACT_FS)
    assert choose_window(replace(base, avar=avar), avar, alpha_data=alpha).stability_moves == 2
    nyquist, power = EXACT_FS / 2, 5e-5
    line = avar_from_line_spectrum(base.tau, EXACT_FS, np.array([nyquist]), np.array([power]))
    feats = SpectralFeatures(features=(SpectralFeature(nyquist, nyquist, nyquist, power, 10.0),),
                             freqs=np.array([nyquist]), excess=np.array([power]), fs=EXACT_FS, n_samples=EXACT_N,
                             false_alarm=0.01)
    measured = avar + line
    assert 0.01 <= line[0] / measured[0] < 0.03 and not np.any(line[1:])
    monkeypatch.setattr(_auto, "spectral_features", lambda *args, **kwargs: feats)
    y = np.random.default_rng(0).standard_normal(4096)  # read for the filter signature only
    real = fit_real(replace(base, avar=measured), y, None, alpha_data=alpha)
    np.testing.assert_array_equal(real.feature_avar, line)
    assert (real.window.first, real.window.stability_moves) == (0, 0)
    assert real.window.start_bias_var > 0 and real.fit.window.start_factor > 1
    assert not any("stability test" in msg for _, msg in real.findings)


def _gauss_newton_se(res, coefs: dict, k: int, free_tau: bool) -> float:
    """Standard error of the k-th squared coefficient of (N, K, GM) in the GLS fit with the estimators'
    covariance at ``coefs``: (J' C**-1 J)**-1, J the term columns and, with ``free_tau``, the model's derivative
    in log gm_tau (central difference)."""
    from imuavar.fit import avar_covariance
    from imuavar.model import term_basis

    jac = term_basis(res.tau, ["N", "K", "GM"], coefs["gm_tau"], res.fs)
    if free_tau:
        h = 1e-4
        gm = [avar_model(res.tau, fs=res.fs, gm_sigma=coefs["gm_sigma"], gm_tau=coefs["gm_tau"] * math.exp(s * h))
              for s in (1, -1)]
        jac = np.column_stack([jac, (gm[0] - gm[1]) / (2.0 * h)])
    cov = avar_covariance(res.m, res.n_samples, res.fs, **coefs)
    return math.sqrt(np.linalg.inv(jac.T @ np.linalg.solve(cov, jac))[k, k])


def test_the_intervals_carry_the_profiled_correlation_times_error():
    # The correlation time is profiled from the same curve, so each squared coefficient's standard error is the
    # Gauss-Newton one over all parameters, log gm_tau included (not the one at the profiled time held fixed):
    # each end x of a 68 % interval solves |x - c| = se(x), se from the covariance at x. On this curve holding
    # the time fixed gives K's se 9-11 % and GM_sigma's 31-32 % smaller: the ends would miss by that much.
    # gm_tau on the weights' grid of correlation times (16 per decade), so the fit's covariance is at it exactly.
    truth = {"N": 7e-3, "K": 3e-4, "gm_sigma": 0.004, "gm_tau": 10 ** (21 / 16)}
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, **truth))
    fit = fit_real(res, None, None, terms=("N", "K"), gauss_markov=True).fit
    assert fit.active == ("N", "K", "GM") and fit.window.filter_c == 0.0
    for name, key, k in (("N", "N", 0), ("K", "K", 1), ("GM_sigma", "gm_sigma", 2)):
        term = fit.terms[name]
        for end in (term.low, term.high):
            se = _gauss_newton_se(res, {**truth, key: end}, k, free_tau=True)
            assert abs(end**2 - term.value**2) == pytest.approx(se, rel=1e-3), (name, end)
    # the test can tell: with the time held fixed the se at K's upper end is 11 % smaller (its end 1.12 se out)
    se_fixed = _gauss_newton_se(res, {**truth, "K": fit.terms["K"].high}, 1, free_tau=False)
    assert (fit.terms["K"].high ** 2 - fit.K**2) / se_fixed > 1.05


def test_a_misfit_a_gauss_markov_term_would_fix_says_so_and_the_flag_fits_it():
    """White noise and a strong Gauss-Markov hump (sigma 0.02 deg/s, 5 s; 1,000 s at 100 Hz): on this record
    the generalised chi2 of the five-term fit passes (43.5 for 39 degrees of freedom, the hump's taus strongly
    correlated) and the likelihood-ratio statistic is 0.4, but that model leaves the data's 99 % band. The
    misfit warning says that the model with the term holds and names the flag; asked for, the term is fitted
    and the fit holds."""
    from imuavar.sensor_effects import SensorEffects
    from imuavar.simulate import NoiseModel

    fs = 100.0
    y = SensorEffects(NoiseModel(N=0.01, gm_sigma=0.02, gm_tau=5.0)).simulate(100_000, fs, 1).y
    res = allan_variance(y, fs, "log")
    auto = fit_real(res, y, "deg/s")
    forced = fit_real(res, y, "deg/s", gauss_markov=True)
    assert auto.misfit.outside_band and not auto.window.gauss_markov and auto.window.gm_delta_chi2 < 9.21
    t_c = forced.fit.terms["GM_tau"]
    misfit = [m for level, m in auto.findings if level == "warning"]
    assert len(misfit) == 1 and misfit[0].endswith(
        f"withheld; with a first-order Gauss-Markov term (correlation time {t_c.value:.3g} s) the model holds: "
        "if the sensor has such a hump, --gauss-markov on fits it (the term moves the other values; about 1 record "
        "in 100 without a hump leaves the band too)")
    assert not forced.misfit.misfit and forced.window.gauss_markov
    sigma = forced.fit.terms["GM_sigma"]
    # the truth within 3 of the intervals' half-widths (68 % intervals, one realisation)
    assert abs(t_c.value - 5.0) < 3 * (t_c.high - t_c.low) / 2
    assert abs(sigma.value - 0.02) < 3 * (sigma.high - sigma.low) / 2
    # forced out, the test is not run and nothing is suggested
    off = fit_real(res, y, "deg/s", gauss_markov=False)
    assert off.misfit.outside_band and not any("--gauss-markov on" in m for _, m in off.findings)
