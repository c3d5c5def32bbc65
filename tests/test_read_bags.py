"""ROS 1 bags and ROS 2 bags (sqlite3, mcap) written here with rosbags' writers, read without ROS.

Done-when of issue 13: a ROS 1 bag and a ROS 2 mcap bag of the same samples give the same noise terms as
the CSV of those samples.
"""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from imuavar import allan_variance
from imuavar.data import GapError, TimeOptions, read
from imuavar.data._bag import bag_topics, read_bag
from imuavar.fit import fit_noise

N, FS = 3000, 200.0
T0_NS = 1_700_000_000_000_000_000


def _messages(kind, t_ns, gyro, acc, frame_ids):
    ts = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    imu, header, stamp = (ts.types[k] for k in ("sensor_msgs/msg/Imu", "std_msgs/msg/Header",
                                                 "builtin_interfaces/msg/Time"))
    quat, vec = ts.types["geometry_msgs/msg/Quaternion"], ts.types["geometry_msgs/msg/Vector3"]
    for k in range(len(t_ns)):
        sec, nsec = divmod(int(t_ns[k]), 1_000_000_000)
        fields = dict(stamp=stamp(sec=sec, nanosec=nsec), frame_id=frame_ids[k % len(frame_ids)])
        if kind == "ros1":
            fields["seq"] = k
        yield ts, imu(header=header(**fields), orientation=quat(x=0.0, y=0.0, z=0.0, w=1.0),
                      orientation_covariance=np.zeros(9),
                      angular_velocity=vec(x=gyro[k, 0], y=gyro[k, 1], z=gyro[k, 2]),
                      angular_velocity_covariance=np.zeros(9),
                      linear_acceleration=vec(x=acc[k, 0], y=acc[k, 1], z=acc[k, 2]),
                      linear_acceleration_covariance=np.zeros(9))


def write_bag(path, kind, t_ns, gyro, acc, *, topic="/imu/data", frame_ids=("imu_link",), record_ns=None,
              little_endian=True, extra=()):
    """A bag of sensor_msgs/Imu on `topic` (and empty or filled `extra` IMU topics), by rosbags' writers."""
    record_ns = t_ns + 1_000_000 if record_ns is None else record_ns
    if kind == "ros1":
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3)
    with writer:
        ts = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
        conn = writer.add_connection(topic, "sensor_msgs/msg/Imu", typestore=ts)
        others = [(writer.add_connection(name, "sensor_msgs/msg/Imu", typestore=ts), count) for name, count in extra]
        for k, (store, msg) in enumerate(_messages(kind, t_ns, gyro, acc, frame_ids)):
            raw = (store.serialize_ros1(msg, "sensor_msgs/msg/Imu") if kind == "ros1"
                   else store.serialize_cdr(msg, "sensor_msgs/msg/Imu", little_endian=little_endian))
            writer.write(conn, int(record_ns[k]), raw)
            for other, count in others:
                if k < count:
                    writer.write(other, int(record_ns[k]) + 1, raw)
    return path


@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(13)
    t_ns = T0_NS + np.arange(N, dtype=np.int64) * int(1e9 / FS)
    gyro = rng.normal(size=(N, 3)) * 0.002 + np.cumsum(rng.normal(size=(N, 3)), axis=0) * 1e-5  # rad/s
    acc = rng.normal(size=(N, 3)) * 0.02 + [0.1, -0.2, 9.81]
    return t_ns, gyro, acc


@pytest.fixture(scope="module")
def bags(samples, tmp_path_factory):
    folder = tmp_path_factory.mktemp("bags")
    t_ns, gyro, acc = samples
    return {kind: write_bag(folder / name, kind, t_ns, gyro, acc, frame_ids=("imu_link", "", "a", "imu"))
            for kind, name in (("ros1", "imu.bag"), ("sqlite3", "imu_sqlite3"), ("mcap", "imu_mcap"))}


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
def test_bag_samples_decoded_exactly(bags, samples, kind):
    t_ns, gyro, acc = samples
    df = read(bags[kind])
    assert list(df.columns) == ["ax", "ay", "az", "gx", "gy", "gz"] and len(df) == N
    np.testing.assert_array_equal(df[["ax", "ay", "az"]].to_numpy(), acc)
    np.testing.assert_allclose(df[["gx", "gy", "gz"]].to_numpy(), np.rad2deg(gyro), rtol=1e-15)  # REP 103 rad/s
    assert df.attrs["topic"] == "/imu/data" and df.attrs["time_base"] == "header"
    assert df.attrs["fs"] == pytest.approx(FS, rel=1e-12) and df.attrs["timeline"].unit == "ns"
    assert df.attrs["n_decoded_in_bulk"] == N  # four frame_id lengths, each its own layout, none one by one


def test_ros1_and_mcap_bags_give_the_noise_terms_of_the_csv(bags, samples, tmp_path):
    t_ns, gyro, acc = samples
    csv = tmp_path / "same.csv"
    rows = np.column_stack([acc, np.rad2deg(gyro)])
    # ns from the first sample: exact in float64 (epoch ns as float64 would round to 256 ns).
    csv.write_text("time_ns,ax,ay,az,gx,gy,gz\n" + "".join(
        f"{t - t_ns[0]}," + ",".join(repr(float(x)) for x in row) + "\n" for t, row in zip(t_ns, rows)))
    frames = {"csv": read(csv), "ros1": read(bags["ros1"]), "mcap": read(bags["mcap"])}
    terms = {}
    for name, df in frames.items():
        assert df.attrs["fs"] == pytest.approx(FS, rel=1e-12)
        res = allan_variance(df.to_numpy(), df.attrs["fs"], "octave")
        fit = fit_noise(res, unit=["m/s^2"] * 3 + ["deg/s"] * 3)
        terms[name] = np.array([[t.value for t in f.terms_in("si")] for f in fit], dtype=float)
    np.testing.assert_array_equal(terms["ros1"], terms["csv"])
    np.testing.assert_array_equal(terms["mcap"], terms["csv"])


def test_big_endian_cdr_and_one_by_one_fallback(samples, tmp_path, monkeypatch):
    t_ns, gyro, acc = samples
    path = write_bag(tmp_path / "be", "sqlite3", t_ns[:300], gyro[:300], acc[:300], little_endian=False)
    np.testing.assert_array_equal(read(path)[["ax", "ay", "az"]].to_numpy(), acc[:300])
    from imuavar.data import _bag

    monkeypatch.setattr(_bag._Decoder, "_bulk", lambda self, buf, length, where: np.zeros(where.size, bool))
    slow = read(path)
    np.testing.assert_array_equal(slow[["ax", "ay", "az"]].to_numpy(), acc[:300])
    assert slow.attrs["n_decoded_in_bulk"] == 0 and any("one by one" in w for w in slow.attrs["warnings"])


def test_topics_listed_with_counts_and_rates(samples, tmp_path):
    t_ns, gyro, acc = samples
    path = write_bag(tmp_path / "two.bag", "ros1", t_ns[:400], gyro[:400], acc[:400], extra=[("/imu/raw", 200)])
    with pytest.raises(ValueError) as err:
        read(path)
    msg = str(err.value)
    assert "2 IMU topics" in msg and "/imu/data (sensor_msgs/msg/Imu, 400 messages, 2" in msg and "--topic" in msg
    assert len(read(path, topic="/imu/raw")) == 200
    with pytest.raises(ValueError, match="no topic '/cam'; the bag has /imu/data"):
        read(path, topic="/cam")
    assert [(t.name, t.count) for t in bag_topics(path)] == [("/imu/data", 400), ("/imu/raw", 200)]


def test_time_base_header_or_record(samples, tmp_path):
    t_ns, gyro, acc = samples
    rng = np.random.default_rng(4)
    record = t_ns + 2_000_000 + rng.integers(0, 30_000_000, size=N)  # the recorder's clock: late, bursty
    path = write_bag(tmp_path / "rec", "mcap", t_ns, gyro, acc, record_ns=np.sort(record))
    header = read(path)
    assert header.attrs["timeline"].evenly_spaced and header.attrs["fs"] == pytest.approx(FS, rel=1e-12)
    rec = read(path, time=TimeOptions(base="record"))
    assert rec.attrs["time_base"] == "record" and not rec.attrs["timeline"].evenly_spaced
    assert rec.attrs["fs"] == pytest.approx(FS, rel=2 * 0.032 / 15)  # within the band over 15 s


def test_unfilled_header_stamps_point_to_record_time(samples, tmp_path):
    _, gyro, acc = samples
    path = write_bag(tmp_path / "zero.bag", "ros1", np.zeros(300, dtype=np.int64), gyro[:300], acc[:300],
                     record_ns=T0_NS + np.arange(300) * 5_000_000)
    with pytest.raises(ValueError, match="header.stamp is the same in every message.*--time-base record"):
        read(path)
    assert read(path, time=TimeOptions(base="record")).attrs["fs"] == pytest.approx(200.0)


def test_lost_messages_are_gaps(samples, tmp_path):
    t_ns, gyro, acc = samples
    keep = np.r_[0:1000, 1005:N]
    path = write_bag(tmp_path / "lost", "mcap", t_ns[keep], gyro[keep], acc[keep])
    with pytest.raises(GapError, match=r"5 sample\(s\) missing before t = 5.025 s \(sample 1000\).*--on-gap"):
        read(path)
    df = read(path, time=TimeOptions(on_gap="segments"))
    assert df.attrs["segments"] == ((0, 1000), (1000, N - 5))
    with pytest.raises(GapError, match=r"or --ignore-time --fs 200 to take the samples as evenly spaced"):
        read(path)
    even = read(path, fs=200.0, time=TimeOptions(ignore=True))  # the suggestion works on a bag
    assert len(even) == N - 5 and even.attrs["fs"] == 200.0 and even.attrs["timeline"].gaps == ()


def test_bag_stamps_are_ns_without_a_time_unit_flag(samples, bags, tmp_path):
    from _stamps import sample_times, usb_packets

    _, gyro, acc = samples
    late = usb_packets(sample_times(N, FS), np.random.default_rng(6))  # bursty host stamps: a jitter statement
    warnings = read(write_bag(tmp_path / "jitter", "mcap", T0_NS + np.round(late * 1e9).astype(np.int64), gyro,
                              acc)).attrs["warnings"]
    assert any(w.startswith("time stamps (ns, ROS time): a line at 200") for w in warnings), warnings
    assert not [w for w in warnings if "--time-unit" in w]
    with pytest.raises(ValueError, match=r"sampling frequency unknown .*pass --fs in Hz or use the time column "
                                         r"\(drop --ignore-time\)"):
        read(bags["ros1"], time=TimeOptions(ignore=True))


def test_bag_flags_that_do_not_apply(bags):
    with pytest.raises(ValueError, match="--time-unit and --time-column do not apply to bags"):
        read_bag(bags["ros1"], time=TimeOptions(unit="ms"))
    with pytest.raises(ValueError, match="--columns does not apply to bags"):
        read(bags["ros1"], columns=["ax"])
    df = read(bags["mcap"], progress=True)
    assert len(df) == N


def test_unreadable_bags_name_the_file_in_plain_words(bags, tmp_path):
    garbage = tmp_path / "x.bag"
    garbage.write_bytes(b"garbage" * 100)
    with pytest.raises(ValueError) as err:
        read(garbage)
    assert str(err.value) == f"{garbage}: not a readable ROS 1 bag (File magic is invalid)"
    mcap = next(bags["mcap"].glob("*.mcap"))
    for source, name, kind, repair in ((bags["ros1"], "cut.bag", "ROS 1 bag", "`rosbag reindex`"),
                                       (mcap, "cut.mcap", "ROS 2 mcap file", "`mcap recover`")):
        cut = tmp_path / name
        cut.write_bytes(source.read_bytes()[: source.stat().st_size * 2 // 3])
        with pytest.raises(ValueError) as err:
            read(cut)
        msg = str(err.value)
        assert msg.startswith(f"{cut}: not a readable {kind} (") and "may be incomplete (recording interrupted?)" in msg
        assert repair in msg and "',)" not in msg
    folder = tmp_path / "nometa"
    folder.mkdir()
    db3 = next(bags["sqlite3"].glob("*.db3"))
    (folder / db3.name).write_bytes(db3.read_bytes())
    with pytest.raises(ValueError) as err:
        read(folder)
    assert str(err.value) == (f"{folder}/: a ROS 2 bag folder needs metadata.yaml; pass the .db3 or .mcap file "
                              f"inside it instead ({folder / db3.name})")
    assert len(read(folder / db3.name)) == N


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
def test_messages_recorded_out_of_stamp_order_are_read_in_stamp_order(samples, tmp_path, kind):
    t_ns, gyro, acc = samples
    rng = np.random.default_rng(21)
    record = t_ns + 1_000_000 + np.abs(rng.normal(0.0, 3e6, size=N)).astype(np.int64)  # the recorder's delay
    recorded = np.argsort(record, kind="stable")  # the bag's order
    n_late = int(np.count_nonzero(np.diff(t_ns[recorded]) < 0))
    assert n_late > 0
    path = write_bag(tmp_path / ("late.bag" if kind == "ros1" else "late"), kind, t_ns, gyro, acc, record_ns=record)
    df = read(path)
    np.testing.assert_array_equal(df[["ax", "ay", "az"]].to_numpy(), acc)
    assert df.attrs["timeline"].n_backwards == 0 and df.attrs["timeline"].evenly_spaced
    assert f"{n_late} message(s) recorded out of header-stamp order were put in stamp order" in df.attrs["warnings"]
    rec = read(path, time=TimeOptions(base="record"))
    np.testing.assert_array_equal(rec[["ax", "ay", "az"]].to_numpy(), acc[recorded])
    assert not any("stamp order" in w for w in rec.attrs["warnings"])


def test_header_stamps_stepping_back_or_repeated_are_still_reported(samples, tmp_path):
    t_ns, gyro, acc = samples
    header = t_ns.copy()
    header[1500:] -= 500_000_000  # the driver's clock set back by 0.5 s: 100 messages behind, not the recorder
    header[[100, 101]] = header[[101, 100]]  # and one pair the recorder swapped
    header[2000] = header[1999]
    path = write_bag(tmp_path / "back.bag", "ros1", header, gyro, acc, record_ns=t_ns + 1_000_000)
    with pytest.raises(GapError, match=r"before t = 7 s \(sample 1500\) \(repeated rows or a clock set back\)"):
        read(path)
    df = read(path, time=TimeOptions(on_gap="segments"))
    assert "1 message(s) recorded out of header-stamp order were put in stamp order" in df.attrs["warnings"]
    assert df.attrs["timeline"].n_duplicates == 1
    np.testing.assert_array_equal(df["ax"].to_numpy()[[100, 101]], acc[[101, 100], 0])
