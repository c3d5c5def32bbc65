"""Time stamps of a free-running integer counter that wraps around, found and unwrapped for `imuavar.timeline`.

A microcontroller that stamps its samples with a 32-bit microsecond counter (``micros()`` of an Arduino)
starts again at 0 every 2**32 us = 4294.967296 s; a 16-bit millisecond counter every 65.536 s. At a wrap
the stamps step back by the counter's modulus less one sample period. Such a step is told from a clock set
back or repeated rows by three facts together: every stamp is a whole number in ``[0, modulus)``; the step
back plus the modulus is one sample interval, to within half a period plus the stamps' own interval
jitter; and the counter holds many periods. Any other step back is left as it is (the timeline reports it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._envelope import robust_period

#: Counter widths looked for (bits), narrowest first: the stamps' largest value decides which one fits.
COUNTER_BITS: tuple[int, ...] = (16, 32)
#: A counter must hold at least this many periods between wraps to be taken for one.
MIN_PERIODS_PER_WRAP = 8
_JITTER_QUANTILE = 0.99


@dataclass(frozen=True)
class Wraps:
    """Where an integer counter wrapped.

    Attributes
    ----------
    bits : int
        The counter's width: it counts modulo ``2**bits`` in the stamps' own unit.
    indices : tuple of int
        0-based index of the first sample after each wrap.
    """

    bits: int
    indices: tuple[int, ...]

    @property
    def modulus(self) -> int:
        """``2**bits``, in the stamps' unit."""
        return 1 << self.bits


def find_wraps(raw: np.ndarray) -> Wraps | None:
    """The wraps of a counter in raw time stamps (their own unit), or None when no step back is one.

    Parameters
    ----------
    raw : ndarray, shape (n,)
        The stamps as read (integer or float64 holding whole numbers).

    Returns
    -------
    Wraps or None

    Examples
    --------
    >>> import numpy as np
    >>> us = (4_294_900_000 + np.arange(100) * 10_000) % 2**32       # a 32-bit us counter at 100 Hz
    >>> find_wraps(us)
    Wraps(bits=32, indices=(7,))
    >>> find_wraps(np.r_[np.arange(50), np.arange(40, 90)] * 10.0) is None  # a clock set back 10 periods
    True
    """
    back = np.flatnonzero(raw[1:] < raw[:-1])
    if back.size == 0 or raw.min() < 0:
        return None
    top = float(raw.max())
    bits = next((b for b in COUNTER_BITS if top < 1 << b), None)
    if bits is None:
        return None
    modulus = float(1 << bits)
    before, after = raw[back].astype(np.float64), raw[back + 1].astype(np.float64)
    whole = (before == np.round(before)) & (after == np.round(after))
    if not whole.any():
        return None
    period = robust_period(raw)
    if not (period > 0 and MIN_PERIODS_PER_WRAP * period <= modulus):
        return None
    dt = np.diff(raw).astype(np.float64)
    ordinary = np.abs(dt[dt >= 0] - period)
    jitter = float(np.quantile(ordinary, _JITTER_QUANTILE)) if ordinary.size else 0.0
    interval = after - before + modulus  # the step's length had the counter wrapped there
    wrapped = whole & (np.abs(interval - period) <= 0.5 * period + jitter)
    if not wrapped.any():
        return None
    return Wraps(bits, tuple(int(k) + 1 for k in back[wrapped]))


def unwrap(raw: np.ndarray, wraps: Wraps, in_place: bool = False) -> np.ndarray:
    """The stamps with ``2**bits`` added after each wrap: float64 in place if allowed, else a new array (int64 for
    integer stamps, float64 otherwise)."""
    if np.issubdtype(raw.dtype, np.integer):
        out = raw.astype(np.int64)  # a uint32 column would overflow
    else:
        out = raw if in_place and raw.dtype == np.float64 and raw.flags.writeable else raw.astype(np.float64)
    ends = (*wraps.indices[1:], out.size)
    for m, (k, end) in enumerate(zip(wraps.indices, ends, strict=True), start=1):  # one pass over the stamps
        out[k:end] += m * wraps.modulus
    return out
