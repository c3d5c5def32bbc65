"""The IEEE Std 952 slope-line read-off (method ``"slopes"`` of `imuavar.fit.fit_noise`).

Where neighbouring points of the log-log ADEV curve have slope -1, -1/2, 0, +1/2, +1 (within a tolerance), a
line of that fixed slope is fitted and read at tau = sqrt(3) s (Q), 1 s (N), 3 s (K), sqrt(2) s (R); B is the
curve's minimum / sqrt(2 ln 2 / pi) (IEEE Std 952-1997 Annex C; the MathWorks example). Which run of a slope
is read is tied to the curve's minimum (`imuavar.fit._readoff`): N from the earliest -1/2 run before it (at
short tau, never the falling side of a hump), B at the minimum (never the top of a hump), K and R after it.
A term's 68 % interval is the sampling error of the points it is read from, not the read-off's bias where two
terms' slopes cross; its note says so (`imuavar.fit._results.READOFF_INTERVAL_NOTE`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ._curve import AxisCurve
from ._readoff import robust_slopes
from ._results import READOFF_INTERVAL_NOTE, NoiseFit, Term


def fit_slopes(curve: AxisCurve, names: Sequence[str], *, slope_tolerance: float = 0.125) -> NoiseFit:
    """Read each term in ``names`` off its slope region of ``curve`` (see the module docstring)."""
    if curve.tau.size < 2:
        raise ValueError(f"the curve has {curve.tau.size} point; the slope method needs at least 2")
    # A point's EDF is at most about its number of independent clusters n/m: the noise type read from the
    # slope of a collapsing last point (ADEV slope -3) would otherwise claim white phase noise's huge EDF and
    # make that point the curve's "minimum".
    edf = np.minimum(curve.edf(curve.alpha()), curve.n_samples / curve.m)
    terms, slope_notes = _fit_slopes(curve.tau, curve.avar, edf, curve.unit, slope_tolerance, names)
    terms = [replace(t, note=f"{t.note}; {READOFF_INTERVAL_NOTE}") if math.isfinite(t.value) else t for t in terms]
    terms = curve.all_terms(terms, names)
    fit = NoiseFit(method="slopes", term_list=terms, notes=curve.notes + tuple(slope_notes),
                   model_avar=np.zeros(0), chi2=math.nan, dof=0, covariance="none",
                   active=tuple(t.name for t in terms if not math.isnan(t.value)), coef_cov=np.zeros((0, 0)),
                   **curve.fit_fields())
    return replace(fit, model_avar=fit.predict(curve.tau))


def loglog_slope(tau: np.ndarray, adev: np.ndarray, tau_min: float | None = None, tau_max: float | None = None
                 ) -> float:
    """Least-squares slope of log(adev) against log(tau) over ``tau_min <= tau <= tau_max``.

    The measured gradient of paper Table 1: -1 quantization, -1/2 white rate noise, 0 bias instability, +1/2
    rate random walk, +1 rate ramp.

    Parameters
    ----------
    tau : array_like
        Averaging times in s.
    adev : array_like
        Allan deviation at ``tau`` (any unit).
    tau_min, tau_max : float, optional
        Range of tau (s) to fit; default the whole curve.

    Returns
    -------
    float
        The slope (dimensionless).

    Examples
    --------
    >>> tau = np.array([0.1, 1.0, 10.0])
    >>> round(loglog_slope(tau, 0.01 / np.sqrt(tau)), 12)
    -0.5
    """
    tau, adev = np.asarray(tau, dtype=float), np.asarray(adev, dtype=float)
    keep = np.ones(tau.shape, dtype=bool)
    if tau_min is not None:
        keep &= tau >= tau_min
    if tau_max is not None:
        keep &= tau <= tau_max
    if keep.sum() < 2:
        raise ValueError(f"fewer than 2 points with {tau_min} <= tau <= {tau_max} s to fit a slope to")
    return float(np.polyfit(np.log10(tau[keep]), np.log10(adev[keep]), 1)[0])


def _fit_slopes(tau: np.ndarray, avar: np.ndarray, edf: np.ndarray, unit: str | None, tolerance: float,
                names: Sequence[str]) -> tuple[list[Term], list[str]]:
    """IEEE Std 952 read-off: a fixed-slope least-squares line in log-log ADEV over each term's region, the
    regions tied to the curve's minimum (`imuavar.fit._readoff.robust_slopes`)."""
    return robust_slopes(tau, avar, edf, unit, tolerance, names, Term)
