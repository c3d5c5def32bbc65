"""Chi-squared confidence intervals of Allan variance estimates, and the spread of an ADEV from its EDF."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._distributions import chi2_ppf
from .._validation import as_rate_array
from ._edf import _check_alpha, edf_greenhall, edf_simple
from ._noise_id import noise_id

#: Confidence of a +-1 sigma Gaussian interval, erf(1/sqrt(2)) = 0.682689...
ONE_SIGMA = math.erf(1.0 / math.sqrt(2.0))


def _check_ci(ci: float) -> float:
    ci = float(ci)
    if not (0.0 < ci < 1.0):
        raise ValueError(f"ci must be a confidence level in (0, 1), got {ci}")
    return ci

# ----------------------------------------------------------------------------------------------------------
# Chi-squared intervals
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Interval:
    """Chi-squared confidence interval of a variance.

    Attributes
    ----------
    low, high : float or ndarray
        Bounds of the variance, in the variance's unit (unit**2).
    edf : float or ndarray
        Equivalent degrees of freedom used.
    """

    low: float | np.ndarray
    high: float | np.ndarray
    edf: float | np.ndarray


_SPREAD_SERIES_EDF = 1e4  # above, gammaln's rounding (~1e-16 of its ~edf ln edf size) would swamp 1 - c**2


def adev_spread(edf: float | np.ndarray) -> float | np.ndarray:
    """Relative standard deviation of an Allan deviation whose AVAR is chi-squared with ``edf`` degrees of freedom.

    The standard deviation of ``sqrt(X / edf)``, ``X ~ chi2(edf)``: ``sqrt(1 - c**2)`` with
    ``c = E sqrt(X / edf) = sqrt(2 / edf) Gamma((edf + 1) / 2) / Gamma(edf / 2)``. It tends to
    ``1 / sqrt(2 edf)`` (the form of paper Eq. 11 with ``edf = K - 1``) for large ``edf``; above ``edf = 1e4``
    it is evaluated from the expansion ``1 - c**2 = 1/(2 edf) - 1/(8 edf**2) - 1/(16 edf**3) + O(edf**-4)``,
    where the Gamma-function form loses its digits to cancellation.

    Parameters
    ----------
    edf : float or array_like
        Equivalent degrees of freedom (> 0), e.g. `ConfidenceIntervals.edf`.

    Returns
    -------
    float or ndarray
        Fractional (not percent) 1-sigma spread of the ADEV.

    Examples
    --------
    >>> round(float(adev_spread(1.0)), 4)  # one degree of freedom: sd of |Z|
    0.6028
    >>> round(float(adev_spread(5e5) * (2 * 5e5) ** 0.5), 6)
    1.0
    """
    from scipy.special import gammaln

    e = np.asarray(edf, dtype=float)
    if not np.all(np.isfinite(e)) or np.any(e <= 0):
        raise ValueError(f"edf must be finite and > 0, got min {np.min(e):g}")
    small = np.minimum(e, _SPREAD_SERIES_EDF)
    c = np.sqrt(2.0 / small) * np.exp(gammaln((small + 1) / 2) - gammaln(small / 2))
    exact = np.sqrt(1.0 - c**2)
    series = np.sqrt(1.0 / (2.0 * e) - 1.0 / (8.0 * e**2) - 1.0 / (16.0 * e**3))
    out = np.where(e <= _SPREAD_SERIES_EDF, exact, series)
    return float(out) if out.ndim == 0 else out


def chi2_interval(avar: float | np.ndarray, edf: float | np.ndarray, ci: float = 0.683) -> Interval:
    """Two-sided chi-squared confidence interval of a variance (NIST SP 1065 Eq. 45).

    ``low = avar * edf / chi2.ppf((1 + ci) / 2, edf)``, ``high = avar * edf / chi2.ppf((1 - ci) / 2, edf)``,
    treating ``edf * avar / sigma**2`` as chi-squared with ``edf`` degrees of freedom. Equal tail
    probabilities, so each bound is a median-unbiased one-sided limit.

    Parameters
    ----------
    avar : float or array_like
        Variance estimate(s), unit**2 (e.g. (deg/s)**2); non-negative.
    edf : float or array_like
        Equivalent degrees of freedom (> 0), broadcast against ``avar``.
    ci : float
        Confidence level in (0, 1); 0.683 is about 1 sigma (`ONE_SIGMA` is exactly erf(1/sqrt(2))).

    Returns
    -------
    Interval
        ``low`` and ``high`` in the unit of ``avar``, with the ``edf`` used.

    Examples
    --------
    >>> iv = chi2_interval(1.0, edf=10.0)
    >>> round(iv.low, 3), round(iv.high, 3)
    (0.698, 1.761)
    """
    ci = _check_ci(ci)
    v = np.asarray(avar, dtype=float)
    e = np.asarray(edf, dtype=float)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError("avar must be finite and non-negative")
    if not np.all(np.isfinite(e)) or np.any(e <= 0):
        raise ValueError(f"edf must be finite and > 0, got min {np.min(e):g}")
    low = v * e / chi2_ppf((1.0 + ci) / 2.0, e)
    high = v * e / chi2_ppf((1.0 - ci) / 2.0, e)
    if low.ndim == 0:
        return Interval(float(low), float(high), float(np.broadcast_to(e, low.shape)))
    return Interval(low, high, np.broadcast_to(e, low.shape).copy())

# ----------------------------------------------------------------------------------------------------------
# Confidence intervals of an AllanResult
# ----------------------------------------------------------------------------------------------------------

METHODS: tuple[str, ...] = ("greenhall", "simple", "eq11")


@dataclass(frozen=True)
class ConfidenceIntervals:
    """Chi-squared confidence intervals of an Allan variance curve.

    Attributes
    ----------
    tau : ndarray, shape (n_m,)
        Averaging times in s.
    m : ndarray of int64, shape (n_m,)
        Cluster sizes in samples.
    alpha : ndarray of int64, shaped like ``avar``
        Power-law exponent of the rate PSD used at each point.
    alpha_identified : ndarray of bool, shaped like ``avar``
        True where ``alpha`` came from `noise_id` with enough averages; False where it was given, or carried
        over from a smaller ``m``.
    edf : ndarray of float, shaped like ``avar``
        Equivalent degrees of freedom.
    avar_low, avar_high : ndarray, shaped like ``avar``
        Bounds of the Allan variance, unit**2.
    adev_low, adev_high : ndarray, shaped like ``avar``
        Bounds of the Allan deviation, unit (square roots of the variance bounds).
    ci : float
        Confidence level.
    method : str
        EDF method: ``"greenhall"``, ``"simple"`` or ``"eq11"``.
    phase_model : str
        Greenhall phase model (``"sampled"`` or ``"averaged"``), used by ``method="greenhall"``.
    """

    tau: np.ndarray
    m: np.ndarray
    alpha: np.ndarray
    alpha_identified: np.ndarray
    edf: np.ndarray
    avar_low: np.ndarray
    avar_high: np.ndarray
    adev_low: np.ndarray
    adev_high: np.ndarray
    ci: float
    method: str
    phase_model: str

    @property
    def dev_low(self) -> np.ndarray:
        """Lower bound of the deviation (``adev_low``, whichever statistic the result is)."""
        return self.adev_low

    @property
    def dev_high(self) -> np.ndarray:
        """Upper bound of the deviation (``adev_high``, whichever statistic the result is)."""
        return self.adev_high


def confidence_intervals(result, *, alpha=None, ci: float = 0.683, method: str = "greenhall",
                         y: np.ndarray | None = None, phase_model: str = "sampled") -> ConfidenceIntervals:
    """EDF-based chi-squared confidence intervals for every point of an Allan variance curve.

    Parameters
    ----------
    result : AllanResult or DeviationResult
        From `imuavar.allan_variance` (uses ``m``, ``n_samples``, ``avar``, ``overlapping``, ``n_terms``,
        ``tau``) or from the deviation family (`imuavar.hadamard_variance` and the others; uses ``variance``
        and ``statistic``: Greenhall's EDF with ``d = 3`` for the Hadamard, ``d = 2``, ``F = 1`` for the
        modified and time variances, `imuavar.edf_totvar` for the total variance). The phase has
        ``n_samples + 1`` points. The ``avar_*``/``adev_*`` bounds are those of the result's variance and
        deviation (also ``dev_low``, ``dev_high``), in its units (unit x s for the time deviation).
    alpha : None, int or array_like of int
        Power-law exponent of the rate PSD (-2..2, see `NOISE_NAMES`): one value, one per ``m`` (shape
        ``(n_m,)``) or per ``m`` and axis (shaped like ``result.avar``). None identifies it per ``m`` and axis
        with `noise_id`, which needs ``y``.
    ci : float
        Confidence level in (0, 1).
    method : {"greenhall", "simple", "eq11"}
        ``"greenhall"``: `edf_greenhall` (d = 2, the result's overlapping flag). ``"simple"``: `edf_simple`
        (NIST SP 1065 Table 5 for overlapping results). ``"eq11"``: ``edf = n_terms``, the independent-
        difference assumption behind paper Eq. (11); optimistic, and grossly so for overlapping results.
    y : array_like, optional
        The rate data ``result`` was computed from, shape ``(n_samples,)`` or ``(n_samples, n_axes)``; needed
        only when ``alpha`` is None.
    phase_model : {"sampled", "averaged"}
        Passed to `edf_greenhall`. ``"sampled"`` (default) is exact for rate data whose phase is a cumulative
        sum; ``"averaged"`` reproduces Stable32 and allantools.

    Returns
    -------
    ConfidenceIntervals
        ``edf``, ``avar_low``/``avar_high`` (unit**2) and ``adev_low``/``adev_high`` (unit), shaped like
        ``result.avar``.

    Examples
    --------
    >>> import numpy as np
    >>> from imuavar import allan_variance
    >>> y = np.random.default_rng(0).normal(size=4096)  # white rate noise
    >>> res = allan_variance(y, 1.0)
    >>> ci = confidence_intervals(res, alpha=0)
    >>> bool(np.all((ci.adev_low < res.adev) & (res.adev < ci.adev_high)))
    True
    """
    from ..avar import AllanResult
    from ..deviations import DeviationResult

    if not isinstance(result, (AllanResult, DeviationResult)):
        raise TypeError(f"result must be an AllanResult (from imuavar.allan_variance) or a DeviationResult (from "
                        f"imuavar.hadamard_variance and the others), got {type(result).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if phase_model not in ("averaged", "sampled"):
        raise ValueError(f"phase_model must be 'averaged' or 'sampled', got {phase_model!r}")
    ci = _check_ci(ci)
    statistic = getattr(result, "statistic", "avar")
    avar = np.asarray(result.variance, dtype=float)
    sizes = np.asarray(result.m, dtype=np.int64)
    avar2 = avar.reshape(sizes.size, -1)
    n_axes = avar2.shape[1]
    n_phase = int(result.n_samples) + 1
    if alpha is None:
        if y is None:
            raise ValueError("alpha is None, so the noise type must be identified from the data: pass y (the rate "
                             "samples the result came from) or give alpha explicitly")
        data = y.reshape(y.shape[0], -1) if hasattr(y, "__dask_graph__") else as_rate_array(y)  # dask: in blocks
        if data.shape != (int(result.n_samples), n_axes):
            raise ValueError(f"y has shape {np.shape(y)} but the result is for {result.n_samples} samples x "
                             f"{n_axes} axes")
        ident = noise_id(data, sizes, result.fs)
        alphas = ident.alpha
        identified = np.broadcast_to(ident.identified[:, None], alphas.shape).copy()
    else:
        a = np.asarray(alpha)
        if a.ndim == 0:
            alphas = np.full(avar2.shape, a)
        elif a.shape == (sizes.size,):
            alphas = np.repeat(a[:, None], n_axes, axis=1)
        elif a.shape == avar.shape:
            alphas = a.reshape(avar2.shape)
        else:
            raise ValueError(f"alpha of shape {a.shape} matches neither the {sizes.size} cluster sizes nor the "
                             f"result's avar shape {avar.shape}")
        if not np.issubdtype(alphas.dtype, np.number) or np.any(alphas != np.round(alphas)):
            raise ValueError(f"alpha must hold integer power-law exponents, got {np.unique(alphas)}")
        alphas = alphas.astype(np.int64)
        for val in np.unique(alphas):
            _check_alpha(val)
        identified = np.zeros(avar2.shape, dtype=bool)
    def edf_one(a: int, i: int) -> float:
        if method == "eq11":
            return float(result.n_terms[i])
        if statistic != "avar":
            from .._deviation_edf import deviation_edf

            return deviation_edf(statistic, a, int(sizes[i]), n_phase, method=method, phase_model=phase_model)
        if method == "simple":
            return edf_simple(n_phase, int(sizes[i]), a, overlapping=bool(result.overlapping))
        return edf_greenhall(a, 2, int(sizes[i]), n_phase, overlapping=bool(result.overlapping),
                             phase_model=phase_model)

    edf = np.full(avar2.shape, np.nan)
    for a in np.unique(alphas):
        rows = np.flatnonzero((alphas == a).any(axis=1))
        per_row = np.full(sizes.size, np.nan)
        for i in rows:
            try:
                per_row[i] = edf_one(int(a), int(i))
            except ValueError as err:
                raise ValueError(f"EDF at m = {sizes[i]} (tau = {result.tau[i]:g} s, alpha = {a}): {err}") \
                    from None
        edf = np.where(alphas == a, per_row[:, None], edf)
    iv = chi2_interval(avar2, edf, ci)
    shape = avar.shape

    def back(arr):
        return np.asarray(arr).reshape(shape)

    return ConfidenceIntervals(tau=np.asarray(result.tau), m=sizes, alpha=back(alphas.copy()),
                               alpha_identified=back(identified), edf=back(edf), avar_low=back(iv.low),
                               avar_high=back(iv.high), adev_low=back(np.sqrt(iv.low)),
                               adev_high=back(np.sqrt(iv.high)), ci=ci, method=method, phase_model=phase_model)
