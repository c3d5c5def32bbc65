"""Signatures of a real sensor in its raw samples: narrow spectral features and a short-tau filter.

Two effects beyond the IEEE Std 952 five-term model shape real Allan curves and are best seen in the samples
themselves rather than in the curve:

* **Narrow spectral features** (`spectral_features`): sinusoidal lines (IEEE Std 952-1997 Annex C lists their
  AVAR, ``Omega**2 sin**4(pi f tau) / (pi f tau)**2``), their harmonics and narrow-band resonances, found in
  the periodogram as bins well above the local background. The AVAR is a linear functional of the spectrum
  (paper Eq. 9; its sampled form `imuavar.simulate.avar_from_line_spectrum`), so the realised contribution of
  the feature bins, their periodogram minus the background under them, is known exactly at every tau
  (`SpectralFeatures.avar`): a fitter can take it out of the curve instead of fitting around it.
* **A low-pass or decimation filter** (`filter_signature`): white noise that went through a sensor's
  internal filter is correlated from sample to sample; its lag-1 autocorrelation is far from the 0 +-
  1/sqrt(n) of white noise, and its AVAR falls below the white-noise line at the first cluster sizes.

Both are measured, never assumed from a datasheet, so they apply to any sensor.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

from ._distributions import gamma_isf
from ._validation import as_rate_array, check_fs
from .accuracy._noise_id import _detrended, _lag1_acf
from .model import avar_from_line_spectrum

__all__ = ["FilterSignature", "SpectralFeature", "SpectralFeatures", "filter_signature", "spectral_features"]

_BACKGROUND_HALF_WIDTH = 0.2  # background: median over [f / 1.2, 1.2 f]
_SMOOTH = 0.01                # detection statistic: mean over +-1 % of f (at least one bin each side)
_SKIRT = 1.5                  # a detected feature's core: where the smoothed periodogram is 1.5x its background
_WINGS = 2.0                  # its band: the core widened by twice its width (and the smoothing) on each side
_MIN_BINS = 50                # no background below the 50th bin (too few bins for a median)
_MAX_WIDTH = 0.05             # a feature wider than 5 % of its frequency is not narrow: its background is unknown


@dataclass(frozen=True)
class SpectralFeature:
    """One narrow feature: ``f_low..f_high`` (Hz), power-weighted centre ``freq`` (Hz), ``power`` (variance in
    unit**2, periodogram minus background over the band), ``peak_ratio`` (the smoothed periodogram over the
    background at its peak) and ``amplitude`` ``sqrt(2 power)`` of a sinusoid of that variance."""

    f_low: float
    f_high: float
    freq: float
    power: float
    peak_ratio: float

    @property
    def amplitude(self) -> float:
        return math.sqrt(2.0 * max(self.power, 0.0))


@dataclass(frozen=True, eq=False)
class SpectralFeatures:
    """Narrow features of one axis' spectrum, with the periodogram bins that make them up.

    Attributes
    ----------
    features : tuple of SpectralFeature
        Strongest first.
    freqs : ndarray
        Frequencies (Hz) of the bins in the features.
    excess : ndarray
        Periodogram minus background (unit**2) of those bins (may be negative in a feature's skirt).
    fs : float
        Sampling frequency, Hz.
    n_samples : int
        Record length.
    false_alarm : float
        Probability that a record of white noise shows any feature (the detection threshold's level).
    """

    features: tuple[SpectralFeature, ...]
    freqs: np.ndarray
    excess: np.ndarray
    fs: float
    n_samples: int
    false_alarm: float

    def avar(self, tau: float | np.ndarray) -> np.ndarray:
        """The features' AVAR (unit**2) at ``tau`` (s, whole samples): Eq. 9 on their excess bins."""
        t = np.atleast_1d(np.asarray(tau, dtype=float))
        if self.freqs.size == 0:
            return np.zeros(t.shape)
        return avar_from_line_spectrum(t, self.fs, self.freqs, self.excess)

    def describe(self, limit: int = 3) -> str:
        """``"0.564 Hz (amplitude 9.2e-03), 10.06 Hz (...)"`` for the strongest ``limit`` features."""
        parts = [f"{f.freq:.4g} Hz (amplitude {f.amplitude:.2g})" for f in self.features[:limit]]
        more = len(self.features) - limit
        return ", ".join(parts) + (f" and {more} weaker" if more > 0 else "")


def _periodogram(y: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin frequencies (Hz, excluding 0) and each bin's variance (unit**2, +-f together)."""
    n = y.size
    spec = scipy.fft.rfft(y - y.mean(), workers=1)
    power = 2.0 * (spec.real**2 + spec.imag**2) / float(n) ** 2
    if n % 2 == 0:
        power[-1] /= 2.0
    return np.arange(1, power.size) * (fs / n), power[1:]


def _median(x: np.ndarray) -> float:
    """``np.median`` of a finite 1-D array, to the bit, without its general machinery (it is called once per
    background centre, about 1,400 times per axis): the middle order statistic, or the mean of the middle two."""
    half = x.size // 2
    if x.size % 2:
        return float(np.partition(x, half)[half])
    part = np.partition(x, (half - 1, half))
    return float((part[half - 1] + part[half]) / 2.0)


def _background(freqs: np.ndarray, power: np.ndarray) -> np.ndarray:
    """Running median over +-20 % of each frequency (log-spaced centres every 1 %, interpolated), as a mean:
    a periodogram bin of a smooth spectrum is exponential, whose median is ln 2 of its mean."""
    log_f = np.log(freqs)
    centres = np.arange(log_f[0], log_f[-1] + 0.01, 0.01)
    lo = np.searchsorted(freqs, np.exp(centres) / (1 + _BACKGROUND_HALF_WIDTH))
    hi = np.searchsorted(freqs, np.exp(centres) * (1 + _BACKGROUND_HALF_WIDTH))
    med = np.empty(centres.size)
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        seg = power[a:max(b, a + 1)]
        if seg.size > 4001:
            seg = seg[:: seg.size // 4001 + 1]
        med[i] = _median(seg)
    med = np.maximum(med, np.finfo(float).tiny)
    return np.exp(np.interp(log_f, centres, np.log(med))) / math.log(2.0)


def _grow(a: int, b: int, half: np.ndarray) -> int:
    """Bins a feature's core ``[a, b)`` is widened by on each side: twice its width and its smoothing."""
    return int(_WINGS * (b - a)) + int(half[a])


@functools.lru_cache(maxsize=8)
def _windows(n_bins: int, false_alarm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per bin of an ``n_bins`` periodogram: the smoothing half-width (bins), the window's first and past-last
    bins, and the detection threshold of its mean (read-only; the same for every axis of a record)."""
    k = np.arange(n_bins)
    half = np.maximum(1, np.rint(_SMOOTH * (k + 1)).astype(np.int64))
    lo, hi = np.clip(k - half, 0, k.size), np.clip(k + half + 1, 0, k.size)
    width = hi - lo
    n_windows = float(np.sum(1.0 / (2 * half[_MIN_BINS:] + 1)))
    # a few hundred distinct window lengths (small whole numbers: counted, not sorted)
    widths = np.flatnonzero(np.bincount(width))
    slot = np.zeros(int(widths[-1]) + 1, dtype=np.int64)
    slot[widths] = np.arange(widths.size)
    threshold = gamma_isf(false_alarm / n_windows, widths, scale=1.0 / widths)[slot[width]]
    for arr in (half, lo, hi, threshold):
        arr.setflags(write=False)
    return half, lo, hi, threshold


def spectral_features(y: np.ndarray, fs: float, *, false_alarm: float = 1e-3, min_share: float = 0.0,
                      tau: np.ndarray | None = None, avar: np.ndarray | None = None) -> SpectralFeatures:
    """Narrow lines and resonances in the periodogram of one axis of rate data.

    A bin's detection statistic is the periodogram averaged over +-1 % of its frequency, divided by a
    running median over +-20 % (the local background, for spectra that vary slowly in log frequency). For a
    smooth spectrum the average of ``L`` bins is Gamma(L, 1/L)-distributed; the threshold is its upper
    ``false_alarm / n_windows`` quantile (Bonferroni over the independent windows), so a record without
    features shows one with probability at most ``false_alarm``. A detected feature's core extends over the
    neighbouring bins while the average stays 1.5 times the background; its band is the core widened by
    twice the core's width on each side (a line's wings). Bins below the 50th (too few for a
    background) are not searched: lines slower than ``50 fs / n`` Hz appear as humps at long tau instead.
    A feature whose core is wider than 5 % of its frequency is not returned: the +-20 % median cannot see the background
    under it, so its excess is unknown (a fitter leaves the taus it shapes out instead); nor is a narrow core whose
    band meets such a feature's (the wide feature's ragged edge: a resonance of Q 10 leaves a few such cores on
    both sides of its own).

    Parameters
    ----------
    y : array_like, shape (n,)
        Rate samples.
    fs : float
        Sampling frequency, Hz.
    false_alarm : float
        Probability of any detection in a record without features.
    min_share : float
        With ``tau`` and ``avar``: keep only features whose AVAR reaches this fraction of ``avar`` at some tau.
    tau, avar : ndarray, optional
        The measured curve, for ``min_share``.

    Returns
    -------
    SpectralFeatures

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(200_000) / 100.0
    >>> y = rng.normal(0, 0.3, t.size) + 0.05 * np.sin(2 * np.pi * 0.56 * t)
    >>> feats = spectral_features(y, 100.0)
    >>> [round(f.freq, 2) for f in feats.features], round(feats.features[0].amplitude, 2)
    ([0.56], 0.05)
    """
    fs = check_fs(fs)
    data = as_rate_array(y)
    if data.shape[1] != 1:
        raise ValueError(f"spectral_features takes one axis, got shape {np.shape(y)}")
    x = data[:, 0]
    n = x.size
    freqs, power = _periodogram(x, fs)
    empty = SpectralFeatures((), np.zeros(0), np.zeros(0), fs, n, false_alarm)
    if freqs.size <= 2 * _MIN_BINS:
        return empty
    bg = _background(freqs, power)
    ratio = power / bg
    k = np.arange(freqs.size)
    half, lo, hi, threshold = _windows(freqs.size, false_alarm)
    csum = np.concatenate(([0.0], np.cumsum(ratio)))
    smooth = (csum[hi] - csum[lo]) / (hi - lo)
    hot = (smooth > threshold) & (k >= _MIN_BINS)
    if not hot.any():
        return empty
    skirt = (smooth > _SKIRT) & (k >= _MIN_BINS)
    edges = np.diff(np.concatenate(([0], skirt.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    cores = [(a, b) for a, b in zip(starts, stops, strict=True) if hot[a:b].any()]
    # a line's wings (a wandering frequency, leakage) hold power below the core's threshold: the band is
    # widened by a margin fixed by the core, not by the bins' own values, so the noise in it stays unbiased
    grown = [(max(a - _grow(a, b, half), _MIN_BINS), min(b + _grow(a, b, half), k.size)) for a, b in cores]
    wide = [band for (a, b), band in zip(cores, grown, strict=True)
            if freqs[b - 1] - freqs[a] > _MAX_WIDTH * freqs[a]]
    bands = []
    for band in grown:
        # a wide feature's ragged edge, where the smoothed periodogram crosses 1.5x its background back and forth,
        # leaves narrow cores beside it: they are its skirt, on a background the wide feature hides too
        if any(band[0] < hi_w and lo_w < band[1] for lo_w, hi_w in wide):  # a wide band meets itself too
            continue
        bands.append(list(band))
    merged: list[list[int]] = []
    for band in bands:
        if merged and band[0] <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], band[1])
        else:
            merged.append(band)
    feats, sel = [], []
    for a, b in merged:
        exc = power[a:b] - bg[a:b]
        total = float(exc.sum())
        if total <= 0:
            continue
        pos = np.maximum(exc, 0.0)
        feats.append(SpectralFeature(float(freqs[a]), float(freqs[b - 1]),
                                     float((freqs[a:b] * pos).sum() / pos.sum()), total,
                                     float(smooth[a:b].max())))
        sel.append(np.arange(a, b))
    if not feats:
        return empty
    out_f = [freqs[s] for s in sel]
    out_e = [power[s] - bg[s] for s in sel]
    if min_share > 0 and tau is not None and avar is not None:
        keep = []
        for i, (ff, ee) in enumerate(zip(out_f, out_e, strict=True)):
            share = avar_from_line_spectrum(np.asarray(tau, float), fs, ff, ee) / np.asarray(avar, float)
            if share.max() >= min_share:
                keep.append(i)
        feats, out_f, out_e = [feats[i] for i in keep], [out_f[i] for i in keep], [out_e[i] for i in keep]
        if not feats:
            return empty
    order = np.argsort([-f.power for f in feats])
    return SpectralFeatures(tuple(feats[i] for i in order), np.concatenate(out_f), np.concatenate(out_e), fs, n,
                            false_alarm)


@dataclass(frozen=True)
class FilterSignature:
    """Sample-to-sample correlation of one axis: ``lag1`` (autocorrelation at one sample), its white-noise
    standard error ``1/sqrt(n)``, and ``filtered`` (|lag1| above ``z`` standard errors and 0.02)."""

    lag1: float
    standard_error: float
    filtered: bool

    def describe(self) -> str:
        kind = "positively" if self.lag1 > 0 else "negatively"
        return (f"samples {kind} correlated (lag-1 autocorrelation {self.lag1:+.3f}; white noise gives 0 +- "
                f"{self.standard_error:.1g}): an internal low-pass or decimation filter")


def filter_signature(y: np.ndarray, *, z: float = 5.0) -> FilterSignature:
    """Lag-1 autocorrelation of the first differences' complement: is the white noise at one sample filtered?

    Computed on the samples after removing a linear trend. Slow terms (bias instability, random walks)
    correlate neighbouring samples too, but by far less than a sample's white noise where white noise
    dominates the first cluster size; the 0.02 floor keeps such terms from being called a filter.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> w = rng.normal(size=100_000)
    >>> filter_signature(w).filtered, filter_signature(w[1:] + w[:-1]).filtered
    (False, True)
    """
    data = as_rate_array(y)
    if data.shape[1] != 1:
        raise ValueError(f"filter_signature takes one axis, got shape {np.shape(y)}")
    x = data[:, 0]
    se = 1.0 / math.sqrt(x.size)
    try:  # the lag-1 autocorrelation about a least-squares line, as the noise identification forms it
        r1 = _lag1_acf(_detrended(x))
    except ValueError:  # a constant or straight-line record: nothing correlates
        return FilterSignature(0.0, se, False)
    return FilterSignature(r1, se, abs(r1) > max(z * se, 0.02))
