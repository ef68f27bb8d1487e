"""Talos's stepping region: the polygon, its safety over rotation intervals, its file."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from robot_fixtures import TALOS

from steprot.errors import ConfigError
from steprot.geometry.constraints import Side, safe_margin
from steprot.geometry.region import (
    StepRegion,
    load_step_region,
    step_region_margin,
    step_region_toml,
)
from steprot.scenario import load_robot_profile

REGION_FILE = TALOS.folder / "step_region.toml"
THETAS = np.linspace(0.0, 1.0, 201)  # interval fractions sampled densely


@pytest.fixture(scope="module")
def region() -> StepRegion:
    return load_step_region(REGION_FILE)


def _turns(v: np.ndarray) -> np.ndarray:
    d = np.roll(v, -1, axis=0) - v
    dn = np.roll(d, -1, axis=0)
    return d[:, 0] * dn[:, 1] - d[:, 1] * dn[:, 0]


def test_region_is_convex_ccw_and_small(region: StepRegion) -> None:
    v = region.vertices
    assert 3 <= len(v) <= 8
    assert np.all(_turns(v) > 0.0)  # every turn to the left: convex and counter-clockwise
    normals, offsets = region.halfplanes()
    assert len(offsets) == len(v) - 1  # the inner crossing edge is left out
    assert np.all(offsets >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)


def test_inner_edge_is_the_foot_separation(region: StepRegion) -> None:
    separation = load_robot_profile("talos")["foot_separation"]
    assert region.inner_distance == pytest.approx(separation)
    assert region.yaw_range[0] <= -math.radians(15.0) and region.yaw_range[1] >= math.radians(15.0)


@pytest.mark.parametrize(
    "q",
    [
        (0.0, 0.20),  # feet side by side at the foot separation
        (0.28, 0.20),  # the reduced straight walk's steps (≈ 0.3 m)
        (0.30, 0.20),
        (-0.10, 0.20),  # the corners of the simpler step box: backward ...
        (0.35, 0.25),  # ... forward ...
        (0.0, 0.30),  # ... and lateral
        (-0.10, 0.30),
    ],
)
def test_region_contains_the_step_box_steps(region: StepRegion, q: tuple[float, float]) -> None:
    assert region.contains(q)
    assert step_region_margin(q, (0.0, 0.0), 0.0, Side.RIGHT, region, inner=True) >= 0.0


def test_region_is_wider_than_the_step_box(region: StepRegion) -> None:
    """The point of the region: backward and sideways steps the hand-tuned step box it
    replaced (backward 0.10 m, lateral 0.30 m) forbade."""
    assert region.contains((-0.20, 0.25))
    assert region.contains((0.0, 0.40))
    assert not region.contains((0.0, 0.19))  # the leg-crossing side is not in it


@settings(max_examples=400, deadline=None)
@given(
    centre=st.floats(-math.pi, math.pi),
    dtheta=st.floats(0.0, math.radians(29.9)),
    edge=st.integers(0, 7),
    along=st.floats(0.0, 1.0),
    offset=st.floats(-0.03, 0.03),
    side=st.sampled_from([Side.RIGHT, Side.LEFT]),
)
def test_shrunk_halfplanes_at_both_ends_hold_over_the_interval(
    region: StepRegion,
    centre: float,
    dtheta: float,
    edge: int,
    along: float,
    offset: float,
    side: Side,
) -> None:
    """b_e ≥ 0: shrunk by cos(Δθ/2) at both interval ends ⇒ true for every yaw in between.

    The points are drawn near the region's boundary (rotated by the interval's centre),
    where a missing shrink shows.
    """
    reg = region.for_stance(side)
    v = reg.vertices
    k = edge % len(v)
    a, b = v[k], v[(k + 1) % len(v)]
    tangent = (b - a) / np.linalg.norm(b - a)
    q = a + along * (b - a) + offset * np.array([tangent[1], -tangent[0]])  # out: offset > 0
    foot = np.array([0.4, -0.3])
    c, s = math.cos(centre), math.sin(centre)
    p = foot + np.array([[c, -s], [s, c]]) @ q
    interval = (centre - dtheta / 2, centre + dtheta / 2)
    shrunk = safe_margin(
        step_region_margin, interval, p, foot, side, region, scale=math.cos(dtheta / 2)
    )
    if shrunk < 0.0:
        return
    thetas = centre - dtheta / 2 + dtheta * THETAS
    true = step_region_margin(np.tile(p, (len(thetas), 1)), foot, thetas, side, region)
    assert true.min() >= -1e-12


def test_negative_offset_would_break_the_shrink() -> None:
    """Why the loader rejects b < 0: the shrunk row then allows violations at the ends."""
    normal, b, dtheta = np.array([0.0, -1.0]), -0.2, math.radians(30.0)
    # A point meeting n·R(θ)ᵀp ≤ b cos(Δθ/2) with equality at both ends θ = ±Δθ/2 ...
    p = np.array([0.0, -b])
    for theta in (-dtheta / 2, dtheta / 2):
        c, s = math.cos(theta), math.sin(theta)
        local = np.array([c * p[0] + s * p[1], -s * p[0] + c * p[1]])
        assert normal @ local == pytest.approx(b * math.cos(dtheta / 2))
        assert normal @ local > b  # ... violates the true row there.


def test_mirror_is_the_left_stance_region(region: StepRegion) -> None:
    left = region.mirrored()
    assert left.stance is Side.LEFT
    assert np.all(_turns(left.vertices) > 0.0)
    assert {tuple(p) for p in np.round(left.vertices, 9)} == {
        (x, -y) for x, y in np.round(region.vertices, 9)
    }
    assert left.yaw_range == (-region.yaw_range[1], -region.yaw_range[0])
    back = left.mirrored()
    np.testing.assert_allclose(back.vertices, region.vertices)
    assert back.stance is Side.RIGHT


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-1.0, 1.0),
    y=st.floats(-1.0, 1.0),
    yaw=st.floats(-math.pi, math.pi),
    qx=st.floats(-0.7, 0.7),
    qy=st.floats(-0.7, 0.7),
)
def test_margin_is_mirror_symmetric(
    region: StepRegion, x: float, y: float, yaw: float, qx: float, qy: float
) -> None:
    """Reflecting the world (y → −y, yaws negated) swaps the stance sides, not the margin."""
    foot, nxt = np.array([x, y]), np.array([x + qx, y + qy])
    flip = np.array([1.0, -1.0])
    right = step_region_margin(nxt, foot, yaw, Side.RIGHT, region, inner=True)
    left = step_region_margin(nxt * flip, foot * flip, -yaw, Side.LEFT, region, inner=True)
    assert left == pytest.approx(right, abs=1e-12)


def test_margin_sign_matches_containment(region: StepRegion) -> None:
    rng = np.random.default_rng(0)
    q = rng.uniform([-0.7, -0.1], [0.7, 0.8], size=(2000, 2))
    margin = step_region_margin(q, np.zeros(2), 0.0, Side.RIGHT, region, inner=True)
    np.testing.assert_array_equal(margin >= 0.0, region.contains(q))


def test_file_round_trip(region: StepRegion, tmp_path: Path) -> None:
    path = tmp_path / "region.toml"
    path.write_text(step_region_toml(region, header="test", derivation={"margin": 0.03}))
    again = load_step_region(path)
    np.testing.assert_allclose(again.vertices, region.vertices, atol=1e-4)
    assert again.yaw_range == pytest.approx(region.yaw_range)


# -- the loader's errors -----------------------------------------------------------------------

CCW = [[0.3, 0.2], [0.3, 0.5], [-0.3, 0.5], [-0.3, 0.2]]


def _write(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "region.toml"
    path.write_text(body)
    return path


def _region_file(tmp_path: Path, vertices: list[list[float]], yaws: str = "[-30, 30]") -> Path:
    return _write(tmp_path, f"[region]\nvertices = {vertices}\nyaw_range_deg = {yaws}\n")


def test_loader_reads_a_valid_file(tmp_path: Path) -> None:
    reg = load_step_region(_region_file(tmp_path, CCW))
    assert reg.inner_distance == pytest.approx(0.2)
    assert reg.yaw_range == pytest.approx((-math.pi / 6, math.pi / 6))


def test_loader_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist.*derive_step_region"):
        load_step_region(tmp_path / "nope.toml")


def test_loader_invalid_toml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_step_region(_write(tmp_path, "[region\n"))


def test_loader_clockwise(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="clockwise.*reverse"):
        load_step_region(_region_file(tmp_path, CCW[::-1]))


def test_loader_not_convex(tmp_path: Path) -> None:
    dented = [[-0.3, 0.2], [0.3, 0.2], [0.3, 0.5], [0.0, 0.3], [-0.3, 0.5]]
    with pytest.raises(ConfigError, match="not strictly convex at vertex 3"):
        load_step_region(_region_file(tmp_path, dented))


def test_loader_negative_offset(tmp_path: Path) -> None:
    # The back-inner corner cut by an edge whose line passes between the stance foot and it.
    cut = [[-0.1, 0.2], [0.3, 0.2], [0.3, 0.5], [-0.3, 0.5], [-0.3, 0.4]]
    with pytest.raises(ConfigError, match=r"edge 4 .* offset b = -0.0\d+ m < 0"):
        load_step_region(_region_file(tmp_path, cut))


def test_loader_no_inner_edge(tmp_path: Path) -> None:
    tilted = [[-0.3, 0.2], [0.3, 0.25], [0.3, 0.5], [-0.3, 0.5]]
    with pytest.raises(ConfigError, match="exactly one inner lateral edge"):
        load_step_region(_region_file(tmp_path, tilted))


def test_loader_inner_edge_on_the_stance_foot(tmp_path: Path) -> None:
    crossing = [[-0.3, -0.1], [0.3, -0.1], [0.3, 0.5], [-0.3, 0.5]]
    with pytest.raises(ConfigError, match="keep the next foot off the stance foot"):
        load_step_region(_region_file(tmp_path, crossing))


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("[foo]\n", "unknown table or key 'foo'"),
        ("[derivation]\nmargin = 0.03\n", "missing \\[region\\]"),
        ("[region]\nvertices = []\n", "missing key region.yaw_range_deg"),
        (
            "[region]\nvertices = []\nyaw_range_deg = [0, 1]\nsize = 2\n",
            "unknown key 'region.size'; valid keys of \\[region\\]: vertices, yaw_range_deg",
        ),
        ("[region]\nvertices = [[0, 0.2]]\nyaw_range_deg = [0, 1]\n", "M >= 3"),
        ("[region]\nvertices = [[0, 'a']]\nyaw_range_deg = [0, 1]\n", "pairs in metres"),
        (f"[region]\nvertices = {CCW}\nyaw_range_deg = [5, 30]\n", "low <= 0 <= high"),
        (
            f"[region]\nvertices = {CCW}\nyaw_range_deg = 30\n",
            "yaw_range_deg = 30 is invalid: it must be a list of two finite numbers \\[deg\\]",
        ),
    ],
)
def test_loader_bad_tables(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_step_region(_write(tmp_path, body))


# -- the derivation's pieces (no IK sweep) -----------------------------------------------------


def _ellipse(
    centre: tuple[float, float], radii: tuple[float, float], separation: float
) -> np.ndarray:
    """An ellipse cut by the line y = separation, as a polygon (D, 2) around its centre."""
    phi = np.linspace(-math.pi, math.pi, 97)[:-1]
    pts = np.asarray(centre) + np.stack([radii[0] * np.cos(phi), radii[1] * np.sin(phi)], 1)
    pts[:, 1] = np.maximum(pts[:, 1], separation)
    return pts


def test_inscribed_polygon_stays_inside_with_margin() -> None:
    from steprot.geometry.inscribe import _inside_polygon, _segment_distance, inscribed_polygon

    separation, margin = 0.2, 0.03
    boundary = _ellipse((0.0, 0.25), (0.45, 0.35), separation)
    v = inscribed_polygon(
        boundary, separation=separation, margin=margin, seed=(0.0, 0.3), resolution=0.004
    )
    region = StepRegion(v, (-0.1, 0.1))  # convex, CCW, inner edge, b >= 0 (or it raises)
    assert len(v) <= 8
    assert region.inner_distance == pytest.approx(separation)
    # Every point of the polygon's outline is inside the measured one, by the margin
    # (to a raster cell), except near the line where no margin is kept.
    t = np.linspace(0.0, 1.0, 50)[:, None]
    outline = np.vstack([a + t * (b - a) for a, b in zip(v, np.roll(v, -1, axis=0), strict=True)])
    assert np.all(_inside_polygon(outline, boundary) | (outline[:, 1] <= separation + 1e-9))
    ellipse_edges = boundary[:, 1] > separation + 1e-9
    far_from_line = outline[:, 1] > separation + margin
    a = boundary[ellipse_edges]
    d = _segment_distance(outline[far_from_line], a, np.roll(a, -1, axis=0))
    assert d.min() >= margin - 0.004 * math.sqrt(2)
    # ... and it is not a timid one: most of the eroded ellipse's area.
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert area > 0.9 * 0.253  # the eroded ellipse above the line: 0.253 m²


def test_inscribed_polygon_rejects_a_seed_outside() -> None:
    from steprot.geometry.inscribe import inscribed_polygon

    boundary = _ellipse((0.0, 0.25), (0.45, 0.35), 0.2)
    with pytest.raises(ValueError, match="seed .* not 0.03 m inside"):
        inscribed_polygon(boundary, separation=0.2, margin=0.03, seed=(0.44, 0.3))


@pytest.mark.parametrize(
    ("target", "yaw"), [((0.0, 0.2), 0.0), ((0.2, 0.25), 0.3), ((-0.25, 0.3), -0.4)]
)
def test_touchdown_coms_lie_in_both_com_boxes(target: tuple[float, float], yaw: float) -> None:
    from steprot.plants.wholebody.reachability import touchdown_coms

    coms = touchdown_coms(target, yaw, 0.3, 0.3)
    assert len(coms) >= 3
    # Stance (right) box: |x| <= L/2, 0 <= y <= W; next (left) box in its own frame.
    assert np.all(np.abs(coms[:, 0]) <= 0.15 + 1e-9)
    assert np.all((coms[:, 1] >= -1e-9) & (coms[:, 1] <= 0.3 + 1e-9))
    c, s = math.cos(yaw), math.sin(yaw)
    d = coms - np.asarray(target)
    local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    assert np.all(np.abs(local[:, 0]) <= 0.15 + 1e-9)
    assert np.all((local[:, 1] <= 1e-9) & (local[:, 1] >= -0.3 - 1e-9))


def test_swing_poses_follow_the_walkers_swing() -> None:
    """The sweep's swing check uses the walker's swing profile (straight path)."""
    from steprot.plants.wholebody.reachability import swing_poses
    from steprot.plants.wholebody.swing import SwingTrajectory

    start, end = np.array([0.0, 0.17, 0.0]), np.array([0.3, 0.45, 0.4])
    phases = np.linspace(0.0, 1.0, 11)
    walker, _ = SwingTrajectory(start, end, 0.7, 0.05).sample(0.7 * phases)
    np.testing.assert_allclose(swing_poses(start, end, phases, 0.05), walker, atol=1e-12)


def test_touchdown_coms_of_a_long_step_are_on_the_stance_box_edge() -> None:
    from steprot.plants.wholebody.reachability import touchdown_coms

    forward = touchdown_coms((0.45, 0.2), 0.0, 0.3, 0.3)
    np.testing.assert_allclose(forward[:, 0], 0.15, atol=1e-6)
    assert forward[:, 1].min() == pytest.approx(0.0, abs=1e-6)  # over the stance sole, too
    wide = touchdown_coms((0.0, 0.7), 0.0, 0.3, 0.3)
    np.testing.assert_allclose(wide[:, 1], 0.3, atol=1e-6)


def test_the_ik_reaches_every_vertex_and_not_beyond(region: StepRegion) -> None:
    """The file matches the robot: each vertex is reached (every touchdown CoM and the
    swing, at the yaw range's ends and 0), a step 0.6 m to the side from rest is not."""
    from steprot.plants.wholebody.reachability import ReachProbe, SweepSettings, check_step

    probe = ReachProbe(TALOS)
    settings = SweepSettings()
    for vertex in region.vertices:
        for yaw in (region.yaw_range[0], 0.0, region.yaw_range[1]):
            reached, limit, com = check_step(probe, [*vertex, yaw], settings)
            assert reached, (vertex, yaw, limit, com)
    reached, limit, _ = check_step(probe, [0.0, 0.6, 0.0], settings)
    assert not reached and limit.startswith("swing")
