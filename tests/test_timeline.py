"""imuavar.timeline: the rate is the slope of a line through the stamps; gaps are steps of that line.

Stamps are simulated as loggers write them (tests/_stamps.py): an evenly sampled sensor, stamped late by a
USB/serial host in bursts, by a coarse clock, with jitter. Real gaps are slots dropped before stamping.
"""

from __future__ import annotations

import numpy as np
import pytest

from _stamps import PATTERNS, rounded, sample_times, serial_queue, usb_packets
from imuavar import _envelope, timeline
from imuavar.timeline import GapError, TimeOptions, analyze, infer_unit, regularize


def _expected(drops):
    """(index of the first sample after each gap, missing count)."""
    return [(at - sum(m for a, m in drops if a < at), m) for at, m in drops]


def _line_bound(stamps, true_times):
    """Any line within the band of the stamps' delays misses the true slope by at most 2 D / S (relative)."""
    delay = stamps - true_times
    return 2 * (delay.max() - delay.min()) / (true_times[-1] - true_times[0])


def test_bursty_mpu6050_log_is_analysed_at_its_true_rate():
    # The log: a static MPU-6050 over USB at 99.37 Hz overall, intervals median 2.09 ms, mean
    # 10.06 ms, max ~250 ms, no sample missing. The median interval says 479 Hz; the line says 99.37.
    fs = 99.37
    true = sample_times(45_000, fs)
    t = usb_packets(true, np.random.default_rng(1))
    dt = np.diff(t)
    assert np.median(dt) == pytest.approx(2.09e-3, rel=0.05) and dt.mean() == pytest.approx(10.06e-3, rel=1e-3)
    assert dt.max() > 0.2
    tl = analyze(t, unit="s")
    assert tl.gaps == () and tl.segments == ((0, 45_000),)
    assert abs(tl.fs / fs - 1) <= _line_bound(t, true)
    assert not tl.evenly_spaced and tl.jitter_max_s > 0.1
    statement = tl.jitter_statement()
    assert f"a line at {tl.fs:.6g} Hz" in statement and "median 2.09 ms" in statement and "bursts" in statement
    assert any("deviation from the line" in line for line in tl.describe())


@pytest.mark.parametrize("pattern", sorted(PATTERNS))
@pytest.mark.parametrize("fs", [99.37, 200.0])
def test_bursts_are_not_gaps_and_real_gaps_are_found(pattern, fs):
    make = PATTERNS[pattern]
    true = sample_times(45_000, fs)
    t = make(true, np.random.default_rng(3))
    tl = analyze(t, unit="s")
    assert tl.gaps == ()
    assert abs(tl.fs / fs - 1) <= _line_bound(t, true)
    drops = [(5000, 3), (12000, 1), (30000, 40), (44000, 2)]
    gapped = analyze(make(sample_times(45_000, fs, drops), np.random.default_rng(3)), unit="s")
    found = [(g.index, g.missing) for g in gapped.gaps]
    assert [m for _, m in found] == [m for _, m in drops]
    # In a burst a gap can sit anywhere within the envelope window; elsewhere it is exact.
    for (index, _), (want, _) in zip(found, _expected(drops)):
        assert abs(index - want) <= gapped.window
    assert gapped.n_missing == 46


@pytest.mark.parametrize("missing", [1, 2, 3, 7])
def test_clean_stamps_give_exact_gap_place_and_count(missing):
    t = np.delete(np.arange(2000) / 250.0, range(700, 700 + missing)) + 1e-6 * np.sin(np.arange(2000 - missing))
    tl = analyze(t, unit="s", first_line=2)
    assert [(g.index, g.missing, g.line) for g in tl.gaps] == [(700, missing, 702)]
    # the window is four longest pauses, the 99.9th percentile of the intervals: a period (two, rounded up
    # with the wiggle), not the gap's interval of missing + 1 periods
    assert tl.window <= 8
    assert tl.gaps[0].time_s == pytest.approx((700 + missing) / 250.0, abs=1e-5)
    assert tl.segments == ((0, 700), (700, 2000 - missing))
    assert tl.fs == pytest.approx(250.0, rel=1e-7)


def test_jitter_of_almost_half_a_period_is_not_a_gap():
    rng = np.random.default_rng(5)
    t = np.arange(20_000) / 100.0 + rng.uniform(-0.0045, 0.0045, size=20_000)
    tl = analyze(t, unit="s")
    assert tl.gaps == () and tl.evenly_spaced and tl.n_backwards == 0


def test_repeated_rows_are_a_step_back():
    t = np.arange(3000) / 100.0
    t = np.insert(t, 1500, t[1499:1501])  # two rows written twice
    tl = analyze(t, unit="s")
    assert [(g.index, g.missing) for g in tl.gaps] == [(1500, -2)]  # from the first repeated row on
    assert "more than the time allows" in tl.gaps[0].describe()
    # a step back cuts the record like a gap: no difference may straddle the repeated rows
    assert tl.segments == ((0, 1500), (1500, 3002))
    values, slots, segments, inserted = regularize({"x": np.zeros(3002)}, tl, TimeOptions(on_gap="segments"))
    assert segments == ((0, 1500), (1500, 3002)) and inserted == 0
    assert slots[1499] == 1499 and slots[1500] == 1498  # the repeated rows sit two periods back on the line


def test_duplicates_and_backward_stamps_are_counted():
    true = sample_times(5000, 1000.0)
    t = rounded(true, None, 0.002)  # a 1 kHz sensor on a 2 ms clock: pairs share a stamp
    tl = analyze(t, unit="s", first_line=2)
    assert tl.gaps == () and tl.n_duplicates >= 2400 and abs(tl.fs / 1000.0 - 1) <= _line_bound(t, true)
    swapped = np.arange(1000) / 100.0
    swapped[[400, 401]] = swapped[[401, 400]]
    tl = analyze(swapped, unit="s", first_line=2)
    assert (tl.n_backwards, tl.first_backward, tl.gaps) == (1, 401, ())
    assert "1 time stamp(s) going backwards, the first at sample 401, line 403" in tl.describe()


@pytest.mark.parametrize("unit, factor, fs", [("s", 1.0, 100.0), ("ms", 1e3, 100.0), ("us", 1e6, 400.0),
                                               ("ns", 1e9, 200.0), ("ms", 1e3, 1000.0), ("s", 1.0, 20.0)])
def test_time_unit_inferred_from_spacing(unit, factor, fs):
    stamps = np.arange(3000) / fs * factor
    tl = analyze(stamps, name="time")
    assert tl.unit == unit and tl.fs == pytest.approx(fs, rel=1e-9)
    assert "spacing" in tl.unit_source


def test_time_unit_from_epoch_magnitude_and_from_names():
    epoch_ns = np.int64(1_700_000_000_000_000_000) + np.arange(1000, dtype=np.int64) * 5_000_000
    tl = analyze(epoch_ns)
    assert tl.unit == "ns" and "epoch" in tl.unit_source and tl.fs == pytest.approx(200.0, rel=1e-12)
    assert infer_unit(np.arange(10.0), "time_ms")[0] == "ms"
    assert infer_unit(np.arange(10.0), "Timestamp [us]")[0] == "us"
    assert infer_unit(np.arange(10.0), "%time")[0] == "ns"
    assert infer_unit(np.arange(10.0), "sec")[0] == "s"
    unit, why = infer_unit(np.arange(10.0), "timestamp")  # 1 apart: 1 kHz in ms (core band) or 1 Hz in s
    assert unit == "ms" and "1 Hz in s would also be possible: --time-unit sets it" in why
    # 0.5 units apart: 2 Hz in s or 2 kHz in ms; the core band picks ms and says --time-unit decides.
    unit, why = infer_unit(np.arange(0, 100, 0.5), "time")
    assert unit == "ms" and "--time-unit" in why
    assert analyze(np.arange(0, 100, 0.5), unit="s").fs == pytest.approx(2.0)


def test_given_fs_close_to_the_line_is_used_far_is_an_error():
    t = np.arange(5000) / 99.37
    tl = analyze(t, unit="s", fs=100.0)
    assert tl.fs == 100.0 and tl.fs_source == "--fs" and tl.fs_line == pytest.approx(99.37)
    assert any("--fs 100 Hz used, but the time stamps advance at 99.37 Hz" in n for n in tl.notes)
    with pytest.raises(ValueError, match=r"--fs 1000 Hz contradicts the time stamps.*--time-unit.*--ignore-time"):
        analyze(t, unit="s", fs=1000.0)


def test_stamps_that_never_advance_or_are_not_finite():
    with pytest.raises(ValueError, match="do not advance.*--ignore-time"):
        analyze(np.zeros(100))
    bad = np.arange(10.0)
    bad[4] = np.nan
    with pytest.raises(ValueError, match="sample 4 is not a finite number"):
        analyze(bad)


def _gapped():
    t = np.delete(np.arange(600) / 100.0, [200, 201, 400])
    values = {"gz": np.delete(np.arange(600.0), [200, 201, 400])}
    return analyze(t, unit="s", first_line=2), values


def test_gap_error_names_place_and_flags():
    tl, values = _gapped()
    with pytest.raises(GapError) as err:
        regularize(values, tl, TimeOptions(), source="log.csv")
    msg = str(err.value)
    assert msg.startswith("log.csv: 2 gap(s) in the time stamps (3 sample(s) missing at 100 Hz)")
    assert "2 sample(s) missing before t = 2.02 s (sample 200, line 202)" in msg
    for flag in ("--on-gap segments", "--on-gap interpolate --max-gap N", "--ignore-time"):
        assert flag in msg
    assert "=" not in msg.replace("t = ", "")  # no Python keywords


def test_segments_keep_the_samples_and_interpolate_fills_linearly():
    tl, values = _gapped()
    out, slots, segments, inserted = regularize(values, tl, TimeOptions(on_gap="segments"))
    assert out is values and inserted == 0 and segments == ((0, 200), (200, 398), (398, 597))
    np.testing.assert_array_equal(slots, np.delete(np.arange(600.0), [200, 201, 400]))
    out, slots, segments, inserted = regularize(values, tl, TimeOptions(on_gap="interpolate", max_gap=2))
    np.testing.assert_allclose(out["gz"], np.arange(600.0), rtol=0, atol=1e-12)  # a ramp is filled exactly
    assert inserted == 3 and segments == ((0, 600),)
    with pytest.raises(GapError, match="more than --max-gap 1; raise --max-gap or use --on-gap segments"):
        regularize(values, tl, TimeOptions(on_gap="interpolate", max_gap=1))


def test_interpolate_refuses_a_step_back():
    t = np.insert(np.arange(1000) / 100.0, 500, 4.995)
    tl = analyze(t, unit="s")
    with pytest.raises(GapError, match="cannot fill a step back.*--on-gap segments"):
        regularize({"gz": np.zeros(1001)}, tl, TimeOptions(on_gap="interpolate", max_gap=5))


@pytest.mark.parametrize("kwargs, message", [
    (dict(on_gap="skip"), "--on-gap must be one of error, segments, interpolate"),
    (dict(unit="min"), "--time-unit must be one of s, ms, us, ns"),
    (dict(on_gap="interpolate"), "--on-gap interpolate needs --max-gap N"),
    (dict(on_gap="interpolate", max_gap=0), "--max-gap must be a positive whole number"),
    (dict(on_gap="interpolate", max_gap=2.5), "--max-gap must be a positive whole number"),
    (dict(max_gap=3), r"^--max-gap 3 applies to --on-gap interpolate only \(--on-gap error would ignore it\): add "
                      r"--on-gap interpolate, or drop --max-gap$"),
    (dict(on_gap="segments", max_gap=3), r"--max-gap 3 applies to --on-gap interpolate only \(--on-gap segments"),
    (dict(base="arrival"), "--time-base must be one of header, record"),
    (dict(ignore=True, column="t"), "--ignore-time contradicts --time-column"),
])
def test_options_name_their_flags(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TimeOptions(**kwargs)


def test_offset_and_unit_do_not_change_the_analysis():
    t = usb_packets(sample_times(20_000, 99.37, [(9000, 5)]), np.random.default_rng(8))
    base = analyze(t, unit="s")
    shifted = analyze(t + 1.7e9, unit="s")
    in_ms = analyze(t * 1e3, unit="ms")
    for other in (shifted, in_ms):
        assert [(g.index, g.missing) for g in other.gaps] == [(g.index, g.missing) for g in base.gaps]
        assert other.fs == pytest.approx(base.fs, rel=1e-6)
    assert [(g.index, g.missing) for g in base.gaps][0][1] == 5


def test_to_dict_is_plain():
    import json

    tl, _ = _gapped()
    d = json.loads(json.dumps(tl.to_dict()))
    assert d["gaps"][0]["missing"] == 2 and d["segments"][0] == [0, 200] and d["unit"] == "s"


def test_given_rate_has_no_stamps():
    tl = timeline.given_rate(100.0, "header line 'Fs'", 500)
    assert not tl.has_stamps and tl.segments == ((0, 500),)
    assert "no time stamps used" in tl.jitter_statement()


@pytest.mark.parametrize("delay, even", [(0.3, True), (0.7, False)])
def test_evenly_spaced_means_every_stamp_within_half_a_period_of_the_line(delay, even):
    # half a period is where a stamp could belong to the next slot: beyond it the stamps are host stamps
    # that jitter, and the console says so with the deviation in periods
    fs = 100.0
    t = np.arange(4000) / fs
    t[[1000, 2500]] += delay / fs
    tl = analyze(t, unit="s")
    assert tl.gaps == ()
    assert tl.jitter_max_s * fs == pytest.approx(delay, abs=1e-3)  # the line moves by ~delay / n periods
    assert tl.evenly_spaced is even
    assert any("host stamps that jitter" in line for line in tl.describe()) is not even


def test_given_rate_fields_and_to_dict_in_full():
    import json

    tl = timeline.given_rate(100.0, "header line 'Fs'", 500, notes=("a note",))
    assert (tl.fs, tl.fs_source, tl.n_samples, tl.duration_s, tl.segments, tl.notes) == (
        100.0, "header line 'Fs'", 500, 4.99, ((0, 500),), ("a note",))
    assert type(tl.fs) is float and type(tl.n_samples) is int
    assert tl.describe() == ["a note"]
    assert tl.jitter_statement() == "no time stamps used: samples taken as evenly spaced at 100 Hz (header line 'Fs')"
    gapped, _ = _gapped()
    d = json.loads(json.dumps(gapped.to_dict()))
    assert d["gaps"] == [{"index": 200, "time_s": pytest.approx(2.02), "line": 202, "missing": 2},
                         {"index": 398, "time_s": pytest.approx(4.01), "line": 400, "missing": 1}]
    assert d["segments"] == [[0, 200], [200, 398], [398, 597]] and d["notes"] == []
    assert (d["fs"], d["n_samples"], d["first_line"], d["unit"]) == (pytest.approx(100.0), 597, 2, "s")


def test_gap_and_step_back_describe_themselves():
    gap = timeline.Gap(index=1234, time_s=12.3, line=1236, missing=3)
    assert gap.where() == "t = 12.3 s (sample 1234, line 1236)"
    assert gap.describe() == "3 sample(s) missing before t = 12.3 s (sample 1234, line 1236)"
    back = timeline.Gap(index=7, time_s=0.07, line=None, missing=-2)
    assert back.describe() == ("2 sample(s) more than the time allows before t = 0.07 s (sample 7) (repeated rows "
                               "or a clock set back)")


def test_regularize_messages_in_full_and_the_error_keeps_the_timeline():
    tl, values = _gapped()
    with pytest.raises(GapError) as err:
        regularize(values, tl, TimeOptions())
    assert err.value.timeline is tl
    assert str(err.value).startswith("2 gap(s) in the time stamps")  # no "source: " without a source
    with pytest.raises(GapError) as err:
        regularize(values, tl, TimeOptions(on_gap="interpolate", max_gap=1), source="log.csv")
    assert str(err.value) == ("log.csv: the largest gap, 2 sample(s) missing before t = 2.02 s (sample 200, "
                              "line 202), is more than --max-gap 1; raise --max-gap or use --on-gap segments")
    assert err.value.timeline is tl
    t = np.insert(np.arange(1000) / 100.0, 500, 4.995)
    back = analyze(t, unit="s")
    with pytest.raises(GapError) as err:
        regularize({"gz": np.zeros(1001)}, back, TimeOptions(on_gap="interpolate", max_gap=5), source="b.csv")
    assert str(err.value) == f"b.csv: --on-gap interpolate cannot fill a step back: {back.gaps[0].describe()}; " \
                             f"use --on-gap segments"
    assert err.value.timeline is back
    # gap-free: the columns back as they are, slots 0..n-1, one segment
    clean = analyze(np.arange(300) / 100.0, unit="s")
    out, slots, segments, inserted = regularize({"gz": np.ones(300)}, clean, TimeOptions())
    np.testing.assert_array_equal(slots, np.arange(300.0))
    assert segments == ((0, 300),) and inserted == 0 and slots.dtype == np.float64


@pytest.mark.parametrize("n", [10, (1 << 20) + 5])
def test_slots_are_written_into_a_given_buffer(n):
    # the slots of a gap-free log fill the buffer (a time column no longer needed), block by block
    tl = timeline.given_rate(100.0, "--fs", n)
    buffer = np.full(n, -1.0)
    _, slots, _, _ = regularize({"gz": np.zeros(n)}, tl, TimeOptions(), out=buffer)
    assert slots is buffer
    np.testing.assert_array_equal(slots, np.arange(n, dtype=np.float64))
    wrong = np.full(n + 1, -1.0)  # a buffer of another length is not used
    _, slots, _, _ = regularize({"gz": np.zeros(n)}, tl, TimeOptions(), out=wrong)
    assert slots is not wrong and np.array_equal(slots, np.arange(n, dtype=np.float64))


@pytest.mark.parametrize("stamps, period, expected", [
    (np.arange(0, 1000, 10.0), None, ("ms", "inferred from the spacing (100 Hz)")),
    (np.arange(0, 100, 1.0), None,
     ("ms", "inferred from the spacing (1000 Hz); 1 Hz in s would also be possible: --time-unit sets it")),
    (np.arange(10) * 1e5, 1e5,
     ("us", "inferred from the spacing (10 Hz); 1e+04 Hz in ns would also be possible: --time-unit sets it")),
    (np.zeros(10) + 5, 0.0, ("s", "assumed (the stamps do not advance)")),
    (1.7e9 + np.arange(5) * 0.01, None, ("s", "inferred: epoch time stamps")),
    (np.array([946_684_800.0, 946_684_801.0]), None, ("s", "inferred: epoch time stamps")),  # 2000-01-01
    (np.array([4_102_444_800.0, 4_102_444_801.0]), None, ("s", "inferred: epoch time stamps")),  # 2100-01-01
    # the core band's edges are inside it: 2000 Hz in ms is core (2 Hz in s only wide)
    (np.arange(0, 100, 0.5), 0.5,
     ("ms", "inferred from the spacing (2000 Hz); 2 Hz in s would also be possible: --time-unit sets it")),
    (np.arange(0, 100, 2 / 3), 2 / 3,
     ("ms", "inferred from the spacing (1500 Hz); 1.5 Hz in s would also be possible: --time-unit sets it")),
    # no unit in the core band: the wide band's last (fastest) unit, both named
    (np.arange(10) * 0.2, 0.2, ("ms", "inferred from the spacing (5 Hz in s, 5000 Hz in ms; --time-unit sets it)")),
    (np.arange(10) * 2e-4, 2e-4, ("s", "inferred from the spacing (5000 Hz in s; --time-unit sets it)")),
    (np.arange(10) * 1e-5, 1e-5, ("s", "assumed: no unit gives an IMU rate (1e+05 per unit); --time-unit sets it")),
])
def test_infer_unit_says_how_in_full(stamps, period, expected):
    assert infer_unit(stamps, period=period) == expected


def test_many_gaps_are_listed_five_then_counted():
    t = np.delete(np.arange(3000) / 100.0, [100, 300, 500, 700, 900, 1100, 1300])
    lines = analyze(t, unit="s").describe()
    assert lines == ["7 gap(s) in the time stamps, 7 sample(s) missing: "
                     "1 sample(s) missing before t = 1.01 s (sample 100); "
                     "1 sample(s) missing before t = 3.01 s (sample 299); "
                     "1 sample(s) missing before t = 5.01 s (sample 498); "
                     "1 sample(s) missing before t = 7.01 s (sample 697); "
                     "1 sample(s) missing before t = 9.01 s (sample 896) (and 2 more)"]


def _stamps_with_a_step(n, at, shift, burst=(), fs=100.0):
    """Stamps on a line at `fs` whose line moves `shift` periods later (samples missing; earlier for rows
    repeated) from sample `at` on; from `at`, the deviations `burst` (periods from the old line) replace them."""
    k = np.arange(n, dtype=float)
    z = np.where(k >= at, float(shift), 0.0) + 1e-3 * np.sin(k)
    z[at: at + len(burst)] = burst
    return (k + z) / fs


# A burst hides where between the last stamp on the old line and the first on the new one the step is; the
# step is placed at the largest interval of that stretch (a rise) or the most negative (a fall), its size
# exact. Rise: 3 missing after sample 1504; 1505 is 0.6 periods late, 1506 six, then the burst is released
# (largest interval 1505 -> 1506, not the first of the stretch). Fall: 2 rows repeated from 1501 on, the first
# three late by 0.9 to 1.8 periods (the most negative interval 1503 -> 1504, the last of the stretch).
# With `late`, one stamp near the stretch is that many periods late (an outlier, whose return to the line is a
# larger interval than the step's but outside the stretch).
@pytest.mark.parametrize("at, shift, burst, late, expected", [
    (1505, 3, [3.6, 9.0, 8.1, 7.2, 6.3, 5.4, 4.5, 3.6], {}, (1506, 3)),
    (1505, 3, [3.6, 9.0, 8.1, 7.2, 6.3, 5.4, 4.5, 3.6], {1515: 4.0}, (1506, 3)),
    (1501, -2, [0.9, 1.8, 0.7, -1.6], {}, (1504, -2)),
    (1501, -2, [0.9, 1.8, 0.7, -1.6], {1498: 3.0}, (1504, -2)),
    (1501, -2, [0.9, 3.8, 2.9, 2.0, 1.1, -1.6], {}, (1506, -2)),
])
def test_a_step_hidden_in_a_burst_is_placed_at_the_stretch_largest_interval(at, shift, burst, late, expected):
    t = _stamps_with_a_step(3000, at, shift, burst)
    for k, periods in late.items():
        t[k] += periods / 100.0
    tl = analyze(t, unit="s")
    assert [(g.index, g.missing) for g in tl.gaps] == [expected]
    index = expected[0]
    assert tl.segments == ((0, index), (index, 3000))


@pytest.mark.parametrize("at, shift", [(1, 3), (2, 3), (2999, -2), (2998, -2)])
def test_a_step_at_either_end_of_the_record_is_placed_exactly(at, shift):
    # a gap after the first sample or rows repeated at the last ones (the other two cases are a burst's delay
    # to the envelope: a late last stamp, early first stamps)
    tl = analyze(_stamps_with_a_step(3000, at, shift), unit="s")
    assert [(g.index, g.missing) for g in tl.gaps] == [(at, shift)]
    assert tl.segments == ((0, at), (at, 3000))
    # every stamp, also one alone in its segment, lies on the stepped line to its 1e-3-period wiggle
    assert tl.jitter_max_s * 100.0 < 2e-3


def test_options_messages_in_full_and_the_combinations_they_allow():
    with pytest.raises(ValueError) as err:
        TimeOptions(on_gap="interpolate")
    assert str(err.value) == "--on-gap interpolate needs --max-gap N (the largest gap to fill, in samples)"
    with pytest.raises(ValueError) as err:
        TimeOptions(ignore=True, unit="ms")
    assert str(err.value) == "--ignore-time contradicts --time-column/--time-unit"
    # only --ignore-time together with a time column or unit contradicts itself
    assert TimeOptions(column="t", unit="ms").unit == "ms" and TimeOptions(ignore=True).ignore


def test_to_dict_has_every_field_and_survives_json_unchanged():
    import json
    from dataclasses import fields

    tl, _ = _gapped()
    d = tl.to_dict()
    assert set(d) == {f.name for f in fields(timeline.Timeline)}
    assert json.loads(json.dumps(d)) == d  # plain lists and dicts only: JSON gives back the same
    assert tl.unit_doubts == () and analyze(np.arange(9) * 10.0, unit="us").to_dict()["unit_doubts"] == [
        "--time-unit us gives 1e+05 Hz, not the rate of an IMU log (1-10000 Hz); read as ms (inferred from the "
        "spacing (100 Hz)) the stamps give 100 Hz: pass --time-unit ms if that is their unit (--time-unit us is "
        "used, as given)"]


def test_jitter_statement_gives_the_intervals_and_deviations_in_ms_and_the_largest_in_periods():
    tl = timeline.Timeline(fs=100.0, fs_source="the line", fs_line=100.0, unit="s", unit_source="given",
                           n_samples=10, interval_median_s=1.234e-3, interval_mean_s=10.06e-3, interval_max_s=0.25,
                           jitter_median_s=2.5e-3, jitter_p99_s=87.5e-3, jitter_max_s=0.123)
    assert tl.jitter_statement() == (
        "time stamps (s, given): a line at 100 Hz; intervals median 1.23 ms, mean 10.1 ms, max 250 ms; deviation "
        "from the line median 2.5 ms, p99 87.5 ms, max 123 ms (12.3 periods: host stamps that jitter or come in "
        "bursts; the rate is the line's slope, not the median interval)")


def test_duplicates_are_described_with_their_count_and_first_place():
    # a 1 kHz sensor stamped by a 2 ms clock: intervals 1 -> 2, 3 -> 4, ... have zero length (none goes back)
    t = np.floor((np.arange(1000) + 1) / 2) * 0.002
    for first_line, place in ((None, "sample 2"), (2, "sample 2, line 4")):
        tl = analyze(t, unit="s", first_line=first_line)
        assert (tl.n_duplicates, tl.first_duplicate, tl.gaps) == (499, 2, ())
        assert (tl.n_backwards, tl.first_backward) == (0, None)
        assert f"499 duplicate time stamp(s), the first at {place}" in tl.describe()
    clean = analyze(np.arange(100) / 100.0, unit="s")
    assert (clean.n_duplicates, clean.first_duplicate, clean.n_backwards, clean.first_backward) == (0, None, 0, None)


def test_five_gaps_are_all_listed_without_a_count_of_more():
    t = np.delete(np.arange(3000) / 100.0, [100, 300, 500, 700, 900])
    assert analyze(t, unit="s").describe() == ["5 gap(s) in the time stamps, 5 sample(s) missing: "
                                               "1 sample(s) missing before t = 1.01 s (sample 100); "
                                               "1 sample(s) missing before t = 3.01 s (sample 299); "
                                               "1 sample(s) missing before t = 5.01 s (sample 498); "
                                               "1 sample(s) missing before t = 7.01 s (sample 697); "
                                               "1 sample(s) missing before t = 9.01 s (sample 896)"]


def test_slots_of_a_gapped_log_fill_the_given_buffer_and_the_filled_grid_is_float64():
    tl, values = _gapped()
    buffer = np.full(597, -1.0)
    _, slots, _, _ = regularize(values, tl, TimeOptions(on_gap="segments"), out=buffer)
    assert slots is buffer
    np.testing.assert_array_equal(slots, np.delete(np.arange(600.0), [200, 201, 400]))
    _, grid, _, _ = regularize(values, tl, TimeOptions(on_gap="interpolate", max_gap=2))
    assert grid.dtype == np.float64
    np.testing.assert_array_equal(grid, np.arange(600.0))


@pytest.mark.parametrize("width", [1, 2, 3, 4, 7])
def test_envelope_jumps_are_the_future_window_minimum_less_the_past_one(width):
    # the definition, window by window: for the interval k -> k+1, min z[k+1 : k+1+W] - min z[k+1-W : k+1], each
    # window moved inside the record where it would run past an end
    z = np.random.default_rng(width).normal(size=23).astype(np.float32) * 3
    n = z.size
    np.testing.assert_array_equal(_envelope._window_minima(z, width),
                                  [z[j: j + width].min() for j in range(n - width + 1)])
    future = [z[min(k + 1, n - width): min(k + 1, n - width) + width].min() for k in range(n - 1)]
    past = [z[max(k + 1 - width, 0): max(k + 1 - width, 0) + width].min() for k in range(n - 1)]
    np.testing.assert_allclose(_envelope._envelope_jumps(z, width), np.subtract(future, past), rtol=0, atol=1e-6)


def test_deviations_are_periods_from_the_line_in_every_block():
    t = np.sort(np.random.default_rng(2).uniform(0, 1, size=50)) * 50 / 99.37
    expected = t * 99.37 - np.arange(50)
    for block in (7, 50, 1 << 20):
        np.testing.assert_allclose(_envelope.deviations(t, 1 / 99.37, block=block), expected, rtol=0, atol=1e-5)


@pytest.mark.parametrize("steps, width, expected", [
    ({100: 2, 110: 3}, 10, {100: 2, 110: 3}),   # `width` apart: two gaps
    ({100: 2, 109: 3}, 10, {109: 5}),           # closer: one, at the larger
    ({100: 3, 109: 2}, 10, {100: 5}),
    ({100: 1, 103: 1}, 10, {103: 2}),           # equal sizes: at the later
    ({100: 2, 104: -2}, 10, {}),                 # a rise and a fall of the same size cancel
    ({100: 2, 104: -1}, 10, {100: 2, 104: -1}),  # of different sizes they do not (neither merge)
    ({100: -1, 104: -2}, 10, {104: -3}),         # steps back merge like gaps
    ({100: 2, 109: 3, 300: 1}, 10, {109: 5, 300: 1}),
])
def test_consolidate_merges_steps_closer_than_the_window(steps, width, expected):
    assert _envelope._consolidate(steps, width) == expected


def test_more_gaps_than_one_round_corrects_one_by_one_are_all_exact():
    # 20 gaps of 1 to 4 samples on clean stamps, all found in the first round
    drops = [(300 * (i + 1), 1 + i % 4) for i in range(20)]
    t = sample_times(7000, 100.0, drops) + 1e-6 * np.sin(np.arange(7000))
    tl = analyze(t, unit="s")
    assert [(g.index, g.missing) for g in tl.gaps] == _expected(drops)
    assert tl.fs == pytest.approx(100.0, rel=1e-7)


def _segment_lstsq(t, steps):
    """The common slope and each segment's residuals, by least squares on a design matrix: one column of slots,
    one intercept column per segment (the reference for `line_fit`)."""
    n = t.size
    cuts = _envelope.segments(n, steps)
    slot = np.arange(n) + np.cumsum([steps.get(k - 1, 0) for k in range(n)])
    design = np.zeros((n, 1 + len(cuts)))
    design[:, 0] = slot
    for j, (a, b) in enumerate(cuts):
        design[a:b, 1 + j] = 1.0
    coef = np.linalg.lstsq(design, t, rcond=None)[0]
    return coef[0], t - design @ coef


def test_line_fit_is_the_least_squares_common_slope_with_one_intercept_per_segment():
    rng = np.random.default_rng(4)
    steps = {9: 3, 11: -1, 30: 2}  # segments of 10, 2, 19 and 9 samples
    t = (np.arange(40) + np.cumsum([steps.get(k - 1, 0) for k in range(40)])) / 100.0 + rng.normal(0, 1e-3, 40)
    slope, resid = _envelope.line_fit(t, steps, residuals=True)
    want_slope, want_resid = _segment_lstsq(t, steps)
    assert slope == pytest.approx(want_slope, rel=1e-12)
    np.testing.assert_allclose(resid, want_resid, rtol=0, atol=1e-12)
    assert _envelope.line_fit(t, steps) == (slope, None)
    # two segments of two samples (a sum of squares of 1/2 + 1/2)
    t4 = np.array([0.0, 0.0101, 0.0399, 0.05])
    assert _envelope.line_fit(t4, {1: 2})[0] == pytest.approx(_segment_lstsq(t4, {1: 2})[0], rel=1e-12)
    with pytest.raises(ValueError) as err:
        _envelope.line_fit(np.array([0.0, 0.02, 0.05]), {0: 1, 1: 1})
    assert str(err.value) == "no two consecutive time stamps between gaps to fit a rate to"


def test_line_fit_sums_over_every_block_of_a_long_segment():
    n = (1 << 20) + 5000
    steps = {1000: 3}  # the second segment is longer than a block
    slots = np.arange(n, dtype=np.float64)
    slots[1001:] += 3
    t = slots / 200.0 + 1e-4 * np.sin(slots)
    slope, resid = _envelope.line_fit(t, steps, residuals=True)
    assert slope == pytest.approx(1 / 200.0, rel=1e-9)
    assert np.abs(resid).max() == pytest.approx(1e-4, rel=1e-3)


def test_two_stamps_are_enough_and_fewer_or_a_table_are_refused():
    tl = analyze(np.array([5.0, 5.01]), unit="s")
    assert tl.fs == pytest.approx(100.0) and tl.interval_median_s == pytest.approx(0.01) and tl.gaps == ()
    for bad, count in ((np.array([5.0]), 1), (np.arange(4.0).reshape(2, 2), 4)):
        with pytest.raises(ValueError) as err:
            analyze(bad, unit="s")
        assert str(err.value) == f"need at least two time stamps, got {count}"


def test_stamps_are_not_overwritten_unless_allowed():
    t = np.arange(10, 2010) / 100.0
    kept = t.copy()
    analyze(t, unit="s")
    np.testing.assert_array_equal(t, kept)
    reused = analyze(t, unit="s", overwrite=True)  # may reuse the column: s from the first stamp
    np.testing.assert_allclose(t, kept - kept[0], rtol=0, atol=1e-12)
    assert reused == analyze(kept, unit="s")
    epoch_ns = np.int64(1_700_000_000_000_000_000) + np.arange(1000, dtype=np.int64) * 5_000_000
    assert analyze(epoch_ns.copy(), overwrite=True) == analyze(epoch_ns)  # integers are never reused


def test_order_stats_are_lower_order_statistics_and_leave_the_input_unless_in_place():
    x = np.array([5.0, 1.0, 4.0, 2.0, 3.0])
    assert timeline._order_stats(x, (0.5, 0.999, 0.0)) == (3.0, 4.0, 1.0)  # ranks 2, 3 and 0 of 0..4
    np.testing.assert_array_equal(x, [5.0, 1.0, 4.0, 2.0, 3.0])
    assert timeline._order_stats(np.array([7.0]), (0.5,)) == (7.0,)


@pytest.mark.parametrize("pause, width", [(0.004, 4), (0.01, 4), (0.0101, 8), (0.025, 12), (0.25, 100)])
def test_window_is_four_times_the_longest_pause_in_whole_periods(pause, width):
    assert _envelope.window_width(pause, 0.01) == width


def _first_step(z, width):
    """`_place_step` on the first flagged run of the deviations `z` (periods), as `find_steps`' first round."""
    z = np.asarray(z, dtype=np.float32)
    jumps = _envelope._envelope_jumps(z, width)
    flagged = np.flatnonzero(np.abs(jumps) > _envelope.STEP_THRESHOLD)
    return _envelope._place_step(z, jumps, int(flagged[0]), width)


def _z(at, shift, burst=(), others=None, n=120):
    z = np.where(np.arange(n) >= at, float(shift), 0.0)
    z[at: at + len(burst)] = burst
    for k, value in (others or {}).items():
        z[k] = value
    return z


# The rule of `_place_step` (window 8): the floor f0 is the minimum of the 8 samples up to the flagged run (which
# starts where the future window first reaches the new floor); a rise by m follows the last sample below
# f0 + m - 1/2 and precedes the next one at most f0 + m + 1/2, a fall precedes the first sample below f0 - 1/2
# and follows the last one at most f0 + 1/2 before it; in between (a burst) the step is at the largest interval
# (for a fall the most negative). Returned: (k, m), the step between samples k and k + 1.
@pytest.mark.parametrize("z, expected", [
    # a fall by 2 whose first sample below the old floor is 60, and sample 59 still on it (0.45 late then 0.45
    # early): the step is 59 -> 60, although 58 -> 59 falls further
    (_z(60, -2, [-0.55], {58: 0.45, 59: -0.45}), (59, -2)),
    # inside a burst (0.9 and 3.8 periods late on the old line, then 0.6): the most negative interval
    (_z(60, -2, [0.9, 3.8, 0.6, -0.6]), (61, -2)),
    # the floor is the window's minimum: -0.45 at its first sample (46) makes -0.8 at 60 still on the old floor
    (_z(60, -2, [-0.8], {46: -0.45}), (60, -2)),
    # ... and neither the sample before the window (44) nor the one after the run's start (53) counts
    (_z(60, -2, [-0.8], {44: -0.45}), (59, -2)),
    (_z(60, -2, [-0.7], {53: -0.45}), (59, -2)),
    # a rise by 1 in a burst: from the last sample below 1/2 (57) to the next one at most 3/2 (60), the largest
    (_z(58, 1, [1.6, 6.0], {57: 0.4}), (58, 1)),
    # a rise by 3 whose first sample (60) is on the new floor: the step is 59 -> 60, not the burst's next jump
    (_z(60, 3, [3.2, 7.6]), (59, 3)),
    # a rise by 3 and, 18 samples later, a fall back (rows repeated): the rise is placed within its window
    (_z(60, 3, [], {k: 0.0 for k in range(78, 120)}), (59, 3)),
    # a fall at the record's last sample, a stamp 3 periods late two before it: the step precedes the last
    # sample, not the late stamp's return to the line
    (_z(119, -2, [], {117: 3.0}), (118, -2)),
])
def test_a_step_is_placed_by_the_floor_rule(z, expected):
    assert _first_step(z, 8) == expected


def test_every_field_of_an_analysis_with_a_gap_and_an_early_stamp():
    t = 1000.0 + np.delete(np.arange(1002) / 100.0, [300, 301])
    t[600] -= 0.003  # 0.3 periods early
    tl = analyze(t, unit="s", first_line=2)
    assert (tl.fs_source, tl.unit, tl.unit_source, tl.n_samples, tl.first_line, tl.notes) == (
        "the slope of the line through the time stamps", "s", "given (--time-unit)", 1000, 2, ())
    assert tl.fs == tl.fs_line == pytest.approx(100.0, rel=1e-5)
    assert tl.duration_s == pytest.approx(10.01, abs=1e-9)
    assert (tl.interval_median_s, tl.interval_max_s) == (pytest.approx(0.01), pytest.approx(0.03))
    assert tl.interval_mean_s == pytest.approx(10.01 / 999)
    # deviations from the line are absolute: the early stamp is the largest, the median and p99 are the line's
    # own shift by the early stamp (a few 1e-6 periods)
    assert tl.jitter_max_s * 100 == pytest.approx(0.3, abs=1e-3)
    assert tl.jitter_median_s * 100 < 1e-3 and tl.jitter_p99_s * 100 < 1e-3
    assert [(g.index, g.missing, g.line, g.time_s) for g in tl.gaps] == [(300, 2, 302, pytest.approx(3.02))]


@pytest.mark.parametrize("stamps, name, unit, fs, note", [
    (np.arange(3000) * 10.0, "time_us", "us", 1e5, None),  # the column's name decides
    (np.arange(3000) * 10.0, "time", "ms", 100.0, None),  # one unit gives an IMU rate: no note
    (np.arange(3000) * 1.0, "time", "ms", 1000.0,
     "time unit ms: inferred from the spacing (1000 Hz); 1 Hz in s would also be possible: --time-unit sets it"),
    (np.arange(3000) * 0.2, "time", "ms", 5000.0,
     "time unit ms: inferred from the spacing (5 Hz in s, 5000 Hz in ms; --time-unit sets it)"),
])
def test_an_inferred_unit_is_noted_when_another_would_do(stamps, name, unit, fs, note):
    tl = analyze(stamps, name=name)
    assert tl.unit == unit and tl.fs == pytest.approx(fs, rel=1e-9)
    assert tl.notes == (() if note is None else (note,))


@pytest.mark.parametrize("stamps, unit, note", [
    (np.arange(3000) * 5.0, "ms", None),                        # 200 Hz
    (np.arange(300) * 1.0, "s", None),                          # 1 Hz: slow, but an IMU rate
    (np.arange(300) * 2.0, "s",                                 # 0.5 Hz, where ms gives a usual rate: doubted
     "--time-unit s gives 0.5 Hz, not the rate of an IMU log (1-10000 Hz); read as ms (inferred from the spacing "
     "(500 Hz)) the stamps give 500 Hz: pass --time-unit ms if that is their unit (--time-unit s is used, as given)"),
    (np.arange(3000) * 1e-7, "s", "the stamps imply 1e+07 Hz in s, not an IMU rate: check --time-unit"),
    (np.arange(300) * 200.0, "s", "the stamps imply 0.005 Hz in s, not an IMU rate: check --time-unit"),
])
def test_a_rate_outside_0_01_hz_to_1_mhz_is_noted(stamps, unit, note):
    assert analyze(stamps, unit=unit).notes == (() if note is None else (note,))


def test_stamps_that_never_advance_message_in_full():
    with pytest.raises(ValueError) as err:
        analyze(np.zeros(100))
    assert str(err.value) == "the time stamps do not advance (most are equal); use --ignore-time with --fs"


def test_given_fs_within_a_thousandth_is_silent_within_5_percent_noted_beyond_an_error():
    t = np.arange(5000) / 99.37
    close = analyze(t, unit="s", fs=99.4)  # 0.03 % off: no note
    assert (close.fs, close.fs_source, close.notes) == (99.4, "--fs", ())
    assert analyze(t, unit="s", fs=100.0).notes == (
        "--fs 100 Hz used, but the time stamps advance at 99.37 Hz (+0.63 %)",)
    with pytest.raises(ValueError) as err:
        analyze(t, unit="s", fs=110.0)  # 10.7 % off
    assert str(err.value) == ("--fs 110 Hz contradicts the time stamps, which advance at 99.37 Hz (unit s, given "
                              "(--time-unit)); check --time-unit, or use --ignore-time")


def test_robust_period_is_the_period_not_the_mean_interval_and_takes_a_ramp():
    k = np.arange(10_000)
    t = np.delete(k, k[::50]) / 100.0  # 2 % of the samples missing: the mean interval is 2 % long
    assert _envelope.robust_period(t) == pytest.approx(0.01, rel=1e-9)
    # with `ramp`, the stamps are taken as stamps[k] + ramp * k
    assert _envelope.robust_period(t - 0.004 * np.arange(t.size), ramp=0.004) == pytest.approx(0.01, rel=1e-9)
    assert _envelope.robust_period(np.zeros(100), ramp=1.0) == pytest.approx(1.0)
    assert np.isnan(_envelope.robust_period(np.zeros(100)))
    # subsampled to at most `max_pairs` spans per lag: still the period, to the jitter's band (0.4 periods) over
    # the longest lag tried, 512 samples
    jittered = np.arange(5000) / 100.0 + np.random.default_rng(6).uniform(0, 0.004, 5000)
    for max_pairs in (7, 333, 200_000):
        assert _envelope.robust_period(jittered, max_pairs=max_pairs) == pytest.approx(0.01, rel=0.4 / 512)


@pytest.mark.parametrize("n, at, missing", [(9, 4, 1), (11, 6, 1), (12, 6, 2), (16, 8, 3), (40, 20, 2)])
def test_a_gap_in_a_record_shorter_than_four_windows_is_found(n, at, missing):
    # the window cannot double past a quarter of the record: the steps found at the last window are the answer
    t = np.delete(np.arange(n + missing) / 100.0, range(at, at + missing))
    assert [(g.index, g.missing) for g in analyze(t, unit="s").gaps] == [(at, missing)]


@pytest.mark.parametrize("make", [usb_packets, serial_queue])
@pytest.mark.parametrize("start", [1.001, 0.999])
def test_the_envelope_refines_a_rough_period_to_a_period_over_the_span(make, start):
    # the window minima are free of the bursts: their slope is the line's to about one period over the span
    # (here 20,000 periods), from a start 1e-3 off (a median over bursty spans is ~4e-4 off on usb_packets)
    fs = 99.37
    t = make(sample_times(20_000, fs), np.random.default_rng(1))
    refined = _envelope._envelope_period(t - t[0], start / fs, 100)
    assert abs(refined * fs - 1) <= 1 / 20_000


def test_jitter_median_and_p99_are_those_of_the_absolute_deviation():
    # deviations 0.1 sin(u) periods with u equidistributed (golden-angle steps): |sin u| has the quantiles
    # sin(q pi / 2), so the median is 0.1 sin(pi / 4) and the 99th percentile 0.1 sin(0.99 pi / 2)
    k = np.arange(20_000)
    tl = analyze((k + 0.1 * np.sin(2.399963 * k)) / 100.0, unit="s")
    assert tl.jitter_median_s * 100 == pytest.approx(0.1 * np.sin(np.pi / 4), abs=1e-3)
    assert tl.jitter_p99_s * 100 == pytest.approx(0.1 * np.sin(0.99 * np.pi / 2), abs=1e-3)
    assert tl.jitter_max_s * 100 == pytest.approx(0.1, abs=1e-3)


def test_stamps_without_a_common_rate_are_refused_in_full():
    # the rate doubles, halves and triples along the record: no line with whole steps fits
    t = np.cumsum(np.r_[np.full(500, 0.01), np.full(500, 0.02), np.full(500, 0.01), np.full(500, 0.03)])
    with pytest.raises(ValueError) as err:
        analyze(t, unit="s")
    assert str(err.value) == ("the time stamps could not be resolved into a line with gaps; use --ignore-time with "
                              "--fs if the sensor samples evenly")


def test_a_sample_alone_after_two_steps_lies_on_the_line():
    # a gap of 3 at sample 1000 and rows repeated at the last one: the last sample, alone in its segment, sits
    # on the line one slot further (3 - 2) than its index
    k = np.arange(3000, dtype=float)
    t = (k + 3.0 * (k >= 1000) - 2.0 * (k >= 2999) + 1e-3 * np.sin(k)) / 100.0
    tl = analyze(t, unit="s")
    assert [(g.index, g.missing) for g in tl.gaps] == [(1000, 3), (2999, -2)]
    assert tl.jitter_max_s * 100.0 < 2e-3


def test_epoch_stamps_are_recognised_by_the_first_stamp():
    # the record starts 5 ms before 2100-01-01, the end of the epoch range: the first stamp decides
    tl = analyze(4_102_444_799.995 + np.arange(1000) * 0.01)
    assert (tl.unit, tl.unit_source) == ("s", "inferred: epoch time stamps")


# ------------------------------------------------------------------------------------------ counters that wrap
def _counter_stamps(n, period, modulus, start, jitter, seed=0, dtype=np.float64):
    """Stamps of a free-running integer counter: whole ticks of period, jittered, modulo the counter's range."""
    ticks = start + np.arange(n) * period + np.random.default_rng(seed).integers(0, jitter + 1, n)
    return (ticks % modulus).astype(dtype)


@pytest.mark.parametrize("dtype", [np.float64, np.uint32])
def test_a_32_bit_microsecond_counter_that_wraps_is_unwrapped_and_said(dtype):
    """Bad input: micros() of a microcontroller restarts every 2**32 us = 4294.967296 s; the step back was reported
    as 429497 samples "more than the time allows ... (repeated rows or a clock set back)", a gap --on-gap error
    refused."""
    us = _counter_stamps(6000, 10_000, 2**32, 2**32 - 970_000, jitter=300, dtype=dtype)  # wraps before sample 97
    tl = analyze(us, name="time_us", first_line=2)
    assert tl.wraps == (97,) and tl.wrap_bits == 32 and tl.gaps == () and tl.segments == ((0, 6000),)
    assert tl.n_backwards == 0 and tl.fs == pytest.approx(100.0, rel=1e-6) and tl.duration_s == pytest.approx(60, 1e-3)
    assert tl.describe() == ["the time stamps are a 32-bit counter that wrapped around 1 time(s), stepping back by "
                             "2**32 us (4294.967296 s) less one period, at sample 97, line 99; unwrapped: 2**32 us "
                             "added to the stamps from each wrap on"]
    assert tl.to_dict()["wraps"] == [97]


def test_a_16_bit_millisecond_counter_wrapping_every_65_s_and_a_real_gap():
    ms = _counter_stamps(20_000, 10, 2**16, 0, jitter=2)
    ms = np.delete(ms, range(15_000, 15_004))  # and 4 samples lost after the third wrap
    tl = analyze(ms, unit="ms")
    expected = tuple(int(k) for k in np.flatnonzero(np.diff(ms) < 0) + 1)
    assert len(expected) == 3 and tl.wraps == expected and tl.wrap_bits == 16
    assert [(g.index, g.missing) for g in tl.gaps] == [(15_000, 4)] and tl.n_backwards == 0
    assert "a 16-bit counter that wrapped around 3 time(s), stepping back by 2**16 ms (65.536 s)" in tl.describe()[0]


@pytest.mark.parametrize("after", [5_000 + 40 * 10_000, 5_000 + 10 * 10_000, 2**31])
def test_a_step_back_that_is_no_wrap_is_still_reported(after):
    """A 32-bit us counter near its top stepping back to 40 or 10 periods past where a wrap would take it, or
    to half its range, is no wrap: reported as before (samples in excess at the step)."""
    us = np.r_[2**32 - 20_000_000 + 5_000 + np.arange(2000) * 10_000.0, after + np.arange(1000) * 10_000.0]
    tl = analyze(us, unit="us")
    assert us.max() < 2**32 and tl.wraps == () and tl.wrap_bits is None and tl.n_backwards == 1
    back = round((us[1999] + 10_000 - after) / 10_000)
    assert [(g.index, g.missing) for g in tl.gaps] == [(2000, -back)]


def test_a_clock_set_back_by_five_periods_is_no_wrap():
    us = np.r_[np.arange(2000), np.arange(1995, 2995)] * 10_000.0
    tl = analyze(us, unit="us")
    assert tl.wraps == () and [(g.index, g.missing) for g in tl.gaps] == [(2000, -5)]


def test_stamps_of_a_counter_that_wrap_need_the_counter_range_and_whole_numbers():
    t = np.r_[65531.005 + np.arange(500) * 0.01, 0.005 + np.arange(500) * 0.01]  # s, in [0, 2**16) but not whole:
    assert analyze(t, unit="s").wraps == ()  # a step back by 2**16 less one period is no counter's wrap here
    us = np.arange(1000) * 10_000 + 2**32 - 5_000_000  # past 2**32: no 32-bit counter
    us[500:] -= 2**32 - 10_000
    us += 2**33
    assert analyze(us, unit="us").wraps == ()


def test_a_given_time_unit_1000x_off_is_used_with_a_warning(tmp_path):
    """Stamps in us read with --time-unit ms give a 0.1 Hz record: used as given (the user said so), with a
    warning naming both rates and the flag value the stamps suggest, also a doubt about the units
    (attrs["unit_warnings"]: imu.yaml's # UNITS? line). A given unit that gives an IMU rate, or none that the
    stamps suggest, is not doubted."""
    from imuavar.data import read

    us = np.arange(4000) * 10_000.0  # 100 Hz in us
    tl = analyze(us, unit="ms")
    assert tl.fs == pytest.approx(0.1) and tl.unit == "ms"
    warning = ("--time-unit ms gives 0.1 Hz, not the rate of an IMU log (1-10000 Hz); read as us (inferred from "
               "the spacing (100 Hz)) the stamps give 100 Hz: pass --time-unit us if that is their unit "
               "(--time-unit ms is used, as given)")
    assert tl.unit_doubts == (warning,) and warning in tl.describe()
    assert analyze(us, unit="us").unit_doubts == analyze(us).unit_doubts == ()
    assert analyze(np.arange(100) / 5.0, unit="s").unit_doubts == ()  # 5 Hz in s: a slow logger, believed
    assert analyze(np.arange(100) * 1e-4, unit="s").unit_doubts == ()  # 10 kHz, the widest band's edge
    assert analyze(np.arange(100) * 200.0, unit="s").unit_doubts == ()  # 0.005 Hz; 5 Hz in ms, 5 kHz in us
    log = tmp_path / "log.csv"
    np.savetxt(log, np.column_stack([us, np.random.default_rng(3).normal(size=4000)]), delimiter=",",
               header="time,gx", comments="", fmt="%.9g")
    frame = read(log, time=TimeOptions(unit="ms"))
    assert frame.attrs["fs"] == pytest.approx(0.1)
    assert warning in frame.attrs["warnings"] and frame.attrs["unit_warnings"] == [warning]
