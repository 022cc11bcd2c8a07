"""The track geometry, compiled: the centreline queries the driver reads (§4.1-§4.3).

The one runtime copy of the track queries (the centreline, its arc-length table and the
conventions are described in ``hev_gym.sim.tracks``, which builds the table once per track
and wraps these functions for numpy arrays). Every query reads a :class:`TrackTables`
built once per track by :func:`track_tables`:

- ``position_at(tt, s_m) -> (x_m, y_m)``, ``heading_at(tt, s_m) -> rad`` and
  ``curvature_at(tt, s_m) -> 1/m``: the centreline at arc length s (wrapped to the lap),
  cubic Hermite between table rows for position and heading (unit tangents and curvature
  as the slopes), linear for curvature;
- ``project(tt, x_m, y_m, s_hint_m) -> (s_m, lateral_m, heading_rad)``: the foot point
  of (x, y) on the centreline by Newton iteration from the hint, so the lateral error εsc
  and the heading σt of (10); s is unwrapped next to the hint;
- ``turn_radius_ahead(tt, s_m, horizon_m) -> m``: Rturn of (13)(15), the smallest radius
  of curvature in [s, s + horizon], O(1) through a sparse table of |κ| maxima;
- ``roadside_distance(tt, x_m, y_m, heading_rad, s_hint_m, max_m) -> m``: Lrs of (13),
  the distance along a straight ray until it leaves the road; ``march_ray`` is its march
  from an already projected start;
- ``*_many``: the same queries over flat arrays (the numpy wrappers of ``hev_gym.sim.tracks``).

Conventions: s is the arc length from the start line [m]; headings are radians from +x,
counter-clockwise, wrapped to [-π, π); curvature and lateral offsets are positive to the
left. Nothing here imports scipy: the global projection without a hint (a k-d tree for
the start row) stays in ``hev_gym.sim.tracks``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hev_gym.kernels.jit import jit

STRAIGHT_RADIUS_M = 1.0e6
"""Radius reported for a stretch with no curvature, so ``kturn / Rturn`` and
``kv · Rturn`` of (13)(15) stay finite (a 1000 km radius is a straight for any car)."""

PROJECT_MAX_ITER = 12
"""Newton iterations of :func:`project` at most (a hint a few metres off needs 2-4)."""

PROJECT_TOL_M = 1.0e-9
"""The iteration stops when the Newton step is shorter than this [m]."""

PROJECT_MAX_STEP_M = 10.0
"""Largest Newton step [m]: a hint far off walks towards the foot point, never jumps."""

RAY_TURNED_EPS = 1.0e-9
"""A ray whose direction has a tangent component below this has turned across the track."""

# columns of TrackTables.centreline
X_M, Y_M, HEADING_RAD, CURVATURE_PER_M, COS_HEADING, SIN_HEADING = range(6)
# columns of TrackTables.rays
RAY_COS, RAY_SIN, RAY_ALONG_M, RAY_NORMAL_M = range(4)


class TrackTables(NamedTuple):
    """What the track kernels read for one track (units in the names).

    Row k of ``centreline`` is at s = k·ds; row N repeats row 0 (its heading is
    unwrapped: heading[N] = heading[0] ± 2π). ``rays`` holds rows 0..N-1 repeated for
    three laps, so a march that starts in the middle lap needs no modulo. The columns are
    packed by row (one table read per row, and few arrays for numba to pass per call).
    """

    ds_m: float
    """Row spacing of the arc-length table [m]."""
    length_m: float
    """Centreline length of one lap [m]."""
    width_m: float
    """Road width [m]: the road edges are width/2 either side of the centreline."""
    max_curvature_per_m: float
    """Largest |κ| on the lap [1/m]."""
    straight_radius_m: float
    """Rturn reported without curvature [m] (:data:`STRAIGHT_RADIUS_M`)."""
    project_max_iter: float
    """Newton iterations of :func:`project` at most."""
    project_tol_m: float
    """Newton step [m] below which :func:`project` has converged."""
    project_max_step_m: float
    """Largest Newton step of :func:`project` [m]."""
    centreline: np.ndarray
    """(N + 1, 6) per row: x [m], y [m], heading (unwrapped) [rad], signed curvature
    [1/m] (+ left), cos and sin of the heading (the unit tangent); columns ``X_M`` ...
    ``SIN_HEADING``."""
    rays: np.ndarray
    """(3N, 4) per row of three laps: the unit tangent t (cos, sin), c·t and c·n [m] (c
    the row's position, n its left normal); columns ``RAY_COS`` ... ``RAY_NORMAL_M``."""
    abs_curvature_levels: np.ndarray
    """(L, 2N + 1) sparse table of |κ| maxima: ``[j, i]`` is the max over rows
    [i, i + 2**j) (rows of two laps and one more)."""


def track_tables(track: Any) -> TrackTables:
    """Return the :class:`TrackTables` of a ``hev_gym.sim.tracks.Track`` (its centreline table).

    Build it once per track (``Track.tables`` caches it). The arrays are fresh contiguous
    float64 copies, writeable, so a pickled or deep-copied table has the same numba type.
    """
    tab = track.centreline
    x = np.array(tab.x_m, dtype=np.float64)
    y = np.array(tab.y_m, dtype=np.float64)
    heading = np.array(tab.heading_rad, dtype=np.float64)
    kappa = np.array(tab.curvature_per_m, dtype=np.float64)
    c, s = np.cos(heading), np.sin(heading)

    return TrackTables(
        ds_m=float(tab.ds_m),
        length_m=float(tab.length_m),
        width_m=float(track.width_m),
        max_curvature_per_m=float(np.max(np.abs(kappa))),
        straight_radius_m=STRAIGHT_RADIUS_M,
        project_max_iter=float(PROJECT_MAX_ITER),
        project_tol_m=PROJECT_TOL_M,
        project_max_step_m=PROJECT_MAX_STEP_M,
        centreline=np.ascontiguousarray(np.stack([x, y, heading, kappa, c, s], axis=-1)),
        rays=np.ascontiguousarray(np.tile(np.stack([c, s, x * c + y * s, y * c - x * s],
                                                   axis=-1)[:-1], (3, 1))),
        abs_curvature_levels=_abs_curvature_levels(kappa),
    )


def _abs_curvature_levels(kappa: np.ndarray) -> np.ndarray:
    """Return the sparse max table of |κ| (see ``TrackTables.abs_curvature_levels``)."""
    k = np.abs(kappa[:-1])
    n = k.size
    levels = [np.concatenate([k, k, k[:1]])]
    width = 1
    while 2 * width <= n + 1:
        prev = levels[-1]
        nxt = prev.copy()
        nxt[:-width] = np.maximum(prev[:-width], prev[width:])
        levels.append(nxt)
        width *= 2
    return np.ascontiguousarray(np.stack(levels))


# --------------------------------------------------------------------------- interpolation


@jit
def wrap_angle(a_rad: float) -> float:
    """Return an angle wrapped to [-π, π) [rad]."""
    return (a_rad + math.pi) % (2.0 * math.pi) - math.pi


@jit
def locate(tt: TrackTables, s_m: float) -> tuple[int, float]:
    """Return the table row i below s (wrapped to the lap) and the fraction t in [0, 1].

    A NaN or infinite s gives row 0 and t = NaN, so every query returns NaN, never reads
    outside the table.
    """
    f = (s_m % tt.length_m) / tt.ds_m
    i = min(int(f), tt.centreline.shape[0] - 2) if f >= 0.0 else 0
    return i, f - i


@jit
def hermite_basis(t: float) -> tuple[float, float, float, float]:
    """Return the cubic Hermite basis (h00, h10, h01, h11) at fraction t."""
    omt = 1.0 - t
    return ((1.0 + 2.0 * t) * omt * omt, t * omt * omt, t * t * (3.0 - 2.0 * t),
            t * t * (t - 1.0))


@jit
def _position_row(tt: TrackTables, i: int, t: float) -> tuple[float, float]:
    """Return the Hermite position between rows i and i + 1 (unit tangents as slopes)."""
    h00, h10, h01, h11 = hermite_basis(t)
    h10 = h10 * tt.ds_m
    h11 = h11 * tt.ds_m
    a = tt.centreline[i]
    b = tt.centreline[i + 1]
    x = h00 * a[X_M] + h10 * a[COS_HEADING] + h01 * b[X_M] + h11 * b[COS_HEADING]
    y = h00 * a[Y_M] + h10 * a[SIN_HEADING] + h01 * b[Y_M] + h11 * b[SIN_HEADING]
    return x, y


@jit
def _heading_row(tt: TrackTables, i: int, t: float) -> float:
    """Return the unwrapped Hermite heading between rows i and i + 1 (curvature as slope)."""
    h00, h10, h01, h11 = hermite_basis(t)
    a = tt.centreline[i]
    b = tt.centreline[i + 1]
    return (h00 * a[HEADING_RAD] + h10 * tt.ds_m * a[CURVATURE_PER_M]
            + h01 * b[HEADING_RAD] + h11 * tt.ds_m * b[CURVATURE_PER_M])


@jit
def _curvature_row(tt: TrackTables, i: int, t: float) -> float:
    """Return the linear curvature between rows i and i + 1 [1/m]."""
    return (1.0 - t) * tt.centreline[i, CURVATURE_PER_M] + t * tt.centreline[i + 1, CURVATURE_PER_M]


@jit
def position_at(tt: TrackTables, s_m: float) -> tuple[float, float]:
    """Return the centreline position (x_m, y_m) at arc length s_m (§4.1)."""
    i, t = locate(tt, s_m)
    return _position_row(tt, i, t)


@jit
def heading_at(tt: TrackTables, s_m: float) -> float:
    """Return the centreline heading at s_m [rad], wrapped: σt of (10) at a target point."""
    i, t = locate(tt, s_m)
    return wrap_angle(_heading_row(tt, i, t))


@jit
def curvature_at(tt: TrackTables, s_m: float) -> float:
    """Return the signed centreline curvature at s_m [1/m] (+ for a left turn)."""
    i, t = locate(tt, s_m)
    return _curvature_row(tt, i, t)


# --------------------------------------------------------------------------- queries


@jit
def project(tt: TrackTables, x_m: float, y_m: float,
            s_hint_m: float) -> tuple[float, float, float]:
    """Return the foot point of (x, y) on the centreline: (s_m, lateral_m, heading_rad).

    εsc of (10) is ``lateral_m`` (+ left of the centreline), σt the centreline heading
    there (wrapped). Newton on g(s) = (p − c(s))·t(s) from ``s_hint_m`` (within a few
    metres of the answer): g'(s) = −(1 − κ·lat), floored at 0.2, steps clipped to
    ``project_max_step_m``; ``s_m`` is unwrapped next to the hint, so a running total
    distance carries across laps.
    """
    s = s_hint_m
    lat = 0.0
    heading = 0.0
    for _ in range(int(tt.project_max_iter)):
        i, t = locate(tt, s)
        cx, cy = _position_row(tt, i, t)
        heading = _heading_row(tt, i, t)
        kappa = _curvature_row(tt, i, t)
        c = math.cos(heading)
        sn = math.sin(heading)
        ex = x_m - cx
        ey = y_m - cy
        lat = ey * c - ex * sn
        step = (ex * c + ey * sn) / max(1.0 - kappa * lat, 0.2)
        if abs(step) < tt.project_tol_m:
            break
        s += min(max(step, -tt.project_max_step_m), tt.project_max_step_m)
    return s, lat, wrap_angle(heading)


@jit
def turn_radius_ahead(tt: TrackTables, s_m: float, horizon_m: float) -> float:
    """Return Rturn of (13)(15): the smallest radius of curvature in [s, s + horizon] [m].

    |κ| is linear between rows, so the window's maximum is at its two ends or at a row
    inside; the rows come from the sparse max table in O(1). A horizon is clipped to
    [0, one lap]; no curvature reports ``straight_radius_m``; a NaN s or horizon gives NaN.
    """
    length = tt.length_m
    h = min(max(horizon_m, 0.0), length)
    f = (s_m % length) / tt.ds_m
    f_end = f + h / tt.ds_m
    if not (f >= 0.0 and f_end >= f):
        return math.nan
    k0 = abs(curvature_at(tt, s_m))
    k1 = abs(curvature_at(tt, s_m + h))
    kmax = max(k0, k1)
    i0 = int(f) + 1
    i1 = int(f_end)
    if i1 >= i0:
        span = i1 - i0 + 1
        lvl = 0
        while (2 << lvl) <= span:  # floor(log2(span))
            lvl += 1
        rows = max(tt.abs_curvature_levels[lvl, i0],
                   tt.abs_curvature_levels[lvl, i0 + span - (1 << lvl)])
        kmax = max(kmax, rows)
    return 1.0 / max(kmax, 1.0 / tt.straight_radius_m)


@jit
def march_ray(tt: TrackTables, x_m: float, y_m: float, heading_rad: float, s_m: float,
              lateral_m: float, track_heading_rad: float, max_m: float) -> float:
    """Return Lrs of (13) for a ray whose start (x, y) projects to (s_m, lateral_m, track_heading_rad).

    Row j of the table has position c, unit tangent t and left normal n. The ray p + d·e
    meets the normal line of row j at d = (c − p)·t / (e·t), with lateral offset
    n·(p − c) + d·(n·e). Rows are visited one at a time in the ray's direction along the
    track until the ray is off the road (|lateral| > width/2), has turned across the track
    (e·t of the wrong sign: it meets no further normal) or is past ``max_m``; the exit is
    then interpolated between the last two normals (the lateral offset is linear between
    them), or, for a ray turned across, taken through the edge it heads for as on a
    straight from the last normal crossed. A start off the road gives 0; the result is in
    [0, max_m] (NaN for a NaN or infinite s).
    """
    half = tt.width_m / 2.0
    if abs(lateral_m) > half:
        return 0.0
    n_rows = tt.centreline.shape[0] - 1
    ex = math.cos(heading_rad)
    ey = math.sin(heading_rad)
    sg = 1 if math.cos(heading_rad - track_heading_rad) >= 0.0 else -1
    f = (s_m % tt.length_m) / tt.ds_m
    if not f >= 0.0:
        return math.nan
    if f >= n_rows:  # s a hair below a whole lap rounds up to the lap
        f -= n_rows
    start = n_rows + (math.floor(f) + 1 if sg > 0 else math.ceil(f) - 1)
    # a ray on the road for max_m crosses at most this many normals (|κ|·w/2 < 1)
    rows_needed = max_m / tt.ds_m / (1.0 - tt.max_curvature_per_m * half)
    n_march = min(n_rows, int(math.ceil(rows_needed)) + 2) if rows_needed < n_rows else n_rows
    d0 = 0.0
    l0 = lateral_m
    for k in range(n_march):
        row = tt.rays[start + sg * k]
        tx = row[RAY_COS]
        ty = row[RAY_SIN]
        e_t = ex * tx + ey * ty
        e_n = ey * tx - ex * ty
        d = (row[RAY_ALONG_M] - x_m * tx - y_m * ty) / e_t
        lat = y_m * tx - x_m * ty - row[RAY_NORMAL_M] + d * e_n
        turned = sg * e_t <= RAY_TURNED_EPS
        if turned or abs(lat) > half or d >= max_m:
            if turned:
                en = e_n
                if abs(en) < RAY_TURNED_EPS:
                    en = math.copysign(RAY_TURNED_EPS, en)
                lrs = d0 + (math.copysign(half, en) - l0) / en
            elif abs(lat) > half:
                frac = min(max((math.copysign(half, lat) - l0) / (lat - l0), 0.0), 1.0)
                lrs = d0 + frac * (d - d0)
            else:
                lrs = max_m
            return min(max(lrs, 0.0), max_m)
        d0 = d
        l0 = lat
    return min(max(d0, 0.0), max_m)


@jit
def roadside_distance(tt: TrackTables, x_m: float, y_m: float, heading_rad: float,
                      s_hint_m: float, max_m: float) -> float:
    """Return Lrs of (13) from (x, y) along ``heading_rad`` [m]: :func:`project` from the
    hint, then :func:`march_ray`."""
    s, lat, head = project(tt, x_m, y_m, s_hint_m)
    return march_ray(tt, x_m, y_m, heading_rad, s, lat, head, max_m)


# --------------------------------------------------------------------------- batches


@jit
def position_many(tt: TrackTables, s_m: np.ndarray, x_out: np.ndarray,
                  y_out: np.ndarray) -> None:
    """Write :func:`position_at` of each s into ``x_out``, ``y_out`` (flat arrays)."""
    for k in range(s_m.size):
        x_out[k], y_out[k] = position_at(tt, s_m[k])


@jit
def heading_many(tt: TrackTables, s_m: np.ndarray, out: np.ndarray) -> None:
    """Write :func:`heading_at` of each s into ``out`` (flat arrays)."""
    for k in range(s_m.size):
        out[k] = heading_at(tt, s_m[k])


@jit
def curvature_many(tt: TrackTables, s_m: np.ndarray, out: np.ndarray) -> None:
    """Write :func:`curvature_at` of each s into ``out`` (flat arrays)."""
    for k in range(s_m.size):
        out[k] = curvature_at(tt, s_m[k])


@jit
def point_many(tt: TrackTables, s_m: np.ndarray, out: np.ndarray) -> None:
    """Write (x, y, heading, curvature) at each s into the rows of ``out`` (n, 4)."""
    for k in range(s_m.size):
        i, t = locate(tt, s_m[k])
        out[k, 0], out[k, 1] = _position_row(tt, i, t)
        out[k, 2] = wrap_angle(_heading_row(tt, i, t))
        out[k, 3] = _curvature_row(tt, i, t)


@jit
def turn_radius_ahead_many(tt: TrackTables, s_m: np.ndarray, horizon_m: np.ndarray,
                           out: np.ndarray) -> None:
    """Write :func:`turn_radius_ahead` of each (s, horizon) into ``out`` (flat arrays)."""
    for k in range(s_m.size):
        out[k] = turn_radius_ahead(tt, s_m[k], horizon_m[k])


@jit
def project_many(tt: TrackTables, x_m: np.ndarray, y_m: np.ndarray, s_hint_m: np.ndarray,
                 out: np.ndarray) -> None:
    """Write :func:`project` of each point into the rows of ``out`` (n, 3): s, lateral, heading."""
    for k in range(x_m.size):
        out[k, 0], out[k, 1], out[k, 2] = project(tt, x_m[k], y_m[k], s_hint_m[k])


@jit
def roadside_distance_many(tt: TrackTables, x_m: np.ndarray, y_m: np.ndarray,
                           heading_rad: np.ndarray, s_hint_m: np.ndarray, max_m: float,
                           out: np.ndarray) -> None:
    """Write :func:`roadside_distance` of each ray into ``out`` (flat arrays)."""
    for k in range(x_m.size):
        out[k] = roadside_distance(tt, x_m[k], y_m[k], heading_rad[k], s_hint_m[k], max_m)
