"""The frame every reader returns, and what they share: units, scale factors, raw-count check, timing.

A reader turns a file into float64 columns named ``ax ay az gx gy gz`` (already in m/s^2 and deg/s) and, if
the file has them, raw time stamps; `assemble` then analyses the stamps (`imuavar.timeline`), applies
``--on-gap`` and builds the frame with its attrs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from .. import timeline
from ..units import G0 as STANDARD_GRAVITY  # m/s^2 (CGPM 1901; NIST SP 330, 2019, p. 42)
from ..units import INVENSENSE_LSB_PER_DPS, INVENSENSE_LSB_PER_G

#: Output columns, in order: accelerometers in m/s^2, then gyros in deg/s.
CHANNELS: tuple[str, ...] = ("ax", "ay", "az", "gx", "gy", "gz")
ACCEL_UNIT = "m/s^2"
GYRO_UNIT = "deg/s"
UNITS: Mapping[str, str] = {c: (ACCEL_UNIT if c[0] == "a" else GYRO_UNIT) for c in CHANNELS}

#: Environment variable naming a folder laid out like ``../shared/data`` (one subfolder per data set).
DATA_DIR_ENV = "IMUAVAR_DATA_DIR"

#: The one scale convention of `imuavar.data`: a scale factor multiplies a file's value into the output
#: unit (m/s^2 per count, deg/s per count). Presets for raw counts at chips' power-on ranges:
SCALE_PRESETS: Mapping[str, Mapping[str, float]] = {
    "mpu6050": {"accel": STANDARD_GRAVITY / INVENSENSE_LSB_PER_G, "gyro": 1.0 / INVENSENSE_LSB_PER_DPS},
    "mpu9250": {"accel": STANDARD_GRAVITY / INVENSENSE_LSB_PER_G, "gyro": 1.0 / INVENSENSE_LSB_PER_DPS},
}
#: int16 full scale: whole-numbered data within it and spanning more than a few counts look like raw counts.
INT16_LIMIT = 32768

SamplingError = timeline.GapError


class ChecksumError(ValueError):
    """A data file's sha256 differs from the registry's; the file was not used."""


class DataUnavailableError(OSError):
    """A registered file is not on disk and could not be downloaded."""


def scale_from_sensitivity(accel_lsb_per_g: float, gyro_lsb_per_dps: float, g: float = STANDARD_GRAVITY
                           ) -> dict[str, float]:
    """The scale factors (m/s^2 and deg/s per count) of sensitivities in counts per g and per deg/s.

    Examples
    --------
    >>> scale_from_sensitivity(16384, 131)["gyro"] == 1 / 131
    True
    """
    for label, v in (("accel_lsb_per_g", accel_lsb_per_g), ("gyro_lsb_per_dps", gyro_lsb_per_dps), ("g", g)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{label} must be a positive number, got {v!r}")
    return {"accel": g / accel_lsb_per_g, "gyro": 1.0 / gyro_lsb_per_dps}


def scale_factors(scale: str | Mapping[str, float] | None, names: tuple[str, ...]) -> dict[str, float]:
    """Factor per output column from ``--scale``: a preset name, or ``{"accel"|"gyro"|column: factor}``.

    A column key overrides its group; missing groups are 1 (the file is already in m/s^2 and deg/s).
    """
    if scale is None:
        return {n: 1.0 for n in names}
    if isinstance(scale, str):
        if scale not in SCALE_PRESETS:
            raise ValueError(f"--scale: unknown preset {scale!r}; known: {', '.join(sorted(SCALE_PRESETS))}, or "
                             f"factors such as --scale accel=0.000598,gyro=0.00763")
        scale = SCALE_PRESETS[scale]
    unknown = set(scale) - {"accel", "gyro", *CHANNELS}
    if unknown:
        raise ValueError(f"--scale: unknown key(s) {sorted(unknown)}; use accel, gyro or {', '.join(CHANNELS)}")
    out = {}
    for n in names:
        f = scale.get(n, scale.get("accel" if n[0] == "a" else "gyro", 1.0))
        if isinstance(f, bool) or not isinstance(f, int | float | np.floating | np.integer) or not (
                math.isfinite(f) and f != 0):
            raise ValueError(f"--scale: the factor for {n} must be a finite non-zero number, got {f!r}")
        out[n] = float(f)
    return out


def unit_factors(source: str, stated: Mapping[str, Any], channels, units: Mapping[str, str]) -> dict[str, float]:
    """The factor of ``--units`` for each channel it applies to, checked against the units the file states.

    Parameters
    ----------
    source : str
        The file, for messages.
    stated : mapping
        A frame's ``attrs["stated_units"]``: channel -> (where, unit, known) for each channel whose unit the
        file states (a column name ``gx [rad/s]``, a sensor_msgs/Imu topic); a known unit is already converted.
    channels : iterable of str
        The output channels read (`CHANNELS` names).
    units : mapping of str to str
        ``--units``: sensor group (``"gyro"``, ``"accel"``) -> the unit the file's values are in.

    Returns
    -------
    dict of str to float
        Channel -> factor into m/s^2 or deg/s, for the channels of the groups ``units`` names.

    Raises
    ------
    ValueError
        ``--units`` for a channel whose unit the file states (it would be converted twice), or a stated unit
        imuavar does not know without ``--units`` (read as deg/s it would be off by a constant factor).
    """
    from ..units import RATE_UNITS, rate_factor, sensor_kind

    out = {}
    for col in channels:
        group = sensor_kind(UNITS[col])
        given = units.get(group)
        where, unit, known = stated.get(col, (None, None, False))
        if given is not None and known:
            raise ValueError(f"{source}: --units {group}={given}: the file already states {col}'s unit ({unit}, "
                             f"{where}), read and converted to {UNITS[col]}; drop --units")
        if unit is not None and not known and given is None:
            known_units = ", ".join(u for u, (kind, _) in RATE_UNITS.items() if kind == group)
            raise ValueError(f"{source}: {where} states the unit {unit!r}, which is not a {group} unit imuavar knows "
                             f"({known_units}); pass --units {group}=... to say what it is, or --scale for raw counts")
        if given is not None:
            out[col] = rate_factor(given, UNITS[col])
    return out


def raw_count_warning(values: Mapping[str, np.ndarray]) -> str | None:
    """A warning when the columns hold only whole numbers within int16 range: raw counts read as units.

    A rate sensor in physical units is almost never whole-numbered; raw ADC counts always are (the
    MPU-6050's accelerometer reads ~16384 for 1 g, analysed as 16384 m/s^2 without ``--scale``).
    """
    counts = []
    for name, col in values.items():
        if col.size == 0:
            continue
        lo, hi = float(col.min()), float(col.max())
        if -INT16_LIMIT <= lo and hi < INT16_LIMIT and hi - lo >= 4 and np.array_equal(col, np.round(col)):
            counts.append(name)
    if not counts:
        return None
    shown = ", ".join(f"{n} (mean {float(np.mean(values[n])):.6g})" for n in counts)
    return (f"column(s) {shown} hold only whole numbers within the int16 range: raw sensor counts? They are "
            f"analysed as m/s^2 and deg/s; pass --scale (e.g. --scale mpu6050, or --scale accel=...,gyro=... "
            f"in m/s^2 and deg/s per count) or --units")


def make_frame(values: np.ndarray, columns: tuple[str, ...], fs: float, attrs: Mapping[str, Any],
               t0: float = 0.0) -> pd.DataFrame:
    """Build the common layout from a 2-D block: float64 columns in `CHANNELS` order, index ``time_s``.

    Parameters
    ----------
    values : ndarray, shape (n, k)
        Samples, already in m/s^2 (accelerometers) and deg/s (gyros).
    columns : tuple of str
        The `CHANNELS` names of the k columns of `values`, any order.
    fs : float
        Sampling frequency in Hz.
    attrs : mapping
        Stored in ``df.attrs`` (copied); ``units`` is filled in for the columns present.
    t0 : float, optional
        Time of the first sample in s.

    Returns
    -------
    pandas.DataFrame
        Index ``time_s`` = t0 + k / fs in s; columns the present subset of ``ax ay az gx gy gz``.
    """
    order = [c for c in CHANNELS if c in columns]
    take = [columns.index(c) for c in order]
    n = values.shape[0]
    index = pd.Index(t0 + np.arange(n, dtype=np.float64) / fs, name="time_s", copy=False)
    # Column-major, so that each column is one contiguous array (as the readers' frames are): every analysis
    # step reads a column. A paper-scale series is 155 MB: used as it is when it already is so laid out,
    # else gathered column by column (a third of the time `np.asfortranarray` takes).
    if take == list(range(values.shape[1])) and values.dtype == np.float64 and values.flags.f_contiguous:
        block = values
    else:
        block = np.empty((n, len(take)), order="F")
        for i, j in enumerate(take):
            block[:, i] = values[:, j]
    df = pd.DataFrame(block, index=index, columns=order, copy=False)
    df.attrs.update(attrs)
    df.attrs["fs"] = float(fs)
    df.attrs["units"] = {"time_s": "s", **{c: UNITS[c] for c in order}}
    df.attrs.setdefault("timeline", timeline.given_rate(fs, df.attrs.get("fs_source", "the data set's rate"), n))
    df.attrs.setdefault("warnings", [])
    df.attrs.setdefault("segments", ((0, n),))
    return df


def frame_from_columns(values: Mapping[str, np.ndarray], index_s: np.ndarray, attrs: Mapping[str, Any]
                       ) -> pd.DataFrame:
    """The common layout from separate float64 columns, without copying them into one block."""
    order = [c for c in CHANNELS if c in values]
    df = pd.DataFrame({c: values[c] for c in order}, index=pd.Index(index_s, name="time_s", copy=False), copy=False)
    df.attrs.update(attrs)
    df.attrs["units"] = {"time_s": "s", **{c: UNITS[c] for c in order}}
    return df


def timing(source: str, stamps: np.ndarray | None, n: int, *, time_name: str | None, time: timeline.TimeOptions,
           fs: float | None, stated_fs: tuple[float, str] | None = None, first_line: int | None = None,
           warnings: list[str] | None = None, own_stamps: bool = False, known_unit: tuple[str, str] | None = None
           ) -> tuple[timeline.Timeline, list[str]]:
    """The log's `imuavar.timeline.Timeline` (from its stamps, ``--fs`` or the stated rate) and the findings so far.

    The first half of `assemble`, also used alone by readers that stream the samples (`imuavar.data._stream`).
    `n` is the number of rows; the other parameters are `assemble`'s.
    """
    found = list(warnings or [])
    if fs is not None and not (isinstance(fs, int | float) and math.isfinite(fs) and fs > 0):
        raise ValueError(f"--fs must be a positive number of Hz, got {fs!r}")
    if stamps is not None and not time.ignore:
        try:
            unit, why = known_unit if known_unit is not None and time.unit is None else (time.unit, None)
            tl = timeline.analyze(stamps, unit=unit, name=time_name, fs=fs, first_line=first_line,
                                  overwrite=own_stamps, unit_source=why)
        except ValueError as exc:
            raise ValueError(time.suggest_ignore_time(f"{source}: time column {time_name!r}: {exc}")) from None
        if stated_fs is not None and fs is None:
            rate, where = stated_fs
            off = rate / tl.fs_line - 1.0
            if abs(off) > 0.05:
                raise ValueError(time.suggest_ignore_time(
                    f"{source}: {where} says {rate:g} Hz but the time column {time_name!r} advances at "
                    f"{tl.fs_line:.6g} Hz ({tl.unit}, {tl.unit_source}); pass --fs, --time-unit, or --ignore-time to "
                    f"use {rate:g} Hz"))
            if abs(off) > 0.005:
                found.append(f"{where} says {rate:g} Hz, the time stamps advance at {tl.fs_line:.6g} Hz "
                             f"({100 * off:+.2g} %); the stamps' rate is used (--fs sets another)")
    else:
        if fs is None and stated_fs is None:
            hint = " or use the time column (drop --ignore-time)" if stamps is not None else ""
            raise ValueError(f"{source}: sampling frequency unknown (no time column, no stated rate); pass --fs in "
                             f"Hz{hint}")
        rate, where = (fs, "--fs") if fs is not None else stated_fs
        notes = ("--ignore-time: the time stamps are not used",) if stamps is not None else ()
        tl = timeline.given_rate(rate, where, n, notes)
    found += tl.describe()
    return tl, found


def assemble(source: str, values: dict[str, np.ndarray], stamps: np.ndarray | None, *, time_name: str | None,
             time: timeline.TimeOptions, fs: float | None, stated_fs: tuple[float, str] | None = None,
             first_line: int | None = None, scaled: bool = False, attrs: Mapping[str, Any] | None = None,
             warnings: list[str] | None = None, own_stamps: bool = False,
             known_unit: tuple[str, str] | None = None) -> pd.DataFrame:
    """Timing, ``--on-gap``, raw-count check and attrs: the last step of every reader.

    Parameters
    ----------
    source : str
        The file (for messages and ``attrs["source"]``).
    values : dict of str to ndarray
        Output columns (`CHANNELS` names) in m/s^2 and deg/s, float64, equal lengths.
    stamps : ndarray or None
        Raw time stamps, one per row, or None.
    time_name : str or None
        The time column's name (for the unit and messages).
    time : TimeOptions
        ``--time-unit``, ``--ignore-time``, ``--on-gap``, ``--max-gap``.
    fs : float or None
        ``--fs`` in Hz.
    stated_fs : (float, str), optional
        A rate the file states (header line, attribute) and where.
    first_line : int, optional
        1-based file line of the first row, for messages.
    scaled : bool
        Whether ``--scale`` was given (then no raw-count warning).
    attrs, warnings : optional
        The reader's own attrs and findings.
    own_stamps : bool
        `stamps` belongs to the reader: it is overwritten (its buffer becomes the time index).
    known_unit : (str, str), optional
        The stamps' unit when the format fixes it, and why (a bag's ``("ns", "ROS time")``); no ``--time-unit``.

    Returns
    -------
    pandas.DataFrame
        See `imuavar.data.read`.
    """
    n = len(next(iter(values.values())))
    tl, found = timing(source, stamps, n, time_name=time_name, time=time, fs=fs, stated_fs=stated_fs,
                       first_line=first_line, warnings=warnings, own_stamps=own_stamps, known_unit=known_unit)
    buffer = stamps if own_stamps and stamps is not None and stamps.dtype == np.float64 else None
    out, slots, segments, inserted = timeline.regularize(values, tl, time, source, out=buffer)
    if inserted:
        found.append(f"--on-gap interpolate: {inserted} sample(s) inserted by linear interpolation over "
                     f"{len(tl.gaps)} gap(s) (they lower the short-tau AVAR slightly)")
    if len(segments) > 1:
        found.append(f"--on-gap segments: {len(segments)} gap-free segments, analysed with exact term counts")
    unit_warnings = list(tl.unit_doubts)
    if not scaled:
        warning = raw_count_warning(out)
        if warning:
            unit_warnings.append(f"{source}: {warning}")
            found.append(unit_warnings[-1])
    meta: dict[str, Any] = dict(attrs or {})
    meta.update(fs=float(tl.fs), source=source, timeline=tl, warnings=found, segments=tuple(segments),
                fs_source=tl.fs_source, time_column=None if time.ignore else time_name, unit_warnings=unit_warnings)
    return frame_from_columns(out, np.divide(slots, tl.fs, out=slots), meta)
