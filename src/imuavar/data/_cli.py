"""The reader flags of ``imuavar analyze`` and the input step that applies them (kept apart from `imuavar.cli`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from ..timeline import ON_GAP, TIME_BASES, TIME_UNITS, TimeOptions

_DELIMITER_WORDS = {"tab": "\t", "\\t": "\t", "space": " ", "whitespace": " ", "comma": ",", "semicolon": ";",
                    "pipe": "|"}
#: Flags that only apply to files (not to registered data sets), by attribute name.
READER_FLAGS = {"time_column": "--time-column", "time_unit": "--time-unit", "ignore_time": "--ignore-time",
                "on_gap": "--on-gap", "max_gap": "--max-gap", "time_base": "--time-base", "delimiter": "--delimiter",
                "decimal_comma": "--decimal-comma"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the reader flags to the ``analyze`` parser."""
    g = parser.add_argument_group("reading the log (time stamps, CSV layout, bags)")
    g.add_argument("--time-column", metavar="NAME",
                   help="the time column (default: recognised by name: time, t, timestamp, %%time, sec, time_ms, ...)")
    g.add_argument("--time-unit", choices=tuple(TIME_UNITS),
                   help="unit of the time stamps (default: inferred from their magnitude and spacing, and stated)")
    g.add_argument("--ignore-time", action="store_true",
                   help="do not use the time stamps: take the samples as evenly spaced at --fs or the stated rate")
    g.add_argument("--on-gap", choices=ON_GAP, default="error",
                   help="a real gap in the time stamps: error (default); segments: AVAR of the gap-free stretches "
                        "with exact term counts; interpolate: fill gaps of up to --max-gap samples")
    g.add_argument("--max-gap", type=int, metavar="N", help="largest gap (samples) that --on-gap interpolate fills")
    g.add_argument("--time-base", choices=TIME_BASES, default="header",
                   help="bags and rostopic exports: the message's header.stamp (default) or the recording time")
    g.add_argument("--delimiter", metavar="CHAR", help="CSV field separator (default: sniffed; 'tab', 'space', ';')")
    g.add_argument("--decimal-comma", action="store_true", help="CSV numbers written with a decimal comma (3,14)")
    g.add_argument("--topic", help="the IMU's ROS topic: for a bag, the sensor_msgs/Imu topic to read (default: the "
                                   "only one; the error lists them); written as rostopic in imu.yaml (default: the "
                                   "bag's, else /imu0)")


def given(args: argparse.Namespace) -> list[str]:
    """The reader flags set on the command line (for the data-set check)."""
    defaults = {"on_gap": "error", "time_base": "header", "ignore_time": False, "decimal_comma": False}
    return [flag for attr, flag in READER_FLAGS.items() if getattr(args, attr, None) not in (None, defaults.get(attr))]


def time_options(args: argparse.Namespace) -> TimeOptions:
    """The `TimeOptions` of the flags (its errors name the flags)."""
    return TimeOptions(column=args.time_column, unit=args.time_unit, ignore=args.ignore_time, on_gap=args.on_gap,
                       max_gap=args.max_gap, base=args.time_base)


def delimiter_of(args: argparse.Namespace) -> str | None:
    """The ``--delimiter`` character (words such as ``tab`` or ``semicolon`` accepted)."""
    delimiter = args.delimiter
    return None if delimiter is None else _DELIMITER_WORDS.get(delimiter.lower(), delimiter)


def check_topic(source: str, topic: str | None) -> None:
    """Refuse an empty ``--topic``; a bag's reader refuses it itself, listing the bag's IMU topics.

    Raises
    ------
    ValueError
        ``topic`` is empty or blank and `source` is not a bag.
    """
    if topic is None or topic.strip():
        return
    from ._read import detect_format

    try:
        if Path(source).exists() and detect_format(source) == "bag":
            return
    except OSError:  # a folder that is no bag (a zarr store): not a bag either
        pass
    raise ValueError(f"{source}: --topic {topic!r} is empty: give the IMU's ROS topic, written as rostopic in "
                     f"imu.yaml (e.g. --topic /imu/data), or drop --topic")


def read_input(path: Path, args: argparse.Namespace, *, fs, columns, scale, progress: bool) -> pd.DataFrame:
    """`imuavar.data.read` with the flags of `args`."""
    from ._read import detect_format, read

    delimiter = delimiter_of(args)
    topic = args.topic if detect_format(path) == "bag" else None  # elsewhere --topic only names imu.yaml's rostopic
    return read(path, fs=fs, columns=columns, scale=scale, time=time_options(args), topic=topic,
                delimiter=delimiter, decimal="," if args.decimal_comma else ".", progress=progress)
