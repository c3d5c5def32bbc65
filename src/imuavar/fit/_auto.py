"""One axis of a real record, fitted where the model holds: features out, window chosen, misfit judged.

`fit_real` chains the pieces:

1. narrow spectral features (`imuavar.signatures.spectral_features`) whose AVAR reaches 1 % of the curve
   are taken out of it (modelled: their realised AVAR is known from the periodogram);
2. the window is chosen by the leave-out rule (`imuavar.fit._window.choose_window`), with a Gauss-Markov
   term when the likelihood-ratio test asks for it, and its start moved later while N is not stable;
3. the generalised least-squares fit (`imuavar.fit.fit_noise`) in that window, N's interval widened by the
   start's squared bias the stability test's last pair estimates (`WindowChoice.start_bias_var`);
4. the misfit rule (`imuavar.fit._window.misfit_report`) against the data's 99 % band; under a misfit the
   68 % intervals are widened by the Birge ratio, and when the model leaves the band they are withheld.

Every step says what it did in `RealFit.findings`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import units as _units
from ..accuracy import chi2_interval, noise_id
from ..model import TERMS
from ..signatures import FilterSignature, SpectralFeatures, filter_signature, spectral_features
from . import _window as _tau_window
from ._curve import _edf, alpha_from_model
from ._results import RESOLVED_Z, FitWindow, NoiseFit, Term, birge_factor, dropped_note, interval_note, unresolved_label
from ._wls import GM_TAU_NOTE, _whitener

FEATURE_SHARE = 0.01   # features whose AVAR reaches 1 % of the curve at some tau are taken out


@dataclass(frozen=True, eq=False)
class RealFit:
    """`fit_real`'s result: the fit (intervals already widened or withheld under a misfit), the window, the
    features taken out, the filter signature, the misfit report and the findings (level, message)."""

    fit: NoiseFit
    window: _tau_window.WindowChoice
    features: SpectralFeatures
    signature: FilterSignature
    misfit: _tau_window.MisfitReport
    findings: tuple[tuple[str, str], ...]
    feature_avar: np.ndarray


def _widen(term: Term, factor: float) -> Term:
    if not math.isfinite(term.value):
        return term
    low = term.value - factor * (term.value - term.low)
    high = term.value + factor * (term.high - term.value)
    return replace(term, low=max(low, 0.0), high=high)


def _start_bias_factor(bias_var: float, fit: NoiseFit, active: list[str]) -> float:
    """The factor ``sqrt(1 + bias_var / var(N**2))`` on N's interval half-widths: the stability test's estimate
    of the start's squared bias (`imuavar.fit._window.WindowChoice.start_bias_var`) joined to the sampling
    variance of N**2 from the final fit (1 when there is none; to first order it scales N's own interval)."""
    if not bias_var > 0 or "N" not in active:
        return 1.0
    var = float(fit.coef_cov[active.index("N"), active.index("N")])
    return math.sqrt(1.0 + bias_var / var) if var > 0 else 1.0


def _withhold(term: Term) -> Term:
    if not math.isfinite(term.value):
        return term
    note = "; ".join(x for x in (term.note, "MISFIT: the model leaves the data's band; not a result") if x)
    return replace(term, low=math.nan, high=math.nan, note=note)


def _final_fit(curve: _tau_window._Curve, first: int, last: int, gm: bool, unit: str | None, method: str
               ) -> tuple[NoiseFit, float, np.ndarray, tuple[list[str], np.ndarray, float | None]]:
    """The GLS fit in the window, every term with its 68 % interval (as `imuavar.fit.fit_noise` makes them);
    also the filter term's squared coefficient (u**2 s**2; 0 if none or not resolved), the noise type
    (rate-PSD exponent) that dominates the fitted model at each tau, and the fitted model (active terms with
    the filter term, squared coefficients, Gauss-Markov correlation time)."""
    prob = curve.problem(first, last, gm)
    state, active = curve.solve(prob, curve.cov0(prob, first, last), gm)
    c, gm_tau = state.c, state.gm_tau
    basis = prob.design(active, gm_tau)
    model = basis @ c
    share = basis * c[None, :] / model[:, None]
    se = np.sqrt(np.diag(state.cov_c))
    nan_range = (math.nan, math.nan)
    terms, notes = [], []
    for name in [*TERMS, *(["GM"] if gm else [])]:
        label = "GM_sigma" if name == "GM" else name
        t_unit = _units.term_unit(label, unit)
        if name not in curve.names and name != "GM":
            terms.append(Term(label, math.nan, math.nan, math.nan, t_unit, nan_range, "not fitted"))
            continue
        if name not in active:
            k_new = len(active)
            trial = [*active, name]
            if name == "GM":  # no correlation time to bound its standard deviation at
                hi = math.nan
            else:
                hi = math.sqrt(prob.interval(trial, np.append(c, 0.0), gm_tau, k_new)[1])
            why = dropped_note("the best non-negative fit puts it at 0", bounded=math.isfinite(hi))
            terms.append(Term(label, math.nan, 0.0, hi, t_unit, nan_range, why))
            if name == "GM":
                terms.append(Term("GM_tau", math.nan, math.nan, math.nan, "s", nan_range, why))
            continue
        k = active.index(name)
        big = share[:, k] >= 0.2
        rng = (float(prob.tau[big].min()), float(prob.tau[big].max())) if big.any() else nan_range
        lo2, hi2 = prob.interval(active, c, gm_tau, k)
        note = "" if big.any() else "contributes < 20 % of the AVAR at every tau"
        z = float(c[k] / se[k]) if se[k] > 0 else math.inf
        if z < RESOLVED_Z:
            note = "; ".join(x for x in (note, unresolved_label(z)) if x)
        terms.append(Term(label, math.sqrt(c[k]), math.sqrt(lo2), math.sqrt(hi2), t_unit, rng, note, z=z))
        if name == "GM":
            lo_t, hi_t = prob.gm_tau_interval(active, _whitener(state.weights_cov), gm_tau, state.chi2)
            note = GM_TAU_NOTE
            if math.isnan(lo_t) or math.isnan(hi_t):
                sides = [side for side, bound in (("lower", lo_t), ("upper", hi_t)) if math.isnan(bound)]
                note += f"; it never does on the {' and '.join(sides)} side{'s' * (len(sides) > 1)}: unbounded there"
                lo_t = 0.0 if math.isnan(lo_t) else lo_t
                hi_t = math.inf if math.isnan(hi_t) else hi_t
            terms.append(Term("GM_tau", gm_tau, lo_t, hi_t, "s", rng, note))
    filter_c = 0.0
    if _tau_window.FILTER in active:
        k = active.index(_tau_window.FILTER)
        # a filter term within 2 standard errors of 0 is fitted but not reported: white noise alone gives one
        filter_c = float(c[k]) if se[k] > 0 and c[k] / se[k] >= RESOLVED_Z else 0.0
    dof = prob.tau.size - len(active) - (1 if "GM" in active else 0)
    fit = NoiseFit(method="wls", term_list=tuple(terms), unit=unit, axis=None, notes=tuple(notes),
                   tau=prob.tau, avar=prob.avar, model_avar=model, chi2=float(state.chi2), dof=int(dof),
                   covariance="model", active=tuple(a for a in active if a != _tau_window.FILTER),
                   coef_cov=state.cov_c, fs=curve.fs, n_samples=curve.n_samples, estimator=method, sampling="point")
    plain = [a for a in active if a != _tau_window.FILTER]
    keep_cols = [k for k, a in enumerate(active) if a != _tau_window.FILTER]
    alpha_model = alpha_from_model(basis[:, keep_cols], c[keep_cols], plain, prob.tau, gm_tau)
    return fit, filter_c, alpha_model, (list(active), np.asarray(c, float), gm_tau)


def _fit_window(window: _tau_window.WindowChoice, tau: np.ndarray, feats: SpectralFeatures, filter_c: float,
                report: _tau_window.MisfitReport, automatic: bool, findings: list[tuple[str, str]],
                start_factor: float = 1.0) -> FitWindow:
    """The `FitWindow` a `NoiseFit` carries: the range fitted, what was left out or modelled and why, the
    misfit verdict and what it and the start's bias (``start_factor`` on N, `_start_bias_factor`) did to the
    intervals."""
    left_out = []
    if window.first > 0:
        why = ("the model cannot describe them (leave-out test)" if automatic else "below tau_range (the user's "
               "--tau-min)")
        if automatic and window.stability_moves:
            why += f"; the last {window.stability_moves} by the stability test (N not stable against a later start)"
        left_out.append(f"tau {tau[0]:.3g}-{tau[window.first - 1]:.3g} s ({window.first} points): {why}")
    if window.last < tau.size - 1:
        left_out.append(f"tau {tau[window.last + 1]:.4g}-{tau[-1]:.4g} s ({tau.size - 1 - window.last} points): "
                        "above tau_range (the user's --tau-max)")
    modelled = []
    if feats.features:
        modelled.append(f"spectral lines/narrow humps at {feats.describe()} (their AVAR from the periodogram, "
                        "taken out of the curve)")
    if filter_c > 0:
        modelled.append("a low-pass filter's negative 1/tau**2 term")
    if window.gauss_markov:
        modelled.append("a first-order Gauss-Markov term")
    intervals = interval_note(report.misfit, report.outside_band, report.birge, start_factor)
    return FitWindow(tau_min=window.tau_min, tau_max=window.tau_max, chosen="auto" if automatic else "tau_range",
                     left_out=tuple(left_out), modelled=tuple(modelled), misfit=report.misfit,
                     outside_band=report.outside_band, p_value=report.p_value, birge=report.birge,
                     outside_tau=report.outside, intervals=intervals, start_factor=start_factor,
                     findings=tuple(findings))


def fit_real(result, y: np.ndarray | None, unit: str | None, *, tau_range: tuple[float, float] | None = None,
             alpha_data: np.ndarray | None = None, terms=("Q", "N", "B", "K", "R"),
             gauss_markov: bool | None = None) -> RealFit:
    """Fit one axis (1-D `AllanResult` ``result`` of rate samples ``y``) the way a real sensor needs.

    ``tau_range`` overrides the window (the features are still taken out and the misfit still judged).
    Without ``y`` (the curve alone) no spectral feature can be found and the filter's signature in the
    samples is not looked for (the 1/tau**2 filter term is still fitted). ``gauss_markov``: None lets the
    likelihood-ratio test decide, True/False forces the term in or out.
    """
    tau, avar = np.asarray(result.tau, float), np.asarray(result.avar, float)
    fs = float(result.fs)
    findings: list[tuple[str, str]] = []
    if y is None:
        signature = FilterSignature(lag1=math.nan, standard_error=math.nan, filtered=False)
        feats = SpectralFeatures(features=(), freqs=np.zeros(0), excess=np.zeros(0), fs=fs,
                                 n_samples=int(result.n_samples), false_alarm=math.nan)
    else:
        y = np.asarray(y, dtype=float)
        signature = filter_signature(y)
        feats = spectral_features(y, fs, min_share=FEATURE_SHARE, tau=tau, avar=avar)
    f_avar = feats.avar(tau)
    corrected = avar - f_avar
    if np.any(corrected <= 0.05 * avar):
        findings.append(("note", f"spectral features at {feats.describe()} left in the curve: taking them out "
                                 "would leave less than 5 % of it at some tau"))
        feats = replace(feats, features=(), freqs=np.zeros(0), excess=np.zeros(0))
        f_avar, corrected = np.zeros_like(avar), avar
    elif feats.features:
        share = f_avar / avar
        k = int(np.argmax(share))
        findings.append(("note", f"spectral lines/narrow humps at {feats.describe()} modelled from the "
                                 f"periodogram (up to {share[k]:.0%} of the AVAR, at tau = {tau[k]:.3g} s) and "
                                 "taken out of the curve before the fit"))
    if alpha_data is None and y is not None:
        alpha_data = np.asarray(noise_id(y, result.m, fs).alpha)
    names = [t for t in TERMS if t in terms]
    curve = _tau_window.make_curve(result, corrected, names=names, alpha_data=alpha_data)
    if tau_range is None:
        # the stability test's variance (Hausman's var_b - var_a) is the model's; where the spectral features
        # taken out matter (FEATURE_SHARE of the curve) a point also carries their subtraction's error
        window = _tau_window.choose_window(result, corrected, names=names, alpha_data=alpha_data, curve=curve,
                                           gauss_markov=gauss_markov, stabilise=f_avar < FEATURE_SHARE * avar)
        if window.first > 0:
            reason = f"the model cannot describe them (leave-out test, chi2 drop per point > {window.penalty:.1f})"
            if signature.filtered:
                reason += f"; {signature.describe()}"
            findings.append(("note", f"fitted tau {window.tau_min:.3g}-{window.tau_max:.4g} s; the {window.first} "
                                     f"shortest taus ({tau[0]:.3g}-{tau[window.first - 1]:.3g} s) left out: "
                                     f"{reason}"))
        if window.stability_moves:
            findings.append(("note", f"window start moved {window.stability_moves} point(s) later, to "
                                     f"{window.tau_min:.3g} s: N there differed from N with the start one point "
                                     "earlier by more than sampling allows nested windows (stability test)"))
        if gauss_markov is not None:
            findings.append(("note", "a first-order Gauss-Markov term fitted, as asked for (--gauss-markov on)"
                             if gauss_markov else "no Gauss-Markov term, as asked for (--gauss-markov off)"))
        elif window.gauss_markov:
            findings.append(("note", "a first-order Gauss-Markov term added (likelihood-ratio test: chi2 "
                                     f"lower by {window.gm_delta_chi2:.1f})"))
    else:
        keep_idx = np.flatnonzero((tau >= tau_range[0]) & (tau <= tau_range[1]))
        if keep_idx.size == 0:
            raise ValueError(f"tau_range {tau_range} s contains none of the curve's tau ({tau[0]:g}..{tau[-1]:g} s)")
        first, last = int(keep_idx[0]), int(keep_idx[-1])
        chi2, dof, _ = curve.chi2(first, last)
        window = _tau_window.WindowChoice(first, last, float(tau[first]), float(tau[last]), chi2, dof, math.nan,
                                          np.full(tau.size, np.nan), gauss_markov=bool(gauss_markov))
    lo, hi = window.tau_min, window.tau_max
    keep = (tau >= lo) & (tau <= hi)

    def judged(gm: bool):
        """`_final_fit` in the window with or without the Gauss-Markov term, and the misfit rule's verdict on it:
        the band the data would have if the fitted model held (EDF from the noise type that dominates the model
        at each tau: a mis-identified type from a short record's few averages would make it far too narrow)."""
        final = _final_fit(curve, window.first, window.last, gm, unit, result.method)
        fit, alpha_model = final[0], final[2]
        edf = _edf(alpha_model, np.asarray(result.m)[keep], int(result.n_samples), bool(result.overlapping))
        band = chi2_interval(avar[keep], edf, _tau_window.BAND_CI)
        report = _tau_window.misfit_report(fit.chi2, fit.dof, tau[keep], fit.model_avar + f_avar[keep], band.low,
                                           band.high, edf=edf)
        return final, report

    (fit, filter_c, _, fitted), report = judged(window.gauss_markov)
    hint = ""
    if (report.misfit and gauss_markov is None and not window.gauss_markov
            and _tau_window.gm_testable(tau, window.first, window.last, window.dof)):
        # the likelihood-ratio test on the generalised chi2 can miss a hump the curve shows plainly (under
        # strongly correlated errors a five-term fit may pass the chi2 and leave the data's band). Adopting the
        # term on a misfit is not safe: on the simulator it also turns the band's rare false alarms at short tau
        # into short-lived Gauss-Markov terms that bias B, so the user is told and decides
        alt, alt_report = judged(True)
        if not alt_report.misfit and "GM" in alt[0].active:
            # the band is also left by chance (misfit rate 1.25 % on the ideal records, 0.98 % pooled over single
            # effects: figures/real_effects_validation.md), and following the hint then biases B (helper probe8)
            hint = (f"; with a first-order Gauss-Markov term (correlation time {alt[0].terms['GM_tau'].value:.3g} s) "
                    "the model holds: if the sensor has such a hump, --gauss-markov on fits it (the term moves the "
                    "other values; about 1 record in 100 without a hump leaves the band too)")
    active_fit, c_fit, _ = fitted
    start_factor = _start_bias_factor(window.start_bias_var, fit, active_fit)
    if start_factor > 1.0:
        fit = replace(fit, term_list=tuple(_widen(t, start_factor) if t.name == "N" else t
                                           for t in fit.term_list))
        findings.append(("note", f"N's 68 % interval widened by {start_factor:.3g}: N from the window's start and "
                                 "from one point later differ by more than sampling explains (their excess over "
                                 "sampling, an estimate of the start's squared bias, joined to N's variance)"))
    if filter_c > 0:
        deficit = 3.0 * filter_c / lo**2 / float(fit.model_avar[0] + 3.0 * filter_c / lo**2)
        findings.append(("note", f"the curve's 1/tau**2 term is negative (a low-pass filter's signature, "
                                 f"modelled): at tau = {lo:.3g} s the AVAR is {deficit:.1%} below the white-noise "
                                 "line"))
    if report.misfit:
        if report.outside_band:
            terms_out = tuple(_withhold(t) for t in fit.term_list)
            findings.append(("warning", f"MISFIT: {report.describe()}; the fitted values are not a result and "
                                        f"their intervals are withheld{hint}"))
        else:
            factor = birge_factor(report.birge)
            terms_out = tuple(_widen(t, factor) for t in fit.term_list)
            findings.append(("warning", f"MISFIT: {report.describe()}; the 68 % intervals are widened by the "
                                        f"Birge ratio {factor:.2f}{hint}"))
        fit = replace(fit, term_list=terms_out)
    fit = replace(fit, window=replace(_fit_window(window, tau, feats, filter_c, report, tau_range is None, findings,
                                                  start_factor),
                                      feature_avar=tuple(float(v) for v in f_avar[keep]) if feats.features else (),
                                      filter_c=float(c_fit[active_fit.index(_tau_window.FILTER)])
                                      if _tau_window.FILTER in active_fit else 0.0,
                                      feature_freqs=tuple(float(f) for f in feats.freqs),
                                      feature_power=tuple(float(p) for p in feats.excess)))
    return RealFit(fit=fit, window=window, features=feats, signature=signature, misfit=report,
                   findings=tuple(findings), feature_avar=f_avar)
