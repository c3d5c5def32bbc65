"""Generalised least squares of all terms at once (method ``"wls"`` of `imuavar.fit.fit_noise`).

The AVAR is linear in the squared coefficients ``c = (Q**2, N**2, B**2, K**2, R**2)``, so ``c`` is found by
non-negative least squares (Lawson & Hanson NNLS) in the metric whitened by the covariance of the AVAR
estimates. That covariance is, by default, the exact Gaussian covariance of the estimator at every pair of
cluster sizes implied by the fitted model itself (`imuavar.accuracy.avar_covariance`; the approach of
Vaccaro & Zaki, IEEE TIM 61(3) 2012, who fit with the covariance of overlapping AVAR estimates), iterated to
convergence; the first iteration weighs each point by its own variance from its equivalent degrees of freedom
(Greenhall & Riley 2004, `imuavar.accuracy.edf_greenhall`, for the noise type identified at each tau). With
``covariance="diagonal"`` the weights stay EDF-only (correlations between cluster sizes ignored). Terms the
non-negative fit puts at 0 are dropped and said so; every coefficient has a 68 % interval from the same
covariance (`NoiseFit`). The fitted curve is by default the exact AVAR of the point-sampled process
(``sampling="point"``, `imuavar.model.avar_model` with ``fs``), which departs from Table 1 only within a few
samples (bias instability: +18.9 % at one sample); ``sampling="integral"`` uses Table 1 as it stands.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from .. import units as _units
from .._distributions import chi2_sf
from ..accuracy._covariance import _STRUCTURE_TERMS, _CovarianceKernel, _kernel
from ..model import term_basis as _basis
from ._curve import _NAN_RANGE, AxisCurve, _alpha_from_slopes, _edf, alpha_from_model
from ._results import RESOLVED_Z, NoiseFit, Term, dropped_note, unresolved_label

#: The Gauss-Markov part of the weights is evaluated at correlation times rounded to this many per decade: the
#: covariance only weights the fit, a correlation time within 7 % (half a step) changes it by less than that,
#: and its lag sums are then computed once per grid value instead of at every profiled correlation time
#: (a Gauss-Markov record's fit 356 s -> 12 s, the same estimates to 0.01 % of the truth; docs/realfit-notes.md).
GM_WEIGHT_STEPS_PER_DECADE = 16


#: What the Gauss-Markov correlation time's interval is (its Term's note, in either fit's terms)
GM_TAU_NOTE = "interval where the profiled chi**2 rises by 1; the other intervals carry its error"

#: Step in log T of the central difference for the model's derivative in the Gauss-Markov correlation time: the
#: columns are smooth in log T, so the difference's truncation (step**2) and round-off (1e-16 / step) are both
#: far below the 1e-6 to which the intervals are solved.
_LOG_T_STEP = 1e-4


def _weights_gm_tau(gm_tau: float) -> float:
    step = GM_WEIGHT_STEPS_PER_DECADE
    return float(10.0 ** (round(math.log10(gm_tau) * step) / step))


def fit_wls(curve: AxisCurve, names: Sequence[str], *, covariance: str = "model", gauss_markov: bool = False,
            min_z: float = 0.0, max_iter: int = 20) -> NoiseFit:
    """Fit every term in ``names`` (and a Gauss-Markov term) to ``curve`` at once (module docstring)."""
    tau, m, n_terms = curve.tau, curve.m, curve.n_terms
    kernel = None
    if covariance == "model":
        kernel = _kernel(tuple(m.tolist()), tuple(n_terms.tolist()), curve.n_samples, curve.fs, curve.overlapping,
                         ("B" in names) or gauss_markov)
    problem = _WlsProblem(tau=tau, avar=curve.avar, m=m, n_samples=curve.n_samples, overlapping=curve.overlapping,
                          basis_fs=curve.fs if curve.sampling == "point" else None, kernel=kernel,
                          covariance=covariance, alpha_data=curve.alpha_data,
                          gm_grid=np.geomspace(tau[0], tau[-1], 25) if gauss_markov else None,
                          max_iter=max_iter)
    terms, wls_notes, extra = _fit_wls(problem, curve.unit, list(names), gauss_markov, min_z)
    return NoiseFit(method="wls", term_list=curve.all_terms(terms, names), notes=curve.notes + tuple(wls_notes),
                    model_avar=extra["model"], chi2=extra["chi2"], dof=extra["dof"], covariance=covariance,
                    active=extra["active"], coef_cov=extra["coef_cov"], **curve.fit_fields())


def _whitener(cov: np.ndarray) -> np.ndarray:
    """W with W cov W' = I (symmetric inverse square root; eigenvalues below 1e-12 of the largest clipped)."""
    d = np.sqrt(np.diag(cov))
    if not (np.all(np.isfinite(d)) and d.max() > 0):
        raise ValueError("the AVAR covariance of the fitted model is zero or not finite")
    d = np.maximum(d, d.max() * 1e-150)  # a point the model gives no variance gets a huge, finite weight
    corr = cov / np.outer(d, d)
    lam, vec = np.linalg.eigh(0.5 * (corr + corr.T))
    lam = np.maximum(lam, lam.max() * 1e-12)
    return (vec / np.sqrt(lam)) @ vec.T / d[None, :]


def _gls_nnls(x: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """NNLS of the whitened system; returns c, the covariance of c (zero rows/cols for c = 0) and chi**2."""
    xw, yw = w @ x, w @ y
    norm = np.linalg.norm(xw, axis=0)
    norm[norm == 0] = 1.0
    c_scaled, _ = scipy.optimize.nnls(xw / norm, yw, maxiter=50 * x.shape[1])
    # a whitened contribution below 1e-9 of the data's norm is round-off of the solver, not a term
    c_scaled[c_scaled <= 1e-9 * np.linalg.norm(yw)] = 0.0
    c = c_scaled / norm
    resid = yw - xw @ c
    cov = np.zeros((x.shape[1], x.shape[1]))
    act = c > 0
    if act.any():
        a = xw[:, act] / norm[act]
        inv = np.linalg.pinv(a.T @ a)
        cov[np.ix_(act, act)] = inv / np.outer(norm[act], norm[act])
    return c, cov, float(resid @ resid)


@dataclass
class _WlsState:
    names: list[str]
    c: np.ndarray
    cov_c: np.ndarray
    chi2: float
    gm_tau: float | None
    weights_cov: np.ndarray


@dataclass
class _WlsProblem:
    """One axis' curve with everything the generalised least-squares iterations need."""

    tau: np.ndarray
    avar: np.ndarray
    m: np.ndarray
    n_samples: int
    overlapping: bool
    basis_fs: float | None
    kernel: _CovarianceKernel | None
    covariance: str
    alpha_data: np.ndarray | None
    gm_grid: np.ndarray | None
    max_iter: int
    _designs: dict = field(default_factory=dict, repr=False, compare=False)

    def design(self, names: Sequence[str], gm_tau: float | None) -> np.ndarray:
        """The model's columns at this curve's taus (read-only: each is formed once; the iterations, the
        intervals and the Gauss-Markov profile ask for the same ones hundreds of times)."""
        key = (tuple(names), gm_tau)
        basis = self._designs.get(key)
        if basis is None:
            basis = self._build_design(names, gm_tau)
            basis.setflags(write=False)
            self._designs[key] = basis
        return basis

    def _build_design(self, names: Sequence[str], gm_tau: float | None) -> np.ndarray:
        return _basis(self.tau, names, gm_tau, self.basis_fs)

    def weights_cov(self, names: Sequence[str], c: np.ndarray, gm_tau: float | None) -> np.ndarray:
        """Covariance of the AVAR points implied by the model ``c`` (full, or its EDF diagonal)."""
        basis = self.design(names, gm_tau)
        if self.covariance == "diagonal":
            alpha = (self.alpha_data if self.alpha_data is not None
                     else alpha_from_model(basis, c, names, self.tau, gm_tau))
            return np.diag(2.0 * (basis @ c) ** 2 / _edf(alpha, self.m, self.n_samples, self.overlapping))
        full = dict(zip(names, c, strict=True))
        struct = np.array([full.get(k, 0.0) for k in _STRUCTURE_TERMS])
        gm = (full["GM"], _weights_gm_tau(gm_tau)) if full.get("GM", 0.0) > 0 else None
        cov = self.kernel.covariance(struct, ramp=full.get("R", 0.0), gm=gm)
        if full.get("R", 0.0) > 0:
            # A deterministic ramp has no variance of its own, so a curve it dominates would be weighted as
            # exact; give its AVAR the variance of a random-walk-FM point of the same size instead (a
            # measured "ramp" is a slow random drift).
            ramp = full["R"] * self.tau**2 / 2.0
            cov = cov + np.diag(2.0 * ramp**2 / _edf(np.full(self.tau.size, -2), self.m, self.n_samples,
                                                        self.overlapping))
        return cov

    def gls(self, names: Sequence[str], w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float | None]:
        gm_tau = self.profile_gm_tau(names, w) if "GM" in names else None
        c, cov_c, chi2 = _gls_nnls(self.design(names, gm_tau), self.avar, w)
        return c, cov_c, chi2, gm_tau

    def solve(self, names: list[str], cov0: np.ndarray) -> _WlsState:
        """Iterate: weights from the covariance of the current model, GLS-NNLS, until the fit is stable."""
        cov, cov_good, c_old = cov0, cov0, None
        for _ in range(self.max_iter):
            c, _, _, gm_tau = self.gls(names, _whitener(cov))
            if not np.any(c > 0):
                # correlated weights can make every term's whitened projection negative; keep the last
                # weights that gave a fit (the first, diagonal ones always do for a positive curve)
                cov = cov_good
                break
            cov_good = cov
            cov = self.weights_cov(names, c, gm_tau)
            if c_old is not None and np.allclose(c, c_old, rtol=1e-6, atol=0.0):
                break
            c_old = c
        # the reported fit and its covariance use the weights of the converged model
        c, cov_c, chi2, gm_tau = self.gls(names, _whitener(cov))
        return _WlsState(list(names), c, cov_c, chi2, gm_tau, cov)

    def jacobian(self, names: Sequence[str], c: np.ndarray, gm_tau: float | None) -> np.ndarray:
        """The model's derivatives at ``c``: the design's columns (in the squared coefficients) and, with a
        Gauss-Markov term of positive variance, a last column in its log correlation time (central difference).

        The correlation time is estimated from the same curve (profiled), so the linear coefficients' errors
        include its own: the Gauss-Newton covariance of a separable nonlinear least-squares fit (Golub &
        Pereyra 1973) takes the inverse of the whitened Jacobian's normal matrix over all parameters, not over
        the linear ones at the profiled value.
        """
        design = self.design(names, gm_tau)
        if gm_tau is None or "GM" not in names:
            return design
        k = list(names).index("GM")
        if not c[k] > 0:
            return design
        up = self.design(names, gm_tau * math.exp(_LOG_T_STEP))[:, k]
        down = self.design(names, gm_tau * math.exp(-_LOG_T_STEP))[:, k]
        return np.column_stack([design, c[k] * (up - down) / (2.0 * _LOG_T_STEP)])

    def se_at(self, names: Sequence[str], c: np.ndarray, gm_tau: float | None, k: int, value: float) -> float:
        """Standard error of the k-th squared coefficient if it were ``value`` (the others as in ``c``), the
        Gauss-Markov correlation time free (`jacobian`)."""
        trial = c.copy()
        trial[k] = value
        w = _whitener(self.weights_cov(names, trial, gm_tau))
        xw = w @ self.jacobian(names, trial, gm_tau)
        norm = np.linalg.norm(xw, axis=0)
        norm[norm == 0] = 1.0
        inv = np.linalg.pinv((xw / norm).T @ (xw / norm))
        return math.sqrt(max(float(inv[k, k]), 0.0)) / norm[k]

    def interval(self, names: Sequence[str], c: np.ndarray, gm_tau: float | None, k: int) -> tuple[float, float]:
        """68 % interval of the k-th squared coefficient by inverting the +-1 se test: the values x with
        ``|c_k - x| <= se(x)``, se evaluated with the model's covariance at x.

        The AVAR's variance grows with the terms, so this interval reaches further above the estimate than
        below it, as the skewed sampling distribution of a coefficient set by few-EDF points needs; the
        plug-in ``c_k +- se(c_k)`` is too short on the side where the truth more often is.
        """
        ck = float(c[k])
        se0 = self.se_at(names, c, gm_tau, k, ck)
        if se0 == 0.0:
            return ck, ck

        def above(x: float) -> float:
            return x - ck - self.se_at(names, c, gm_tau, k, x)

        def below(x: float) -> float:
            return ck - x - self.se_at(names, c, gm_tau, k, x)

        hi = ck + se0
        for _ in range(60):
            if above(hi) >= 0:
                break
            hi = ck + 2.0 * (hi - ck)
        # brentq's default absolute tolerance (2e-12) is in the squared coefficient's unit: a K**2 of 1e-11
        # (deg/s)**2/s would be located to within its own width. The tolerance is the interval's, so the bounds
        # do not depend on the unit the data are in
        xtol = 1e-6 * se0
        hi = scipy.optimize.brentq(above, ck, hi, xtol=xtol, rtol=1e-6) if above(hi) >= 0 else math.inf
        # at x = 0 the model may have no variance left at all; 1e-9 c_k is 0 for a 68 % interval
        x_min, lo = 1e-9 * ck, 0.0
        if below(x_min) > 0:
            lo = scipy.optimize.brentq(below, x_min, ck, xtol=xtol, rtol=1e-6)
        return lo, hi

    def chi2_at(self, names: Sequence[str], w: np.ndarray, log_t: float) -> float:
        return _gls_nnls(self.design(names, math.exp(log_t)), self.avar, w)[2]

    def profile_gm_tau(self, names: Sequence[str], w: np.ndarray) -> float:
        """Correlation time minimising the GLS chi**2 (grid search, then bounded refinement in log T)."""
        log_grid = np.log(self.gm_grid)
        values = np.array([self.chi2_at(names, w, v) for v in log_grid])
        k = int(np.argmin(values))
        lo, hi = log_grid[max(k - 1, 0)], log_grid[min(k + 1, log_grid.size - 1)]
        res = scipy.optimize.minimize_scalar(lambda v: self.chi2_at(names, w, v), bounds=(lo, hi),
                                             method="bounded", options={"xatol": 1e-4})
        return float(math.exp(res.x)) if res.fun <= values[k] else float(self.gm_grid[k])

    def gm_tau_interval(self, names: Sequence[str], w: np.ndarray, t_best: float, chi2_best: float
                        ) -> tuple[float, float]:
        """Where the profiled chi**2 rises by 1 on either side of the best correlation time (NaN if never)."""
        def excess(v: float) -> float:
            return self.chi2_at(names, w, v) - chi2_best - 1.0

        x0, out = math.log(t_best), []
        for limit in (math.log(self.tau[0]) - 3.0, math.log(self.tau[-1]) + 3.0):
            grid = np.linspace(x0, limit, 40)
            vals = np.array([excess(v) for v in grid])
            hit = np.flatnonzero(vals > 0)
            if hit.size == 0:
                out.append(math.nan)
            else:
                k = int(hit[0])
                out.append(math.exp(scipy.optimize.brentq(excess, grid[k - 1], grid[k])) if k > 0 else t_best)
        return out[0], out[1]


def check_enough_points(n_points: int, names: Sequence[str], gauss_markov: bool) -> None:
    """Raise a ValueError when a curve of ``n_points`` cannot determine the model's parameters."""
    active = list(names) + (["GM"] if gauss_markov else [])
    n_params = len(active) + (1 if gauss_markov else 0)
    if n_points < n_params:
        raise ValueError(f"the curve has {n_points} points, fewer than the {n_params} parameters of the model "
                         f"({', '.join(active)}{' and its correlation time' if gauss_markov else ''}); use more "
                         "cluster sizes or fewer terms")


def _fit_wls(problem: _WlsProblem, unit: str | None, names: list[str], gauss_markov: bool, min_z: float
             ) -> tuple[list[Term], list[str], dict]:
    tau, avar = problem.tau, problem.avar
    notes: list[str] = []
    alpha0 = problem.alpha_data if problem.alpha_data is not None else _alpha_from_slopes(tau, avar)
    cov0 = np.diag(2.0 * avar**2 / _edf(alpha0, problem.m, problem.n_samples, problem.overlapping))
    active = list(names) + (["GM"] if gauss_markov else [])
    check_enough_points(tau.size, names, gauss_markov)
    dropped: dict[str, tuple[str, float]] = {}
    while True:
        state = problem.solve(active, cov0)
        se = np.sqrt(np.diag(state.cov_c))
        zero = [k for k, v in enumerate(state.c) if v <= 0]
        if zero and len(zero) < len(active):
            bounds = {k: math.sqrt(problem.interval(active, state.c, state.gm_tau, k)[1]) for k in zero}
            for k in sorted(zero, reverse=True):
                dropped[active[k]] = (dropped_note("the best non-negative fit puts it at 0 (the data do not "
                                                   "support it)"), bounds[k])
                del active[k]
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(se > 0, state.c / se, np.inf)
        k = int(np.argmin(z))
        if len(active) > 1 and z[k] < min_z:
            bound = math.sqrt(problem.interval(active, state.c, state.gm_tau, k)[1])
            dropped[active[k]] = (dropped_note(f"not resolved, its squared coefficient is {z[k]:.2f} standard "
                                               f"errors from 0 (< min_z = {min_z:g})"), bound)
            del active[k]
            continue
        break
    c, cov_c = state.c, state.cov_c
    if not np.any(c > 0):
        raise ValueError("no non-negative combination of the model's terms fits this curve")
    se = np.sqrt(np.diag(cov_c))
    basis = problem.design(active, state.gm_tau)
    model = basis @ c
    share = basis * c[None, :] / model[:, None]
    terms: list[Term] = []
    for name in list(names) + (["GM"] if gauss_markov else []):
        label = "GM_sigma" if name == "GM" else name
        if name not in active:
            reason, bound = dropped.get(name, ("dropped", math.nan))
            terms.append(Term(label, math.nan, 0.0, bound, _units.term_unit(label, unit), _NAN_RANGE, reason))
            if name == "GM":
                terms.append(Term("GM_tau", math.nan, math.nan, math.nan, "s", _NAN_RANGE, reason))
            notes.append(f"{label}: {reason}")
            continue
        k = active.index(name)
        big = share[:, k] >= 0.2
        rng = (float(tau[big].min()), float(tau[big].max())) if big.any() else _NAN_RANGE
        caveats = [] if big.any() else ["contributes < 20 % of the AVAR at every tau"]
        zk = c[k] / se[k] if se[k] > 0 else math.inf
        if zk < RESOLVED_Z:
            caveats.append(unresolved_label(zk))
        lo2, hi2 = problem.interval(active, c, state.gm_tau, k)
        terms.append(Term(label, math.sqrt(c[k]), math.sqrt(lo2), math.sqrt(hi2), _units.term_unit(label, unit),
                          rng, "; ".join(caveats), z=zk))
        if caveats:
            notes.append(f"{label}: {'; '.join(caveats)}")
        if name == "GM":
            lo_t, hi_t = problem.gm_tau_interval(active, _whitener(state.weights_cov), state.gm_tau, state.chi2)
            terms.append(Term("GM_tau", state.gm_tau, lo_t, hi_t, "s", rng, GM_TAU_NOTE))
    dof = tau.size - len(active) - (1 if "GM" in active else 0)
    if dof > 0:
        p = float(chi2_sf(state.chi2, dof))
        if p < 1e-3:
            notes.append(f"model misfit: chi2 = {state.chi2:.1f} for {dof} degrees of freedom (p = {p:.1e}); the "
                         "intervals assume the model is right and are not inflated")
    extra = {"chi2": state.chi2, "dof": dof, "active": tuple(active), "coef_cov": cov_c, "model": model}
    return terms, notes, extra
