"""``imuavar convert``: logs into zarr stores, CSV streamed, equal to what the reader gives in memory."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys

import numpy as np
import pytest

from imuavar import allan_variance
from imuavar.cli import main
from imuavar.data import convert_to_zarr, open_zarr, read


def _csv(path, n=5000, fs=200.0, gap_at=None, extra=""):
    rng = np.random.default_rng(1)
    t = np.arange(n) / fs
    if gap_at is not None:
        t[gap_at:] += 10 / fs
    gx, az = rng.normal(0, 0.01, n), 9.81 + rng.normal(0, 0.02, n)
    lines = [f"{a:.6f},{b:.9f},{c:.9f}" for a, b, c in zip(t, gx, az)]
    path.write_text("time,gx,az\n" + "\n".join(lines) + "\n" + extra)
    return path


@pytest.mark.parametrize("chunk", [None, 333])
def test_streamed_store_equals_the_reader(tmp_path, chunk):
    log = _csv(tmp_path / "log.csv")
    store, info = convert_to_zarr(log, tmp_path / "log.zarr", chunk=chunk)
    assert info["streamed"] and info["n_samples"] == 5000
    lazy, frame = open_zarr(store), read(log)
    assert lazy.columns == tuple(frame.columns) and lazy.fs == frame.attrs["fs"]
    np.testing.assert_array_equal(lazy.data.compute(), frame.to_numpy())
    assert lazy.attrs["units"] == {"az": "m/s^2", "gx": "deg/s"}


def test_units_and_scale_are_applied_chunk_by_chunk(tmp_path):
    log = _csv(tmp_path / "log.csv")
    assert main(["convert", str(log), str(tmp_path / "s.zarr"), "--units", "gyro=rad/s",
                 "--scale", "accel=2"]) == 0
    lazy, frame = open_zarr(tmp_path / "s.zarr"), read(log)
    np.testing.assert_allclose(lazy["gx"].compute(), frame["gx"].to_numpy() * 180 / np.pi, rtol=1e-15)
    np.testing.assert_allclose(lazy["az"].compute(), frame["az"].to_numpy() * 2, rtol=1e-15)


def test_units_a_log_states_are_not_converted_twice(tmp_path, capsys):
    """--units on a log that states its unit (a column gx [rad/s], a bag's sensor_msgs/Imu) is refused as analyze
    refuses it, with the same message (converted twice it would be 57x off), and no store is left; a stated unit
    imuavar does not know is refused without --units and read in it with them, streamed (CSV) or not (bag)."""
    from test_read_bags import write_bag

    n, fs = 2000, 100.0
    rng = np.random.default_rng(6)
    rad = 1e-3 * np.sqrt(fs) * rng.normal(size=(n, 3))

    def log(name, unit):
        path = tmp_path / name
        np.savetxt(path, np.column_stack([np.arange(n) / fs, rad[:, 0]]), delimiter=",", header=f"time,gx [{unit}]",
                   comments="", fmt="%.9g")
        return str(path)

    def errors(command, path, *flags):
        out = tmp_path / "o.zarr" if command == "convert" else tmp_path / "o"
        assert main([command, path, str(out), *flags] if command == "convert" else
                    [command, path, "--out", str(out), "--force", *flags]) == 1
        err = capsys.readouterr().err.split("\r")[-1].strip()  # after a bag reader's progress bar
        assert err.startswith("imuavar: error:") and "\n" not in err
        assert not any(tmp_path.glob("*.zarr")) and not any(tmp_path.glob(".o.zarr*"))
        return err

    t_ns = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    bag = str(write_bag(tmp_path / "rec.bag", "ros1", t_ns, rad, rng.normal(size=(n, 3)) * 0.02))
    for path in (log("stated.csv", "rad/s"), bag):
        err = errors("convert", path, "--units", "gyro=rad/s")
        assert "--units gyro=rad/s: the file already states gx's unit (rad/s" in err and err.endswith("drop --units")
        assert err == errors("analyze", path, "--units", "gyro=rad/s")  # the same check, the same words
    unknown = log("unknown.csv", "rad/sec")
    assert errors("convert", unknown) == errors("analyze", unknown)
    assert "states the unit 'rad/sec', which is not a gyro unit imuavar knows" in errors("convert", unknown)
    assert main(["convert", unknown, str(tmp_path / "u.zarr"), "--units", "gyro=rad/s"]) == 0
    np.testing.assert_allclose(open_zarr(tmp_path / "u.zarr")["gx"].compute(), read(log("s.csv", "rad/s"))["gx"],
                               rtol=1e-15)
    assert main(["convert", bag, str(tmp_path / "b.zarr")]) == 0
    np.testing.assert_allclose(open_zarr(tmp_path / "b.zarr")["gx"].compute(), read(bag)["gx"], rtol=1e-15)


def test_a_raw_count_doubt_reaches_imu_yaml_through_the_store(tmp_path, capsys):
    """A log of raw counts converted (streamed or read whole) keeps the reader's doubt about its units as such
    (attrs["unit_warnings"]), so analysing the store opens imu.yaml with it (# UNITS? ...), as analysing the log
    does."""
    n, fs = 3000, 100.0
    rng = np.random.default_rng(8)
    counts = np.round(np.column_stack([rng.normal(0, 20, (n, 3)) + [0, 0, 16384], rng.normal(0, 5, (n, 3))]))
    log = tmp_path / "raw.csv"
    np.savetxt(log, np.column_stack([np.arange(n) / fs, counts]), delimiter=",", header="time,ax,ay,az,gx,gy,gz",
               comments="", fmt="%.9g")
    np.save(tmp_path / "raw.npy", np.column_stack([np.arange(n) / fs, counts]))
    doubts = {}
    for source, flags in ((tmp_path / "raw.npy", ("--columns", "time,ax,ay,az,gx,gy,gz")), (log, ())):
        store = tmp_path / f"{source.suffix[1:]}.zarr"
        assert main(["convert", str(source), str(store), *flags]) == 0
        (doubts[store.stem],) = open_zarr(store).attrs["unit_warnings"]
        assert "raw sensor counts?" in doubts[store.stem] and doubts[store.stem] in open_zarr(store).attrs["warnings"]
    assert main(["analyze", str(store), "--out", str(tmp_path / "o")]) == 0  # the streamed one
    assert (tmp_path / "o" / "imu.yaml").read_text().startswith(f"# UNITS? {doubts['csv']}\n")
    capsys.readouterr()


def test_bad_rows_named_and_no_store_left(tmp_path, capsys):
    log = _csv(tmp_path / "log.csv", n=3000)
    text = log.read_text().splitlines()
    text[1200] = text[1200].split(",")[0] + ",oops,9.8"
    log.write_text("\n".join(text) + "\n")
    assert main(["convert", str(log), str(tmp_path / "bad.zarr")]) == 1
    err = capsys.readouterr().err
    assert "line 1201: gx='oops'" in err and err.count("\n") == 1
    assert not any(tmp_path.glob("*.zarr")) and not any(tmp_path.glob(".bad.zarr*"))


def test_a_last_row_of_nan_is_refused_as_analyze_refuses_it(tmp_path, capsys):
    """Bad input: a last row "nan,nan,nan" was taken for a blank line and dropped: convert wrote 1000 samples."""
    log = _csv(tmp_path / "log.csv", n=1000, extra="nan,nan,nan\n\n")
    for args in (["convert", str(log), str(tmp_path / "n.zarr")], ["analyze", str(log), "--out", str(tmp_path / "o")]):
        assert main(args) == 1
        err = capsys.readouterr().err
        assert "1 row(s) with missing, NaN, infinite or unparsable values: line 1002: " in err
        assert "line 1002: time missing or NaN" in err  # convert's first pass reads the time column alone
        assert err.count("\n") == 1
    assert not any(tmp_path.glob("*n.zarr*")) and not (tmp_path / "o").exists()


def test_rows_of_text_at_the_end_are_refused_naming_the_flag(tmp_path, capsys):
    """Bad input: decimal commas after a first row of whole numbers, and a last line of text, were taken for
    blank lines at the end: "1 data rows on the second pass, 2000 on the first", or the line dropped."""
    log = tmp_path / "dc.csv"
    log.write_text("time;gx\n0;0\n" + "".join(f"{10 * i};{(-1) ** i * 0.5}\n".replace(".", ",") for i in range(1, 600)))
    assert main(["convert", str(log), str(tmp_path / "dc.zarr")]) == 1
    err = capsys.readouterr().err
    assert "599 row(s)" in err
    assert "Line 3's gx='-0,5' is a number written with a decimal comma: pass --decimal-comma" in err
    assert main(["convert", str(log), str(tmp_path / "dc.zarr"), "--decimal-comma"]) == 0
    log = _csv(tmp_path / "log.csv", n=1000, extra="9.9,end,log\n\n")
    assert main(["convert", str(log), str(tmp_path / "t.zarr")]) == 1
    assert "line 1002: az='log'; line 1002: gx='end'" in capsys.readouterr().err
    assert not any(tmp_path.glob("t.zarr*")) and not any(tmp_path.glob(".t.zarr*"))


def test_trailing_blank_lines_are_not_samples(tmp_path):
    log = _csv(tmp_path / "log.csv", n=1000, extra="\n\n")
    _, info = convert_to_zarr(log, tmp_path / "b.zarr")
    assert info["n_samples"] == 1000


def test_gaps_refused_with_the_flag(tmp_path, capsys):
    log = _csv(tmp_path / "gap.csv", n=4000, gap_at=2500)
    assert main(["convert", str(log), str(tmp_path / "g.zarr")]) == 1
    assert "--on-gap segments" in capsys.readouterr().err
    assert main(["convert", str(log), str(tmp_path / "g.zarr"), "--on-gap", "segments"]) == 1
    err = capsys.readouterr().err
    assert "streams gap-free logs only" in err
    assert "or pass --ignore-time --fs 200 in place of --on-gap segments (the samples" in err
    # The suggestion added to the command as it was is refused: --on-gap has no effect without the stamps.
    assert main(["convert", str(log), str(tmp_path / "g.zarr"), "--on-gap", "segments", "--ignore-time",
                 "--fs", "200"]) == 1
    assert capsys.readouterr().err == ("imuavar: error: --on-gap segments has no effect with --ignore-time (the stamps "
                                       "are not read, so no gap is found): drop --on-gap segments, or drop "
                                       "--ignore-time\n")
    assert main(["convert", str(log), str(tmp_path / "g.zarr"), "--ignore-time", "--fs", "200"]) == 0


def test_an_infinite_value_is_refused_naming_its_line(tmp_path, capsys):
    log = _csv(tmp_path / "log.csv", n=1000)
    lines = log.read_text().splitlines()
    lines[401] = lines[401].rsplit(",", 1)[0] + ",-inf"
    log.write_text("\n".join(lines) + "\n")
    assert main(["convert", str(log), str(tmp_path / "i.zarr")]) == 1
    assert "line 402: az=-inf (not finite)" in capsys.readouterr().err
    assert not (tmp_path / "i.zarr").exists()


def test_other_formats_are_read_whole_and_said_so(tmp_path, capsys):
    frame = read(_csv(tmp_path / "log.csv"))
    np.save(tmp_path / "log.npy", frame.to_numpy())
    assert main(["convert", str(tmp_path / "log.npy"), str(tmp_path / "n.zarr"), "--columns", "az,gx",
                 "--fs", "200"]) == 0
    assert "read whole" in capsys.readouterr().out
    np.testing.assert_array_equal(open_zarr(tmp_path / "n.zarr").data.compute(), frame.to_numpy())


# A CSV larger than the address space its child may map, converted, then the store (also larger than the
# limit) analysed under the same limit. The limit is what a whole analysis needs besides the data: its imports
# (scipy, matplotlib, pandas, dask, zarr) take about 470 MiB of address space, and analyze on this store peaked
# at 745 MiB (VmPeak, threaded scheduler). The rows repeat one random block of text (one zarr chunk long, so
# the chunks do not compress away), so the 1.5 GB file is written in seconds; the expected store is that
# block tiled.
LIMIT = 832 * 2**20
BLOCK_ROWS, REPEATS = 2**20, 60  # 63 M rows: a 1.5 GB CSV, a 0.9 GB store


def _limited(*args: str) -> subprocess.CompletedProcess:
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))

    env = {**os.environ, "MALLOC_ARENA_MAX": "1", "OPENBLAS_NUM_THREADS": "1"}
    code = "import sys; from imuavar.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], preexec_fn=cap, capture_output=True, text=True,
                          env=env, timeout=900)


def test_convert_and_analyze_a_log_larger_than_memory(tmp_path):
    rng = np.random.default_rng(5)
    block = np.column_stack([rng.normal(0, 0.02, BLOCK_ROWS), rng.normal(0, 0.01, BLOCK_ROWS)])
    block[:, 0] += 9.81
    text = "\n".join(f"{a:.9f},{b:.9f}" for a, b in block) + "\n"
    log = tmp_path / "big.csv"
    extra = np.column_stack([9.81 + 0.02 * rng.normal(size=REPEATS), 0.01 * rng.normal(size=REPEATS)])
    with log.open("w") as fh:
        fh.write("Fs,200\naz,gx\n")
        for a, b in extra:  # one row of its own after each block: the log is not periodic
            fh.write(text)
            fh.write(f"{a:.9f},{b:.9f}\n")
    assert log.stat().st_size > LIMIT
    store = tmp_path / "big.zarr"
    proc = _limited("convert", str(log), str(store))
    assert proc.returncode == 0, proc.stderr[-3000:]
    lazy = open_zarr(store)
    assert sum(f.stat().st_size for f in store.rglob("*") if f.is_file()) > LIMIT
    written = np.array([[float(v) for v in row.split(",")] for row in text.splitlines()])
    ends = np.array([[float(f"{v:.9f}") for v in row] for row in extra])
    n = REPEATS * (BLOCK_ROWS + 1)
    assert lazy.data.shape == (n, 2) and lazy.fs == 200.0
    for r in (0, REPEATS - 1):  # the first and last block and the rows after them
        start = r * (BLOCK_ROWS + 1)
        got = lazy.data[start: start + BLOCK_ROWS + 1].compute()
        np.testing.assert_allclose(got, np.vstack([written, ends[r]]), rtol=0, atol=1e-12)
    proc = _limited("analyze", str(store), "--out", str(tmp_path / "out"), "--grid", "octave", "--method", "slopes",
                    "--json")
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout)
    assert summary["n_samples"] == n
    ref = allan_variance(lazy.data[:, 1].compute(), 200.0, "octave")
    lazy_avar = allan_variance(lazy["gx"], 200.0, "octave")
    np.testing.assert_allclose(lazy_avar.avar, ref.avar, rtol=1e-9, atol=0)


def test_date_time_column_streamed_as_the_reader_reads_it(tmp_path):
    stamps = np.datetime64("2026-01-01T12:00:00.000") + np.arange(800) * np.timedelta64(5, "ms")
    rng = np.random.default_rng(2)
    rows = [f"{t}Z,{g:.9f},{h:.9f}" for t, g, h in zip(stamps.astype(str), *rng.normal(0, 0.01, (2, 800)))]
    log = tmp_path / "iso.csv"
    log.write_text("time,gx,gz\n" + "\n".join(rows) + "\n")
    store, info = convert_to_zarr(log, tmp_path / "iso.zarr")
    frame, lazy = read(log), open_zarr(store)
    assert info["fs"] == pytest.approx(frame.attrs["fs"], rel=1e-12) == pytest.approx(200.0)
    assert lazy.attrs["time_origin"] == frame.attrs["time_origin"]
    np.testing.assert_array_equal(lazy["gz"].compute(), frame["gz"].to_numpy())
