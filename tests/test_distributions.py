"""`imuavar._distributions` evaluates the tails the fits and intervals use without importing scipy.stats: each must
be the very number scipy.stats returns (the same special function, so equal to the last bit), over the domain
the callers use (degrees of freedom from 1 to 1e6, probabilities from 1e-12 to 1 - 1e-12)."""

import numpy as np
import scipy.stats
from hypothesis import given, settings
from hypothesis import strategies as st

from imuavar import _distributions as d

DF = st.floats(0.5, 1e6)
PROB = st.floats(1e-12, 1 - 1e-12)


@settings(max_examples=200, deadline=None)
@given(df=DF, x=st.floats(0.0, 1e7))
def test_chi2_sf_is_scipy_stats(df, x):
    assert d.chi2_sf(x, df) == scipy.stats.chi2.sf(x, df)


@settings(max_examples=200, deadline=None)
@given(df=DF, q=PROB)
def test_chi2_isf_and_ppf_are_scipy_stats(df, q):
    assert d.chi2_isf(q, df) == scipy.stats.chi2.isf(q, df)
    assert d.chi2_ppf(q, df) == scipy.stats.chi2.ppf(q, df)


@settings(max_examples=200, deadline=None)
@given(a=st.floats(1.0, 1e4), q=PROB)
def test_gamma_isf_is_scipy_stats(a, q):
    assert d.gamma_isf(q, a, scale=1.0 / a) == scipy.stats.gamma.isf(q, a, scale=1.0 / a)


def test_arrays_broadcast_as_scipy_stats():
    df = np.array([1.0, 2.5, 40.0, 3e5])
    q = np.array([[0.16], [0.84]])
    np.testing.assert_array_equal(d.chi2_ppf(q, df), scipy.stats.chi2.ppf(q, df))
    np.testing.assert_array_equal(d.gamma_isf(1e-6, df, scale=1.0 / df),
                                  scipy.stats.gamma.isf(1e-6, df, scale=1.0 / df))



def test_gamma_isf_default_scale_is_scipy_stats():
    # scale 1 when not given, as scipy.stats.gamma (the exponential distribution's median is ln 2)
    assert d.gamma_isf(0.5, 1.0) == scipy.stats.gamma.isf(0.5, 1.0)
    np.testing.assert_array_equal(d.gamma_isf(1e-6, np.array([1.0, 7.5])), scipy.stats.gamma.isf(1e-6, [1.0, 7.5]))
