"""Identification of the dominant power-law noise at each cluster size (lag-1 autocorrelation)."""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .._validation import as_rate_array, check_fs, check_rate_layout
from .._validation import check_int as _check_int

# ----------------------------------------------------------------------------------------------------------
# Noise identification (lag-1 autocorrelation)
# ----------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NoiseID:
    """Dominant power-law noise per cluster size, from the lag-1 autocorrelation.

    Attributes
    ----------
    tau : ndarray, shape (n_m,)
        Averaging times ``m / fs`` in s.
    m : ndarray of int64, shape (n_m,)
        Cluster sizes in samples.
    alpha : ndarray of int64, shape (n_m,) or (n_m, n_axes)
        Rate-PSD exponent (``S_y ~ f**alpha``; see `NOISE_NAMES`), rounded and limited to -2..2. Where
        ``identified`` is False (fewer than ``min_points`` averages), the value of the largest identified
        ``m`` below it is carried over.
    alpha_float : ndarray of float
        The unrounded estimate ``-2 (delta + d)`` (NaN where not identified).
    d : ndarray of int64
        Number of differences taken (-1 where not identified).
    rho : ndarray of float
        ``delta = r1 / (1 + r1)`` at the final differencing (NaN where not identified).
    identified : ndarray of bool
        Whether the series at that ``m`` had at least ``min_points`` averages.
    """

    tau: np.ndarray
    m: np.ndarray
    alpha: np.ndarray
    alpha_float: np.ndarray
    d: np.ndarray
    rho: np.ndarray
    identified: np.ndarray


def _lag1_acf(x: np.ndarray) -> float:
    """Riley & Greenhall (2004) Eq. (2): lag-1 autocorrelation about the mean.

    From the series' own sums (``sum (x - xbar)**2 = sum x**2 - n xbar**2`` and the like), so the deviations
    are never formed: three passes instead of six. The series this module hands it have a mean far below their
    spread (a detrended series has mean 0, a differenced one (x[-1] - x[0]) / (n - 1)), so nothing cancels.
    """
    n = x.size
    mean = float(x.mean())
    denom = float(x @ x) - n * mean * mean
    if denom <= 0.0:
        raise ValueError("series is constant: its noise type is undefined")
    lagged = float(x[:-1] @ x[1:]) - mean * (2.0 * n * mean - float(x[0]) - float(x[-1])) + (n - 1) * mean * mean
    return lagged / denom


def _detrended(x: np.ndarray) -> np.ndarray:
    """``x`` minus its least-squares line over the index ``t = 0..n-1``, in closed form.

    The straight-line fit of Riley & Greenhall's drift removal (what ``np.polyfit(t, x, 1)`` computes):
    with ``t`` centred, ``sum (t - tbar)**2 = n (n**2 - 1) / 12``, so the slope is one dot product and the
    residual ``x - (xbar - slope tbar) - slope t`` three passes over one new array, instead of a least-squares
    solve of an (n, 2) Vandermonde matrix.
    """
    n = x.size
    mean, centre = float(x.mean()), 0.5 * (n - 1)
    ramp = np.arange(n, dtype=np.float64)
    # sum (t - tbar) x = sum t x - tbar n xbar: the slope without a centred copy of either
    slope = (float(ramp @ x) - centre * n * mean) / (n * (float(n) ** 2 - 1.0) / 12.0)
    ramp *= -slope
    ramp += x
    ramp -= mean - slope * centre
    return ramp


def _cluster_means(column: np.ndarray, prefix: tuple[np.ndarray, np.ndarray], m: int) -> np.ndarray:
    """Means of the ``n // m`` non-overlapping clusters of ``m`` samples, from compensated prefix sums.

    ``prefix`` is `imuavar._allm._prefix_sums` of ``column``: each cluster sum is a difference of the
    unevaluated sums ``hi + lo``, accurate to about one rounding of its own size, so one O(n) pass serves
    every ``m`` and each ``m`` costs O(n / m).
    """
    if m == 1:
        return column
    hi, lo = prefix
    ends = slice(0, (column.size // m) * m + 1, m)
    sums = np.diff(hi[ends])
    sums += np.diff(lo[ends])
    sums /= m
    return sums


def _identify_averages(x: np.ndarray, dmin: int, dmax: int) -> tuple[int, float, int, float]:
    """Riley & Greenhall's procedure on the cluster averages ``x``: detrend (`_detrended`), then difference
    until white (`_decide`)."""
    series = [_detrended(x)]  # remove a linear frequency drift, as Riley & Greenhall

    def r1_at(d: int) -> float:
        while len(series) <= d:
            series.append(np.diff(series[-1]))
        return _lag1_acf(series[d])

    return _decide(r1_at, dmin, dmax)


def _decide(r1_at, dmin: int, dmax: int) -> tuple[int, float, int, float]:
    """Riley & Greenhall's rule: difference until ``delta = r1 / (1 + r1) < 0.25`` (``dmin <= d <= dmax``).

    ``r1_at(d)`` is the lag-1 autocorrelation after ``d`` differences. Returns (alpha rounded, alpha, d, delta).
    """
    d = 0
    while True:
        r1 = r1_at(d)
        delta = r1 / (1.0 + r1)
        if d >= dmin and (delta < 0.25 or d >= dmax):
            return int(-round(2 * delta) - 2 * d), -2.0 * (delta + d), d, delta
        d += 1


# Results per column, keyed by the column's content and the settings: `characterize` identifies each axis
# for the noise fit and again for the confidence band; a repeat costs a hash of the samples (one pass).
_CACHE: OrderedDict[tuple, tuple[np.ndarray, ...]] = OrderedDict()  # first in, first out
_CACHE_SIZE = 32


def _identified_column(col: np.ndarray, sizes: np.ndarray, ok: np.ndarray, dmin: int, dmax: int, j: int
                       ) -> tuple[np.ndarray, ...]:
    """(alpha limited to -2..2, alpha_float, d, delta) of one contiguous column at the sizes ``sizes[ok]``."""
    from .._allm import _prefix_sums

    key = (hashlib.sha1(memoryview(col)).digest(), col.size, sizes[ok].tobytes(), dmin, dmax)
    rows = _CACHE.get(key)
    if rows is not None:
        return rows
    prefix = None
    out = []
    for m in sizes[ok]:
        if m > 1 and prefix is None:  # formed after m = 1 (the column itself), so the two never coexist
            # the procedure is blind to a constant offset (the detrend removes it); without it the prefix
            # sums stay small
            prefix = _prefix_sums(col - col.mean())
        try:
            a_int, a_f, d_i, delta = _identify_averages(_cluster_means(col, prefix, int(m)), dmin, dmax)
        except ValueError as err:
            raise ValueError(f"noise_id: axis {j}, m = {m}: {err}") from None
        out.append((min(max(a_int, -2), 2), a_f, d_i, delta))
    rows = tuple(np.array(v, dtype=t) for v, t in zip(zip(*out, strict=True),
                                                      (np.int64, float, np.int64, float), strict=True))
    for arr in rows:
        arr.setflags(write=False)
    _CACHE[key] = rows
    while len(_CACHE) > _CACHE_SIZE:  # oldest first; another thread may have trimmed it already
        try:
            _CACHE.popitem(last=False)
        except KeyError:
            break
    return rows


MIN_AVERAGES = 30  # fewest averages at a cluster size for the lag-1 autocorrelation to identify a noise type


def noise_id(y: np.ndarray, m, fs: float = 1.0, *, dmin: int = 0, dmax: int = 2,
             min_points: int = MIN_AVERAGES) -> NoiseID:
    """Identify the dominant power-law noise of rate data at each cluster size (lag-1 autocorrelation).

    The method of W. J. Riley and C. A. Greenhall, "Power law noise identification using the lag 1
    autocorrelation", Proc. 18th EFTF (2004), for frequency data (as allantools ``autocorr_noise_id`` with
    ``data_type="freq"``): average ``y`` over non-overlapping clusters of ``m`` samples, remove a linear drift,
    and difference the series ``d`` times until ``delta = r1 / (1 + r1) < 0.25`` (``d >= dmin``, at most
    ``dmax``); then ``alpha = -2 (delta + d)``, rounded as ``-round(2 delta) - 2d``.

    The exponent refers to the rate PSD ``S_y(f) ~ f**alpha`` of IMU data: white FM ``alpha = 0`` is the white
    rate noise (angle/velocity random walk N), flicker FM ``-1`` bias instability B, random-walk FM ``-2`` rate
    random walk K; flicker PM ``1`` and white PM ``2`` (an ADEV slope of -1) are where quantization noise
    appears.

    Parameters
    ----------
    y : array_like or dask.array.Array, shape (n,) or (n, n_axes)
        Rate samples in any unit (the result does not depend on the unit); each column is an axis. A dask
        array is read block by block (`imuavar._chunked_noise`), never whole.
    m : int or array_like of int
        Cluster sizes in samples, ``1 <= m <= n``.
    fs : float
        Sampling frequency in Hz (only for ``tau = m / fs``).
    dmin, dmax : int
        Minimum and maximum number of differences (2 for Allan variances, 3 for Hadamard).
    min_points : int
        Fewest cluster averages for which the statistic is used (Riley & Greenhall advise about 30).

    Returns
    -------
    NoiseID
        Per ``m`` (and axis): ``alpha`` (int, limited to -2..2), the unrounded value, ``d``, ``delta`` and
        whether it was identified.

    Raises
    ------
    ValueError
        For bad ``y`` or ``m``, ``fs <= 0``, a constant series, or when no ``m`` has ``min_points`` averages.

    Notes
    -----
    Flicker FM is the least reliably identified type. For band-limited 1/f rate noise the expected estimate
    is -1.30 at ``m = 1`` and tends to -1.45 for ``m >> 1`` (the lag-1 correlation of Allan second differences
    of flicker FM is -0.217 in Greenhall's model), 0.05 from the -1.5 rounding boundary: at large ``m`` about
    half of flicker-FM series are read as random-walk FM (-2). White and random-walk FM are read reliably.

    Cost: the cluster averages of every ``m`` come from one compensated prefix sum per axis, and the drift
    line is fitted in closed form, so an axis costs O(n) plus O(n / m) per size (Riley & Greenhall's
    statistic is computed on the averaged series alone, the sums that form it are all it needs). The result equals
    that of ``reshape(-1, m).mean(1)`` with ``np.polyfit`` to the rounding of the sums (about 1e-14 in
    ``alpha_float``). A repeated call on the same samples and sizes (``characterize`` identifies each axis
    for the fit and for the band) reuses the earlier per-axis result, found by a hash of the samples.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.random.default_rng(0).normal(size=4096)
    >>> noise_id(y, [1, 4, 16]).alpha.tolist()  # white rate noise is white FM at every m
    [0, 0, 0]
    """
    lazy = hasattr(y, "__dask_graph__")  # a dask array: identified block by block (imuavar._chunked_noise)
    if lazy:
        check_rate_layout(y.dtype, y.shape)
        data = y[:, None] if y.ndim == 1 else y
    else:
        data = as_rate_array(y)
    fs = check_fs(fs)
    sizes = np.atleast_1d(np.asarray(m))
    if sizes.size == 0 or not np.all(np.isfinite(sizes.astype(float))) or np.any(sizes != np.round(sizes)):
        raise ValueError(f"m must be whole cluster sizes in samples, got {m!r}")
    sizes = sizes.astype(np.int64)
    n = data.shape[0]
    if sizes.min() < 1 or sizes.max() > n:
        raise ValueError(f"cluster sizes must lie in 1..{n} (the number of samples), got {sizes.min()}.."
                         f"{sizes.max()}")
    dmin = _check_int(dmin, "dmin", 0)
    dmax = _check_int(dmax, "dmax", dmin)
    min_points = _check_int(min_points, "min_points", 3)
    shape = (sizes.size, data.shape[1])
    alpha = np.zeros(shape, dtype=np.int64)
    alpha_f = np.full(shape, np.nan)
    dd = np.full(shape, -1, dtype=np.int64)
    rho = np.full(shape, np.nan)
    ok = (n // sizes) >= min_points
    if not ok.any():
        raise ValueError(f"no cluster size leaves {min_points} averages of the {n} samples (largest usable m "
                         f"is {n // min_points}); pass alpha explicitly")
    if lazy:
        from .._chunked_noise import identify

        found = identify(data, sizes[ok], dmin, dmax)
    for j in range(data.shape[1]):
        if lazy:
            for k, i in enumerate(np.flatnonzero(ok)):
                one = found[k][j]
                if isinstance(one, ValueError):  # the chunked path returns a constant series' error
                    raise ValueError(f"noise_id: axis {j}, m = {sizes[i]}: {one}") from None
                a_int, a_f, d_i, delta = one
                alpha[i, j], alpha_f[i, j], dd[i, j], rho[i, j] = min(max(a_int, -2), 2), a_f, d_i, delta
            continue
        rows = _identified_column(np.ascontiguousarray(data[:, j]), sizes, ok, dmin, dmax, j)
        alpha[ok, j], alpha_f[ok, j], dd[ok, j], rho[ok, j] = rows
    # ok is monotone (n // m falls with m): the unidentified sizes are all above the identified ones.
    largest_ok = int(np.flatnonzero(ok)[np.argmax(sizes[ok])])
    alpha[~ok, :] = alpha[largest_ok, :]
    squeeze = np.ndim(y) == 1
    pick = (lambda a: a[:, 0]) if squeeze else (lambda a: a)
    return NoiseID(tau=sizes / fs, m=sizes, alpha=pick(alpha), alpha_float=pick(alpha_f), d=pick(dd),
                   rho=pick(rho), identified=ok.copy())
