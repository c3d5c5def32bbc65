"""Noise coefficients from an Allan variance curve: `fit_noise` over interchangeable methods.

The model is the sum of independent terms of `imuavar.model` (IEEE Std 952-1997 Annex C; paper Table 1 and
Eq. 10)

    sigma**2(tau) = 3 Q**2 / tau**2 + N**2 / tau + (2 ln 2 / pi) B**2 + K**2 tau / 3 + R**2 tau**2 / 2
                    [+ first-order Gauss-Markov (El-Sheimy, Hou & Niu, IEEE TIM 57(1) 2008)],

with the coefficients in the rate's unit ``u``: Q in u*s, N in u/sqrt(Hz) (= u*s**0.5), B in u, K in
u/sqrt(s), R in u/s (`imuavar.units` converts them to SI and to quoted units, and states the PSD convention).

`fit_noise(result, method=...)` is one front over the methods (in the manner of astropy's LombScargle
``method=``), each in its own module and all returning a `NoiseFit` per axis:

* ``"wls"`` (`imuavar.fit._wls`): generalised least squares of all terms at once, weighted by the model
  covariance of the AVAR estimates;
* ``"slopes"`` (`imuavar.fit._slopes`): the IEEE Std 952 slope-line read-off;
* ``"minimum"`` (`imuavar.fit._minimum`): the paper's bias-instability read-off, the curve's minimum / 0.6643.

For ``"wls"`` the tau range is by default chosen where the model describes the curve (``tau_range="auto"``,
`imuavar.fit._auto` over `imuavar.fit._window`: spectral lines modelled, a filter's negative 1/tau**2 term,
short taus no model describes left out, a Gauss-Markov hump by a likelihood-ratio test, and the misfit rule), and
`NoiseFit.window` says what was done. The points a method sees are otherwise chosen in one place
(`imuavar.fit._curve.choose_points`). `scripts/validate_fit.py`
compares the methods on simulated records with known truth. The Kalibr export is `imuavar.export`
(`to_kalibr_yaml`, re-exported here).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Literal

import numpy as np

from .. import units as _units
from .._distributions import chi2_sf
from .._threads import single_blas_thread
from .._validation import check_bool, check_int, check_real
from ..accuracy import avar_covariance, noise_id
from ..avar import AllanResult
from ..export import to_kalibr_yaml
from ..model import ADEV_SLOPE, BI_FACTOR, READ_TAU, TERMS, avar_model
from ._auto import fit_real
from ._curve import check_curve, check_result, choose_points, per_axis, range_note, thin_grid
from ._minimum import fit_minimum
from ._results import FitWindow, NoiseFit, NoiseFits, Term
from ._slopes import fit_slopes, loglog_slope
from ._window import MISFIT_P
from ._wls import check_enough_points, fit_wls

__all__ = [
    "ADEV_SLOPE",
    "BI_FACTOR",
    "FitWindow",
    "METHODS",
    "NoiseFit",
    "NoiseFits",
    "READ_TAU",
    "TERMS",
    "Term",
    "avar_covariance",
    "avar_model",
    "fit_noise",
    "loglog_slope",
    "to_kalibr_yaml",
]

Method = Literal["wls", "slopes", "minimum"]
Covariance = Literal["model", "diagonal"]
Sampling = Literal["point", "integral"]

METHODS: tuple[str, ...] = ("wls", "slopes", "minimum")
"""The fitting methods of `fit_noise`."""


def fit_noise(result: AllanResult, method: Method = "wls", *, axis: int | None = None,
              unit: str | Sequence[str | None] | None = None, scale: float | Sequence[float] = 1.0,
              terms: Iterable[str] = TERMS, gauss_markov: bool | None = None, covariance: Covariance = "model",
              min_z: float = 0.0, sampling: Sampling = "point",
              tau_range: tuple[float, float] | Literal["auto"] | None = "auto",
              slope_tolerance: float = 0.125, y: np.ndarray | None = None, max_iter: int = 20
              ) -> NoiseFit | NoiseFits:
    """Fit the IEEE Std 952 noise terms to an Allan variance curve.

    Parameters
    ----------
    result : AllanResult
        From `imuavar.allan_variance` (any estimator and grid). AVAR in u**2 for a rate in u.
    method : {"wls", "slopes", "minimum"}
        ``"wls"``: generalised least squares of all terms with non-negative coefficients (`imuavar.fit._wls`).
        ``"slopes"``: IEEE Std 952 slope-line read-off (`imuavar.fit._slopes`). ``"minimum"``: the paper's
        bias-instability read-off, the curve's minimum ADEV / 0.6643 (`imuavar.fit._minimum`; B only).
    axis : int, optional
        Fit this axis of a multi-axis result only (returns a `NoiseFit`). None: every axis.
    unit : str or sequence of str, optional
        Rate unit after ``scale``, one of `imuavar.units.RATE_UNITS` (``"deg/s"``, ``"rad/s"``, ``"deg/h"``,
        ``"m/s^2"``, ``"g"``, ``"mg"``), or one per axis; None carries no unit (no SI conversion).
    scale : float or sequence of float
        Factor from the result's unit to ``unit`` (e.g. ``1/131`` for MPU-9250 gyro counts to deg/s): the AVAR
        is multiplied by ``scale**2`` before fitting.
    terms : iterable of str
        Terms to fit, a subset of ``("Q", "N", "B", "K", "R")``.
    gauss_markov : bool, optional
        A first-order Gauss-Markov term (``"wls"`` only): its standard deviation ``GM_sigma`` (u) and
        correlation time ``GM_tau`` (s, profiled over the fitted tau range). None (default): with
        ``tau_range="auto"`` a likelihood-ratio test at 0.01 adds it when the curve asks for it (a hump), else
        not; True/False forces it in or out.
    covariance : {"model", "diagonal"}
        ``"wls"`` weighting: the full covariance of the AVAR estimates implied by the fitted model
        (`avar_covariance`) or its diagonal from the EDF of each point's dominant noise type
        (`imuavar.accuracy.edf_greenhall`), ignoring the correlation between cluster sizes (its intervals are
        then too narrow).
    min_z : float
        ``"wls"``: terms the non-negative fit puts at 0 are dropped (the data do not support them); with
        ``min_z > 0`` a term whose squared coefficient is less than ``min_z`` standard errors from 0 is
        dropped too, one at a time, and the rest refitted. The default 0 keeps weak terms (flagged "not
        resolved" in their note when under 2 standard errors): dropping a real but weak rate random walk
        biases the others and leaves no estimate. A dropped term has value NaN and ``[low, high] =
        [0, 68 % upper bound]``.
    sampling : {"point", "integral"}
        ``"wls"`` model of the curve. ``"point"``: the rate samples are point samples of noise band-limited to
        fs/2, and the model is the exact AVAR of that sampled process (`avar_model` with ``fs``; it differs
        from Table 1 only within a few samples: bias instability +18.9 % at one sample). ``"integral"``:
        each sample is the rate's average over 1/fs, for which the continuous-time formulas of paper Table 1
        are exact.
    tau_range : "auto", (float, float) or None
        ``"wls"``: the averaging times fitted. ``"auto"`` (default) finds the range where the model describes
        the curve by itself (`imuavar.fit._auto.fit_real`): with ``y``, narrow spectral lines are found in the
        periodogram and their AVAR taken out of the curve; a low-pass or decimation filter's signature (a
        negative 1/tau**2 term) is modelled; short taus the model still cannot describe are left out by a
        leave-out test; a Gauss-Markov hump is added when a likelihood-ratio test asks for it. A pair fits
        only ``tau_range[0] <= tau <= tau_range[1]`` (s) with the same modelling; None fits the whole curve
        with the five terms alone. In all three the misfit rule is applied (`NoiseFit.window` says where, what
        was left out or modelled and why): under a misfit the 68 % intervals are widened by the Birge ratio,
        or withheld when the model leaves the data's band. ``"slopes"`` and ``"minimum"`` read the whole
        curve for ``"auto"``; a pair restricts them. A curve with more than
        twice the points of the ``"log"`` grid (e.g. ``grid="all"``) is first thinned to about 10 log-spaced
        cluster sizes per decade, and ``notes`` says so.
    slope_tolerance : float
        ``"slopes"``: a pair of neighbouring points belongs to a term's region when the ADEV slope between
        them is within this of the term's slope; 0.125 is a quarter of the spacing of the slopes (-1, -1/2, 0,
        1/2, 1), so the regions of different terms never overlap. The longest run of such pairs is used.
    y : array_like, optional
        The rate data of ``result`` (shape (n_samples,) or (n_samples, n_axes)); if given, the noise type of
        each tau for the EDF comes from the lag-1 autocorrelation (`imuavar.accuracy.noise_id`, Riley &
        Greenhall 2004), else from the local slope of the curve (first pass) and the fitted model.
    max_iter : int
        ``"wls"``: most reweighting iterations (>= 1).

    Returns
    -------
    NoiseFit or NoiseFits
        A `NoiseFit` for a 1-D result or when ``axis`` is given; a `NoiseFits` (sequence of one `NoiseFit` per
        axis) otherwise. Coefficients are in ``unit``: Q in u*s, N in u/sqrt(Hz), B in u, K in u/sqrt(s), R in
        u/s; terms that were not found or were dropped are NaN with the reason in ``Term.note``.

    Raises
    ------
    ValueError
        For a non-finite, negative or all-zero AVAR (naming the tau index and axis), fewer points than the
        model has parameters, an unknown method, term or unit, or ``y`` not matching the result.
    TypeError
        For a ``result`` that is not an `AllanResult`, or an option of the wrong type.

    Examples
    --------
    >>> from imuavar import allan_variance
    >>> from imuavar.simulate import NoiseModel
    >>> y = NoiseModel(N=0.01, B=0.002).simulate(2**14, 100.0, rng=1)
    >>> result = allan_variance(y, 100.0, "log")
    >>> fit = fit_noise(result, "wls", unit="deg/s")
    >>> round(fit.N / 0.01, 2)  # white-noise density recovered to about 1 %
    1.0
    >>> floor = fit_noise(result, "minimum", unit="deg/s")  # the paper's read-off: B only
    >>> floor.active, floor.terms["B"].unit
    (('B',), 'deg/s')
    """
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(repr(m) for m in METHODS)}, got {method!r}")
    if covariance not in ("model", "diagonal"):
        raise ValueError(f"covariance must be 'model' or 'diagonal', got {covariance!r}")
    if isinstance(terms, str):
        terms = tuple(terms)
    names = list(dict.fromkeys(terms))
    unknown = [t for t in names if t not in TERMS]
    if unknown or not names:
        raise ValueError(f"terms must be a non-empty subset of {TERMS}, got {list(terms)!r}")
    names = [t for t in TERMS if t in names]
    if gauss_markov is not None:
        gauss_markov = check_bool(gauss_markov, "gauss_markov")
    if gauss_markov and method != "wls":
        raise ValueError("gauss_markov=True needs method='wls' (a Gauss-Markov term has no slope region)")
    min_z = check_real(min_z, "min_z")
    if not (math.isfinite(min_z) and min_z >= 0):
        raise ValueError(f"min_z must be a finite number >= 0, got {min_z}")
    slope_tolerance = check_real(slope_tolerance, "slope_tolerance")
    if not (0 < slope_tolerance < 0.5):
        raise ValueError(f"slope_tolerance must be in (0, 0.5), got {slope_tolerance}")
    max_iter = check_int(max_iter, "max_iter", 1)
    if sampling not in ("point", "integral"):
        raise ValueError(f"sampling must be 'point' or 'integral', got {sampling!r}")
    tau_range = _check_tau_range(tau_range)
    if isinstance(tau_range, str) and method != "wls":
        tau_range = None
    check_result(result)
    fitted, thinned = thin_grid(result)
    tau, avar_all = check_result(fitted)
    avar2 = avar_all.reshape(tau.size, -1)
    n_axes = avar2.shape[1]
    if axis is not None:
        axis = check_int(axis, "axis")
        if not (0 <= axis < n_axes):
            raise ValueError(f"axis {axis} is out of range for a result with {n_axes} axes")
    units_list = per_axis(unit, n_axes, "unit")
    scales = per_axis(scale, n_axes, "scale")
    for u in units_list:
        if u is not None and not isinstance(u, str):
            raise TypeError(f"unit must be a unit name such as 'deg/s' or 'm/s^2', got {u!r}")
        _units.sensor_kind(u)
    for s in scales:
        if not (math.isfinite(check_real(s, "scale")) and float(s) > 0):
            raise ValueError(f"scale must be a positive, finite factor, got {s}")
    alpha_all = None
    if y is not None:
        data = (y.reshape(y.shape[0], -1) if hasattr(y, "__dask_graph__")  # identified in blocks, never loaded
                else np.asarray(y, dtype=float).reshape(np.shape(y)[0], -1))
        if data.shape != (result.n_samples, n_axes):
            raise ValueError(f"y has shape {np.shape(y)} but the result is for {result.n_samples} samples x "
                             f"{n_axes} axes")
        alpha_all = np.asarray(noise_id(data, fitted.m, fitted.fs).alpha).reshape(tau.size, n_axes)
    with single_blas_thread():  # small matrices: BLAS threads cost more than they save (imuavar._threads)
        fits = [_fit_axis(j, fitted, tau, avar2[:, j] * float(scales[j]) ** 2, n_axes, units_list[j],
                          None if y is None else data[:, j], None if alpha_all is None else alpha_all[:, j],
                          thinned, method, names, covariance, gauss_markov, min_z, sampling, tau_range,
                          slope_tolerance, max_iter)
                for j in (range(n_axes) if axis is None else [axis])]
    if np.ndim(result.avar) == 1 or axis is not None:
        return fits[0]
    return NoiseFits(tuple(fits))


def _fit_axis(j, fitted, tau, avar, n_axes, unit, y, alpha, thinned, method, names, covariance, gauss_markov,
              min_z, sampling, tau_range, slope_tolerance, max_iter) -> NoiseFit:
    """One axis of `fit_noise` (its arguments checked there)."""
    label = "" if n_axes == 1 else f"[:, {j}]"
    check_curve(tau, avar, label)
    axis = None if n_axes == 1 else j
    notes = [thinned] if thinned else []
    window = None
    if method == "wls" and tau_range is not None:
        keep = np.ones(tau.size, bool) if isinstance(tau_range, str) else (tau >= tau_range[0]) & (tau <= tau_range[1])
        if not keep.any():
            raise ValueError(f"tau_range ({tau_range[0]:g}, {tau_range[1]:g}) s contains none of the curve's tau "
                             f"({tau[0]:g}..{tau[-1]:g} s)")
        if not keep.all():
            notes.append(range_note(tau, keep))
        check_enough_points(int(keep.sum()), names, bool(gauss_markov))
        real = fit_real(replace(fitted, avar=avar), y, unit, alpha_data=alpha, terms=names,
                        tau_range=None if isinstance(tau_range, str) else tau_range, gauss_markov=gauss_markov)
        window = real.fit.window
        if covariance == "model" and sampling == "point" and min_z == 0:
            return replace(real.fit, axis=axis, notes=(*notes, *(message for _, message in window.findings)))
        notes.append(f"window from the automatic rule (tau {window.tau_min:.3g}-{window.tau_max:.4g} s); the fit "
                     f"in it by covariance={covariance!r}, sampling={sampling!r}, min_z={min_z:g}, without the "
                     "filter and spectral-feature modelling")
    points = tau_range if window is None else (window.tau_min, window.tau_max)
    curve = choose_points(fitted, tau, avar, unit=unit, axis=axis, alpha_data=alpha, tau_range=points,
                          sampling=sampling, notes=notes)
    if method == "wls":
        fit = fit_wls(curve, names, covariance=covariance, gauss_markov=bool(gauss_markov), min_z=min_z,
                      max_iter=max_iter)
        return replace(fit, window=_whole_window(fit, window))
    if method == "slopes":
        return fit_slopes(curve, names, slope_tolerance=slope_tolerance)
    return fit_minimum(curve, names)


def _whole_window(fit: NoiseFit, auto: FitWindow | None) -> FitWindow:
    """The `FitWindow` of a plain generalised least-squares fit (no filter or feature modelling): the misfit
    is its chi-squared test alone."""
    p = float(chi2_sf(fit.chi2, fit.dof)) if fit.dof > 0 else 1.0
    birge = math.sqrt(fit.chi2 / fit.dof) if fit.dof > 0 else math.nan
    misfit = bool(p < MISFIT_P)
    findings = ()
    if misfit:
        findings = (("warning", f"MISFIT: chi2 = {fit.chi2:.1f} for {fit.dof} degrees of freedom (p = {p:.1g}); "
                                "the fitted terms do not explain this curve"),)
    left_out = () if auto is None else auto.left_out
    return FitWindow(tau_min=float(fit.tau[0]), tau_max=float(fit.tau[-1]),
                     chosen="whole curve" if auto is None else "auto", left_out=left_out, misfit=misfit,
                     p_value=p, birge=birge, findings=findings)


def _check_tau_range(tau_range) -> tuple[float, float] | str | None:
    if tau_range is None:
        return None
    if isinstance(tau_range, str) and tau_range == "auto":
        return "auto"
    if isinstance(tau_range, str) or np.ndim(tau_range) != 1 or len(tau_range) != 2:
        raise ValueError(f"tau_range must be 'auto', None or (tau_min, tau_max) in s with tau_min <= tau_max, got "
                         f"{tau_range!r}")
    low, high = (check_real(v, "tau_range") for v in tau_range)
    if not low <= high:
        raise ValueError(f"tau_range must be 'auto', None or (tau_min, tau_max) in s with tau_min <= tau_max, got "
                         f"{tau_range!r}")
    return low, high
