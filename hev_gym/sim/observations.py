"""The observations of HEVLap-v0 and HEVCycle-v0: one registry of terms per env.

A :class:`Term` holds an entry's name, unit, scale, reader and doc line together; the
registry generates from them the observation space, ``obs_names``, the scale the kernels
apply and the observation tables of the docs (the env docstrings' and ``docs/envs.md``'s),
so nothing is kept in step by position. Gym-free: the space is built on request.

Readers:

- a **slot** of the env's compiled kernel (``kernels.lap.OBS_SLOTS``,
  ``kernels.cycle.OBS_SLOTS``): the kernel writes its raw quantities at named slots and the
  registry passes each entry's slot and scale, so the compiled readers stay compiled;
- a **Python function** of the simulator (``reader(sim)``; the lap's :class:`LapSim` or the
  cycle's :class:`CycleBatch`, which gives one value per car), so that adding an
  observation is one registry entry. A reader should be a module-level function, so that
  the env still copies and pickles.

A term with ``points`` is a series: one entry per point of the simulator's attribute of
that name (the look-ahead distances of the lap's curvature, the preview times of the
cycle), its name formatted with each point (``{}`` → ``f"{point:g}"``).

Every entry is value × scale, clipped to [-10, 10] (the space's bounds).

To add an observation: append a :class:`Term` to :data:`LAP` or :data:`CYCLE` (or
:meth:`ObservationRegistry.register` one at run time); the space, ``obs_names`` and the
docs follow (re-run ``docs/make_component_docs.py`` for ``docs/envs.md``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hev_gym.kernels import cycle as kc
from hev_gym.kernels import lap as kl
from hev_gym.sim.config import MAGNET_LIMIT_C, WINDING_LIMIT_C

OBS_LIMIT = 10.0
"""Every observation entry lies in [-10, 10] (``Box(-10, 10, ...)``)."""
TABLE_MARKER = "OBSERVATION_TABLE"
"""The line of an env docstring that :meth:`ObservationRegistry.document` replaces with the
registry's table."""


@dataclass(frozen=True)
class Term:
    """One observation entry (or a series of them): name, unit, scale, reader and doc line."""

    name: str
    """The entry's name (``obs_names``); a series's contains ``{}`` for the point."""
    unit: str
    """The unit of the raw value (``-``: dimensionless)."""
    scale: float
    """The entry is the raw value × scale."""
    doc: str
    """One line: what the entry is (thesis equation numbers where there are some); a
    series's may contain ``{}`` for the point."""
    slot: int | None = None
    """The kernel slot of the raw value (``O_*`` of the env's kernel), or None."""
    reader: Callable[[Any], Any] | None = None
    """A Python function of the simulator returning the raw value (one per car for a
    batch), or None."""
    points: str | None = None
    """For a series: the simulator's attribute holding the points (one entry each; the
    kernel slots run from ``slot`` on)."""

    def __post_init__(self) -> None:
        if (self.slot is None) == (self.reader is None):
            raise ValueError(
                f"observation term {self.name!r}: give exactly one reader, a kernel slot or "
                "a Python function of the simulator"
            )
        if self.points is not None and self.slot is None:
            raise ValueError(f"observation term {self.name!r}: a series reads kernel slots")
        if (self.points is not None) != ("{}" in self.name):
            raise ValueError(
                f"observation term {self.name!r}: a series's name has one '{{}}' for its "
                "point, a single entry's none"
            )
        if not (np.isfinite(self.scale) and self.scale != 0.0):
            raise ValueError(f"observation term {self.name!r}: scale={self.scale!r} must be finite and nonzero")

    @property
    def doc_name(self) -> str:
        """Return the name as the docs show it (a series's point as ``X``)."""
        return self.name.replace("{}", "X")

    @property
    def doc_line(self) -> str:
        """Return the doc line as the registry's table shows it (a series's point as ``X``)."""
        return self.doc.replace("{}", "X")


@dataclass(frozen=True)
class ObservationLayout:
    """The observation of one simulator: what its entries are and how they are read."""

    names: tuple[str, ...]
    units: tuple[str, ...]
    docs: tuple[str, ...]
    slots: np.ndarray
    """(n,) int64: each entry's kernel slot, -1 for a Python reader."""
    scale: np.ndarray
    """(n,) float64: each entry's scale."""
    readers: tuple[tuple[int, Callable[[Any], Any]], ...]
    """(entry index, Python reader) of the entries the kernel leaves at 0."""

    @property
    def size(self) -> int:
        """Return the number of entries."""
        return len(self.names)

    def space(self) -> Any:
        """Return the single env's observation space, ``Box(-10, 10, (n,), float32)``."""
        from gymnasium import spaces

        return spaces.Box(-OBS_LIMIT, OBS_LIMIT, (self.size,), dtype=np.float32)

    def read_python(self, sim: Any, out: np.ndarray) -> None:
        """Fill the Python readers' entries of ``out`` ((n,) or (N, n)): value × scale,
        clipped to [-10, 10]."""
        for j, read in self.readers:
            raw = np.asarray(read(sim), dtype=np.float64)
            out[..., j] = np.clip(raw * self.scale[j], -OBS_LIMIT, OBS_LIMIT)

    def table(self) -> list[str]:
        """Return the markdown table of the entries (index, name, unit, scale, meaning)."""
        lines = ["| index | name | unit | scale (obs = value × scale) | meaning |",
                 "|---|---|---|---|---|"]
        for i, (n, u, s, d) in enumerate(zip(self.names, self.units, self.scale, self.docs,
                                             strict=True)):
            lines.append(f"| {i} | `{n}` | {u} | {float(s):.6g} | {d} |")
        return lines


class ObservationRegistry:
    """The observation terms of one env, in order (:class:`Term`)."""

    def __init__(self, env_id: str, terms: Iterable[Term]) -> None:
        self.env_id = env_id
        self._terms: list[Term] = []
        for t in terms:
            self.register(t)

    @property
    def terms(self) -> tuple[Term, ...]:
        """Return the terms in order."""
        return tuple(self._terms)

    def register(self, term: Term) -> None:
        """Append ``term`` (an env built afterwards observes it); raise ``ValueError`` on a
        name already registered."""
        if any(t.name == term.name for t in self._terms):
            raise ValueError(f"{self.env_id} already observes {term.name!r}")
        self._terms.append(term)

    def unregister(self, name: str) -> Term:
        """Remove and return the term called ``name``; raise ``ValueError`` naming the
        registered ones."""
        for i, t in enumerate(self._terms):
            if t.name == name:
                return self._terms.pop(i)
        raise ValueError(
            f"{self.env_id} observes no {name!r}; terms: {', '.join(t.name for t in self._terms)}"
        )

    def layout(self, sim: Any) -> ObservationLayout:
        """Return the entries of the observation of ``sim`` (a series has one per point)."""
        names, units, docs, slots, scale, readers = [], [], [], [], [], []
        for t in self._terms:
            if t.points is None:
                entries = [(t.name, t.doc, t.slot if t.slot is not None else -1)]
            else:
                points = [f"{float(p):g}" for p in np.asarray(getattr(sim, t.points)).ravel()]
                entries = [(t.name.format(p), t.doc.format(p), t.slot + k)
                           for k, p in enumerate(points)]
            for name, doc, slot in entries:
                if t.reader is not None:
                    readers.append((len(names), t.reader))
                names.append(name)
                units.append(t.unit)
                docs.append(doc)
                slots.append(slot)
                scale.append(t.scale)
        return ObservationLayout(
            names=tuple(names), units=tuple(units), docs=tuple(docs),
            slots=np.array(slots, dtype=np.int64), scale=np.array(scale, dtype=np.float64),
            readers=tuple(readers),
        )

    def table(self) -> list[str]:
        """Return the markdown table of the terms (name, unit, scale, meaning), a series's
        point as ``X``."""
        lines = ["| name | unit | scale (obs = value × scale) | meaning |", "|---|---|---|---|"]
        for t in self._terms:
            lines.append(f"| `{t.doc_name}` | {t.unit} | {float(t.scale):.6g} | {t.doc_line} |")
        return lines

    def document(self, cls: type) -> type:
        """Class decorator: replace the :data:`TABLE_MARKER` line of ``cls``'s docstring
        with :meth:`table` (indented as the marker)."""
        doc = cls.__doc__ or ""
        lines = doc.splitlines()
        for i, line in enumerate(lines):
            if line.strip() == TABLE_MARKER:
                indent = line[: len(line) - len(line.lstrip())]
                lines[i:i + 1] = [indent + row for row in self.table()]
                cls.__doc__ = "\n".join(lines)
                return cls
        raise ValueError(f"{cls.__name__}'s docstring has no {TABLE_MARKER} line")


def _powertrain_terms(k: Any, soc_error_doc: str) -> list[Term]:
    """Return the entries both envs share (what a powertrain controller reads on the CAN
    bus), read at the slots of kernel module ``k``."""
    return [
        Term("soc", "-", 1.0, "battery state of charge SOC (§9)", slot=k.O_SOC),
        Term("soc_error", "-", 1.0, soc_error_doc, slot=k.O_SOC_ERROR),
        Term("throttle_pedal", "-", 1.0, "throttle k of the last inner step (Fig. 18)",
             slot=k.O_THROTTLE_PEDAL),
        Term("brake_pedal", "-", 1.0, "brake kb of the last inner step (25)–(29)",
             slot=k.O_BRAKE_PEDAL),
        Term("gear", "-", 1 / 6, "engaged gear (§13)", slot=k.O_GEAR),
        Term("ice_speed_frac", "-", 1.0, "engine speed over its maximum",
             slot=k.O_ICE_SPEED_FRAC),
        Term("thermal_max_kNm", "kN·m", 1.0,
             "Ct,Max: the thermal path's available torque at the axle (7)",
             slot=k.O_THERMAL_MAX),
        Term("electric_max_kNm", "kN·m", 1.0,
             "Ce,Max: the electric path's available torque at the axle (8)",
             slot=k.O_ELECTRIC_MAX),
        Term("winding_frac", "-", 1.0,
             f"motor winding temperature Tw over its limit {WINDING_LIMIT_C:g} °C (143)–(147)",
             slot=k.O_WINDING_FRAC),
        Term("magnet_frac", "-", 1.0,
             f"magnet temperature TPM over its limit {MAGNET_LIMIT_C:g} °C (143)–(147)",
             slot=k.O_MAGNET_FRAC),
    ]


def _lap_coming_pedal(sim: Any) -> float:
    """The lap's ``driver_pedal`` entry (:meth:`hev_gym.sim.lap.LapSim.coming_pedal`)."""
    return sim.coming_pedal()


LAP = ObservationRegistry(
    "HEVLap-v0",
    [
        Term("speed_m_s", "m/s", 1 / 50, "the car's speed", slot=kl.O_SPEED),
        Term("accel_m_s2", "m/s²", 1 / 10, "longitudinal acceleration of the last inner step",
             slot=kl.O_ACCEL),
        *_powertrain_terms(
            kl, "SOC − SOCref: the design's SOCref, on the endurance stint the A-ECMS reference "
            "falling with the distance covered (`aecms_soc_ref`)",
        ),
        Term("curvature_{}m", "1/m", 10.0,
             "road curvature {} m ahead along the centreline (what a driver sees)",
             slot=kl.O_CURVATURE, points="look_ahead_m"),
        Term("roadside_frac", "m", 1 / 300,
             "Lrs: the distance to the roadside straight ahead (13), up to 300 m",
             slot=kl.O_ROADSIDE),
        Term("lateral_error_m", "m", 1.0, "lateral error to the centreline (10)",
             slot=kl.O_LATERAL),
        Term("lap_progress", "-", 1.0, "distance covered over the laps' length",
             slot=kl.O_PROGRESS),
        Term("driver_pedal", "-", 1.0,
             "the thesis driver's pedal for the coming inner step (> 0 throttle, < 0 brake; "
             "(14)–(16), read without advancing the driver)", reader=_lap_coming_pedal),
    ],
)
"""HEVLap-v0's observation terms."""

CYCLE = ObservationRegistry(
    "HEVCycle-v0",
    [
        Term("speed_m_s", "m/s", 1 / 50, "the car's speed", slot=kc.O_SPEED),
        Term("accel_m_s2", "m/s²", 1 / 5, "acceleration of the last sub-step", slot=kc.O_ACCEL),
        Term("target_speed_m_s", "m/s", 1 / 50, "the trace's speed v* now",
             slot=kc.O_TARGET_SPEED),
        Term("target_accel_m_s2", "m/s²", 1 / 5, "the trace's acceleration over the next step",
             slot=kc.O_TARGET_ACCEL),
        Term("speed_error_m_s", "m/s", 1 / 5, "v* − v", slot=kc.O_SPEED_ERROR),
        *_powertrain_terms(kc, "SOC − SOCref (the design's)"),
        Term("cycle_progress", "-", 1.0, "t / T", slot=kc.O_PROGRESS),
        Term("follower_pedal", "-", 1.0,
             "the follower's pedal for the coming step (> 0 throttle, < 0 brake: the throttle "
             "A-ECMS splits)", slot=kc.O_FOLLOWER_PEDAL),
        Term("target_speed_m_s_in_{}s", "m/s", 1 / 50,
             "the trace's speed {} s ahead (the preview: round(preview_s) points up to "
             "preview_s)", slot=kc.O_PREVIEW, points="preview"),
    ],
)
"""HEVCycle-v0's observation terms (its vector env's too)."""
