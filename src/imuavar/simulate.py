"""Seeded inertial-sensor noise with known coefficients: one generator per term of `imuavar.model`.

Rate signals ``y`` (e.g. deg/s or m/s**2) sampled at ``fs`` Hz are sums of independent terms
(IEEE Std 952-1997 Annex C; paper Table 1 and Eq. 10), each generated so that its Allan variance is known
exactly (`imuavar.model`, `NoiseModel.avar`):

========================  =====  ==============================
term                      coef.  generated as
========================  =====  ==============================
angle quantization        Q      fs * diff(white angle)
angle random walk         N      white, std N sqrt(fs)
bias instability          B      FFT-shaped 1/f (`flicker_line_spectrum`)
rate random walk          K      cumsum of white
rate ramp                 R      R t
first-order Gauss-Markov  sigma  exact AR(1)
constant bias             b      b
========================  =====  ==============================

`mpu9250` is a six-axis record with datasheet noise densities and stated assumptions, the paper-scale
series the notebooks use where real data cannot serve.

All arrays are float64. Seeds go through `numpy.random.Generator`; each term draws from its own child stream
(`numpy.random.Generator.spawn`), so adding or removing a term does not change the others' realisations.
The textbook and exact AVAR formulas (``avar_*``) and `NoiseModel` live in `imuavar.model` and are
re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np
import scipy.fft

from ._validation import check_coef as _check_coef
from ._validation import check_fs
from ._validation import check_n_samples as _check_n
from .model import (  # noqa: F401  re-exported: the formulas' home is imuavar.model
    NoiseModel,
    avar_bias_instability,
    avar_from_line_spectrum,
    avar_gauss_markov,
    avar_gauss_markov_discrete,
    avar_quantization,
    avar_rate_ramp,
    avar_rate_random_walk,
    avar_rate_random_walk_discrete,
    avar_white,
)
from .units import G0, INVENSENSE_LSB_PER_DPS, INVENSENSE_LSB_PER_G  # one definition for the package

__all__ = [
    "G0",
    "NoiseModel",
    "SimulatedIMU",
    "avar_bias_instability",
    "avar_from_line_spectrum",
    "avar_gauss_markov",
    "avar_gauss_markov_discrete",
    "avar_quantization",
    "avar_rate_ramp",
    "avar_rate_random_walk",
    "avar_rate_random_walk_discrete",
    "avar_white",
    "bias_instability",
    "constant_bias",
    "flicker_fft_length",
    "flicker_line_spectrum",
    "gauss_markov",
    "mpu9250",
    "mpu9250_column",
    "mpu9250_models",
    "quantization_noise",
    "rate_ramp",
    "rate_random_walk",
    "simulate_terms",
    "white_noise",
]


#: Order in which `simulate_terms` spawns child random streams; fixed so realisations are reproducible.
_STOCHASTIC_TERMS = ("quantization", "white", "bias_instability", "rate_random_walk", "gauss_markov")
_MAX_FFT_LENGTH = 2**31  # flicker synthesis period cap (32 GiB of complex coefficients)

SeedLike = int | np.random.Generator | np.random.SeedSequence


def _as_generator(rng: SeedLike) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, bool | float):
        raise ValueError(f"rng must be an int seed, a numpy SeedSequence or Generator (for reproducibility), "
                         f"got {rng!r}")
    return np.random.default_rng(rng)


# ------------------------------------------------------------------------------------- term generators
def quantization_noise(n: int, Q: float, fs: float, rng: SeedLike) -> np.ndarray:
    """Angle (velocity) quantization noise of coefficient ``Q``, IEEE Std 952-1997 Annex C.

    The angle error ``e_k`` (k = 0..n) is white and uniform with variance ``Q**2``, as the error of rounding
    an angle to steps of ``sqrt(12) Q`` is; the rate is its difference, ``y_k = fs (e_{k+1} - e_k)``. The
    phase (integrated rate) is then ``e_k - e_0``, so the AVAR is exactly ``3 Q**2 / tau**2`` for every
    cluster size m >= 1, and the rate PSD is IEEE 952's ``(4 Q**2 / tau0) sin**2(pi f tau0)``.

    Parameters
    ----------
    n : int
        Number of samples.
    Q : float
        Quantization coefficient in the angle unit (deg if the rate is in deg/s; m/s for m/s**2).
    fs : float
        Sampling frequency in Hz.
    rng : int, SeedSequence or Generator
        Random source.

    Returns
    -------
    ndarray, shape (n,)
        Rate noise, in angle unit per second.
    """
    n, fs, Q = _check_n(n), check_fs(fs), _check_coef(Q, "Q")
    if Q == 0:
        return np.zeros(n)
    half_width = math.sqrt(3.0) * Q
    angle = _as_generator(rng).uniform(-half_width, half_width, n + 1)
    return np.diff(angle) * fs


def white_noise(n: int, N: float, fs: float, rng: SeedLike) -> np.ndarray:
    """White rate noise (angle/velocity random walk) of IEEE Std 952 coefficient ``N``.

    ``N`` is the square root of the two-sided rate PSD, so the samples have standard deviation
    ``N sqrt(fs)`` and the AVAR is exactly ``N**2 / tau`` at every cluster size.

    Parameters
    ----------
    n : int
        Number of samples.
    N : float
        ARW/VRW coefficient in rate unit / sqrt(Hz) (e.g. deg/s/sqrt(Hz) = deg/sqrt(s); multiply by 60 for
        deg/sqrt(h)).
    fs : float
        Sampling frequency in Hz.
    rng : int, SeedSequence or Generator
        Random source.

    Returns
    -------
    ndarray, shape (n,)
        Rate noise, in the rate unit.
    """
    n, fs, N = _check_n(n), check_fs(fs), _check_coef(N, "N")
    if N == 0:
        return np.zeros(n)
    return _as_generator(rng).standard_normal(n) * (N * math.sqrt(fs))


def flicker_fft_length(n: int, fs: float, f_low: float | None = None) -> int:
    """Period ``L`` (samples) of the circular process `bias_instability` synthesises for ``n`` samples.

    ``L`` is the smallest even 5-smooth length >= ``max(2 n, fs / f_low)``, so the lowest spectral line
    ``fs / L`` lies below ``1 / (2 n / fs)`` (below the record's inverse length) and below ``f_low``.
    """
    n, fs = _check_n(n), check_fs(fs)
    target = 2 * n
    if f_low is not None:
        f_low = _check_coef(f_low, "f_low")
        if f_low == 0:
            raise ValueError("f_low must be > 0 Hz (a 1/f spectrum down to 0 Hz has infinite power)")
        target = max(target, math.ceil(fs / f_low))
        if target > _MAX_FFT_LENGTH:
            raise ValueError(f"f_low = {f_low} Hz at fs = {fs} Hz needs an FFT of {target} points (more than "
                             f"{_MAX_FFT_LENGTH}); raise f_low")
    return 2 * scipy.fft.next_fast_len(-(-target // 2), real=True)


def flicker_line_spectrum(n: int, B: float, fs: float, f_low: float | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Spectral lines of the flicker (bias-instability) process generated for ``n`` samples.

    The two-sided PSD is IEEE Std 952's ``S(f) = B**2 / (2 pi f)`` for ``f_low <= |f| <= fs/2`` and 0
    elsewhere, sampled on the lines ``f_k = k fs / L`` (``L = flicker_fft_length(n, fs, f_low)``). With
    ``f_low=None`` every line k >= 1 is kept, i.e. ``f_low = fs / L``.

    Returns
    -------
    freqs : ndarray, shape (L/2,)
        Line frequencies ``f_k`` in Hz, k = 1..L/2.
    power : ndarray, shape (L/2,)
        Variance carried by each line with its negative-frequency twin, in rate unit**2:
        ``2 S(f_k) fs / L``, and ``S(fs/2) fs / L`` for the Nyquist line. ``power.sum()`` is the variance of
        the generated samples.
    """
    B = _check_coef(B, "B")
    length = flicker_fft_length(n, fs, f_low)
    k = np.arange(1, length // 2 + 1)
    freqs = k * (fs / length)
    power = (B * B / (2.0 * np.pi) * 2.0 / length) * (fs / freqs)
    power[-1] *= 0.5  # the Nyquist line has no negative-frequency twin
    if f_low is not None:
        power[freqs < f_low] = 0.0
    return freqs, power


def bias_instability(n: int, B: float, fs: float, rng: SeedLike, *, f_low: float | None = None) -> np.ndarray:
    """Bias instability: flicker (1/f) rate noise with IEEE Std 952 coefficient ``B``.

    White Gaussian Fourier coefficients are shaped to the two-sided PSD ``S(f) = B**2 / (2 pi f)`` on the
    lines of `flicker_line_spectrum` and inverse-FFT'd to a real, circularly stationary Gaussian process of
    period ``L >= 2 n``, of which the first ``n`` samples are returned. Inside the band the AVAR is the
    plateau ``(2 ln 2 / pi) B**2``, i.e. an ADEV floor of 0.664 B; it falls off for tau approaching
    ``1 / f_low`` and at tau of a few samples (see `NoiseModel.avar` for the exact value).

    Parameters
    ----------
    n : int
        Number of samples.
    B : float
        Bias-instability coefficient in the rate unit (deg/s; multiply by 3600 for deg/h).
    fs : float
        Sampling frequency in Hz.
    rng : int, SeedSequence or Generator
        Random source.
    f_low : float, optional
        Low cutoff of the 1/f band in Hz. Default: the lowest line ``fs / L``, about ``fs / (2 n)``.

    Returns
    -------
    ndarray, shape (n,)
        Rate noise, in the rate unit.
    """
    n, fs = _check_n(n), check_fs(fs)
    B = _check_coef(B, "B")
    if B == 0:
        return np.zeros(n)
    _, power = flicker_line_spectrum(n, B, fs, f_low)
    length = 2 * power.size
    # irfft's line k contributes (2/L) Re(Y_k e^{2 pi i jk/L}), of variance 2 E|Y_k|^2 / L^2, so an interior
    # line needs E|Y_k|^2 = L^2 power_k / 2, i.e. (a + ib) L sqrt(power_k) / 2; the real Nyquist line
    # contributes Y_{L/2} (-1)^j / L and needs Y = a L sqrt(power). Then Var(y) = power.sum().
    coeffs = np.zeros(power.size + 1, dtype=np.complex128)
    coeffs[1:] = _as_generator(rng).standard_normal(2 * power.size).view(np.complex128)
    scale = (0.5 * length) * np.sqrt(power)
    scale[-1] = length * math.sqrt(power[-1])
    coeffs[1:] *= scale
    coeffs[-1] = coeffs[-1].real
    return scipy.fft.irfft(coeffs, n=length, overwrite_x=True)[:n]


def rate_random_walk(n: int, K: float, fs: float, rng: SeedLike) -> np.ndarray:
    """Rate random walk of IEEE Std 952 coefficient ``K``: the cumulative sum of white increments.

    Each increment has variance ``K**2 / fs`` (the sampled Brownian motion of two-sided rate PSD
    ``(K / 2 pi)**2 / f**2``). The exact AVAR of the samples is ``K**2 tau / 3 + K**2 / (6 fs**2 tau)``
    (`avar_rate_random_walk_discrete`), tending to Table 1's ``K**2 tau / 3``.

    Parameters
    ----------
    n : int
        Number of samples.
    K : float
        Coefficient in rate unit / sqrt(s) (deg/s/sqrt(s); multiply by 216000 for deg/h/sqrt(h)).
    fs : float
        Sampling frequency in Hz.
    rng : int, SeedSequence or Generator
        Random source.

    Returns
    -------
    ndarray, shape (n,)
        Rate noise, in the rate unit; the walk starts at one increment from 0.
    """
    n, fs, K = _check_n(n), check_fs(fs), _check_coef(K, "K")
    if K == 0:
        return np.zeros(n)
    return np.cumsum(_as_generator(rng).standard_normal(n) * (K / math.sqrt(fs)))


def rate_ramp(n: int, R: float, fs: float, rng: SeedLike | None = None) -> np.ndarray:
    """Deterministic rate ramp ``y_k = R k / fs``; AVAR exactly ``R**2 tau**2 / 2``.

    Parameters
    ----------
    n : int
        Number of samples.
    R : float
        Slope in rate unit / s (deg/s**2); may be negative.
    fs : float
        Sampling frequency in Hz.
    rng : ignored
        Accepted for a uniform signature with the random terms.

    Returns
    -------
    ndarray, shape (n,)
        Rate, in the rate unit, starting at 0.
    """
    n, fs, R = _check_n(n), check_fs(fs), _check_coef(R, "R", signed=True)
    return np.arange(n) * (R / fs)


def gauss_markov(n: int, sigma: float, fs: float, rng: SeedLike, *, t_c: float) -> np.ndarray:
    """First-order Gauss-Markov (exponentially correlated) rate noise, sampled exactly.

    ``y_k = phi y_{k-1} + sigma sqrt(1 - phi**2) w_k`` with ``phi = exp(-1 / (fs t_c))`` and ``y_0`` drawn
    from the stationary law, so the samples have autocovariance ``sigma**2 exp(-|t| / t_c)`` from the first
    sample on.

    Parameters
    ----------
    n : int
        Number of samples.
    sigma : float
        Standard deviation of the process, in the rate unit.
    fs : float
        Sampling frequency in Hz.
    rng : int, SeedSequence or Generator
        Random source.
    t_c : float
        Correlation time in s (> 0).

    Returns
    -------
    ndarray, shape (n,)
        Rate noise, in the rate unit.
    """
    n, fs, sigma = _check_n(n), check_fs(fs), _check_coef(sigma, "gm_sigma")
    t_c = _check_coef(t_c, "gm_tau")
    if sigma == 0:
        return np.zeros(n)
    if t_c == 0:
        raise ValueError("gm_tau (the Gauss-Markov correlation time t_c) must be > 0 s when gm_sigma > 0")
    a = 1.0 / (fs * t_c)
    drive = _as_generator(rng).standard_normal(n) * (sigma * math.sqrt(-math.expm1(-2.0 * a)))
    drive[0] = drive[0] / math.sqrt(-math.expm1(-2.0 * a))
    import scipy.signal  # imported here: 0.6 s, and loading a generated data set needs only the models

    return scipy.signal.lfilter([1.0], [1.0, -math.exp(-a)], drive)


def constant_bias(n: int, bias: float, fs: float, rng: SeedLike | None = None) -> np.ndarray:
    """Constant bias ``y_k = bias`` (rate unit, may be negative); AVAR 0. ``fs`` and ``rng`` are unused."""
    n, _ = _check_n(n), check_fs(fs)
    return np.full(n, _check_coef(bias, "bias", signed=True))



def simulate_terms(model: NoiseModel, n: int, fs: float, rng: SeedLike) -> dict[str, np.ndarray]:
    """Each non-zero term of ``model`` generated separately, keyed as `NoiseModel.avar_terms`.

    Every stochastic term draws from its own child of ``rng`` (`_STOCHASTIC_TERMS` order), so the sum of the
    terms is `NoiseModel.simulate`'s output for the same seed.

    Examples
    --------
    >>> sorted(simulate_terms(NoiseModel(N=0.01, bias=1.0), 8, 100.0, rng=1))
    ['bias', 'white']
    """
    n, fs = _check_n(n), check_fs(fs)
    streams = dict(zip(_STOCHASTIC_TERMS, _as_generator(rng).spawn(len(_STOCHASTIC_TERMS)), strict=True))
    out: dict[str, np.ndarray] = {}
    if model.Q:
        out["quantization"] = quantization_noise(n, model.Q, fs, streams["quantization"])
    if model.N:
        out["white"] = white_noise(n, model.N, fs, streams["white"])
    if model.B:
        out["bias_instability"] = bias_instability(n, model.B, fs, streams["bias_instability"],
                                                   f_low=model.flicker_f_low)
    if model.K:
        out["rate_random_walk"] = rate_random_walk(n, model.K, fs, streams["rate_random_walk"])
    if model.gm_sigma:
        out["gauss_markov"] = gauss_markov(n, model.gm_sigma, fs, streams["gauss_markov"], t_c=model.gm_tau)
    if model.R:
        out["rate_ramp"] = rate_ramp(n, model.R, fs)
    if model.bias:
        out["bias"] = constant_bias(n, model.bias, fs)
    return out


# ------------------------------------------------------------------------------------------ MPU-9250
@dataclass(frozen=True)
class SimulatedIMU:
    """A simulated six-axis IMU record with its truth.

    Attributes
    ----------
    data : ndarray, shape (n, 6), float64
        Samples; columns as in `columns` (accelerometers in m/s**2, gyroscopes in deg/s, see `units`).
    fs : float
        Sampling frequency, Hz.
    seed : int
        Seed the record was generated from.
    models : dict of str to NoiseModel
        The true noise model of each column.
    units : dict of str to str
        Unit of each column.
    description : str
        Where every coefficient comes from, and which ones are assumptions.
    lsb : dict of str to float
        One ADC count in each column's unit.
    quantized : bool
        Whether `data` was rounded to whole counts.
    """

    columns: ClassVar[tuple[str, ...]] = ("ax", "ay", "az", "gx", "gy", "gz")
    data: np.ndarray
    fs: float
    seed: int
    models: Mapping[str, NoiseModel]
    units: Mapping[str, str]
    description: str
    lsb: Mapping[str, float] = field(default_factory=dict)
    quantized: bool = False

    @property
    def n_samples(self) -> int:
        """Number of samples (rows of `data`)."""
        return self.data.shape[0]

    def column(self, name: str) -> np.ndarray:
        """The samples of one column, e.g. ``"gz"``."""
        if name not in self.columns:
            raise ValueError(f"unknown column {name!r}; expected one of {self.columns}")
        return self.data[:, self.columns.index(name)]


# PS-MPU-9250A-01 rev 1.0 (paper NOTES.md): rate noise densities (one-sided), and ADC scale factors.
_GYRO_DENSITY = 0.01            # deg/s/sqrt(Hz)
_ACCEL_DENSITY = 300e-6 * G0    # m/s^2/sqrt(Hz)
_GYRO_LSB = 1.0 / INVENSENSE_LSB_PER_DPS  # deg/s per count at +-250 deg/s
_ACCEL_LSB = G0 / INVENSENSE_LSB_PER_G    # m/s^2 per count at +-2 g
_MPU9250_LSB: Mapping[str, float] = {**{f"a{a}": _ACCEL_LSB for a in "xyz"}, **{f"g{a}": _GYRO_LSB for a in "xyz"}}
# Paper Tables 2-3, raw data (units not printed; read as deg/h and mg, NOTES.md): assumed B coefficients.
_GYRO_BI_DEG_H = (16.046, 11.437, 9.544)
_ACCEL_BI_MG = (0.310, 0.131, 0.336)
# Assumed rate random walk (not in the datasheet or the paper), chosen so that K**2 tau / 3 overtakes the
# bias-instability plateau only at tau ~ 1e3 s (gyro 0.9-2.6 ks, accel 0.6-4 ks) in a 9-hour record.
_GYRO_RRW = 1.0e-4              # deg/s/sqrt(s) = 21.6 deg/h/sqrt(h)
_ACCEL_RRW = 6.0e-5             # m/s^2/sqrt(s)
# Assumed constant biases (illustrative), well inside the datasheet's initial tolerances: gyro ZRO +-5 deg/s
# (Table 1), accelerometer zero-g +-60 mg on x, y and +-80 mg on z (Table 2).
_GYRO_BIAS = (0.5, -0.3, 0.2)   # deg/s
_ACCEL_BIAS = (0.05, -0.03, 0.08)  # m/s^2, added to (0, 0, G0)


def mpu9250(n_samples: int = 3_240_000, fs: float = 100.0, seed: int = 0, *, quantize: bool = False
            ) -> SimulatedIMU:
    """A static MPU-9250 record (z axis up) with datasheet noise densities and stated assumptions.

    Coefficients, per axis:

    * N from the datasheet (InvenSense PS-MPU-9250A-01 rev 1.0) rate noise densities, gyro
      0.01 deg/s/sqrt(Hz) and accelerometer 300 ug/sqrt(Hz). A datasheet density is one-sided (its "total
      RMS noise 0.1 deg/s at 92 Hz" is 0.01 sqrt(92) = 0.096), whereas IEEE Std 952's N is the square root
      of the two-sided PSD, so ``N = density / sqrt(2)``: 0.00707 deg/s/sqrt(Hz) (0.424 deg/sqrt(h)) and
      0.00208 m/s**2/sqrt(Hz).
    * B: ASSUMED, not in the datasheet. The paper's raw-data bias instabilities (Tables 2-3, units not
      printed, read as deg/h and mg): gyro x/y/z 16.046/11.437/9.544 deg/h, accelerometer 0.310/0.131/0.336
      mg (1 mg = 9.80665e-3 m/s**2).
    * K: ASSUMED, not in the datasheet or the paper: gyro 1e-4 deg/s/sqrt(s) (21.6 deg/h/sqrt(h)),
      accelerometer 6e-5 m/s**2/sqrt(s), so that rate random walk rises above the bias-instability plateau
      only at tau of about 0.6-4 ks.
    * Constant bias: ASSUMED illustrative values, gyro (0.5, -0.3, 0.2) deg/s, accelerometer
      (0.05, -0.03, 0.08) m/s**2 (5, 3, 8 mg), inside the datasheet's initial tolerances (gyro ZRO +-5
      deg/s; zero-g +-60 mg on x, y, +-80 mg on z), plus gravity 9.80665 m/s**2 on z.
    * Q = 0, no ramp, no Gauss-Markov term.

    Parameters
    ----------
    n_samples : int
        Number of samples (default 3,240,000: 9 h at 100 Hz, the paper's N).
    fs : float
        Sampling frequency in Hz.
    seed : int
        Seed; each column draws from its own child of ``SeedSequence(seed)``.
    quantize : bool
        Round every sample to whole 16-bit ADC counts (1/131 deg/s, 1/16384 g) and return it in physical
        units. Rounding a noisy rate adds (to a very good approximation, the noise spanning many counts) white
        rate noise of variance ``lsb**2 / 12``: a contribution ``lsb**2 / (12 fs)`` to N**2, not to the
        angle-quantization Q. The truth in `models` includes it.

    Returns
    -------
    SimulatedIMU
        ``data`` of shape (n_samples, 6): ax, ay, az in m/s**2 and gx, gy, gz in deg/s.
    """
    n_samples, fs = _check_n(n_samples), check_fs(fs)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    models, lsb = dict(mpu9250_models(fs)), _MPU9250_LSB
    columns = SimulatedIMU.columns
    data = np.empty((n_samples, len(columns)))
    for j, name in enumerate(columns):
        data[:, j] = mpu9250_column(n_samples, fs, seed, name)
    if quantize:
        for j, name in enumerate(columns):
            counts = np.rint(data[:, j] / lsb[name])
            if np.any(np.abs(counts) > 32767):
                bad = int(np.argmax(np.abs(counts) > 32767))
                raise ValueError(f"column {name} exceeds the 16-bit range at sample index {bad}")
            data[:, j] = counts * lsb[name]
        models = dict(mpu9250_models(fs, quantize=True))
    units = {"ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "gx": "deg/s", "gy": "deg/s", "gz": "deg/s"}
    description = (
        f"Simulated static MPU-9250, {n_samples} samples at {fs} Hz, seed {seed}, z axis up. "
        "N from the datasheet PS-MPU-9250A-01 rev 1.0 noise densities (gyro 0.01 deg/s/sqrt(Hz), accel "
        "300 ug/sqrt(Hz)), taken as one-sided, so N = density/sqrt(2) (IEEE 952 two-sided). "
        "ASSUMED bias instability B from the paper's raw-data Tables 2-3 (read as deg/h and mg): gyro "
        "16.046/11.437/9.544 deg/h, accel 0.310/0.131/0.336 mg. ASSUMED rate random walk: gyro 1e-4 "
        "deg/s/sqrt(s), accel 6e-5 m/s^2/sqrt(s). ASSUMED constant biases (inside the datasheet's initial "
        "tolerances): gyro (0.5, -0.3, 0.2) deg/s, accel (0.05, -0.03, 0.08) m/s^2 plus 9.80665 m/s^2 gravity "
        "on z. Q = 0, no ramp, no Gauss-Markov."
        + (" Rounded to 16-bit ADC counts (1/131 deg/s, 1/16384 g); the rounding's white noise lsb^2/12 is "
           "included in N." if quantize else "")
    )
    return SimulatedIMU(data=data, fs=fs, seed=int(seed), models=models, units=units,
                        description=description, lsb=dict(lsb), quantized=quantize)


def mpu9250_models(fs: float = 100.0, *, quantize: bool = False) -> Mapping[str, NoiseModel]:
    """The true noise model of each column of `mpu9250` (they depend on neither the length nor the seed).

    Parameters
    ----------
    fs : float
        Sampling frequency in Hz (the rounding noise of ``quantize`` depends on it).
    quantize : bool
        Include the white noise of rounding to 16-bit counts, ``lsb**2 / (12 fs)`` added to N**2.

    Returns
    -------
    mapping of column name to NoiseModel
        ``ax ay az`` in m/s**2, ``gx gy gz`` in deg/s.

    Examples
    --------
    >>> models = mpu9250_models(100.0)
    >>> round(models["gz"].B * 3600, 3)  # deg/h, the paper's raw z-gyro value
    9.544
    """
    fs = check_fs(fs)
    gravity = (0.0, 0.0, G0)
    models: dict[str, NoiseModel] = {}
    for i, axis in enumerate("xyz"):
        models[f"a{axis}"] = NoiseModel(N=_ACCEL_DENSITY / math.sqrt(2.0), B=_ACCEL_BI_MG[i] * 1e-3 * G0,
                                        K=_ACCEL_RRW, bias=gravity[i] + _ACCEL_BIAS[i])
    for i, axis in enumerate("xyz"):
        models[f"g{axis}"] = NoiseModel(N=_GYRO_DENSITY / math.sqrt(2.0), B=_GYRO_BI_DEG_H[i] / 3600.0,
                                        K=_GYRO_RRW, bias=_GYRO_BIAS[i])
    if quantize:
        lsb = _MPU9250_LSB
        models = {name: replace(m, N=math.hypot(m.N, lsb[name] / math.sqrt(12.0 * fs))) for name, m in models.items()}
    return models


def mpu9250_column(n_samples: int, fs: float, seed: int, column: str) -> np.ndarray:
    """One column of ``mpu9250(n_samples, fs, seed).data``, generated alone (unquantized).

    Each column draws from its own child of ``SeedSequence(seed)``, so this is the same series as the column of
    the six-axis record, at a sixth of the cost.

    Examples
    --------
    >>> bool(np.array_equal(mpu9250_column(100, 100.0, 3, "gz"), mpu9250(100, 100.0, 3).column("gz")))
    True
    """
    columns = SimulatedIMU.columns
    if column not in columns:
        raise ValueError(f"unknown column {column!r}; expected one of {columns}")
    child = np.random.SeedSequence(int(seed)).spawn(len(columns))[columns.index(column)]
    return mpu9250_models(fs)[column].simulate(n_samples, fs, np.random.default_rng(child))
