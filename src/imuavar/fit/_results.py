"""Results of `imuavar.fit.fit_noise`: one fitted coefficient (`Term`), one axis (`NoiseFit`), several axes."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from .. import units as _units
from ..model import TERMS, avar_from_line_spectrum, avar_model

UnitSystem = Literal["input", "si", "quoted"]

#: A kept ``"wls"`` term whose squared coefficient is fewer standard errors than this from 0 is not resolved.
RESOLVED_Z = 2.0

#: The note of every slope read-off's term (method ``"slopes"``): what its 68 % interval leaves out.
READOFF_INTERVAL_NOTE = ("its 68 % interval is the sampling error of the points read only; it omits the "
                         "read-off's bias where two terms' slopes cross")

#: What a term marked `unresolved_label` means, said once beside a table or plot of several.
UNRESOLVED_MEANING = (f"not resolved: kept in the fit, but its squared coefficient is within {RESOLVED_Z:g} "
                      "standard errors of 0, so the data do not tell it from 0")


def dropped_note(why: str, bounded: bool = True) -> str:
    """The note of a term dropped from a ``"wls"`` fit, ``why`` it was: its row's ``high`` holds the bound, in
    the row's unit (a number here would be in the fit's input unit, beside a row in another); a Gauss-Markov
    sigma dropped without a correlation time has none (``bounded=False``).

    Examples
    --------
    >>> dropped_note("the best non-negative fit puts it at 0")
    'dropped: the best non-negative fit puts it at 0; [low, high] = [0, its 68 % upper bound]'
    """
    bound = "its 68 % upper bound" if bounded else "no upper bound: no correlation time to bound it at"
    return f"dropped: {why}; [low, high] = [0, {bound}]"


def unresolved_label(z: float) -> str:
    """The doubt on a term kept but not resolved (`Term.resolved`), as its note, its table row, its plot line
    and imu.yaml say it: its squared coefficient is ``z`` standard errors from 0.

    Examples
    --------
    >>> unresolved_label(1.2104)
    'not resolved: 1.21 standard errors from 0 (< 2)'
    """
    return f"not resolved: {z:.2f} standard errors from 0 (< {RESOLVED_Z:g})"


@dataclass(frozen=True)
class Term:
    """One fitted noise coefficient.

    Attributes
    ----------
    name : str
        ``"Q"``, ``"N"``, ``"B"``, ``"K"``, ``"R"``, or ``"GM_sigma"``/``"GM_tau"``.
    value : float
        The estimate, in `unit`; NaN if the term was not found or was dropped (`note` says why).
    low, high : float
        A 68 % interval, in `unit` (`NoiseFit` says how it is made). For a ``"wls"`` term that was dropped,
        ``[0, 68 % upper bound]`` while `value` is NaN.
    unit : str
        Unit of value, low and high.
    tau_range : tuple of float
        Averaging times (s) the estimate rests on: the slope region read (``"slopes"``), or where the term
        makes up at least 20 % of the fitted AVAR (``"wls"``); NaNs if none.
    note : str
        Why the value is NaN, or a caveat; empty otherwise.
    z : float
        The squared coefficient's distance from 0 in its standard errors at the estimate (a kept ``"wls"``
        term); NaN where no such test was made (other methods, dropped terms).
    """

    name: str
    value: float
    low: float
    high: float
    unit: str
    tau_range: tuple[float, float] = (math.nan, math.nan)
    note: str = ""
    z: float = math.nan

    @property
    def resolved(self) -> bool:
        """False for a term kept with a value whose squared coefficient is within `RESOLVED_Z` standard errors
        of 0 (`unresolved_label` says it); True otherwise, also where no test was made."""
        return not (math.isfinite(self.value) and self.z < RESOLVED_Z)

    @property
    def doubt(self) -> str:
        """`unresolved_label` of a term that is not `resolved`, else ``""``."""
        return "" if self.resolved else unresolved_label(self.z)

    def scaled(self, factor: float, unit: str) -> Term:
        """The same term with value, low and high multiplied by ``factor``, in ``unit``."""
        return replace(self, value=self.value * factor, low=self.low * factor, high=self.high * factor, unit=unit)


_NAN_RANGE = (math.nan, math.nan)


BIRGE_WIDENED = "widened by the Birge ratio"


def birge_factor(birge: float) -> float:
    """The factor a misfit's 68 % intervals are widened by: the Birge ratio ``sqrt(chi2 / dof)``, at least 1 (a
    curve that fits better than its errors say does not narrow them).

    Examples
    --------
    >>> birge_factor(1.48), birge_factor(0.9)
    (1.48, 1.0)
    """
    return max(birge, 1.0)


def interval_note(misfit: bool, outside_band: bool, birge: float, start_factor: float = 1.0) -> str:
    """What a fit's verdict did to its 68 % intervals (`FitWindow.intervals`): ``"withheld"`` (the model leaves
    the data's band), ``"widened by the Birge ratio ..."`` (the chi-squared test fails), ``"as fitted"``; and
    ``"N's widened by ... for the start's bias"`` where ``start_factor`` > 1.

    Examples
    --------
    >>> interval_note(True, False, 1.48, 2.69)
    "widened by the Birge ratio 1.48; N's widened by 2.69 for the start's bias"
    >>> interval_note(False, False, 0.9)
    'as fitted'
    """
    start = f"N's widened by {start_factor:.3g} for the start's bias" if start_factor > 1.0 else ""
    if misfit and outside_band:
        return "withheld"
    if misfit:
        return f"{BIRGE_WIDENED} {birge_factor(birge):.3g}" + (f"; {start}" if start else "")
    return start or "as fitted"


@dataclass(frozen=True)
class FitWindow:
    """Where a fit was made and whether the model describes the curve there (`imuavar.fit.fit_noise`).

    Attributes
    ----------
    tau_min, tau_max : float
        The averaging times fitted, s (inclusive).
    chosen : {"auto", "tau_range", "whole curve"}
        How: by the automatic rule (``tau_range="auto"``, `imuavar.fit._window`), by the user's tau range, or
        the whole curve.
    left_out : tuple of str
        Points left out of the fit, each with its tau range (s) and why.
    modelled : tuple of str
        Signatures beyond the five terms that were modelled (spectral lines, a filter's 1/tau**2 term, a
        Gauss-Markov hump).
    misfit : bool
        The model does not describe the curve in the window: the chi-squared test fails (p < 1e-3) or the
        model leaves the data's 99 % band at two neighbouring precise points.
    outside_band : bool
        The model leaves that band: the values are not a result and their intervals are withheld.
    p_value, birge : float
        The chi-squared test's p value and the Birge ratio ``sqrt(chi2 / dof)``.
    outside_tau : tuple of float
        The taus (s) where the model leaves the band.
    intervals : str
        What the misfit and the window's start did to the 68 % intervals: ``"as fitted"``, ``"widened by the
        Birge ratio ..."``, ``"withheld"``, and ``"N's widened by ... for the start's bias"`` (alone or after
        the Birge ratio) where the stability test's last pair estimates a bias of N at the window's start
        (`interval_note`; `intervals_of` gives one term's part).
    start_factor : float
        The factor N's interval was widened by for the start's bias (1: not widened).
    findings : tuple of (str, str)
        (level, message) pairs for the user, level ``"warning"`` for a misfit, else ``"note"``.
    feature_avar : tuple of float
        The spectral features' AVAR (u**2) at the fitted taus, taken out of the curve before the fit (empty if
        none): ``model_avar + feature_avar`` is the model of the measured curve there.
    filter_c : float
        The fitted filter term's squared coefficient ``F**2`` (u**2 s**2; 0 if none), whose AVAR is
        ``-3 F**2 / tau**2``, whether or not it is resolved.
    feature_freqs, feature_power : tuple of float
        The spectral features' periodogram bins (Hz) and excess variance (u**2) taken out of the curve, whose
        AVAR at any tau is `imuavar.model.avar_from_line_spectrum`'s.
    """

    tau_min: float
    tau_max: float
    chosen: str
    left_out: tuple[str, ...] = ()
    modelled: tuple[str, ...] = ()
    misfit: bool = False
    outside_band: bool = False
    p_value: float = math.nan
    birge: float = math.nan
    outside_tau: tuple[float, ...] = ()
    intervals: str = "as fitted"
    start_factor: float = 1.0
    findings: tuple[tuple[str, str], ...] = ()
    feature_avar: tuple[float, ...] = ()
    filter_c: float = 0.0
    feature_freqs: tuple[float, ...] = ()
    feature_power: tuple[float, ...] = ()

    def extra_avar(self, tau: np.ndarray, fs: float) -> np.ndarray:
        """The AVAR (u**2) at ``tau`` (s, whole samples at ``fs`` Hz) of what the window modelled beyond the
        noise terms: the filter term and the spectral features."""
        tau = np.asarray(tau, dtype=float)
        out = -3.0 * self.filter_c / tau**2
        if self.feature_freqs:
            out = out + avar_from_line_spectrum(np.atleast_1d(tau), fs, np.asarray(self.feature_freqs),
                                                np.asarray(self.feature_power)).reshape(tau.shape)
        return out

    def intervals_of(self, term: str) -> str:
        """What was done to ``term``'s 68 % interval: `intervals`, but for N's widening for the start's bias,
        which no other term's has."""
        if term == "N" or self.start_factor <= 1.0:
            return self.intervals
        return interval_note(self.misfit, self.outside_band, self.birge)

    @property
    def birge_widened(self) -> bool:
        """The intervals were widened by the Birge ratio (a misfit inside the data's band, `interval_note`)."""
        return self.intervals.startswith(BIRGE_WIDENED)

    @property
    def birge_factor(self) -> float:
        """The factor the intervals were widened by where `birge_widened` (`birge_factor`)."""
        return birge_factor(self.birge)

    def as_dict(self) -> dict:
        """The window as plain JSON types (summary.json's ``window``)."""
        return {"tau_min_s": self.tau_min, "tau_max_s": self.tau_max, "chosen": self.chosen,
                "left_out": list(self.left_out), "modelled": list(self.modelled), "misfit": self.misfit,
                "outside_band": self.outside_band, "p_value": self.p_value, "birge_ratio": self.birge,
                "outside_band_tau_s": list(self.outside_tau), "intervals": self.intervals,
                "n_start_factor": self.start_factor}


@dataclass(frozen=True, eq=False)
class NoiseFit:
    """Noise coefficients of one axis, from `fit_noise`.

    ``Q``, ``N``, ``B``, ``K``, ``R`` (properties) are the estimates in the input's units: Q in u*s, N in
    u/sqrt(Hz) (u*s**0.5), B in u, K in u/sqrt(s), R in u/s for a rate in ``u`` (`unit`). Their 68 % intervals
    and notes are in `terms`. For ``"wls"`` the interval is on the squared coefficient ``c`` and mapped
    through the square root: the values ``x >= 0`` with ``|c_hat - x| <= se(x)``, where ``se(x)`` is the
    generalised least-squares standard error with the AVAR covariance evaluated at ``c = x`` (inverting the
    +-1 se test; it extends further above than below, as the skewed sampling distribution of a coefficient
    set by few-EDF points needs). For ``"slopes"`` it is ``exp(+-se)`` on the read-off, ``se`` the standard
    error of the log intercept from each point's EDF (``Var ln ADEV = 1 / (2 edf)``), ignoring the
    correlation between points. For ``"minimum"`` (B only) it is the chi-squared interval of the minimum's
    AVAR, mapped through the square root.

    Attributes
    ----------
    method : str
        ``"wls"``, ``"slopes"`` or ``"minimum"`` (`imuavar.fit.METHODS`).
    term_list : tuple of Term
        Every term, Q, N, B, K, R (and GM_sigma, GM_tau with ``gauss_markov=True``).
    unit : str or None
        Rate unit of the input after ``scale`` (None: unnamed, no SI conversion).
    axis : int or None
        Axis of the `AllanResult` (None for 1-D input).
    notes : tuple of str
        Dropped terms with reasons, fit diagnostics.
    tau : ndarray
        Averaging times fitted, s.
    avar : ndarray
        The AVAR fitted, u**2.
    model_avar : ndarray
        The fitted model at `tau` (terms that are NaN count as 0), u**2.
    chi2 : float
        Generalised chi-squared of the final fit (``"wls"``; NaN for ``"slopes"``).
    dof : int
        Points minus fitted parameters (``"wls"``).
    covariance : str
        Weighting of the final fit: ``"model"``, ``"diagonal"``, or ``"none"`` (``"slopes"``).
    active : tuple of str
        Terms kept in the final fit (``"GM"`` for a Gauss-Markov term).
    coef_cov : ndarray
        Covariance of the squared coefficients of `active` (``"wls"``), in their units squared, at the fitted
        Gauss-Markov correlation time (the terms' 68 % intervals also carry that time's uncertainty).
    fs : float
        Sampling frequency of the data, Hz.
    n_samples : int
        Samples of the record.
    estimator : str
        ``AllanResult.method`` of the input.
    sampling : str
        ``"point"`` or ``"integral"``: which AVAR model `predict` evaluates (see `fit_noise`).
    window : FitWindow or None
        The tau range fitted, what was left out or modelled and why, and the misfit verdict (``"wls"``).
    """

    method: str
    term_list: tuple[Term, ...]
    unit: str | None
    axis: int | None
    notes: tuple[str, ...]
    tau: np.ndarray
    avar: np.ndarray
    model_avar: np.ndarray
    chi2: float
    dof: int
    covariance: str
    active: tuple[str, ...]
    coef_cov: np.ndarray = field(repr=False)
    fs: float
    n_samples: int
    estimator: str
    sampling: str = "point"
    window: FitWindow | None = None

    @property
    def terms(self) -> dict[str, Term]:
        """Terms by name."""
        return {t.name: t for t in self.term_list}

    @property
    def Q(self) -> float:  # noqa: N802 - IEEE Std 952 symbol
        """Quantization coefficient, u*s."""
        return self.terms["Q"].value

    @property
    def N(self) -> float:  # noqa: N802
        """Angle/velocity random walk, u/sqrt(Hz) (IEEE Std 952, two-sided)."""
        return self.terms["N"].value

    @property
    def B(self) -> float:  # noqa: N802
        """Bias instability, u."""
        return self.terms["B"].value

    @property
    def K(self) -> float:  # noqa: N802
        """Rate random walk, u/sqrt(s)."""
        return self.terms["K"].value

    @property
    def R(self) -> float:  # noqa: N802
        """Rate ramp, u/s."""
        return self.terms["R"].value

    @property
    def kind(self) -> str | None:
        """``"gyro"``, ``"accel"`` or None, from `unit`."""
        return _units.sensor_kind(self.unit)

    def interval(self, name: str) -> tuple[float, float]:
        """The 68 % interval ``(low, high)`` of term ``name``."""
        t = self.terms[name]
        return t.low, t.high

    def predict(self, tau: float | np.ndarray) -> np.ndarray:
        """The fitted model's AVAR at ``tau`` (s, at least 1/fs for ``sampling="point"``), u**2; NaN terms
        count as 0. With a `FitWindow`, the full model fitted: the noise terms plus the filter term and the
        spectral features it modelled (`FitWindow.extra_avar`; tau then whole samples), as plotted."""
        v = {name: (0.0 if math.isnan(t.value) else t.value) for name, t in self.terms.items()}
        gm_tau = self.terms.get("GM_tau")
        out = avar_model(tau, Q=v["Q"], N=v["N"], B=v["B"], K=v["K"], R=v["R"],
                         gm_sigma=v.get("GM_sigma", 0.0),
                         gm_tau=None if gm_tau is None or math.isnan(gm_tau.value) else gm_tau.value,
                         fs=self.fs if self.sampling == "point" else None)
        if self.window is not None:
            out = out + self.window.extra_avar(tau, self.fs)
        return out

    def predict_terms(self, tau: float | np.ndarray) -> dict[str, np.ndarray]:
        """Each fitted term's AVAR alone at ``tau`` (s), u**2, from the same model as `predict`.

        Keys are the terms with a positive value (``"GM_sigma"`` for a Gauss-Markov term); their sum is
        `predict`.
        """
        fs = self.fs if self.sampling == "point" else None
        out = {}
        for name in TERMS:
            value = self.terms[name].value
            if math.isfinite(value) and value > 0:
                out[name] = avar_model(tau, fs=fs, **{name: value})
        gm = self.terms.get("GM_sigma")
        if gm is not None and math.isfinite(gm.value) and gm.value > 0:
            out["GM_sigma"] = avar_model(tau, fs=fs, gm_sigma=gm.value, gm_tau=self.terms["GM_tau"].value)
        return out

    def terms_in(self, units: UnitSystem = "input") -> tuple[Term, ...]:
        """Every term in the input's units, in SI, or in the units people quote (`imuavar.units`).

        ``"quoted"`` gives deg, deg/sqrt(h), deg/h, deg/h/sqrt(h), deg/h**2 for gyroscopes; m/s, m/s/sqrt(h)
        and ug/sqrt(Hz) (two rows for N), mg, m/s/h/sqrt(h), m/s/h**2 for accelerometers.
        """
        if units == "input":
            return self.term_list
        if units not in ("si", "quoted"):
            raise ValueError(f"units must be 'input', 'si' or 'quoted', got {units!r}")
        if self.unit is None:
            raise ValueError("this fit has no physical unit (pass unit='deg/s', 'm/s^2', ... to fit_noise) so it "
                             "cannot be converted to SI or quoted units")
        out = []
        for t in self.term_list:
            if units == "si":
                si, name = _units.to_si(t.name, 1.0, self.unit)
                out.append(t.scaled(si, name))
            else:
                out.extend(t.scaled(f, name) for f, name in _units.quoted_values(t.name, 1.0, self.unit))
        return tuple(out)

    def to_frame(self, units: UnitSystem = "input"):
        """A tidy pandas DataFrame: term, value, low, high, unit, method, tau_min, tau_max (s), note."""
        import pandas as pd

        rows = [{"term": t.name, "value": t.value, "low": t.low, "high": t.high, "unit": t.unit,
                 "method": self.method, "tau_min": t.tau_range[0], "tau_max": t.tau_range[1], "note": t.note}
                for t in self.terms_in(units)]
        return pd.DataFrame(rows, columns=["term", "value", "low", "high", "unit", "method", "tau_min",
                                           "tau_max", "note"])


@dataclass(frozen=True, eq=False)
class NoiseFits(Sequence):
    """One `NoiseFit` per axis of a multi-axis `AllanResult` (a read-only sequence of them)."""

    fits: tuple[NoiseFit, ...]

    def __len__(self) -> int:
        return len(self.fits)

    def __getitem__(self, j):
        return self.fits[j]

    def __iter__(self) -> Iterator[NoiseFit]:
        return iter(self.fits)

    def to_frame(self, units: UnitSystem = "input"):
        """All axes' `NoiseFit.to_frame` stacked, with an ``axis`` column first."""
        import pandas as pd

        frames = [f.to_frame(units).assign(axis=f.axis) for f in self.fits]
        df = pd.concat(frames, ignore_index=True)
        return df[["axis", *[c for c in df.columns if c != "axis"]]]
