"""Fuzzy system on S: membership functions, regressor, centre-average defuzzifier."""

import math

import pytest

from passive_arm.controller.fuzzy import FuzzySystem, gaussian_membership

CENTERS = (-2.0, -1.0, 0.0, 1.0, 2.0)
WIDTHS = (0.5, 0.5, 0.5, 0.5, 0.5)


def test_gaussian_membership_values():
    assert gaussian_membership(1.0, 1.0, 0.3) == 1.0
    # One standard deviation away: exp(-1/2); symmetric about the centre.
    assert gaussian_membership(1.3, 1.0, 0.3) == pytest.approx(math.exp(-0.5))
    assert gaussian_membership(0.7, 1.0, 0.3) == pytest.approx(math.exp(-0.5))
    assert gaussian_membership(3.0, 1.0, 1.0) == pytest.approx(math.exp(-2.0))


def test_memberships_follow_the_set_order():
    fuzzy = FuzzySystem(CENTERS, WIDTHS)
    mu = fuzzy.memberships(1.0)
    assert mu[3] == 1.0  # P
    assert mu[2] == mu[4] == pytest.approx(math.exp(-2.0))
    assert max(range(5), key=lambda i: fuzzy.memberships(-2.2)[i]) == 0  # NL


@pytest.mark.parametrize("s", [-50.0, -2.0, -0.3, 0.0, 0.7, 1.5, 3.0, 80.0, 1e6])
def test_regressor_sums_to_one_and_is_positive(s):
    phi = FuzzySystem(CENTERS, WIDTHS).regressor(s)
    assert sum(phi) == pytest.approx(1.0, abs=1e-14)
    assert all(p >= 0.0 for p in phi)


def test_regressor_far_outside_goes_to_the_extreme_set():
    fuzzy = FuzzySystem(CENTERS, WIDTHS)
    # All Gaussians underflow to 0 here; the regressor still picks PL (and NL).
    assert fuzzy.memberships(1e3) == (0.0,) * 5
    assert fuzzy.regressor(1e3)[4] == pytest.approx(1.0)
    assert fuzzy.regressor(-1e3)[0] == pytest.approx(1.0)


def test_centre_average_defuzzifier_hand_computed():
    # Three sets at -1, 0, 1 with width 1, S = 0.5:
    # mu = exp(-1.125), exp(-0.125), exp(-0.125); theta = -2, 0, 4.
    fuzzy = FuzzySystem((-1.0, 0.0, 1.0), (1.0, 1.0, 1.0))
    a, b = math.exp(-1.125), math.exp(-0.125)
    expected = (-2.0 * a + 0.0 * b + 4.0 * b) / (a + 2.0 * b)
    assert fuzzy.output((-2.0, 0.0, 4.0), 0.5) == pytest.approx(expected, rel=1e-14)
    # numbers: a = 0.324652, b = 0.882497 -> (-0.649305 + 3.529988) / 2.089646
    assert expected == pytest.approx(1.378550, abs=1e-6)


def test_constant_theta_gives_that_constant():
    fuzzy = FuzzySystem(CENTERS, WIDTHS)
    for s in (-3.0, 0.1, 2.5):
        assert fuzzy.output((0.8,) * 5, s) == pytest.approx(0.8, rel=1e-14)


@pytest.mark.parametrize("centers, widths, name", [
    ((0.0, 1.0, 1.0), (1.0, 1.0, 1.0), "mf_center_3"),
    ((0.0, 1.0, 2.0), (1.0, 0.0, 1.0), "mf_width_2"),
    ((0.0, math.nan, 2.0), (1.0, 1.0, 1.0), "mf_center_2"),
    ((0.0, 1.0, 2.0), (1.0, 1.0, -3.0), "mf_width_3"),
    ((0.0, 1.0), (1.0,), "mf_width"),
])
def test_bad_sets_are_rejected_by_name(centers, widths, name):
    with pytest.raises(ValueError, match=name):
        FuzzySystem(centers, widths)
