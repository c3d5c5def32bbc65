"""The default analysis on the real recordings the project has (issue 11). Slow: 1,000,000 samples x 6 axes.

These check the product where the simulator cannot, through what a user types (``imuavar analyze NAME``, its
summary.json and noise_terms.csv): the ADIS16405's gyros against the short-tau slope read-off and the
datasheet's in-run bias stability (0.007 deg/s = 25.2 deg/h ADEV floor, ADIS16405 rev. B), its
accelerometers against the read-off, and on the MPU-6050 the two fitters against each other. The limits are
the issue's: they ask for agreement with independent readings of the same curve, not for a number.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pandas as pd
import pytest

from imuavar import allan_variance, data, fit_noise
from imuavar.cli import main

pytestmark = pytest.mark.slow


def _have(name: str) -> bool:
    return any(s.name == name and s.status in ("found", "verified", "generated") for s in data.available())


def _analyse(name: str, out):
    """``imuavar analyze NAME --json``: the summary, the noise_terms table, and the slope read-off per axis."""
    printed, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(err):
        assert main(["analyze", name, "--out", str(out), "--json"]) == 0
    summary = json.loads(printed.getvalue())
    table = pd.read_csv(out / "noise_terms.csv")
    frame = data.load(name)
    readoff = {}
    for col in frame.columns:
        y = frame[col].to_numpy()
        res = allan_variance(y, float(frame.attrs["fs"]), "log")
        unit = "deg/s" if col.startswith("g") else "m/s^2"
        readoff[col] = fit_noise(res, "slopes", unit=unit, y=y)
    return summary, table, readoff, err.getvalue()


def _quoted(summary, axis: str, term: str) -> dict:
    return summary["axes"][axis]["quoted"][term][0]


@pytest.fixture(scope="module")
def adis(tmp_path_factory):
    if not _have("adis16405"):
        pytest.skip("adis16405 not available (imuavar data fetch)")
    return _analyse("adis16405", tmp_path_factory.mktemp("adis") / "out")


@pytest.fixture(scope="module")
def mpu(tmp_path_factory):
    if not _have("mpu6050-static"):
        pytest.skip("mpu6050-static not available (imuavar data fetch)")
    return _analyse("mpu6050-static", tmp_path_factory.mktemp("mpu") / "out")


@pytest.mark.parametrize("axis", ["gx", "gy", "gz"])
def test_adis_gyro_n_and_b(adis, axis):
    summary, _, readoff, _ = adis
    n = summary["axes"][axis]["si"]["N"]["value"]  # rad/s/sqrt(Hz)
    assert n == pytest.approx(readoff[axis].N * math.pi / 180.0, rel=0.10)
    b = _quoted(summary, axis, "B")
    assert b["unit"] == "deg/h" and 18.0 <= b["value"] <= 60.0


@pytest.mark.parametrize("axis", ["ax", "ay", "az"])
def test_adis_accel_n(adis, axis):
    summary, _, readoff, _ = adis
    assert summary["axes"][axis]["si"]["N"]["value"] == pytest.approx(readoff[axis].N, rel=0.25)


def test_adis_window_reported_and_misfits_marked(adis):
    summary, table, _, err = adis
    for axis, entry in summary["axes"].items():
        window = entry["window"]
        assert window["chosen"] == "auto" and window["tau_min_s"] <= window["tau_max_s"]
        rows = table[table["axis"] == axis]
        if entry["misfit"]:
            # never a bare result: the rows are marked, the console (stderr with --json) warned
            assert rows["fit"].str.startswith("MISFIT").all()
            assert f"warning: {axis}: MISFIT" in err
        else:  # the column may still say that spike samples were kept (imuavar.checks)
            assert not rows["fit"].fillna("").str.contains("MISFIT").any()
    # the accelerometers' 0.56 Hz line (and harmonics) is modelled, not fitted as noise
    assert all(summary["axes"][a]["window"]["modelled"] for a in ("ax", "ay", "az"))


@pytest.mark.parametrize("axis", ["ax", "ay", "az", "gx", "gy", "gz"])
def test_mpu_fitters_agree_where_both_resolve(mpu, axis):
    summary, _, readoff, _ = mpu
    for name, entries in summary["axes"][axis]["quoted"].items():
        wls = entries[0]
        other = readoff[axis].terms.get(name)
        # summary.json is strict JSON: an undefined value is null
        if other is None or wls["value"] is None or not math.isfinite(wls["value"]) or "not resolved" in wls["note"]:
            continue
        if math.isfinite(other.value) and "not resolved" not in other.note:
            si_other = next(t for t in readoff[axis].terms_in("si") if t.name == name).value
            ratio = summary["axes"][axis]["si"][name]["value"] / si_other
            assert 0.5 <= ratio <= 2.0, (axis, name, ratio)
