"""Test tracks: track files, the spline centreline, geometry queries, procedural tracks.

Thesis Part I §4.1: a track is a list of check-points drawn by the user and joined by
cubic splines in X and Y; it is flat (slope 0°) and the road edges lie 2 m either side
of the centreline (a 4 m wide road). The driver (§4.2, §4.3) reads from it the lateral
error εsc and the heading σt of the target point for steering (10), the radius Rturn of
the next turn and the distance Lrs to the roadside straight ahead for the pedal (13)-(16).
Part II §2.7 / §3.4 run every candidate vehicle on a 900.21 m reference track (Fig. 73 /
Fig. 80) that is not given as data; ``tracks/reference.json`` is a track designed here in
its spirit (see ``docs/deviations/tracks.md``).

Conventions used by every query:

* ``s`` is the arc length along the centreline in metres from the first check-point
  (the start/finish line). Queries take any real ``s`` and wrap it, so ``s`` and
  ``s + length_m`` give the same answer; a lap counter therefore only needs the total
  distance ``s_total`` (see :meth:`Track.progress`).
* Headings are in radians from the +x axis, counter-clockwise, wrapped to [-π, π).
* Curvature is signed, positive for a left turn; lateral offsets are positive to the
  left of the centreline (looking along increasing ``s``).

The centreline is built once per track: a periodic cubic spline through the check-points
parametrised by chord length, re-parametrised by arc length into a dense table (spacing
about 0.25 m) of position, heading and curvature. Queries interpolate that table (cubic
Hermite for position and heading, linear for curvature), so each costs O(1) per point.
They are written once, as the compiled kernels of ``hev_gym.kernels.track`` over the
track's :attr:`Track.tables`; the methods here take numpy arrays of any shape as well as
scalars and loop over those kernels (the ``*_scalar`` methods call one kernel for one
query, a few hundred nanoseconds to a few microseconds).
"""

from __future__ import annotations

import difflib
import functools
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from hev_gym.core.checks import require_int, require_range
from hev_gym.kernels import track as kt
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.track import STRAIGHT_RADIUS_M, TrackTables

DEFAULT_WIDTH_M = 4.0
"""Road width: the road limits are 2 m either side of the centreline (§4.1)."""

TABLE_SPACING_M = 0.25
"""Target spacing of the arc-length table. The Hermite position error is O(h⁴κ³), far
below a millimetre at the 8 m minimum radius; 0.25 m keeps a 20 km track under 100k rows."""

MIN_TURN_RADIUS_M = 8.0
"""Smallest centreline radius allowed on bundled and procedural tracks (task brief)."""

EDGE_FOLD_LIMIT = 0.9
"""Largest |κ|·width/2 accepted on any track: at 1 the inner road edge folds into a cusp
and the (s, lateral) coordinates stop being one-to-one; 10 % margin keeps them well posed."""

MIN_CHECKPOINT_SPACING_M = 1.0e-3
"""Consecutive check-points closer than this count as duplicates."""

TRACK_LENGTH_RANGE_M = (300.0, 20000.0)
"""Lengths ``make_track`` accepts: from shorter than the reference lap to a long circuit."""

TRACK_FILE_KEYS = ("name", "source", "width_m", "closed", "checkpoints_m")
"""Keys of a track file; only ``checkpoints_m`` is required."""

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)

# the kernels called from Python without numba's per-call type dispatch (every Track's
# tables have the same numba type; the wrappers pass floats)
_project = FixedTypes(kt.project)
_heading_at = FixedTypes(kt.heading_at)
_curvature_at = FixedTypes(kt.curvature_at)
_turn_radius_ahead = FixedTypes(kt.turn_radius_ahead)
_roadside_distance = FixedTypes(kt.roadside_distance)


class Projection(NamedTuple):
    """Nearest centreline point of a query position (see :meth:`Track.project`)."""

    s_m: np.ndarray
    """Arc length of the nearest centreline point [m]."""
    lateral_m: np.ndarray
    """Lateral error εsc, positive when the position is left of the centreline [m]."""
    heading_rad: np.ndarray
    """Centreline heading σt at that point [rad], wrapped to [-π, π)."""


class TrackPoint(NamedTuple):
    """A point of the centreline (see :meth:`Track.look_ahead`)."""

    s_m: np.ndarray
    """Arc length, unwrapped (``s + distance``) [m]."""
    x_m: np.ndarray
    """Position x [m]."""
    y_m: np.ndarray
    """Position y [m]."""
    heading_rad: np.ndarray
    """Centreline heading [rad], wrapped to [-π, π)."""
    curvature_per_m: np.ndarray
    """Signed curvature 1/Rturn [1/m], positive for a left turn."""


class CentrelineTable(NamedTuple):
    """The dense arc-length table: row k is at ``s = k · ds``; row N repeats row 0."""

    ds_m: float
    length_m: float
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray  # unwrapped: heading[N] = heading[0] ± 2π
    curvature_per_m: np.ndarray


# --------------------------------------------------------------------------------------
# Design: the track definition, validated
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class Track:
    """A flat closed-loop track: a spline centreline through check-points and a width.

    Build one from check-points, from a file (:func:`load_track`) or procedurally
    (:func:`make_track`). The object is immutable and hashable; its geometry table is
    built once in ``__post_init__``. Construction raises ``ValueError`` when the
    check-points are malformed or the road is not a simple band: the road edges (the
    centreline offset by ±width/2) must not cross and |κ|·width/2 must stay below
    :data:`EDGE_FOLD_LIMIT`.
    """

    checkpoints_m: tuple[tuple[float, float], ...]
    """Check-points (x, y) [m] of §4.1, in driving order; the first is the start/finish
    line. The loop closes from the last point back to the first (do not repeat it)."""
    width_m: float = DEFAULT_WIDTH_M
    """Road width [m]; the thesis road is 4 m wide (§4.1)."""
    name: str = "custom"
    """Short name of the track."""
    source: str = ""
    """Where the track comes from (a sentence)."""
    closed: bool = True
    """Closed loop; the only kind supported."""
    _table: CentrelineTable = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "checkpoints_m", _validated_checkpoints(self.checkpoints_m))
        object.__setattr__(
            self, "width_m", require_range("track.width_m", self.width_m, 0.0, 100.0,
                                           low_open=True, unit="m")
        )
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"track.name={self.name!r} must be a non-empty string")
        if not isinstance(self.source, str):
            raise ValueError(f"track.source={self.source!r} must be a string")
        if self.closed is not True:
            raise ValueError(f"track.closed={self.closed!r}: only closed loops (true) are supported")
        object.__setattr__(self, "_table", _build_centreline(np.array(self.checkpoints_m)))
        problems = self.road_problems()
        if problems:
            raise ValueError(f"track {self.name!r}: " + "; ".join(problems))

    def __repr__(self) -> str:
        return (f"Track(name={self.name!r}, length_m={self.length_m:.2f}, width_m={self.width_m:g}, "
                f"checkpoints={len(self.checkpoints_m)})")

    # ---- derived values --------------------------------------------------------------

    @property
    def centreline(self) -> CentrelineTable:
        """Return the dense arc-length table of the centreline (read-only arrays)."""
        return self._table

    @functools.cached_property
    def tables(self) -> TrackTables:
        """Return the :class:`~hev_gym.kernels.track.TrackTables` the compiled queries read.

        Built on first use and kept with the track (it pickles and deep-copies with it).
        """
        return kt.track_tables(self)

    @property
    def length_m(self) -> float:
        """Return the centreline length of one lap [m]."""
        return self._table.length_m

    @property
    def max_curvature_per_m(self) -> float:
        """Return the largest |curvature| on the centreline [1/m]."""
        return float(np.max(np.abs(self._table.curvature_per_m)))

    @property
    def min_turn_radius_m(self) -> float:
        """Return the smallest centreline radius of curvature on the lap [m]."""
        return 1.0 / max(self.max_curvature_per_m, 1.0 / STRAIGHT_RADIUS_M)

    def road_problems(self) -> list[str]:
        """Return the reasons the road is not a simple band (empty when it is).

        Checks that |κ|·width/2 < :data:`EDGE_FOLD_LIMIT` everywhere and that no two
        segments of the edge polylines (table spacing) intersect, which also catches a
        centreline that crosses itself and two stretches of road that overlap.
        """
        problems = []
        tab = self._table
        fold = np.abs(tab.curvature_per_m[:-1]) * self.width_m / 2.0
        k = int(np.argmax(fold))
        if fold[k] >= EDGE_FOLD_LIMIT:
            problems.append(
                f"turn radius {1.0 / abs(tab.curvature_per_m[k]):.3g} m at s={k * tab.ds_m:.1f} m"
                f" is too tight for a {self.width_m:g} m wide road (needs > "
                f"{self.width_m / 2.0 / EDGE_FOLD_LIMIT:.3g} m)"
            )
        crossing = _first_edge_crossing(self)
        if crossing is not None:
            problems.append(f"the road edges intersect near s={crossing:.1f} m (the road overlaps itself)")
        return problems

    # ---- geometry queries: numpy wrappers of the kernels -------------------------------

    def position(self, s_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return the centreline position ``(x_m, y_m)`` at arc length ``s_m``."""
        s, shape = _flat(s_m)
        x, y = np.empty_like(s), np.empty_like(s)
        kt.position_many(self.tables, s, x, y)
        return _shaped(x, shape), _shaped(y, shape)

    def heading_rad(self, s_m: ArrayLike) -> np.ndarray:
        """Return the centreline heading at ``s_m`` [rad], wrapped to [-π, π)."""
        s, shape = _flat(s_m)
        out = np.empty_like(s)
        kt.heading_many(self.tables, s, out)
        return _shaped(out, shape)

    def curvature_per_m(self, s_m: ArrayLike) -> np.ndarray:
        """Return the signed centreline curvature at ``s_m`` [1/m] (+ for a left turn)."""
        s, shape = _flat(s_m)
        out = np.empty_like(s)
        kt.curvature_many(self.tables, s, out)
        return _shaped(out, shape)

    def look_ahead(self, s_m: ArrayLike, distance_m: ArrayLike) -> TrackPoint:
        """Return the centreline point ``distance_m`` ahead of ``s_m`` (the target point of (10))."""
        s_ahead = np.asarray(s_m, dtype=float) + np.asarray(distance_m, dtype=float)
        s, shape = _flat(s_ahead)
        out = np.empty((s.size, 4))
        kt.point_many(self.tables, s, out)
        return TrackPoint(s_ahead, *(_shaped(out[:, c], shape) for c in range(4)))

    def turn_radius_ahead(self, s_m: ArrayLike, horizon_m: ArrayLike) -> np.ndarray:
        """Return Rturn of (13)(15): the smallest radius of curvature in [s, s + horizon] [m].

        A stretch without curvature reports :data:`STRAIGHT_RADIUS_M`; horizons longer
        than a lap are cut to one lap. O(1) per query through a sparse max table.
        """
        s, h = np.broadcast_arrays(np.asarray(s_m, dtype=float), np.asarray(horizon_m, dtype=float))
        shape = s.shape
        s, _ = _flat(s)
        h, _ = _flat(h)
        out = np.empty_like(s)
        kt.turn_radius_ahead_many(self.tables, s, h, out)
        return _shaped(out, shape)

    def project(
        self,
        x_m: ArrayLike,
        y_m: ArrayLike,
        s_hint: ArrayLike | None = None,
    ) -> Projection:
        """Return the nearest centreline point ``(s, lateral_error_m, heading_rad)`` of (x, y).

        Without ``s_hint`` the search is global (k-d tree over the table for the start,
        then the Newton iteration of :func:`hev_gym.kernels.track.project`) and ``s`` is
        in [0, length). With ``s_hint`` (the previous step's ``s``, within a few metres of
        the answer) the search is local, O(1) per point, and ``s`` is returned unwrapped
        next to the hint, so a running ``s_total`` carries across laps. Scalar inputs
        give floats.
        """
        if np.ndim(x_m) == 0 and np.ndim(y_m) == 0 and np.ndim(s_hint) == 0:
            x, y = float(x_m), float(y_m)
            if s_hint is None:
                s, lat, heading = _project(self.tables, x, y, float(self._nearest_s(x, y)))
                return Projection(s % self.length_m, lat, heading)
            return Projection(*_project(self.tables, x, y, float(s_hint)))
        if s_hint is None:
            x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
            hint = self._nearest_s(x.ravel(), y.ravel())
        else:
            x, y, hint = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x_m, y_m, s_hint)))
        shape = x.shape
        out = np.empty((x.size, 3))
        kt.project_many(self.tables, _flat(x)[0], _flat(y)[0], _flat(hint)[0], out)
        s = out[:, 0].reshape(shape)
        if s_hint is None:
            s = np.mod(s, self.length_m)
        return Projection(s, out[:, 1].reshape(shape), out[:, 2].reshape(shape))

    def roadside_distance(
        self,
        x_m: ArrayLike,
        y_m: ArrayLike,
        heading_rad: ArrayLike,
        s_hint: ArrayLike | None = None,
        max_m: float = 300.0,
    ) -> np.ndarray:
        """Return Lrs of (13): the distance along the car's heading until the ray leaves the road [m].

        The straight ray from (x, y) along ``heading_rad`` is marched across the normals
        of the centreline table (:func:`hev_gym.kernels.track.march_ray`); its lateral
        offset is interpolated between normals and the first crossing of |lateral| =
        width/2 ends it. A car already off the road gets 0; a ray still on the road after
        ``max_m`` gets ``max_m``. ``s_hint`` as in :meth:`project`; vectorised over the
        inputs.
        """
        max_m = require_range("roadside_distance.max_m", max_m, 0.0, None, low_open=True, unit="m")
        if s_hint is not None and all(np.ndim(v) == 0 for v in (x_m, y_m, heading_rad, s_hint)):
            return np.asarray(_roadside_distance(self.tables, float(x_m), float(y_m), float(heading_rad),
                                                 float(s_hint), max_m))
        x, y, psi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x_m, y_m, heading_rad)))
        shape = x.shape
        x, y, psi = _flat(x)[0], _flat(y)[0], _flat(psi)[0]
        if s_hint is None:
            hint = self._nearest_s(x, y)
        else:
            hint = _flat(np.broadcast_to(np.asarray(s_hint, dtype=float), shape))[0]
        if x.size == 1:
            lrs = _roadside_distance(self.tables, float(x[0]), float(y[0]), float(psi[0]),
                                     float(hint[0]), max_m)
            return np.full(shape, lrs)
        out = np.empty_like(x)
        kt.roadside_distance_many(self.tables, x, y, psi, hint, max_m, out)
        return out.reshape(shape)

    # ---- one query in plain floats (the kernel itself, for a caller's inner loop) ------

    def project_scalar(self, x_m: float, y_m: float, s_hint: float) -> tuple[float, float, float]:
        """Return :meth:`project` with a hint for one point: (s_m, lateral_m, heading_rad) floats.

        ``s`` is unwrapped next to ``s_hint``.
        """
        return _project(self.tables, float(x_m), float(y_m), float(s_hint))

    def curvature_per_m_scalar(self, s_m: float) -> float:
        """Return :meth:`curvature_per_m` at one ``s_m`` as a float [1/m]."""
        return _curvature_at(self.tables, float(s_m))

    def heading_rad_scalar(self, s_m: float) -> float:
        """Return :meth:`heading_rad` (also ``look_ahead(...).heading_rad``) at one ``s_m`` [rad]."""
        return _heading_at(self.tables, float(s_m))

    def turn_radius_ahead_scalar(self, s_m: float, horizon_m: float) -> float:
        """Return :meth:`turn_radius_ahead` for one query as a float [m]."""
        return _turn_radius_ahead(self.tables, float(s_m), float(horizon_m))

    def roadside_distance_scalar(self, x_m: float, y_m: float, heading_rad: float,
                                 s_hint: float, max_m: float = 300.0) -> float:
        """Return :meth:`roadside_distance` for one ray with a hint as a float [m]."""
        max_m = require_range("roadside_distance.max_m", max_m, 0.0, None, low_open=True, unit="m")
        return _roadside_distance(self.tables, float(x_m), float(y_m), float(heading_rad),
                                  float(s_hint), max_m)

    def progress(self, s_total_m: ArrayLike) -> np.ndarray:
        """Return the number of laps covered by a total distance ``s_total_m`` (1.0 = one lap)."""
        return np.asarray(s_total_m, dtype=float) / self.length_m

    def edges_m(self, spacing_m: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Return the (left, right) road edges as closed ``(n, 2)`` polylines sampled every ``spacing_m``."""
        spacing_m = require_range("edges_m.spacing_m", spacing_m, 0.0, None, low_open=True, unit="m")
        n = max(8, int(math.ceil(self.length_m / spacing_m)))
        s = np.linspace(0.0, self.length_m, n + 1)
        x, y = self.position(s)
        h = self.heading_rad(s)
        half = self.width_m / 2.0
        left = np.stack([x - half * np.sin(h), y + half * np.cos(h)], axis=-1)
        right = np.stack([x + half * np.sin(h), y - half * np.cos(h)], axis=-1)
        return left, right

    # ---- files -----------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Return the track as the JSON-ready dictionary of a track file."""
        return {
            "name": self.name,
            "source": self.source,
            "width_m": self.width_m,
            "closed": True,
            "checkpoints_m": [[x, y] for x, y in self.checkpoints_m],
        }

    def save(self, path: str | Path) -> Path:
        """Return the path after writing the track file (JSON, one check-point per line)."""
        path = Path(path)
        path.write_text(_dumps_track(self.to_dict()), encoding="utf-8")
        return path

    @classmethod
    def from_dict(cls, data: dict[str, Any], origin: str = "track data") -> Track:
        """Return the track described by a track-file dictionary; errors start with ``origin``."""
        try:
            if not isinstance(data, dict):
                raise ValueError(f"expected a JSON object, got {type(data).__name__}")
            unknown = sorted(set(data) - set(TRACK_FILE_KEYS))
            if unknown:
                hint = difflib.get_close_matches(unknown[0], TRACK_FILE_KEYS, n=1, cutoff=0.5)
                extra = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise ValueError(f"unknown key {unknown[0]!r}{extra}; allowed keys: "
                                 f"{', '.join(TRACK_FILE_KEYS)}")
            if "checkpoints_m" not in data:
                raise ValueError("missing key 'checkpoints_m' (the list of [x, y] check-points)")
            return cls(
                checkpoints_m=data["checkpoints_m"],
                width_m=data.get("width_m", DEFAULT_WIDTH_M),
                name=data.get("name", "custom"),
                source=data.get("source", ""),
                closed=data.get("closed", True),
            )
        except ValueError as err:
            raise ValueError(f"{origin}: {err}") from None

    # ---- internals -------------------------------------------------------------------

    def _nearest_s(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Return the arc length of the table row nearest to (x, y): a global projection's start."""
        points = (x, y) if np.ndim(x) == 0 else np.stack([x, y], axis=-1)
        _, idx = self._kdtree.query(points)
        return np.asarray(idx, dtype=float) * self._table.ds_m

    @functools.cached_property
    def _kdtree(self) -> cKDTree:
        tab = self._table
        return cKDTree(np.stack([tab.x_m[:-1], tab.y_m[:-1]], axis=-1))


# --------------------------------------------------------------------------------------
# One-time geometry: spline, arc-length table, road check
# --------------------------------------------------------------------------------------


def _validated_checkpoints(points) -> tuple[tuple[float, float], ...]:
    """Return the check-points as a tuple of float pairs, or raise naming the problem."""
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("track.checkpoints_m must be a list of [x, y] pairs of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"track.checkpoints_m must be a list of [x, y] pairs, got shape {arr.shape}")
    if arr.shape[0] < 4:
        raise ValueError(f"track.checkpoints_m has {arr.shape[0]} points; a closed track needs at least 4")
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"track.checkpoints_m[{i}]={arr[i].tolist()} is not finite")
    gaps = np.hypot(*(np.roll(arr, -1, axis=0) - arr).T)
    dup = np.flatnonzero(gaps < MIN_CHECKPOINT_SPACING_M)
    if dup.size:
        i = int(dup[0])
        j = (i + 1) % arr.shape[0]
        what = ("the last check-point repeats the first (list each point once; the loop closes itself)"
                if j == 0 else f"track.checkpoints_m[{i}] and [{j}] are duplicates")
        raise ValueError(f"{what}: consecutive points closer than {MIN_CHECKPOINT_SPACING_M:g} m")
    return tuple((float(px), float(py)) for px, py in arr)


def _build_centreline(points: np.ndarray, spacing_m: float = TABLE_SPACING_M) -> CentrelineTable:
    """Return the arc-length table of the periodic cubic spline through ``points``.

    The spline (§4.1: each section a cubic in X and Y) is parametrised by cumulative chord
    length u; the arc length s(u) is integrated with 5-point Gauss-Legendre on ≤ 1 m
    sub-intervals of each section (the speed |dC/du| is smooth inside a section), then
    s(u) is inverted on a uniform s grid by Newton iteration.
    """
    loop = np.vstack([points, points[:1]])
    chord = np.hypot(*np.diff(loop, axis=0).T)
    knots = np.concatenate([[0.0], np.cumsum(chord)])
    spline = CubicSpline(knots, loop, bc_type="periodic", axis=0)
    d1 = spline.derivative(1)
    d2 = spline.derivative(2)

    def speed(u):
        v = d1(u)
        return np.hypot(v[..., 0], v[..., 1])

    def arc(u_lo, u_hi):
        mid, half = 0.5 * (u_lo + u_hi), 0.5 * (u_hi - u_lo)
        nodes = mid[..., None] + half[..., None] * _GAUSS_X
        return half * (speed(nodes) @ _GAUSS_W)

    per_section = np.maximum(4, np.ceil(chord / 1.0)).astype(np.intp)
    sec = np.repeat(np.arange(chord.size), per_section)
    first_of_sec = np.concatenate([[0], np.cumsum(per_section)[:-1]])
    frac = (np.arange(sec.size) - first_of_sec[sec]) / per_section[sec]
    u_sub = np.concatenate([knots[sec] + chord[sec] * frac, [knots[-1]]])
    s_sub = np.concatenate([[0.0], np.cumsum(arc(u_sub[:-1], u_sub[1:]))])
    length = float(s_sub[-1])

    n = max(64, int(math.ceil(length / spacing_m)))
    ds = length / n
    s_grid = np.arange(n + 1) * ds
    u = np.interp(s_grid, s_sub, u_sub)
    for _ in range(4):
        j = np.clip(np.searchsorted(u_sub, u, side="right") - 1, 0, u_sub.size - 2)
        u = u - (s_sub[j] + arc(u_sub[j], u) - s_grid) / speed(u)
    u[0], u[-1] = 0.0, knots[-1]

    xy = spline(u)
    v = d1(u)
    a = d2(u)
    heading = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    curvature = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.hypot(v[:, 0], v[:, 1]) ** 3
    xy[-1] = xy[0]
    curvature[-1] = curvature[0]
    return CentrelineTable(ds, length, _readonly(xy[:, 0].copy()), _readonly(xy[:, 1].copy()),
                            _readonly(heading), _readonly(curvature))


def _first_edge_crossing(track: Track) -> float | None:
    """Return the s [m] of a crossing between road-edge segments, or None when they are clear.

    Both edges are closed polylines at table spacing. Only segments whose midpoints lie
    within one segment length can meet, so a k-d tree gives the candidate pairs and an
    exact orientation test decides; neighbouring segments of one edge are skipped.
    """
    tab = track._table
    half = track.width_m / 2.0
    c, sn = np.cos(tab.heading_rad), np.sin(tab.heading_rad)
    left = np.stack([tab.x_m - half * sn, tab.y_m + half * c], axis=-1)
    right = np.stack([tab.x_m + half * sn, tab.y_m - half * c], axis=-1)
    n = tab.x_m.size - 1
    a = np.concatenate([left[:-1], right[:-1]])
    b = np.concatenate([left[1:], right[1:]])
    seg_len = np.hypot(*(b - a).T)
    pairs = cKDTree(0.5 * (a + b)).query_pairs(float(seg_len.max()) * 1.0001, output_type="ndarray")
    if pairs.size == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    same_edge = (i // n) == (j // n)
    gap = np.abs((i % n) - (j % n))
    adjacent = same_edge & ((gap == 1) | (gap == n - 1))
    i, j = i[~adjacent], j[~adjacent]
    hit = _segments_cross(a[i], b[i], a[j], b[j])
    if not hit.any():
        return None
    return float((i[hit][0] % n) * tab.ds_m)


def _segments_cross(p1, p2, q1, q2) -> np.ndarray:
    """Return True where segment p1-p2 properly intersects q1-q2 (rows of (n, 2) arrays)."""

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _flat(a: ArrayLike) -> tuple[np.ndarray, tuple[int, ...]]:
    """Return ``a`` as a fresh contiguous flat float64 array (what the batch kernels take) and its shape."""
    arr = np.array(a, dtype=np.float64)
    return arr.ravel(), arr.shape


def _shaped(flat: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Return a batch kernel's flat output in the query's shape (a numpy scalar for a scalar)."""
    return flat.reshape(shape)[()]


def _readonly(a: np.ndarray) -> np.ndarray:
    """Return ``a`` with its write flag cleared (tables are shared between queries)."""
    a.setflags(write=False)
    return a


def _dumps_track(data: dict[str, Any]) -> str:
    """Return a track file's text: the header keys, then one check-point per line."""
    head = {k: v for k, v in data.items() if k != "checkpoints_m"}
    lines = [f"  {json.dumps(k)}: {json.dumps(v, ensure_ascii=False)}," for k, v in head.items()]
    pts = [f"    [{x!r}, {y!r}]" for x, y in data["checkpoints_m"]]
    return "{\n" + "\n".join(lines) + '\n  "checkpoints_m": [\n' + ",\n".join(pts) + "\n  ]\n}\n"


# --------------------------------------------------------------------------------------
# Loading: bundled names, files, procedural specs
# --------------------------------------------------------------------------------------


def bundled_tracks() -> list[str]:
    """Return the names of the tracks shipped in the ``tracks`` package, sorted."""
    return sorted(p.name[:-5] for p in resources.files("hev_gym.tracks").iterdir() if p.name.endswith(".json"))


def load_track(name_or_path: str | Path | Track) -> Track:
    """Return the track named by a bundled name, a ``.json`` path or ``random:SEED[:LENGTH_M]``.

    A :class:`Track` is returned unchanged, so callers can accept either.
    ``random:7`` is ``make_track(7)``; ``random:7:1500`` is ``make_track(7, length_m=1500)``.
    Every bad spec raises ``ValueError`` whose message names the file or the spec and
    what is allowed (an unknown name lists the bundled tracks and the nearest one).
    """
    if isinstance(name_or_path, Track):
        return name_or_path
    spec = str(name_or_path)
    if spec.startswith("random:"):
        return _load_random(spec)
    path = Path(spec)
    if spec.endswith(".json") or path.is_file() or len(path.parts) > 1:
        if not path.is_file():
            raise ValueError(f"track file {spec!r} does not exist")
        return _load_file(path.resolve())
    names = bundled_tracks()
    if spec not in names:
        nearest = difflib.get_close_matches(spec, names, n=1, cutoff=0.0)
        near = f"; the nearest is {nearest[0]!r}" if nearest else ""
        raise ValueError(
            f"unknown track {spec!r}{near}; bundled tracks: {', '.join(names)} "
            "(or a .json track file, or 'random:SEED[:LENGTH_M]')"
        )
    return _load_bundled(spec)


@functools.lru_cache(maxsize=16)
def _load_bundled(name: str) -> Track:
    """Return a bundled track (tracks are immutable, so one object serves every caller)."""
    resource = resources.files("hev_gym.tracks") / f"{name}.json"
    return _parse_track_text(resource.read_text(encoding="utf-8"), f"bundled track {name!r}", name)


def _load_file(path: Path) -> Track:
    """Return the track in a JSON file; errors name the file."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ValueError(f"track file {str(path)!r}: cannot be read ({err.strerror})") from None
    return _parse_track_text(text, f"track file {str(path)!r}", path.stem)


def _parse_track_text(text: str, origin: str, default_name: str) -> Track:
    """Return the track described by a track file's text; errors start with ``origin``."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"{origin}: invalid JSON at line {err.lineno}, column {err.colno}: "
                         f"{err.msg}") from None
    if isinstance(data, dict) and "name" not in data:
        data = {**data, "name": default_name}
    return Track.from_dict(data, origin)


def _load_random(spec: str) -> Track:
    """Return ``make_track`` for a ``random:SEED[:LENGTH_M]`` spec."""
    parts = spec.split(":")
    usage = f"bad procedural track {spec!r}: use 'random:SEED' or 'random:SEED:LENGTH_M' "\
            f"with SEED a whole number ≥ 0 and LENGTH_M in [{TRACK_LENGTH_RANGE_M[0]:g}, "\
            f"{TRACK_LENGTH_RANGE_M[1]:g}] m"
    if len(parts) not in (2, 3):
        raise ValueError(usage)
    try:
        seed = int(parts[1])
        length = float(parts[2]) if len(parts) == 3 else 2000.0
    except ValueError:
        raise ValueError(usage) from None
    try:
        return make_track(seed, length)
    except ValueError as err:
        raise ValueError(f"{usage} ({err})") from None


# --------------------------------------------------------------------------------------
# Procedural tracks
# --------------------------------------------------------------------------------------


def rounded_polygon(
    vertices_m: ArrayLike,
    radii_m: ArrayLike,
    spacing_m: float = 20.0,
) -> np.ndarray:
    """Return check-points ``(n, 2)`` [m] along a closed polygon whose corners are circular arcs.

    Each vertex j is replaced by an arc of radius ``radii_m[j]`` tangent to both edges
    (a fillet); the edges in between stay straight. Points are placed every
    ``spacing_m`` or less on the straights and every 15° or less on the arcs, so the
    track spline through them follows the straight-and-arc path closely. The first
    point is the middle of the straight after the last vertex. Raises ``ValueError``
    when two fillets do not fit on the edge between them.
    """
    v = np.asarray(vertices_m, dtype=float)
    r = np.broadcast_to(np.asarray(radii_m, dtype=float), (v.shape[0],))
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise ValueError(f"rounded_polygon.vertices_m must be ≥ 3 [x, y] pairs, got shape {v.shape}")
    for j, rj in enumerate(r):
        require_range(f"rounded_polygon.radii_m[{j}]", rj, 0.0, None, low_open=True, unit="m")
    spacing_m = require_range("rounded_polygon.spacing_m", spacing_m, 0.0, None, low_open=True, unit="m")
    edge = np.roll(v, -1, axis=0) - v  # edge j runs from vertex j to vertex j+1
    edge_len = np.hypot(*edge.T)
    if np.any(edge_len <= 0.0):
        raise ValueError("rounded_polygon.vertices_m has two equal consecutive vertices")
    d_out = edge / edge_len[:, None]
    d_in = np.roll(d_out, 1, axis=0)
    turn = np.arctan2(d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0],
                      np.sum(d_in * d_out, axis=1))
    tangent = r * np.tan(np.abs(turn) / 2.0)
    room = tangent + np.roll(tangent, -1)
    bad = np.flatnonzero(room > edge_len * (1.0 + 1e-12))
    if bad.size:
        j = int(bad[0])
        raise ValueError(f"rounded_polygon: the fillets of vertices {j} and {(j + 1) % v.shape[0]} "
                         f"need {room[j]:.1f} m but their edge is {edge_len[j]:.1f} m long")
    points: list[np.ndarray] = []
    start = 0
    for j in range(v.shape[0]):
        t_in = v[j] - tangent[j] * d_in[j]
        if abs(turn[j]) > 1e-12:
            left = np.array([-d_in[j, 1], d_in[j, 0]])
            centre = t_in + np.sign(turn[j]) * r[j] * left
            a0 = math.atan2(t_in[1] - centre[1], t_in[0] - centre[0])
            n_arc = max(2, math.ceil(abs(turn[j]) / min(math.radians(15.0), spacing_m / r[j])))
            ang = a0 + turn[j] * np.linspace(0.0, 1.0, n_arc + 1)
            points.extend(np.stack([centre[0] + r[j] * np.cos(ang), centre[1] + r[j] * np.sin(ang)], -1))
        else:
            points.append(v[j].copy())
        t_out = v[j] + tangent[j] * d_out[j]
        t_next = v[(j + 1) % v.shape[0]] - tangent[(j + 1) % v.shape[0]] * d_out[j]
        # an even number of pieces, so the straight's midpoint is a check-point
        n_str = 2 * max(1, math.ceil(float(np.hypot(*(t_next - t_out))) / spacing_m / 2.0))
        if j == v.shape[0] - 1:
            start = len(points) + n_str // 2 - 1
        points.extend(t_out + (t_next - t_out) * k / n_str for k in range(1, n_str))
    pts = np.roll(np.array(points), -start, axis=0)
    return pts[np.hypot(*(np.roll(pts, -1, axis=0) - pts).T) >= MIN_CHECKPOINT_SPACING_M * 10]


PROCEDURAL_CORNER_RADIUS_M = (12.0, 400.0)
"""Range of the corner radii of ``make_track``: from a slow city corner to a fast sweeper.
The lower end leaves room above :data:`MIN_TURN_RADIUS_M` for the spline's overshoot
where a straight meets an arc (about 20 %)."""

PROCEDURAL_CORNER_ARC_M = (15.0, 150.0)
"""Range of the arc length of one corner (log-uniform); radius = arc / turning angle, so
a sharp turn gets a tight radius and a slight bend a long sweeping one."""

PROCEDURAL_CLEARANCE_WIDTHS = 2.0
"""``make_track`` keeps distinct stretches of road at least this many road widths apart
(centreline to centreline), leaving a verge of one road width between their edges."""

_MAX_ATTEMPTS = 64


def make_track(seed: int, length_m: float = 2000.0, *, width_m: float = DEFAULT_WIDTH_M) -> Track:
    """Return a procedural closed track of ``length_m``, the same for the same seed.

    The layout is a perturbed radial profile in polar coordinates: corner vertices at
    jittered angles, their radii a random low-harmonic profile plus smoothed per-corner
    noise; each corner is then rounded with a circular arc of a random radius in
    :data:`PROCEDURAL_CORNER_RADIUS_M` (limited so that the arcs fit on their edges) and
    the whole loop is scaled to the length exactly. A draw is kept only when the road is
    valid: min turn radius ≥ :data:`MIN_TURN_RADIUS_M`, no edge crossing, |κ|·w/2 well
    below 1, and separate stretches of road :data:`PROCEDURAL_CLEARANCE_WIDTHS` widths
    apart; otherwise the next draw of the same random stream is tried.
    """
    seed = require_int("make_track.seed", seed, 0, None)
    length_m = require_range("make_track.length_m", length_m, *TRACK_LENGTH_RANGE_M, unit="m")
    width_m = require_range("make_track.width_m", width_m, 2.0, 12.0, unit="m")
    return _make_track_cached(seed, length_m, width_m)


@functools.lru_cache(maxsize=64)
def _make_track_cached(seed: int, length_m: float, width_m: float) -> Track:
    """Return the procedural track for validated arguments (tracks are immutable, so cached)."""
    rng = np.random.default_rng(seed)
    source = (f"procedural: hev_gym.sim.tracks.make_track(seed={seed}, length_m={length_m:g}, "
              f"width_m={width_m:g}), a loop designed here with straights and arcs")
    name = f"random:{seed}" if length_m == 2000.0 else f"random:{seed}:{length_m:g}"
    for _ in range(_MAX_ATTEMPTS):
        points = _draw_layout(rng, length_m)
        if points is None:
            continue
        try:
            track = Track(points, width_m, name, source)
            track = Track(points * (length_m / track.length_m), width_m, name, source)
        except ValueError:
            continue
        if track.min_turn_radius_m < MIN_TURN_RADIUS_M:
            continue
        if _stretches_too_close(track, PROCEDURAL_CLEARANCE_WIDTHS * width_m) is not None:
            continue
        return track
    raise RuntimeError(f"make_track(seed={seed}, length_m={length_m:g}) found no valid layout "
                       f"in {_MAX_ATTEMPTS} draws")  # pragma: no cover - never seen in tests


def _draw_layout(rng: np.random.Generator, length_m: float) -> np.ndarray | None:
    """Return the check-points of one random rounded-polygon layout, or None for a bad draw."""
    n_corners = int(np.clip(round(length_m / 160.0 * rng.uniform(0.7, 1.3)), 5, 64))
    theta = 2.0 * np.pi * (np.arange(n_corners) + rng.uniform(-0.35, 0.35, n_corners)) / n_corners
    theta = np.sort(np.mod(theta + rng.uniform(0.0, 2.0 * np.pi), 2.0 * np.pi))
    harmonics = np.arange(2, 2 + int(np.clip(n_corners // 3, 4, 16)))
    amp = rng.uniform(0.0, 0.4, harmonics.size) / harmonics
    phase = rng.uniform(0.0, 2.0 * np.pi, harmonics.size)
    # per-corner noise shrinks with the corner count so neighbours cannot form spikes
    noise = rng.uniform(-1.0, 1.0, n_corners) * min(0.5, 6.0 / n_corners)
    noise = 0.15 * np.roll(noise, 1) + 0.7 * noise + 0.15 * np.roll(noise, -1)
    radius = 1.0 + noise + np.sum(amp * np.cos(np.outer(theta, harmonics) + phase), axis=1)
    vertices = np.stack([radius * np.cos(theta), radius * np.sin(theta)], axis=-1)
    if rng.random() < 0.5:
        vertices = vertices[::-1] * np.array([1.0, -1.0])  # clockwise loops too
    perimeter = np.sum(np.hypot(*(np.roll(vertices, -1, axis=0) - vertices).T))
    vertices = vertices * (length_m / perimeter)
    edge = np.hypot(*(np.roll(vertices, -1, axis=0) - vertices).T)
    d_out = (np.roll(vertices, -1, axis=0) - vertices) / edge[:, None]
    d_in = np.roll(d_out, 1, axis=0)
    turn = np.abs(np.arctan2(d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0],
                             np.sum(d_in * d_out, axis=1)))
    lo, hi = PROCEDURAL_CORNER_RADIUS_M
    arc = np.exp(rng.uniform(*np.log(PROCEDURAL_CORNER_ARC_M), n_corners))
    with np.errstate(divide="ignore"):
        radii = np.clip(arc / turn, lo, hi)
    # the arcs of two neighbouring corners may take at most 45 % of their edge each
    room = 0.45 * np.minimum(edge, np.roll(edge, 1))
    with np.errstate(divide="ignore"):
        radii = np.minimum(radii, room / np.tan(turn / 2.0))
    if np.any(radii < lo) or np.any(turn > math.radians(150.0)) or np.any(radius < 0.3):
        return None
    return rounded_polygon(vertices, radii, spacing_m=20.0)


def _stretches_too_close(track: Track, clearance_m: float) -> float | None:
    """Return the s [m] where two separate stretches of centreline are closer than ``clearance_m``.

    Pairs of table points closer than the clearance are normal within one stretch of
    road; by Schur's comparison theorem a curve whose curvature never exceeds κ has
    chords no shorter than the circle of radius 1/κ, so a pair is local when its arc
    separation is under 2/κ·asin(κ·clearance/2) and a genuine near-miss otherwise.
    """
    tab = track._table
    n = tab.x_m.size - 1
    kappa = max(track.max_curvature_per_m, 1e-12)
    local = (2.0 / kappa) * math.asin(min(1.0, kappa * clearance_m / 2.0))
    pairs = track._kdtree.query_pairs(clearance_m, output_type="ndarray")
    if pairs.size == 0:
        return None
    gap = np.abs(pairs[:, 0] - pairs[:, 1])
    arc = np.minimum(gap, n - gap) * tab.ds_m
    far = np.flatnonzero(arc > local * 1.0001)
    return None if far.size == 0 else float(pairs[far[0], 0] * tab.ds_m)
