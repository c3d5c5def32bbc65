"""Noise models in the formats other tools read: Kalibr's ``imu.yaml``."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from . import units as _units

if TYPE_CHECKING:
    from .fit import NoiseFit

__all__ = ["PLACEHOLDER_TOPIC", "nominal_rate", "to_kalibr_yaml", "unit_doubt_lines"]


#: imu.yaml's key for the N and the K of each sensor kind.
_KEYS = {("gyro", "N"): "gyroscope_noise_density", ("gyro", "K"): "gyroscope_random_walk",
         ("accel", "N"): "accelerometer_noise_density", ("accel", "K"): "accelerometer_random_walk"}


def _kalibr_values(fits, kind: str, role: str, missing: str
                   ) -> tuple[float, float, list[str], list[str], list[str]]:
    """The largest N and K of ``fits`` in SI, the axes' terms replaced by their upper bound, the misfits, and
    the values written that come from a term not resolved (`imuavar.fit.Term.resolved`), each naming its key."""
    from .fit import NoiseFit

    if isinstance(fits, NoiseFit):
        fits = [fits]
    if isinstance(fits, Mapping):
        labelled = list(fits.items())
    else:
        labelled = [(f"{role} axis {f.axis}" if f.axis is not None else f"{role}[{i}]", f)
                    for i, f in enumerate(fits)]
    if not labelled:
        raise ValueError(f"{role} is empty")
    n_vals: list[tuple[float, str, object]] = []
    k_vals: list[tuple[float, str, object]] = []
    bounded, misfits = [], []
    for label, f in labelled:
        if not isinstance(f, NoiseFit):
            raise TypeError(f"{role} must hold NoiseFit objects (from imuavar.fit_noise), got "
                            f"{type(f).__name__} ({label})")
        if f.kind != kind:
            raise ValueError(f"{role} must be fitted in a {kind} unit ("
                             f"{', '.join(u for u, (k, _) in _units.RATE_UNITS.items() if k == kind)}), got "
                             f"unit={f.unit!r} ({label})")
        for name, store in (("N", n_vals), ("K", k_vals)):
            term = f.terms[name]
            value = term.value
            if not (math.isfinite(value) and value > 0):
                if missing == "upper-bound" and math.isfinite(term.high) and term.high > 0:
                    value = term.high
                    bounded.append(f"{label} {name}")
                else:
                    raise ValueError(f"{label}: {name} is {value} ({term.note or 'not positive'}); "
                                     "Kalibr needs a positive noise density (N) and random walk (K)")
            store.append((_units.to_si(name, value, f.unit)[0], label, term))
        if f.window is not None and f.window.misfit:
            misfits.append(f"{label}: the noise model does not describe its curve (chi2 p = {f.window.p_value:.1g}"
                           + (", outside the data's band: not a result" if f.window.outside_band else
                              f", intervals {f.window.intervals}") + ")")
    unresolved = []
    for name, store in (("N", n_vals), ("K", k_vals)):
        _, label, term = max(store, key=lambda v: v[0])
        if term.doubt:
            unresolved.append(f"{_KEYS[kind, name]}: from {label} {name}, {term.doubt}")
    return max(v[0] for v in n_vals), max(v[0] for v in k_vals), bounded, misfits, unresolved


def to_kalibr_yaml(gyro_fit: NoiseFit | Iterable[NoiseFit], accel_fit: NoiseFit | Iterable[NoiseFit],
                   update_rate: float, path: str | Path | None = None, *, rostopic: str | None = None,
                   missing: Literal["error", "upper-bound"] = "error",
                   left_out: Mapping[str, Mapping[str, str]] | None = None) -> str:
    """Kalibr ``imu.yaml`` from gyroscope and accelerometer fits, with every key Kalibr's reader needs.

    Kalibr's ``*_noise_density`` (sigma_g, sigma_a) and ``*_random_walk`` (sigma_bg, sigma_ba) are the
    continuous-time strengths of the white noise and of the bias's Brownian motion (Kalibr wiki, "IMU Noise
    Model": discrete ``sigma_d = sigma / sqrt(dt)`` and ``sigma_bd = sigma_b sqrt(dt)``), which are exactly
    IEEE Std 952's N and K (`imuavar.units`). They are written in SI: gyroscope N in rad/s/sqrt(Hz) and K in
    rad/s**2/sqrt(Hz); accelerometer N in m/s**2/sqrt(Hz) and K in m/s**3/sqrt(Hz). Kalibr uses one value
    for all three axes; given several axes, the largest (most conservative) N and K are written. Kalibr's
    ``ImuParameters`` (``kalibr_common/ConfigReader.py``) reads the six keys written here: ``rostopic`` (a
    string), ``update_rate`` and the four noise values (positive numbers).

    Parameters
    ----------
    gyro_fit, accel_fit : NoiseFit, iterable of NoiseFit, or mapping of axis name to NoiseFit
        Fits of gyroscope axes (fitted with a gyro unit such as ``"deg/s"``) and accelerometer axes (e.g.
        ``"m/s^2"``).
    update_rate : float
        IMU message rate in Hz (Kalibr discretises with it); written as its `nominal_rate`.
    path : str or Path, optional
        Where to write the file (replaced atomically).
    rostopic : str, optional
        The IMU's ROS topic, e.g. a bag's. None writes ``/imu0`` (Kalibr's example topic) with a comment
        saying that it is a placeholder.
    missing : {"error", "upper-bound"}
        What to do when N or K was not resolved (NaN, e.g. no rate random walk in a short record):
        raise ValueError, or write the term's 68 % upper bound (conservative for a Kalibr noise model) and
        say so in a comment of the file. An axis whose fit is a misfit (`imuavar.fit.FitWindow.misfit`) is
        named in a ``# MISFIT`` comment, and a value written from a term kept but not resolved
        (`imuavar.fit.Term.resolved`) in a comment naming its key.
    left_out : mapping, optional
        Axes not analysed, by sensor: ``{"gyro": {"gy": reason}}`` (``"gyro"`` or ``"accel"``). Each is named
        in a ``# LEFT OUT`` comment with its reason and the axes the sensor's values come from instead.

    Returns
    -------
    str
        The YAML text.

    Examples
    --------
    >>> from imuavar import allan_variance, fit_noise
    >>> from imuavar.simulate import mpu9250
    >>> sim = mpu9250(2**14, 100.0, seed=1)
    >>> res = allan_variance(sim.data[:, [0, 3]], sim.fs, "log")  # ax and gx
    >>> accel, gyro = fit_noise(res, unit=["m/s^2", "deg/s"])
    >>> text = to_kalibr_yaml(gyro, accel, update_rate=100.00000000009095, missing="upper-bound")
    >>> import yaml
    >>> doc = yaml.safe_load(text)
    >>> doc["rostopic"], doc["update_rate"]
    ('/imu0', 100.0)
    """
    import yaml

    rate = nominal_rate(update_rate)
    if missing not in ("error", "upper-bound"):
        raise ValueError(f"missing must be 'error' or 'upper-bound', got {missing!r}")
    if rostopic is not None and (not isinstance(rostopic, str) or not rostopic.strip()):
        raise ValueError(f"rostopic must be a non-empty ROS topic name such as '/imu/data', got {rostopic!r}")
    g_n, g_k, g_bounded, g_misfits, g_unresolved = _kalibr_values(gyro_fit, "gyro", "gyro_fit", missing)
    a_n, a_k, a_bounded, a_misfits, a_unresolved = _kalibr_values(accel_fit, "accel", "accel_fit", missing)
    doc = {"accelerometer_noise_density": a_n, "accelerometer_random_walk": a_k,
           "gyroscope_noise_density": g_n, "gyroscope_random_walk": g_k,
           "rostopic": PLACEHOLDER_TOPIC if rostopic is None else rostopic.strip(), "update_rate": rate}
    header = ("# Kalibr IMU noise model (continuous time), from imuavar.fit_noise.\n"
              "# noise_density = IEEE Std 952 N, random_walk = IEEE Std 952 K (rate random walk), SI units:\n"
              "# accelerometer m/s^2/sqrt(Hz), m/s^3/sqrt(Hz); gyroscope rad/s/sqrt(Hz), rad/s^2/sqrt(Hz).\n")
    for item in a_misfits + g_misfits:
        header += f"# MISFIT {item}; the values below rest on it (see noise_terms.md).\n"
    header += _left_out_comments(left_out or {}, {"accel": accel_fit, "gyro": gyro_fit})
    for item in a_bounded + g_bounded:
        header += f"# {item}: not resolved by the data; its 68 % upper bound is used.\n"
    for item in a_unresolved + g_unresolved:
        header += f"# {item}: the data do not tell it from 0.\n"
    if rostopic is None:
        header += (f"# rostopic: {PLACEHOLDER_TOPIC} is a placeholder (the input named no ROS topic); set it to "
                   "your IMU's topic (imuavar analyze --topic).\n")
    if rate != float(update_rate):
        header += f"# update_rate: the nominal rate; the data's measured rate is {float(update_rate)!r} Hz.\n"
    text = header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)
    if path is not None:
        from ._outdir import write_text_atomic

        write_text_atomic(Path(path), text)
    return text


def _left_out_comments(left_out: Mapping[str, Mapping[str, str]], fits: Mapping[str, object]) -> str:
    """``# LEFT OUT`` lines: an axis not analysed, why, and the axes its sensor's values come from."""
    if set(left_out) - {"accel", "gyro"}:
        raise ValueError(f"left_out keys must be 'accel' or 'gyro', got {sorted(left_out)}")
    text = ""
    for kind, sensor in (("accel", "accelerometer"), ("gyro", "gyroscope")):
        used = fits[kind]
        names = ", ".join(used) if isinstance(used, Mapping) else "the other axes"
        for axis, reason in left_out.get(kind, {}).items():
            text += (f"# LEFT OUT {axis}: not analysed ({reason}); the {sensor} values below come from "
                     f"{names} only.\n")
    return text


#: The topic written when the input names none (Kalibr's own examples use it).
PLACEHOLDER_TOPIC = "/imu0"


def nominal_rate(rate: float) -> float:
    """The nominal sampling rate (Hz) behind a declared or measured one, as Kalibr's ``update_rate`` wants it.

    A rate with at most four significant digits (once float noise below 1e-9 of it is removed) is a declared
    rate and kept: 100, 819.2, 2460 Hz. Otherwise it is a measured one (from time stamps), and the nearest
    whole number of Hz is taken when the measured rate is within 0.5 % of it; failing that, the measured rate
    to six significant digits.

    Examples
    --------
    >>> nominal_rate(100.00000000009095), nominal_rate(819.2), nominal_rate(199.83617), nominal_rate(12.3456)
    (100.0, 819.2, 200.0, 12.3456)
    """
    rate = float(rate)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"update_rate must be a positive rate in Hz, got {rate}")
    declared = float(f"{rate:.4g}")
    if abs(rate - declared) <= 1e-9 * rate:
        return declared
    whole = float(round(rate))
    if whole > 0 and abs(rate - whole) <= 0.005 * whole:
        return whole
    return float(f"{rate:.6g}")


def unit_doubt_lines(doubts: Iterable[str]) -> list[str]:
    """The doubts about a log's units (`imuavar.Characterization.unit_doubts`), one line each, as imu.yaml (behind
    ``#``) and noise_terms.md open with them: ``UNITS? <the console's warning>``.

    Examples
    --------
    >>> unit_doubt_lines(["static accelerometers: 9.6 g,   not 1 g "])  # one line, single spaces
    ['UNITS? static accelerometers: 9.6 g, not 1 g']
    """
    return [f"UNITS? {' '.join(str(d).split())}" for d in doubts]


def _log_kalibr_yaml(fits: Mapping[str, NoiseFit], unit_of: Mapping[str, str], fs: float, rostopic: str | None,
                     skipped: Mapping[str, str], spikes: Mapping[str, Mapping] | None = None,
                     unit_doubts: Iterable[str] = ()) -> tuple[str | None, list[str]]:
    """imu.yaml of a log's fitted axes (`imuavar.characterize`'s), or None, and the notes to report: why it was
    not written, or which of its values are upper bounds or placeholders.

    ``fits`` by column, ``unit_of`` each column's rate unit, ``fs`` the rate (Hz), ``skipped`` the columns not
    analysed, with the reason (named in the file where their sensor's values come from the other axes),
    ``spikes`` the axes with spike samples (`imuavar.checks.check_column`: ``count``, ``excluded``) and
    ``unit_doubts`` the doubts about the data's units: each is a comment line at the top of the file (values in
    the wrong unit would all be off by a constant factor).
    """
    by_kind: dict[str | None, dict[str, NoiseFit]] = {}
    for col, fit in fits.items():
        by_kind.setdefault(_units.sensor_kind(unit_of[col]), {})[col] = fit
    if not (by_kind.get("gyro") and by_kind.get("accel")):
        return None, ["imu.yaml not written: Kalibr needs both gyroscope (gx gy gz) and accelerometer (ax ay az) "
                      "axes"]
    try:
        left_out = {kind: {c: r for c, r in skipped.items() if _units.sensor_kind(unit_of[c]) == kind}
                    for kind in ("gyro", "accel")}
        text = to_kalibr_yaml(by_kind["gyro"], by_kind["accel"], update_rate=fs, rostopic=rostopic,
                              missing="upper-bound", left_out=left_out)
    except ValueError as exc:
        return None, [f"imu.yaml not written: {exc}"]
    notes = [line[2:] for line in text.splitlines()
             if "upper bound is used" in line or "is a placeholder" in line or "do not tell it from 0" in line]
    text = "".join(f"# {col}: {s['count']} spike sample(s) "
                   + ("found; the axis was not analysed (LEFT OUT below)\n" if col in skipped else
                      "replaced by the running median (--exclude-spikes)\n" if s["excluded"] else
                      "kept in the analysis (--exclude-spikes replaces them)\n")
                   for col, s in (spikes or {}).items()) + text
    return "".join(f"# {line}\n" for line in unit_doubt_lines(unit_doubts)) + text, notes
