"""The reader flags of `imuavar analyze`: bursty stamps, gaps, time units, delimiters, bags; one-line errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from _stamps import sample_times, usb_packets
from imuavar.cli import main

KEYWORD = re.compile(r"\b(on_gap|jitter_tol|time_column|time_scale|max_gap_samples|columns|fs)=")


def _log(path, t, seed=0, delimiter=",", decimal="."):
    rng = np.random.default_rng(seed)
    n = t.size
    gyro = 0.01 * np.sqrt(100) * rng.normal(size=(n, 3))
    accel = 0.002 * np.sqrt(100) * rng.normal(size=(n, 3)) + [0, 0, 9.80665]
    rows = np.column_stack([t, accel, gyro])
    text = delimiter.join(["time", "ax", "ay", "az", "gx", "gy", "gz"]) + "\n"
    text += "".join(delimiter.join(f"{x:.9g}".replace(".", decimal) for x in row) + "\n" for row in rows)
    path.write_text(text)
    return path


def _run(capsys, args):
    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_rows_of_two_sensors_in_one_file_are_refused_before_any_analysis(tmp_path, capsys):
    """Probe 8, finding 3: following the tool's suggestions (--columns x=gx.. --on-gap interpolate --max-gap 2)
    analysed ACCEL and GYRO rows as one gyro at the sum of their rates, exit 0."""
    t = np.arange(600) / 200.0
    rows = sorted([(s, "GYRO") for s in t] + [(s + 0.0013, "ACCEL") for s in t])
    path = tmp_path / "phone.csv"
    path.write_text("timestamp_ns,sensor,x,y,z\n" + "".join(f"{int(s * 1e9)},{k},0.01,-0.02,0.03\n" for s, k in rows))
    for extra in ([], ["--columns", "x=gx,y=gy,z=gz", "--units", "gyro=rad/s", "--on-gap", "interpolate",
                       "--max-gap", "2"]):
        code, out, err = _run(capsys, ["analyze", str(path), "--out", str(tmp_path / "o"), *extra])
        assert code == 1 and "\n" not in err.strip() and not (tmp_path / "o").exists()
        assert f"{path}: column 'sensor' holds rows of 2 kinds (ACCEL 600 rows, GYRO 600)" in err
        assert f"split it first (e.g. awk -F, 'NR<2 || $2==\"GYRO\"' {path} > {tmp_path / 'phone_GYRO.csv'})" in err
        assert not KEYWORD.search(err)


def test_bursty_host_log_is_analysed_at_its_true_rate(tmp_path, capsys):
    t = usb_packets(sample_times(4000, 99.37), np.random.default_rng(1))
    log = _log(tmp_path / "host.csv", t)
    code, out, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--json"])
    assert code == 0
    assert json.loads(out)["fs_hz"] == pytest.approx(99.37, rel=2e-3)
    assert "a line at 99.3" in err and "host stamps that jitter or come in bursts" in err


def test_a_real_gap_is_one_line_then_segments_work(tmp_path, capsys):
    t = np.delete(np.arange(3000) / 100.0, range(1500, 1507))
    log = _log(tmp_path / "gap.csv", t)
    code, _, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o")])
    assert code == 1 and "\n" not in err.strip()
    assert "7 sample(s) missing before t = 15.07 s (sample 1500, line 1502)" in err and "--on-gap segments" in err
    assert not KEYWORD.search(err)
    code, out, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--on-gap", "segments",
                                   "--json"])
    assert code == 0 and json.loads(out)["n_samples"] == 2993 and "2 gap-free segments" in err
    code, _, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o")])
    assert err.strip().endswith("or --ignore-time --fs 100 to take the samples as evenly spaced at that rate")
    code, out, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--ignore-time", "--fs",
                                   "100", "--json"])  # what the error suggests works
    assert code == 0, err
    assert json.loads(out)["n_samples"] == 2993


def test_gap_flags_with_ignore_time_are_refused_and_never_suggested(tmp_path, capsys):
    """Bad input: --ignore-time silently ignored --on-gap and --max-gap (the stamps are not read, no gap is found);
    an error that suggests --ignore-time to a command with --on-gap says to drop it."""
    log = _log(tmp_path / "log.csv", np.arange(3000) / 100.0)
    for gap in (["--on-gap", "segments"], ["--on-gap", "interpolate", "--max-gap", "5"]):
        code, _, err = _run(capsys, ["analyze", str(log), "--ignore-time", "--fs", "100", *gap,
                                     "--out", str(tmp_path / "o")])
        flags = " ".join(gap)
        assert code == 1 and err == (f"imuavar: error: {flags} has no effect with --ignore-time (the stamps are not "
                                     f"read, so no gap is found): drop {flags}, or drop --ignore-time\n")
    stated = tmp_path / "stated.csv"
    stated.write_text("Fs,50\n" + log.read_text())  # a header rate the stamps (100 Hz) contradict
    code, _, err = _run(capsys, ["analyze", str(stated), "--on-gap", "segments", "--out", str(tmp_path / "o")])
    assert code == 1 and err.count("\n") == 1
    assert "pass --fs, --time-unit, or --ignore-time (in place of --on-gap segments) to use 50 Hz" in err
    code, _, err = _run(capsys, ["analyze", str(stated), "--out", str(tmp_path / "o")])
    assert code == 1 and "or --ignore-time to use 50 Hz" in err
    two = tmp_path / "two.csv"
    two.write_text("time,timestamp,gz\n" + "".join(f"{i / 100},{i / 100},0.1\n" for i in range(100)))
    code, _, err = _run(capsys, ["analyze", str(two), "--on-gap", "segments", "--out", str(tmp_path / "o")])
    assert code == 1 and err.endswith("pass --time-column NAME (or --ignore-time (in place of --on-gap segments))\n")


def test_ignore_time_on_a_bag_is_not_a_contradiction(tmp_path, capsys):
    from test_read_bags import write_bag

    n = 3000
    rng = np.random.default_rng(2)
    late = usb_packets(sample_times(n, 200.0), rng)  # bursty host stamps: a jitter statement naming the unit
    t_ns = 1_700_000_000_000_000_000 + np.round(late * 1e9).astype(np.int64)
    bag = write_bag(tmp_path / "rec.bag", "ros1", t_ns, rng.normal(size=(n, 3)) * 0.002,
                    rng.normal(size=(n, 3)) * 0.02 + [0, 0, 9.81])
    code, out, _ = _run(capsys, ["analyze", str(bag), "--out", str(tmp_path / "o")])
    assert code == 0 and "time stamps (ns, ROS time): a line at" in out and "given (--time-unit)" not in out
    code, out, err = _run(capsys, ["analyze", str(bag), "--out", str(tmp_path / "o"), "--ignore-time", "--fs", "200",
                                   "--json"])
    assert code == 0 and "contradicts" not in err and json.loads(out)["fs_hz"] == 200.0


def test_time_unit_delimiter_and_decimal_comma_reach_the_reader(tmp_path, capsys):
    log = _log(tmp_path / "log.csv", np.arange(3000) * 10.0, delimiter=";", decimal=",")  # ms stamps
    code, out, _ = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--json", "--time-unit", "us",
                                 "--delimiter", ";", "--decimal-comma"])
    assert code == 0 and json.loads(out)["fs_hz"] == pytest.approx(1e5, rel=1e-9)  # as told: us


def test_bag_with_topic(tmp_path, capsys):
    from test_read_bags import write_bag

    n = 3000
    t_ns = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 5_000_000
    rng = np.random.default_rng(2)
    bag = write_bag(tmp_path / "rec.bag", "ros1", t_ns, rng.normal(size=(n, 3)) * 0.002,
                    rng.normal(size=(n, 3)) * 0.02 + [0, 0, 9.81], extra=[("/imu/raw", 10)])
    code, _, err = _run(capsys, ["analyze", str(bag), "--out", str(tmp_path / "o")])
    assert code == 1 and "2 IMU topics" in err and "--topic" in err
    code, out, _ = _run(capsys, ["analyze", str(bag), "--topic", "/imu/data", "--out", str(tmp_path / "o"), "--json"])
    assert code == 0 and json.loads(out)["fs_hz"] == pytest.approx(200.0)
    assert (tmp_path / "o" / "imu.yaml").exists()


@pytest.mark.parametrize("args, message", [
    (["analyze", "mpu6050-static", "--on-gap", "segments"], "--on-gap apply to files only"),
    (["analyze", "LOG", "--on-gap", "interpolate"], "--on-gap interpolate needs --max-gap N"),
    (["analyze", "LOG", "--max-gap", "3"], "--max-gap 3 applies to --on-gap interpolate only (--on-gap error would"),
    (["convert", "LOG", "ZARR", "--max-gap", "3", "--on-gap", "segments"],
     "--max-gap 3 applies to --on-gap interpolate only (--on-gap segments would"),
    (["analyze", "LOG", "--time-column", "clock"], "column 'clock' not found"),
    (["analyze", "LOG", "--ignore-time"], "sampling frequency unknown"),
    (["analyze", "LOG", "--fs", "1000"], "--fs 1000 Hz contradicts the time stamps"),
])
def test_reader_errors_are_one_line_naming_flags(tmp_path, capsys, args, message):
    log = _log(tmp_path / "log.csv", np.arange(600) / 100.0)
    args = [str(log) if a == "LOG" else str(tmp_path / "o.zarr") if a == "ZARR" else a for a in args]
    code, _, err = _run(capsys, args + (["--out", str(tmp_path / "o")] if args[0] == "analyze" else []))
    assert code == 1 and err.startswith("imuavar: error:") and "\n" not in err.strip()
    assert message in err and not KEYWORD.search(err)


def test_topic_on_a_csv_names_the_kalibr_rostopic(tmp_path, capsys):
    log = _log(tmp_path / "log.csv", np.arange(600) / 100.0)
    code, _, err = _run(capsys, ["analyze", str(log), "--topic", "/my_imu", "--out", str(tmp_path / "o")])
    assert code == 0, err
    import yaml

    assert yaml.safe_load((tmp_path / "o" / "imu.yaml").read_text())["rostopic"] == "/my_imu"


def test_an_empty_topic_is_refused_listing_the_bags_imu_topics(tmp_path, capsys):
    """Bad input: --topic "" was accepted silently (a CSV's outputs then had no imu.yaml at all)."""
    from test_read_bags import write_bag

    log = _log(tmp_path / "log.csv", np.arange(600) / 100.0)
    code, _, err = _run(capsys, ["analyze", str(log), "--topic", "", "--out", str(tmp_path / "o")])
    assert code == 1 and "\n" not in err.strip() and not (tmp_path / "o").exists()
    assert err.strip() == (f"imuavar: error: {log}: --topic '' is empty: give the IMU's ROS topic, written as rostopic "
                           f"in imu.yaml (e.g. --topic /imu/data), or drop --topic")
    n = 600
    rng = np.random.default_rng(2)
    bag = write_bag(tmp_path / "rec.bag", "ros1", 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 5_000_000,
                    rng.normal(size=(n, 3)) * 0.002, rng.normal(size=(n, 3)) * 0.02 + [0, 0, 9.81],
                    extra=[("/imu/raw", 10)])
    for command in (["analyze", str(bag), "--out", str(tmp_path / "o")],
                    ["convert", str(bag), str(tmp_path / "b.zarr")]):
        code, _, err = _run(capsys, command + ["--topic", " "])
        assert code == 1 and "\n" not in err.strip() and "--topic ' ' is empty; the bag has /imu/data (" in err
        assert "/imu/raw (sensor_msgs/msg/Imu, 10 messages" in err and err.strip().endswith("pass --topic NAME")
    code, _, err = _run(capsys, ["convert", str(log), str(tmp_path / "c.zarr"), "--topic", ""])
    assert code == 1 and "--topic '' is empty" in err
    code, _, err = _run(capsys, ["convert", str(log), str(tmp_path / "c.zarr"), "--topic", "/imu"])  # was ignored
    assert code == 1 and "a zarr store keeps no ROS topic: pass --topic to imuavar analyze" in err
    assert not any(tmp_path.glob("*.zarr"))


def test_a_wrapping_microsecond_counter_is_analysed_and_said_on_the_console_and_in_the_outputs(tmp_path, capsys):
    """Bad input: a 32-bit micros() counter that wraps was refused as a clock set back (--on-gap segments, the
    workaround, still works)."""
    us = (2**32 - 970_000 + np.arange(4000) * 10_000 + np.random.default_rng(3).integers(0, 200, 4000)) % 2**32
    log = _log(tmp_path / "wrap.csv", us.astype(np.float64))
    said = ("a 32-bit counter that wrapped around 1 time(s), stepping back by 2**32 us (4294.967296 s) less one "
            "period, at sample 97, line 99; unwrapped")
    for extra in ([], ["--on-gap", "segments"]):
        code, out, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--json", *extra])
        assert code == 0, err
        summary = json.loads(out)
        assert summary["n_samples"] == 4000 and summary["fs_hz"] == pytest.approx(100.0, rel=1e-5)
        assert said in err and any(said in note for note in summary["notes"])
        assert "going backwards" not in err and "more than the time allows" not in err
    code, out, _ = _run(capsys, ["convert", str(log), str(tmp_path / "w.zarr")])
    assert code == 0 and said in out


def test_the_jitter_statement_of_date_time_stamps_says_where_their_unit_comes_from(tmp_path, capsys):
    """Bad input: ISO 8601 date-time stamps were said to be in s "given (--time-unit)", a flag never given."""
    late = usb_packets(sample_times(3000, 100.0), np.random.default_rng(1))  # bursty: a jitter statement
    stamps = np.datetime64("2026-01-01T12:00:00", "us") + np.round(late * 1e6).astype("timedelta64[us]")
    log = _log(tmp_path / "dated.csv", np.zeros(3000))
    lines = log.read_text().splitlines()
    log.write_text("\n".join([lines[0]] + [f"{s}{row[row.index(','):]}" for s, row in zip(stamps, lines[1:])]) + "\n")
    said = "time stamps (s, ISO 8601 date-times, read as s from the first stamp): a line at 100"
    code, out, err = _run(capsys, ["analyze", str(log), "--out", str(tmp_path / "o"), "--json"])
    assert code == 0 and said in err and any(said in note for note in json.loads(out)["notes"])
    assert "--time-unit" not in err
    code, out, _ = _run(capsys, ["convert", str(log), str(tmp_path / "d.zarr")])
    assert code == 0 and said in out and "--time-unit" not in out
