"""Which columns of a table are the time, the accelerometers and the gyros, by name (every tabular reader).

Recognised without ``--columns``: ``ax .. gz`` (any case), common spellings (``AccX``, ``acc_x``, ``gyro_x``,
``GyrZ``, ``accel.x``), and ``rostopic echo -p`` exports (``field.linear_acceleration.x`` in m/s^2,
``field.angular_velocity.x`` in rad/s per REP 103, converted to deg/s). Time columns: ``time``, ``t``,
``timestamp``, ``stamp``, ``sec``, ``elapsed``, ``seconds_elapsed``, ``%time``, ``field.header.stamp``, with or
without a unit (``time_ms``, ``t [us]``, ``Timestamp[ns]``), and ``sec`` + ``nsec`` pairs; of a time column and an
elapsed one (Sensor Logger's ``time`` and ``seconds_elapsed``) the first is used. Columns known not to be rates
(sequence numbers, frame ids, orientation, covariances, temperature) are left out with a note; any other column is
an error naming ``--columns``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from ._common import CHANNELS

_RAD_TO_DEG = 180.0 / math.pi
REP103 = {"a": "m/s^2 (REP 103)", "g": "rad/s (REP 103)"}  # what a ROS message's fields are in
_UNIT = r"(?:[ _\-.]*[\[(]?(?:s|ms|us|µs|ns|sec|secs|msec|usec|nsec|seconds|millis|micros|nanos)[\])]?)?"
_ELAPSED = r"(?:seconds[ _]?elapsed|time[ _]?elapsed|elapsed[ _]?time|elapsed)"  # Sensor Logger: seconds_elapsed
_TIME = re.compile(rf"^(?:%time|t|ts|time|times|timestamp|timestamps|stamp|sec|secs|seconds|{_ELAPSED}|epoch|"
                   rf"field\.header\.stamp|header\.stamp|(?:time|t|timestamp){_UNIT}){_UNIT}$")
_SPLIT_SEC = re.compile(r"^(?P<stem>.*?)(?:secs?)$")
_SPLIT_NSEC = ("nsec", "nsecs", "nanosec", "nanosecs")
_AXES = {"x": 0, "y": 1, "z": 2}
_ACCEL_WORDS = ("a", "acc", "accel", "accl", "acceleration", "linearacceleration", "imuacc", "imuaccel")
_GYRO_WORDS = ("g", "gyr", "gyro", "gyroscope", "w", "omega", "rate", "angularvelocity", "imugyro", "imugyr")
_IGNORABLE = re.compile(r"(^|\.)(seq|frame_id|orientation(\.[xyzw])?|[a-z_]*covariance\d*|temp|temperature|"
                        r"index|idx|counter|count|sample|id)$")


@dataclass(frozen=True)
class Selection:
    """The columns a reader takes: ``channels`` as (file name, output name, unit factor), the time column(s)."""

    channels: tuple[tuple[str, str, float], ...]
    time: tuple[str, ...] = ()
    ignored: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def stated(self) -> dict[str, tuple[str, str, bool]]:
        """Output channel -> (file column, the unit it states, whether imuavar knows it) where a name states one."""
        out = {}
        for name, channel, _ in self.channels:
            unit = stated_unit(name, channel)
            if unit is not None:
                out[channel] = (name, *unit)
        return out

    def stated_attrs(self) -> dict[str, list]:
        """`stated` as a frame's ``attrs["stated_units"]``: channel -> [where, unit, known] (the command line
        refuses ``--units`` for a unit the file states, and an unknown one without ``--units``)."""
        return {c: [f"column {name!r}", unit, known] for c, (name, unit, known) in self.stated.items()}

    @property
    def time_name(self) -> str | None:
        """The time column (``a + b`` for a sec/nsec pair)."""
        return " + ".join(self.time) if self.time else None

    @property
    def used(self) -> list[str]:
        """File columns to read, in file order as given."""
        return [*self.time, *(c for c, _, _ in self.channels)]


def channel_of(name: str) -> tuple[str, float] | None:
    """The output channel and unit factor a file column name maps to, or None.

    Examples
    --------
    >>> channel_of("AccX"), channel_of("gyro_z"), channel_of("field.angular_velocity.y")[0]
    (('ax', 1.0), ('gz', 1.0), 'gy')
    """
    low = name.strip().lower()
    if low in CHANNELS:
        return low, 1.0
    ros = re.fullmatch(r"(?:field\.)(linear_acceleration|angular_velocity)\.([xyz])", low)
    if ros:
        return ("a" if ros[1] == "linear_acceleration" else "g") + ros[2], (
            1.0 if ros[1] == "linear_acceleration" else _RAD_TO_DEG)
    flat = re.sub(r"[^a-z]", "", re.sub(r"[\[(].*?[\])]", "", low))  # "Gyro X (deg/s)" -> "gyrox"
    if len(flat) < 2 or flat[-1] not in _AXES:
        return None
    word = flat[:-1]
    kind = "a" if word in _ACCEL_WORDS else "g" if word in _GYRO_WORDS else None
    if kind is None:
        return None
    return kind + flat[-1], _unit_factor(low, kind)
    return None


def _bracket_unit(name: str) -> str | None:
    """The unit in brackets in a column name (``Gyro X (rad/s)``, ``AccZ [g]``), spelled as `RATE_UNITS` does."""
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]", name)
    return None if not m else spelled_unit(m[1])


def spelled_unit(text: str) -> str:
    """A stated unit (lower case) spelled as `RATE_UNITS` does: ``dps`` -> ``deg/s``, ``m/s2`` -> ``m/s^2``."""
    return {"dps": "deg/s", "°/s": "deg/s", "m/s2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2"}.get(text, text)


def is_known_unit(unit: str | None, kind: str) -> bool:
    """Whether ``unit`` (`spelled_unit`) is a `RATE_UNITS` unit of sensor ``kind`` (``"a"`` or ``"g"``)."""
    from ..units import RATE_UNITS

    return unit in RATE_UNITS and RATE_UNITS[unit][0] == ("accel" if kind == "a" else "gyro")


def _unit_factor(name: str, kind: str) -> float:
    """Factor to deg/s or m/s^2 from a unit in brackets in the name (``Gyro X (rad/s)``, ``AccZ [g]``); else 1
    (an unknown unit is the caller's to report: `Selection.stated`)."""
    return stated_factor(_bracket_unit(name), kind)


def stated_factor(unit: str | None, kind: str) -> float:
    """Factor from a stated unit (`spelled_unit`) to m/s^2 (``kind`` ``"a"``) or deg/s (``"g"``); 1 if unknown."""
    from ..units import RATE_UNITS

    if not is_known_unit(unit, kind):
        return 1.0
    return RATE_UNITS[unit][1] / RATE_UNITS["m/s^2" if kind == "a" else "deg/s"][1]


def stated_unit(name: str, out: str) -> tuple[str, bool] | None:
    """The unit a file column states for output channel ``out``: in brackets in its name, or REP 103's for a
    ``rostopic echo -p`` field; with whether imuavar knows it for that sensor (None: the name states none)."""
    low = name.strip().lower()
    if re.fullmatch(r"field\.(linear_acceleration|angular_velocity)\.[xyz]", low):
        return REP103[out[0]], True
    unit = _bracket_unit(low)
    return None if unit is None else (unit, is_known_unit(unit, out[0]))


def is_time_name(name: str) -> bool:
    """Whether a column name is a time column's (``time``, ``timestamp``, ``%time``, ``t_ms``, ...)."""
    return bool(_TIME.fullmatch(name.strip().lower()))


def _time_columns(names: Sequence[str], base: str) -> tuple[str, ...]:
    lows = {n.strip().lower(): n for n in names}
    for low, original in lows.items():  # sec + nsec pairs: header.stamp.sec + header.stamp.nanosec
        m = _SPLIT_SEC.fullmatch(low)
        if m and m["stem"].endswith((".", "_", "")) and not low.endswith("nsec"):
            for suffix in _SPLIT_NSEC:
                partner = lows.get(m["stem"] + suffix)
                if partner is not None:
                    return original, partner
    found = [n for n in names if is_time_name(n)]
    if len(found) > 1:
        header = [n for n in found if "stamp" in n.lower() and n.lower() != "%time"]
        record = [n for n in found if n.lower() == "%time"]
        preferred = header if base == "header" else record
        if len(preferred) == 1 and len(header) + len(record) == len(found):
            return (preferred[0],)
        absolute = [n for n in found if not re.fullmatch(_ELAPSED + _UNIT, n.strip().lower())]
        if len(absolute) == 1:  # Sensor Logger's time (ns since the epoch) and seconds_elapsed: the same clock
            return (absolute[0],)
        raise ValueError(f"several time columns {found}; pass --time-column NAME (or --ignore-time)")
    return tuple(found)


def _map_example(unknown: Sequence[str], source: str) -> str:
    """A ``--columns`` mapping of the columns `unknown` (names in the file only) for the error that lists them:
    by their axis letters where they end in x, y, z (``z,y,x`` of Sensor Logger: ``x=gx,y=gy,z=gz``), for the
    sensor the file's name says (``Gyroscope.csv``) or, when it says none, for both."""
    axis = {n: n.strip().lower()[-1] for n in unknown if n.strip().lower()[-1:] in _AXES}
    picked = sorted(axis, key=lambda n: axis[n])[:3] if len(set(axis.values())) == len(axis) else []
    stem = re.sub(r"[^a-z]", "", Path(source).name.lower()) if source else ""
    kinds = ["g"] if "gyr" in stem else ["a"] if "acc" in stem else ["g", "a"]
    if not picked:
        return ",".join(f"{u}={c}" for u, c in zip(unknown[:3], ("gx", "gy", "gz")))
    maps = [",".join(f"{n}={k}{axis[n]}" for n in picked) for k in kinds]
    return maps[0] if len(maps) == 1 else f"{maps[0]} (a gyro's) or {maps[1]} (an accelerometer's)"


def select(names: Sequence[str], columns: Sequence[str] | Mapping[str, str] | None = None,
           time_column: str | None = None, *, ignore_time: bool = False, base: str = "header",
           numeric: Mapping[str, bool] | None = None, source: str = "") -> Selection:
    """Choose the time and rate columns of a table with column names `names`.

    Parameters
    ----------
    names : sequence of str
        The table's column names.
    columns : sequence or mapping, optional
        ``--columns``: names to use (each recognised, see `channel_of`) or ``{file name: output name}``.
    time_column : str, optional
        ``--time-column``.
    ignore_time : bool
        ``--ignore-time``: no time column.
    base : {"header", "record"}
        ``--time-base``: for ``rostopic echo -p`` exports, ``field.header.stamp`` or ``%time``.
    numeric : mapping, optional
        Whether each column holds numbers (text columns are left out of the default selection).
    source : str
        The file, for messages.

    Returns
    -------
    Selection
    """
    prefix = f"{source}: " if source else ""
    names = list(names)
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"{prefix}duplicate column names {dup}")

    def need(name: str) -> str:
        if name not in names:
            raise ValueError(f"{prefix}column {name!r} not found; the columns present are {names}")
        return name

    if ignore_time:
        time: tuple[str, ...] = ()
    elif time_column is not None:
        time = (need(time_column),)
    else:
        time = _time_columns(names, base)
    other_times = [n for n in names if is_time_name(n) and n not in time] if not time_column else []
    skip_time = set(time) | set(other_times)
    chosen: list[tuple[str, str, float]] = []
    ignored, notes = [], []
    if isinstance(columns, str):
        raise ValueError(f"--columns must list names, got the single string {columns!r}")
    if isinstance(columns, Mapping):
        for src, dst in columns.items():
            std = dst.strip().lower()
            if std not in CHANNELS:
                raise ValueError(f"{prefix}--columns {src}={dst}: {dst!r} is not one of {', '.join(CHANNELS)}")
            mapped = channel_of(need(src))
            chosen.append((src, std, mapped[1] if mapped and mapped[0] == std else 1.0))
    else:
        candidates = [need(c) for c in columns] if columns is not None else [n for n in names if n not in skip_time]
        unknown = []
        for name in candidates:
            mapped = channel_of(name)
            if mapped is not None:
                chosen.append((name, mapped[0], mapped[1]))
            elif columns is None and (_IGNORABLE.search(name.strip().lower())
                                      or (numeric is not None and not numeric.get(name, True))):
                ignored.append(name)
            else:
                unknown.append(name)
        if unknown:
            choose = (f", or to choose the columns to use, e.g. --columns {','.join(n for n, _, _ in chosen[:3])}"
                      if chosen else "")
            raise ValueError(
                f"{prefix}column(s) {unknown} are not accelerometer or gyro names ({', '.join(CHANNELS)}, AccX, "
                f"gyro_z, ...); pass --columns to map them, e.g. --columns {_map_example(unknown, source)}"
                f"{choose} (columns present: {names})")
    if not chosen:
        raise ValueError(f"{prefix}no accelerometer or gyro column (columns present: {names}); pass --columns")
    outs = [c for _, c, _ in chosen]
    dup = sorted({c for c in outs if outs.count(c) > 1})
    if dup:
        raise ValueError(f"{prefix}output column(s) {dup} assigned more than once; pass --columns to choose")
    if set(time) & {c for c, _, _ in chosen}:
        raise ValueError(f"{prefix}column {time[0]!r} is both the time column and a data column")
    ros = [c for c, _, f in chosen if f != 1.0 and c.lower().startswith("field.")]
    named = [f"{c} -> {out} (x {f:.6g})" for c, out, f in chosen if f != 1.0 and c not in ros]
    if ros:
        notes.append("angular velocity in rad/s (REP 103) converted to deg/s")
    if named:
        notes.append(f"units from the column names converted to m/s^2 and deg/s: {', '.join(named)}")
    if ignored:
        notes.append(f"column(s) {ignored} are not rates and are not used")
    if time and other_times:
        notes.append(f"time column {' + '.join(time)!r} used; column(s) {other_times} are not used (--time-column "
                     f"chooses another)")
    selection = Selection(tuple(chosen), time, tuple(ignored), tuple(notes))
    unknown_units = [f"{name} ({unit!r})" for name, unit, known in selection.stated.values() if not known]
    if unknown_units:
        notes.append(f"unit(s) in the column names not known, read as m/s^2 and deg/s: {', '.join(unknown_units)}")
        selection = replace(selection, notes=tuple(notes))
    return selection
