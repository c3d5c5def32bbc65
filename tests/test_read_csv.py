"""read_csv: layouts, delimiters, quoting, compression, encodings, time columns, rostopic exports, bad input.

Each bad-input item of issue 13 that is about reading is a test here (named in its docstring or comment);
messages must name the file, the line or sample, and a command-line flag (never a Python keyword).
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import os
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from _stamps import sample_times, usb_packets
from imuavar.data import GapError, TimeOptions, read, read_csv

G = 9.80665
MPU_HEADER = "Fs,100\nLogging Type,1\nInitialization time,-1\nWaiting time,-1\nax,ay,az,gx,gy,gz\n"
PYTHON_KEYWORD = re.compile(r"\b(on_gap|jitter_tol|time_column|time_scale|max_gap_samples|columns|fs)=")


def _write(tmp_path: Path, text: str, name: str = "log.csv", encoding: str = "utf-8") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def _no_keywords(message: str) -> None:
    assert not PYTHON_KEYWORD.search(message), message


def _log(n=400, fs=100.0, seed=0):
    rng = np.random.default_rng(seed)
    return np.arange(n) / fs, rng.normal(size=(n, 2)) * [0.01, 0.02] + [9.8, 0.1]


def _table(t, v, delimiter=",", decimal=".", names=("time", "az", "gz"), quote=False):
    def fmt(x):
        text = f"{x:.9g}"
        text = text.replace(".", decimal)
        return f'"{text}"' if quote else text

    head = delimiter.join(f'"{n}"' if quote else n for n in names)
    rows = [delimiter.join(fmt(x) for x in (ti, *vi)) for ti, vi in zip(t, v)]
    return head + "\n" + "\n".join(rows) + "\n"


# ----------------------------------------------------------------------------------------------- layouts
def test_mpu6050_header_with_raw_counts_and_scale(tmp_path):
    rows = "16384,0,-8192,131,-262,0\n0,16384,8192,0,131,65.5\n"
    df = read_csv(_write(tmp_path, MPU_HEADER + rows), scale="mpu6050")
    assert df.attrs["fs"] == 100.0 and df.attrs["fs_source"] == "header line 'Fs'"
    assert df.attrs["header"] == {"Fs": "100", "Logging Type": "1", "Initialization time": "-1",
                                  "Waiting time": "-1"}
    np.testing.assert_array_equal(df.index.to_numpy(), [0.0, 0.01])
    np.testing.assert_allclose(df.to_numpy(), [[G, 0, -G / 2, 1, -2, 0], [0, G, G / 2, 0, 1, 0.5]], rtol=1e-15)
    assert df.attrs["warnings"] == []


def test_raw_int16_counts_without_scale_are_warned(tmp_path):
    """Bad input: raw int16 counts without --scale are detected and warned."""
    rng = np.random.default_rng(1)
    counts = np.column_stack([rng.integers(-40, 40, 300), rng.integers(16300, 16450, 300)])
    text = "Fs,100\nax,az\n" + "".join(f"{a},{b}\n" for a, b in counts)
    df = read_csv(_write(tmp_path, text))
    warning = " ".join(df.attrs["warnings"])
    assert "whole numbers within the int16 range" in warning and "--scale mpu6050" in warning
    assert "az (mean 16" in warning
    physical = read_csv(_write(tmp_path, "Fs,100\nax,az\n" + "".join(f"{a / 1e4},{b / 1670}\n" for a, b in counts),
                               "si.csv"))
    assert physical.attrs["warnings"] == []


def test_plain_header_and_no_header(tmp_path):
    plain = read_csv(_write(tmp_path, "gz,ax\n1.5,2\n2.5,3\n"), fs=50.0)
    assert list(plain.columns) == ["ax", "gz"] and plain.attrs["fs_source"] == "--fs"
    np.testing.assert_array_equal(plain["gz"].to_numpy(), [1.5, 2.5])
    np.testing.assert_array_equal(plain.index.to_numpy(), [0.0, 0.02])
    bare = _write(tmp_path, "1,2,3\n4,5,6\n", "bare.csv")
    df = read_csv(bare, fs=10.0, columns=["gx", "gy", "gz"])
    np.testing.assert_array_equal(df.to_numpy(), [[1, 2, 3], [4, 5, 6]])
    with pytest.raises(ValueError, match="no column-name line.*pass --columns with the names of its 3 fields"):
        read_csv(bare, fs=10.0)
    renamed = read_csv(_write(tmp_path, "AccZ,GyrX\n1,2\n", "r.csv"), fs=1.0, columns={"AccZ": "az", "GyrX": "gx"})
    assert list(renamed.columns) == ["az", "gx"]


def test_common_column_spellings_are_recognised(tmp_path):
    t, v = _log(50)
    text = _table(t, v, names=("Timestamp [ms]", "Accel Z (g)", "Gyro Z (rad/s)"))
    df = read_csv(_write(tmp_path, text.replace("\n", "\n", 1)), time=TimeOptions(unit="s"))
    assert list(df.columns) == ["az", "gz"]
    np.testing.assert_allclose(df["az"], v[:, 0] * G, rtol=1e-8)
    np.testing.assert_allclose(df["gz"], np.rad2deg(v[:, 1]), rtol=1e-8)
    assert any("Accel Z (g) -> az (x 9.80665)" in w for w in df.attrs["warnings"])


@pytest.mark.parametrize("delimiter", [",", ";", "\t", "|", " "])
@pytest.mark.parametrize("quote", [False, True])
def test_any_delimiter_and_quoted_fields(tmp_path, delimiter, quote):
    """Bad input: ';', tab or space delimiters and quoted fields were "no numeric row in the first 10000 lines"."""
    if quote and delimiter == " ":
        pytest.skip("quoted fields separated by runs of spaces are not a format anyone writes")
    t, v = _log()
    df = read_csv(_write(tmp_path, _table(t, v, delimiter, quote=quote)))
    np.testing.assert_allclose(df[["az", "gz"]].to_numpy(), v, rtol=1e-8)
    assert df.attrs["fs"] == pytest.approx(100.0, rel=1e-9)


def test_decimal_comma_is_declared(tmp_path):
    t, v = _log()
    path = _write(tmp_path, _table(t, v, ";", ","))
    df = read_csv(path, decimal=",")
    np.testing.assert_allclose(df[["az", "gz"]].to_numpy(), v, rtol=1e-8)
    with pytest.raises(ValueError, match="--decimal-comma needs a delimiter other than ','"):
        read_csv(path, delimiter=",", decimal=",")


def test_decimal_comma_without_the_flag_names_it(tmp_path):
    """Bad input: a German/French Excel CSV (0,0123;0,0456) read without --decimal-comma gave "unparsable data
    row", and one whose first rows are whole numbers "unparsable values: Fix or remove these rows"."""
    t, v = _log()
    text = _table(t, v, ";", ",")
    with pytest.raises(ValueError) as err:
        read_csv(_write(tmp_path, text))
    assert str(err.value) == (f"{tmp_path / 'log.csv'}: line 2: {text.splitlines()[1]!r} holds numbers written "
                              "with a decimal comma; pass --decimal-comma (the fields are separated by semicolon)")
    whole = _table(t, np.round(v[:, [0, 0]]) * [1, 0], "\t", ",").splitlines()[:3]  # rows 1-2 of whole numbers
    lines = whole + _table(t, v, "\t", ",").splitlines()[3:]
    text = "\n".join(lines) + "\n"
    with pytest.raises(ValueError, match=r"^.*: 399 row\(s\) with missing, NaN, .* Line 3's time='0,01' is a "
                                         r"number written with a decimal comma: pass --decimal-comma\.$") as err:
        read_csv(_write(tmp_path, text, "whole.csv"))
    _no_keywords(str(err.value))
    assert read_csv(_write(tmp_path, text, "whole.csv"), decimal=",").shape == (400, 2)


def test_one_column_of_decimal_commas_names_the_flag(tmp_path):
    """Bad input: one column with decimal commas ("0,0123" per line) was read as two comma-separated fields:
    "pass --columns with the names of its 2 fields", not naming --decimal-comma; also with --delimiter ,."""
    rows = "".join(f"{x:.4f}\n".replace(".", ",") for x in _log()[1][:, 1])
    path = _write(tmp_path, "gz\n" + rows)
    for kwargs, fix in ((dict(), "--decimal-comma"), (dict(delimiter=","), "--decimal-comma instead of --delimiter ,")):
        with pytest.raises(ValueError) as err:
            read_csv(path, fs=100.0, **kwargs)
        assert str(err.value) == (f"{path}: line 2: {rows.splitlines()[0]!r} holds a number written with a decimal "
                                  f"comma, one for each name on the line before it; pass {fix}")
    bare = _write(tmp_path, rows, "bare.csv")  # no names line: two integer fields are as likely, both are named
    with pytest.raises(ValueError, match=r": no column-name line before the first data row \(line 1, '-?0,\d{4}'\); "
                                         r"pass --columns .* e\.g\. --columns gy,gz, or, if it holds one number "
                                         r"written with a decimal comma, --decimal-comma --columns gz$") as err:
        read_csv(bare, fs=100.0)
    _no_keywords(str(err.value))
    assert read_csv(path, fs=100.0, decimal=",").shape == (400, 1)
    assert read_csv(bare, fs=100.0, decimal=",", columns=["gz"]).shape == (400, 1)
    assert read_csv(bare, fs=100.0, columns=["gy", "gz"]).shape == (400, 2)  # as two fields, when so named


def test_decimal_commas_with_an_explicit_comma_delimiter_name_the_flag(tmp_path):
    """Bad input: `--delimiter ,` on a semicolon file with decimal commas gave "unparsable data row" only."""
    t, v = _log()
    text = _table(t, v, ";", ",")
    with pytest.raises(ValueError) as err:
        read_csv(_write(tmp_path, text), delimiter=",")
    assert str(err.value) == (f"{tmp_path / 'log.csv'}: line 2: {text.splitlines()[1]!r} holds numbers written "
                              "with a decimal comma; pass --decimal-comma instead of --delimiter , (the fields are "
                              "separated by semicolon)")


def test_a_last_row_of_text_is_reported_not_dropped(tmp_path):
    """Bad input: a last line of text ("end,of,log") was taken for a blank line after the data and dropped."""
    with pytest.raises(ValueError, match=r"1 row\(s\) with .*: line 4: ax='end'"):
        read_csv(_write(tmp_path, "ax\n1\n2\nend\n\n"), fs=1.0)


@pytest.mark.parametrize("last", ["nan", "NaN,NaN", "nan,1.5", "NA,"])
def test_a_last_row_of_nan_is_reported_not_dropped(tmp_path, last):
    """Bad input: a last row reading "nan" (or "NaN,NaN") was taken for a blank line after the data and dropped,
    while the same row anywhere else was refused."""
    path = _write(tmp_path, "ax,gz\n" + "0.1,0.2\n" * 40 + last + "\n\n")
    with pytest.raises(ValueError, match=r": 1 row\(s\) with missing, NaN, .*: line 42: ax missing or NaN") as err:
        read_csv(path, fs=1.0)
    _no_keywords(str(err.value))
    assert read_csv(_write(tmp_path, "ax,gz\n" + "0.1,0.2\n" * 40 + "\n\n"), fs=1.0).shape == (40, 2)


@pytest.mark.parametrize("opener, suffix", [(gzip.open, ".csv.gz"), (bz2.open, ".csv.bz2"), (lzma.open, ".csv.xz"),
                                            (None, ".zip")])
def test_compressed_csv(tmp_path, opener, suffix):
    """Bad input: .csv.gz (and bz2, xz, zip) gave "'utf-8' codec can't decode", without the file's name."""
    t, v = _log()
    text = _table(t, v).encode()
    path = tmp_path / f"log{suffix}"
    if opener is None:
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("log.csv", text)
    else:
        with opener(path, "wb") as fh:
            fh.write(text)
    df = read(path)
    np.testing.assert_allclose(df[["az", "gz"]].to_numpy(), v, rtol=1e-8)
    assert df.attrs["compression"] == {".zip": "zip", ".csv.gz": "gzip", ".csv.bz2": "bz2", ".csv.xz": "xz"}[suffix]


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16", "utf-16-le", "utf-8-sig"])
def test_encodings(tmp_path, encoding):
    """Bad input: Latin-1 and UTF-16 files."""
    t, v = _log()
    text = "# Gerät: MPU-6050, Drehrate in °/s\n" + _table(t, v)
    df = read_csv(_write(tmp_path, text, encoding=encoding))
    np.testing.assert_allclose(df[["az", "gz"]].to_numpy(), v, rtol=1e-8)


@pytest.mark.parametrize("kind", ["devnull", "fifo", "folder", "empty"])
def test_not_a_regular_file(tmp_path, kind):
    """Bad input: /dev/null and FIFOs give a clear error (a FIFO used to hang)."""
    if kind == "devnull":
        path, message = Path(os.devnull), "is a device, not a log file"
    elif kind == "fifo":
        path, message = tmp_path / "pipe.csv", "is a pipe or socket, not a file"
        os.mkfifo(path)
    elif kind == "folder":
        path, message = tmp_path, "is a folder"
    else:
        path, message = _write(tmp_path, ""), "the file is empty"
    with pytest.raises((ValueError, OSError), match=message) as err:
        read(path)
    assert str(path) in str(err.value)


# ------------------------------------------------------------------------------------------ time columns
@pytest.mark.parametrize("name, factor, unit", [("time", 1e3, "ms"), ("time", 1e9, "ns"), ("timestamp", 1.0, "s"),
                                                ("%time", 1e9, "ns"), ("sec", 1.0, "s"), ("time_ns", 1e9, "ns"),
                                                ("t", 1e6, "us"), ("seconds_elapsed", 1.0, "s")])
def test_time_columns_and_units(tmp_path, name, factor, unit):
    """Bad input: ms or ns in a column named time were read as s ("0.1 Hz"); timestamp/%time/sec/time_ns."""
    t, v = _log()
    df = read_csv(_write(tmp_path, _table(t * factor, v, names=(name, "az", "gz"))))
    assert df.attrs["fs"] == pytest.approx(100.0, rel=1e-9) and df.attrs["timeline"].unit == unit
    assert df.attrs["time_column"] == name and list(df.columns) == ["az", "gz"]  # never suggested as gx


def test_time_unit_flag_overrides(tmp_path):
    t, v = _log()
    path = _write(tmp_path, _table(t * 1e3, v))
    assert read_csv(path, time=TimeOptions(unit="us")).attrs["fs"] == pytest.approx(1e5, rel=1e-9)


def test_sec_and_nsec_columns(tmp_path):
    t_ns = 1_700_000_000_000_000_000 + np.arange(300, dtype=np.int64) * 2_500_000
    sec, nsec = t_ns // 1_000_000_000, t_ns % 1_000_000_000
    text = "header.stamp.sec,header.stamp.nanosec,gz\n" + "".join(f"{s},{n},0.1\n" for s, n in zip(sec, nsec))
    df = read_csv(_write(tmp_path, text))
    assert df.attrs["fs"] == pytest.approx(400.0, rel=1e-9) and df.attrs["timeline"].unit == "ns"


def _sensor_logger(tmp_path, name):
    """Sensor Logger (Android) layout: time (ns since the epoch), seconds_elapsed, z, y, x; 200 Hz."""
    t = np.arange(400) / 200.0
    rows = "".join(f"{1_766_635_200_000_000_000 + int(round(s * 1e9))},{s:.6f},0.1,0.2,0.3\n" for s in t)
    return _write(tmp_path, "time,seconds_elapsed,z,y,x\n" + rows, name)


def test_sensor_logger_time_columns(tmp_path):
    """Probe 8, finding 8: seconds_elapsed was offered as a gyro (--columns seconds_elapsed=gx,z=gy), and the
    example's other choice (--columns ax,gz) named columns the file does not have."""
    path = _sensor_logger(tmp_path, "Gyroscope.csv")
    with pytest.raises(ValueError) as err:
        read_csv(path)
    assert str(err.value).startswith(f"{path}: column(s) ['z', 'y', 'x'] are not accelerometer or gyro names")
    assert "e.g. --columns x=gx,y=gy,z=gz (columns present:" in str(err.value)
    assert "seconds_elapsed=" not in str(err.value) and "ax,gz" not in str(err.value)
    df = read_csv(path, columns={"x": "gx", "y": "gy", "z": "gz"})
    assert df.attrs["time_column"] == "time" and df.attrs["fs"] == pytest.approx(200.0, rel=1e-6)
    assert list(df.columns) == ["gx", "gy", "gz"] and df["gx"].iloc[0] == 0.3
    assert any("column(s) ['seconds_elapsed'] are not used" in w for w in df.attrs["warnings"])


@pytest.mark.parametrize("name, example", [
    ("Accelerometer.csv", "e.g. --columns x=ax,y=ay,z=az (columns present"),
    ("log.csv", "e.g. --columns x=gx,y=gy,z=gz (a gyro's) or x=ax,y=ay,z=az (an accelerometer's) (columns present")])
def test_columns_example_by_axis_and_file_name(tmp_path, name, example):
    with pytest.raises(ValueError, match=re.escape(example)):
        read_csv(_sensor_logger(tmp_path, name))


def test_columns_example_names_only_columns_of_the_file(tmp_path):
    path = _write(tmp_path, "time,AccX,foo,bar\n0,1,2,3\n0.01,1,2,3\n")
    with pytest.raises(ValueError, match=re.escape("e.g. --columns foo=gx,bar=gy, or to choose the columns to use, "
                                                   "e.g. --columns AccX (columns present")):
        read_csv(path)


def _interleaved(tmp_path, name="phone.csv", delimiter=","):
    """Probe 8, finding 3: one file, a text column naming each row's sensor, rows of both in time order."""
    rng = np.random.default_rng(3)
    rows = sorted([(int(s * 1e9), "GYRO", *rng.normal(0, 0.01, 3)) for s in np.arange(300) / 200.0]
                  + [(int(s * 1e9) + 1_300_000, "ACCEL", 0.0, 0.0, 9.8) for s in np.arange(290) / 201.3])
    text = delimiter.join(["timestamp_ns", "sensor", "x", "y", "z"]) + "\n"
    text += "".join(delimiter.join([str(r[0]), r[1], *(f"{v:.9g}" for v in r[2:])]) + "\n" for r in rows)
    return _write(tmp_path, text, name)


@pytest.mark.parametrize("columns", [None, {"x": "gx", "y": "gy", "z": "gz"}])
def test_rows_of_several_sensors_are_refused(tmp_path, columns):
    """Probe 8, finding 3: the text column was dropped without a word and both sensors' rows read as one gyro
    (rate the sum of theirs, accelerometer rows in gx..gz), exit 0."""
    path = _interleaved(tmp_path)
    with pytest.raises(ValueError) as err:
        read_csv(path, columns=columns)
    out = tmp_path / "phone_GYRO.csv"
    assert str(err.value) == (
        f"{path}: column 'sensor' holds rows of 2 kinds (ACCEL 290 rows, GYRO 300): read as one stream they would "
        f"mix (the rate the sum of theirs, one kind's values in the other's axes). imuavar reads one sensor per "
        f"file; split it first (e.g. awk -F, 'NR<2 || $2==\"GYRO\"' {path} > {out}), or, if the kinds are not "
        f"sensors, remove the column")
    _no_keywords(str(err.value))


def test_split_command_of_several_sensors_gives_one_sensor(tmp_path):
    """The command the error gives writes the header and the gyro rows, which then read at the gyro's rate."""
    import shutil
    import subprocess

    if shutil.which("awk") is None or shutil.which("zcat") is None:
        pytest.skip("awk or zcat not installed")
    path = _interleaved(tmp_path, "phone.csv", delimiter=";")
    zipped = tmp_path / "phone.csv.gz"
    zipped.write_bytes(gzip.compress(path.read_bytes()))
    path.unlink()
    with pytest.raises(ValueError) as err:
        read_csv(zipped)
    command = re.search(r"\(e\.g\. (zcat .*?)\), or", str(err.value))[1]
    assert command.startswith(f"zcat {zipped} | awk -F';' ")
    subprocess.run(command, shell=True, check=True)
    df = read_csv(tmp_path / "phone_GYRO.csv", columns={"x": "gx", "y": "gy", "z": "gz"})
    assert len(df) == 300 and df.attrs["fs"] == pytest.approx(200.0, rel=1e-3)


@pytest.mark.parametrize("values", [["robot1"] * 40, [f"note {i}" for i in range(40)]])
def test_text_column_of_one_value_or_free_text_is_no_kind_column(tmp_path, values):
    """A frame_id of one value and free text (more than 16 values) are left out as before, with a note."""
    rows = "".join(f"{i / 100},{v},0.5\n" for i, v in enumerate(values))
    df = read_csv(_write(tmp_path, "time,label,gz\n" + rows))
    assert list(df.columns) == ["gz"] and len(df) == 40
    assert any("['label'] are not rates" in w for w in df.attrs["warnings"])


@pytest.mark.parametrize("zone, shift", [("", 0.0), ("Z", 0.0), ("+02:00", -7200.0)])
def test_iso_8601_date_time_column(tmp_path, zone, shift):
    """Loggers that stamp with date-times (2026-01-01T00:00:00.010+02:00) are read as seconds from the first stamp."""
    t0 = np.datetime64("2026-01-01T23:59:58")  # crosses midnight and a day
    t, v = _log(n=400, fs=400.0)
    stamps = [str(t0 + np.timedelta64(int(round(s * 1e6)), "us")) + zone for s in t]
    text = "time,az,gz\n" + "".join(f"{s},{a},{g}\n" for s, (a, g) in zip(stamps, v))
    df = read_csv(_write(tmp_path, text))
    assert df.attrs["fs"] == pytest.approx(400.0, rel=1e-9) and df.attrs["timeline"].unit == "s"
    np.testing.assert_allclose(df.index.to_numpy(), t, rtol=0, atol=1e-9)
    origin = np.datetime64(df.attrs["time_origin"].replace("+00:00", ""))
    assert origin == t0 + np.timedelta64(int(shift), "s")
    with pytest.raises(ValueError, match=r"--time-unit does not apply: the time column 'time' holds date-times"):
        read_csv(_write(tmp_path, text), time=TimeOptions(unit="ms"))


def test_iso_8601_gap_and_bad_stamp_name_their_lines(tmp_path):
    t = np.delete(np.arange(300) / 100.0, range(150, 153))
    stamps = [str(np.datetime64("2026-03-01T12:00:00") + np.timedelta64(int(round(s * 1e3)), "ms")) for s in t]
    rows = [f"{s},0.1,{i % 7}\n" for i, s in enumerate(stamps)]
    with pytest.raises(GapError, match=r"3 sample\(s\) missing before t = 1.53 s \(sample 150, line 152\)"):
        read_csv(_write(tmp_path, "time,az,gz\n" + "".join(rows)))
    rows[10] = "yesterday,0.1,1\n"
    with pytest.raises(ValueError, match=r"line 12: time='yesterday'"):
        read_csv(_write(tmp_path, "time,az,gz\n" + "".join(rows), "bad.csv"))


def test_rostopic_echo_export(tmp_path):
    """Bad input: `rostopic echo -p` exports: the text frame_id column gave "unparsable data row"."""
    n = 300
    stamp = 1_600_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 5_000_000
    gyro = np.random.default_rng(2).normal(size=(n, 3)) * 0.01  # rad/s
    acc = np.random.default_rng(3).normal(size=(n, 3)) * 0.02 + [0, 0, 9.81]
    head = ["%time", "field.header.seq", "field.header.stamp", "field.header.frame_id"]
    head += [f"field.orientation.{a}" for a in "xyzw"] + [f"field.orientation_covariance{i}" for i in range(9)]
    head += [f"field.angular_velocity.{a}" for a in "xyz"] + [f"field.angular_velocity_covariance{i}" for i in range(9)]
    head += [f"field.linear_acceleration.{a}" for a in "xyz"]
    head += [f"field.linear_acceleration_covariance{i}" for i in range(9)]
    rows = []
    for k in range(n):
        rec = stamp[k] + 700_000 + (k % 7) * 100_000  # the recorder's time, a little later
        rows.append(",".join([str(rec), str(k), str(stamp[k]), "imu_link", "0", "0", "0", "1", *["0"] * 9,
                              *(f"{x:.9g}" for x in gyro[k]), *["0"] * 9, *(f"{x:.9g}" for x in acc[k]), *["0"] * 9]))
    path = _write(tmp_path, ",".join(head) + "\n" + "\n".join(rows) + "\n")
    df = read_csv(path)
    assert list(df.columns) == ["ax", "ay", "az", "gx", "gy", "gz"]
    np.testing.assert_allclose(df[["gx", "gy", "gz"]].to_numpy(), np.rad2deg(gyro), rtol=1e-8)
    np.testing.assert_allclose(df[["ax", "ay", "az"]].to_numpy(), acc, rtol=1e-8)
    # Epoch ns parsed as float64 are exact to 256 ns: the slope over 1.5 s is then right to 2 x 256 ns / 1.5 s.
    assert df.attrs["time_column"] == "field.header.stamp" and df.attrs["fs"] == pytest.approx(200.0, rel=4e-7)
    assert any("rad/s (REP 103) converted to deg/s" in w for w in df.attrs["warnings"])
    # The issue: "unparsable data row even with --columns".
    picked = read_csv(path, columns=["field.angular_velocity.z", "field.linear_acceleration.z"])
    assert list(picked.columns) == ["az", "gz"]
    record = read_csv(path, time=TimeOptions(base="record"))
    assert record.attrs["time_column"] == "%time" and record.attrs["fs"] == pytest.approx(200.0, rel=1e-4)


def test_bursty_host_stamps_give_the_true_rate_and_a_jitter_statement(tmp_path):
    """The issue's MPU-6050 log: 99.37 Hz with bursty host stamps (median interval 2.09 ms)."""
    t = usb_packets(sample_times(6000, 99.37), np.random.default_rng(1))
    v = np.random.default_rng(0).normal(size=(6000, 2))
    df = read_csv(_write(tmp_path, _table(t, v)))
    assert df.attrs["fs"] == pytest.approx(99.37, rel=2e-3) and len(df) == 6000
    assert any("host stamps that jitter or come in bursts" in w for w in df.attrs["warnings"])


def test_fs_flag_contradicting_the_stamps(tmp_path):
    """Bad input: with --fs the error said "check time_scale", a keyword without a flag."""
    t, v = _log()
    path = _write(tmp_path, _table(t * 1e3, v))
    with pytest.raises(ValueError) as err:
        read_csv(path, fs=1000.0)
    assert "--fs 1000 Hz contradicts the time stamps" in str(err.value) and "--time-unit" in str(err.value)
    _no_keywords(str(err.value))
    assert read_csv(path, fs=1000.0, time=TimeOptions(ignore=True)).attrs["fs"] == 1000.0


def test_header_rate_contradicting_the_stamps(tmp_path):
    t, v = _log()
    path = _write(tmp_path, "Fs,50\n" + _table(t, v))
    with pytest.raises(ValueError, match=r"header line 'Fs' says 50 Hz but the time column 'time' advances at 100 Hz"):
        read_csv(path)


# -------------------------------------------------------------------------------------------------- gaps
GAP_LOG = "t,ax,gz\n" + "".join(f"{t:.2f},{v},{-v}\n" for t, v in [(0.00, 0), (0.01, 1), (0.02, 2), (0.05, 5),
                                                                    (0.06, 6), (0.07, 7)])


def test_gap_is_an_error_naming_time_line_and_flag(tmp_path):
    path = _write(tmp_path, GAP_LOG)
    with pytest.raises(GapError) as err:
        read_csv(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and "2 sample(s) missing before t = 0.05 s (sample 3, line 5)" in msg
    assert "--on-gap segments" in msg and "--on-gap interpolate --max-gap N" in msg
    assert msg.endswith("or --ignore-time --fs 100 to take the samples as evenly spaced at that rate")
    assert len(read_csv(path, fs=100.0, time=TimeOptions(ignore=True))) == 6  # the suggestion works
    _no_keywords(msg)
    assert "\n" not in msg


def test_gap_segments_and_interpolate(tmp_path):
    path = _write(tmp_path, GAP_LOG)
    seg = read_csv(path, time=TimeOptions(on_gap="segments"))
    assert seg.attrs["segments"] == ((0, 3), (3, 6)) and len(seg) == 6
    np.testing.assert_allclose(seg.index.to_numpy(), [0, 0.01, 0.02, 0.05, 0.06, 0.07], atol=1e-12)
    filled = read_csv(path, time=TimeOptions(on_gap="interpolate", max_gap=2))
    np.testing.assert_allclose(filled["ax"].to_numpy(), np.arange(8.0), rtol=0, atol=1e-12)
    assert filled.attrs["segments"] == ((0, 8),)
    assert any("2 sample(s) inserted" in w for w in filled.attrs["warnings"])
    with pytest.raises(GapError, match="more than --max-gap 1"):
        read_csv(path, time=TimeOptions(on_gap="interpolate", max_gap=1))
    ignored = read_csv(path, fs=100.0, time=TimeOptions(ignore=True))
    assert len(ignored) == 6 and ignored.attrs["timeline"].gaps == ()


# --------------------------------------------------------------------------------------------- bad rows
def test_nan_and_unparsable_rows_give_line_numbers(tmp_path):
    nan = _write(tmp_path, MPU_HEADER + "1,2,3,4,5,6\n1,2,nan,4,5,6\n1,2,3,4,5,6\n1,2,3,4,,6\n", "nan.csv")
    with pytest.raises(ValueError, match=r"2 row\(s\) with missing, NaN, infinite or unparsable values: line 7: "
                                         r"az missing or NaN; line 9: gy missing or NaN"):
        read_csv(nan)
    bad = _write(tmp_path, MPU_HEADER + "1,2,3,4,5,6\n1,2,3,4,5,6\n1,2,3,x4,5,6\n", "bad.csv")
    with pytest.raises(ValueError, match=r"line 8: gx='x4'"):
        read_csv(bad)
    extra = _write(tmp_path, "ax,ay\n1,2\n3,4,5\n", "extra.csv")
    with pytest.raises(ValueError, match="malformed row: Expected 2 fields in line 3, saw 3"):
        read_csv(extra, fs=1.0)


@pytest.mark.parametrize("on_gap", [{}, {"on_gap": "segments"}, {"on_gap": "interpolate", "max_gap": 2}])
def test_infinite_values_are_refused_like_nan(tmp_path, on_gap):
    path = _write(tmp_path, "time,ax,gz\n0,1,2\n0.01,1,inf\n0.02,-Infinity,2\n0.03,1,2\n", "inf.csv")
    with pytest.raises(ValueError) as err:
        read_csv(path, time=TimeOptions(**on_gap))
    assert str(err.value) == (f"{path}: 2 row(s) with missing, NaN, infinite or unparsable values: line 3: gz=+inf "
                              "(not finite); line 4: ax=-inf (not finite). Fix or remove these rows (nothing is "
                              "dropped silently).")


def test_unparsable_value_in_a_later_chunk(tmp_path, monkeypatch):
    from imuavar.data import _csv

    monkeypatch.setattr(_csv, "_CHUNK_ROWS", 64)
    t, v = _log(1000)
    lines = _table(t, v).splitlines()
    lines[700] = lines[700].replace(lines[700].split(",")[1], "oops")
    with pytest.raises(ValueError, match=r"1 row\(s\).*line 701: az='oops'"):
        read_csv(_write(tmp_path, "\n".join(lines) + "\n"))
    ok = read_csv(_write(tmp_path, _table(t, v), "ok.csv"))
    np.testing.assert_allclose(ok[["az", "gz"]].to_numpy(), v, rtol=1e-8)


def test_empty_and_header_only(tmp_path):
    with pytest.raises(ValueError, match="the file is empty"):
        read_csv(_write(tmp_path, ""), fs=1.0)
    with pytest.raises(ValueError, match="the file is empty"):
        read_csv(_write(tmp_path, "\n  \n", "blank.csv"), fs=1.0)
    with pytest.raises(ValueError, match="no data rows, only header lines 1-5"):
        read_csv(_write(tmp_path, MPU_HEADER, "hdr.csv"))


def test_wrong_column_names_name_the_flag(tmp_path):
    """Bad input: messages named columns= and suggested mapping a timestamp column to gx."""
    path = _write(tmp_path, "ax,ay,az\n1,2,3\n")
    with pytest.raises(ValueError, match=r"column 'gq' not found; the columns present are \['ax', 'ay', 'az'\]"):
        read_csv(path, fs=1.0, columns=["ax", "gq"])
    with pytest.raises(ValueError, match=r"column 'time' not found"):
        read_csv(path, fs=1.0, time=TimeOptions(column="time"))
    with pytest.raises(ValueError) as err:
        read_csv(_write(tmp_path, "timestamp,ax,bogus\n0,1,2\n0.01,1,2\n", "bogus.csv"))
    msg = str(err.value)
    assert "['bogus']" in msg and "--columns bogus=gx" in msg and "timestamp=" not in msg
    _no_keywords(msg)
    ignored = read_csv(_write(tmp_path, "ax,temp,seq\n1,20,0\n2,21,1\n", "temp.csv"), fs=1.0)
    assert list(ignored.columns) == ["ax"]
    assert any("['temp', 'seq'] are not rates" in w for w in ignored.attrs["warnings"])


def test_sampling_frequency_unknown_names_fs_flag(tmp_path):
    with pytest.raises(ValueError, match="sampling frequency unknown.*pass --fs in Hz"):
        read_csv(_write(tmp_path, "ax\n1\n2\n"))


def test_trailing_blank_lines_are_not_rows(tmp_path):
    df = read_csv(_write(tmp_path, "ax\n1\n2\n\n\n"), fs=1.0)
    np.testing.assert_array_equal(df["ax"].to_numpy(), [1, 2])
    with pytest.raises(ValueError, match=r"line 3: ax missing or NaN"):
        read_csv(_write(tmp_path, "ax\n1\n\n2\n", "mid.csv"), fs=1.0)


@pytest.mark.parametrize("kwargs, message", [
    (dict(delimiter=";;"), "--delimiter must be one character"),
    (dict(decimal=";"), r"decimal must be '\.' or ',' \(--decimal-comma\)"),
    (dict(fs=float("nan")), "--fs must be a positive number of Hz"),
    (dict(scale="adxl"), "--scale: unknown preset 'adxl'"),
    (dict(scale={"gyro": 0}), "--scale: the factor for gz must be a finite non-zero number"),
])
def test_bad_arguments_name_flags(tmp_path, kwargs, message):
    """Bad input: time_scale=nan and other non-numbers give clear errors naming the flag."""
    with pytest.raises(ValueError, match=message):
        read_csv(_write(tmp_path, "time,gz\n0,1\n0.01,2\n0.02,3\n"), **kwargs)
