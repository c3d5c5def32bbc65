"""The chi-squared and gamma tail functions the fits and intervals use, from `scipy.special`.

They are the functions `scipy.stats.chi2` and `scipy.stats.gamma` evaluate (``chdtrc``, ``chdtri``,
``gammaincinv``, ``gammainccinv``), without importing `scipy.stats`, which costs about 0.6 s at the start of
every ``imuavar`` command. Arguments are in the domain the callers guarantee (degrees of freedom > 0,
probabilities in (0, 1)); outside it the special functions return NaN.
"""

from __future__ import annotations

import numpy as np
import scipy.special


def chi2_sf(x, df):
    """P(X > x) for X chi-squared with ``df`` degrees of freedom (`scipy.stats.chi2.sf`).

    Examples
    --------
    >>> round(float(chi2_sf(3.841458820694124, 1)), 6)
    0.05
    """
    return scipy.special.chdtrc(df, x)


def chi2_isf(q, df):
    """The x with P(X > x) = ``q`` for X chi-squared with ``df`` degrees of freedom (`scipy.stats.chi2.isf`).

    Examples
    --------
    >>> round(float(chi2_isf(0.05, 1)), 6)
    3.841459
    """
    return scipy.special.chdtri(df, q)


def chi2_ppf(p, df):
    """The x with P(X <= x) = ``p`` for X chi-squared with ``df`` degrees of freedom (`scipy.stats.chi2.ppf`).

    Examples
    --------
    >>> round(float(chi2_ppf(0.95, 2)), 6)
    5.991465
    """
    return 2.0 * scipy.special.gammaincinv(np.asarray(df) / 2.0, p)


def gamma_isf(q, a, scale=1.0):
    """The x with P(X > x) = ``q`` for X gamma-distributed with shape ``a`` and ``scale``
    (`scipy.stats.gamma.isf`).

    Examples
    --------
    >>> round(float(gamma_isf(0.5, 1.0)), 6)  # the exponential distribution's median, ln 2
    0.693147
    """
    return scipy.special.gammainccinv(a, q) * scale
