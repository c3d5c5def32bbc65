"""Allan variance estimators: standard, overlapping, variable-time and the paper's combination.

Definitions follow IEEE Std 952-1997 Annex C, NIST SP 1065 (Riley 2008) section 5.2 and the paper's Eq. (8):
with the phase ``x_k = (1/fs) * sum_{j<k} y_j`` (``x_0 = 0``, ``N + 1`` points for ``N`` rate samples) and
``tau = m / fs``,

    avar(tau) = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 tau^2 n_terms),

over all ``N - 2m + 1`` positions ``k`` (overlapping) or over ``k = 0, m, 2m, ...`` (standard, ``floor(N/m) - 1``
terms, IEEE Std 952 clusters). The variable-time grid is the paper's Eq. (12) (Zhao & Wang 2013).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Literal

import numpy as np

from ._validation import (
    as_rate_array,
    check_bool,
    check_fs,
    check_int,
    check_real,
    non_finite_message,
    raise_non_finite,
    raise_overflow,
)
from .accuracy import min_clusters

Grid = Literal["octave", "decade", "log", "all", "variable-time"]
GRIDS: tuple[str, ...] = ("octave", "decade", "log", "all", "variable-time")


@dataclass(frozen=True)
class AllanResult:
    """Allan variance at a set of cluster sizes.

    Attributes
    ----------
    tau : ndarray, shape (n_m,)
        Averaging times ``m / fs`` in s.
    m : ndarray of int64, shape (n_m,)
        Cluster sizes in samples.
    avar : ndarray, shape (n_m,) or (n_m, n_axes)
        Allan variance in unit**2 if the input rate is in unit (e.g. (deg/s)**2 for deg/s).
    n_terms : ndarray of int64, shape (n_m,)
        Number of squared second differences averaged at each ``m``.
    method : str
        ``"standard"``, ``"overlapping"``, ``"variable-time"`` or ``"variable-time-overlapping"``.
    fs : float
        Sampling frequency in Hz.
    n_samples : int
        Number of rate samples ``N`` the estimate used.
    overlapping : bool
        Whether all ``N - 2m + 1`` positions were used.
    grid : str
        Name of the cluster-size grid, or ``"explicit"``.
    """

    tau: np.ndarray
    m: np.ndarray
    avar: np.ndarray
    n_terms: np.ndarray
    method: str
    fs: float
    n_samples: int
    overlapping: bool
    grid: str = "explicit"

    @property
    def adev(self) -> np.ndarray:
        """Allan deviation, in the input's unit."""
        return np.sqrt(self.avar)

    @property
    def dev(self) -> np.ndarray:
        """The deviation (here the Allan deviation), in the input's unit: the name every result shares."""
        return self.adev

    @property
    def variance(self) -> np.ndarray:
        """The variance (here ``avar``), in unit**2: the name every result shares."""
        return self.avar

    @property
    def n_axes(self) -> int:
        """Number of axes (1 for 1-D input)."""
        return 1 if self.avar.ndim == 1 else self.avar.shape[1]

    def axis(self, j: int) -> "AllanResult":
        """The result of axis ``j`` alone, with 1-D ``avar``."""
        if not 0 <= j < self.n_axes:
            raise ValueError(f"axis {j} is out of range: the result has {self.n_axes} axis(es), 0..{self.n_axes - 1}")
        if self.avar.ndim == 1:
            return self
        return AllanResult(self.tau, self.m, self.avar[:, j], self.n_terms, self.method, self.fs,
                           self.n_samples, self.overlapping, self.grid)


def max_cluster_size(n: int) -> int:
    """Largest cluster size allowed for ``n`` rate samples: ``floor((n - 1) / 2)``.

    At that size the standard estimator still has at least one difference and the overlapping one at least two.
    """
    return (n - 1) // 2


def cluster_sizes(n: int, grid: Grid | str = "octave", *, per_decade: int = 10,
                  target_error: float = 0.25, m_max: int | None = None) -> np.ndarray:
    """Cluster sizes ``m`` (in samples) of a named grid for ``n`` rate samples.

    Parameters
    ----------
    n : int
        Number of rate samples (at least 3).
    grid : {"octave", "decade", "log", "all", "variable-time"}
        ``"octave"``: 1, 2, 4, ...; ``"decade"``: 1, 2, 4 x 10**k (as allantools); ``"log"``: ``per_decade``
        log-spaced sizes per decade, rounded and deduplicated; ``"all"``: every size 1 .. floor((n-1)/2);
        ``"variable-time"``: ``m_i = 2**i`` for ``i = 0..IMAX``, IMAX the largest ``i`` with
        ``n / 2**i >= K_min`` and ``K_min`` the cluster count that paper Eq. (11) needs for ``target_error``
        (paper Eq. 12; Zhao & Wang 2013).
    per_decade : int, optional
        Points per decade for ``"log"``.
    target_error : float, optional
        Fractional accuracy target for ``"variable-time"`` (0.25 means 25 %).
    m_max : int, optional
        Largest size a statistic allows (default `max_cluster_size`, the Allan variance's; the Hadamard and
        modified variances need ``3m`` samples and pass ``floor((n-1)/3)``).

    Returns
    -------
    ndarray of int64
        Increasing cluster sizes, all within ``1 .. m_max``.
    """
    n = int(n)
    if n < 3:
        raise ValueError(f"need at least 3 samples to form one Allan difference, got n={n}")
    m_max = max_cluster_size(n) if m_max is None else int(m_max)
    if m_max < 1:
        raise ValueError(f"n={n} samples are too few for this statistic: no cluster size fits")
    if grid == "octave":
        m = 2 ** np.arange(int(math.log2(m_max)) + 1)
    elif grid == "decade":
        m = np.array([c * 10**k for k in range(int(math.log10(m_max)) + 1) for c in (1, 2, 4)])
    elif grid == "log":
        if per_decade < 1:
            raise ValueError(f"per_decade must be >= 1, got {per_decade}")
        n_points = int(math.floor(math.log10(m_max) * per_decade)) + 1
        m = np.unique(np.round(np.logspace(0, math.log10(m_max), max(n_points, 2))))
    elif grid == "all":
        m = np.arange(1, m_max + 1)
    elif grid == "variable-time":
        k_min = min_clusters(target_error)
        if n < k_min:
            raise ValueError(f"n={n} samples cannot give the {k_min} clusters that a {target_error:.0%} "
                             "target needs (paper Eq. 11)")
        i_max = int(math.floor(math.log2(n / k_min)))
        while 2 ** (i_max + 1) * k_min <= n:  # guard float rounding of log2
            i_max += 1
        while 2**i_max * k_min > n:
            i_max -= 1
        m = 2 ** np.arange(i_max + 1)
    else:
        raise ValueError(f"unknown grid {grid!r}; expected one of {', '.join(GRIDS)} or an array of sizes")
    m = np.asarray(m, dtype=np.int64)
    return m[(m >= 1) & (m <= m_max)]


def _centred(arr: np.ndarray) -> np.ndarray:
    """``arr`` minus each axis' mean; a non-finite sample (which makes the mean non-finite) is named."""
    mean = arr.mean(axis=0)
    if not np.all(np.isfinite(mean)):
        raise_non_finite(arr)
    return arr - mean


def _resolve_sizes(n: int, m, *, per_decade: int, target_error: float, m_max: int | None = None,
                   rule: str = "floor((n-1)/2)") -> tuple[np.ndarray, str]:
    if isinstance(m, str):
        return cluster_sizes(n, m, per_decade=per_decade, target_error=target_error, m_max=m_max), m
    sizes = np.asarray(m)
    if sizes.ndim == 0:
        sizes = sizes[None]
    if sizes.size == 0:
        raise ValueError("m is an empty list of cluster sizes")
    if sizes.ndim != 1 or not (np.issubdtype(sizes.dtype, np.integer) or np.issubdtype(sizes.dtype, np.floating)):
        raise ValueError(f"m must be a 1-D list of whole numbers of samples, got {sizes.dtype} shape {sizes.shape}")
    if not np.issubdtype(sizes.dtype, np.integer):
        if not np.all(np.isfinite(sizes)) or np.any(sizes != np.round(sizes)):
            raise ValueError(f"cluster sizes m must be whole numbers of samples, got {sizes[:5]}...")
    sizes = sizes.astype(np.int64)
    if sizes.min() < 1:
        raise ValueError(f"cluster sizes must be >= 1, got {sizes.min()}")
    if np.any(np.diff(sizes) <= 0):
        i = int(np.flatnonzero(np.diff(sizes) <= 0)[0])
        raise ValueError(f"cluster sizes must be strictly increasing (each result lines up with its m): "
                         f"m[{i}] = {sizes[i]}, m[{i + 1}] = {sizes[i + 1]}")
    m_max = max_cluster_size(n) if m_max is None else m_max
    if sizes[-1] > m_max:
        raise ValueError(f"cluster size m={sizes[-1]} is beyond what {n} samples allow: the largest is "
                         f"{rule} = {m_max}")
    return sizes, "explicit"


# Samples per block: a block's difference stays in cache, and 8192 keeps OpenBLAS's dot single-threaded
# (it threads above 10,000 elements, and a threaded dot on short blocks stalls badly when the cores are busy).
_BLOCK = 8192


def _sumsq(d: np.ndarray) -> float:
    return float(d @ d) if d.size <= _BLOCK else float(np.einsum("i,i->", d, d))


def _octave_overlapping_sumsq(y: np.ndarray, n_sizes: int, stop: int | None = None) -> np.ndarray:
    """Overlapping sums of squares for m = 1, 2, 4, ..., 2**(n_sizes-1), by doubling window sums.

    ``W_m[k] = sum_{j<m} y[k+j]``; ``d_k(m) = W_m[k+m] - W_m[k]``; ``W_2m[k] = W_m[k] + W_m[k+m]``.
    Every value is a short sum of nearby samples, so nothing large is differenced. ``W_2m`` overwrites
    ``W_m`` block by block, in increasing order: block ``[a, b)`` reads ``W_m[a : b+m]`` before any of it
    beyond ``b`` is overwritten. With ``stop``, only differences starting before sample ``stop`` are summed
    (the rest of ``y`` is a halo: the chunked path's blocks, `imuavar._chunked`).
    """
    window = y  # overwritten: callers pass a private copy
    diff = np.empty(min(_BLOCK, y.size))
    out = np.empty(n_sizes)
    length = y.size
    for i in range(n_sizes):
        m = 1 << i
        n_diff = length - m
        update = i + 1 < n_sizes
        total = 0.0
        for a in range(0, n_diff, _BLOCK):
            b = min(a + _BLOCK, n_diff)
            lo, hi, d = window[a:b], window[a + m:b + m], diff[: b - a]
            np.subtract(hi, lo, out=d)
            if stop is None or b <= stop:
                total += _sumsq(d)
            elif a < stop:
                total += _sumsq(d[: stop - a])
            if update:
                np.add(lo, hi, out=lo)
        out[i] = total
        length = n_diff
    return out


# Positions per chunk of the general kernel: three chunk-sized buffers stay in L2, and a chunk's dot product
# runs on one BLAS thread (`_threads`), so the size costs ~5 passes over the data and little Python overhead.
_CHUNK = 1 << 15
# Largest size whose blocks are formed together (`_overlapping_sumsq`): a block's stretch of the two prefix
# sums, (_CHUNK + 2 m) values each, and the three buffers stay within about 2 MiB (a core's L2 cache)
_CACHED_SIZE = 1 << 13


def _overlapping_sumsq(y: np.ndarray, sizes: np.ndarray, stop: int | None = None) -> np.ndarray:
    """Sum of squared overlapping second differences (times fs) for each m, from mean-removed y.

    ``d_k(m) = W[k+m] - W[k]`` with the window sums ``W[k] = sum_{j<m} y[k+j]``, each the difference of an
    error-compensated prefix sum ``P = hi + lo`` (`imuavar._allm._prefix_sums`):
    ``W[k] = (hi[k+m] - hi[k]) + (lo[k+m] - lo[k])``, accurate to about one rounding of its own size, so no
    phase value's rounding enters (precision on random-walk rates) and no error accumulates along the
    record. For ``m`` above the chunk length the positions are visited in the order ``s, s+m, s+2m, ...``,
    so the window sums at ``k + m`` of one chunk are those at ``k`` of the next: each ``W`` is formed once.
    ``y`` is left unchanged. With ``stop``, only differences starting before sample ``stop`` are summed.
    """
    from ._allm import _prefix_sums
    from ._threads import single_blas_thread

    if np.array_equal(sizes, 2 ** np.arange(sizes.size)):
        return _octave_overlapping_sumsq(y.copy(), sizes.size, stop)
    hi, lo = _prefix_sums(y)
    n = y.size
    buffers = [np.empty(_CHUNK + int(min(sizes[-1], _CHUNK))) for _ in range(3)]

    def window(start: int, length: int, m: int, out: np.ndarray) -> np.ndarray:
        w, tmp = out[:length], buffers[2][:length]
        np.subtract(hi[start + m : start + m + length], hi[start : start + length], out=w)
        np.subtract(lo[start + m : start + m + length], lo[start : start + length], out=tmp)
        w += tmp
        return w

    def block_sum(s: int, length: int, m: int) -> float:
        """The squared differences of the ``length`` positions from ``s`` at size ``m <= _CHUNK``: the block's
        windows and those ``m`` later overlap, so they are formed in one pass."""
        w = window(s, length + m, m, buffers[0])
        d = buffers[1][:length]
        np.subtract(w[m:], w[:length], out=d)
        return float(d @ d)

    def n_diffs(m: int) -> int:
        return n - 2 * m + 1 if stop is None else min(stop, n - 2 * m + 1)

    out = np.zeros(sizes.size)
    # Sizes up to _CACHED_SIZE read nearly the same stretch of the prefix sums for a block: each block is
    # visited once for all of them, so its stretch comes from memory once, not once per size (the loop is
    # bound by memory traffic: on a 3.24M-sample axis 439 -> 362 ms, two axes on two cores 936 -> 692 ms).
    # Each size still sums its blocks in the same order, so the sums are the same to the bit.
    cached = [(i, int(m), n_diffs(int(m))) for i, m in enumerate(sizes) if m <= _CACHED_SIZE]
    with single_blas_thread():
        for s in range(0, max((nd for _, _, nd in cached), default=0), _CHUNK):
            for i, m, n_diff in cached:
                if s < n_diff:
                    out[i] += block_sum(s, min(_CHUNK, n_diff - s), m)
        for i, m in enumerate(int(s) for s in sizes):
            if m <= _CACHED_SIZE:
                continue
            n_diff = n_diffs(m)
            total = 0.0
            if m <= _CHUNK:
                for s in range(0, n_diff, _CHUNK):
                    total += block_sum(s, min(_CHUNK, n_diff - s), m)
            else:
                for s0 in range(0, min(m, n_diff), _CHUNK):
                    length = min(_CHUNK, m - s0)
                    here, later = buffers[0], buffers[1]
                    prev = window(s0, min(length, n_diff - s0), m, here)
                    for s in range(s0, n_diff, m):
                        nxt = window(s + m, min(length, n_diff - s), m, later)
                        d = prev[: nxt.size]
                        np.subtract(nxt, d, out=d)
                        total += float(d @ d)
                        prev, here, later = nxt, later, here
            out[i] = total
    return out


def _standard_sumsq(y: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Sum of squared non-overlapping differences of adjacent cluster sums (IEEE Std 952 clusters)."""
    out = np.empty(sizes.size)
    for i, m in enumerate(sizes):
        k = y.size // m
        sums = y[: k * m].reshape(k, m).sum(axis=1)
        d = np.diff(sums)
        out[i] = _sumsq(d)
    return out


def n_terms(n: int, m: np.ndarray, overlapping: bool) -> np.ndarray:
    """Number of second differences at each cluster size: ``N - 2m + 1`` or ``floor(N/m) - 1``."""
    m = np.asarray(m, dtype=np.int64)
    return (n - 2 * m + 1) if overlapping else (n // m - 1)


def _sumsq_columns(centred: np.ndarray, sizes: np.ndarray, grid: str, overlapping: bool) -> np.ndarray:
    """Sums of squared second differences (times fs), shape (n_sizes, n_axes), of mean-removed (n, n_axes) data.

    `centred` is overwritten (callers pass their own copy).
    """
    sums = np.empty((sizes.size, centred.shape[1]))
    for j in range(centred.shape[1]):
        col = centred[:, 0] if centred.shape[1] == 1 else np.ascontiguousarray(centred[:, j])
        if grid == "all":
            from . import _allm

            full = _allm.overlapping_sumsq_all(col) if overlapping else _allm.standard_sumsq_all(col)
            sums[:, j] = full[sizes - 1]
        elif overlapping and np.array_equal(sizes, 2 ** np.arange(sizes.size)):
            sums[:, j] = _octave_overlapping_sumsq(col, sizes.size)  # col is ours to overwrite
        elif overlapping:
            sums[:, j] = _overlapping_sumsq(col, sizes)
        else:
            sums[:, j] = _standard_sumsq(col, sizes)
    return sums


def allan_variance(y: np.ndarray, fs: float = 1.0, m: Grid | str | np.ndarray = "octave", *,
                   overlapping: bool = True, per_decade: int = 10, target_error: float = 0.25,
                   progress: bool = False) -> AllanResult:
    """Allan variance of rate data (IEEE Std 952 Annex C; NIST SP 1065 Eq. 8 and 10; paper Eq. 8).

    Parameters
    ----------
    y : array_like or dask.array.Array, shape (n,) or (n, n_axes)
        Rate samples (e.g. deg/s, m/s**2 or raw integer counts), uniformly sampled; each column is an axis.
        The mean of each axis is removed before the phase is formed: the Allan variance does not depend on a
        constant offset, and removing it keeps precision on an accelerometer axis near 9.81 m/s**2.
    fs : float
        Sampling frequency in Hz.
    m : {"octave", "decade", "log", "all", "variable-time"} or array_like of int
        Cluster sizes in samples, or the name of a grid (see `cluster_sizes`).
    overlapping : bool
        Use all ``N - 2m + 1`` overlapping differences (NIST SP 1065 OADEV) rather than the
        ``floor(N/m) - 1`` non-overlapping ones of IEEE Std 952.
    per_decade : int
        Points per decade for ``m="log"``.
    target_error : float
        Accuracy target of the ``"variable-time"`` grid (paper Eq. 11-12), as a fraction.
    progress : bool
        Show a progress bar over the blocks of a dask array (ignored for in-memory input).

    Returns
    -------
    AllanResult
        ``avar`` in unit**2 if ``y`` is in unit; ``tau`` in s.

    Raises
    ------
    ValueError
        For empty, too short, non-finite (naming the first bad sample), 3-D or transposed input (more axes
        than samples), data so large that the variance overflows, ``fs <= 0``, or a cluster size beyond
        ``floor((n-1)/2)``.
    TypeError
        For ``overlapping`` that is not a bool (a string such as ``'no'`` would read as True).

    Notes
    -----
    A ``dask.array.Array`` (chunked along time) is computed block by block in bounded memory, without
    forming the phase or reading the series whole (`imuavar._chunked`); every grid but ``"all"`` is
    supported, and the result equals the in-memory one to rounding. ``progress=True`` shows a bar over its
    blocks on stderr (dask input only).

    Examples
    --------
    >>> import numpy as np
    >>> y = np.random.default_rng(0).normal(0.0, 0.1, size=(10_000, 3))  # white rate noise, 3 axes
    >>> res = allan_variance(y, fs=100.0, m="octave")
    >>> res.avar.shape, float(res.tau[0])
    ((13, 3), 0.01)
    >>> round(float(res.adev[0, 0]), 2)  # ADEV at one sample = the samples' standard deviation
    0.1
    """
    fs = check_fs(fs)
    overlapping = check_bool(overlapping, "overlapping")
    per_decade = check_int(per_decade, "per_decade")
    target_error = check_real(target_error, "target_error")
    if hasattr(y, "__dask_graph__"):
        from ._chunked import allan_variance_chunked

        return allan_variance_chunked(y, fs, m, overlapping=overlapping, per_decade=per_decade,
                                      target_error=target_error, progress=progress)
    data = as_rate_array(y, check_finite=False)  # _centred checks finiteness through the mean
    n = data.shape[0]
    sizes, grid = _resolve_sizes(n, m, per_decade=per_decade, target_error=target_error)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, naming the sample
        sums = _sumsq_columns(_centred(data), sizes, grid, overlapping)
        result = _result(sums, sizes, n, fs, overlapping=overlapping, grid=grid, one_d=np.ndim(y) == 1)
    if not np.all(np.isfinite(result.avar)):
        raise_overflow(data, ~np.all(np.isfinite(result.avar.reshape(sizes.size, -1)), axis=0))
    return result


def _result(sums: np.ndarray, sizes: np.ndarray, n: int, fs: float, *, overlapping: bool, grid: str,
            one_d: bool) -> AllanResult:
    """`AllanResult` from the sums of squared differences, shape (n_m, n_axes) (NIST SP 1065 Eq. 8, 10)."""
    terms = n_terms(n, sizes, overlapping)
    avar = sums / (2.0 * sizes[:, None].astype(float) ** 2 * terms[:, None])
    if one_d:
        avar = avar[:, 0]
    variable = grid == "variable-time"
    method = ("variable-time" if variable else "standard") if not overlapping else (
        "variable-time-overlapping" if variable else "overlapping")
    return AllanResult(tau=sizes / fs, m=sizes, avar=avar, n_terms=terms, method=method, fs=fs,
                       n_samples=n, overlapping=overlapping, grid=grid)


def standard_avar(y: np.ndarray, fs: float = 1.0, m: Grid | str | np.ndarray = "octave") -> AllanResult:
    """Standard (non-overlapping) Allan variance, IEEE Std 952 clusters. See `allan_variance`."""
    return allan_variance(y, fs, m, overlapping=False)


def overlapping_avar(y: np.ndarray, fs: float = 1.0, m: Grid | str | np.ndarray = "octave") -> AllanResult:
    """Overlapping Allan variance (NIST SP 1065 Eq. 10; paper Eq. 8). See `allan_variance`."""
    return allan_variance(y, fs, m, overlapping=True)


def variable_time_avar(y: np.ndarray, fs: float = 1.0, *, target_error: float = 0.25) -> AllanResult:
    """Variable-time Allan variance: non-overlapping, sizes ``2**i`` up to the Eq. (11) limit (paper Eq. 12)."""
    return allan_variance(y, fs, "variable-time", overlapping=False, target_error=target_error)


def variable_time_overlapping_avar(y: np.ndarray, fs: float = 1.0, *,
                                   target_error: float = 0.25) -> AllanResult:
    """The paper's method: overlapping differences on the variable-time grid (paper Section 2)."""
    return allan_variance(y, fs, "variable-time", overlapping=True, target_error=target_error)


def segmented_avar(y: np.ndarray, fs: float, segments, m: Grid | str | np.ndarray = "octave", *,
                   overlapping: bool = True, per_decade: int = 10) -> AllanResult:
    """Allan variance of a record with gaps, from its gap-free segments combined with exact term counts.

    Each segment ``y[start:stop]`` gives its own sums of squared second differences (its mean removed, no
    difference straddles a gap); at each cluster size the sums and the term counts (``L - 2m + 1`` or
    ``floor(L/m) - 1`` for a segment of ``L`` samples, zero where ``m`` exceeds ``floor((L-1)/2)``) are
    added over segments, and

        avar(tau) = sum_s S_s(m) / (2 tau**2 sum_s n_s(m)),

    the estimator of `allan_variance` (IEEE Std 952 Annex C; NIST SP 1065 Eq. 10) over the differences that
    lie within one segment. With one segment it equals `allan_variance`.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, n_axes)
        Rate samples, the segments one after another.
    fs : float
        Sampling frequency in Hz.
    segments : sequence of (int, int)
        ``[start, stop)`` sample ranges, increasing and not overlapping (``frame.attrs["segments"]`` of a
        reader with ``--on-gap segments``).
    m : {"octave", "decade", "log", "all", "variable-time"} or array_like of int
        Cluster sizes, or a grid (`cluster_sizes`) for the longest segment.
    overlapping : bool
        Overlapping differences within each segment (default) or IEEE Std 952's non-overlapping ones.
    per_decade : int
        Points per decade for ``m="log"``.

    Returns
    -------
    AllanResult
        ``n_terms`` the summed counts; ``n_samples`` the samples in all segments.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.random.default_rng(0).normal(size=3000)
    >>> res = segmented_avar(y, 100.0, [(0, 1000), (1000, 3000)], m=[1, 10])
    >>> res.n_terms.tolist()    # (1000 - 2m + 1) + (2000 - 2m + 1)
    [2998, 2962]
    """
    fs = check_fs(fs)
    data = as_rate_array(y, check_finite=False)
    bounds = _check_segments(segments, data.shape[0])
    longest = max(b - a for a, b in bounds)
    if longest < 3:
        raise ValueError(f"the longest segment has {longest} samples; at least 3 are needed for one difference")
    bad = [(a, np.argwhere(~np.isfinite(data[a:b]))) for a, b in bounds]
    if any(where.size for _, where in bad):  # named by its index in the record, not in its segment
        a, where = next((a, where) for a, where in bad if where.size)
        idx, ax = int(where[0][0]) + a, int(where[0][1])
        raise ValueError(non_finite_message(idx, ax, data[idx, ax], sum(len(w) for _, w in bad), data.shape[1]))
    sizes, grid = _resolve_sizes(longest, m, per_decade=per_decade, target_error=0.25)
    sums = np.zeros((sizes.size, data.shape[1]))
    terms = np.zeros(sizes.size, dtype=np.int64)
    for a, b in bounds:
        usable = int(np.searchsorted(sizes, max_cluster_size(b - a), side="right")) if b - a >= 3 else 0
        if usable:
            sums[:usable] += _sumsq_columns(_centred(data[a:b]), sizes[:usable], grid, overlapping)
            terms[:usable] += n_terms(b - a, sizes[:usable], overlapping)
    avar = sums / (2.0 * sizes[:, None].astype(float) ** 2 * terms[:, None])
    if np.ndim(y) == 1:
        avar = avar[:, 0]
    return AllanResult(tau=sizes / fs, m=sizes, avar=avar, n_terms=terms,
                       method="overlapping" if overlapping else "standard", fs=fs,
                       n_samples=int(sum(b - a for a, b in bounds)), overlapping=overlapping, grid=grid)


def _check_segments(segments, n: int) -> list[tuple[int, int]]:
    try:
        bounds = [(int(a), int(b)) for a, b in segments]
    except (TypeError, ValueError):
        raise ValueError(f"segments must be (start, stop) pairs of sample indices, got {segments!r}") from None
    if not bounds:
        raise ValueError("segments is empty")
    previous = 0
    for a, b in bounds:
        if not (previous <= a < b <= n):
            raise ValueError(f"segment ({a}, {b}) is empty, overlaps the one before, or is beyond the {n} samples")
        previous = b
    return bounds


VARIANTS: dict[str, Callable[..., AllanResult]] = {
    "standard": standard_avar,
    "overlapping": overlapping_avar,
    "variable-time": variable_time_avar,
    "variable-time-overlapping": variable_time_overlapping_avar,
}

ESTIMATORS: dict[str, tuple[str, bool]] = {
    "standard": ("octave", False),
    "overlapping": ("octave", True),
    "variable-time": ("variable-time", False),
    "variable-time-overlapping": ("variable-time", True),
    "all-m overlapping": ("all", True),
    "all-m standard": ("all", False),
}
"""The named estimators the paper and the notebooks compare: each one's cluster-size grid and overlap.

``allan_variance(y, fs, grid, overlapping=overlapping)`` computes one (the first four are also `VARIANTS`)."""

