"""The model-selection uncertainty of the automatic window (`imuavar.fit._selection`) and the coverage of the
68 % intervals it gives on records whose short-tau points the model describes only approximately."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from imuavar import allan_variance
from imuavar._threads import single_blas_thread
from imuavar.fit import _window
from imuavar.fit._auto import fit_real
from imuavar.fit._selection import selection_spread
from imuavar.sensor_effects import Resonance, SensorEffects
from imuavar.simulate import NoiseModel

FS = 100.0
# the validation's base sensor (scripts/validate_real_effects.py): N meets B at 10 s, B meets K at 200 s
BASE = NoiseModel(N=0.035, B=0.035 / math.sqrt(10.0) / 0.6643, K=0.035 / math.sqrt(10.0) * math.sqrt(3.0 / 200.0))
RESONANCE = SensorEffects(BASE, resonances=(Resonance(20.0, 0.6 * 0.035 * math.sqrt(FS), q=10.0),))


@functools.lru_cache(maxsize=2)
def _exact_curve(name: str, n: int):
    """The exact expected curve of ``name``'s sensor on the log grid of ``n`` samples, as `fit_real` fits it."""
    sensor = {"base": SensorEffects(BASE), "resonance": RESONANCE}[name]
    res = allan_variance(np.random.default_rng(0).standard_normal(n), FS, "log")
    return _window.make_curve(res, sensor.avar(res.tau, FS, n))


def _exact_fit(name: str, n: int, first: int):
    """The GLS fit of the exact expected curve on [first, last]: curve, last, active terms, state."""
    curve = _exact_curve(name, n)
    last = curve.tau.size - 1
    prob = curve.problem(first, last, False)
    state, active = curve.solve(prob, curve.cov0(prob, first, last), False)
    return curve, last, active, state


def test_no_spread_where_every_window_agrees():
    """On the exact curve of the five-term model every window start fits the same coefficients."""
    curve, last, active, state = _exact_fit("base", 200_000, 0)
    spread, weights = selection_spread(curve, 0, last, active, state.c, state.gm_tau, a_max=10)
    assert sum(weights.values()) == pytest.approx(1.0)
    for k, name in enumerate(active):
        assert spread[name] <= 1e-4 * math.sqrt(state.c[k]), name


def test_spread_where_the_window_start_moves_the_estimate():
    """On the exact curve of the 20 Hz resonance the model is only approximate below ~1 s. A window starting
    at 0.27 s, where N is 1.8 of its standard errors off while the better supported windows from 0.34 s are
    within 0.7, gets a spread of that size; one starting at 0.42 s, whose neighbours differ from it by no more
    than sampling alone would make them, gets none."""
    for first, bounds in ((11, (0.5, 3.0)), (13, (0.0, 0.0))):
        curve, last, active, state = _exact_fit("resonance", 1_000_000, first)
        spread, weights = selection_spread(curve, first, last, active, state.c, state.gm_tau, a_max=30)
        k = active.index("N")
        se_n = math.sqrt(state.cov_c[k, k]) / (2.0 * math.sqrt(state.c[k]))  # of N, from that of N**2
        assert bounds[0] * se_n <= spread["N"] <= bounds[1] * se_n, first
        assert max(weights, key=weights.get) == 13  # the best supported start: 0.42 s


def test_auto_interval_holds_the_conditional_one_and_more():
    """fit_real's interval is its window's conditional interval widened by the selection spread; a forced
    window (the user's tau range) is not chosen on the data and keeps the conditional one."""
    rec = RESONANCE.simulate(400_000, FS, np.random.SeedSequence([4, 77]))
    res = allan_variance(rec.y, FS, "log")
    auto = fit_real(res, rec.y, None)
    forced = fit_real(res, rec.y, None, tau_range=(auto.window.tau_min, auto.window.tau_max),
                      gauss_markov=auto.window.gauss_markov)
    a, f = auto.fit.terms["N"], forced.fit.terms["N"]
    assert a.value == pytest.approx(f.value, rel=1e-9)
    assert a.low < f.low and a.high > f.high


@pytest.mark.slow
def test_n_coverage_on_the_resonance_records():
    """The 68 % interval of N covers the truth on 68 % of 40 resonance records, within 2 binomial standard
    errors (sqrt(0.68 * 0.32 / 40) = 0.074: 0.53-0.83). Conditional on the chosen window (the intervals
    before `imuavar.fit._selection`) they covered 40 % of such records (robust z spread 2.0)."""
    covered = []
    truth = RESONANCE.white_noise(FS)
    with single_blas_thread():  # small matrices: a threaded BLAS only waits for busy cores
        for seed in range(40):
            rec = RESONANCE.simulate(1_000_000, FS, np.random.SeedSequence([seed, 77]))
            res = allan_variance(rec.y, FS, "log")
            n = fit_real(res, rec.y, None).fit.terms["N"]
            covered.append(n.low <= truth <= n.high)
    se = math.sqrt(0.68 * 0.32 / len(covered))
    assert abs(np.mean(covered) - 0.68) <= 2.0 * se
