"""ROS 1 bags and ROS 2 bags (sqlite3, mcap) without ROS: sensor_msgs/Imu decoded in bulk with numpy.

`rosbags` iterates the raw messages; instead of deserialising each into Python objects, the fixed layout of
sensor_msgs/Imu is read straight from the bytes. A message is a header (``seq`` in ROS 1, ``stamp`` as
seconds + nanoseconds, ``frame_id`` as a length-prefixed string) followed by 37 float64: orientation (4),
its covariance (9), ``angular_velocity`` (3), its covariance (9), ``linear_acceleration`` (3), its covariance
(9). Only the string's length varies, so messages are grouped by length and each group is one strided
numpy view (ROS 1 serialisation: no alignment; ROS 2 CDR: a 4-byte encapsulation header, the string with its
NUL, then the doubles aligned to 8 from the end of the header). A message that does not fit (another CDR
flavour) is deserialised by rosbags. Units are REP 103's: rad/s (converted to deg/s) and m/s^2.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from itertools import islice
from operator import itemgetter
from pathlib import Path

import numpy as np
import pandas as pd

from ..timeline import TimeOptions
from ._columns import _RAD_TO_DEG, REP103
from ._common import assemble, scale_factors

IMU_TYPES = frozenset({"sensor_msgs/msg/Imu", "sensor_msgs/Imu"})
_N_FLOATS = 37
_TAIL = 8 * _N_FLOATS  # bytes of doubles at the end of a message
_ANGULAR, _LINEAR = 13, 25  # indices of angular_velocity.x and linear_acceleration.x among the doubles
_BATCH = 1 << 11  # messages held at once: a batch that stays in cache costs less than the iteration
_STAMP, _RAW = itemgetter(1), itemgetter(2)
_MAX_LATE_RUN = 16  # messages in a row behind the latest header stamp that the recorder's delay explains


@dataclass(frozen=True)
class BagTopic:
    """A topic of a bag: its name, message type, message count and mean rate (count / bag duration, Hz)."""

    name: str
    msgtype: str
    count: int
    rate_hz: float


def bag_topics(path: str | os.PathLike[str]) -> list[BagTopic]:
    """The topics of a ROS 1 bag or ROS 2 bag folder (``.mcap``/``.db3`` files too), IMU topics first.

    Examples
    --------
    >>> bag_topics("no-such.bag")
    Traceback (most recent call last):
    ...
    FileNotFoundError: no-such.bag: no such bag
    """
    with _open(Path(path)) as reader:
        return _topics(reader)


@contextmanager
def _open(path: Path):
    """An open `AnyReader` of `path` (closed on exit); what rosbags cannot read: one line naming the file."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise FileNotFoundError(f"{path}: no such bag")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        inside = sorted(p.name for p in (*path.glob("*.db3"), *path.glob("*.mcap")))
        raise ValueError(f"{path}/: a ROS 2 bag folder needs metadata.yaml; pass the .db3 or .mcap file inside it "
                         f"instead" + (f" ({path / inside[0]})" if inside else ""))
    reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
    try:
        reader.open()
    except AnyReaderError as exc:
        raise ValueError(_unreadable(path, exc)) from None
    try:
        yield reader
    finally:
        reader.close()


#: (suffix, what it is, its magic bytes, how an interrupted recording is repaired)
_KINDS = ((".bag", "ROS 1 bag", b"#ROSBAG", "; `rosbag reindex` rebuilds a ROS 1 bag's index"),
          (".mcap", "ROS 2 mcap file", b"\x89MCAP", "; `mcap recover` rebuilds an mcap file"),
          (".db3", "ROS 2 sqlite3 file", b"SQLite format 3", ""))


def _unreadable(path: Path, exc: Exception) -> str:
    """What is wrong with a bag rosbags could not open; a file whose magic is right was cut short, probably."""
    reason = re.sub(r"\('(.*?)',\)", r"\1", " ".join(str(a) for a in exc.args) or type(exc).__name__)
    reason = reason.replace(f" {path}:", ":").rstrip(".")  # sqlite3's text names the file again
    if path.is_dir():
        return f"{path}/: not a readable ROS 2 bag folder ({reason})"
    with path.open("rb") as fh:
        head = fh.read(16)
    kind = next((k for k in _KINDS if head.startswith(k[2])), None)
    if kind is None:
        kind = next((k for k in _KINDS if path.suffix.lower() == k[0]), (None, "ROS bag", None, ""))
        return f"{path}: not a readable {kind[1]} ({reason})"
    return (f"{path}: not a readable {kind[1]} ({reason}); it starts as one, so it may be incomplete (recording "
            f"interrupted?){kind[3]}")


def _topics(reader) -> list[BagTopic]:
    duration = max(reader.duration, 1) / 1e9
    out = [BagTopic(name, info.msgtype or "?", info.msgcount, info.msgcount / duration)
           for name, info in reader.topics.items()]
    return sorted(out, key=lambda t: (t.msgtype not in IMU_TYPES, t.name))


def _choose_topic(path: Path, topics: list[BagTopic], topic: str | None) -> BagTopic:
    imu = [t for t in topics if t.msgtype in IMU_TYPES]
    listed = "; ".join(f"{t.name} ({t.msgtype}, {t.count:,} messages, {t.rate_hz:.4g} Hz)" for t in imu or topics)
    if topic is not None and not topic.strip():
        raise ValueError(f"{path}: --topic {topic!r} is empty; the bag has {listed or 'no topics'}: pass --topic NAME")
    if topic is not None:
        match = [t for t in topics if t.name == topic]
        if not match:
            raise ValueError(f"{path}: no topic {topic!r}; the bag has {listed or 'no topics'}")
        if match[0].msgtype not in IMU_TYPES:
            raise ValueError(f"{path}: topic {topic} holds {match[0].msgtype}, not sensor_msgs/Imu; IMU topics: "
                             f"{'; '.join(t.name for t in imu) or 'none'}")
        return match[0]
    if len(imu) == 1:
        return imu[0]
    if not imu:
        raise ValueError(f"{path}: no sensor_msgs/Imu topic; the bag has {listed or 'no topics'}")
    raise ValueError(f"{path}: {len(imu)} IMU topics: {listed}; pass --topic NAME")


def read_bag(path: str | os.PathLike[str], *, topic: str | None = None, fs: float | None = None,
             scale: str | Mapping[str, float] | None = None, time: TimeOptions | None = None,
             progress: bool | None = None) -> pd.DataFrame:
    """Read the sensor_msgs/Imu messages of one topic of a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path : path-like
        A ROS 1 ``.bag``, a ROS 2 bag folder, or its ``.mcap`` or ``.db3`` file.
    topic : str, optional
        ``--topic`` (default: the bag's only sensor_msgs/Imu topic; with several, the error lists them with
        message counts and rates).
    fs : float, optional
        ``--fs`` in Hz (default: the slope of the time stamps).
    scale : str or mapping, optional
        ``--scale`` (for drivers that publish raw counts; REP 103 units otherwise).
    time : TimeOptions, optional
        ``--time-base header`` (default, the message's ``header.stamp``) or ``record`` (when the recorder
        received it), ``--on-gap``, ``--max-gap``, ``--ignore-time``. With ``header``, messages the recorder
        received out of stamp order are put in stamp order (a warning says how many); ``record`` keeps the
        bag's order.
    progress : bool, optional
        A progress bar on stderr (default: when stderr is a terminal).

    Returns
    -------
    pandas.DataFrame
        As `imuavar.data.read`: ``ax ay az`` (m/s^2), ``gx gy gz`` (deg/s, from REP 103's rad/s); attrs
        also ``topic``, ``msgtype``, ``time_base``, ``n_decoded_in_bulk``.

    Examples
    --------
    >>> read_bag("no-such.bag")
    Traceback (most recent call last):
    ...
    FileNotFoundError: no-such.bag: no such bag
    """
    time = time if time is not None else TimeOptions()
    path = Path(path)
    if time.unit is not None or time.column is not None:
        raise ValueError(f"{path}: --time-unit and --time-column do not apply to bags (stamps are ns; "
                         f"--time-base chooses header or record)")
    with _open(path) as reader:
        chosen = _choose_topic(path, _topics(reader), topic)
        connections = reader.topics[chosen.name].connections
        decoder = _Decoder(reader.is2, chosen.count)
        bar = _progress(chosen.count, progress, chosen.name)
        messages = reader.messages(connections=connections)
        while batch := list(islice(messages, _BATCH)):  # (connection, record time, raw bytes), kept as bytes
            decoder.add(list(map(_RAW, batch)), np.fromiter(map(_STAMP, batch), dtype=np.int64, count=len(batch)),
                        lambda i, b=batch: reader.deserialize(b[i][2], b[i][0].msgtype))
            bar.update(len(batch))
        bar.close()
    if decoder.n == 0:
        raise ValueError(f"{path}: topic {chosen.name} has no messages")
    header, recorded, columns = decoder.finish()
    if time.base == "header" and not np.any(header != header[0]):
        raise ValueError(f"{path}: topic {chosen.name}: header.stamp is the same in every message (the driver does "
                         f"not fill it?); pass --time-base record to use the recording time")
    warnings = [f"angular velocity in rad/s (REP 103) converted to deg/s; topic {chosen.name}"]
    if time.base == "header":
        order, n_late = _stamp_order(header)
        if n_late:
            header, columns = header[order], {name: col[order] for name, col in columns.items()}
            warnings.append(f"{n_late} message(s) recorded out of header-stamp order were put in stamp order")
    stamps = header if time.base == "header" else recorded
    factors = scale_factors(scale, tuple(columns))
    for name, col in columns.items():
        factor = factors[name] * (_RAD_TO_DEG if name[0] == "g" else 1.0)
        col *= factor
    attrs = {"name": path.stem, "sensor": "unknown", "licence": "not stated (user data)", "topic": chosen.name,
             "msgtype": chosen.msgtype, "time_base": time.base, "n_decoded_in_bulk": decoder.n - decoder.n_slow,
             "scale": factors, "stated_units": {c: [f"topic {chosen.name} ({chosen.msgtype})", REP103[c[0]], True]
                                                for c in columns}}
    if decoder.n_slow:
        warnings.append(f"{decoder.n_slow} message(s) of another layout were deserialised one by one")
    time_name = "header.stamp" if time.base == "header" else "record time"
    return assemble(str(path), columns, stamps, time_name=time_name, time=time, fs=fs,
                    scaled=scale is not None, attrs=attrs, warnings=warnings, known_unit=("ns", "ROS time"))


def _stamp_order(header: np.ndarray) -> tuple[np.ndarray, int]:
    """The order by header stamp (stable) of messages in recording order, and how many steps back it removes.

    The recorder's delay varies, so a message can be recorded after one stamped later: one or a few messages
    behind the latest stamp, then the stamps go on. More than `_MAX_LATE_RUN` messages in a row behind it is
    the header's clock stepping back, not the recorder; those stay where they are (and are reported as stamps
    going backwards), and the order is by stamp only between such steps.
    """
    back = np.flatnonzero(np.diff(header) < 0)
    if back.size == 0:
        return np.arange(header.size), 0
    behind = np.zeros(header.size, dtype=bool)
    behind[1:] = header[1:] < np.maximum.accumulate(header)[:-1]
    edges = np.flatnonzero(np.diff(np.r_[0, behind.view(np.int8), 0]))  # starts and ends of runs behind
    starts, ends = edges[::2], edges[1::2]
    segment = np.zeros(header.size, dtype=np.int64)
    segment[starts[ends - starts > _MAX_LATE_RUN]] = 1
    order = np.lexsort((header, np.cumsum(segment)))  # stable: equal stamps keep the recording order
    return order, back.size - int(np.count_nonzero(np.diff(header[order]) < 0))


def _progress(total: int, enabled: bool | None, topic: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=f"reading {topic}", unit="msg", unit_scale=True, file=sys.stderr,
                disable=(None if enabled is None else not enabled), leave=False)


class _Decoder:
    """Collects decoded messages into preallocated arrays (grown in place if the count was short)."""

    def __init__(self, ros2: bool, expected: int) -> None:
        self.ros2 = ros2
        capacity = max(expected, 1)
        self.header = np.empty(capacity, dtype=np.int64)
        self.record = np.empty(capacity, dtype=np.int64)
        self.values = np.empty((capacity, 6))  # gx gy gz ax ay az, as in the message
        self.n = 0
        self.n_slow = 0

    def _grow(self, needed: int) -> None:
        capacity = self.header.size
        if needed > capacity:
            new = max(needed, 2 * capacity)
            self.header.resize(new, refcheck=False)
            self.record.resize(new, refcheck=False)
            self.values.resize((new, 6), refcheck=False)

    def add(self, batch: list[bytes], record: np.ndarray, deserialize) -> None:
        m = len(batch)
        self._grow(self.n + m)
        base = self.n
        self.record[base: base + m] = record
        lengths = np.fromiter(map(len, batch), dtype=np.int64, count=m)
        for length in np.unique(lengths):
            rows = np.flatnonzero(lengths == length)
            group = batch if rows.size == m else [batch[i] for i in rows]
            ok = self._bulk(b"".join(group), int(length), base + rows)
            for i in rows[~ok]:
                self._one(deserialize(int(i)), base + int(i))
                self.n_slow += 1
        self.n += m

    def _bulk(self, buf: bytes, length: int, where: np.ndarray) -> np.ndarray:
        """Decode messages of one length; returns which fitted the fixed layout."""
        count = where.size
        if length < 16 + _TAIL:
            return np.zeros(count, dtype=bool)
        raw = np.frombuffer(buf, dtype=np.uint8).reshape(count, length)
        order = "<"
        if self.ros2:  # CDR encapsulation: 0x00 0x01 little endian, 0x00 0x00 big endian
            little = (raw[:, 0] == 0) & (raw[:, 1] == 1)
            big = (raw[:, 0] == 0) & (raw[:, 1] == 0)
            if big.all():
                order = ">"
            elif not little.all():
                return self._bulk_mixed(raw, length, where, little, big)
        words = np.ndarray((count, 3), dtype=f"{order}u4", buffer=buf, offset=4, strides=(length, 4))
        sec = words[:, 0].astype(np.int32 if self.ros2 else np.uint32).astype(np.int64)
        nsec, strlen = words[:, 1].astype(np.int64), words[:, 2].astype(np.int64)
        if self.ros2:
            offset = 4 + ((12 + strlen + 7) // 8) * 8
        else:
            offset = 16 + strlen
        ok = offset == length - _TAIL
        doubles = np.ndarray((count, _N_FLOATS), dtype=f"{order}f8", buffer=buf, offset=length - _TAIL,
                             strides=(length, 8))
        good = where[ok]
        self.header[good] = sec[ok] * 1_000_000_000 + nsec[ok]
        self.values[good, 0:3] = doubles[ok, _ANGULAR: _ANGULAR + 3]
        self.values[good, 3:6] = doubles[ok, _LINEAR: _LINEAR + 3]
        return ok

    def _bulk_mixed(self, raw: np.ndarray, length: int, where: np.ndarray, little: np.ndarray,
                    big: np.ndarray) -> np.ndarray:
        """Little- and big-endian CDR apart; any other encapsulation is left to rosbags."""
        ok = np.zeros(where.size, dtype=bool)
        for mask in (little, big):
            if mask.any():
                ok[mask] = self._bulk(raw[mask].tobytes(), length, where[mask])
        return ok

    def _one(self, msg, i: int) -> None:
        self.header[i] = int(msg.header.stamp.sec) * 1_000_000_000 + int(getattr(
            msg.header.stamp, "nanosec", getattr(msg.header.stamp, "nsec", 0)))
        w, a = msg.angular_velocity, msg.linear_acceleration
        self.values[i] = (w.x, w.y, w.z, a.x, a.y, a.z)

    def finish(self) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        n = self.n
        columns = {name: np.ascontiguousarray(self.values[:n, j]) for j, name in
                   enumerate(("gx", "gy", "gz", "ax", "ay", "az"))}
        self.values = np.empty((0, 6))
        return self.header[:n].copy(), self.record[:n].copy(), columns
