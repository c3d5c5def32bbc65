"""Timeline analysis of an IMU log's time stamps: rate, jitter and bursts, gaps, duplicates, time unit.

Every reader hands its time stamps here. The model is that of an evenly sampled sensor whose samples are
stamped late by a bounded delay (host stamps: USB polling, a serial line, FIFOs read in bursts, a coarse
clock): sample ``j`` is stamped at

    t_j = t0 + (j + c_j) / fs + e_j,

where ``e_j`` is the delay, bounded but possibly many periods (a host pause followed by a burst of queued
samples), and ``c_j`` the number of samples missing before ``j``, a step function: a *gap* is a step of the
line, which the stamps after it never make up, whereas after a delay the stamps catch up with the line.
So a gap is told from a burst by the *lower envelope* of the deviations from the line: the minimum over
windows of ``W`` samples finds the same floor before and after a burst, and a floor raised for good by a
whole number of periods after a gap (`imuavar._envelope.find_steps`). ``W`` starts at four times the
longest pause between stamps and is doubled until what it finds is stable (a window shorter than the
stamps' own pattern sees bursts as rises and falls that cancel, or a packet beat as regular 1-sample rises;
a real gap is the same step at every window). The rate is the slope of the line: a long-span estimate
refined on the envelope, then by least squares within the gap-free stretches. Gaps closer than ``W``
samples are reported as one, with their counts added. Duplicate stamps and stamps going backwards are
counted; they are harmless while the stamps stay in the band around the line (a coarse clock, samples
read in one packet). The stamps of an integer counter that wraps around (a 32-bit microsecond counter every
4294.967296 s) are unwrapped first (`imuavar._counter`), and each wrap is reported.

Messages name the command-line flags that change the outcome (``--on-gap``, ``--max-gap``,
``--ignore-time``, ``--time-unit``, ``--time-column``, ``--fs``).
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np

from . import _counter, _envelope

__all__ = ["ON_GAP", "TIME_UNITS", "Gap", "GapError", "TimeOptions", "Timeline", "analyze",
           "given_rate", "infer_unit", "regularize"]

#: Factor from each supported time unit to s.
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
ON_GAP: tuple[str, ...] = ("error", "segments", "interpolate")
TIME_BASES: tuple[str, ...] = ("header", "record")

#: Rates (Hz) an IMU log is taken to have when the time unit is inferred from the stamps' spacing: a core
#: band narrower than the factor 1000 between units (so at most one unit fits), then a wider band.
CORE_RATES_HZ = (10.0, 2000.0)
WIDE_RATES_HZ = (1.0, 10_000.0)
#: Epoch stamps (2000-01-01 to 2100-01-01 in s) identify their unit by magnitude alone.
EPOCH_S = (946_684_800.0, 4_102_444_800.0)
_MAX_LISTED = 5

_UNIT_PATTERNS: tuple[tuple[str, str], ...] = (
    ("ns", r"(^|[^a-z])(ns|nsec|nsecs|nanosec|nanosecs|nanoseconds?)([^a-z]|$)"),
    ("us", r"(^|[^a-z])(us|usec|usecs|µs|micros|microseconds?)([^a-z]|$)"),
    ("ms", r"(^|[^a-z])(ms|msec|msecs|millis|milliseconds?)([^a-z]|$)"),
    ("s", r"(^|[^a-z])(s|sec|secs|seconds?)([^a-z]|$)"),
)
#: Time columns whose unit is fixed by convention: ``rostopic echo -p`` writes ``%time`` and the header stamp
#: in ns.
_NAMED_UNITS = {"%time": "ns", "field.header.stamp": "ns"}


class GapError(ValueError):
    """The time stamps show gaps that the chosen ``--on-gap`` does not accept; ``.timeline`` has the numbers."""

    def __init__(self, message: str, timeline: Timeline) -> None:
        super().__init__(message)
        self.timeline = timeline


@dataclass(frozen=True)
class TimeOptions:
    """The reader's choices about time stamps, one field per command-line flag.

    Attributes
    ----------
    column : str, optional
        ``--time-column``: the time column's name (default: recognised by name, see the readers).
    unit : {"s", "ms", "us", "ns"}, optional
        ``--time-unit``: the stamps' unit (default: inferred, `infer_unit`).
    ignore : bool
        ``--ignore-time``: do not use the stamps; the samples are taken as evenly spaced at ``--fs`` or the
        file's stated rate (refused with ``--on-gap segments`` or ``interpolate``, which no gap would reach).
    on_gap : {"error", "segments", "interpolate"}
        ``--on-gap``: a gap is an error (default); or the gap-free stretches are analysed as segments; or
        gaps of up to `max_gap` samples are filled by linear interpolation.
    max_gap : int, optional
        ``--max-gap``: the largest gap, in samples, that ``interpolate`` fills (refused with another
        ``on_gap``, which would ignore it).
    base : {"header", "record"}
        ``--time-base`` for bags and rostopic exports: the message's ``header.stamp`` (default) or the time
        the recorder received it.
    """

    column: str | None = None
    unit: str | None = None
    ignore: bool = False
    on_gap: Literal["error", "segments", "interpolate"] = "error"
    max_gap: int | None = None
    base: Literal["header", "record"] = "header"

    def __post_init__(self) -> None:
        if self.on_gap not in ON_GAP:
            raise ValueError(f"--on-gap must be one of {', '.join(ON_GAP)}, got {self.on_gap!r}")
        if self.unit is not None and self.unit not in TIME_UNITS:
            raise ValueError(f"--time-unit must be one of {', '.join(TIME_UNITS)}, got {self.unit!r}")
        if self.base not in TIME_BASES:
            raise ValueError(f"--time-base must be one of {', '.join(TIME_BASES)}, got {self.base!r}")
        if self.max_gap is not None and (isinstance(self.max_gap, bool) or int(self.max_gap) != self.max_gap
                                         or self.max_gap < 1):
            raise ValueError(f"--max-gap must be a positive whole number of samples, got {self.max_gap!r}")
        if self.on_gap == "interpolate" and self.max_gap is None:
            raise ValueError("--on-gap interpolate needs --max-gap N (the largest gap to fill, in samples)")
        if self.on_gap != "interpolate" and self.max_gap is not None:
            raise ValueError(f"--max-gap {self.max_gap} applies to --on-gap interpolate only (--on-gap {self.on_gap} "
                             f"would ignore it): add --on-gap interpolate, or drop --max-gap")
        if self.ignore and (self.column is not None or self.unit is not None):
            raise ValueError("--ignore-time contradicts --time-column/--time-unit")
        if self.ignore and self.on_gap != "error":
            raise ValueError(f"{self.gap_flags()} has no effect with --ignore-time (the stamps are not read, so no "
                             f"gap is found): drop {self.gap_flags()}, or drop --ignore-time")

    def gap_flags(self) -> str:
        """The ``--on-gap`` (and ``--max-gap``) flags as given; empty for the default."""
        if self.on_gap == "error":
            return ""
        return f"--on-gap {self.on_gap}" + (f" --max-gap {self.max_gap}" if self.max_gap is not None else "")

    def suggest_ignore_time(self, message: str) -> str:
        """`message` with its suggestion of ``--ignore-time`` saying to drop ``--on-gap``, which it refuses."""
        if not self.gap_flags():
            return message
        return message.replace("--ignore-time", f"--ignore-time (in place of {self.gap_flags()})", 1)


@dataclass(frozen=True)
class Gap:
    """A step of the line: samples missing (``missing > 0``) or more samples than the time allows (``< 0``).

    Attributes
    ----------
    index : int
        0-based index of the first sample after the step.
    time_s : float
        Its time stamp, s after the first sample.
    line : int or None
        Its 1-based line in the file, where the reader knows it.
    missing : int
        Samples missing at the step (negative: samples in excess, e.g. repeated rows or a clock set back).
    """

    index: int
    time_s: float
    line: int | None
    missing: int

    def where(self) -> str:
        """``t = 12.3 s (sample 1234, line 1236)``."""
        line = f", line {self.line}" if self.line is not None else ""
        return f"t = {self.time_s:.6g} s (sample {self.index}{line})"

    def describe(self) -> str:
        """One clause naming the place and the count."""
        if self.missing > 0:
            return f"{self.missing} sample(s) missing before {self.where()}"
        return (f"{-self.missing} sample(s) more than the time allows before {self.where()} (repeated rows or a "
                f"clock set back)")


@dataclass(frozen=True)
class Timeline:
    """What the time stamps say: the rate (slope of the line), its jitter, gaps, duplicates, the unit.

    Attributes
    ----------
    fs : float
        Sampling frequency in Hz: the slope of the line through the stamps (or ``--fs``/the file's rate,
        see `fs_source`).
    fs_source : str
        Where `fs` comes from.
    fs_line : float or None
        The slope of the line in Hz (None without stamps).
    unit, unit_source : str
        The stamps' unit (``s``, ``ms``, ``us``, ``ns``) and how it was established.
    n_samples : int
        Number of stamps.
    duration_s : float
        Last stamp minus first, s.
    interval_median_s, interval_mean_s, interval_max_s : float
        Statistics of the intervals between consecutive stamps, s.
    jitter_median_s, jitter_p99_s, jitter_max_s : float
        Median, 99th percentile and maximum of the absolute deviation of the stamps from the (stepped) line, s.
    gaps : tuple of Gap
        Steps of the line, in order.
    segments : tuple of (int, int)
        ``[start, stop)`` sample ranges between gaps.
    n_duplicates, n_backwards : int
        Intervals of zero length and intervals going backwards.
    first_duplicate, first_backward : int or None
        Sample index after the first such interval.
    window : int
        Samples per window of the lower envelope (`imuavar._envelope.find_steps`).
    lines_known : bool
        Whether sample indices map to file lines (then ``first_line`` is the line of sample 0).
    first_line : int or None
        1-based file line of sample 0.
    wraps : tuple of int
        Samples after which an integer counter wrapped around (`imuavar._counter`): its modulus,
        ``2**wrap_bits`` in `unit`, was added to them and every later stamp.
    wrap_bits : int or None
        The width of that counter.
    notes : tuple of str
        Findings for the console (`describe`).
    unit_doubts : tuple of str
        The notes that doubt the stamps' unit (a ``--time-unit`` whose rate is implausible where the unit the
        stamps suggest gives a plausible one): every rate and noise term would be off by a constant factor.
    """

    fs: float
    fs_source: str
    fs_line: float | None = None
    unit: str | None = None
    unit_source: str = ""
    n_samples: int = 0
    duration_s: float = 0.0
    interval_median_s: float = math.nan
    interval_mean_s: float = math.nan
    interval_max_s: float = math.nan
    jitter_median_s: float = math.nan
    jitter_p99_s: float = math.nan
    jitter_max_s: float = math.nan
    gaps: tuple[Gap, ...] = ()
    segments: tuple[tuple[int, int], ...] = ()
    n_duplicates: int = 0
    n_backwards: int = 0
    first_duplicate: int | None = None
    first_backward: int | None = None
    window: int = 0
    first_line: int | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    wraps: tuple[int, ...] = ()
    wrap_bits: int | None = None
    unit_doubts: tuple[str, ...] = field(default_factory=tuple)

    @property
    def has_stamps(self) -> bool:
        """False when the rate was taken as given (no time column, or ``--ignore-time``)."""
        return self.fs_line is not None

    @property
    def n_missing(self) -> int:
        """Samples missing over all gaps (steps with excess samples not counted)."""
        return sum(g.missing for g in self.gaps if g.missing > 0)

    @property
    def evenly_spaced(self) -> bool:
        """True when every stamp is within half a period of the line."""
        return self.has_stamps and self.jitter_max_s <= 0.5 / self.fs_line

    def jitter_statement(self) -> str:
        """One sentence on the spacing of the stamps, with the numbers."""
        if not self.has_stamps:
            return f"no time stamps used: samples taken as evenly spaced at {self.fs:g} Hz ({self.fs_source})"
        ms = 1e3
        text = (f"time stamps ({self.unit}, {self.unit_source}): a line at {self.fs_line:.6g} Hz; intervals median "
                f"{self.interval_median_s * ms:.3g} ms, mean {self.interval_mean_s * ms:.3g} ms, max "
                f"{self.interval_max_s * ms:.3g} ms; deviation from the line median "
                f"{self.jitter_median_s * ms:.3g} ms, p99 {self.jitter_p99_s * ms:.3g} ms, max "
                f"{self.jitter_max_s * ms:.3g} ms")
        if not self.evenly_spaced:
            text += (f" ({self.jitter_max_s * self.fs_line:.3g} periods: host stamps that jitter or come in bursts; "
                     f"the rate is the line's slope, not the median interval)")
        return text

    def describe(self) -> list[str]:
        """The findings a user should read: jitter (if any), duplicates, backward stamps, gaps, notes."""
        out = list(self.notes)
        if not self.has_stamps:
            return out
        if self.wraps:
            listed = ", ".join(self._place(k) for k in self.wraps[:_MAX_LISTED])
            more = f" (and {len(self.wraps) - _MAX_LISTED} more)" if len(self.wraps) > _MAX_LISTED else ""
            out.append(f"the time stamps are a {self.wrap_bits}-bit counter that wrapped around {len(self.wraps)} "
                       f"time(s), stepping back by 2**{self.wrap_bits} {self.unit} "
                       f"({(1 << self.wrap_bits) * TIME_UNITS[self.unit]:.10g} s) less one period, at {listed}{more}; "
                       f"unwrapped: 2**{self.wrap_bits} {self.unit} added to the stamps from each wrap on")
        if not self.evenly_spaced:
            out.append(self.jitter_statement())
        if self.n_duplicates:
            out.append(f"{self.n_duplicates} duplicate time stamp(s), the first at {self._place(self.first_duplicate)}")
        if self.n_backwards:
            out.append(f"{self.n_backwards} time stamp(s) going backwards, the first at "
                       f"{self._place(self.first_backward)}")
        if self.gaps:
            listed = "; ".join(g.describe() for g in self.gaps[:_MAX_LISTED])
            more = f" (and {len(self.gaps) - _MAX_LISTED} more)" if len(self.gaps) > _MAX_LISTED else ""
            out.append(f"{len(self.gaps)} gap(s) in the time stamps, {self.n_missing} sample(s) missing: "
                       f"{listed}{more}")
        return out

    def _place(self, index: int | None) -> str:
        line = f", line {self.first_line + index}" if self.first_line is not None and index is not None else ""
        return f"sample {index}{line}"

    def to_dict(self) -> dict:
        """Plain types, for JSON."""
        d = asdict(self)
        d["gaps"] = [asdict(g) for g in self.gaps]
        d["segments"] = [list(s) for s in self.segments]
        d["notes"] = list(self.notes)
        d["wraps"] = list(self.wraps)
        d["unit_doubts"] = list(self.unit_doubts)
        return d


def infer_unit(stamps: np.ndarray, name: str | None = None, period: float | None = None) -> tuple[str, str]:
    """The unit of raw time stamps: from the column name, else from their magnitude, else from their spacing.

    Parameters
    ----------
    stamps : ndarray
        Raw stamps in their own unit.
    name : str, optional
        The time column's name: a unit in it (``time_ms``, ``t [us]``, ``stamp_ns``, ``sec``) decides;
        ``%time`` and ``field.header.stamp`` (``rostopic echo -p``) are ns.
    period : float, optional
        The stamps' period in their own unit (default: a median over long spans).

    Returns
    -------
    unit : str
        ``"s"``, ``"ms"``, ``"us"`` or ``"ns"``.
    reason : str
        How it was decided, for the console.

    Examples
    --------
    >>> import numpy as np
    >>> infer_unit(np.arange(0, 1000, 10.0))[0]       # 10 ms apart: 100 Hz
    'ms'
    >>> infer_unit(1.7e18 + np.arange(5) * 5e6)[0]   # epoch nanoseconds
    'ns'
    """
    if name is not None:
        low = name.strip().lower()
        if low in _NAMED_UNITS:
            return _NAMED_UNITS[low], f"column {name!r} (rostopic echo -p)"
        for unit, pattern in _UNIT_PATTERNS:
            if re.search(pattern, low):
                return unit, f"from the column name {name!r}"
    first = float(stamps[0])
    epoch = [u for u, f in TIME_UNITS.items() if EPOCH_S[0] <= first * f <= EPOCH_S[1]]
    if len(epoch) == 1:
        return epoch[0], "inferred: epoch time stamps"
    if period is None:
        period = _envelope.robust_period(stamps)
    if not (period > 0 and math.isfinite(period)):
        return "s", "assumed (the stamps do not advance)"
    core = [u for u, f in TIME_UNITS.items() if CORE_RATES_HZ[0] <= 1 / (period * f) <= CORE_RATES_HZ[1]]
    wide = [u for u, f in TIME_UNITS.items() if WIDE_RATES_HZ[0] <= 1 / (period * f) <= WIDE_RATES_HZ[1]]
    rates = ", ".join(f"{1 / (period * TIME_UNITS[u]):.4g} Hz in {u}" for u in wide)
    if core:
        others = ", ".join(f"{1 / (period * TIME_UNITS[u]):.4g} Hz in {u}" for u in wide if u != core[0])
        extra = f"; {others} would also be possible: --time-unit sets it" if others else ""
        return core[0], f"inferred from the spacing ({1 / (period * TIME_UNITS[core[0]]):.4g} Hz){extra}"
    if wide:
        return wide[-1], f"inferred from the spacing ({rates}; --time-unit sets it)"
    return "s", f"assumed: no unit gives an IMU rate ({1 / period:.4g} per unit); --time-unit sets it"


def analyze(stamps: np.ndarray, *, unit: str | None = None, name: str | None = None, fs: float | None = None,
            first_line: int | None = None, overwrite: bool = False, unit_source: str | None = None) -> Timeline:
    """Analyse time stamps: unit, rate (the line's slope), jitter, gaps, duplicates and backward steps.

    Parameters
    ----------
    stamps : ndarray, shape (n,)
        Raw time stamps (float or integer) in `unit`.
    unit : {"s", "ms", "us", "ns"}, optional
        Their unit (``--time-unit``); default `infer_unit`.
    name : str, optional
        The time column's name (for `infer_unit` and messages).
    fs : float, optional
        The rate to analyse at (``--fs``), Hz; default the line's slope. Gaps are always found on the line.
    first_line : int, optional
        1-based file line of the first stamp, when stamps are consecutive lines.
    overwrite : bool
        Float64 `stamps` may be overwritten (by s from the first stamp), saving a copy of a long column.
    unit_source : str, optional
        Why `unit` is known, for messages, when the format fixes it (a bag's ns); default ``--time-unit``.

    Returns
    -------
    Timeline

    Raises
    ------
    ValueError
        Fewer than two stamps, non-finite stamps, stamps that never advance, or a ``--fs`` far from the line.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(1000) / 99.37                       # an evenly sampled sensor at 99.37 Hz
    >>> t = np.delete(t, [400, 401, 402])                 # three samples lost
    >>> tl = analyze(t, unit="s")
    >>> round(tl.fs, 2), [(g.index, g.missing) for g in tl.gaps], tl.segments
    (99.37, [(400, 3)], ((0, 400), (400, 997)))
    """
    raw = np.asarray(stamps)
    n = raw.size
    if raw.ndim != 1 or n < 2:
        raise ValueError(f"need at least two time stamps, got {n}")
    if not np.issubdtype(raw.dtype, np.integer):
        raw = raw.astype(np.float64, copy=False)
        bad = np.flatnonzero(~np.isfinite(raw))
        if bad.size:
            raise ValueError(f"time stamp {raw[bad[0]]} at sample {bad[0]} is not a finite number")
    wraps = _counter.find_wraps(raw)
    if wraps is not None:  # a 32-bit us counter restarting every 4294.967296 s: not a clock set back
        raw = _counter.unwrap(raw, wraps, in_place=overwrite)
    first_stamp = raw[0]
    # Relative to the first stamp before any float conversion: int64 ns epoch stamps stay exact.
    if overwrite and raw.dtype == np.float64 and raw.flags.writeable:
        rel = raw
        rel -= raw[0]
    else:
        rel = raw - raw[0]
        rel = rel.astype(np.float64) if rel.dtype != np.float64 else rel
    period_raw = _envelope.robust_period(rel)
    if not (period_raw > 0):
        raise ValueError("the time stamps do not advance (most are equal); use --ignore-time with --fs")
    notes: list[str] = []
    doubts: list[str] = []
    if unit is None:
        unit, unit_source = infer_unit(np.asarray([first_stamp]), name, period_raw)  # raw may be overwritten
        if "would also be possible" in unit_source or "--time-unit" in unit_source:
            notes.append(f"time unit {unit}: {unit_source}")
    else:
        if unit_source is None:  # --time-unit: used as given, but not believed without a look at the stamps
            doubts += _given_unit_doubt(unit, first_stamp, name, period_raw)
        unit_source = unit_source or "given (--time-unit)"
    t = rel
    if TIME_UNITS[unit] != 1.0:
        t *= TIME_UNITS[unit]
    del rel
    period = period_raw * TIME_UNITS[unit]
    rate = 1.0 / period
    notes += doubts
    if not (0.01 <= rate <= 1e6) and not doubts:
        notes.append(f"the stamps imply {rate:.4g} Hz in {unit}, not an IMU rate: check --time-unit")

    dt = np.diff(t)
    dup, back = dt == 0, dt < 0
    n_dup, n_back = int(np.count_nonzero(dup)), int(np.count_nonzero(back))
    first_dup = int(np.argmax(dup)) + 1 if n_dup else None
    first_back = int(np.argmax(back)) + 1 if n_back else None
    del dup, back
    mean_dt, max_dt = float(dt.mean()), float(dt.max())
    intervals = _order_stats(dt, (0.5, 0.999), in_place=True)  # dt is reordered: the facts in order come first
    del dt
    width = _envelope.window_width(intervals[1], period)
    interval_stats = (intervals[0], mean_dt, max_dt)
    steps, width, period = _envelope.resolve(t, period, width)
    period, dev = _envelope.line_fit(t, steps, residuals=True)
    fs_line = 1.0 / period
    np.abs(dev, out=dev)
    jitter = (*_order_stats(dev, (0.5, 0.99), in_place=True), float(dev.max()))
    del dev
    segments = _envelope.segments(n, steps)
    gaps = tuple(Gap(index=int(k) + 1, time_s=float(t[k + 1]), line=None if first_line is None else first_line + k + 1,
                     missing=int(m)) for k, m in steps.items())
    fs_used, fs_source = fs_line, "the slope of the line through the time stamps"
    if fs is not None:
        if abs(fs / fs_line - 1.0) > 0.05:
            raise ValueError(f"--fs {fs:g} Hz contradicts the time stamps, which advance at {fs_line:.6g} Hz "
                             f"(unit {unit}, {unit_source}); check --time-unit, or use --ignore-time")
        if abs(fs / fs_line - 1.0) > 1e-3:
            notes.append(f"--fs {fs:g} Hz used, but the time stamps advance at {fs_line:.6g} Hz "
                         f"({100 * (fs / fs_line - 1):+.2g} %)")
        fs_used, fs_source = float(fs), "--fs"
    return Timeline(
        fs=float(fs_used), fs_source=fs_source, fs_line=float(fs_line), unit=unit, unit_source=unit_source,
        n_samples=n, duration_s=float(t[-1] - t[0]), interval_median_s=interval_stats[0],
        interval_mean_s=interval_stats[1], interval_max_s=interval_stats[2], jitter_median_s=jitter[0],
        jitter_p99_s=jitter[1], jitter_max_s=jitter[2], gaps=gaps, segments=tuple(segments), n_duplicates=n_dup,
        n_backwards=n_back, first_duplicate=first_dup, first_backward=first_back, window=width,
        first_line=first_line, notes=tuple(notes), wraps=() if wraps is None else wraps.indices,
        wrap_bits=None if wraps is None else wraps.bits, unit_doubts=tuple(doubts))


def _given_unit_doubt(unit: str, first_stamp, name: str | None, period_raw: float) -> list[str]:
    """The warning for a ``--time-unit`` whose rate is not an IMU log's (outside `WIDE_RATES_HZ`) where the unit
    `infer_unit` finds gives a usual one (within `CORE_RATES_HZ`: stamps in us read with ``--time-unit ms`` give
    0.1 Hz instead of 100 Hz)."""
    rate = 1.0 / (period_raw * TIME_UNITS[unit])
    if WIDE_RATES_HZ[0] <= rate <= WIDE_RATES_HZ[1]:
        return []
    inferred, why = infer_unit(np.asarray([first_stamp]), name, period_raw)
    other = 1.0 / (period_raw * TIME_UNITS[inferred])
    if inferred == unit or not CORE_RATES_HZ[0] <= other <= CORE_RATES_HZ[1]:
        return []
    return [f"--time-unit {unit} gives {rate:.4g} Hz, not the rate of an IMU log ({WIDE_RATES_HZ[0]:g}-"
            f"{WIDE_RATES_HZ[1]:g} Hz); read as {inferred} ({why}) the stamps give {other:.4g} Hz: pass --time-unit "
            f"{inferred} if that is their unit (--time-unit {unit} is used, as given)"]


def _order_stats(x: np.ndarray, quantiles: tuple[float, ...], in_place: bool = False) -> tuple[float, ...]:
    """Quantiles (lower order statistics, no interpolation) by one partition; `x` is reordered if `in_place`."""
    if x.size == 0:
        return tuple(math.nan for _ in quantiles)
    ks = [min(x.size - 1, int(q * (x.size - 1))) for q in quantiles]
    part = x if in_place else x.copy()
    part.partition(sorted(set(ks)))
    return tuple(float(part[k]) for k in ks)


def given_rate(fs: float, source: str, n_samples: int, notes: tuple[str, ...] = ()) -> Timeline:
    """A timeline without stamps: `n_samples` taken as evenly spaced at `fs` Hz (from `source`)."""
    return Timeline(fs=float(fs), fs_source=source, n_samples=int(n_samples),
                    duration_s=(n_samples - 1) / fs, segments=((0, int(n_samples)),), notes=notes)


def regularize(values: dict[str, np.ndarray], timeline: Timeline, options: TimeOptions, source: str = "",
               out: np.ndarray | None = None
               ) -> tuple[dict[str, np.ndarray], np.ndarray, tuple[tuple[int, int], ...], int]:
    """Apply ``--on-gap`` to the columns of a log.

    Parameters
    ----------
    values : dict of str to ndarray
        Columns of equal length, one value per stamp.
    timeline : Timeline
        From `analyze` (or `given_rate`).
    options : TimeOptions
        ``on_gap`` and ``max_gap``.
    source : str
        The file, for messages.
    out : ndarray, optional
        A float64 buffer of one value per stamp to hold `slots` (a time column no longer needed).

    Returns
    -------
    values : dict of str to ndarray
        The columns (with inserted samples for ``interpolate``).
    slots : ndarray of float64
        Each sample's position on the line in periods from the first (gaps counted), for the time index.
    segments : tuple of (int, int)
        Gap-free ``[start, stop)`` row ranges of the returned columns (one for ``interpolate``).
    n_inserted : int
        Samples inserted by interpolation.

    Raises
    ------
    GapError
        Gaps with ``--on-gap error``, or gaps ``interpolate`` cannot fill.
    """
    n = timeline.n_samples
    prefix = f"{source}: " if source else ""
    if not timeline.gaps:
        return values, _ramp(n, out), ((0, n),), 0
    first = timeline.gaps[0]
    if options.on_gap == "error":
        raise GapError(
            f"{prefix}{len(timeline.gaps)} gap(s) in the time stamps ({timeline.n_missing} sample(s) missing at "
            f"{timeline.fs_line:.6g} Hz), the first: {first.describe()}. Pass --on-gap segments to analyse the "
            f"gap-free stretches, --on-gap interpolate --max-gap N to fill gaps of up to N samples, or "
            f"--ignore-time --fs {timeline.fs_line:.6g} to take the samples as evenly spaced at that rate", timeline)
    missing = np.zeros(n, dtype=np.int64)
    for g in timeline.gaps:
        missing[g.index] = g.missing
    slots = _ramp(n, out)
    slots += np.cumsum(missing)
    if options.on_gap == "segments":
        return values, slots, timeline.segments, 0
    excess = [g for g in timeline.gaps if g.missing < 0]
    if excess:
        raise GapError(f"{prefix}--on-gap interpolate cannot fill a step back: {excess[0].describe()}; use "
                       f"--on-gap segments", timeline)
    largest = max(timeline.gaps, key=lambda g: g.missing)
    if largest.missing > int(options.max_gap or 0):
        raise GapError(f"{prefix}the largest gap, {largest.describe()}, is more than --max-gap {options.max_gap}; "
                       f"raise --max-gap or use --on-gap segments", timeline)
    grid = np.arange(int(slots[-1]) + 1, dtype=np.float64)
    filled = {name: np.interp(grid, slots, col) for name, col in values.items()}
    return filled, grid, ((0, grid.size),), int(grid.size - n)


def _ramp(n: int, out: np.ndarray | None) -> np.ndarray:
    """0, 1, ..., n - 1 as float64, into `out` when it fits (block by block, no temporary of length n)."""
    if out is None or out.shape != (n,) or out.dtype != np.float64:
        return np.arange(n, dtype=np.float64)
    block = 1 << 20
    for a in range(0, n, block):
        out[a: a + block] = np.arange(a, min(a + block, n), dtype=np.float64)
    return out
