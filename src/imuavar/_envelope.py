"""The lower-envelope step search behind `imuavar.timeline` (see its docstring for the model).

Deviations ``z`` are in periods from a line ``t0 + k * period``. The window minima of ``z`` are its lower
envelope: bursts and delays leave it flat, a gap raises it for good by a whole number of periods.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import minimum_filter1d

#: A step is a whole number of periods: a lasting envelope jump of at least 1 - this, and, when correcting
#: steps already placed, within this of an integer.
WHOLE_TOLERANCE = 0.3
#: Intervals whose envelope jump exceeds this are searched for a step.
STEP_THRESHOLD = 0.5
_MAX_STEP_ROUNDS = 12


def robust_period(stamps: np.ndarray, max_pairs: int = 200_000, min_lag: int = 1, ramp: float = 0.0) -> float:
    """The period of stamps that jitter, come in bursts or have gaps: a median over long spans.

    For lags ``L = 1, 2, 4, ...`` the spans ``(t[k+L] - t[k]) / L`` converge on the period as ``L``
    outgrows the bursts, while their spread (10th to 90th percentile, relative) shrinks as ``1 / L``; gaps
    widen it again once many spans contain one, and a coarse clock keeps it from vanishing at short lags.
    The mean of the spans between those percentiles at the lag of the smallest spread is returned (`analyze`
    refines it by least squares within the gap-free stretches).

    With `ramp`, the stamps are taken as ``stamps[k] + ramp * k`` (without forming that array).

    Returns
    -------
    float
        The period in the stamps' unit (NaN when they never advance).
    """
    t = np.asarray(stamps)
    n = t.size
    best = (math.inf, math.nan)
    lag = max(1, min(min_lag, (n - 1) // 8))
    while lag <= max(1, (n - 1) // 8) and lag < n:
        stride = max(1, (n - lag) // max_pairs)
        spans = ((t[lag::stride][: (n - lag + stride - 1) // stride] - t[: n - lag: stride]).astype(np.float64)
                 + ramp * lag) / lag
        q10, q90 = np.percentile(spans, [10, 90])
        central = spans[(spans >= q10) & (spans <= q90)]
        mean = float(central.mean())
        if mean > 0:
            spread = (q90 - q10) / mean
            if spread < best[0]:
                best = (spread, mean)
        lag *= 2
    return best[1]


def _window_minima(z: np.ndarray, width: int) -> np.ndarray:
    """``M[j] = min(z[j : j + width])`` for ``j = 0 .. n - width``."""
    return minimum_filter1d(z, width, origin=-(width // 2), mode="nearest")[: z.size - width + 1]


def _envelope_jumps(z: np.ndarray, width: int) -> np.ndarray:
    """For each interval k -> k+1: min of the `width` samples from k+1 on minus min of the `width` up to k.

    Windows that would run past either end are moved inside the record.
    """
    n = z.size
    minima = _window_minima(z, width)  # minima[j] = min(z[j : j + width]), j = 0 .. n - width
    last = minima.size - 1
    jumps = np.empty(n - 1, dtype=z.dtype)
    jumps[:last] = minima[1:]  # the future window's minimum, clamped at the end
    jumps[last:] = minima[last]
    jumps[: width - 1] -= minima[0]  # minus the past window's, clamped at the start
    jumps[width - 1:] -= minima[: n - width]
    return jumps


def deviations(t: np.ndarray, period: float, block: int = 1 << 20) -> np.ndarray:
    """``t / period - k`` (periods from the line through t = 0), block by block, in float32: the envelope
    needs them to a small fraction of a period, and float32 keeps 1e-3 periods up to 1e4 periods of drift."""
    z = np.empty(t.size, dtype=np.float32)
    for a in range(0, t.size, block):
        b = min(a + block, t.size)
        z[a:b] = t[a:b] / period - np.arange(a, b, dtype=np.float64)
    return z


def find_steps(z: np.ndarray, width: int) -> dict[int, int]:
    """Steps of the lower envelope of deviations ``z`` (in periods) from a line: ``{k: m}``, the line rises
    by ``m`` periods between samples ``k`` and ``k + 1``.

    A run of intervals where the envelope jump (`_envelope_jumps`) exceeds `STEP_THRESHOLD` holds a step; it
    is placed at the largest jump of the stamps among the run's first `width` intervals, its size is the
    difference of the window minima either side, rounded to whole periods; the steps found are removed and
    the search repeated, so steps closer than `width` samples are found in turn. `z` is overwritten.
    """
    n = z.size
    width = int(min(max(1, width), max(1, n // 2)))
    steps: dict[int, int] = {}
    zc = z
    for round_ in range(_MAX_STEP_ROUNDS):
        if n < 2:
            break
        jumps = _envelope_jumps(zc, width)
        flagged = np.abs(jumps) > STEP_THRESHOLD
        if not flagged.any():
            break
        edges = np.flatnonzero(np.diff(np.r_[0, flagged.astype(np.int8), 0]))
        del flagged
        placed = []
        for a in edges[::2]:  # each run's start
            k, m = _place_step(zc, jumps, int(a), width, whole=round_ > 0)
            if m:
                placed.append((int(k), m))
        del jumps
        if not placed:
            break
        for k, m in placed:
            steps[k] = steps.get(k, 0) + m
        if len(placed) <= 16:
            for k, m in placed:
                zc[k + 1:] -= m
        else:
            correction = np.zeros(n)
            for k, m in placed:
                correction[k + 1] += m
            zc -= np.cumsum(correction, out=correction)
    else:
        raise ValueError("the time stamps could not be resolved into a line with gaps "
                         f"({len(steps)} steps found so far); use --ignore-time with --fs if the sensor "
                         "samples evenly")
    return _consolidate({k: m for k, m in sorted(steps.items()) if m != 0}, width)


def _consolidate(steps: dict[int, int], width: int) -> dict[int, int]:
    """Steps closer than `width` samples: a rise and a fall of the same size cancel (the stamps came back to
    the line: an outlying stamp or a burst, which a gap never does); steps of one sign merge into one at the
    larger (gaps closer than the window are not told apart, their count adds up)."""
    out: dict[int, int] = {}
    for k in sorted(steps):
        if out:
            last = max(out)
            if k - last < width and (out[last] + steps[k] == 0 or out[last] * steps[k] > 0):
                previous = out.pop(last)
                if previous + steps[k]:
                    out[last if abs(previous) > abs(steps[k]) else k] = previous + steps[k]
                continue
        out[k] = steps[k]
    return out


def _place_step(z: np.ndarray, jumps: np.ndarray, a: int, width: int, whole: bool = False) -> tuple[int, int]:
    """The interval and size of the first step in the flagged run of intervals starting at ``a``.

    The size ``m`` is the median envelope jump over the `width` intervals from the run's start, rounded: a
    step raises the envelope for about `width` intervals by at least ``1 - WHOLE_TOLERANCE`` periods, a lone
    outlier or a wandering floor does not (and the first of two steps closer than `width` samples is so
    sized on its own). With `whole` (the rounds after the first) the jump must be within `WHOLE_TOLERANCE`
    of a whole number. Before a
    rise by ``m`` the floor is ``f0`` (the window minimum up to the run), after it ``f0 + m``, and no later
    sample lies below that: so the step follows the last sample below ``f0 + m - 1/2`` (for a fall, it
    precedes the first sample below ``f0 - 1/2``). Between that sample and the next one on the new floor the
    step may be anywhere (a burst hides it); it is placed at the largest interval there.
    """
    n = z.size
    level = float(np.median(jumps[a: a + width]))
    m = int(np.rint(level))
    if abs(level) < 1 - WHOLE_TOLERANCE or (whole and abs(level - m) > WHOLE_TOLERANCE):
        # A lone outlier or a floor wandering by less than a period (the jump does not last); after the first
        # round, the residue of a step already placed somewhere in a burst (not a whole number of periods).
        return a, 0
    lo, hi = max(0, a - width + 1), min(n, a + 2 * width)
    f0 = z[lo: a + 1].min()
    seg = z[lo:hi]
    if m > 0:  # [last sample below the new floor, next sample on it)
        below = np.flatnonzero(seg < f0 + m - STEP_THRESHOLD)
        start = lo + int(below[-1]) if below.size else a
        on_new = np.flatnonzero(seg[start - lo + 1:] <= f0 + m + STEP_THRESHOLD)
        stop = start + int(on_new[0]) if on_new.size else start
    else:  # [last sample on the old floor, first sample below it)
        below = np.flatnonzero(seg < f0 - STEP_THRESHOLD)
        stop = lo + int(below[0]) - 1 if below.size else a
        on_old = np.flatnonzero(seg[: stop - lo + 1] <= f0 + STEP_THRESHOLD)
        start = lo + int(on_old[-1]) if on_old.size else stop
    start, stop = min(max(start, 0), n - 2), min(max(stop, start), n - 2)
    k = start + int(np.argmax(np.sign(m) * np.diff(z[start: stop + 2])))
    return k, m


def _pieces(n: int, steps: dict[int, int]) -> list[tuple[int, int, float]]:
    """Gap-free ``[start, stop)`` ranges with the slot offset of their samples (missing samples before them)."""
    out, offset = [], 0.0
    for a, b in segments(n, steps):
        out.append((a, b, offset))
        offset += steps.get(b - 1, 0)
    return out


def _blocks(a: int, b: int, block: int = 1 << 20):
    for lo in range(a, b, block):
        yield lo, min(lo + block, b)


def line_fit(t: np.ndarray, steps: dict[int, int], residuals: bool = False) -> tuple[float, np.ndarray | None]:
    """Least-squares common slope (s per slot) with one intercept per gap-free segment (sums block by block);
    with `residuals`, also the stamps minus their segment's line."""
    n = t.size
    num = den = 0.0
    fits = []
    for a, b, offset in _pieces(n, steps):
        m = b - a
        if m < 2:
            fits.append((0.0, 0.0))
            continue
        k_mean = (a + b - 1) / 2.0 + offset
        t_mean = float(t[a:b].mean())
        sxy = 0.0
        for lo, hi in _blocks(a, b):
            sxy += float((np.arange(lo, hi, dtype=np.float64) + (offset - k_mean)) @ (t[lo:hi] - t_mean))
        num += sxy
        den += m * (m * m - 1) / 12.0  # sum of (k - mean)^2 over m consecutive slots
        fits.append((k_mean, t_mean))
    if den == 0:
        raise ValueError("no two consecutive time stamps between gaps to fit a rate to")
    slope = num / den
    if not residuals:
        return slope, None
    resid = np.empty(n)
    for (a, b, offset), (k_mean, t_mean) in zip(_pieces(n, steps), fits, strict=True):
        for lo, hi in _blocks(a, b):
            resid[lo:hi] = t[lo:hi] - t_mean - slope * (np.arange(lo, hi, dtype=np.float64) + (offset - k_mean))
    return slope, resid


def resolve(t: np.ndarray, period: float, width: int) -> tuple[dict[int, int], int, float]:
    """Steps, window and refined period, with the window doubled until the steps are stable.

    A window shorter than the longest stretch the stamps stay behind the line mistakes the stamps' own
    pattern for steps: a burst for a rise and a fall, the sawtooth floor of packets beating against the rate
    for a regular series of 1-sample rises. A real gap is a step at every window (two gaps closer than the
    window merge, their count adds up). So the window is accepted when it finds no step, or when twice the
    window finds steps of the same total size; otherwise it is doubled.
    """
    n = t.size
    previous = None
    while True:
        result = _steps_at(t, period, width)
        if result is not None and not result[0]:
            return result
        if result is not None and previous is not None and _size(result[0]) == _size(previous[0]):
            return previous
        if 2 * width > n // 2:
            if result is None and previous is None:
                raise ValueError("the time stamps could not be resolved into a line with gaps; use --ignore-time "
                                 "with --fs if the sensor samples evenly")
            return result if result is not None else previous
        previous = result
        width *= 2


def _envelope_period(t: np.ndarray, period: float, width: int) -> float:
    """The period refined on the lower envelope (window minima), whose spans are free of the bursts and so
    precise to about a period over the span, instead of the longest delay (`robust_period` on it)."""
    envelope = _window_minima(deviations(t, period), width)  # minus k: the slope is added back as the ramp
    ratio = robust_period(envelope, min_lag=2 * width, ramp=1.0)  # shorter lags see the plateaus of the minima
    return period * ratio if ratio > 0 and math.isfinite(ratio) else period


def _size(steps: dict[int, int]) -> int:
    return sum(abs(m) for m in steps.values())


def _steps_at(t: np.ndarray, period: float, width: int) -> tuple[dict[int, int], int, float] | None:
    """Steps at one window, the slope refined between them (until the steps stay the same); None if the
    search does not converge."""
    n = t.size
    steps: dict[int, int] = {}
    period = _envelope_period(t, period, min(width, max(1, n // 2)))
    try:
        for _ in range(4):
            found = find_steps(deviations(t, period), width)
            converged = found == steps
            steps = found
            period = line_fit(t, steps)[0]
            if converged:
                break
    except ValueError:
        return None
    return steps, width, period


def window_width(longest_pause: float, period: float) -> int:
    """Envelope window: four times the longest pause between stamps (their 99.9th percentile), in samples."""
    pause = longest_pause / period if math.isfinite(longest_pause) else 1.0
    return int(max(4, 4 * math.ceil(max(pause, 1.0))))


def segments(n: int, steps: dict[int, int]) -> list[tuple[int, int]]:
    cuts = [int(k) + 1 for k in sorted(steps)]
    starts, stops = [0, *cuts], [*cuts, n]
    return [(a, b) for a, b in zip(starts, stops, strict=True)]
