"""The tau window and misfit rule, and the robust slope read-off, on curves with known truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from imuavar import allan_variance
from imuavar import fit as _fit
from imuavar.avar import AllanResult
from imuavar.fit._auto import fit_real
from imuavar.fit._readoff import contradictions, curve_minimum, robust_slopes
from imuavar.fit._slopes import _fit_slopes
from imuavar.fit._window import choose_window, misfit_report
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
