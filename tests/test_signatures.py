"""Spectral features, the filter signature, spikes and the gravity check, on records with known truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imuavar import allan_variance
from imuavar.checks import find_spikes, gravity_check, remove_spikes
from imuavar.sensor_effects import DecimationFilter, Resonance, SensorEffects, Sinusoid, Spikes
from imuavar.signatures import filter_signature, spectral_features
from imuavar.simulate import NoiseModel
from imuavar.units import G0

FS = 100.0
N = 200_000


def test_line_found_with_its_frequency_and_amplitude():
    sensor = SensorEffects(NoiseModel(N=0.03, B=0.005), lines=(Sinusoid(0.56, 0.02),))
    y = sensor.simulate(N, FS, 4).y
    feats = spectral_features(y, FS)
    assert len(feats.features) >= 1
    line = feats.features[0]
    # resolution fs/n = 5e-4 Hz. The line's power carries the cross term with the noise in its bin, relative
    # sd sqrt(2 S / P) = sqrt(2 * 0.03**2 * 2 * 5e-4 / 2e-4) = 9.5 %, 4.7 % in amplitude: 3 sd = 15 %
    assert line.freq == pytest.approx(0.56, abs=1e-3)
    assert line.amplitude == pytest.approx(0.02, rel=0.15)


def test_taking_the_feature_out_leaves_the_rest():
    """The curve minus the features' AVAR is the AVAR of the noise without the line, where the line dominates."""
    sensor = SensorEffects(NoiseModel(N=0.03), lines=(Sinusoid(0.8, 0.08),))
    y = sensor.simulate(N, FS, 2).y
    res = allan_variance(y, FS, "log")
    terms = sensor.avar_terms(res.tau, FS, N)
    big = terms["lines"] > terms["white"]
    assert big.sum() >= 2
    rest = res.avar - spectral_features(y, FS).avar(res.tau)
    # the white AVAR's own relative sd at these m is <= 2 %; the line alone would be >100 % off
    np.testing.assert_allclose(rest[big], terms["white"][big], rtol=0.08)
    assert np.all(res.avar[big] > 2 * terms["white"][big])


@pytest.mark.parametrize("seed", range(4))
def test_no_features_in_power_law_noise(seed):
    y = NoiseModel(N=0.03, B=0.01, K=3e-4).simulate(N, FS, seed)
    assert spectral_features(y, FS).features == ()


@pytest.mark.parametrize("seed", range(4))
def test_a_resonance_too_wide_to_take_out_leaves_no_fragments(seed):
    """A 20 Hz resonance of Q 10 (core about 2 Hz, 10 % of its frequency) is not a narrow feature; the ragged
    edges of its core, where the smoothed periodogram crosses 1.5x the background back and forth, are not either
    (they were returned as lines at 19.0 and 21.2 Hz and a part of the resonance taken out of the curve)."""
    sd = 0.035 * math.sqrt(FS)
    sensor = SensorEffects(NoiseModel(N=0.035), resonances=(Resonance(20.0, 0.6 * sd, q=10.0),))
    y = sensor.simulate(1_000_000, FS, seed).y
    assert spectral_features(y, FS).features == ()


def test_a_line_far_from_a_wide_feature_is_still_found():
    """The wide-feature rule leaves a narrow line alone when the wide feature is far from it (8 Hz and 30 Hz)."""
    sd = 0.035 * math.sqrt(FS)
    sensor = SensorEffects(NoiseModel(N=0.035), lines=(Sinusoid(8.0, 0.3 * sd),),
                           resonances=(Resonance(30.0, 0.6 * sd, q=10.0),))
    feats = spectral_features(sensor.simulate(1_000_000, FS, 0).y, FS)
    assert [round(f.freq, 1) for f in feats.features] == [8.0]


def test_filter_signature():
    white = SensorEffects(NoiseModel(N=0.03, B=0.002)).simulate(N, FS, 1).y
    assert not filter_signature(white).filtered
    filtered = SensorEffects(NoiseModel(N=0.03, B=0.002), DecimationFilter.bartlett(8, 8)).simulate(N, FS, 1).y
    sig = filter_signature(filtered)
    acov = DecimationFilter.bartlett(8, 8).output_autocovariance(1.0)
    assert sig.filtered
    assert sig.lag1 == pytest.approx(acov[1] / acov[0], abs=5 * sig.standard_error + 0.01)
    assert "filter" in sig.describe()


def test_spikes_found_at_their_indices_and_removed():
    sensor = SensorEffects(NoiseModel(N=0.03, B=0.004), DecimationFilter.bartlett(8, 8),
                           spikes=Spikes(7, 17.0, width=2))
    rec = sensor.simulate(50_000, FS, 3)
    spikes = find_spikes(rec.y)
    expected = np.unique(np.concatenate([[i, i + 1] for i in rec.spike_index]))
    np.testing.assert_array_equal(spikes.index, expected)
    clean = remove_spikes(rec.y, spikes)
    assert find_spikes(clean).index.size == 0
    assert "sample index" in spikes.describe()


def test_no_spikes_in_gaussian_noise():
    y = np.random.default_rng(5).normal(size=200_000)
    assert find_spikes(y).index.size == 0


def test_gravity_check_names_the_unit():
    g = np.ones(100)
    ok = gravity_check(0.1 * g, -0.2 * g, G0 * g)
    assert ok.ok and ok.ratio == pytest.approx(math.sqrt(0.05 + G0**2) / G0)
    in_g = gravity_check(0.01 * g, 0.0 * g, 1.0 * g)
    assert not in_g.ok and "--units accel=g" in in_g.describe()
    in_mg = gravity_check(0.0 * g, 0.0 * g, 1000.0 * g)
    assert "--units accel=mg" in in_mg.describe()


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(min_value=0.0, max_value=1e300, allow_nan=False), min_size=1, max_size=60))
def test_the_background_median_is_numpys_to_the_bit(values):
    """`_background` takes ~1,400 medians per axis with its own `_median`: the same number as np.median."""
    from imuavar.signatures import _median

    x = np.array(values)
    assert _median(x) == np.median(x)
