"""Parquet, HDF5, MATLAB (v5 and v7.3), NumPy (.npy, .npz): files made here, read through imuavar.data.read."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from imuavar.data import TimeOptions, read
from imuavar.data._read import detect_format

N, FS = 1000, 250.0


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(21)
    return np.arange(N) / FS, rng.normal(size=(N, 3)) * 0.02 + [0, 0, 9.81], rng.normal(size=(N, 3)) * 0.1


def _check(df, samples, fs=FS):
    _, acc, gyro = samples
    assert list(df.columns) == ["ax", "ay", "az", "gx", "gy", "gz"]
    np.testing.assert_array_equal(df[["ax", "ay", "az"]].to_numpy(), acc)
    np.testing.assert_array_equal(df[["gx", "gy", "gz"]].to_numpy(), gyro)
    assert df.attrs["fs"] == pytest.approx(fs, rel=1e-12)
    assert {"fs", "units", "source", "timeline", "warnings", "segments"} <= set(df.attrs)


def test_parquet(samples, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t, acc, gyro = samples
    table = pa.table({"timestamp": pa.array((t * 1e9).astype("int64")).cast(pa.timestamp("ns")),
                      **{f"acc_{a}": acc[:, j] for j, a in enumerate("xyz")},
                      **{f"gyro_{a}": gyro[:, j] for j, a in enumerate("xyz")}, "frame_id": ["imu"] * N})
    path = tmp_path / "log.parquet"
    pq.write_table(table, path, row_group_size=300)
    df = read(path)
    _check(df, samples)
    assert df.attrs["timeline"].unit == "ns" and any("frame_id" in w for w in df.attrs["warnings"])
    # no time column: the rate stated in the schema metadata
    meta = pa.table({"gz": gyro[:, 2]}).replace_schema_metadata({"fs": "250"})
    pq.write_table(meta, tmp_path / "rate.parquet")
    assert read(tmp_path / "rate.parquet").attrs["fs_source"] == "Parquet metadata 'fs'"


@pytest.mark.parametrize("start, fs, unit, tz", [("1995-01-01", 10_000.0, "us", "Europe/Berlin"),
                                                 ("2026-01-01", 100.0, "ms", "UTC")])
def test_parquet_date_times_are_read_in_ns_whatever_their_type_says(tmp_path, start, fs, unit, tz):
    """Bad input: a timestamp[us] column of 1995 at 10 kHz was read as 10 Hz (its microseconds taken for ns,
    then the unit inferred from the spacing, '--time-unit sets it')."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = np.datetime64(start, "ns") + (np.arange(N) * 1e9 / fs).astype("timedelta64[ns]")
    table = pa.table({"time": pa.array(t.astype(f"datetime64[{unit}]"), pa.timestamp(unit, tz)), "gz": np.zeros(N)})
    pq.write_table(table, tmp_path / "dated.parquet")
    df = read(tmp_path / "dated.parquet", fs=None)
    tl = df.attrs["timeline"]
    assert df.attrs["fs"] == pytest.approx(fs, rel=1e-9) and (tl.unit, tl.unit_source) == (
        "ns", "a date-time column, read in ns")
    with pytest.raises(ValueError, match=r"--time-unit does not apply: the time column 'time' holds date-times"):
        read(tmp_path / "dated.parquet", time=TimeOptions(unit="ms"))


def test_parquet_nulls_are_an_error(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"gz": pa.array([1.0, None, 3.0, 4.0])}), tmp_path / "null.parquet")
    with pytest.raises(ValueError, match=r"column 'gz' has 1 null value\(s\), the first at sample 1"):
        read(tmp_path / "null.parquet", fs=10.0)


@pytest.mark.parametrize("dictionary", [False, True])
def test_parquet_rows_of_several_sensors_are_refused(tmp_path, dictionary):
    """Probe 8, finding 3 in a Parquet table: a text column naming each row's sensor; one value is no kind."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    kinds = pa.array(["ACCEL", "GYRO"] * 50)
    table = {"time": np.arange(100) / 400.0, "sensor": kinds.dictionary_encode() if dictionary else kinds,
             "gz": np.zeros(100)}
    pq.write_table(pa.table(table), tmp_path / "two.parquet")
    with pytest.raises(ValueError) as err:
        read(tmp_path / "two.parquet")
    assert str(err.value).startswith(f"{tmp_path / 'two.parquet'}: column 'sensor' holds rows of 2 kinds "
                                     f"(ACCEL 50 rows, GYRO 50): ")
    assert "split it first (one file per value of 'sensor')" in str(err.value)
    table["sensor"] = pa.array(["GYRO"] * 100)
    pq.write_table(pa.table(table), tmp_path / "one.parquet")
    assert read(tmp_path / "one.parquet").attrs["fs"] == pytest.approx(400.0)


def test_hdf5_datasets_in_a_group(samples, tmp_path):
    import h5py

    t, acc, gyro = samples
    path = tmp_path / "log.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("imu")
        g.attrs["sample_rate"] = FS
        g["accel"] = acc
        g["gyro"] = gyro
    df = read(path)
    _check(df, samples)
    assert df.attrs["fs_source"] == "HDF5 attribute 'sample_rate'"


def test_hdf5_units_attribute_is_a_stated_unit(samples, tmp_path, capsys):
    """Bad input: a dataset's ``units`` attribute (where HDF5 states a unit) was ignored, rad/s read as deg/s,
    57x low, with no word. It is read as a column name's unit is: converted, --units refused on top, an unknown
    unit refused unless --units says what it is."""
    import h5py

    from imuavar.cli import main

    t, acc, gyro = samples

    def write(name, gyro_unit, accel_unit=b"m/s^2"):
        with h5py.File(tmp_path / name, "w") as f:
            g = f.create_group("imu")
            g["time"], g["accel"], g["gyro"] = t, acc / 9.80665, np.deg2rad(gyro)
            g["gyro"].attrs["units"] = gyro_unit
            g["accel"].attrs["Unit"] = np.bytes_(accel_unit)  # fixed-length bytes, any case of the name
        return str(tmp_path / name)

    df = read(write("rad.h5", "rad/s", b"g"))
    np.testing.assert_allclose(df[["gx", "gy", "gz"]].to_numpy(), gyro, rtol=1e-12)
    np.testing.assert_allclose(df[["ax", "ay", "az"]].to_numpy(), acc, rtol=1e-12)
    assert df.attrs["stated_units"]["gy"] == ["HDF5 dataset 'gyro' attribute 'units'", "rad/s", True]
    assert df.attrs["stated_units"]["az"] == ["HDF5 dataset 'accel' attribute 'Unit'", "g", True]
    assert any("unit attributes converted" in w and "gz (rad/s" in w for w in df.attrs["warnings"])
    unknown = read(write("odd.h5", "deg/sec"))
    assert unknown.attrs["stated_units"]["gx"] == ["HDF5 dataset 'gyro' attribute 'units'", "deg/sec", False]
    with h5py.File(tmp_path / "both.h5", "w") as f:  # a name and an attribute that disagree: neither is guessed
        f["time"], f["ax [g]"] = t, acc[:, 0]
        f["ax [g]"].attrs["units"] = "m/s^2"
    with pytest.raises(ValueError, match=r"column 'ax \[g\]' states the unit 'g' and HDF5 dataset 'ax \[g\]' attr"):
        read(tmp_path / "both.h5")

    def error(*args):
        assert main(["analyze", *args, "--out", str(tmp_path / "o"), "--force"]) == 1
        return capsys.readouterr().err

    assert ("the file already states gx's unit (rad/s, HDF5 dataset 'gyro' attribute 'units'), read and converted "
            "to deg/s; drop --units") in error(str(tmp_path / "rad.h5"), "--units", "gyro=rad/s")
    assert ("HDF5 dataset 'gyro' attribute 'units' states the unit 'deg/sec', which is not a gyro unit imuavar "
            "knows") in error(str(tmp_path / "odd.h5"))


def test_hdf5_compound_dataset(samples, tmp_path):
    import h5py

    t, acc, gyro = samples
    rec = np.zeros(N, dtype=[("time", "f8")] + [(c, "f8") for c in ("ax", "ay", "az", "gx", "gy", "gz")])
    rec["time"] = t
    for j, c in enumerate(("ax", "ay", "az")):
        rec[c] = acc[:, j]
        rec["g" + c[1]] = gyro[:, j]
    with h5py.File(tmp_path / "rec.hdf5", "w") as f:
        f["log"] = rec
    _check(read(tmp_path / "rec.hdf5"), samples)


@pytest.mark.parametrize("version", ["5", "7.3"])
def test_matlab(samples, tmp_path, version):
    t, acc, gyro = samples
    path = tmp_path / f"log_v{version}.mat"
    if version == "5":
        import scipy.io

        scipy.io.savemat(path, {"imu": {"t": t[:, None], "acc": acc, "gyro": gyro}})
    else:  # MATLAB's v7.3 layout: HDF5 after a 512-byte header, arrays stored column-major (transposed)
        import h5py

        with h5py.File(path, "w", userblock_size=512) as f:
            f["t"] = t[None, :]
            f["acc"] = acc.T
            f["gyro"] = gyro.T
        with open(path, "r+b") as fh:
            fh.write(b"MATLAB 7.3 MAT-file".ljust(128, b" "))
    _check(read(path), samples)


def test_numpy_npy_and_npz(samples, tmp_path):
    t, acc, gyro = samples
    np.save(tmp_path / "plain.npy", np.column_stack([t, acc, gyro]))
    names = ["t", "ax", "ay", "az", "gx", "gy", "gz"]
    _check(read(tmp_path / "plain.npy", columns=names), samples)
    with pytest.raises(ValueError, match=r"shape \(1000, 7\) has no column names; pass --columns with its 7 names "
                                         r"in order \(e.g. --columns time,ax,ay,az,gx,gy,gz\)$"):
        read(tmp_path / "plain.npy")
    # six columns have no room for a time column: the example has six names and asks for the rate
    np.save(tmp_path / "rates.npy", np.column_stack([acc, gyro]))
    with pytest.raises(ValueError, match=r"its 6 names in order \(e.g. --columns ax,ay,az,gx,gy,gz, and --fs\)$"):
        read(tmp_path / "rates.npy")
    np.savez(tmp_path / "named.npz", time=t, accel=acc, gyro=gyro, fs=np.array(FS))
    _check(read(tmp_path / "named.npz"), samples)
    np.savez(tmp_path / "rate.npz", gz=gyro[:, 2], Fs=np.array(FS))
    assert read(tmp_path / "rate.npz").attrs["fs_source"] == "npz variable 'Fs'"


def test_format_is_found_by_content_without_suffix(samples, tmp_path):
    t, acc, gyro = samples
    np.save(tmp_path / "x.npy", np.column_stack([t, gyro]))
    (tmp_path / "x.npy").rename(tmp_path / "recording")
    assert detect_format(tmp_path / "recording") == "numpy"
    pd.DataFrame({"t": t, "gz": gyro[:, 2]}).to_csv(tmp_path / "log.txt", index=False)
    assert detect_format(tmp_path / "log.txt") == "csv"
    assert read(tmp_path / "log.txt").attrs["fs"] == pytest.approx(FS)


def test_format_flags_that_do_not_apply(samples, tmp_path):
    t, acc, gyro = samples
    np.savez(tmp_path / "a.npz", time=t, gyro=gyro)
    with pytest.raises(ValueError, match="--delimiter and --decimal-comma apply to CSV files"):
        read(tmp_path / "a.npz", delimiter=";")
    with pytest.raises(ValueError, match="--topic applies to bags"):
        read(tmp_path / "a.npz", topic="/imu")
    bad = np.array(gyro[:, 2])
    bad[5] = np.nan
    np.savez(tmp_path / "nan.npz", time=t, gz=bad)
    with pytest.raises(ValueError, match=r"column 'gz' has 1 non-finite value\(s\), the first at sample 5"):
        read(tmp_path / "nan.npz")
    with pytest.raises(ValueError, match="--on-gap"):
        np.savez(tmp_path / "gap.npz", time=np.delete(t, [500, 501]), gz=np.delete(gyro[:, 2], [500, 501]))
        read(tmp_path / "gap.npz")
    seg = read(tmp_path / "gap.npz", time=TimeOptions(on_gap="segments"))
    assert seg.attrs["segments"] == ((0, 500), (500, N - 2))


def test_several_time_columns_suggest_ignore_time_without_on_gap(tmp_path):
    """Bad input: "pass --time-column NAME (or --ignore-time)" to a command with --on-gap led into the refusal of
    --on-gap with --ignore-time."""
    path = tmp_path / "two.parquet"
    t = np.arange(100) / 100
    pd.DataFrame({"time": t, "timestamp": t, "gz": 0.1}).to_parquet(path)
    with pytest.raises(ValueError, match=r"--time-column NAME \(or --ignore-time \(in place of --on-gap segments\)\)$"):
        read(path, time=TimeOptions(on_gap="segments"))
    with pytest.raises(ValueError, match=r"--time-column NAME \(or --ignore-time\)$"):
        read(path)
