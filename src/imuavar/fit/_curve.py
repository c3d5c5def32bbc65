"""What every fitting method starts from: one axis' curve, the points chosen for the fit, and their EDF.

`choose_points` is where the averaging times a fit rests on are chosen (the user's ``tau_range``; the thinning
of a dense grid, `thin_grid`); each method then works on the `AxisCurve` it returns.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .. import units as _units
from ..accuracy import edf_greenhall
from ..avar import AllanResult
from ..model import TERMS, dominant_alpha
from ._results import Term

_NAN_RANGE = (math.nan, math.nan)
_ORDER = (*TERMS, "GM_sigma", "GM_tau")
#: Cluster sizes per decade a dense curve is thinned to before fitting (the density of the "log" grid).
FIT_PER_DECADE = 10


@dataclass(frozen=True, eq=False)
class AxisCurve:
    """One axis' AVAR curve at the points chosen for the fit, with what the fitters need to weigh them.

    ``tau`` (s), ``avar`` (u**2 after ``scale``), ``m`` and ``n_terms`` are the chosen points; ``alpha_data``
    their noise type from the data (`imuavar.accuracy.noise_id`) or None; ``notes`` say which points were
    left out and why.
    """

    tau: np.ndarray
    avar: np.ndarray
    m: np.ndarray
    n_terms: np.ndarray
    alpha_data: np.ndarray | None
    unit: str | None
    axis: int | None
    fs: float
    n_samples: int
    overlapping: bool
    estimator: str
    sampling: str
    notes: tuple[str, ...] = ()

    def edf(self, alpha: np.ndarray) -> np.ndarray:
        """Greenhall & Riley (2004) EDF at each point (`imuavar.accuracy.edf_greenhall`, d = 2)."""
        return _edf(alpha, self.m, self.n_samples, self.overlapping)

    def alpha(self) -> np.ndarray:
        """Noise type of each point: from the data if known, else from the curve's local slope."""
        return self.alpha_data if self.alpha_data is not None else _alpha_from_slopes(self.tau, self.avar)

    def fit_fields(self) -> dict:
        """The `NoiseFit` fields that describe the curve rather than the fit."""
        return dict(unit=self.unit, axis=self.axis, tau=self.tau, avar=self.avar, fs=self.fs,
                    n_samples=self.n_samples, estimator=self.estimator, sampling=self.sampling)

    def all_terms(self, fitted: Sequence[Term], names: Sequence[str]) -> tuple[Term, ...]:
        """``fitted`` plus a "not fitted" term for each of Q..R not in ``names``, in the usual order."""
        not_fitted = [Term(t, math.nan, math.nan, math.nan, _units.term_unit(t, self.unit), _NAN_RANGE,
                           "not fitted") for t in TERMS if t not in names]
        return tuple(sorted([*fitted, *not_fitted], key=lambda t: _ORDER.index(t.name)))


def choose_points(result: AllanResult, tau: np.ndarray, avar: np.ndarray, *, unit: str | None,
                  axis: int | None, alpha_data: np.ndarray | None, tau_range: tuple[float, float] | None,
                  sampling: str, notes: Sequence[str] = ()) -> AxisCurve:
    """The points of one axis' curve a fit uses: those with ``tau_range[0] <= tau <= tau_range[1]`` (s)."""
    m = np.asarray(result.m, dtype=np.int64)
    n_terms = np.asarray(result.n_terms, dtype=np.int64)
    notes = list(notes)
    if tau_range is not None:
        lo, hi = tau_range
        keep = (tau >= lo) & (tau <= hi)
        if not keep.any():
            raise ValueError(f"tau_range ({lo:g}, {hi:g}) s contains none of the curve's tau "
                             f"({tau[0]:g}..{tau[-1]:g} s)")
        if not keep.all():
            notes.append(range_note(tau, keep))
        tau, avar, m, n_terms = tau[keep], avar[keep], m[keep], n_terms[keep]
        alpha_data = None if alpha_data is None else alpha_data[keep]
    return AxisCurve(tau=tau, avar=avar, m=m, n_terms=n_terms, alpha_data=alpha_data, unit=unit, axis=axis,
                     fs=float(result.fs), n_samples=int(result.n_samples), overlapping=bool(result.overlapping),
                     estimator=result.method, sampling=sampling, notes=tuple(notes))


def range_note(tau: np.ndarray, keep: np.ndarray) -> str:
    """The note saying which points a user's tau range kept (``keep``: mask over ``tau``, s)."""
    return (f"fitted {int(keep.sum())} of {tau.size} points, tau in [{tau[keep][0]:g}, {tau[keep][-1]:g}] s "
            f"(tau_range); {int((~keep).sum())} points left out")


def thin_grid(result: AllanResult) -> tuple[AllanResult, str | None]:
    """``result`` at about `FIT_PER_DECADE` log-spaced cluster sizes if it has more than twice as many.

    A curve at every cluster size (``grid="all"``) has as many points as samples / 2; the model covariance of
    the weighted fit is quadratic in the number of points, and neighbouring points carry almost the same
    information. The sizes kept are those of the ``"log"`` grid over the same range (the nearest present, for
    an explicit grid), so a fit of an all-m curve costs what a fit on the log grid does. Returns the result
    unchanged and None, or the thinned result and a note saying so.
    """
    m = np.asarray(result.m, dtype=np.int64)
    lo, hi = math.log10(m[0]), math.log10(m[-1])
    n_points = max(int(math.floor((hi - lo) * FIT_PER_DECADE)) + 1, 2)
    target = np.unique(np.round(np.logspace(lo, hi, n_points)))
    if m.size <= 2 * target.size:
        return result, None
    right = np.clip(np.searchsorted(m, target), 1, m.size - 1)
    left = right - 1
    nearer_left = np.log(target / m[left]) <= np.log(m[right] / target)
    pick = np.unique(np.where(nearer_left, left, right))
    avar = np.asarray(result.avar)
    thinned = replace(result, tau=np.asarray(result.tau)[pick], m=m[pick], avar=avar[pick],
                      n_terms=np.asarray(result.n_terms)[pick])
    note = (f"fitted at {pick.size} of the curve's {m.size} cluster sizes, log-spaced at {FIT_PER_DECADE} per "
            "decade (a fit at every cluster size costs memory quadratic in their number and adds little)")
    return thinned, note


# --------------------------------------------------------------------------------------- validation
def check_curve(tau: np.ndarray, avar: np.ndarray, axis_label: str) -> None:
    bad = ~np.isfinite(avar)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"result.avar{axis_label} is not finite ({avar[i]}) at tau index {i} "
                         f"(tau = {tau[i]:g} s); {int(bad.sum())} non-finite points in all")
    if np.any(avar < 0):
        i = int(np.flatnonzero(avar < 0)[0])
        raise ValueError(f"result.avar{axis_label} is negative ({avar[i]}) at tau index {i} (tau = {tau[i]:g} s)")
    if np.all(avar == 0):
        raise ValueError(f"result.avar{axis_label} is zero at every tau: a constant signal has no noise terms "
                         "to fit")
    if np.any(avar == 0):
        i = int(np.flatnonzero(avar == 0)[0])
        raise ValueError(f"result.avar{axis_label} is zero at tau index {i} (tau = {tau[i]:g} s) but not "
                         "everywhere; a Gaussian noise model cannot produce that (periodic signal?)")


def check_result(result: AllanResult) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(result, AllanResult):
        raise TypeError(f"result must be an AllanResult (from imuavar.allan_variance), got "
                        f"{type(result).__name__}")
    tau = np.asarray(result.tau, dtype=float)
    avar = np.asarray(result.avar, dtype=float)
    if tau.ndim != 1 or tau.size == 0:
        raise ValueError(f"result.tau must be a non-empty 1-D array, got shape {tau.shape}")
    if avar.shape[0] != tau.size or avar.ndim not in (1, 2):
        raise ValueError(f"result.avar has shape {avar.shape}, expected ({tau.size},) or ({tau.size}, n_axes)")
    if np.any(~np.isfinite(tau)) or np.any(tau <= 0) or np.any(np.diff(tau) <= 0):
        raise ValueError("result.tau must be positive, finite and strictly increasing (s)")
    return tau, avar


def per_axis(value, n_axes: int, name: str) -> list:
    if isinstance(value, str) or value is None or np.ndim(value) == 0:
        return [value] * n_axes
    values = list(value)
    if len(values) != n_axes:
        raise ValueError(f"{name} has {len(values)} entries but the result has {n_axes} axes")
    return values


# ------------------------------------------------------------------------------------------- EDF
def _alpha_from_slopes(tau: np.ndarray, avar: np.ndarray) -> np.ndarray:
    """Power-law type per tau from the local log-log AVAR slope mu: alpha = -mu - 1, and 2 for mu < -1.5."""
    if tau.size < 2:
        return np.zeros(tau.size, dtype=np.int64)
    mu = np.gradient(np.log(avar), np.log(tau))
    alpha = np.clip(np.rint(-mu - 1.0), -2, 0).astype(np.int64)
    alpha[mu < -1.5] = 2
    return alpha


def alpha_from_model(basis: np.ndarray, c: np.ndarray, names: Sequence[str], tau: np.ndarray,
                     gm_tau: float | None) -> np.ndarray:
    """Power-law type of the term that contributes most to the fitted AVAR at each tau."""
    return dominant_alpha(tau, {name: basis[:, k] * c[k] for k, name in enumerate(names)}, gm_tau)


def _edf(alpha: np.ndarray, m: np.ndarray, n_samples: int, overlapping: bool) -> np.ndarray:
    """Greenhall & Riley (2004) EDF at each cluster size (`imuavar.accuracy.edf_greenhall`, d = 2)."""
    return np.array([_edf_at(int(a), int(mi), n_samples + 1, overlapping) for a, mi in zip(alpha, m, strict=True)])


@functools.lru_cache(maxsize=4096)
def _edf_at(alpha: int, m: int, n_phase: int, overlapping: bool) -> float:
    # the window search asks for the same (noise type, size) hundreds of times per axis
    return edf_greenhall(alpha, 2, m, n_phase, overlapping=overlapping, phase_model="sampled")
