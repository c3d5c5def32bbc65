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
