"""Exact Allan curves (the AVAR of known noise terms, no sampling noise) and the pieces the tests of the automatic
fit (`imuavar.fit._auto`, `imuavar.fit._window`) check them with: a fitted value is then the truth to rounding,
so each rule is checked against a number derived from the rule, not from the code."""

from __future__ import annotations

import math

import numpy as np

from imuavar.accuracy import edf_greenhall
from imuavar.avar import AllanResult
from imuavar.fit._auto import fit_real
from imuavar.model import avar_model

EXACT_N, EXACT_FS = 2**20, 100.0


# scipy.optimize.brentq's stopping rule, as _WlsProblem.interval calls it: |x - root| <= xtol + rtol |x|
BRENTQ_XTOL, BRENTQ_RTOL = 2e-12, 1e-6


def _curve_at(m, fs: float, avar_of_tau) -> AllanResult:
    """The overlapping AllanResult of 2**20 samples at ``fs`` Hz at cluster sizes ``m``, holding
    ``avar_of_tau(m / fs)``."""
    from imuavar.avar import n_terms

    m = np.asarray(m, np.int64)
    tau = m / fs
    return AllanResult(tau=tau, m=m, avar=np.asarray(avar_of_tau(tau), float), n_terms=n_terms(EXACT_N, m, True),
                       method="overlapping", fs=fs, n_samples=EXACT_N, overlapping=True, grid="octave")


def _exact_curve(avar_of_tau) -> AllanResult:
    """The overlapping octave-grid AllanResult of 2**20 samples at 100 Hz holding ``avar_of_tau(tau)``."""
    from imuavar.avar import cluster_sizes

    return _curve_at(cluster_sizes(EXACT_N, "octave"), EXACT_FS, avar_of_tau)


def _gls_se(res: AllanResult, names, coefs: dict, k: str) -> float:
    """Standard error of term k's squared coefficient in the GLS fit of ``names`` with the estimators'
    covariance (`avar_covariance`) at the coefficients ``coefs``: (X' C**-1 X)**-1."""
    from imuavar.fit import avar_covariance
    from imuavar.model import term_basis

    x = term_basis(res.tau, list(names), fs=res.fs)
    cov = avar_covariance(res.m, res.n_samples, res.fs, **coefs)
    if coefs.get("R", 0.0) > 0:
        # the fit's stated weight of a ramp: the variance of a random-walk-FM point of the ramp's AVAR
        ramp = coefs["R"] ** 2 * res.tau**2 / 2.0
        edf = np.array([edf_greenhall(-2, 2, int(m), res.n_samples + 1, phase_model="sampled") for m in res.m])
        cov = cov + np.diag(2.0 * ramp**2 / edf)
    inv = np.linalg.inv(x.T @ np.linalg.solve(cov, x))
    return math.sqrt(inv[list(names).index(k), list(names).index(k)])


def _brackets_root(f, x: float) -> bool:
    """f changes sign within brentq's tolerance of x (f increasing)."""
    tol = BRENTQ_XTOL + BRENTQ_RTOL * abs(x)
    return f(x - tol) <= 0.0 <= f(x + tol)


def _outside_band(res: AllanResult, real, min_edf: float = 30.0) -> tuple[float, ...]:
    """The fitted taus where the full fitted model (`NoiseFit.predict`: terms, filter term, spectral features)
    leaves the data's 99 % chi-squared band, its EDF that of the noise type dominating the fitted terms there,
    among points of at least 30 EDF (the misfit rule of `imuavar.fit._window`)."""
    from imuavar.accuracy import chi2_interval
    from imuavar.model import dominant_alpha

    fit = real.fit
    keep = slice(real.window.first, real.window.last + 1)
    contributions = {("GM" if k == "GM_sigma" else k): v for k, v in fit.predict_terms(fit.tau).items()}
    gm_tau = fit.terms["GM_tau"].value if "GM_tau" in fit.terms else None
    alpha = dominant_alpha(fit.tau, contributions, gm_tau)
    edf = np.array([edf_greenhall(int(a), 2, int(m), res.n_samples + 1, overlapping=res.overlapping,
                                  phase_model="sampled") for a, m in zip(alpha, res.m[keep], strict=True)])
    band = chi2_interval(res.avar[keep], edf, 0.99)
    model = fit.predict(fit.tau)
    return tuple(float(t) for t in fit.tau[((model < band.low) | (model > band.high)) & (edf >= min_edf)])


def _hausman(res: AllanResult, a: int) -> float:
    """The stability statistic between the windows starting at a and a + 1 (module docstring of
    `imuavar.fit._window`), from the fits of the user's tau ranges [tau_a, inf) and [tau_(a+1), inf)."""
    fits = [fit_real(res, None, None, tau_range=(res.tau[b], math.inf)).fit for b in (a, a + 1)]
    (c_a, v_a), (c_b, v_b) = ((f.N**2, f.coef_cov[f.active.index("N"), f.active.index("N")]) for f in fits)
    return (c_a - c_b) ** 2 / (v_b - v_a)


def _decade_curve(m, **coefs) -> AllanResult:
    """The exact overlapping AVAR of `coefs` at cluster sizes m of 2**20 samples at 1 Hz (tau = m s)."""
    return _curve_at(m, 1.0, lambda tau: avar_model(tau, fs=1.0, **coefs))
