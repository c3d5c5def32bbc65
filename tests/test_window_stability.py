"""The stability step of the automatic window (`imuavar.fit._window`): N against the window starting one point
later, on exact expected curves (no sampling noise, so every difference between windows is the model's)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from imuavar import allan_variance
from imuavar._distributions import chi2_isf
from imuavar.fit import _window
from imuavar.sensor_effects import Resonance, SensorEffects
from imuavar.simulate import NoiseModel

FS = 100.0
N_SAMPLES = 300_000
# the real-effects validation's base sensor (scripts/validate_real_effects.py) and its 20 Hz resonance
BASE = NoiseModel(N=0.035, B=0.035 / math.sqrt(10.0) / 0.6643, K=0.035 / math.sqrt(10.0) * math.sqrt(3.0 / 200.0))
RESONANCE = SensorEffects(BASE, resonances=(Resonance(20.0, 0.6 * 0.035 * math.sqrt(FS), q=10.0),))


@pytest.fixture(scope="module")
def grid():
    return allan_variance(np.random.default_rng(0).standard_normal(N_SAMPLES), FS, "log")


def _n_z(grid, avar, window, truth):
    """N**2's error in the fit of ``window`` in its own standard errors."""
    curve = _window.make_curve(grid, avar)
    c, var = _window._white_coefficient(curve, window.first, window.last, window.gauss_markov)
    return (c - truth**2) / math.sqrt(var)


def test_no_move_where_the_model_holds(grid):
    """On the exact five-term curve every window start gives the same N: nothing to move."""
    avar = SensorEffects(BASE).avar(grid.tau, FS, N_SAMPLES)
    window = _window.choose_window(grid, avar)
    assert window.first == 0 and window.stability_moves == 0
    assert window.stability_stat < 1e-3


def test_moves_past_a_resonance_tail_the_leave_out_test_keeps(grid):
    """On the exact curve of the 20 Hz resonance (Q = 10) the leave-out test keeps 0.21 s on, where the ringing
    still moves N from one start to the next (by 1.1 of its standard errors from 0.21 to 0.26 s: Hausman's
    statistic 4.3 > 3.84). The stability test moves the start until N from it and from one point later agree;
    from there on N is within half a standard error of the truth at every start."""
    avar = RESONANCE.avar(grid.tau, FS, N_SAMPLES)
    truth = RESONANCE.white_noise(FS)
    plain = _window.choose_window(grid, avar, stabilise=False)
    stable = _window.choose_window(grid, avar)
    curve = _window.make_curve(grid, avar)
    (c_a, v_a), (c_b, v_b) = (_window._white_coefficient(curve, a, plain.last, False)
                              for a in (plain.first, plain.first + 1))
    assert (c_a - c_b) ** 2 / (v_b - v_a) > chi2_isf(_window.STABILITY_ALPHA, 1)
    assert stable.stability_moves >= 1 and stable.first == plain.first + stable.stability_moves
    assert stable.stability_stat <= chi2_isf(_window.STABILITY_ALPHA, 1)
    # where the caller says a point cannot be tested (fit_real: spectral features taken out matter there), no move
    masked = np.ones(grid.tau.size, bool)
    masked[plain.first] = False
    assert _window.choose_window(grid, avar, stabilise=masked).first == plain.first
    for first in range(stable.first, stable.first + 4):
        later = _window.WindowChoice(first, stable.last, 0.0, 0.0, 0.0, 0, 0.0, np.zeros(0))
        assert abs(_n_z(grid, avar, later, truth)) < 0.5, grid.tau[first]


def test_start_bias_variance_is_the_accepted_pairs_excess_over_sampling(grid, monkeypatch):
    """At a start the test accepts, the squared bias of N**2 against the next start is estimated by the same
    pair: ``max(0, (c_a - c_b)**2 - (var_b - var_a))``. At the 1 % level the resonance curve's plain start
    (statistic 4.3, above 1 and below 6.63) is accepted, so the estimate is (4.3 - 1) (var_b - var_a) > 0; on
    the exact five-term curve the nested estimates agree and it is 0. At the 5 % level the same start fails the
    test; where it may not move (untestable) the estimate is the same (4.3 - 1) (var_b - var_a)."""
    avar = RESONANCE.avar(grid.tau, FS, N_SAMPLES)
    plain = _window.choose_window(grid, avar, stabilise=False)
    curve = _window.make_curve(grid, avar)
    (c_a, v_a), (c_b, v_b) = (_window._white_coefficient(curve, a, plain.last, False)
                              for a in (plain.first, plain.first + 1))
    stat = (c_a - c_b) ** 2 / (v_b - v_a)
    monkeypatch.setattr(_window, "STABILITY_ALPHA", 0.01)
    assert 1.0 < stat <= chi2_isf(0.01, 1)
    accepted = _window.choose_window(grid, avar)
    assert accepted.first == plain.first and accepted.stability_moves == 0
    assert accepted.start_bias_var == pytest.approx((c_a - c_b) ** 2 - (v_b - v_a), rel=1e-9)
    assert accepted.start_bias_var == pytest.approx((stat - 1.0) * (v_b - v_a), rel=1e-9)
    ideal = _window.choose_window(grid, SensorEffects(BASE).avar(grid.tau, FS, N_SAMPLES))
    assert ideal.start_bias_var == 0.0
    # a start that may not move (untestable) keeps the pair's excess as its error estimate; no stability step
    # at all (every point untestable), no estimate
    masked = np.ones(grid.tau.size, bool)
    masked[plain.first] = False
    monkeypatch.setattr(_window, "STABILITY_ALPHA", 0.05)
    kept = _window.choose_window(grid, avar, stabilise=masked)
    assert kept.first == plain.first and stat > chi2_isf(0.05, 1)
    assert kept.start_bias_var == pytest.approx((stat - 1.0) * (v_b - v_a), rel=1e-9)
    none = _window.choose_window(grid, avar, stabilise=np.zeros(grid.tau.size, bool))
    assert none.start_bias_var == 0.0


def test_fit_real_joins_the_start_bias_to_n_alone(grid, monkeypatch):
    """fit_real multiplies N's interval half-widths by sqrt(1 + bias_var / var(N**2)) and leaves every other
    term's interval as the fit in the window makes it."""
    from dataclasses import replace

    from imuavar.fit import _auto

    avar = RESONANCE.avar(grid.tau, FS, N_SAMPLES)
    monkeypatch.setattr(_window, "STABILITY_ALPHA", 0.01)
    real = _auto.fit_real(replace(grid, avar=avar), None, None)
    assert real.window.start_bias_var > 0
    curve = _window.make_curve(grid, avar)
    plain, _, _, (active, _, _) = _auto._final_fit(curve, real.window.first, real.window.last,
                                                    real.window.gauss_markov, None, grid.method)
    k = active.index("N")
    factor = math.sqrt(1.0 + real.window.start_bias_var / plain.coef_cov[k, k])
    assert factor > 1.0
    assert not real.misfit.misfit  # so no Birge ratio on top
    for name, term in real.fit.terms.items():
        ref = plain.terms[name]
        if not math.isfinite(term.value):
            continue
        scale = factor if name == "N" else 1.0
        assert term.value == ref.value
        assert term.high - term.value == pytest.approx(scale * (ref.high - ref.value), rel=1e-12), name
        assert term.value - term.low == pytest.approx(scale * (ref.value - ref.low), rel=1e-12), name
    # a note, not a misfit's warning: the fit holds, only N's error budget grew
    assert ("note", f"N's 68 % interval widened by {factor:.3g}: N from the window's start and from one point "
                    "later differ by more than sampling explains (their excess over sampling, an estimate of the "
                    "start's squared bias, joined to N's variance)") in real.findings
    # and the window says so wherever its intervals are reported (summary.json, noise_terms, imu.yaml)
    assert real.fit.window.intervals == f"N's widened by {factor:.3g} for the start's bias"
    assert real.fit.window.start_factor == pytest.approx(factor, rel=1e-12)
    assert real.fit.window.intervals_of("N") == real.fit.window.intervals
    assert real.fit.window.intervals_of("B") == "as fitted"


def test_each_row_of_a_misfit_says_what_was_done_to_its_own_interval():
    """The table's mark (`misfit_label`) and the plot's legend say what was done to the intervals
    (`FitWindow.intervals`, as `fit_real` sets it): under a failed chi-squared test every row says 'widened by
    the Birge ratio', only N's also names the start's bias; where the model leaves the band, or a misfit's
    intervals were left as fitted (a whole-curve fit), the legend says 'not a result'."""
    from types import SimpleNamespace

    from imuavar.characterization import misfit_label
    from imuavar.fit import FitWindow
    from imuavar.fit._results import interval_note
    from imuavar.plotting import _misfit_legend

    def window(misfit, outside, birge, start=1.0):
        return FitWindow(tau_min=0.1, tau_max=100.0, chosen="auto", misfit=misfit, outside_band=outside,
                         birge=birge, start_factor=start, intervals=interval_note(misfit, outside, birge, start))

    def label(w, term):
        return misfit_label(SimpleNamespace(window=w), term)

    widened = window(True, False, 1.48, 2.69)
    assert label(widened, "N") == ("MISFIT: intervals widened by the Birge ratio 1.48; N's widened by 2.69 for "
                                   "the start's bias")
    assert label(widened, "B") == label(widened, "GM_tau") == "MISFIT: intervals widened by the Birge ratio 1.48"
    assert _misfit_legend(widened) == " - MISFIT, intervals ×1.48 (Birge)"
    # a Birge ratio below 1 widens nothing: the factor is at least 1
    assert label(window(True, False, 0.7), "K") == "MISFIT: intervals widened by the Birge ratio 1"
    withheld = window(True, True, 3.0, 2.0)
    assert {label(withheld, t) for t in ("N", "B")} == {"MISFIT: not a result (intervals withheld)"}
    assert _misfit_legend(withheld) == " - MISFIT, not a result"
    whole_curve = FitWindow(0.1, 100.0, "whole curve", misfit=True, birge=2.96)  # intervals left as fitted
    assert label(whole_curve, "B") == "MISFIT: intervals as fitted"
    assert _misfit_legend(whole_curve) == " - MISFIT, not a result"
    fitted = window(False, False, 0.9, 2.0)
    assert label(fitted, "N") == "" and _misfit_legend(fitted) == ""
    assert fitted.intervals_of("N") == "N's widened by 2 for the start's bias" and fitted.intervals_of("K") == (
        "as fitted")


def test_start_bias_factor_joins_the_bias_to_the_variance_of_n_squared():
    """``sqrt(1 + bias_var / var(N**2))`` with var(N**2) the final fit's; 1 where there is nothing to join: no
    positive estimate (0, negative, NaN), N not fitted, or no variance of N**2 to scale."""
    from types import SimpleNamespace

    from imuavar.fit._auto import _start_bias_factor

    fit = SimpleNamespace(coef_cov=np.diag([4.0, 2.0, 9.0]))
    active = ["Q", "N", "B"]
    assert _start_bias_factor(6.0, fit, active) == pytest.approx(2.0, rel=1e-15)  # sqrt(1 + 6 / 2)
    for bias_var in (0.0, -1.0, math.nan):
        assert _start_bias_factor(bias_var, fit, active) == 1.0
    assert _start_bias_factor(6.0, fit, ["Q", "B", "K"]) == 1.0
    assert _start_bias_factor(6.0, SimpleNamespace(coef_cov=np.diag([4.0, 0.0, 9.0])), active) == 1.0


@pytest.mark.parametrize(("misfit", "outside", "birge", "factor", "intervals"), [
    (False, False, 1.0, 1.0, "as fitted"),
    (False, False, 1.0, 1.2345, "N's widened by 1.23 for the start's bias"),
    (True, False, 1.76, 1.0, "widened by the Birge ratio 1.76"),
    (True, False, 0.8, 1.0, "widened by the Birge ratio 1"),  # a band run with chi2 below dof: never narrowed
    (True, False, 1.76, 1.2345, "widened by the Birge ratio 1.76; N's widened by 1.23 for the start's bias"),
    (True, True, 1.76, 1.2345, "withheld"),
])
def test_fit_window_says_what_the_misfit_and_the_start_did_to_the_intervals(misfit, outside, birge, factor,
                                                                            intervals):
    """`FitWindow.intervals`: "as fitted", the Birge ratio's widening (at least 1), N's widening for the start's
    bias alone or after it, and "withheld" when the model leaves the band, whatever the start."""
    from types import SimpleNamespace

    from imuavar.fit._auto import _fit_window

    tau = np.geomspace(0.01, 100.0, 9)
    window = _window.WindowChoice(0, tau.size - 1, float(tau[0]), float(tau[-1]), 3.0, 7, 1.0, np.zeros(1))
    report = _window.MisfitReport(birge**2 * 7, 7, 1e-4 if misfit else 0.5, birge, (1.0,) if outside else (),
                                  misfit, outside)
    fw = _fit_window(window, tau, SimpleNamespace(features=()), 0.0, report, True, [], factor)
    assert fw.intervals == intervals
    assert (fw.misfit, fw.outside_band, fw.birge, fw.left_out, fw.modelled) == (misfit, outside, birge, (), ())


def test_no_start_bias_estimate_without_a_later_start_or_without_n(grid):
    """`_stabilise`'s bias_var is 0 when there is no later start within ``a_limit`` or the fit has no N."""
    avar = RESONANCE.avar(grid.tau, FS, N_SAMPLES)
    plain = _window.choose_window(grid, avar, stabilise=False)
    curve = _window.make_curve(grid, avar)
    assert _window._stabilise(curve, plain.first, plain.last, False, plain.first)[3] == 0.0
    without_n = _window.make_curve(grid, avar, names=("Q", "B", "K", "R"))
    assert _window._stabilise(without_n, plain.first, plain.last, False, plain.last)[3] == 0.0
