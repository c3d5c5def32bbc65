"""Tests of imuavar.export: a Kalibr imu.yaml that Kalibr's own reader accepts."""

from __future__ import annotations

import math

import pytest
import yaml

from imuavar import allan_variance, characterize, fit_noise
from imuavar.export import PLACEHOLDER_TOPIC, nominal_rate, to_kalibr_yaml
from imuavar.simulate import NoiseModel, mpu9250

#: What Kalibr's ImuParameters (aslam_offline_calibration/kalibr/python/kalibr_common/ConfigReader.py) reads: a
#: missing key is "Field ... missing"; rostopic must be a str; update_rate and the four noise values must be
#: numbers > 0 (it divides the densities by sqrt(1 / update_rate)).
KALIBR_KEYS = {"accelerometer_noise_density", "accelerometer_random_walk", "gyroscope_noise_density",
               "gyroscope_random_walk", "rostopic", "update_rate"}


def read_like_kalibr(text: str) -> dict:
    """Load imu.yaml as ImuParameters does (yaml.safe_load) and apply its key and type checks."""
    doc = yaml.safe_load(text)
    missing = KALIBR_KEYS - set(doc)
    assert not missing, f"Kalibr: Field {sorted(missing)} missing"
    assert isinstance(doc["rostopic"], str), "Kalibr: rostopic has to be a string"
    for key in KALIBR_KEYS - {"rostopic"}:
        value = doc[key]
        assert isinstance(value, int | float) and not isinstance(value, bool), f"{key} is {type(value).__name__}"
        assert value > 0, f"Kalibr: invalid {key}"
    for sensor in ("accelerometer", "gyroscope"):
        discrete = doc[f"{sensor}_noise_density"] / math.sqrt(1.0 / doc["update_rate"])
        assert math.isfinite(discrete)
    return doc


def test_kalibr_yaml(tmp_path):
    n, fs = 2**18, 200.0
    gyro = [fit_noise(allan_variance(NoiseModel(N=n_, B=1e-3, K=2e-3).simulate(n, fs, s), fs), unit="deg/s",
                      terms=("N", "B", "K")) for s, n_ in ((1, 4e-3), (2, 5e-3))]
    accel = fit_noise(allan_variance(NoiseModel(N=2e-3, B=1e-3, K=1e-3).simulate(n, fs, 3), fs),
                      unit="m/s^2", terms=("N", "B", "K"))
    path = tmp_path / "imu.yaml"
    text = to_kalibr_yaml(gyro, accel, fs, path, rostopic="/imu0")
    doc = yaml.safe_load(path.read_text())
    assert text == path.read_text()
    assert set(doc) == KALIBR_KEYS and doc["rostopic"] == "/imu0"
    deg = math.pi / 180
    assert doc["gyroscope_noise_density"] == pytest.approx(max(f.N for f in gyro) * deg, rel=1e-12)
    assert doc["gyroscope_random_walk"] == pytest.approx(max(f.K for f in gyro) * deg, rel=1e-12)
    assert doc["accelerometer_noise_density"] == pytest.approx(accel.N, rel=1e-12)
    assert doc["accelerometer_random_walk"] == pytest.approx(accel.K, rel=1e-12)
    assert doc["update_rate"] == fs
    with pytest.raises(ValueError, match="gyro_fit must be fitted in a gyro unit"):
        to_kalibr_yaml(accel, accel, fs)
    no_k = fit_noise(allan_variance(NoiseModel(N=4e-3).simulate(n, fs, 4), fs), unit="deg/s", terms=("N",))
    with pytest.raises(ValueError, match="K is nan"):
        to_kalibr_yaml(no_k, accel, fs)


def test_a_characterized_log_gives_a_file_kalibr_loads():
    sim = mpu9250(2**13, 100.0, seed=4)
    data, columns = sim.data[:, [0, 3]], ("ax", "gx")  # one axis per sensor is enough for Kalibr's keys
    result = characterize(data, 100.00000000009095, columns=columns)
    doc = read_like_kalibr(result.kalibr_yaml)
    assert doc["update_rate"] == 100.0 and doc["rostopic"] == PLACEHOLDER_TOPIC
    assert "is a placeholder" in result.kalibr_yaml
    assert any("is a placeholder" in f.message for f in result.findings)
    # the topic of a bag (frame.attrs["topic"]) or an explicit one replaces the placeholder, without the comment
    import pandas as pd

    frame = pd.DataFrame(data, columns=list(columns))
    frame.attrs.update(fs=100.0, topic="/imu/data")
    bagged = characterize(frame)
    assert read_like_kalibr(bagged.kalibr_yaml)["rostopic"] == "/imu/data"
    assert "placeholder" not in bagged.kalibr_yaml
    assert read_like_kalibr(characterize(frame, rostopic="/vn100/imu").kalibr_yaml)["rostopic"] == "/vn100/imu"


@pytest.mark.parametrize(("rate", "nominal"), [
    (100.00000000009095, 100.0),   # a median interval's float noise (issue 13)
    (819.2, 819.2), (2460.0, 2460.0), (12.5, 12.5),  # declared rates are kept
    (199.83617, 200.0),            # measured, 0.08 % from a whole number of Hz
    (99.37125, 99.0),              # 0.37 %: still within 0.5 % of 99 Hz
    (12.3456789, 12.3457),         # measured, no whole number within 0.5 %: six significant digits
])
def test_update_rate_is_the_nominal_rate(rate, nominal):
    assert nominal_rate(rate) == nominal


def test_bad_kalibr_arguments():
    fit = fit_noise(allan_variance(NoiseModel(N=4e-3, K=1e-3).simulate(2**14, 100.0, 1), 100.0), unit="deg/s")
    acc = fit_noise(allan_variance(NoiseModel(N=4e-3, K=1e-3).simulate(2**14, 100.0, 2), 100.0), unit="m/s^2")
    with pytest.raises(ValueError, match="rostopic must be a non-empty ROS topic"):
        to_kalibr_yaml(fit, acc, 100.0, rostopic="")
    with pytest.raises(TypeError, match="gyro_fit must hold NoiseFit objects"):
        to_kalibr_yaml({"gx": {"N": 1.0}}, acc, 100.0)
    with pytest.raises(ValueError, match="update_rate must be a positive rate"):
        to_kalibr_yaml(fit, acc, float("nan"))
    assert read_like_kalibr(to_kalibr_yaml(fit, acc, 100.0, missing="upper-bound"))["gyroscope_random_walk"] > 0


def test_left_out_axes_are_named_with_the_axes_used():
    res = allan_variance(mpu9250(2**12, 100.0, seed=2).data[:, [0, 3, 4]], 100.0, "log")
    ax, gx, gy = fit_noise(res, unit=["m/s^2", "deg/s", "deg/s"])
    text = to_kalibr_yaml({"gx": gx, "gy": gy}, {"ax": ax}, 100.0, missing="upper-bound",
                          left_out={"gyro": {"gz": "constant"}, "accel": {"ay": "dead", "az": "dead"}})
    assert ("# LEFT OUT ay: not analysed (dead); the accelerometer values below come from ax only.\n"
            "# LEFT OUT az: not analysed (dead); the accelerometer values below come from ax only.\n"
            "# LEFT OUT gz: not analysed (constant); the gyroscope values below come from gx, gy only.\n") in text
    plain = to_kalibr_yaml({"gx": gx, "gy": gy}, {"ax": ax}, 100.0, missing="upper-bound")
    assert "LEFT OUT" not in plain and yaml.safe_load(plain) == yaml.safe_load(text)
    with pytest.raises(ValueError, match="left_out keys must be 'accel' or 'gyro'"):
        to_kalibr_yaml(gx, ax, 100.0, missing="upper-bound", left_out={"mag": {"mx": "dead"}})


def _exact_fit(unit: str, **coefs):
    """The whole-curve fit of N, B, K to the exact AVAR of ``coefs`` (2**16 samples at 100 Hz, octave grid)."""
    from imuavar.avar import AllanResult, cluster_sizes, n_terms
    from imuavar.model import avar_model

    n, fs = 2**16, 100.0
    m = cluster_sizes(n, "octave")
    res = AllanResult(tau=m / fs, m=m, avar=avar_model(m / fs, fs=fs, **coefs), n_terms=n_terms(n, m, True),
                      method="overlapping", fs=fs, n_samples=n, overlapping=True, grid="octave")
    return fit_noise(res, unit=unit, terms=("N", "B", "K"), tau_range=None)


def test_a_random_walk_from_a_term_not_resolved_is_named_in_imu_yaml():
    # gx's K is kept at < 2 standard errors from 0 (an exact curve with a rate random walk far below its
    # white noise and bias instability: tests/test_fit.py flags the same K), gy's is resolved
    weak = _exact_fit("deg/s", N=7e-3, B=4e-3, K=3e-6)
    strong = _exact_fit("deg/s", N=7e-3, B=4e-3, K=1e-2)
    accel = _exact_fit("m/s^2", N=2e-3, B=1e-3, K=1e-2)
    k = weak.terms["K"]
    assert not k.resolved and strong.terms["K"].resolved and accel.terms["K"].resolved
    # gyroscope_random_walk comes from gx's K when it is the larger: the file says it is not resolved
    text = to_kalibr_yaml({"gx": weak}, accel, 100.0)
    assert f"# gyroscope_random_walk: from gx K, {k.doubt}: the data do not tell it from 0.\n" in text
    assert text.count("do not tell it from 0") == 1  # the resolved N's and accelerometer's lines say nothing
    assert yaml.safe_load(text)["gyroscope_random_walk"] == pytest.approx(k.value * math.pi / 180, rel=1e-12)
    # from gy's resolved K (the larger) it says nothing: the value written does not rest on gx's
    both = to_kalibr_yaml({"gx": weak, "gy": strong}, accel, 100.0)
    assert "do not tell it from 0" not in both
    assert yaml.safe_load(both)["gyroscope_random_walk"] == pytest.approx(1e-2 * math.pi / 180, rel=1e-9)
