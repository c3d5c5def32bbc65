"""The tau window and misfit rule, and the robust slope read-off, on curves with known truth."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from imuavar import allan_variance
from imuavar import fit as _fit
from imuavar.accuracy import edf_greenhall
from imuavar.avar import AllanResult
from imuavar.fit._auto import fit_real
from imuavar.fit._readoff import contradictions, curve_minimum, robust_slopes
from imuavar.fit._slopes import _fit_slopes
from imuavar.fit._window import choose_window, misfit_report
from imuavar.model import avar_model
from imuavar.sensor_effects import DecimationFilter, Resonance, SensorEffects
from imuavar.simulate import NoiseModel

FS = 100.0
N_SAMPLES = 60_000
BASE = NoiseModel(N=0.035, B=35.0 / 3600.0, K=1e-3)


@pytest.mark.parametrize("seed", range(3))
def test_window_keeps_a_curve_the_model_describes(seed):
    y = BASE.simulate(N_SAMPLES, FS, seed)
    res = allan_variance(y, FS, "octave")
    window = choose_window(res, res.avar)
    # leaving out points costs c = 11 each: a curve the model describes keeps them (probability ~0.95 each)
    assert window.first <= 1
    assert window.last == res.tau.size - 1


@pytest.mark.parametrize("taps", [8, 16])
def test_filter_modelled_or_left_out_and_n_recovered(taps):
    """Bartlett 2x8 taps at 8x correlates one lag: the 1/tau**2 filter term describes every m. 2x16 taps
    correlate three lags (0.72, 0.25, 0.03): m = 1 is beyond any few-term model and is left out."""
    sensor = SensorEffects(BASE, DecimationFilter.bartlett(taps, 8))
    y = sensor.simulate(N_SAMPLES, FS, 1).y
    res = allan_variance(y, FS, "octave")
    full = _fit.fit_noise(res, tau_range=None)  # the whole curve, five terms
    auto = fit_real(res, y, None)
    truth = sensor.white_noise(FS)
    assert auto.signature.filtered
    # the full-range GLS fit is pulled by the filtered points; the windowed one is right to its precision
    # (N's relative standard error here is about 0.5 %)
    assert not abs(full.N / truth - 1) < 0.03  # NaN (N dropped) or biased
    assert abs(auto.fit.N / truth - 1) < 0.015
    assert any("low-pass filter's signature" in msg for _, msg in auto.findings)
    if taps == 16:
        assert auto.window.first >= 1
        assert any("left out" in msg for _, msg in auto.findings)


def test_misfit_rule():
    tau = np.geomspace(0.1, 100, 10)
    data = 1.0 / tau
    low, high = 0.9 * data, 1.1 * data
    inside = misfit_report(9.0, 8, tau, data, low, high)
    assert not inside.misfit and inside.birge == pytest.approx(math.sqrt(9 / 8))
    one_out = data.copy()
    one_out[4] *= 1.5
    assert not misfit_report(9.0, 8, tau, one_out, low, high).misfit
    run_out = data.copy()
    run_out[4:6] *= 1.5
    report = misfit_report(9.0, 8, tau, run_out, low, high)
    assert report.misfit and report.outside_band and len(report.outside) == 2
    failed = misfit_report(60.0, 8, tau, data, low, high)
    assert failed.misfit and not failed.outside_band and failed.p_value < 1e-3


def _hump_curve():
    """A log-log ADEV made of straight pieces, as a real curve with a hump: white noise (slope -1/2, 4
    segments), a hump's top (flat, 4), its falling side (-1/2, 8 segments: the trap of issue 11), the
    bias-instability floor (flat, 2) and a rate random walk (+1/2, 5). Returns tau, avar, N and the floor's B."""
    slopes = [-0.5] * 4 + [0.0] * 4 + [-0.5] * 8 + [0.0] * 2 + [0.5] * 5
    log_tau = np.log(0.01) + np.arange(len(slopes) + 1) * math.log(2.0)
    log_adev = np.concatenate(([math.log(0.35)], math.log(0.35) + np.cumsum(np.array(slopes) * math.log(2.0))))
    tau, avar = np.exp(log_tau), np.exp(2 * log_adev)
    n = 0.35 * math.sqrt(0.01)
    return tau, avar, n, math.exp(log_adev[17]) / _fit.BI_FACTOR


def test_robust_readoff_reads_n_at_short_tau():
    tau, avar, n, _ = _hump_curve()
    edf = np.full(tau.size, 1e4)
    terms, _ = robust_slopes(tau, avar, edf, None, 0.125, ["N"], _fit.Term)
    assert terms[0].value == pytest.approx(n, rel=1e-9)
    assert terms[0].tau_range == (tau[0], tau[4])
    # the "slopes" method reads it so; the longest -1/2 run (the hump's falling side) would give N 4x too high
    method, _ = _fit_slopes(tau, avar, edf, None, 0.125, ["N"])
    assert method[0].value == pytest.approx(n, rel=1e-9)
    longest = np.arange(8, 17)  # the falling side's 8 segments
    assert np.exp(np.mean(0.5 * np.log(avar[longest]) + 0.5 * np.log(tau[longest]))) > 3 * n


def test_robust_readoff_b_from_the_minimum_not_a_hump_top():
    tau, avar, _, b_floor = _hump_curve()
    edf = np.full(tau.size, 1e4)
    terms, _ = robust_slopes(tau, avar, edf, None, 0.125, ["B", "K"], _fit.Term)
    assert terms[0].value == pytest.approx(b_floor, rel=1e-9)
    assert terms[1].tau_range[0] >= tau[18]
    method, _ = _fit_slopes(tau, avar, edf, None, 0.125, ["B"])
    assert method[0].value == pytest.approx(b_floor, rel=1e-9)
    assert math.sqrt(avar[4:9].min()) / _fit.BI_FACTOR > 3 * b_floor  # the hump's top, the first flat run


def test_minimum_ignores_points_with_few_degrees_of_freedom():
    avar = np.array([4.0, 2.0, 1.0, 1.5, 0.1])
    assert curve_minimum(avar, np.array([100, 100, 100, 50, 2.0])) == 2


def test_contradictions():
    assert contradictions({"N": 1.0, "B": 1.0}, {"N": 1.9, "B": 2.1}) == ["B"]
    assert contradictions({"N": math.nan}, {"N": 1.0}) == []


def test_forced_window_over_a_broad_resonance_is_a_misfit():
    """tau_range overrides the window; a model that cannot describe the curve there is flagged, and its
    intervals are not presented as if it held."""
    sensor = SensorEffects(BASE, resonances=(Resonance(20.0, 0.8 * BASE.N * math.sqrt(FS), q=3.0),))
    y = sensor.simulate(N_SAMPLES, FS, 2).y
    res = allan_variance(y, FS, "octave")
    forced = fit_real(res, y, None, tau_range=(0.0, math.inf))
    assert forced.window.first == 0
    assert forced.misfit.misfit
    assert any(level == "warning" and "MISFIT" in msg for level, msg in forced.findings)
    n = forced.fit.terms["N"]
    assert math.isnan(n.low) or (n.high - n.low) > 0
    auto = fit_real(res, y, None)
    assert auto.window.first > 0
    assert abs(auto.fit.N / sensor.white_noise(FS) - 1) < 0.05


def _pieces(slopes, tau0=0.01, adev0=0.35):
    """A log-log ADEV of straight segments of the given slopes on an octave grid from tau0: tau, avar."""
    log_tau = np.log(tau0) + np.arange(len(slopes) + 1) * math.log(2.0)
    log_adev = math.log(adev0) + np.concatenate(([0.0], np.cumsum(np.array(slopes) * math.log(2.0))))
    return np.exp(log_tau), np.exp(2 * log_adev)


def _line_value(tau, avar, pts, slope, at):
    """A line of `slope` through the log-log points `pts` (least squares), read at tau = `at`."""
    return math.exp(np.mean(0.5 * np.log(avar[pts]) - slope * np.log(tau[pts])) + slope * math.log(at))


def test_loglog_slope_range_is_inclusive_and_needs_two_points():
    from imuavar.fit import loglog_slope

    tau, avar = _pieces([-1.0] * 3 + [0.5] * 3)
    adev = np.sqrt(avar)
    assert loglog_slope(tau, adev, tau_max=tau[3]) == pytest.approx(-1.0, abs=1e-12)
    assert loglog_slope(tau, adev, tau_min=tau[3]) == pytest.approx(0.5, abs=1e-12)
    assert loglog_slope(tau, adev, tau[1], tau[3]) == pytest.approx(-1.0, abs=1e-12)
    # both ends inclusive: two points are enough, and both bounds apply together
    assert loglog_slope(tau, adev, tau[2], tau[3]) == pytest.approx(-1.0, abs=1e-12)
    assert loglog_slope(tau, adev, tau[3], tau[4]) == pytest.approx(0.5, abs=1e-12)
    assert loglog_slope(tau, adev, tau[3], tau[6]) == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(ValueError) as err:
        loglog_slope(tau, adev, tau_min=tau[6])
    assert str(err.value) == f"fewer than 2 points with {tau[6]} <= tau <= None s to fit a slope to"


def test_curve_minimum_rules():
    # the lowest turning point among points with >= 8 degrees of freedom (8 included) ...
    assert curve_minimum(np.array([2.0, 1.0, 2.0, 0.5]), np.array([8, 8, 8, 7.9])) == 1
    assert curve_minimum(np.array([4.0, 1.0, 2.0, 0.5, 3.0]), np.full(5, 100.0)) == 3
    # ... else the lowest such point, else the lowest of all
    assert curve_minimum(np.array([4.0, 3.0, 2.0, 1.0]), np.array([100, 100, 100, 2.0])) == 2
    assert curve_minimum(np.array([4.0, 2.0, 1.0, 1.5, 0.1]), np.full(5, 2.0)) == 4
    ok = np.full(5, 100.0)
    # a turning point, not the lowest point: the curve falling again at its last point is not the floor
    assert curve_minimum(np.array([4.0, 1.0, 2.0, 0.5]), ok[:4]) == 1
    # the first and last points are never turning points (they have one neighbour)
    assert curve_minimum(np.array([1.0, 2.0, 1.5, 3.0, 5.0]), ok) == 2
    assert curve_minimum(np.array([0.3, 0.5, 0.8, 0.6, 0.7]), ok) == 3
    # a turning point needs both neighbours precise, and its own two neighbours compared
    assert curve_minimum(np.array([3.0, 0.4, 2.0, 0.5, 0.6]), np.array([2, 100, 100, 100, 100.0])) == 3
    assert curve_minimum(np.array([3.0, 2.0, 0.4, 2.0, 0.3]), np.array([100, 100, 100, 2, 100.0])) == 4
    assert curve_minimum(np.array([1.0, 0.5, 0.8, 0.9, 0.2]), np.array([100, 100, 100, 100, 2.0])) == 1
    # strictly lower than both neighbours: a plateau of equal points is no turning point
    assert curve_minimum(np.array([2.0, 1.0, 1.0, 2.0]), ok[:4]) == 1


def test_readoff_regions_values_and_intervals():
    # Q from a -1 run starting at one of the first three points; N from the earliest -1/2 run of >= 3 segments
    # (the 2-segment run at the start is skipped); B at the turning floor; K the longest +1/2 run after it.
    slopes = [-1.0] * 2 + [-0.5] * 2 + [0.0] * 2 + [-0.5] * 4 + [-0.05, 0.05] + [0.5] * 2 + [1.0] + [0.5] * 3
    tau, avar = _pieces(slopes)
    edf = np.full(tau.size, 200.0)
    terms, notes = robust_slopes(tau, avar, edf, "deg/s", 0.125, ["Q", "N", "B", "K", "R"], _fit.Term)
    q, n, b, k, r = terms
    assert q.value == pytest.approx(_line_value(tau, avar, np.arange(0, 3), -1.0, math.sqrt(3)), rel=1e-12)
    assert q.tau_range == (tau[0], tau[2]) and q.note.startswith("slope -1 region of 3 points before")
    assert n.value == pytest.approx(_line_value(tau, avar, np.arange(6, 11), -0.5, 1.0), rel=1e-12)
    assert n.tau_range == (tau[6], tau[10])
    # the interval exp(+-se), se = sqrt(sum 1 / (2 edf)) / points: 5 points of 200 degrees of freedom
    se = math.sqrt(5 / 400) / 5
    assert (n.low, n.high) == pytest.approx((n.value * math.exp(-se), n.value * math.exp(se)), rel=1e-12)
    i_min = 11  # the floor's turning point
    assert b.value == pytest.approx(math.sqrt(avar[i_min]) / _fit.BI_FACTOR, rel=1e-12)
    assert b.tau_range == (tau[i_min - 1], tau[i_min + 1])
    assert (b.low, b.high) == pytest.approx((b.value * math.exp(-math.sqrt(1 / 400)),
                                             b.value * math.exp(math.sqrt(1 / 400))), rel=1e-12)
    assert b.note == f"curve minimum at tau = {tau[i_min]:.3g} s"
    assert k.tau_range == (tau[15], tau[18]) and r.tau_range == (tau[14], tau[15])
    assert k.value == pytest.approx(_line_value(tau, avar, np.arange(15, 19), 0.5, 3.0), rel=1e-12)
    assert r.value == pytest.approx(_line_value(tau, avar, np.arange(14, 16), 1.0, math.sqrt(2)), rel=1e-12)
    assert notes == [] and [t.unit for t in terms] == ["deg/s*s", "deg/s/sqrt(Hz)", "deg/s", "deg/s/sqrt(s)",
                                                         "deg/s/s"]
    # runs shorter than 3 segments only: the earliest
    tau, avar = _pieces([-0.5] * 2 + [0.0] + [-0.5] * 2 + [0.0] * 2 + [0.5] * 2)
    (n,), _ = robust_slopes(tau, avar, np.full(tau.size, 200.0), None, 0.125, ["N"], _fit.Term)
    assert n.tau_range == (tau[0], tau[2])
    # a run of exactly 3 segments is long enough
    tau, avar = _pieces([-0.5] * 3 + [0.0] + [-0.5] * 4 + [-0.05, 0.05] + [0.5] * 2)
    (n,), _ = robust_slopes(tau, avar, np.full(tau.size, 200.0), None, 0.125, ["N"], _fit.Term)
    assert n.tau_range == (tau[0], tau[3])
    # K from the longest +1/2 run after the minimum, not the later one
    tau, avar = _pieces([-0.5] * 3 + [-0.05, 0.05] + [0.5] * 3 + [1.0] + [0.5] * 2)
    (k,), _ = robust_slopes(tau, avar, np.full(tau.size, 200.0), None, 0.125, ["K"], _fit.Term)
    assert k.tau_range == (tau[5], tau[8])


def test_readoff_b_where_the_curve_turns_or_flattens_at_either_end():
    edf = 200.0
    # a V: no flat neighbour, but the curve turns there (at the second point, and at the last but one)
    for slopes, i_min in (([-0.5] + [0.5] * 4, 1), ([-0.5] * 4 + [0.5], 4)):
        tau, avar = _pieces(slopes)
        (b,), notes = robust_slopes(tau, avar, np.full(tau.size, edf), None, 0.125, ["B"], _fit.Term)
        assert b.value == pytest.approx(math.sqrt(avar[i_min]) / _fit.BI_FACTOR, rel=1e-12) and notes == []
        assert b.tau_range == (tau[i_min - 1], tau[i_min + 1])
    # still falling at the end, but the last segment is flat: the floor is the last point
    tau, avar = _pieces([-0.5] * 4 + [-0.05])
    (b,), _ = robust_slopes(tau, avar, np.full(tau.size, edf), None, 0.125, ["B"], _fit.Term)
    assert b.value == pytest.approx(math.sqrt(avar[-1]) / _fit.BI_FACTOR, rel=1e-12)
    assert b.tau_range == (tau[-2], tau[-1])
    # rising from the start, the first segment flat: the floor is the first point
    tau, avar = _pieces([0.05] + [0.5] * 4)
    (b,), _ = robust_slopes(tau, avar, np.full(tau.size, edf), None, 0.125, ["B"], _fit.Term)
    assert b.value == pytest.approx(math.sqrt(avar[0]) / _fit.BI_FACTOR, rel=1e-12)
    assert b.tau_range == (tau[0], tau[1])


def test_readoff_runs_are_cut_at_the_minimum():
    # the last two points are imprecise, so the floor is the lowest precise point, 3, where a -1/2 run starts:
    # white noise is read before the minimum only
    tau, avar = _pieces([-1.0] * 3 + [-0.5] * 2)
    edf = np.array([200, 200, 200, 200, 2, 2.0])
    (n,), notes = robust_slopes(tau, avar, edf, None, 0.125, ["N"], _fit.Term)
    assert math.isnan(n.value) and notes == [f"N: {n.note}"]
    # rising into the floor from imprecise points: a +1/2 run ending at the minimum is not after it
    tau, avar = _pieces([0.5] * 2 + [1.0] * 2)
    edf = np.array([2, 2, 200, 200, 200.0])
    (k, r), _ = robust_slopes(tau, avar, edf, None, 0.125, ["K", "R"], _fit.Term)
    assert math.isnan(k.value) and r.tau_range == (tau[2], tau[4])


def test_readoff_says_why_a_term_is_not_read():
    # a -1 run starting at the fourth point is not quantization; a curve still falling at its end has no floor
    tau, avar = _pieces([-0.5] * 3 + [-1.0] * 3 + [-0.5] * 2)
    terms, notes = robust_slopes(tau, avar, np.full(tau.size, 200.0), "deg/s", 0.125, ["Q", "B", "K"], _fit.Term)
    q, b, k = terms
    assert [t.name for t in terms] == ["Q", "B", "K"]
    assert [t.unit for t in terms] == ["deg/s*s", "deg/s", "deg/s/sqrt(s)"]
    assert math.isnan(q.value) and q.note == ("no ADEV slope of -1 +- 0.125 starting within the first 3 cluster "
                                              "sizes (where quantization noise would show)")
    assert math.isnan(b.value) and b.note == (
        f"no neighbouring points with an ADEV slope of +0 +- 0.125 at the curve's minimum (tau = {tau[-1]:.3g} s), "
        "and the curve does not turn there: no bias-instability floor")
    assert math.isnan(k.value) and k.note == (f"no neighbouring points with an ADEV slope of +0.5 +- 0.125 after "
                                              f"the curve's minimum (tau = {tau[-1]:.3g} s)")
    assert notes == [f"Q: {q.note}", f"B: {b.note}", f"K: {k.note}"]
    assert all(math.isnan(x) for t in terms for x in (t.low, t.high, *t.tau_range))
    # the same run starting at the third point is read
    tau, avar = _pieces([-0.5] * 2 + [-1.0] * 3 + [0.0] * 2)
    (q,), _ = robust_slopes(tau, avar, np.full(tau.size, 200.0), None, 0.125, ["Q"], _fit.Term)
    assert q.tau_range == (tau[2], tau[5])


def test_contradictions_factor_is_exclusive_and_needs_positive_values():
    assert contradictions({"N": 1.0, "B": 2.0}, {"N": 2.0, "B": 1.0}) == []  # a factor of exactly 2
    assert contradictions({"N": 1.0}, {"N": 2.0 + 1e-12}) == ["N"]
    assert contradictions({"N": 1.0}, {"N": 3.5}, factor=3.0) == ["N"]
    assert contradictions({"N": 1.0}, {"N": 3.5}, factor=4.0) == []
    assert contradictions({"N": 0.0, "B": 1.0}, {"N": 1.0}) == []  # B has no read-off
    assert contradictions({"N": 1.0}, {"N": 0.0}) == [] and contradictions({"N": 1.0}, {"N": math.inf}) == []
    # the ratio either way, for values on both sides of 1
    assert contradictions({"N": 0.5, "B": 0.2, "K": 3.0}, {"N": 0.2, "B": 0.5, "K": 1.0}) == ["N", "B", "K"]


def test_slopes_method_terms_carry_the_curves_unit():
    tau, avar = _pieces([-0.5] * 4 + [-0.05, 0.05] + [0.5] * 3)
    res = AllanResult(tau=tau, m=np.round(tau * 100).astype(np.int64), avar=avar,
                      n_terms=np.full(tau.size, 10**6), method="overlapping", fs=100.0, n_samples=2**24,
                      overlapping=True, grid="octave")
    fit = _fit.fit_noise(res, "slopes", unit="deg/s", tau_range=None)
    assert [fit.terms[t].unit for t in ("N", "B", "K")] == ["deg/s/sqrt(Hz)", "deg/s", "deg/s/sqrt(s)"]
    assert fit.N == pytest.approx(_line_value(tau, avar, np.arange(0, 5), -0.5, 1.0), rel=1e-12)
    assert (fit.method, fit.active, fit.covariance, fit.dof) == ("slopes", ("N", "B", "K"), "none", 0)
    assert math.isnan(fit.chi2) and fit.coef_cov.shape == (0, 0)
    np.testing.assert_array_equal(fit.model_avar, fit.predict(tau))
    # two points are enough for a slope, one is not
    two = _fit.fit_noise(AllanResult(tau=tau[:2], m=res.m[:2], avar=avar[:2], n_terms=res.n_terms[:2],
                                     method="overlapping", fs=100.0, n_samples=2**24, overlapping=True,
                                     grid="octave"), "slopes", tau_range=None)
    assert two.N == pytest.approx(_line_value(tau, avar, np.arange(0, 2), -0.5, 1.0), rel=1e-12)
    with pytest.raises(ValueError) as err:
        _fit.fit_noise(AllanResult(tau=tau[:1], m=res.m[:1], avar=avar[:1], n_terms=res.n_terms[:1],
                                   method="overlapping", fs=100.0, n_samples=2**24, overlapping=True,
                                   grid="octave"), "slopes", tau_range=None)
    assert str(err.value) == "the curve has 1 point; the slope method needs at least 2"


def test_slopes_method_a_collapsing_last_point_is_not_the_floor():
    # the last point of a short record falls steeply (ADEV slope -3): its noise type alone would claim white
    # phase noise's large EDF, but it has only n / m = 2 clusters, so it is no precise point and the floor stays
    n = 2**14
    m = 2 ** np.arange(14)
    tau = m / 100.0
    slopes = [-0.5] * 8 + [-0.05, 0.05] + [0.5] * 2 + [-3.0]
    log_adev = math.log(0.35) + np.concatenate(([0.0], np.cumsum(np.array(slopes) * math.log(2.0))))
    avar = np.exp(2 * log_adev)
    res = AllanResult(tau=tau, m=m, avar=avar, n_terms=n - 2 * m + 1, method="overlapping", fs=100.0, n_samples=n,
                      overlapping=True, grid="octave")
    fit = _fit.fit_noise(res, "slopes", tau_range=None)
    assert fit.B == pytest.approx(math.sqrt(avar[9]) / _fit.BI_FACTOR, rel=1e-12)


def test_gauss_markov_weights_time_is_rounded_to_whole_steps_per_decade():
    from imuavar.fit._wls import GM_WEIGHT_STEPS_PER_DECADE as steps_per_decade
    from imuavar.fit._wls import _weights_gm_tau

    for t_c in np.geomspace(0.013, 870.0, 37):
        rounded = _weights_gm_tau(float(t_c))
        steps = math.log10(rounded) * steps_per_decade
        assert steps == pytest.approx(round(steps), abs=1e-9)
        assert abs(math.log10(rounded / t_c)) <= 0.5 / steps_per_decade + 1e-12  # within half a step


def test_readoff_no_floor_above_lower_imprecise_points():
    # the lowest precise point (the second) sits above an imprecise first point and below a rising curve:
    # neither flat nor a turning point, so there is no bias-instability floor
    tau = 0.01 * 2.0 ** np.arange(4)
    avar = np.array([0.1, 1.0, 4.0, 16.0])
    (b,), notes = robust_slopes(tau, avar, np.array([2, 200, 200, 200.0]), None, 0.125, ["B"], _fit.Term)
    assert math.isnan(b.value) and b.note.endswith("and the curve does not turn there: no bias-instability floor")
    assert notes == [f"B: {b.note}"]
def test_predict_is_the_full_fitted_model():
    """`NoiseFit.predict` of an automatic fit is the model fitted and plotted: the noise terms, the filter's
    negative 1/tau**2 term and the spectral lines taken out of the curve (not the five terms alone)."""
    from imuavar.sensor_effects import Sinusoid

    sensor = SensorEffects(BASE, DecimationFilter.bartlett(8, 8), lines=(Sinusoid(0.56, 0.05),))
    y = sensor.simulate(200_000, FS, 5).y
    res = allan_variance(y, FS, "log")
    fit = fit_real(res, y, None).fit
    window = fit.window
    assert window.filter_c > 0 and window.feature_freqs  # both modelled: the test can see either left out
    np.testing.assert_allclose(fit.predict(fit.tau), fit.model_avar + np.asarray(window.feature_avar), rtol=1e-9)
    five = sum(fit.predict_terms(fit.tau).values())
    assert np.max(np.abs(fit.predict(fit.tau) / five - 1)) > 0.05


# ------------------------------------------------------------- the automatic fit (fit_real) on exact curves
EXACT_N, EXACT_FS = 2**20, 100.0
# scipy.optimize.brentq's stopping rule, as _WlsProblem.interval calls it: |x - root| <= xtol + rtol |x|
BRENTQ_XTOL, BRENTQ_RTOL = 2e-12, 1e-6


def _exact_curve(avar_of_tau) -> AllanResult:
    """The overlapping octave-grid AllanResult of 2**20 samples at 100 Hz holding ``avar_of_tau(tau)``."""
    from imuavar.avar import cluster_sizes, n_terms

    m = cluster_sizes(EXACT_N, "octave")
    tau = m / EXACT_FS
    return AllanResult(tau=tau, m=m, avar=np.asarray(avar_of_tau(tau), float),
                       n_terms=n_terms(EXACT_N, m, True), method="overlapping", fs=EXACT_FS, n_samples=EXACT_N,
                       overlapping=True, grid="octave")


def _gls_se(res: AllanResult, names, coefs: dict, k: str) -> float:
    """Standard error of term k's squared coefficient in the GLS fit of ``names`` with the estimators'
    covariance (`avar_covariance`) at the coefficients ``coefs``: (X' C**-1 X)**-1."""
    from imuavar.fit import avar_covariance
    from imuavar.model import term_basis

    x = term_basis(res.tau, list(names), fs=res.fs)
    cov = avar_covariance(res.m, res.n_samples, res.fs, **coefs)
    if coefs.get("R", 0.0) > 0:
        # the fit's stated weight of a ramp: the variance of a random-walk-FM point of the ramp's AVAR
        ramp = coefs["R"] ** 2 * res.tau**2 / 2.0
        edf = np.array([edf_greenhall(-2, 2, int(m), res.n_samples + 1, phase_model="sampled") for m in res.m])
        cov = cov + np.diag(2.0 * ramp**2 / edf)
    inv = np.linalg.inv(x.T @ np.linalg.solve(cov, x))
    return math.sqrt(inv[list(names).index(k), list(names).index(k)])


def _brackets_root(f, x: float) -> bool:
    """f changes sign within brentq's tolerance of x (f increasing)."""
    tol = BRENTQ_XTOL + BRENTQ_RTOL * abs(x)
    return f(x - tol) <= 0.0 <= f(x + tol)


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
        assert term.note == ("dropped: the best non-negative fit puts it at 0; [low, high] = [0, 68 % upper "
                             f"bound {term.high:.4g}]")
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
    assert k.note == f"contributes < 20 % of the AVAR at every tau; not resolved at 2 standard errors ({z:.2f} se)"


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
    assert t_c.note == "interval where the profiled chi**2 rises by 1; GM_sigma's is conditional on it"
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
    assert forced.findings == (("note", "a first-order Gauss-Markov term fitted (asked for: gauss_markov=True)"),)
    sigma, t_c = forced.fit.terms["GM_sigma"], forced.fit.terms["GM_tau"]
    why = "dropped: the best non-negative fit puts it at 0; [low, high] = [0, 68 % upper bound nan]"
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


def _outside_band(res: AllanResult, real, min_edf: float = 30.0) -> tuple[float, ...]:
    """The fitted taus where the full fitted model (`NoiseFit.predict`: terms, filter term, spectral features)
    leaves the data's 99 % chi-squared band, its EDF that of the noise type dominating the fitted terms there,
    among points of at least 30 EDF (the misfit rule of `imuavar.fit._window`)."""
    from imuavar.accuracy import chi2_interval
    from imuavar.model import dominant_alpha

    fit = real.fit
    keep = slice(real.window.first, real.window.last + 1)
    contributions = {("GM" if k == "GM_sigma" else k): v for k, v in fit.predict_terms(fit.tau).items()}
    gm_tau = fit.terms["GM_tau"].value if "GM_tau" in fit.terms else None
    alpha = dominant_alpha(fit.tau, contributions, gm_tau)
    edf = np.array([edf_greenhall(int(a), 2, int(m), res.n_samples + 1, overlapping=res.overlapping,
                                  phase_model="sampled") for a, m in zip(alpha, res.m[keep], strict=True)])
    band = chi2_interval(res.avar[keep], edf, 0.99)
    model = fit.predict(fit.tau)
    return tuple(float(t) for t in fit.tau[((model < band.low) | (model > band.high)) & (edf >= min_edf)])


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


def test_misfit_report_describes_and_judges_only_precise_points():
    """`MisfitReport.describe` names chi2, dof, p, the Birge ratio and the first six taus outside the band;
    with ``edf`` only points of at least 30 EDF count; without degrees of freedom there is no test."""
    tau = np.geomspace(0.1, 100, 10)
    data = 1.0 / tau
    low, high = 0.9 * data, 1.1 * data
    off = data * 1.5
    report = misfit_report(9.0, 8, tau, off, low, high)
    assert report.outside == tuple(float(t) for t in tau) and report.outside_band
    assert report.describe() == (
        f"chi2 = 9.0 for 8 degrees of freedom (p = {report.p_value:.1g}, Birge ratio {math.sqrt(9 / 8):.2f}); the "
        "model leaves the data's 99% band at tau = " + ", ".join(f"{t:.3g}" for t in tau[:6]) + " ... s")
    assert misfit_report(9.0, 8, tau, data, low, high).describe() == (
        f"chi2 = 9.0 for 8 degrees of freedom (p = {report.p_value:.1g}, Birge ratio 1.06)")
    seven = data.copy()
    seven[:7] *= 1.5
    assert misfit_report(9.0, 8, tau, seven, low, high).describe().endswith(", 4.64 ... s")
    six = data.copy()
    six[:6] *= 1.5
    assert misfit_report(9.0, 8, tau, six, low, high).describe().endswith(", 2.15, 4.64 s")
    # two points outside that are not neighbours are no run
    apart = data.copy()
    apart[[2, 4]] *= 1.5
    assert not misfit_report(9.0, 8, tau, apart, low, high).outside_band
    # points below 30 EDF are left to the chi-squared test; 30 counts
    edf = np.full(10, 29.0)
    edf[[3, 4]] = 30.0
    judged = misfit_report(9.0, 8, tau, off, low, high, edf=edf)
    assert judged.outside == (float(tau[3]), float(tau[4])) and judged.outside_band and judged.misfit
    edf[4] = 29.9
    assert not misfit_report(9.0, 8, tau, off, low, high, edf=edf).misfit
    none = misfit_report(0.0, 0, tau, data, low, high)
    assert none.p_value == 1.0 and math.isnan(none.birge) and not none.misfit
    # one degree of freedom is a test: chi2 = 20 has p = 7.7e-6
    one = misfit_report(20.0, 1, tau, data, low, high)
    assert one.p_value == pytest.approx(math.erfc(math.sqrt(10.0)), rel=1e-12) and one.misfit
    assert one.birge == pytest.approx(math.sqrt(20.0), rel=1e-15)
    # "leaves the band": a model on its edges is inside; a first point alone outside is no run
    for edge in (low, high):
        assert misfit_report(9.0, 8, tau, edge, low, high).outside == ()
    first = data.copy()
    first[0] *= 1.5
    assert not misfit_report(9.0, 8, tau, first, low, high).outside_band


def _hausman(res: AllanResult, a: int) -> float:
    """The stability statistic between the windows starting at a and a + 1 (module docstring of
    `imuavar.fit._window`), from the fits of the user's tau ranges [tau_a, inf) and [tau_(a+1), inf)."""
    fits = [fit_real(res, None, None, tau_range=(res.tau[b], math.inf)).fit for b in (a, a + 1)]
    (c_a, v_a), (c_b, v_b) = ((f.N**2, f.coef_cov[f.active.index("N"), f.active.index("N")]) for f in fits)
    return (c_a - c_b) ** 2 / (v_b - v_a)


def test_stability_step_moves_the_start_while_n_is_not_stable():
    """The exact N + B + K curve with its third point 0.75 % low: the leave-out test keeps every point (one
    point's chi2 drop is below the penalty), but N from the windows starting at 0 and at 1 differ by more than
    nested windows allow (Hausman's statistic above the chi2(1) 5 % quantile), and so do those from 1 and 2:
    the start moves two points later. Where the caller forbids testing, it stops there."""
    from dataclasses import replace

    from imuavar._distributions import chi2_isf

    base = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, B=4e-3, K=3e-4))
    avar = base.avar.copy()
    avar[2] *= 1 - 0.0075
    res = replace(base, avar=avar)
    tau = res.tau
    crit = chi2_isf(0.05, 1)
    plain = choose_window(res, avar, stabilise=False)
    assert (plain.first, plain.stability_moves) == (0, 0) and math.isnan(plain.stability_stat)
    moved = choose_window(res, avar)
    assert (moved.first, moved.stability_moves) == (2, 2)
    assert _hausman(res, 0) > crit and _hausman(res, 1) > crit
    assert moved.stability_stat == pytest.approx(_hausman(res, 1), rel=1e-3)
    # the window's chi2 is that of the fit from its new start
    fit2 = fit_real(res, None, None, tau_range=(tau[2], math.inf)).fit
    assert (moved.chi2, moved.dof) == (pytest.approx(fit2.chi2, rel=1e-6), fit2.dof)
    # testing stops where the caller says it may not test, and where too few points would be left
    stop_at_1 = np.ones(tau.size, bool)
    stop_at_1[1] = False
    assert choose_window(res, avar, stabilise=stop_at_1).first == 1
    assert choose_window(res, avar, stabilise=~stop_at_1 & (np.arange(tau.size) > 0)).first == 0
    assert choose_window(res, avar, min_points=tau.size - 1).first == 1
    # the step starts where the leave-out test put the start: the first point 2 % high is left out, the fourth
    # 1 % low moves the start on from there
    later = base.avar.copy()
    later[0] *= 1.02
    later[3] *= 0.99
    later_res = replace(base, avar=later)
    assert choose_window(later_res, later, stabilise=False).first == 1
    moved = choose_window(later_res, later)
    assert (moved.first, moved.stability_moves) == (3, 2)
    assert _hausman(later_res, 1) > crit and _hausman(later_res, 2) > crit
    assert moved.stability_stat == pytest.approx(_hausman(later_res, 2), rel=1e-3)
    real = fit_real(res, None, None)
    assert real.window.first == 2
    assert ("note", f"window start moved 2 point(s) later, to {tau[2]:.3g} s: N there differed "
                                         "from N with the start one point earlier by more than sampling allows "
                                         "nested windows (stability test)") in real.findings
    assert real.fit.window.left_out == (f"tau {tau[0]:.3g}-{tau[1]:.3g} s (2 points): the model cannot describe "
                                        "them (leave-out test); the last 2 by the stability test (N not stable "
                                        "against a later start)",)


def test_leave_out_rule_scores_and_limits():
    """The window minimises chi2(a) + c a over the number a of short-tau points left out, c the chi2(1) upper
    alpha / n quantile; a score is not evaluated once c a alone reaches the best so far; the start never
    passes the curve's minimum nor leaves fewer than ``min_points`` points."""
    from dataclasses import replace

    from imuavar._distributions import chi2_isf

    base = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, B=4e-3, K=3e-4))
    tau, n = base.tau, base.tau.size
    avar = base.avar.copy()
    avar[0] *= 1.02
    res = replace(base, avar=avar)
    window = choose_window(res, avar, stabilise=False)
    assert window.penalty == chi2_isf(0.05 / n, 1)
    assert window.first == 1 and window.last == n - 1 and (window.tau_min, window.tau_max) == (tau[1], tau[-1])
    for a in (0, 1):
        chi2_a = fit_real(res, None, None, tau_range=(tau[a], math.inf)).fit.chi2
        assert window.score[a] == pytest.approx(chi2_a + window.penalty * a, rel=1e-6, abs=1e-9)
    real = fit_real(res, None, None)
    assert real.window.first == 1 and real.findings[0] == (
        "note", f"fitted tau {tau[1]:.3g}-{tau[-1]:.4g} s; the 1 shortest taus ({tau[0]:.3g}-{tau[0]:.3g} s) left "
                f"out: the model cannot describe them (leave-out test, chi2 drop per point > {window.penalty:.1f})")
    # a = 2 costs 2 c, more than the best score (c, at a = 1): not evaluated
    assert np.isnan(window.score[2:]).all() and window.score[1] < 2 * window.penalty
    assert window.chi2 == pytest.approx(window.score[1] - window.penalty, abs=1e-9) and window.dof == n - 1 - 3
    # a point 0.5 % high that no term takes: the screened Gauss-Markov statistic is the chi2 drop the term
    # gives, between 0 and the chi2 itself
    bump = base.avar.copy()
    bump[5] *= 1.005
    screened = choose_window(replace(base, avar=bump), bump, stabilise=False)
    assert screened.chi2 > 1.0 and 0.0 <= screened.gm_delta_chi2 <= screened.chi2 and not screened.gauss_markov
    # a looser family-wise level leaves out more readily
    assert choose_window(res, avar, alpha=0.5, stabilise=False).penalty == chi2_isf(0.5 / n, 1)
    # every point up to 15 off the model (30 % up and down in turn): the start goes as far as the limits allow
    bad = base.avar.copy()
    bad[:15] *= 1.0 + 0.3 * (-1.0) ** np.arange(15)
    bad_res = replace(base, avar=bad)
    assert int(np.argmin(bad)) >= 11
    assert choose_window(bad_res, bad, stabilise=False).first == n - 8
    assert choose_window(bad_res, bad, stabilise=False, min_points=n - 3).first == 3
    low = bad.copy()
    low[5] = 0.5 * bad.min()
    assert choose_window(replace(base, avar=low), low, stabilise=False).first == 5
    # a curve that only rises has its minimum at the first point: nothing is left out, however far off it is
    rising = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, K=3e-4, R=2e-6))
    up = rising.avar.copy()
    up[0] *= 1.02
    assert int(np.argmin(up)) == 0 and choose_window(replace(rising, avar=up), up, stabilise=False).first == 0


def test_gauss_markov_grid_and_filter_column():
    """The Gauss-Markov correlation times profiled run from 10 tau_min (or a decade below tau_max on a window
    shorter than two decades) to tau_max in 25 geometric steps; the filter term's column is -3 / tau**2."""
    from imuavar.fit._window import FILTER, gm_grid, make_curve
    from imuavar.model import term_basis

    grid = gm_grid(np.array([0.01, 0.1, 5.0]))
    np.testing.assert_allclose(grid, np.geomspace(0.1, 5.0, 25), rtol=1e-14)
    np.testing.assert_allclose(gm_grid(np.array([0.1, 5.0])), np.geomspace(0.5, 5.0, 25), rtol=1e-14)
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3))
    curve = make_curve(res, res.avar, names=("K", "N", "Q"))
    assert curve.names == ["Q", "N", "K"] and curve.model_names == ["Q", "N", "K", FILTER]
    assert make_curve(res, res.avar, filter_term=False).model_names == ["Q", "N", "B", "K", "R"]
    prob = curve.problem(1, 5, True)
    np.testing.assert_array_equal(prob.tau, res.tau[1:6])
    np.testing.assert_allclose(prob.gm_grid, gm_grid(res.tau[1:6]), rtol=0)
    basis = term_basis(prob.tau, ["N", "K"], fs=EXACT_FS)
    np.testing.assert_allclose(prob.design(["N", FILTER, "K"], None),
                               np.column_stack([basis[:, 0], -3.0 / prob.tau**2, basis[:, 1]]), rtol=1e-15)
    np.testing.assert_allclose(prob.design(["N", "K"], None), basis, rtol=1e-15)
    assert curve.problem(1, 5, False).gm_grid is None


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


@pytest.mark.parametrize(("sigma", "gm_tau", "unbounded"), [(0.003, 0.3, ""), (0.001, 0.3, "lower upper "),
                                                        (0.01, 1200.0, "upper "), (0.00155, 0.1, "lower ")])
def test_auto_fit_gauss_markov_time_interval_bounded_or_not(sigma, gm_tau, unbounded):
    """The correlation time's interval is where the profiled chi2 rises by 1; where it never does between a
    twentieth of the first tau and 20 times the last (a weak term; a correlation time near the longest tau on
    its upper side; on its lower side a term a little too weak at the shortest correlation time profiled, 10
    tau_min, whose interval closes from sigma = 0.0016 on) the note says on which side, and the interval is
    open there (0 or inf)."""
    res = _exact_curve(lambda tau: avar_model(tau, fs=EXACT_FS, N=7e-3, K=3e-4, gm_sigma=sigma, gm_tau=gm_tau))
    t_c = fit_real(res, None, None, terms=("N", "K"), gauss_markov=True).fit.terms["GM_tau"]
    assert t_c.value == pytest.approx(gm_tau, rel=2e-4)
    base = "interval where the profiled chi**2 rises by 1; GM_sigma's is conditional on it"
    assert t_c.note == (base + f"; it never does on the {unbounded}side: unbounded there" if unbounded else base)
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


def _decade_curve(m, **coefs) -> AllanResult:
    """The exact overlapping AVAR of `coefs` at cluster sizes m of 2**20 samples at 1 Hz (tau = m s)."""
    from imuavar.avar import n_terms

    m = np.asarray(m, np.int64)
    tau = m.astype(float)
    return AllanResult(tau=tau, m=m, avar=avar_model(tau, fs=1.0, **coefs), n_terms=n_terms(2**20, m, True),
                       method="overlapping", fs=1.0, n_samples=2**20, overlapping=True, grid="octave")


def test_gauss_markov_likelihood_ratio_test_level_and_room():
    """White noise and a hump at 10 s on taus 1, 3, 10, 30, 100 s (exactly two decades) fitted with N alone:
    the test is made (at least a factor 100 in tau and more than 2 degrees of freedom), and the term is
    added when the chi2 drops by more than the 1 % quantile of chi2 with 2 degrees of freedom (its sigma and
    correlation time): a drop of 10.6 adds it, 8.1 does not. On four taus (2 degrees of freedom) no test."""
    from imuavar._distributions import chi2_isf

    level = chi2_isf(0.01, 2)
    weak_res = _decade_curve([1, 3, 10, 30, 100], N=0.07, gm_sigma=0.0028, gm_tau=10.0)
    weak = choose_window(weak_res, weak_res.avar, names=("N",), stabilise=False)
    assert (weak.first, weak.dof, weak.gauss_markov) == (0, 3, False)
    # the screened statistic: the chi2 drop a Gauss-Markov term gives, between 0 and the chi2 itself
    assert 0.0 < weak.gm_delta_chi2 < level and weak.gm_delta_chi2 <= weak.chi2
    strong_res = _decade_curve([1, 3, 10, 30, 100], N=0.07, gm_sigma=0.003, gm_tau=10.0)
    strong = choose_window(strong_res, strong_res.avar, names=("N",), stabilise=False)
    assert strong.gauss_markov and level < strong.gm_delta_chi2 < chi2_isf(0.01, 3)
    # with a residual the term cannot take (the middle point 1 % high) the statistic is still the chi2 drop
    from dataclasses import replace

    off = strong_res.avar.copy()
    off[2] *= 1.01
    off_res = replace(strong_res, avar=off)
    chi2_without, chi2_with = (fit_real(off_res, None, None, terms=("N",), tau_range=(0.0, math.inf),
                                        gauss_markov=gm).fit.chi2 for gm in (False, True))
    assert chi2_with > 1.0
    assert choose_window(off_res, off, names=("N",), stabilise=False).gm_delta_chi2 == pytest.approx(
        chi2_without - chi2_with, rel=1e-6)
    few_res = _decade_curve([1, 5, 20, 100], N=0.07, gm_sigma=0.02, gm_tau=10.0)
    few = choose_window(few_res, few_res.avar, names=("N",), stabilise=False)
    assert few.dof == 2 and not few.gauss_markov and math.isnan(few.gm_delta_chi2)
