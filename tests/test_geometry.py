"""Safe linear constraints imply the nonlinear ones they replace, for every yaw in the interval."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steprot.errors import ConfigError
from steprot.geometry.constraints import (
    adapted_distance,
    check_interval,
    com_box_margin,
    critical_interval,
    leg_crossing_margin,
    rectangle_margin,
    reduced_sizes,
    safe_margin,
)
from steprot.geometry.footprints import overlap_depth, rectangle_gap

L_FOOT, W_FOOT = 0.25, 0.125  # Table I
FOOT = {"length": L_FOOT, "width": W_FOOT}
L_BOX, W_BOX = 0.30, 0.30
CRIT = critical_interval(L_FOOT, W_FOOT)
THETAS = np.linspace(0.0, 1.0, 201)  # interval fractions sampled densely

centres = st.floats(-math.pi, math.pi)
dthetas = st.floats(0.0, CRIT * 0.999)
coords = st.floats(-0.6, 0.6)


def _in_interval(centre: float, dtheta: float) -> np.ndarray:
    return centre - dtheta / 2 + dtheta * THETAS


@settings(max_examples=300, deadline=None)
@given(centre=centres, dtheta=dthetas, px=coords, py=coords)
def test_safe_cop_implies_cop_for_every_yaw(centre, dtheta, px, py):
    """(8) ⇒ (6) and (16) ⇒ (15): the reduced foot at both ends lies in every rotated foot."""
    interval = (centre - dtheta / 2, centre + dtheta / 2)
    l_hat, w_hat = reduced_sizes(dtheta, L_FOOT, W_FOOT)
    s = np.array([0.1, -0.2])
    p = s + np.array([px, py]) * 0.3
    if safe_margin(rectangle_margin, interval, p, s, l_hat, w_hat) < 0:
        return
    margins = rectangle_margin(
        np.tile(p, (len(THETAS), 1)), s, _in_interval(centre, dtheta), L_FOOT, W_FOOT
    )
    assert margins.min() >= -1e-12


@settings(max_examples=300, deadline=None)
@given(centre=centres, dtheta=dthetas, px=coords, py=coords, side=st.sampled_from([1, -1]))
def test_safe_com_box_implies_com_box_for_every_yaw(centre, dtheta, px, py, side):
    """(11) ⇒ (10) with Ŵ from (12)."""
    interval = (centre - dtheta / 2, centre + dtheta / 2)
    w_hat = reduced_sizes(dtheta, L_BOX, W_BOX)[1]
    s = np.array([-0.3, 0.4])
    c = s + np.array([px, py])
    if safe_margin(com_box_margin, interval, c, s, side, L_BOX, w_hat) < 0:
        return
    margins = com_box_margin(
        np.tile(c, (len(THETAS), 1)), s, _in_interval(centre, dtheta), side, L_BOX, W_BOX
    )
    assert margins.min() >= -1e-12


@settings(max_examples=300, deadline=None)
@given(centre=centres, dtheta=dthetas, px=coords, py=coords, side=st.sampled_from([1, -1]))
def test_safe_leg_crossing_implies_leg_crossing_for_every_yaw(centre, dtheta, px, py, side):
    """(4) with d of (5) ⇒ (2) with w, for every yaw of foot j in its interval."""
    interval = (centre - dtheta / 2, centre + dtheta / 2)
    d = adapted_distance(dtheta, L_FOOT, W_FOOT)
    s_j = np.array([0.2, 0.1])
    s_next = s_j + np.array([px, py])
    if safe_margin(leg_crossing_margin, interval, s_next, s_j, side, d) < 0:
        return
    margins = leg_crossing_margin(
        np.tile(s_next, (len(THETAS), 1)), s_j, _in_interval(centre, dtheta), side, W_FOOT
    )
    assert margins.min() >= -1e-12


@settings(max_examples=200, deadline=None)
@given(
    centre=centres,
    dtheta=dthetas,
    frac=st.floats(0.0, 1.0),
    along=st.floats(-0.4, 0.4),
    rel=st.floats(-1.0, 1.0),
    side=st.sampled_from([1, -1]),
)
def test_feet_on_the_boundary_of_4_never_overlap(centre, dtheta, frac, along, rel, side):
    """Foot j+1 on the boundary of (4), foot j anywhere in its interval and foot j+1 rotated by
    up to Δθ relative to it: the rotated rectangles do not overlap (what d of (5) is for)."""
    lo, hi = centre - dtheta / 2, centre + dtheta / 2
    d = adapted_distance(dtheta, L_FOOT, W_FOOT)
    s_j = np.zeros(2)
    # The safe set is a wedge: from its corner (on both lines, at d / cos(Δθ/2) along the
    # bisector) one ray runs along each line. Walk |along| on one of them.
    n_lo = -side * np.array([-math.sin(lo), math.cos(lo)])
    n_hi = -side * np.array([-math.sin(hi), math.cos(hi)])
    mid = 0.5 * (lo + hi)
    n_mid = -side * np.array([-math.sin(mid), math.cos(mid)])
    corner = s_j + d / math.cos(dtheta / 2) * n_mid
    line_n, other_n, angle = (n_hi, n_lo, hi) if along >= 0 else (n_lo, n_hi, lo)
    tangent = np.array([math.cos(angle), math.sin(angle)])
    if other_n @ tangent < 0:
        tangent = -tangent
    s_next = corner + abs(along) * tangent
    assert line_n @ (s_next - s_j) == pytest.approx(d, abs=1e-9)
    assert safe_margin(leg_crossing_margin, (lo, hi), s_next, s_j, side, d) >= -1e-9
    theta_j = lo + frac * dtheta
    theta_next = theta_j + rel * dtheta
    # Touching (depth 0 up to round-off) is allowed: (5) is the distance at which they touch.
    assert overlap_depth((*s_j, theta_j), (*s_next, theta_next), **FOOT) <= 1e-9


def test_overlap_check_can_fail():
    """Placed at w instead of d, feet rotated by Δθ = 40° do overlap."""
    dtheta = math.radians(40)
    s_next = np.array([0.0, W_FOOT])
    depth = overlap_depth((0.0, 0.0, 0.0), (*s_next, dtheta), **FOOT)
    # Rotated by Δθ about its centre, a foot at the lateral distance w reaches the other by
    # (l/2) sin Δθ − (w/2)(1 − cos Δθ) (the gap is measured along its own width axis).
    assert depth == pytest.approx(
        0.5 * L_FOOT * math.sin(dtheta) - 0.5 * W_FOOT * (1 - math.cos(dtheta)), rel=1e-9
    )
    d = adapted_distance(dtheta, L_FOOT, W_FOOT)
    assert rectangle_gap((0.0, 0.0, 0.0), (0.0, d, dtheta), **FOOT) == pytest.approx(0.0, abs=1e-12)


def test_adapted_distance_closed_form():
    """(5) equals w/2 (1 + cos Δθ) + l/2 sin Δθ and reduces to w at Δθ = 0."""
    for deg in (0, 10, 30, 45):
        dt = math.radians(deg)
        expected = W_FOOT / 2 * (1 + math.cos(dt)) + L_FOOT / 2 * math.sin(dt)
        assert adapted_distance(dt, L_FOOT, W_FOOT) == pytest.approx(expected, abs=1e-12)


def test_critical_interval_rejected():
    with pytest.raises(ConfigError, match=r"2 asin\(w/l\)"):
        check_interval(CRIT, L_FOOT, W_FOOT)
    with pytest.raises(ConfigError, match=r"dtheta = 60 deg"):  # 3e-16 below Δθ_c in radians
        check_interval(math.radians(60.0), L_FOOT, W_FOOT)
    check_interval(math.radians(59.99), L_FOOT, W_FOOT)
    with pytest.raises(ConfigError, match="dtheta"):
        adapted_distance(-0.1, L_FOOT, W_FOOT)


@settings(max_examples=300, deadline=None)
@given(cx=coords, cy=coords, mx=coords, my=coords, gx=coords, gy=coords)
def test_pedestrian_half_plane_keeps_the_disc_out(cx, cy, mx, my, gx, gy):
    """(13) linearised: a CoM on the safe side of the half-plane facing any guess is at least D
    from the pedestrian (the half-plane is tangent to the disc, outside it)."""
    from steprot.geometry.constraints import pedestrian_margin

    m = np.array([mx, my]) * 5
    guess = m + np.array([gx, gy]) + 1e-3
    normal = (guess - m) / np.linalg.norm(guess - m)
    c = np.array([cx, cy]) * 5
    if pedestrian_margin(c, m, normal, 1.0) >= 0:
        assert np.linalg.norm(c - m) >= 1.0 - 1e-12


def test_rectangle_gap() -> None:
    assert rectangle_gap([0, 0, 0], [0, 0.2, 0], length=0.2, width=0.1) == pytest.approx(0.1)
    assert rectangle_gap([0, 0, 0], [0, 0.05, 0], length=0.2, width=0.1) == pytest.approx(-0.05)
    rotated = rectangle_gap([0, 0, 0], [0, 0.2, np.pi / 2], length=0.2, width=0.1)
    assert rotated == pytest.approx(0.2 - 0.05 - 0.1)


def test_landing_overlaps_counts_rotated_feet_at_the_leg_crossing_distance() -> None:
    """Feet w apart (what (2) allows) and turned by Δψ overlap by (l/2) sin Δψ − (w/2)(1 − cos Δψ);
    at the distance d of (5) they do not."""
    from steprot.geometry.footprints import landing_overlaps

    turn = math.radians(15.0)
    walk = [(0.0, 0.0, 0.0), (0.0, W_FOOT, turn), (0.3, 0.0, 0.0)]
    count, deepest = landing_overlaps(walk, length=L_FOOT, width=W_FOOT, tolerance=1e-6)
    assert count == 1
    expected = 0.5 * L_FOOT * math.sin(turn) - 0.5 * W_FOOT * (1 - math.cos(turn))
    assert deepest == pytest.approx(expected, rel=1e-9)
    d = adapted_distance(turn, L_FOOT, W_FOOT)
    apart = [(0.0, 0.0, 0.0), (0.0, d, turn)]
    assert landing_overlaps(apart, length=L_FOOT, width=W_FOOT, tolerance=1e-6)[0] == 0
