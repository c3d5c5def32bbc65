"""Where the noise model describes an Allan curve: the fitted tau window, and the misfit rule.

The generalised least-squares fit (`imuavar.fit`, weights from the model-implied covariance of Vaccaro & Zaki)
is efficient when the model holds, and arbitrary when it does not: on a real curve whose first cluster sizes
are shaped by a sensor's internal filter the short-tau points carry most of the weight (EDF ~ n) and,
strongly correlated with their neighbours, pull the whole curve to where the data are not (Peelle's
pertinent puzzle). The rule here:

**Window.** Points are left out at the short-tau end, where instrument effects the model lacks live (filters,
aliasing, high-frequency resonances). With ``a`` points left out and ``chi2(a)`` the generalised chi-squared of
the fit to the rest, the window minimises ``chi2(a) + c a`` over ``a`` (a leave-out test: a point is worth
leaving out only if that lowers the chi-squared by more than ``c``). Leaving out a point the model describes
lowers the chi-squared by a chi2(1) variable; ``c`` is its upper ``alpha / n_points`` quantile (Bonferroni,
alpha = 0.05 by default: 10.9 for 54 points), so on a curve the model describes the window keeps every point
with probability about 1 - alpha, while a point shaped by a filter (chi-squared contributions in the
thousands) is always left out. The long-tau end is kept: the model has terms for what happens there
(K, R, and a Gauss-Markov term when a likelihood-ratio test at 0.01 asks for it: chi2 lower by 9.2 for its two
parameters).

**Stability.** The leave-out test judges all coefficients at once, at a level shared by every point of the
curve; an effect fading out at the window's start (a resonance's ringing, an IIR filter's tail) can leave a
point whose misfit is below that level yet moves N, the most precise term, by a few of its standard errors
(20 Hz resonance records: N covered by 40 % of its 68 % intervals). So N is tested against the window starting
one point later: the two are nested estimates, efficient under the model, so their difference has the
variance ``var_b - var_a`` (Hausman, Econometrica 46, 1978), and ``(c_a - c_b)**2 / (var_b - var_a)`` (c = N**2)
is chi2(1) under the model. Above its 5 % quantile the start moves one point later and the test is repeated.
On a curve the model describes the window moves with probability 0.05 (by one point, which keeps N unbiased).
A start the test accepts (or may not move: untestable, or the last allowed) can still carry a bias of about one
standard error (below the test's power): the same pair estimates it, ``(c_a - c_b)**2 - (var_b - var_a)``
being unbiased for the squared bias of ``c_a`` relative to ``c_b``; its positive part
(`WindowChoice.start_bias_var`) joins N's variance (`imuavar.fit._auto.fit_real`).
Where the model holds the statistic is chi2(1) and, given that the test accepts (below 3.84), this adds
``E[(X - 1)+ | X <= 3.84] (var_b - var_a) = 0.27 (var_b - var_a)`` on average.
The statistic's variance is the model's: `imuavar.fit._auto.fit_real` does not test at points where spectral
features taken out reach 1 % of the curve, which also carry the error of that subtraction (there it moved
every ADIS16405 accelerometer window, ax's N by 10 %).

**Misfit.** In the chosen window the fit is a misfit when its chi-squared test fails (``p < 1e-3``) or the
model leaves the data's 99 % confidence band (per point, from the EDF) at two or more neighbouring points
with at least 30 EDF (where a GLS fit lands outside precise data: Peelle's puzzle).
Its intervals are then multiplied by the Birge ratio ``sqrt(chi2 / dof)`` (Birge 1932; the expansion factor
of CODATA adjustments), and when the model lies outside the band the values are marked as not a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._distributions import chi2_isf, chi2_sf
from ..accuracy._covariance import _kernel
from ..model import TERMS, term_basis
from ._curve import _alpha_from_slopes, _edf
from ._wls import _whitener, _WlsProblem

__all__ = ["MisfitReport", "WindowChoice", "choose_window", "misfit_report"]

MISFIT_P = 1e-3        # the chi-squared test of the final fit
BAND_CI = 0.99         # the data's per-point band the model must stay inside
BAND_RUN = 2           # this many neighbouring points outside the band make a misfit
BAND_MIN_EDF = 30.0    # ... among points this precise (few-EDF points are strongly correlated: the chi2 judges them)
GM_ALPHA = 0.01        # level of the likelihood-ratio test for a Gauss-Markov term (2 more parameters)
STABILITY_ALPHA = 0.05  # level of the test that N is stable against starting the window one point later


@dataclass(frozen=True)
class WindowChoice:
    """The fitted window ``[first, last]`` (indices into the curve) and why.

    ``score[a]`` is ``chi2 + penalty * a`` for ``a`` points left out (NaN where not evaluated); ``chi2`` and
    ``dof`` are those of the chosen window; ``gauss_markov`` whether the likelihood-ratio test asked for it.
    ``start_bias_var`` is the squared bias of N**2 at the chosen start estimated by the stability test's pair
    (u**4 s**2; 0 where not tested or not positive): `_stabilise`.
    """

    first: int
    last: int
    tau_min: float
    tau_max: float
    chi2: float
    dof: int
    penalty: float
    score: np.ndarray = field(repr=False)
    gauss_markov: bool = False
    gm_delta_chi2: float = math.nan
    stability_moves: int = 0
    stability_stat: float = math.nan
    start_bias_var: float = 0.0

    @property
    def p_value(self) -> float:
        return float(chi2_sf(self.chi2, self.dof)) if self.dof > 0 else 1.0


GM_MIN_FACTOR = 10.0  # a Gauss-Markov correlation time below 10 tau_min would model a filter, not a hump


def gm_testable(tau: np.ndarray, first: int, last: int, dof: int) -> bool:
    """Whether the window ``[first, last]`` has room for a hump: correlation times from 10 tau_min to tau_max,
    over at least a decade, and degrees of freedom left for its two parameters."""
    return dof > 2 and bool(tau[last] >= 10.0 * GM_MIN_FACTOR * tau[first])


def gm_grid(tau: np.ndarray) -> np.ndarray:
    """Correlation times (s) profiled for a Gauss-Markov term: from 10x the window's first tau to its last.

    A correlation time near the shortest taus makes the Gauss-Markov term a low-pass-filtered white noise: it
    would absorb a filter's shape and split the white noise between N and itself."""
    lo = min(GM_MIN_FACTOR * float(tau[0]), float(tau[-1]) / 10.0)
    return np.geomspace(lo, float(tau[-1]), 25)


FILTER = "F"  # a 1/tau**2 term of negative sign: white noise through a low-pass filter, beyond its support


class _Problem(_WlsProblem):
    """`imuavar.fit._wls._WlsProblem` with the filter term ``F``: AVAR ``-3 F**2 / tau**2`` (F**2 >= 0).

    White noise through any filter whose autocovariance ``R`` dies out within L samples has, at m >= L, the AVAR
    ``sum_k R(k) / m - (3 / (2 m**2)) sum_k |k| R(k)`` exactly (`imuavar.sensor_effects.avar_from_autocovariance`):
    the white-noise term plus a 1/tau**2 term, negative for a low-pass. With Q's positive 1/tau**2 beside it
    the fit has a 1/tau**2 term of either sign; F is left out of the covariance (it lowers the variance of the
    first points a little; leaving it out weights them a little less).
    """

    def _build_design(self, names, gm_tau):
        plain = [n for n in names if n != FILTER]
        base = term_basis(self.tau, plain, gm_tau, self.basis_fs)
        if FILTER not in names:
            return base
        cols, k = [], 0
        for n in names:
            if n == FILTER:
                cols.append(-3.0 / self.tau**2)
            else:
                cols.append(base[:, k])
                k += 1
        return np.column_stack(cols)


@dataclass
class _Curve:
    tau: np.ndarray
    avar: np.ndarray
    m: np.ndarray
    n_terms: np.ndarray
    n_samples: int
    fs: float
    overlapping: bool
    alpha: np.ndarray | None
    names: list[str]
    kernel: object = None
    filter_term: bool = True

    @property
    def model_names(self) -> list[str]:
        return list(self.names) + ([FILTER] if self.filter_term else [])

    def problem(self, first: int, last: int, gauss_markov: bool) -> _Problem:
        sl = slice(first, last + 1)
        tau = self.tau[sl]
        return _Problem(
            tau=tau, avar=self.avar[sl], m=self.m[sl], n_samples=self.n_samples, overlapping=self.overlapping,
            basis_fs=self.fs, kernel=self.kernel.window(first, last), covariance="model",
            alpha_data=None if self.alpha is None else self.alpha[sl],
            gm_grid=gm_grid(tau) if gauss_markov else None, max_iter=20)

    def chi2(self, first: int, last: int, gauss_markov: bool = False, warm: np.ndarray | None = None
             ) -> tuple[float, int, np.ndarray]:
        """Chi-squared and degrees of freedom of the GLS fit on [first, last] (terms at 0 dropped), and the
        covariance it converged to. ``warm``: a covariance of the same points to start from (the fit of a
        window one point wider converges in a few iterations from its own)."""
        prob = self.problem(first, last, gauss_markov)
        cov0 = self.cov0(prob, first, last) if warm is None else warm
        state, active = self.solve(prob, cov0, gauss_markov)
        n_par = len(active) + (1 if "GM" in active else 0)
        return float(state.chi2), int(prob.tau.size - n_par), state.weights_cov

    def cov0(self, prob: _Problem, first: int, last: int) -> np.ndarray:
        sl = slice(first, last + 1)
        alpha0 = self.alpha[sl] if self.alpha is not None else _alpha_from_slopes(prob.tau, prob.avar)
        return np.diag(2.0 * prob.avar**2 / _edf(alpha0, prob.m, self.n_samples, self.overlapping))

    def solve(self, prob: _Problem, cov0: np.ndarray, gauss_markov: bool):
        """GLS with the terms the non-negative fit puts at 0 dropped; the state and the active terms."""
        active = self.model_names + (["GM"] if gauss_markov else [])
        while True:
            state = prob.solve(active, cov0)
            zero = [k for k, v in enumerate(state.c) if v <= 0]
            if zero and len(zero) < len(active):
                active = [a for k, a in enumerate(active) if k not in zero]
                continue
            return state, active


def make_curve(result, avar: np.ndarray, *, names=("Q", "N", "B", "K", "R"), alpha_data=None,
               filter_term: bool = True) -> _Curve:
    """The fits of one axis' curve on windows of its grid, sharing the grid's covariance kernel."""
    curve = _Curve(tau=np.asarray(result.tau, float), avar=np.asarray(avar, float),
                   m=np.asarray(result.m, np.int64), n_terms=np.asarray(result.n_terms, np.int64),
                   n_samples=int(result.n_samples), fs=float(result.fs), overlapping=bool(result.overlapping),
                   alpha=alpha_data, names=[t for t in TERMS if t in names], filter_term=filter_term)
    curve.kernel = _kernel(tuple(curve.m.tolist()), tuple(curve.n_terms.tolist()), curve.n_samples, curve.fs,
                           curve.overlapping, True)
    return curve


def choose_window(result, avar: np.ndarray, *, names=("Q", "N", "B", "K", "R"), alpha_data=None,
                  alpha: float = 0.05, min_points: int = 8, gauss_markov: bool | None = None,
                  curve: _Curve | None = None, stabilise: bool | np.ndarray = True) -> WindowChoice:
    """Choose the fitted window of one axis' curve by the leave-out rule of the module docstring.

    Parameters
    ----------
    result : AllanResult
        Grid (m, n_terms, fs, n_samples, overlapping) of the curve.
    avar : ndarray
        The curve (u**2), e.g. with known spectral features already taken out.
    names : sequence of str
        Terms of the model.
    alpha_data : ndarray, optional
        Noise type per point from the raw samples (`imuavar.accuracy.noise_id`), for the first weights.
    alpha : float
        Family-wise level of the leave-out and Gauss-Markov tests.
    min_points : int
        Fewest points the window keeps.
    gauss_markov : bool, optional
        True/False forces the Gauss-Markov term in or out; None (default) tests for it in the chosen window.
    stabilise : bool or ndarray of bool
        Apply the stability step (module docstring); an array says at which points it may test (a start is
        moved past point ``a`` only where ``stabilise[a]``).
    """
    tau = np.asarray(result.tau, float)
    if curve is None:
        curve = make_curve(result, avar, names=names, alpha_data=alpha_data)
    n = tau.size
    last = n - 1
    penalty = float(chi2_isf(alpha / n, 1))
    # the window never starts past the curve's minimum: beyond it no white noise is left to fit
    a_max = max(0, min(int(np.argmin(avar * 1.0)), n - min_points))
    score = np.full(n, np.nan)
    chis: dict[int, tuple[float, int, np.ndarray]] = {}
    best, warm = math.inf, None
    for a in range(a_max + 1):
        if penalty * a >= best:
            break  # chi2 >= 0: no window leaving out a or more points can score lower
        # a Gauss-Markov term the caller asks for is in the model the leave-out test judges
        chi2_a, dof_a, cov_a = curve.chi2(a, last, gauss_markov=bool(gauss_markov), warm=warm)
        chis[a] = (chi2_a, dof_a, cov_a)
        warm = cov_a[1:, 1:]
        score[a] = chi2_a + penalty * a
        best = min(best, score[a])
    first = int(np.nanargmin(score))
    chi2, dof, cov = chis[first]
    use_gm, delta = False, math.nan
    threshold = float(chi2_isf(GM_ALPHA, 2))
    if gauss_markov:
        use_gm = True
    elif gauss_markov is None and gm_testable(tau, first, last, dof):
        # screen first with the five-term fit's weights held (a few NNLS solves); refit only a candidate
        prob = curve.problem(first, last, True)
        w = _whitener(cov)
        names_gm = [*curve.model_names, "GM"]
        screen = chi2 - min(prob.chi2_at(names_gm, w, math.log(t)) for t in prob.gm_grid)
        if screen > threshold:
            chi2_gm, dof_gm, _ = curve.chi2(first, last, gauss_markov=True, warm=cov)
            delta = chi2 - chi2_gm
            if delta > threshold:
                use_gm, chi2, dof = True, chi2_gm, dof_gm
        else:
            delta = screen
    moves, stat, bias_var = 0, math.nan, 0.0
    if np.any(stabilise):
        testable = np.broadcast_to(np.asarray(stabilise, bool), (n,))
        moves, stat, moved, bias_var = _stabilise(curve, first, last, use_gm, n - min_points, testable)
        if moves:
            first = moved
            chi2, dof, _ = curve.chi2(first, last, gauss_markov=use_gm)
    return WindowChoice(first=first, last=last, tau_min=float(tau[first]), tau_max=float(tau[last]), chi2=chi2,
                        dof=dof, penalty=penalty, score=score, gauss_markov=use_gm, gm_delta_chi2=delta,
                        stability_moves=moves, stability_stat=stat, start_bias_var=bias_var)


def _white_coefficient(curve: _Curve, first: int, last: int, gauss_markov: bool) -> tuple[float, float] | None:
    """N**2 and its variance from the GLS fit on [first, last]; None when the fit drops N."""
    prob = curve.problem(first, last, gauss_markov)
    state, active = curve.solve(prob, curve.cov0(prob, first, last), gauss_markov)
    if "N" not in active:
        return None
    k = active.index("N")
    return float(state.c[k]), float(state.cov_c[k, k])


def _stabilise(curve: _Curve, first: int, last: int, gauss_markov: bool, a_limit: int,
               testable: np.ndarray | None = None) -> tuple[int, float, int, float]:
    """The stability step of the window rule (module docstring): while N**2 from ``[first, last]`` and from
    ``[first + 1, last]`` differ by more than sampling allows nested estimates (Hausman's statistic
    ``(c_a - c_b)**2 / (var_b - var_a)`` above the chi2(1) quantile at `STABILITY_ALPHA`), start one point
    later, where ``testable`` allows it.

    Returns
    -------
    moves : int
        Points moved.
    stat : float
        The last statistic computed (NaN if none).
    start : int
        The new first index.
    bias_var : float
        At the final start, ``max(0, (c_a - c_b)**2 - (var_b - var_a))`` of the pair it starts: the squared
        difference of the nested estimates less its sampling part, unbiased for the squared bias of ``c_a``
        against the start one point later. It is estimated at an untestable start too (where the start may not
        move, its excess over sampling is still an error of N the model's variance leaves out); 0 when there is
        no later start within ``a_limit`` or either fit drops N.
    """
    crit = float(chi2_isf(STABILITY_ALPHA, 1))
    here = _white_coefficient(curve, first, last, gauss_markov)
    start, stat, nxt = first, math.nan, None
    while here is not None and start + 1 <= a_limit:
        nxt = _white_coefficient(curve, start + 1, last, gauss_markov)
        if nxt is None or nxt[1] <= here[1] or (testable is not None and not testable[start]):
            break
        stat = (here[0] - nxt[0]) ** 2 / (nxt[1] - here[1])
        if stat <= crit:
            break
        start, here, nxt = start + 1, nxt, None
    bias_var = 0.0
    if here is not None and nxt is not None and nxt[1] > here[1]:
        bias_var = max(0.0, (here[0] - nxt[0]) ** 2 - (nxt[1] - here[1]))
    return start - first, stat, start, bias_var


@dataclass(frozen=True)
class MisfitReport:
    """Goodness of fit of one axis in its window.

    ``p_value`` of the chi-squared test, ``birge`` ratio ``sqrt(chi2 / dof)``, ``outside`` the taus (s) where the
    model leaves the data's `BAND_CI` band, ``misfit`` (test failed or a run of `BAND_RUN` points outside)
    and ``outside_band`` (such a run exists: the values are then not a result).
    """

    chi2: float
    dof: int
    p_value: float
    birge: float
    outside: tuple[float, ...]
    misfit: bool
    outside_band: bool

    def describe(self) -> str:
        parts = [f"chi2 = {self.chi2:.1f} for {self.dof} degrees of freedom (p = {self.p_value:.1g}, Birge "
                 f"ratio {self.birge:.2f})"]
        if self.outside:
            parts.append(f"the model leaves the data's {BAND_CI:.0%} band at tau = "
                         + ", ".join(f"{t:.3g}" for t in self.outside[:6]) + (" ..." if len(self.outside) > 6 else "")
                         + " s")
        return "; ".join(parts)


def misfit_report(chi2: float, dof: int, tau: np.ndarray, model: np.ndarray, low: np.ndarray, high: np.ndarray,
                  edf: np.ndarray | None = None) -> MisfitReport:
    """Apply the misfit rule to a fit: ``model`` and the data's band ``[low, high]`` (AVAR, u**2) at ``tau``.

    With ``edf``, the band is judged at points with at least `BAND_MIN_EDF` degrees of freedom: neighbouring
    long-tau points of a log grid move together (one fluctuation leaves several outside their bands), and
    the chi-squared test, which knows their correlation, judges them.
    """
    p = float(chi2_sf(chi2, dof)) if dof > 0 else 1.0
    birge = math.sqrt(chi2 / dof) if dof > 0 else math.nan
    out = (model < low) | (model > high)
    if edf is not None:
        out &= np.asarray(edf) >= BAND_MIN_EDF
    run, longest = 0, 0
    for o in out:
        run = run + 1 if o else 0
        longest = max(longest, run)
    outside_band = longest >= BAND_RUN
    return MisfitReport(chi2=float(chi2), dof=int(dof), p_value=p, birge=birge,
                        outside=tuple(float(t) for t in np.asarray(tau)[out]),
                        misfit=bool(p < MISFIT_P or outside_band), outside_band=bool(outside_band))
