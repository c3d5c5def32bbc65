"""The uncertainty of choosing the window on the same data: a model-selection term for every interval.

The automatic window (`imuavar.fit._window.choose_window`) is chosen on the curve it then fits, and the
short-tau points it keeps are where instrument effects the model lacks (a filter's or a resonance's exact
shape) fade out: a systematic error too small for the leave-out test to see (a bias of ``b`` standard errors
raises the chi-squared by about ``b**2``) still moves a term estimated as precisely as N by that much, and
which point the window starts at is itself a random outcome. An interval conditional on the chosen window
ignores both (``make validate-real``, 40 records each: N's 68 % intervals covered 43 % of the resonance
records and 47 % of the random combinations, robust z spread 2.0 and 1.5).

Leaving out point ``i`` is the same generalised least-squares model as fitting it exactly with one more
parameter, so the windows ``[a, last]`` are nested models of the curve and their Akaike weights
``w_a ~ exp(-(chi2_a + 2 a) / 2)`` say how well each is supported (Akaike 1973; Burnham & Anderson, *Model
Selection and Multimodel Inference*, 2nd ed. 2002, sec. 2.9). The model-selection part of the variance of the
chosen window ``b``'s squared coefficient ``c`` is the weighted squared difference from the other windows'
(Buckland, Burnham & Augustin, Biometrics 53, 1997; Burnham & Anderson eq. 6.12) *less the part sampling
alone gives it*: the windows share their points, and for nested efficient estimates ``var(c_a - c_b) =
|var_a - var_b|`` (Hausman, Econometrica 46, 1978), which on a curve the model describes is all of the
difference (the plain weighted sum widened the intervals there too: N covered 80-87 % on the ideal and
Bartlett-filter records)::

    s**2 = max(0, sum_a w_a ((c_a - c_b)**2 - |var_a - var_b|))

(truncated at 0 like a between-study variance, DerSimonian & Laird 1986). `selection_spread` returns it for
each term's coefficient (``s / (2 sqrt(c_b))``, delta method), which `fit_real` adds in quadrature to each
side of the term's interval. Every window is fitted with the chosen fit's covariance (evaluated at its model
over the wider grid) and its Gauss-Markov correlation time held: the covariance only weights the fits, and
the spread is a difference of estimates made with the same weights.
"""

from __future__ import annotations

import math

import numpy as np

from ._window import _Curve
from ._wls import _gls_nnls, _whitener

#: Akaike's penalty per parameter; a left-out point is one parameter (its value fitted exactly).
AKAIKE_PER_POINT = 2.0
#: Windows whose Akaike weight is below this fraction of the best one's are not fitted (exp(-13.8 / 2)).
MIN_RELATIVE_WEIGHT = 1e-3


def selection_spread(curve: _Curve, first: int, last: int, active: list[str], c: np.ndarray,
                     gm_tau: float | None, a_max: int) -> tuple[dict[str, float], dict[int, float]]:
    """Model-selection spread (module docstring) of the coefficients of the fit of ``active`` with squared
    coefficients ``c`` on ``[first, last]``, over window starts ``0 .. a_max``.

    Returns the spread of each active term's coefficient (in the coefficient's unit; a term a window's non-
    negative fit puts at 0 counts as 0 there), and the Akaike weight of every window start fitted (starts
    whose weight is below `MIN_RELATIVE_WEIGHT` of the best are not).
    """
    a_max = max(int(a_max), first)
    prob = curve.problem(0, last, False)
    cov = prob.weights_cov(active, c, gm_tau)
    design = prob.design(active, gm_tau)
    n_par = len(active) + (1 if "GM" in active else 0)
    coef: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    score: dict[int, float] = {}

    def fit(a: int) -> float:
        ca, cov_a, chi2 = _gls_nnls(design[a:], prob.avar[a:], _whitener(cov[a:, a:]))
        coef[a] = (ca, np.diag(cov_a))
        score[a] = chi2 + AKAIKE_PER_POINT * (a + n_par)
        return score[a]

    cut = -2.0 * math.log(MIN_RELATIVE_WEIGHT)
    best = fit(first)
    for step in (-1, 1):
        a = first + step
        while 0 <= a <= a_max:
            s = fit(a)
            best = min(best, s)
            if s > best + cut:
                break
            a += step
    low = min(score.values())
    raw = {a: math.exp(-0.5 * (s - low)) for a, s in score.items()}
    total = sum(raw.values())
    weights = {a: w / total for a, w in raw.items()}
    c_b, v_b = coef[first]
    # the squared difference of nested estimates less the part sampling alone gives it (Hausman)
    excess = sum(w * ((coef[a][0] - c_b) ** 2 - np.abs(coef[a][1] - v_b)) for a, w in weights.items())
    spread = {}
    for k, name in enumerate(active):
        theta_b = math.sqrt(max(float(c_b[k]), 0.0))
        spread[name] = math.sqrt(max(float(excess[k]), 0.0)) / (2.0 * theta_b) if theta_b > 0 else 0.0
    return spread, weights
