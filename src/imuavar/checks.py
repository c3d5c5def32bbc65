"""Checks of a static record before its Allan variance: spikes (outliers) and the accelerometers' gravity.

* `find_spikes`: samples far from their neighbourhood. A spike is not noise: a -17 deg/s sample in a static
  record folds into the AVAR as white noise (and at long tau as a step), so it is reported with its sample
  indices, and `remove_spikes` can replace it by the local median (said in every output).
* `gravity_check`: a static accelerometer triad measures 1 g; a mean magnitude far from 9.80665 m/s**2 means
  the declared unit is wrong (a log in g read as m/s**2 has magnitude ~1), which would scale every
  accelerometer term.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.ndimage

from .units import G0

__all__ = ["GravityCheck", "Spikes", "check_column", "check_gravity", "find_spikes", "gravity_check", "remove_spikes"]

_SPIKE_WINDOW = 101   # samples in the running median a sample is compared with
_MAD_TO_SD = 1.4826   # MAD of a normal variable times this is its standard deviation


@dataclass(frozen=True, eq=False)
class Spikes:
    """Outlying samples of one axis: their ``index`` (sample indices), ``value`` and the robust ``scale``
    (unit) they were judged against, at ``z`` robust standard deviations."""

    index: np.ndarray
    value: np.ndarray
    scale: float
    z: float

    def describe(self, limit: int = 5) -> str:
        shown = ", ".join(f"{int(i)} ({v:+.4g})" for i, v in zip(self.index[:limit], self.value[:limit],
                                                                   strict=True))
        more = self.index.size - limit
        return (f"{self.index.size} spike sample(s) beyond {self.z:g} robust standard deviations "
                f"({self.z * self.scale:.3g}) of the running median, at sample index {shown}"
                + (f" and {more} more" if more > 0 else ""))


def _residual(y: np.ndarray) -> np.ndarray:
    return y - scipy.ndimage.median_filter(y, size=_SPIKE_WINDOW, mode="nearest")


def find_spikes(y: np.ndarray, *, z: float = 10.0) -> Spikes:
    """Samples more than ``z`` robust standard deviations from the median of their 101-sample neighbourhood.

    The scale is the MAD of those deviations (x 1.4826), so the noise itself sets it; for Gaussian noise a
    sample passes ``z = 10`` with probability 2e-23, so no noise sample is reported in any real record.

    Examples
    --------
    >>> y = np.random.default_rng(0).normal(size=10_000)
    >>> y[[1234, 5678]] = [-17.0, 25.0]
    >>> find_spikes(y).index
    array([1234, 5678])
    """
    x = np.asarray(y, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"find_spikes takes one axis, got shape {x.shape}")
    resid = _residual(x)
    work = resid.copy()  # both medians select in place in this one copy
    np.subtract(resid, np.median(work, overwrite_input=True), out=work)
    scale = _MAD_TO_SD * float(np.median(np.abs(work, out=work), overwrite_input=True))
    if scale == 0:
        # quantised data with most samples on one level: the mean absolute deviation still scales it
        scale = float(np.mean(np.abs(resid))) * math.sqrt(math.pi / 2)
    if scale == 0:
        return Spikes(np.zeros(0, np.int64), np.zeros(0), 0.0, z)
    index = np.flatnonzero(np.abs(resid) > z * scale)
    return Spikes(index, x[index], scale, z)


def remove_spikes(y: np.ndarray, spikes: Spikes) -> np.ndarray:
    """A copy of ``y`` with the spike samples replaced by their 101-sample running median."""
    x = np.array(y, dtype=float)
    if spikes.index.size:
        med = scipy.ndimage.median_filter(x, size=_SPIKE_WINDOW, mode="nearest")
        x[spikes.index] = med[spikes.index]
    return x


@dataclass(frozen=True)
class GravityCheck:
    """Mean magnitude of a static accelerometer triad in m/s**2, its ratio to 1 g, and ``ok`` (within
    ``tolerance`` of 1 g)."""

    magnitude: float
    ratio: float
    ok: bool
    tolerance: float

    def describe(self) -> str:
        hint = ""
        if abs(self.ratio * G0 - 1.0) < 0.2:
            hint = "; the log looks like it is in g: pass --units accel=g"
        elif abs(self.ratio * G0 / 1000.0 - 1.0) < 0.2:
            hint = "; the log looks like it is in mg: pass --units accel=mg"
        return (f"static accelerometers: mean magnitude {self.magnitude:.4g} m/s^2 = {self.ratio:.3g} g, not "
                f"1 g (+-{self.tolerance:.0%}){hint}")


def gravity_check(ax: np.ndarray, ay: np.ndarray, az: np.ndarray, *, tolerance: float = 0.1) -> GravityCheck:
    """Is the mean of a static triad (m/s**2) 1 g within ``tolerance`` (default 10 %, room for uncalibrated
    MEMS biases and scale factors, far below the factor 9.8 of a unit mix-up)?

    Examples
    --------
    >>> gravity_check(np.zeros(5), np.zeros(5), np.full(5, 9.81)).ok
    True
    >>> gravity_check(np.zeros(5), np.zeros(5), np.full(5, 1.0)).ok
    False
    """
    mean = np.array([np.mean(ax), np.mean(ay), np.mean(az)], dtype=float)
    mag = float(np.linalg.norm(mean))
    ratio = mag / G0
    return GravityCheck(mag, ratio, bool(abs(ratio - 1.0) <= tolerance), tolerance)


def check_column(y: np.ndarray, column: str, *, exclude_spikes: bool = False
                 ) -> tuple[np.ndarray, tuple[str, str, str] | None, dict | None]:
    """The spike check `imuavar.characterize` runs on one column before its Allan variance.

    Spikes (`find_spikes`) are reported with their sample indices as a warning, and with ``exclude_spikes``
    (``imuavar analyze --exclude-spikes``) replaced by the running median (`remove_spikes`) and said in a note.

    Parameters
    ----------
    y : ndarray, shape (n_samples,)
        The column's rates (not copied unless spikes are replaced).
    column : str
        Its name (``ax ay az gx gy gz``), for the finding.
    exclude_spikes : bool
        Replace the spike samples.

    Returns
    -------
    y : ndarray
        ``y``, or a new array with the spikes replaced.
    finding : (level, column, message) or None
    spikes : dict or None
        ``{"count", "index" (the first 100 sample indices), "excluded"}`` when there are spikes.

    Examples
    --------
    >>> y = np.random.default_rng(0).normal(size=5000)
    >>> y[1234] = -17.0
    >>> _, finding, spikes = check_column(y, "gx", exclude_spikes=True)
    >>> spikes["index"], finding[0]
    ([1234], 'note')
    """
    found = find_spikes(y)
    if not found.index.size:
        return y, None, None
    spikes = {"count": int(found.index.size), "index": found.index[:100].tolist(), "excluded": bool(exclude_spikes)}
    if exclude_spikes:
        return remove_spikes(y, found), ("note", column, f"{found.describe()}: replaced by the running median "
                                                         "before the analysis (--exclude-spikes)"), spikes
    return y, ("warning", column, f"{found.describe()}: kept in the analysis (a spike folds into the AVAR as white "
                                  "noise and a step); --exclude-spikes replaces them"), spikes


def check_gravity(values: Sequence[np.ndarray], columns: Sequence[str], units: Mapping[str, str]
                  ) -> list[tuple[str, None, str]]:
    """The gravity check (`gravity_check`) of a log with all three accelerometer axes: a warning (level,
    None, message) when the triad's mean is far from 1 g, else nothing.

    Examples
    --------
    >>> axes, ones = ["ax", "ay", "az"], np.ones(5)
    >>> check_gravity([0 * ones, 0 * ones, 9.81 * ones], axes, dict.fromkeys(axes, "g"))[0][0]  # 9.81 g, not 1
    'warning'
    """
    from .units import rate_factor, sensor_kind

    triad = [c for c in ("ax", "ay", "az") if c in columns and sensor_kind(units[c]) == "accel"]
    if len(triad) != 3:
        return []
    si = [values[list(columns).index(c)] * rate_factor(units[c], "m/s^2") for c in triad]
    check = gravity_check(*si)
    if not math.isfinite(check.magnitude):  # a non-finite sample: that axis is refused on its own, with its index
        return []
    return [] if check.ok else [("warning", None, f"{check.describe()} (or the log is not static)")]
