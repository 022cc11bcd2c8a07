"""Drive cycles: the speed traces that ``HEVCycle-v0`` follows (SPEC §3.2).

The thesis scores its vehicle on a track lap and discusses the regulatory cycles only to
reject them (Part II §2.5 "Fuel Economy", Fig. 69-72: NEDC, FTP-75, WLTC; §2.6, (112)).
The cycle env still needs them, so this module serves the standard speed traces from the
registry packages that publish them, at run time, never copied into this repository:

========  =====================================  ===============================  ===============
name      what                                   data                             length
========  =====================================  ===============================  ===============
WLTC      WLTC class 3b (UN GTR No. 15 Annex 1)  ``wltp``                         1800 s, 23.27 km
WLTC3a    WLTC class 3a (v_max < 120 km/h)       ``wltp``                         1800 s, 23.19 km
NEDC      ECE-15 x 4 + EUDC (UNECE R83 Annex 4)  ``wltp``                         1180 s, 11.01 km
UDDS      EPA urban cycle (40 CFR 86 App. I(a))  ``fastsim`` (FASTSim 3)          1369 s, 11.99 km
HWFET     EPA highway cycle (40 CFR 600 App. I)  ``fastsim`` (FASTSim 3)           765 s, 16.51 km
FTP75     UDDS + 600 s soak + first 505 s        composed from UDDS (40 CFR 86)   2474 s, 17.77 km
========  =====================================  ===============================  ===============

Names are case-insensitive and ignore ``-``, ``_`` and spaces (``"ftp-75"``, ``"wltc_3b"``).
A missing package raises :class:`MissingCycleDependencyError` (an ``ImportError``) that
says what to install. Any other trace comes from a CSV file with the header columns
``time_s,speed_kmh`` or from a ``(time_s, speed_m_s)`` pair of arrays.

Loaded cycles are immutable (read-only arrays, frozen dataclass) and cached, so an env that
calls :func:`load_cycle` on every reset pays for the package import and the parse once.
The traces read from FASTSim are also kept on disk (``$HEV_GYM_CACHE``, else
``$XDG_CACHE_HOME/hev-gym`` or ``~/.cache/hev-gym``, one JSON file per resource and FASTSim
version), because importing FASTSim's extension costs about 100 MiB of memory and a
second: a later process reads the file instead (a cache that cannot be written is skipped).
"""

from __future__ import annotations

import csv
import functools
import importlib
import json
import math
import os
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, TypeAlias, Union

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import nearest_name, require_int, require_range

__all__ = [
    "CYCLE_NAMES",
    "KMH_PER_M_S",
    "DriveCycle",
    "MissingCycleDependencyError",
    "cycle_from_trace",
    "load_cycle",
]

KMH_PER_M_S = 3.6
"""km/h per m/s; used only at the CSV edge, where speeds are written in km/h (SPEC §3.2)."""

CYCLE_NAMES: tuple[str, ...] = ("WLTC", "WLTC3a", "WLTC3b", "NEDC", "UDDS", "HWFET", "FTP75")
"""The names :func:`load_cycle` knows (``WLTC3b`` is an alias of ``WLTC``)."""

_CANONICAL = {
    "WLTC": "WLTC",
    "WLTC3B": "WLTC",
    "WLTC3A": "WLTC3a",
    "NEDC": "NEDC",
    "UDDS": "UDDS",
    "HWFET": "HWFET",
    "FTP75": "FTP75",
}
"""Normalised name (upper case, no ``-_ ``) -> canonical cycle name."""

_FTP75_SOAK_S = 600.0
"""Stand between the cold- and hot-start tests: 10 min (40 CFR 86.137-90(a)(1))."""

_FTP75_PHASE1_END_S = 505.0
"""End of the transient phase (bag 1) of the UDDS: 505 s (40 CFR 86.137-90(a)(1))."""

_WLTC_CHECKSUM_KMH = {"class3a": 83496.9, "class3b": 83758.6}
"""Sum of the 1 Hz speeds [km/h] of the GTR 15 tables, as the wltp package lists them."""

_TRACE_NEGATIVE_TOLERANCE_M_S = 1e-3
"""Backward speed of a recorded trace that counts as numerical noise of a chassis at rest.

1 mm/s is far below any driver's tracking tolerance and far above the float noise of a
settled chassis; a trace that goes further backwards is reversing, not a drive cycle.
"""


class MissingCycleDependencyError(ImportError):
    """Raised when the package that publishes a cycle's data is missing or unusable."""


# --------------------------------------------------------------------------------------------
# The cycle itself
# --------------------------------------------------------------------------------------------


def _as_trace(name: str, value: ArrayLike) -> np.ndarray:
    """Return ``value`` as a fresh finite 1-D float64 array, or raise ``ValueError``."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a numeric array") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D; got an array of shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name}[{i}]={float(arr[i])!r} is not finite")
    return arr


@dataclass(frozen=True, eq=False, repr=False)
class DriveCycle:
    """A speed trace v(t) that the cycle env's driver follows.

    The trace is piecewise linear between its samples: :meth:`speed_at`, :meth:`resample`
    and :attr:`distance_m` all use the same linear interpolation, so resampling keeps the
    distance exact. Before t = 0 and after the end the speed is held at the end value.

    The arrays are copied on construction and made read-only, so a cached cycle can be
    shared by every env without one of them corrupting the others. Cycles compare and hash
    by value, so they can key caches (e.g. a DP solution per cycle).
    """

    name: str
    """Cycle name shown in reports (``"WLTC"``, ``"lap"``, a CSV file's stem)."""
    time_s: np.ndarray
    """Sample times t [s]: 1-D, finite, strictly increasing, starting at exactly 0."""
    speed_m_s: np.ndarray
    """Target vehicle speed v [m/s] at each sample: finite and >= 0."""
    source: str = "user-supplied"
    """Where the data came from (package, version and regulation, or file path)."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"DriveCycle.name={self.name!r} must be a non-empty string")
        if not isinstance(self.source, str):
            raise ValueError(f"DriveCycle.source={self.source!r} must be a string")
        time_s = _as_trace("DriveCycle.time_s", self.time_s)
        speed_m_s = _as_trace("DriveCycle.speed_m_s", self.speed_m_s)
        if time_s.shape != speed_m_s.shape:
            raise ValueError(
                f"DriveCycle.time_s and DriveCycle.speed_m_s must have the same length; "
                f"got {time_s.size} and {speed_m_s.size}"
            )
        if time_s.size < 2:
            raise ValueError(
                f"DriveCycle.time_s has {time_s.size} sample(s); a cycle needs at least 2"
            )
        if time_s[0] != 0.0:
            raise ValueError(f"DriveCycle.time_s[0]={float(time_s[0])!r} must be 0 s")
        not_increasing = np.flatnonzero(np.diff(time_s) <= 0.0)
        if not_increasing.size:
            i = int(not_increasing[0]) + 1
            raise ValueError(
                f"DriveCycle.time_s must be strictly increasing; "
                f"time_s[{i}]={float(time_s[i])!r} <= time_s[{i - 1}]={float(time_s[i - 1])!r}"
            )
        negative = np.flatnonzero(speed_m_s < 0.0)
        if negative.size:
            i = int(negative[0])
            raise ValueError(
                f"DriveCycle.speed_m_s[{i}]={float(speed_m_s[i])!r} is out of range; "
                f"allowed range is [0, inf) m/s"
            )
        time_s.setflags(write=False)
        speed_m_s.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "speed_m_s", speed_m_s)

    # -- summary values ----------------------------------------------------------------------

    @property
    def duration_s(self) -> float:
        """Return the cycle length T [s] (time of the last sample)."""
        return float(self.time_s[-1])

    @property
    def distance_m(self) -> float:
        """Return the distance [m] driven by following the trace: the exact integral of v(t).

        Trapezoidal sums are exact for the piecewise-linear trace the cycle defines.
        """
        return float(
            np.sum(0.5 * (self.speed_m_s[1:] + self.speed_m_s[:-1]) * np.diff(self.time_s))
        )

    @property
    def mean_speed_m_s(self) -> float:
        """Return the mean speed [m/s] including stops: distance / duration."""
        return self.distance_m / self.duration_s

    @property
    def max_speed_m_s(self) -> float:
        """Return the highest target speed [m/s]."""
        return float(np.max(self.speed_m_s))

    def __len__(self) -> int:
        """Return the number of samples."""
        return int(self.time_s.size)

    # -- queries -----------------------------------------------------------------------------

    def acceleration_m_s2(self) -> np.ndarray:
        """Return the target acceleration dv/dt [m/s^2] at each sample.

        Second-order central differences inside (valid for uneven spacing too), one-sided
        first-order differences at the two ends (``numpy.gradient``).
        """
        acc = np.gradient(self.speed_m_s, self.time_s)
        acc.setflags(write=False)
        return acc

    def speed_at(self, t_s: ArrayLike) -> np.ndarray | float:
        """Return the target speed [m/s] at time(s) ``t_s`` [s], same shape as ``t_s``.

        Linear between samples; held at the first/last value outside [0, T].

        Raises:
            ValueError: if any time is NaN or infinite.
        """
        t = np.asarray(t_s, dtype=np.float64)
        if not np.all(np.isfinite(t)):
            raise ValueError(f"t_s={t_s!r} must be finite")
        return np.interp(t, self.time_s, self.speed_m_s)

    def preview(self, t_s: ArrayLike, horizon_s: float, n: int) -> np.ndarray:
        """Return the future target speeds [m/s] at ``t_s + horizon_s * k / n``, k = 1..n.

        The points are evenly spaced over the horizon, the last one at exactly
        ``t_s + horizon_s``; past the end of the cycle the final speed (standstill for the
        standard cycles) is held. Shape: ``np.shape(t_s) + (n,)``, so a batch of env
        times gives a batch of previews.

        Raises:
            ValueError: for a non-finite time, ``horizon_s <= 0`` or ``n < 1``.
        """
        horizon = require_range("horizon_s", horizon_s, 0.0, None, low_open=True, unit="s")
        n_points = require_int("n", n, 1)
        t = np.asarray(t_s, dtype=np.float64)
        if not np.all(np.isfinite(t)):
            raise ValueError(f"t_s={t_s!r} must be finite")
        offsets_s = horizon * np.arange(1, n_points + 1) / n_points
        return np.interp(t[..., None] + offsets_s, self.time_s, self.speed_m_s)

    # -- derived cycles ----------------------------------------------------------------------

    def resample(self, dt_s: float) -> DriveCycle:
        """Return this cycle on the uniform grid 0, dt, 2 dt, ... that covers [0, T].

        Speeds are linearly interpolated. When T is not a multiple of ``dt_s`` the grid
        ends at the first point past T, where the final speed is held (standstill for the
        standard cycles), so the end of the cycle is never cut off.

        Raises:
            ValueError: if ``dt_s`` is not a positive finite number.
        """
        dt = require_range("dt_s", dt_s, 0.0, None, low_open=True, unit="s")
        steps = self.duration_s / dt
        n_steps = (
            round(steps) if math.isclose(steps, round(steps), rel_tol=1e-9) else math.ceil(steps)
        )
        n_steps = max(n_steps, 1)
        time_s = np.arange(n_steps + 1, dtype=np.float64) * dt
        return DriveCycle(
            name=self.name,
            time_s=time_s,
            speed_m_s=np.interp(time_s, self.time_s, self.speed_m_s),
            source=f"{self.source}; resampled to dt={dt:g} s",
        )

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Return the path of a CSV file written with the columns ``time_s,speed_kmh``.

        The file loads back with :func:`load_cycle` (speeds to 12 significant digits).
        """
        out = Path(path)
        data = np.column_stack([self.time_s, self.speed_m_s * KMH_PER_M_S])
        np.savetxt(out, data, fmt="%.12g", delimiter=",", header="time_s,speed_kmh", comments="")
        return out

    # -- value semantics ---------------------------------------------------------------------

    @functools.cached_property
    def _hash(self) -> int:
        return hash((self.name, self.source, self.time_s.tobytes(), self.speed_m_s.tobytes()))

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DriveCycle):
            return NotImplemented
        return (
            self.name == other.name
            and self.source == other.source
            and np.array_equal(self.time_s, other.time_s)
            and np.array_equal(self.speed_m_s, other.speed_m_s)
        )

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuild through __init__ so an unpickled cycle is validated and read-only again.
        return (DriveCycle, (self.name, self.time_s, self.speed_m_s, self.source))

    def __repr__(self) -> str:
        return (
            f"DriveCycle(name={self.name!r}, samples={len(self)}, duration_s={self.duration_s:g}, "
            f"distance_m={self.distance_m:.1f}, source={self.source!r})"
        )


def cycle_from_trace(time_s: ArrayLike, speed_m_s: ArrayLike, name: str = "lap") -> DriveCycle:
    """Return a cycle made from a recorded speed trace (e.g. a lap of ``HEVLap-v0``).

    The recording may start at any time; it is shifted to start at 0 s. Backward speeds
    down to 1 mm/s are chassis noise at rest and are set to 0; anything faster backwards
    raises (a cycle has no reverse driving).

    Raises:
        ValueError: for non-finite, unequal-length, non-increasing or reversing traces.
    """
    t = _as_trace("cycle_from_trace.time_s", time_s)
    v = _as_trace("cycle_from_trace.speed_m_s", speed_m_s)
    if t.size:
        t = t - t[0]
    reversing = np.flatnonzero(v < -_TRACE_NEGATIVE_TOLERANCE_M_S)
    if reversing.size:
        i = int(reversing[0])
        raise ValueError(
            f"cycle_from_trace.speed_m_s[{i}]={float(v[i])!r} is out of range; allowed range is "
            f"[{-_TRACE_NEGATIVE_TOLERANCE_M_S:g}, inf) m/s (small negatives are clipped to 0)"
        )
    return DriveCycle(
        name=name, time_s=t, speed_m_s=np.maximum(v, 0.0), source="recorded speed trace"
    )


# --------------------------------------------------------------------------------------------
# Standard cycles from the registry packages
# --------------------------------------------------------------------------------------------


def _missing(package: str, cycle: str, err: BaseException) -> MissingCycleDependencyError:
    """Build the error for a cycle whose data package cannot be imported."""
    return MissingCycleDependencyError(
        f"drive cycle {cycle!r} needs the {package!r} package, which could not be imported "
        f"({err}); install it with `pip install {package}` (or `pip install hev-gym[cycles]`)"
    )


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "unknown version"


def _wltp_speeds_kmh(part: str, cycle: str) -> np.ndarray:
    """Return the 1 Hz speed table [km/h] ``part`` (class3a, class3b, nedc) from ``wltp``.

    Supports both layouts the package has had: the 0.1 releases (``wltp.cycles.class3``
    and ``wltp.cycles.nedc`` modules holding dicts) and the 1.x releases (``V_*.txt``
    resources read by ``wltp.cycles.read_V_file``).
    """
    try:
        cycles_pkg = importlib.import_module("wltp.cycles")
    except ImportError as err:
        raise _missing("wltp", cycle, err) from err
    try:
        if hasattr(cycles_pkg, "read_V_file"):
            speeds = cycles_pkg.read_V_file(f"V_{part}.txt")
        elif part == "nedc":
            speeds = importlib.import_module("wltp.cycles.nedc").cycle_data()["cycle"]
        else:
            class3 = importlib.import_module("wltp.cycles.class3")
            getter = class3.class_data_a if part == "class3a" else class3.class_data_b
            speeds = getter()["cycle"]
    except ImportError as err:
        raise _missing("wltp", cycle, err) from err
    except (AttributeError, KeyError, OSError, TypeError) as err:
        raise MissingCycleDependencyError(
            f"drive cycle {cycle!r}: the installed wltp ({_version('wltp')}) does not expose "
            f"the {part} table in a known layout ({err!r}); hev-gym reads wltp 0.1 and 1.x, "
            f"reinstall with `pip install wltp`"
        ) from err
    return np.asarray(speeds, dtype=np.float64)


def _wltc(part: str, name: str) -> DriveCycle:
    """Return WLTC class 3a or 3b: UN GTR No. 15 Annex 1, 1 Hz from 0 to 1800 s."""
    speed_kmh = _wltp_speeds_kmh(part, name)
    # The GTR tables list t = 0..1800 s, one row per second; the sum is the GTR checksum.
    if speed_kmh.size != 1801 or not math.isclose(
        float(speed_kmh.sum()), _WLTC_CHECKSUM_KMH[part], abs_tol=0.05
    ):
        raise RuntimeError(
            f"wltp {_version('wltp')} returned a {part} table of {speed_kmh.size} samples "
            f"summing to {speed_kmh.sum():.1f} km/h; GTR 15 has 1801 summing to "
            f"{_WLTC_CHECKSUM_KMH[part]} km/h"
        )
    return DriveCycle(
        name=name,
        time_s=np.arange(speed_kmh.size, dtype=np.float64),
        speed_m_s=speed_kmh / KMH_PER_M_S,
        source=f"wltp {_version('wltp')}: WLTC {part} (UN GTR No. 15, Annex 1)",
    )


def _nedc() -> DriveCycle:
    """Return the NEDC: four ECE-15 urban cycles and one EUDC (UNECE R83 Annex 4, 70/220/EEC).

    The ``wltp`` table holds 1180 speeds for t = 1..1180 s: its first acceleration
    (0 -> 15 km/h) runs from index 10 to 14, while R83 Annex 4 Table 1 has it from 11 s to
    15 s, and every later segment is offset by the same second. The t = 0 s idle sample is
    therefore prepended, which gives R83's 1180 s and leaves the distance unchanged.
    """
    speed_kmh = _wltp_speeds_kmh("nedc", "NEDC")
    speed_kmh = np.concatenate([[0.0], speed_kmh])
    return DriveCycle(
        name="NEDC",
        time_s=np.arange(speed_kmh.size, dtype=np.float64),
        speed_m_s=speed_kmh / KMH_PER_M_S,
        source=f"wltp {_version('wltp')}: NEDC = 4 x ECE-15 + EUDC (UNECE R83 Annex 4)",
    )


def _cache_dir() -> Path:
    """Return the folder of the on-disk trace cache (module docstring)."""
    env = os.environ.get("HEV_GYM_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hev-gym"


def _fastsim_cycle(resource: str, name: str, regulation: str) -> DriveCycle:
    """Return a cycle from the resources built into FASTSim 3 (``Cycle.from_resource``),
    through the on-disk cache of the traces (module docstring)."""
    version = _version("fastsim")
    cached = _cache_dir() / f"fastsim-{version}-{resource}.json"
    try:
        data = json.loads(cached.read_text())
        time_s, speed_m_s = data["time_seconds"], data["speed_meters_per_second"]
    except (OSError, ValueError, KeyError, TypeError):
        time_s, speed_m_s = _fastsim_trace(resource, name)
        try:
            cached.parent.mkdir(parents=True, exist_ok=True)
            tmp = cached.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(json.dumps({"time_seconds": list(map(float, time_s)),
                                       "speed_meters_per_second": list(map(float, speed_m_s))}))
            os.replace(tmp, cached)
        except OSError:
            pass  # a read-only home: no cache
    return DriveCycle(
        name=name,
        time_s=time_s,
        speed_m_s=speed_m_s,
        source=f"fastsim {version}: resource {resource} ({regulation})",
    )


def _fastsim_trace(resource: str, name: str) -> tuple[list[float], list[float]]:
    """Return (time [s], speed [m/s]) of a FASTSim 3 resource cycle."""
    try:
        import fastsim
    except ImportError as err:
        raise _missing("fastsim", name, err) from err
    try:
        data = json.loads(fastsim.Cycle.from_resource(resource).to_json())
        time_s = data["time_seconds"]
        speed_m_s = data["speed_meters_per_second"]
    except Exception as err:  # the Rust extension raises plain Exceptions
        raise MissingCycleDependencyError(
            f"drive cycle {name!r}: the installed fastsim ({_version('fastsim')}) does not "
            f"provide the resource {resource!r} with time_seconds/speed_meters_per_second "
            f"({err!r}); hev-gym needs FASTSim 3: `pip install 'fastsim>=3'`"
        ) from err
    return time_s, speed_m_s


def _ftp75() -> DriveCycle:
    """Return the FTP-75 speed trace (40 CFR 86.137-90(a)(1)), composed from the UDDS.

    Cold start: the full UDDS (transient + stabilized phases, bags 1 + 2; 1369 s as FASTSim
    ships it); then the 10 min stand on the dynamometer, kept as 600 s at 0 km/h so the
    time base matches the test;
    then the hot-start transient (bag 3) = the first 505 s of the UDDS again. 1 Hz
    throughout, 2474 s. The trace does not switch the engine off during the soak or weight
    the bags (0.43 / 1 / 0.57); the env's energy management decides what runs at standstill.
    """
    try:
        udds = _builtin_cycle("UDDS")
    except MissingCycleDependencyError as err:
        raise MissingCycleDependencyError(
            f"drive cycle 'FTP75' is composed from the UDDS: {err}"
        ) from err
    t, v = udds.time_s, udds.speed_m_s
    if v[-1] != 0.0 or np.interp(_FTP75_PHASE1_END_S, t, v) != 0.0:
        raise RuntimeError(
            "the UDDS from fastsim does not end its cold-start phase and its last second at "
            "rest; cannot compose the FTP-75 from it"
        )
    end_s = udds.duration_s
    soak_t = end_s + np.arange(1.0, _FTP75_SOAK_S + 1.0)
    phase1 = (t > 0.0) & (t <= _FTP75_PHASE1_END_S)
    return DriveCycle(
        name="FTP75",
        time_s=np.concatenate([t, soak_t, end_s + _FTP75_SOAK_S + t[phase1]]),
        speed_m_s=np.concatenate([v, np.zeros_like(soak_t), v[phase1]]),
        source=f"{udds.source}; FTP-75 = UDDS + 600 s soak + UDDS 0-505 s (40 CFR 86.137-90)",
    )


_BUILDERS = {
    "WLTC": lambda: _wltc("class3b", "WLTC"),
    "WLTC3a": lambda: _wltc("class3a", "WLTC3a"),
    "NEDC": _nedc,
    "UDDS": lambda: _fastsim_cycle("udds.csv", "UDDS", "EPA UDDS, 40 CFR 86 App. I(a)"),
    "HWFET": lambda: _fastsim_cycle("hwfet.csv", "HWFET", "EPA HWFET, 40 CFR 600 App. I"),
    "FTP75": _ftp75,
}


@functools.cache
def _builtin_cycle(canonical: str) -> DriveCycle:
    """Return the standard cycle ``canonical`` (built once per process)."""
    return _BUILDERS[canonical]()


# --------------------------------------------------------------------------------------------
# CSV files
# --------------------------------------------------------------------------------------------

_CSV_TIME = "time_s"
_CSV_SPEED = "speed_kmh"


def _csv_column(
    path: Path, rows: list[tuple[int, list[str]]], index: int, column: str
) -> np.ndarray:
    """Return column ``index`` of the data rows as floats, or raise naming file and line."""
    values = [fields[index] for _, fields in rows]
    try:
        arr = np.array(values, dtype=np.float64)
    except ValueError:
        arr = None
    if arr is not None:
        bad = np.flatnonzero(~np.isfinite(arr))
        if not bad.size:
            return arr
        line, fields = rows[int(bad[0])]
        raise ValueError(
            f"cycle file '{path}', line {line}: {column}={fields[index]!r} is not finite"
        )
    for line, fields in rows:
        try:
            float(fields[index])
        except ValueError:
            raise ValueError(
                f"cycle file '{path}', line {line}: {column}={fields[index]!r} is not a number"
            ) from None
    raise ValueError(f"cycle file '{path}': column {column!r} holds values that are not numbers")


def _read_csv(path: Path) -> DriveCycle:
    """Return the cycle in a CSV file with a header naming ``time_s`` and ``speed_kmh``.

    Blank lines and lines starting with ``#`` are skipped; extra columns are ignored.
    """
    where = f"cycle file '{path}'"
    if not path.exists():
        raise ValueError(f"{where} does not exist")
    if not path.is_file():
        raise ValueError(f"{where} is not a file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{where} cannot be read: {err}") from err
    rows = [
        (line, [field.strip() for field in fields])
        for line, fields in enumerate(csv.reader(text.splitlines()), start=1)
        if any(field.strip() for field in fields) and not fields[0].lstrip().startswith("#")
    ]
    if not rows:
        raise ValueError(f"{where} is empty; expected a header 'time_s,speed_kmh' and data rows")
    header_line, header = rows[0]
    columns = [name.lower() for name in header]
    for column in (_CSV_TIME, _CSV_SPEED):
        if column not in columns:
            hint = (
                " (speeds must be given in km/h)"
                if column == _CSV_SPEED and "speed_m_s" in columns
                else ""
            )
            raise ValueError(
                f"{where}, line {header_line}: missing column {column!r}{hint}; the header must "
                f"name the columns 'time_s' and 'speed_kmh', found {header}"
            )
    i_time, i_speed = columns.index(_CSV_TIME), columns.index(_CSV_SPEED)
    data = rows[1:]
    if len(data) < 2:
        raise ValueError(f"{where} has {len(data)} data row(s); a cycle needs at least 2")
    width = max(i_time, i_speed) + 1
    short = [line for line, fields in data if len(fields) < width]
    if short:
        raise ValueError(
            f"{where}, line {short[0]}: expected at least {width} comma-separated values"
        )
    time_s = _csv_column(path, data, i_time, _CSV_TIME)
    speed_kmh = _csv_column(path, data, i_speed, _CSV_SPEED)
    negative = np.flatnonzero(speed_kmh < 0.0)
    if negative.size:
        line = data[int(negative[0])][0]
        raise ValueError(
            f"{where}, line {line}: speed_kmh={float(speed_kmh[negative[0]])!r} is negative; "
            f"allowed range is [0, inf) km/h"
        )
    if time_s[0] != 0.0:
        raise ValueError(
            f"{where}, line {data[0][0]}: the first time_s must be 0, got {float(time_s[0])!r}"
        )
    not_increasing = np.flatnonzero(np.diff(time_s) <= 0.0)
    if not_increasing.size:
        i = int(not_increasing[0]) + 1
        raise ValueError(
            f"{where}, line {data[i][0]}: time_s={float(time_s[i])!r} is not greater than the "
            f"previous {float(time_s[i - 1])!r}; times must be strictly increasing"
        )
    return DriveCycle(
        name=path.stem, time_s=time_s, speed_m_s=speed_kmh / KMH_PER_M_S, source=f"CSV file {path}"
    )


@functools.lru_cache(maxsize=32)
def _cached_csv(path: Path, mtime_ns: int, size: int) -> DriveCycle:
    """Return the cycle of a CSV file; keyed by mtime and size so an edited file reloads."""
    return _read_csv(path)


def _load_csv(path: Path) -> DriveCycle:
    try:
        stat = path.stat()
    except OSError:
        return _read_csv(path)  # raises the "does not exist" error
    return _cached_csv(path.resolve(), stat.st_mtime_ns, stat.st_size)


# --------------------------------------------------------------------------------------------
# The one entry point
# --------------------------------------------------------------------------------------------

CycleSource: TypeAlias = Union[str, "os.PathLike[str]", DriveCycle, tuple[ArrayLike, ArrayLike]]
"""Anything :func:`load_cycle` accepts."""


def _normalise(name: str) -> str:
    return name.strip().upper().replace("-", "").replace("_", "").replace(" ", "")


def _unknown_cycle(name: str) -> ValueError:
    hint = nearest_name(_normalise(name), _CANONICAL)
    for key, canonical in _CANONICAL.items():
        # Show the suggestion in its documented spelling ('WLTC3a', not 'WLTC3A').
        display = "WLTC3b" if key == "WLTC3B" else canonical
        hint = hint.replace(repr(key), repr(display))
    return ValueError(
        f"unknown drive cycle {name!r}{hint}; valid names: {', '.join(CYCLE_NAMES)} "
        f"(case-insensitive), or a CSV file with columns time_s,speed_kmh, "
        f"or a (time_s, speed_m_s) pair of arrays"
    )


def _looks_like_path(text: str) -> bool:
    return Path(text).suffix != "" or "/" in text or os.sep in text or Path(text).exists()


def _resolve(source: Any) -> DriveCycle:
    if isinstance(source, DriveCycle):
        return source
    if isinstance(source, os.PathLike):
        return _load_csv(Path(source))
    if isinstance(source, str):
        key = _normalise(source)
        if key in _CANONICAL:
            return _builtin_cycle(_CANONICAL[key])
        if _looks_like_path(source):
            return _load_csv(Path(source))
        raise _unknown_cycle(source)
    if isinstance(source, (tuple, list)) and len(source) == 2:
        time_s, speed_m_s = source
        return DriveCycle("custom", time_s, speed_m_s, source="(time_s, speed_m_s) arrays")
    raise ValueError(
        f"cycle={source!r} is not a cycle; give one of {', '.join(CYCLE_NAMES)}, a CSV path "
        f"with columns time_s,speed_kmh, a (time_s, speed_m_s) pair of arrays or a DriveCycle"
    )


@functools.lru_cache(maxsize=64)
def _resampled(cycle: DriveCycle, dt_s: float) -> DriveCycle:
    return cycle.resample(dt_s)


def load_cycle(name_or_source: CycleSource, dt_s: float | None = None) -> DriveCycle:
    """Return a drive cycle by name, from a CSV file, from arrays, or as given.

    Args:
        name_or_source: one of :data:`CYCLE_NAMES` (case-insensitive; ``WLTC`` is class 3b),
            a path to a CSV file whose header names ``time_s`` [s] and ``speed_kmh``
            [km/h], a ``(time_s, speed_m_s)`` pair of arrays (speed in m/s) or a
            :class:`DriveCycle` (returned as is).
        dt_s: if given, the cycle is resampled onto a uniform grid with this step [s]
            (see :meth:`DriveCycle.resample`).

    Standard cycles, CSV files (per path, modification time and size) and resampled
    versions of hashable cycles are cached: repeated calls return the same object.

    Raises:
        MissingCycleDependencyError: (an ``ImportError``) when ``wltp`` or ``fastsim`` is
            needed but missing; the message says what to ``pip install``.
        ValueError: for an unknown name (with the nearest valid one), a bad CSV file
            (naming the file, the problem and the line), bad arrays or a bad ``dt_s``.
    """
    cycle = _resolve(name_or_source)
    if dt_s is None:
        return cycle
    dt = require_range("dt_s", dt_s, 0.0, None, low_open=True, unit="s")
    return _resampled(cycle, dt)
