"""Cubic B-spline basis: partition of unity, C² continuity, local support."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.chain.bspline import CubicBSpline, _local, basis_matrix, fit

unit = st.floats(0.0, 1.0, allow_nan=False)


@settings(max_examples=200)
@given(st.lists(unit, min_size=1, max_size=20), st.integers(1, 40))
def test_partition_of_unity_and_nonnegative(s, n):
    B = basis_matrix(np.array(s), n)
    assert np.allclose(B.sum(axis=1), 1.0, atol=1e-14)
    assert B.min() >= -1e-15
    for k in (1, 2, 3):
        assert np.allclose(basis_matrix(np.array(s), n, k).sum(axis=1), 0.0, atol=1e-9)


@settings(max_examples=50)
@given(st.integers(2, 30), st.integers(0, 2**32 - 1))
def test_c2_continuity_at_every_knot(n, seed):
    """At knot i the polynomial of interval i−1 (t = 1) meets that of interval i (t = 0)."""
    C = np.random.default_rng(seed).normal(size=(n + 3, 3))
    one, zero = np.array([1.0]), np.array([0.0])
    jumps = []
    for i in range(1, n):
        for k in range(4):
            left = _local(one, k)[0] @ C[i - 1 : i + 3]
            right = _local(zero, k)[0] @ C[i : i + 4]
            if k < 3:
                assert np.abs(left - right).max() < 1e-12
            else:
                jumps.append(np.abs(left - right).max())
    assert max(jumps) > 1e-6  # C² but not C³: the third derivative jumps


def test_derivatives_match_finite_differences():
    C = np.random.default_rng(0).normal(size=(13, 2))
    spline = CubicBSpline(C)
    s, h = (np.arange(10) + 0.37) / 10, 1e-6  # away from the knots, where q''' jumps
    for k in (1, 2):
        fd = (spline(s + h, k - 1) - spline(s - h, k - 1)) / (2 * h)
        assert np.allclose(spline(s, k), fd, atol=1e-4)


def test_local_support_one_control_point_moves_four_intervals():
    n = 10
    C = np.zeros((n + 3, 1))
    s = np.linspace(0, 1, 1001)
    for j in range(n + 3):
        D = C.copy()
        D[j] = 1.0
        moved = s[np.abs(CubicBSpline(D)(s)[:, 0]) > 0]
        lo, hi = max(0, j - 3) / n, min(n, j + 1) / n
        assert moved.min() >= lo - 1e-12 and moved.max() <= hi + 1e-12


def test_fit_reproduces_a_spline_and_meets_the_ends():
    n = 8
    C = np.random.default_rng(2).normal(size=(n + 3, 4))
    s = np.linspace(0, 1, 200)
    values = CubicBSpline(C)(s)
    assert np.allclose(fit(s, values, n), C, atol=1e-9)
    q0, q1 = np.ones(4), -np.ones(4)
    D = fit(s, values, n, q0, q1)
    assert np.allclose(CubicBSpline(D)(np.array([0.0, 1.0])), [q0, q1], atol=1e-12)


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        basis_matrix(np.array([1.5]), 4)
    with pytest.raises(ValueError, match="derivative"):
        basis_matrix(np.array([0.5]), 4, 4)
    with pytest.raises(ValueError, match="control points"):
        CubicBSpline(np.zeros((3, 2)))
