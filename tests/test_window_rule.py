"""The window rule of `imuavar.fit._window` on exact curves: the leave-out scores and limits, the stability
step, the Gauss-Markov likelihood-ratio test's level and room, the misfit report."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from _exact import EXACT_FS, _decade_curve, _exact_curve, _hausman
from imuavar._distributions import chi2_isf
from imuavar.fit._auto import fit_real
from imuavar.fit._window import choose_window, misfit_report
from imuavar.model import avar_model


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


def test_stability_step_moves_the_start_while_n_is_not_stable():
    """The exact N + B + K curve with its third point 0.75 % low: the leave-out test keeps every point (one
    point's chi2 drop is below the penalty), but N from the windows starting at 0 and at 1 differ by more than
    nested windows allow (Hausman's statistic above the chi2(1) 5 % quantile), and so do those from 1 and 2:
    the start moves two points later. Where the caller forbids testing, it stops there."""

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


def test_gauss_markov_likelihood_ratio_test_level_and_room():
    """White noise and a hump at 10 s on taus 1, 3, 10, 30, 100 s (exactly two decades) fitted with N alone:
    the test is made (at least a factor 100 in tau and more than 2 degrees of freedom), and the term is
    added when the chi2 drops by more than the 1 % quantile of chi2 with 2 degrees of freedom (its sigma and
    correlation time): a drop of 10.6 adds it, 8.1 does not. On four taus (2 degrees of freedom) no test."""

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
