"""Tests of hev_gym/sim/tracks.py, its kernel hev_gym/kernels/track.py and the bundled
tracks/*.json (thesis §4.1, §4.3, Part II §3.4)."""

from __future__ import annotations

import ast
import copy
import json
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hev_gym.kernels import track as kt
from hev_gym.kernels.jit import jit
from hev_gym.sim import tracks as T
from hev_gym.sim.tracks import (
    MIN_TURN_RADIUS_M,
    STRAIGHT_RADIUS_M,
    Track,
    bundled_tracks,
    load_track,
    make_track,
    rounded_polygon,
)

BUNDLED = ["city", "fast", "reference"]


# ---------------------------------------------------------------------------------------
# helpers: simple analytic tracks and an independent edge-crossing check
# ---------------------------------------------------------------------------------------


def circle(radius_m: float, n: int, clockwise: bool = False, width_m: float = 4.0) -> Track:
    angles = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    if clockwise:
        angles = -angles
    return Track([(radius_m * math.cos(a), radius_m * math.sin(a)) for a in angles], width_m)


STRAIGHT_M = 400.0
BEND_RADIUS_M = 30.0


def stadium() -> Track:
    """Two 400 m straights joined by semicircles of 30 m; starts mid bottom straight at (0, 0)."""
    half = STRAIGHT_M / 2.0
    r = BEND_RADIUS_M
    pts = [(x, 0.0) for x in np.arange(0.0, half, 5.0)]
    pts += [(half + r * math.cos(a), r + r * math.sin(a))
            for a in np.linspace(-np.pi / 2, np.pi / 2, 19)[:-1]]
    pts += [(x, 2 * r) for x in np.arange(half, -half, -5.0)]
    pts += [(-half + r * math.cos(a), r + r * math.sin(a))
            for a in np.linspace(np.pi / 2, 3 * np.pi / 2, 19)[:-1]]
    pts += [(x, 0.0) for x in np.arange(-half, 0.0, 5.0)]
    return Track(pts, 4.0, "stadium")


def brute_force_edges_cross(track: Track, spacing_m: float = 2.0) -> bool:
    """Return True if any two non-adjacent segments of the edge polylines cross (all pairs)."""
    left, right = track.edges_m(spacing_m)
    a = np.concatenate([left[:-1], right[:-1]])
    b = np.concatenate([left[1:], right[1:]])
    n = left.shape[0] - 1
    idx = np.arange(a.shape[0])

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    for lo in range(0, a.shape[0], 400):
        i = idx[lo:lo + 400, None]
        p1, p2 = a[lo:lo + 400, None], b[lo:lo + 400, None]
        q1, q2 = a[None], b[None]
        cross = (orient(q1, q2, p1) * orient(q1, q2, p2) < 0) & (
            orient(p1, p2, q1) * orient(p1, p2, q2) < 0
        )
        same = (i // n) == (idx[None] // n)
        gap = np.abs(i % n - idx[None] % n)
        cross &= ~(same & ((gap <= 1) | (gap >= n - 1)))
        if cross.any():
            return True
    return False


def brute_force_lrs(track: Track, x: float, y: float, heading: float, max_m: float) -> float:
    """Return Lrs by walking the ray in 1 cm steps: the first point farther than w/2 from a
    2 cm polyline of the centreline (nearest distances from a k-d tree)."""
    from scipy.spatial import cKDTree

    s = np.linspace(0.0, track.length_m, int(track.length_m / 0.02) + 1)
    tree = cKDTree(np.stack(track.position(s), axis=-1))
    d = np.arange(0.0, max_m, 0.01)
    dist, _ = tree.query(np.stack([x + d * math.cos(heading), y + d * math.sin(heading)], axis=-1))
    out = np.flatnonzero(dist > track.width_m / 2.0)
    return float(d[out[0]]) if out.size else max_m


def point_at(track: Track, s, lateral):
    """Return (x, y) at arc length s, offset ``lateral`` to the left of the centreline."""
    x, y = track.position(s)
    h = track.heading_rad(s)
    return x - lateral * np.sin(h), y + lateral * np.cos(h)


def wrap(a):
    """Return angles wrapped to [-π, π)."""
    return np.mod(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi


def write_json(tmp_path, name: str, data) -> str:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return str(path)


GOOD_POINTS = [[50.0 * math.cos(a), 50.0 * math.sin(a)] for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)]


# ---------------------------------------------------------------------------------------
# spline and arc-length table
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("track", [circle(50.0, 12), stadium(), load_track("reference")],
                         ids=["circle", "stadium", "reference"])
def test_spline_passes_through_checkpoints(track):
    cps = np.array(track.checkpoints_m)
    s, lat, _ = track.project(cps[:, 0], cps[:, 1])
    assert np.max(np.abs(lat)) < 1e-6
    x, y = track.position(s)
    assert np.max(np.hypot(x - cps[:, 0], y - cps[:, 1])) < 1e-6
    # the first check-point is the start line and the others follow in driving order
    s = np.where(s > track.length_m - 1e-6, s - track.length_m, s)
    assert abs(s[0]) < 1e-6
    assert np.all(np.diff(s) > 0)


def test_circle_length_is_two_pi_r():
    for n in (16, 24, 48):
        track = circle(50.0, n)
        assert track.length_m == pytest.approx(2 * np.pi * 50.0, rel=1e-3)
    assert circle(50.0, 48).length_m == pytest.approx(2 * np.pi * 50.0, rel=1e-5)


def test_circle_curvature_is_one_over_r_and_signed():
    s = np.linspace(0.0, 2 * np.pi * 50.0, 500)
    ccw = circle(50.0, 48)
    cw = circle(50.0, 48, clockwise=True)
    np.testing.assert_allclose(ccw.curvature_per_m(s), 1 / 50.0, rtol=5e-3)
    np.testing.assert_allclose(cw.curvature_per_m(s), -1 / 50.0, rtol=5e-3)
    assert ccw.min_turn_radius_m == pytest.approx(50.0, rel=5e-3)


def test_circle_position_and_heading_are_the_circle():
    track = circle(50.0, 48)
    s = np.linspace(0.0, track.length_m, 333)
    x, y = track.position(s)
    np.testing.assert_allclose(np.hypot(x, y), 50.0, atol=1e-3)
    # counter-clockwise: heading is the polar angle + 90°
    expected = wrap(np.arctan2(y, x) + np.pi / 2)
    err = wrap(track.heading_rad(s) - expected)
    assert np.max(np.abs(err)) < 1e-4
    # the arc-length table is uniform: chords of 1 m steps are 1 m long
    xs, ys = track.position(np.arange(0.0, 300.0, 1.0))
    np.testing.assert_allclose(np.hypot(np.diff(xs), np.diff(ys)), 2 * 50 * np.sin(0.5 / 50), rtol=1e-5)


def test_queries_are_periodic():
    track = load_track("reference")
    s = np.linspace(-50.0, track.length_m + 50.0, 777)
    for shift in (track.length_m, -track.length_m, 3 * track.length_m):
        np.testing.assert_allclose(track.position(s + shift), track.position(s), atol=1e-7)
        np.testing.assert_allclose(track.curvature_per_m(s + shift), track.curvature_per_m(s), atol=1e-9)
        dh = wrap(track.heading_rad(s + shift) - track.heading_rad(s))
        assert np.max(np.abs(dh)) < 1e-9


def test_queries_accept_scalars_and_shapes():
    track = load_track("reference")
    x, y = track.position(12.5)
    assert np.ndim(x) == 0 and np.ndim(y) == 0
    grid = np.linspace(0, 100, 12).reshape(3, 4)
    assert track.curvature_per_m(grid).shape == (3, 4)
    assert track.heading_rad(grid).shape == (3, 4)
    assert track.turn_radius_ahead(grid, 50.0).shape == (3, 4)
    px, py = point_at(track, grid, 0.5)
    assert track.project(px, py).s_m.shape == (3, 4)
    assert track.roadside_distance(px, py, track.heading_rad(grid), grid).shape == (3, 4)


def test_look_ahead_is_the_point_ahead():
    track = load_track("reference")
    s = np.array([0.0, 100.0, 880.0])
    p = track.look_ahead(s, 25.0)
    np.testing.assert_allclose(p.s_m, s + 25.0)
    np.testing.assert_allclose(np.stack([p.x_m, p.y_m]), np.stack(track.position(s + 25.0)))
    np.testing.assert_allclose(p.heading_rad, track.heading_rad(s + 25.0))
    np.testing.assert_allclose(p.curvature_per_m, track.curvature_per_m(s + 25.0))


def test_progress_counts_laps():
    track = load_track("reference")
    np.testing.assert_allclose(track.progress([0.0, track.length_m / 2, 2 * track.length_m]),
                               [0.0, 0.5, 2.0])


# ---------------------------------------------------------------------------------------
# project: lateral error and heading of (10)
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", BUNDLED)
def test_project_round_trip_with_lateral_offsets(name):
    track = load_track(name)
    rng = np.random.default_rng(3)
    s0 = rng.uniform(0.0, track.length_m, 400)
    lat0 = rng.uniform(-1.95, 1.95, 400)
    x, y = point_at(track, s0, lat0)
    # global search
    s, lat, heading = track.project(x, y)
    ds = wrap((s - s0) / track.length_m * 2 * np.pi) * track.length_m / (2 * np.pi)
    assert np.max(np.abs(ds)) < 1e-6
    assert np.max(np.abs(lat - lat0)) < 1e-6
    assert np.max(np.abs(wrap(heading - track.heading_rad(s0)))) < 1e-6
    # local search from a hint a few metres off, vectorised and scalar
    hint = s0 + rng.uniform(-4.0, 4.0, 400)
    s_h, lat_h, _ = track.project(x, y, hint)
    assert np.max(np.abs(s_h - s0)) < 1e-6
    assert np.max(np.abs(lat_h - lat0)) < 1e-6
    for k in range(0, 400, 40):
        # one kernel serves both: the scalar query is the vector's element bit for bit
        sk, latk, hk = track.project(float(x[k]), float(y[k]), float(hint[k]))
        assert (sk, latk, hk) == (s_h[k], lat_h[k], track.project(x, y, hint).heading_rad[k])
        assert track.project_scalar(float(x[k]), float(y[k]), float(hint[k])) == (sk, latk, hk)
        assert abs(wrap(hk - track.heading_rad(s0[k]))) < 1e-6


def test_project_sign_left_is_positive():
    track = circle(50.0, 48)  # counter-clockwise: left is towards the centre
    s, lat, _ = track.project(48.0, 0.0)
    assert lat == pytest.approx(2.0, abs=1e-3)
    s, lat, _ = track.project(51.0, 0.0)
    assert lat == pytest.approx(-1.0, abs=1e-3)


def test_project_with_hint_unwraps_across_the_line():
    track = load_track("reference")
    length = track.length_m
    x, y = point_at(track, 0.5, 0.3)
    s, lat, _ = track.project(float(x), float(y), length - 0.5)
    assert s == pytest.approx(length + 0.5, abs=1e-6)
    assert lat == pytest.approx(0.3, abs=1e-6)
    assert track.progress(s) == pytest.approx(1.0 + 0.5 / length)
    s_vec = track.project(np.array([x]), np.array([y]), np.array([2 * length - 0.5])).s_m
    assert s_vec[0] == pytest.approx(2 * length + 0.5, abs=1e-6)
    # without a hint s is wrapped into the lap
    assert track.project(x, y).s_m == pytest.approx(0.5, abs=1e-6)


# ---------------------------------------------------------------------------------------
# roadside distance Lrs (13) and next-turn radius Rturn (13)(15)
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(("y0", "angle_deg"), [(0.0, 2.0), (0.5, 5.0), (-1.0, -3.0), (1.5, -10.0)])
def test_roadside_distance_on_a_straight_is_geometric(y0, angle_deg):
    track = stadium()
    angle = math.radians(angle_deg)
    edge = 2.0 - y0 if angle > 0 else 2.0 + y0
    expected = edge / abs(math.sin(angle))
    x0 = -80.0
    assert track.roadside_distance(x0, y0, angle, x0) == pytest.approx(expected, abs=1e-6)
    vec = track.roadside_distance(np.array([x0, x0]), np.array([y0, y0]), np.array([angle, angle]))
    np.testing.assert_allclose(vec, expected, atol=1e-6)


def test_roadside_distance_limits():
    track = stadium()
    # straight along the axis from the middle of the straight: capped by max_m
    assert track.roadside_distance(-100.0, 0.0, 0.0, -100.0, max_m=50.0) == pytest.approx(50.0)
    # off the road already: 0
    assert track.roadside_distance(-100.0, 2.5, 0.0, -100.0) == 0.0
    # driving backwards along the straight: the ray marches the table the other way
    expected = 1.2 / math.sin(math.radians(4.0))
    assert track.roadside_distance(0.0, 0.8, math.pi - math.radians(4.0)) == pytest.approx(expected, abs=1e-6)
    # across the road: to the left edge
    assert track.roadside_distance(0.0, -0.5, math.pi / 2, 0.0) == pytest.approx(2.5, abs=1e-6)
    with pytest.raises(ValueError, match="roadside_distance.max_m"):
        track.roadside_distance(0.0, 0.0, 0.0, max_m=0.0)


def test_roadside_distance_into_a_bend_matches_brute_force():
    track = stadium()
    half = STRAIGHT_M / 2
    cases = [(half - 40.0, 0.0, 0.0), (half - 10.0, 1.0, 0.05), (half + 5.0, -1.5, 0.3),
             (half - 60.0, -1.0, -0.01)]
    for x0, y0, psi in cases:
        got = track.roadside_distance(x0, y0, psi, x0)
        assert got == pytest.approx(brute_force_lrs(track, x0, y0, psi, 300.0), abs=0.02)
    # the geometry of the ideal stadium: sqrt((R + w/2)^2 - R^2) past the straight's end
    ideal = 40.0 + math.sqrt((BEND_RADIUS_M + 2.0) ** 2 - BEND_RADIUS_M**2)
    assert track.roadside_distance(half - 40.0, 0.0, 0.0, half - 40.0) == pytest.approx(ideal, abs=0.1)


def test_roadside_distance_random_rays_scalar_equals_vector_and_brute_force():
    track = load_track("reference")
    rng = np.random.default_rng(11)
    s0 = rng.uniform(0.0, track.length_m, 12)
    lat0 = rng.uniform(-1.8, 1.8, 12)
    psi = track.heading_rad(s0) + rng.uniform(-0.15, 0.15, 12)
    x, y = point_at(track, s0, lat0)
    vec = track.roadside_distance(x, y, psi, s0)
    for k in range(12):
        scalar = track.roadside_distance(float(x[k]), float(y[k]), float(psi[k]), float(s0[k]))
        assert float(scalar) == vec[k]
        assert track.roadside_distance_scalar(float(x[k]), float(y[k]), float(psi[k]), float(s0[k])) == vec[k]
        if k < 4:
            ref = brute_force_lrs(track, float(x[k]), float(y[k]), float(psi[k]), 300.0)
            assert vec[k] == pytest.approx(ref, abs=0.02)


def test_turn_radius_ahead():
    track = stadium()
    half = STRAIGHT_M / 2
    # horizon inside the straight: no turn
    assert track.turn_radius_ahead(0.0, half - 20.0) > 1e3
    # horizon reaching the bend: its radius (the spline rounds the curvature step a little)
    r = track.turn_radius_ahead(0.0, half + 20.0)
    assert 0.8 * BEND_RADIUS_M < r <= 1.01 * BEND_RADIUS_M
    # equals the brute-force minimum of 1/|κ| over the window, for random windows
    rng = np.random.default_rng(5)
    s = rng.uniform(-100.0, 2 * track.length_m, 50)
    h = rng.uniform(0.0, 300.0, 50)
    got = track.turn_radius_ahead(s, h)
    for k in range(50):
        window = np.linspace(s[k], s[k] + h[k], int(h[k] / 0.05) + 2)
        ref = 1.0 / max(np.max(np.abs(track.curvature_per_m(window))), 1.0 / STRAIGHT_RADIUS_M)
        assert got[k] <= ref * (1 + 1e-9)
        assert got[k] >= ref * 0.98
    # a horizon of more than a lap sees the tightest corner
    assert track.turn_radius_ahead(10.0, 5 * track.length_m) == pytest.approx(track.min_turn_radius_m)


# ---------------------------------------------------------------------------------------
# bundled tracks
# ---------------------------------------------------------------------------------------


def test_bundled_names():
    assert bundled_tracks() == BUNDLED


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_track_is_valid(name):
    track = load_track(name)
    assert track.name == name
    assert track.width_m == 4.0
    assert "designed here" in track.source
    assert track.min_turn_radius_m >= MIN_TURN_RADIUS_M
    assert track.road_problems() == []
    assert not brute_force_edges_cross(track)
    assert T._stretches_too_close(track, 2 * track.width_m) is None


def test_bundled_lengths_and_character():
    ref, fast, city = load_track("reference"), load_track("fast"), load_track("city")
    assert ref.length_m == pytest.approx(900.21, abs=0.01)  # Part II §3.4
    assert 3000.0 <= fast.length_m <= 5000.0
    assert 1200.0 <= city.length_m <= 2000.0

    # the reference lap: two straights of > 100 m and slow corners (radius < 40 m)
    s = np.arange(0.0, ref.length_m, 0.5)
    flat = np.abs(ref.curvature_per_m(s)) < 1 / 300.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flat.astype(int), [0]])))
    runs = (edges[1::2] - edges[::2]) * 0.5
    if flat[0] and flat[-1]:
        runs = np.concatenate([[runs[0] + runs[-1]], runs[1:-1]])
    assert np.sum(runs > 100.0) == 2
    assert ref.min_turn_radius_m < 20.0
    assert ref.turn_radius_ahead(0.0, ref.length_m) < 40.0
    # fast: a straight of over 1 km, no corner under 50 m
    s = np.arange(0.0, fast.length_m, 0.5)
    assert np.sum(np.abs(fast.curvature_per_m(s)) < 1 / 1000.0) * 0.5 > 1000.0
    assert fast.min_turn_radius_m > 50.0
    # city: ten 90° corners, radius 10-20 m
    heading = np.unwrap(city.heading_rad(np.arange(0.0, city.length_m, 0.5)))
    turned = np.abs(np.diff(heading[::40]))  # heading change per 20 m
    assert 9.0 <= city.min_turn_radius_m <= 20.0
    assert np.sum(turned > np.radians(45)) >= 10


def test_bundled_files_match_their_generator():
    from hev_gym.tracks import make_tracks

    for name, build in make_tracks.BUILDERS.items():
        on_disk = load_track(name)
        fresh = build()
        assert fresh.name == on_disk.name and fresh.source == on_disk.source
        np.testing.assert_allclose(fresh.checkpoints_m, on_disk.checkpoints_m, atol=2e-3)


# ---------------------------------------------------------------------------------------
# procedural tracks
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(50))
def test_make_track_is_valid(seed):
    track = make_track(seed)
    assert track.length_m == pytest.approx(2000.0, rel=1e-9)
    assert track.min_turn_radius_m >= MIN_TURN_RADIUS_M
    assert track.road_problems() == []
    assert not brute_force_edges_cross(track, spacing_m=3.0)
    assert track.name == f"random:{seed}"


@pytest.mark.parametrize(("seed", "length"), [(0, 300.0), (1, 300.0), (2, 750.0), (3, 5000.0), (4, 20000.0)])
def test_make_track_lengths(seed, length):
    track = make_track(seed, length)
    assert track.length_m == pytest.approx(length, rel=1e-9)
    assert track.min_turn_radius_m >= MIN_TURN_RADIUS_M
    assert track.road_problems() == []
    if length <= 5000.0:
        assert not brute_force_edges_cross(track, spacing_m=3.0)


def test_make_track_is_deterministic_and_seeds_differ():
    a = make_track(7)
    T._make_track_cached.cache_clear()
    b = make_track(7)
    assert a is not b
    assert a.checkpoints_m == b.checkpoints_m
    assert a == b
    assert make_track(8).checkpoints_m != a.checkpoints_m
    assert make_track(7, 2500.0).checkpoints_m != a.checkpoints_m


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "make_track.seed"),
        ({"seed": 1.5}, "make_track.seed"),
        ({"seed": 1, "length_m": 299.0}, "make_track.length_m"),
        ({"seed": 1, "length_m": 20001.0}, "make_track.length_m"),
        ({"seed": 1, "length_m": float("nan")}, "make_track.length_m"),
        ({"seed": 1, "width_m": 0.0}, "make_track.width_m"),
        ({"seed": 1, "width_m": 50.0}, "make_track.width_m"),
    ],
)
def test_make_track_bad_arguments(kwargs, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        make_track(**kwargs)


def test_load_random():
    assert load_track("random:7") is make_track(7)
    short = load_track("random:7:1500")
    assert short.length_m == pytest.approx(1500.0)
    assert short.name == "random:7:1500"
    for bad in ("random:", "random:x", "random:7:abc", "random:1:2:3", "random:-3"):
        with pytest.raises(ValueError, match="random:SEED"):
            load_track(bad)
    with pytest.raises(ValueError, match=r"\[300, 20000\]"):
        load_track("random:7:100")


def test_rounded_polygon_follows_its_arcs():
    pts = rounded_polygon([(0, 0), (200, 0), (200, 100), (0, 100)], 20.0, spacing_m=10.0)
    track = Track(pts)
    # a rectangle with four 20 m fillets: 2(200 + 100) - 8·20 + 2π·20
    assert track.length_m == pytest.approx(600.0 - 160.0 + 2 * np.pi * 20.0, rel=1e-3)
    # the ideal path is the inner rectangle [20, 180] x [20, 80] grown by a 20 m disc; the
    # C2 spline rounds the curvature step at each tangent point (measured 8.5 cm), so it
    # stays within 10 cm of it, 2.5 % of the road width
    x, y = track.position(np.arange(0.0, track.length_m, 0.25))
    dx = np.maximum(np.abs(x - 100.0) - 80.0, 0.0)
    dy = np.maximum(np.abs(y - 50.0) - 30.0, 0.0)
    assert np.max(np.abs(np.hypot(dx, dy) - 20.0)) < 0.10
    assert 0.8 * 20.0 < track.min_turn_radius_m < 20.0
    # the first point is the middle of the last straight
    np.testing.assert_allclose(pts[0], [0.0, 50.0], atol=1e-9)
    with pytest.raises(ValueError, match="fillets of vertices"):
        rounded_polygon([(0, 0), (30, 0), (30, 30), (0, 30)], 20.0)
    with pytest.raises(ValueError, match=r"rounded_polygon.radii_m\[1\]"):
        rounded_polygon([(0, 0), (200, 0), (200, 100), (0, 100)], [20.0, 0.0, 20.0, 20.0])


# ---------------------------------------------------------------------------------------
# files, loading and validation
# ---------------------------------------------------------------------------------------


def test_save_and_load_round_trip(tmp_path):
    track = make_track(3, 900.0)
    path = track.save(tmp_path / "mine.json")
    again = load_track(str(path))
    assert again == track
    assert again.length_m == pytest.approx(track.length_m, abs=1e-9)
    data = json.loads(path.read_text(encoding="utf-8"))
    assert set(data) == {"name", "source", "width_m", "closed", "checkpoints_m"}
    assert data["closed"] is True


def test_file_without_name_takes_the_file_stem(tmp_path):
    path = write_json(tmp_path, "loop.json", {"checkpoints_m": GOOD_POINTS})
    track = load_track(path)
    assert track.name == "loop"
    assert track.width_m == 4.0


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        ({"name": "x", "width_m": 4.0}, "missing key 'checkpoints_m'"),
        ({"checkpoints_m": [[0, 0], [10, 0], [10, 10]]}, "needs at least 4"),
        ({"checkpoints_m": [[0, 0], [10, 0], [float("nan"), 10], [0, 10]]}, r"checkpoints_m\[2\].*not finite"),
        ({"checkpoints_m": [[0, 0], [10, 0], [10, 0], [10, 10], [0, 10]]}, r"\[1\] and \[2\] are duplicates"),
        ({"checkpoints_m": GOOD_POINTS + [GOOD_POINTS[0]]}, "repeats the first"),
        ({"checkpoints_m": [[0, 0, 1], [10, 0, 1], [10, 10, 1], [0, 10, 1]]}, r"\[x, y\] pairs"),
        ({"checkpoints_m": [[0, "a"], [10, 0], [10, 10], [0, 10]]}, r"\[x, y\] pairs"),
        ({"checkpoints_m": GOOD_POINTS, "width_m": 0.0}, "track.width_m"),
        ({"checkpoints_m": GOOD_POINTS, "width_m": -4.0}, "track.width_m"),
        ({"checkpoints_m": GOOD_POINTS, "closed": False}, "only closed loops"),
        ({"checkpoints_m": GOOD_POINTS, "widht_m": 4.0}, "did you mean 'width_m'"),
        ([1, 2, 3], "expected a JSON object"),
        ('{"checkpoints_m": [[0, 0], [1, 0]\n', "invalid JSON at line 2"),
        ({"checkpoints_m": [[0, 0], [100, 100], [100, 0], [0, 100]]}, "road edges intersect"),
    ],
)
def test_bad_track_files_name_the_file_and_the_problem(tmp_path, content, problem):
    path = write_json(tmp_path, "bad_track.json", content)
    with pytest.raises(ValueError, match=problem) as err:
        load_track(path)
    assert "bad_track.json" in str(err.value)


def test_missing_file_and_unknown_name():
    with pytest.raises(ValueError, match="nowhere.json.*does not exist"):
        load_track("nowhere.json")
    with pytest.raises(ValueError) as err:
        load_track("refrence")
    msg = str(err.value)
    assert "the nearest is 'reference'" in msg
    for name in BUNDLED:
        assert name in msg


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"width_m": 0.0}, "track.width_m"),
        ({"width_m": -1.0}, "track.width_m"),
        ({"width_m": float("nan")}, "track.width_m"),
        ({"width_m": float("inf")}, "track.width_m"),
        ({"width_m": 101.0}, "track.width_m"),
        ({"name": ""}, "track.name"),
        ({"source": 3}, "track.source"),
        ({"closed": False}, "track.closed"),
        ({"checkpoints_m": GOOD_POINTS[:3]}, "track.checkpoints_m"),
        ({"checkpoints_m": [[0, 0], [1, 0], [1, float("inf")], [0, 1]]}, "track.checkpoints_m"),
        ({"checkpoints_m": "abc"}, "track.checkpoints_m"),
    ],
)
def test_track_bad_values_name_the_field(kwargs, field):
    args = {"checkpoints_m": GOOD_POINTS, **kwargs}
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        Track(**args)


def test_road_geometry_is_checked():
    # a figure-of-eight crosses itself
    eight = [(100 * math.sin(t), 50 * math.sin(2 * t)) for t in np.linspace(0, 2 * np.pi, 24, endpoint=False)]
    with pytest.raises(ValueError, match="road edges intersect"):
        Track(eight)
    # a 1.5 m circle is too tight for a 4 m road: the inner edge folds
    with pytest.raises(ValueError, match="too tight"):
        circle(1.5, 12)
    # the same circle is fine for a 1 m road
    assert circle(1.5, 12, width_m=1.0).length_m == pytest.approx(2 * np.pi * 1.5, rel=1e-3)


def test_track_pickles_and_hashes():
    track = load_track("reference")
    track.roadside_distance(0.0, 0.0, 0.0)  # fill the caches first
    assert "tables" in vars(track)
    s = np.linspace(0, 900, 50)
    for again in (pickle.loads(pickle.dumps(track)), copy.deepcopy(track)):
        assert again == track and hash(again) == hash(track)
        np.testing.assert_array_equal(again.curvature_per_m(s), track.curvature_per_m(s))
        # the copied tables keep their numba type: the fixed-type scalar calls take them
        assert again.project_scalar(3.0, 0.5, 1.0) == track.project_scalar(3.0, 0.5, 1.0)
        assert again.roadside_distance_scalar(3.0, 0.5, 0.1, 1.0) == track.roadside_distance_scalar(3.0, 0.5, 0.1, 1.0)
    assert "reference" in repr(track)


def test_edges_are_half_a_width_either_side():
    track = load_track("city")
    left, right = track.edges_m(2.0)
    assert track.project(left[:, 0], left[:, 1]).lateral_m == pytest.approx(2.0, abs=1e-6)
    assert track.project(right[:, 0], right[:, 1]).lateral_m == pytest.approx(-2.0, abs=1e-6)


def test_roadside_distance_across_the_start_line():
    track = load_track("reference")
    s0 = track.length_m - 6.0
    x, y = point_at(track, s0, 0.4)
    psi = float(track.heading_rad(s0)) + 0.02
    scalar = float(track.roadside_distance(float(x), float(y), psi, s0))
    vec = track.roadside_distance(np.array([x]), np.array([y]), np.array([psi]))[0]
    assert scalar == pytest.approx(vec, abs=1e-9)
    assert scalar == pytest.approx(brute_force_lrs(track, float(x), float(y), psi, 300.0), abs=0.02)
    assert scalar > 6.0  # the ray runs on past the line


def test_close_stretches_are_detected():
    # a hairpin whose two legs run 7 m apart: the edges do not touch (7 > 4 m) but the
    # verge between them is under one road width
    pts = rounded_polygon([(0, 0), (300, 0), (300, 7), (0, 7)], 3.5, spacing_m=10.0)
    track = Track(pts)
    assert track.road_problems() == []
    assert T._stretches_too_close(track, 2 * track.width_m) is not None
    assert T._stretches_too_close(track, 6.0) is None


# ---------------------------------------------------------------------------------------
# the compiled kernel (hev_gym/kernels/track.py): the one copy of every query
# ---------------------------------------------------------------------------------------

# (x, y, heading, s_hint, then project's s, lateral, heading, roadside_distance,
# turn_radius_ahead(s, 120 m), heading_at(s + 20 m), curvature_at(s + 7 m)) on the
# reference track at s = 0, 123.4, 300, 455.5, 612.25 and 899 m, as given by the track
# queries before they moved into the kernel (numpy and float twins of each query)
REFERENCE_QUERIES = [
    (-0.014481179255833997, 0.39973778336224414, 0.056210861060638426, 1.5, 1.2030409373369301e-14,
     0.4, 0.03621086106063842, 45.8355384177577, 1406.8919239741456, 0.022732957316486502,
     -0.0006859045843398358),
    (123.36744985118209, -0.7131732962725608, 0.08550896280413803, 124.9, 123.40000000000003,
     -1.1999999999999993, -0.014491037195861978, 32.105969967964676, 2030.6977105214523,
     -0.014358253434702206, -1.1002923249023315e-05),
    (293.60351762274274, 18.387455678664743, 1.017416279698829, 301.5, 299.99999999999795,
     -7.887764344374356e-14, 1.0674162796987794, 11.50560968596471, 14.30064127246338,
     1.4921444387118097, 0.02065586120696366),
    (208.48736898457625, 121.7864474946514, 3.1963340910591302, 457.0, 455.50000000010743,
     1.4999999999999891, 2.8963340910603295, 1.7444259796580504, 89.57347614163993,
     3.0450901538490216, 0.008297036098341669),
    (52.56457954918438, 133.71569782953708, 3.1093321172011965, 613.75, 612.2499999999999,
     -0.6999999999999921, 3.1093321172011965, 60.904853194650315, 50.88488464616704,
     3.1145785045275662, 0.00026247266130925766),
    (-1.2422910717455142, 0.8552107936263674, 0.016710988537922872, 900.5, 899.0000000000252,
     0.9, 0.03671098853791932, 109.89341006268295, 1406.8919239741456, 0.023503468627851465,
     -0.0006903562751607868),
]


@pytest.mark.parametrize("row", REFERENCE_QUERIES, ids=[f"s{k}" for k in range(len(REFERENCE_QUERIES))])
def test_kernel_reproduces_the_reference_queries(row):
    x, y, psi, hint, s, lat, head, lrs, rturn, head_ahead, kappa = row
    tt = load_track("reference").tables
    s0 = hint - 1.5
    got = kt.project(tt, x, y, hint)
    np.testing.assert_allclose(got, (s, lat, head), rtol=0.0, atol=1e-12)
    assert kt.roadside_distance(tt, x, y, psi, hint, 300.0) == pytest.approx(lrs, abs=1e-12)
    assert kt.turn_radius_ahead(tt, s0, 120.0) == pytest.approx(rturn, rel=1e-12)
    assert kt.heading_at(tt, s0 + 20.0) == pytest.approx(head_ahead, abs=1e-12)
    assert kt.curvature_at(tt, s0 + 7.0) == pytest.approx(kappa, abs=1e-15)


def test_kernel_is_what_the_track_methods_call():
    track = load_track("city")
    tt = track.tables
    assert track.tables is tt  # built once per track
    rng = np.random.default_rng(2)
    s = rng.uniform(-100.0, 2 * track.length_m, 64)
    lat = rng.uniform(-1.9, 1.9, 64)
    x, y = point_at(track, s, lat)
    psi = track.heading_rad(s) + rng.uniform(-0.2, 0.2, 64)
    horizon = rng.uniform(0.0, 400.0, 64)
    proj = track.project(x, y, s + 1.0)
    px, py = track.position(s)
    point = track.look_ahead(s, 10.0)
    for k in range(64):
        assert kt.project(tt, x[k], y[k], s[k] + 1.0) == (proj.s_m[k], proj.lateral_m[k], proj.heading_rad[k])
        assert kt.position_at(tt, s[k]) == (px[k], py[k])
        assert kt.heading_at(tt, s[k] + 10.0) == point.heading_rad[k] == track.heading_rad_scalar(s[k] + 10.0)
        assert kt.curvature_at(tt, s[k] + 10.0) == point.curvature_per_m[k] == track.curvature_per_m_scalar(s[k] + 10.0)
        assert (kt.turn_radius_ahead(tt, s[k], horizon[k]) == track.turn_radius_ahead(s, horizon)[k]
                == track.turn_radius_ahead_scalar(s[k], horizon[k]))
        assert (kt.roadside_distance(tt, x[k], y[k], psi[k], s[k], 120.0)
                == track.roadside_distance(x, y, psi, s, max_m=120.0)[k]
                == track.roadside_distance_scalar(x[k], y[k], psi[k], s[k], 120.0))
        s_car, lat_car, head_car = kt.project(tt, x[k], y[k], s[k])
        assert kt.march_ray(tt, x[k], y[k], psi[k], s_car, lat_car, head_car, 120.0) ==\
            kt.roadside_distance(tt, x[k], y[k], psi[k], s[k], 120.0)


@jit
def _compiled_caller(tt, x_m, y_m, heading_rad, s_hint_m):
    """A compiled loop's view of the kernel: every query called from numba code."""
    s, lat, head = kt.project(tt, x_m, y_m, s_hint_m)
    px, py = kt.position_at(tt, s)
    return (s, lat, head, kt.heading_at(tt, s + 5.0), kt.curvature_at(tt, s + 5.0), px, py,
            kt.turn_radius_ahead(tt, s, 80.0), kt.roadside_distance(tt, x_m, y_m, heading_rad, s, 300.0))


def test_kernel_is_callable_from_compiled_code():
    track = load_track("reference")
    x, y = point_at(track, 455.5, 1.0)
    psi = float(track.heading_rad(455.5)) + 0.1
    got = _compiled_caller(track.tables, float(x), float(y), psi, 454.0)
    s, lat, head = track.project_scalar(float(x), float(y), 454.0)
    assert got[:3] == (s, lat, head)
    assert got[3:] == (track.heading_rad_scalar(s + 5.0), track.curvature_per_m_scalar(s + 5.0),
                       *(float(v) for v in track.position(s)), track.turn_radius_ahead_scalar(s, 80.0),
                       track.roadside_distance_scalar(float(x), float(y), psi, s))


def test_kernel_imports_no_scipy():
    # the kernel imports only math, typing, numpy and the kernel package (the k-d tree of
    # a global projection stays in hev_gym.sim.tracks)
    tree = ast.parse(Path(kt.__file__).read_text(encoding="utf-8"))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in names if not m.startswith("hev_gym.kernels.")} == {
        "__future__", "math", "typing", "numpy"}


_PLAIN_PYTHON = """
import json
import numpy as np
from hev_gym.sim.tracks import load_track
track = load_track("reference")
s = np.linspace(-20.0, 950.0, 9)
x, y = track.position(s)
x = x + 0.3
psi = track.heading_rad(s) + 0.05
out = [track.project(x, y, s + 1.0), track.project(x, y), track.heading_rad(s),
       track.curvature_per_m(s), track.turn_radius_ahead(s, 150.0),
       track.roadside_distance(x, y, psi, s), track.roadside_distance(x, y, psi),
       [track.roadside_distance_scalar(float(x[0]), float(y[0]), float(psi[0]), float(s[0]))]]
print(json.dumps([np.ravel(o).tolist() for o in out]))
"""


def test_plain_python_kernel_gives_the_compiled_results():
    def run(disable: str) -> list:
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        proc = subprocess.run([sys.executable, "-c", _PLAIN_PYTHON], check=True, capture_output=True,
                              text=True, env=env)
        return json.loads(proc.stdout)

    plain, fast = run("1"), run("0")
    for a, b in zip(plain, fast, strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12)


def test_kernel_gives_nan_for_a_nan_position():
    # a diverged car must get NaN answers, never a read outside the tables
    track = load_track("reference")
    tt = track.tables
    nan = float("nan")
    for s in (nan, float("inf")):
        assert math.isnan(kt.heading_at(tt, s)) and math.isnan(kt.curvature_at(tt, s))
        assert all(math.isnan(v) for v in kt.position_at(tt, s))
        assert math.isnan(kt.turn_radius_ahead(tt, s, 50.0))
        assert math.isnan(kt.march_ray(tt, 0.0, 0.0, 0.0, s, 0.0, 0.0, 300.0))
    assert math.isnan(kt.turn_radius_ahead(tt, 10.0, nan))
    assert all(math.isnan(v) for v in kt.project(tt, nan, 0.0, 10.0))
    assert math.isnan(kt.roadside_distance(tt, nan, 0.0, 0.0, 10.0, 300.0))
    assert math.isnan(kt.roadside_distance(tt, 0.0, 0.0, 0.0, nan, 300.0))
