"""One powertrain step (Part I §3, §6–§14): pedal + split -> torques, fuel, currents, SOC.

Forward-facing, as the thesis: the driver's pedal (throttle k or brake kb) and the
power split u come in with the speed of the driven wheels; out come the axle torque,
the friction brake torques, the fuel rate, the battery current and the next SOC, and
every loss on the way, so that per step (and so per episode)

    LHV·ṁφ + P_ec = C_axle·ω_wheel + Σ losses          (energy audit, SPEC §9)

holds to float precision. P_ec = −Ebat·dSOC/dt is the electrochemical power of (19).

The physics is the compiled kernel :mod:`hev_gym.kernels.powertrain` (equations cited
there); this module is its numpy front end: :func:`solve`, :func:`path_limits` and
:func:`aecms_split` take arrays that broadcast (a grid of candidate splits, a batch of
states) and return :class:`Flows`; :class:`Powertrain` adds the state of one car (SOC,
fuel, gear and its shift timer, A-ECMS equivalence factor, the audit's energies).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import Vehicle
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.driveline import broadcast_flat
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.tables import CLUTCH_EFFICIENCY, powertrain_tables

__all__ = [
    "CLUTCH_EFFICIENCY",
    "LOSS_NAMES",
    "FlowRow",
    "Flows",
    "Powertrain",
    "PowertrainState",
    "aecms_split",
    "path_limits",
    "solve",
]

LOSS_NAMES = (
    "ice", "clutches", "gearbox", "differential", "etm", "vsi", "dcdc", "battery",
)
"""Named losses of the energy audit, in the order power meets them."""

_FLOW_INDEX = {name: i for i, name in enumerate(pk.FLOW_FIELDS)}
# one car's kernels, called without numba's per-call type dispatch
_shift_state = FixedTypes(pk.shift_state)
_aecms_split = FixedTypes(pk.aecms_split)
_solve = FixedTypes(pk.solve)
_account = FixedTypes(pk.account)
_PARALLEL_FROM = 4096
"""Inputs of at least this many states are solved on every core."""


@dataclass(frozen=True)
class Flows:
    """Everything one powertrain step computes (arrays broadcast over the inputs).

    Torques in N·m, speeds in rad/s, powers in W; ``axle_torque_Nm`` is the powertrain
    torque on the driven axle (both wheels together), positive driving; ``throttle`` is
    the engine throttle kt.
    """

    gear: np.ndarray
    shaft_speed_rad_s: np.ndarray
    engine_speed_rad_s: np.ndarray
    engine_on: np.ndarray
    throttle: np.ndarray
    motor_load: np.ndarray
    engine_torque_Nm: np.ndarray
    motor_torque_Nm: np.ndarray
    axle_torque_Nm: np.ndarray
    demand_Nm: np.ndarray
    thermal_max_Nm: np.ndarray
    electric_max_Nm: np.ndarray
    electric_min_Nm: np.ndarray
    front_brake_per_wheel_Nm: np.ndarray
    rear_brake_per_wheel_Nm: np.ndarray
    regen_axle_Nm: np.ndarray
    fuel_rate_kg_s: np.ndarray
    bus_power_W: np.ndarray
    battery_power_W: np.ndarray
    battery_current_A: np.ndarray
    electrochemical_power_W: np.ndarray
    soc_next: np.ndarray
    losses_W: dict[str, np.ndarray]

    @property
    def wheel_power_W(self) -> np.ndarray:
        """Return the powertrain power delivered to the driven axle [W]."""
        return self.axle_torque_Nm * self.shaft_speed_rad_s / self._diff_ratio

    _diff_ratio: float = 1.0

    @classmethod
    def from_rows(cls, rows: np.ndarray, shape: tuple[int, ...], diff_ratio: float) -> Flows:
        """Return the flows of kernel rows (``kernels.powertrain.FLOW_FIELDS``) in ``shape``."""
        def col(name: str) -> np.ndarray:
            return rows[:, _FLOW_INDEX[name]].reshape(shape)

        kw = {name: col(name) for name in pk.FLOW_FIELDS[:pk.F_LOSS_ICE]}
        kw["gear"] = kw["gear"].astype(np.int64)
        kw["engine_on"] = kw["engine_on"] > 0.0
        losses = {k: col(f"loss_{k}_W") for k in LOSS_NAMES}
        return cls(**kw, losses_W=losses, _diff_ratio=diff_ratio)


def _flat_inputs(names: tuple[str, ...], values: tuple) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Return (the broadcast shape, contiguous 1-D float64 copies) of the inputs, checked."""
    shape, flat = broadcast_flat(*values)
    for name, a in zip(names, flat, strict=True):
        if not np.all(np.isfinite(a)):
            bad = a[~np.isfinite(a)][0]
            raise ValueError(f"powertrain: {name}={float(bad)!r} must be finite")
    return shape, flat


def _gears(gear: np.ndarray) -> np.ndarray:
    """Return whole-number gears as int64 (``ValueError`` for a fractional one)."""
    g = np.rint(gear)
    if not np.array_equal(g, gear):
        raise ValueError(f"gear={float(gear[g != gear][0])!r} must be a whole number 1..6")
    return g.astype(np.int64)


PathLimitArrays = namedtuple("PathLimitArrays", pk.LIMIT_FIELDS)
"""What :func:`path_limits` returns, one array per field of
:data:`hev_gym.kernels.powertrain.LIMIT_FIELDS` (``engine_available`` boolean)."""


def path_limits(
    vehicle: Vehicle,
    gear: ArrayLike,
    wheel_speed_rad_s: ArrayLike,
    soc: ArrayLike,
    dt_s: float,
) -> PathLimitArrays:
    """Return the path limits (:data:`PathLimitArrays`: Ct,Max, Ce,Max, Ce,Min at the axle
    [N·m], ωsh, ωt [rad/s], ig and whether the engine can run;
    :func:`hev_gym.kernels.powertrain.path_limits`), broadcast."""
    _check_dt(dt_s)
    shape, (g, w, soc_) = _flat_inputs(("gear", "wheel_speed_rad_s", "soc"),
                                       (gear, wheel_speed_rad_s, soc))
    out = np.empty((g.size, len(pk.LIMIT_FIELDS)))
    pk.path_limits_many(powertrain_tables(vehicle), _gears(g), w, soc_, float(dt_s), out)
    cols = [out[:, j].reshape(shape) for j in range(out.shape[1])]
    cols[6] = cols[6] > 0.0
    return PathLimitArrays(*cols)


def solve(
    vehicle: Vehicle,
    *,
    gear: ArrayLike,
    wheel_speed_rad_s: ArrayLike,
    throttle_pedal: ArrayLike,
    brake_pedal: ArrayLike,
    split: ArrayLike,
    soc: ArrayLike,
    dt_s: float,
) -> Flows:
    """Return the :class:`Flows` of one step; pure and vectorised over its arguments.

    Args:
        vehicle: the built vehicle.
        gear: engaged gear 1..6.
        wheel_speed_rad_s: mean speed of the driven wheels ω_w (negative reads as 0).
        throttle_pedal: driver throttle k ∈ [0, 1] (Fig. 18: Cw = k·(Ce,Max + Ct,Max)).
        brake_pedal: driver brake load kb ∈ [0, 1] (25); when > 0 the throttle is ignored.
        split: u ∈ [-1, 1] of (23).
        soc: battery state of charge.
        dt_s: step length (for the SOC-window current limits) > 0.

    Raises:
        ValueError: a non-finite input, a fractional gear or ``dt_s <= 0``.
    """
    _check_dt(dt_s)
    names = ("gear", "wheel_speed_rad_s", "throttle_pedal", "brake_pedal", "split", "soc")
    shape, (g, w, k, kb, u, soc_) = _flat_inputs(
        names, (gear, wheel_speed_rad_s, throttle_pedal, brake_pedal, split, soc)
    )
    out = np.empty((g.size, pk.N_FLOWS))
    kernel = pk.solve_many_parallel if g.size >= _PARALLEL_FROM else pk.solve_many
    kernel(powertrain_tables(vehicle), _gears(g), w, k, kb, u, soc_, float(dt_s), out)
    return Flows.from_rows(out, shape, float(vehicle.design.differential.ratio))


def aecms_split(
    vehicle: Vehicle,
    *,
    gear: int,
    wheel_speed_rad_s: float,
    throttle_pedal: float,
    soc: float,
    s: float,
    dt_s: float,
    split_grid: np.ndarray | None = None,
) -> float:
    """Return u* minimising the equivalent fuel rate J of (22) over a grid of splits.

    Every candidate runs through the same kernel step as the step itself, so the choice
    accounts for every efficiency and limit. Ties (e.g. zero demand) resolve to the
    split closest to pure electric.

    Raises:
        ValueError: a non-finite input, ``dt_s <= 0`` or an empty or non-finite grid.
    """
    _check_dt(dt_s)
    values = (wheel_speed_rad_s, throttle_pedal, soc, s)
    for name, v in zip(("wheel_speed_rad_s", "throttle_pedal", "soc", "s"), values, strict=True):
        if not math.isfinite(float(v)):
            raise ValueError(f"powertrain: {name}={v!r} must be finite")
    tb = powertrain_tables(vehicle)
    if split_grid is None:
        grid = tb.split_grid
    else:
        grid = np.ascontiguousarray(np.asarray(split_grid, dtype=np.float64).reshape(-1))
        if grid.size == 0 or not np.all(np.isfinite(grid)):
            raise ValueError(f"split_grid={split_grid!r} must hold one or more finite splits")
    costs = np.empty(grid.size)
    pk.aecms_costs(tb, int(gear), float(wheel_speed_rad_s), float(throttle_pedal), float(soc),
                   float(s), float(dt_s), grid, costs)
    return float(pk.best_split(grid, costs))


def _check_dt(dt_s: float) -> None:
    if not (isinstance(dt_s, (int, float, np.floating)) and float(dt_s) > 0.0
            and math.isfinite(float(dt_s))):
        raise ValueError(f"dt_s={dt_s!r} must be > 0 s")


_ENERGY_NAMES = (
    "fuel", "electrochemical", "wheel", "wheel_positive", "regen", "friction_brake",
    *(f"loss_{k}" for k in LOSS_NAMES),
)
_ENERGY_INDEX = {k: pk.P_E_FUEL + i for i, k in enumerate(_ENERGY_NAMES)}
_WHOLE = frozenset(("gear", "target_gear"))


class _EnergyView:
    """The audit's energies [J] of a :class:`PowertrainState`, read and written by name."""

    __slots__ = ("_values",)

    def __init__(self, values: np.ndarray) -> None:
        self._values = values

    def __getitem__(self, key: str) -> float:
        return float(self._values[_ENERGY_INDEX[key]])

    def __setitem__(self, key: str, value: float) -> None:
        self._values[_ENERGY_INDEX[key]] = value

    def __iter__(self):
        return iter(_ENERGY_NAMES)

    def __len__(self) -> int:
        return len(_ENERGY_NAMES)

    def keys(self):
        """Return the energy names."""
        return list(_ENERGY_NAMES)

    def items(self):
        """Return (name, energy [J]) pairs."""
        return [(k, self[k]) for k in _ENERGY_NAMES]

    def copy(self) -> dict[str, float]:
        """Return the energies as a plain dict."""
        return dict(self.items())


class PowertrainState:
    """The powertrain's memory between steps, one float64 row (``kernels.powertrain.POWERTRAIN_STATE``).

    Attributes read and write the row: ``soc``, ``gear``, ``target_gear`` (whole numbers),
    ``time_s``, ``fuel_used_kg``, ``last_throttle``, ``shift_timer_s``, the A-ECMS
    factors ``s``, ``s_prev``, ``s_prev2``, ``since_adapt_s``, and ``energy_J`` (by name).
    The compiled step loops update :attr:`values` in place.
    """

    __slots__ = ("values",)

    def __init__(self, soc: float, gear: int = 1, s: float = 2.5, s_prev: float = 2.5,
                 s_prev2: float = 2.5) -> None:
        self.values = np.zeros(pk.N_POWERTRAIN_STATE)
        self.values[pk.P_SOC] = soc
        self.values[pk.P_GEAR] = gear
        self.values[pk.P_TARGET_GEAR] = gear
        self.values[pk.P_S] = s
        self.values[pk.P_S_PREV] = s_prev
        self.values[pk.P_S_PREV2] = s_prev2

    @property
    def energy_J(self) -> _EnergyView:
        """Return the audit's energies [J] by name (``fuel``, ``loss_etm``, ...)."""
        return _EnergyView(self.values)

    def __getstate__(self) -> np.ndarray:
        return self.values

    def __setstate__(self, state: np.ndarray) -> None:
        self.values = state

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, k)!r}" for k in _STATE_FIELDS)
        return f"PowertrainState({fields})"


_STATE_FIELDS = pk.POWERTRAIN_STATE[: pk.P_E_FUEL]


def _state_property(index: int, whole: bool) -> property:
    def get(self: PowertrainState) -> float | int:
        v = self.values[index]
        return int(v) if whole else float(v)

    def put(self: PowertrainState, value: float) -> None:
        self.values[index] = value

    return property(get, put)


for _i, _name in enumerate(_STATE_FIELDS):
    setattr(PowertrainState, _name, _state_property(_i, _name in _WHOLE))


class FlowRow:
    """One step's flows as Python floats, read from a kernel row by field name.

    Attribute names as :class:`Flows` (``f.axle_torque_Nm``, ``f.losses_W["etm"]``);
    ``gear`` an ``int`` and ``engine_on`` a ``bool``. Treat it as read-only.
    """

    __slots__ = ("row", "_diff_ratio")

    def __init__(self, row: np.ndarray, diff_ratio: float) -> None:
        self.row = row
        self._diff_ratio = diff_ratio

    def __getattr__(self, name: str) -> float:
        try:
            i = _FLOW_INDEX[name]
        except KeyError:
            raise AttributeError(name) from None
        v = float(self.row[i])
        if i == pk.F_GEAR:
            return int(v)
        if i == pk.F_ENGINE_ON:
            return v > 0.0
        return v

    @property
    def losses_W(self) -> dict[str, float]:
        """Return the named losses [W] (``LOSS_NAMES``)."""
        return {k: float(v) for k, v in zip(LOSS_NAMES, self.row[pk.LOSS_COLUMNS], strict=True)}

    @property
    def wheel_power_W(self) -> float:
        """Return the powertrain power delivered to the driven axle [W]."""
        return self.axle_torque_Nm * self.shaft_speed_rad_s / self._diff_ratio

    def as_dict(self) -> dict[str, object]:
        """Return every field as a dict (``losses_W`` a dict of floats)."""
        out: dict[str, object] = {k: getattr(self, k) for k in pk.FLOW_FIELDS[: pk.F_LOSS_ICE]}
        out["losses_W"] = self.losses_W
        return out


class Powertrain:
    """Stateful powertrain of one car: gear logic with its shift time, SOC, fuel, A-ECMS
    memory and the energy accumulators of the audit, over the compiled kernel."""

    def __init__(self, vehicle: Vehicle, soc_init: float | None = None) -> None:
        self.vehicle = vehicle
        self.tables = powertrain_tables(vehicle)
        self._row = np.zeros(pk.N_FLOWS)
        self._costs = np.zeros(self.tables.split_grid.size)
        self.reset(soc_init)

    def reset(self, soc_init: float | None = None) -> PowertrainState:
        """Return a fresh state (gear 1, full tank, SOC from the design unless given)."""
        d = self.vehicle.design
        soc = d.battery.soc_init if soc_init is None else float(soc_init)
        s0 = d.psd.s_init
        self.state = PowertrainState(soc=soc, s=s0, s_prev=s0, s_prev2=s0)
        return self.state

    def select_gear(self, wheel_speed_rad_s: float, throttle_pedal: float, brake_pedal: float, dt_s: float) -> int:
        """Return the gear engaged for this step, advancing the 0.1 s shift (§13.1,
        :func:`hev_gym.kernels.powertrain.shift_step`)."""
        return int(_shift_state(self.tables, self.state.values, float(wheel_speed_rad_s),
                                  float(throttle_pedal), float(brake_pedal), float(dt_s)))

    def aecms(self, wheel_speed_rad_s: float, throttle_pedal: float, dt_s: float,
              soc_ref: float | None = None) -> float:
        """Return the A-ECMS split u* for this step and adapt s every Δt by (24), toward
        ``soc_ref`` (default: the design's SOCref)."""
        v = self.state.values
        tb = self.tables
        v[pk.P_SINCE_ADAPT] += dt_s
        if v[pk.P_SINCE_ADAPT] >= tb.psd_adapt_period_s - 1e-12:
            v[pk.P_SINCE_ADAPT] = 0.0
            ref = tb.psd_soc_ref if soc_ref is None else float(soc_ref)
            new_s = pk.equivalence_factor(float(v[pk.P_S_PREV]), float(v[pk.P_S_PREV2]),
                                          float(v[pk.P_SOC]), tb.psd_kp, ref)
            v[pk.P_S_PREV2] = v[pk.P_S_PREV]
            v[pk.P_S_PREV] = new_s
            v[pk.P_S] = new_s
        return self.ecms(wheel_speed_rad_s, throttle_pedal, dt_s, float(v[pk.P_S]))

    def ecms(self, wheel_speed_rad_s: float, throttle_pedal: float, dt_s: float,
             s: float) -> float:
        """Return the ECMS split u* (22) for this step at the equivalence factor ``s``
        (nothing adapted or booked)."""
        v = self.state.values
        return float(_aecms_split(self.tables, int(v[pk.P_GEAR]), float(wheel_speed_rad_s),
                                  float(throttle_pedal), float(v[pk.P_SOC]), float(s),
                                  float(dt_s), self._costs))

    def solve(self, gear: int, wheel_speed_rad_s: float, throttle_pedal: float,
              brake_pedal: float, split: float, dt_s: float) -> FlowRow:
        """Return the flows of one step at this state (pure: nothing is booked)."""
        row = np.empty(pk.N_FLOWS)
        _solve(self.tables, int(gear), float(wheel_speed_rad_s), float(throttle_pedal),
                 float(brake_pedal), float(split), float(self.state.soc), float(dt_s), row)
        return FlowRow(row, self.tables.diff_ratio)

    def step(
        self,
        *,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        brake_pedal: float,
        split: float,
        dt_s: float,
    ) -> FlowRow:
        """Advance one step with the given pedal and split; return its flows."""
        gear = self.select_gear(wheel_speed_rad_s, throttle_pedal, brake_pedal, dt_s)
        f = self.solve(gear, wheel_speed_rad_s, throttle_pedal, brake_pedal, split, dt_s)
        self.account(f, wheel_speed_rad_s, dt_s)
        return f

    def account(self, f: Flows | FlowRow, wheel_speed_rad_s: float, dt_s: float) -> None:
        """Book one step's flows: energies of the audit, SOC, fuel, last throttle, time
        (:func:`hev_gym.kernels.powertrain.account`)."""
        if isinstance(f, FlowRow):
            row = f.row
        else:
            row = np.array([float(np.asarray(getattr(f, k) if not k.startswith("loss_")
                                              else f.losses_W[k[5:-2]]))
                            for k in pk.FLOW_FIELDS])
        _account(self.tables, self.state.values, row, float(wheel_speed_rad_s), float(dt_s))

    def audit(self) -> dict[str, float]:
        """Return the episode energy audit: inputs, outputs, losses and the relative error."""
        e = self.state.energy_J
        inputs = e["fuel"] + e["electrochemical"]
        losses = sum(e[f"loss_{k}"] for k in LOSS_NAMES)
        out = e["wheel"] + losses
        scale = max(abs(e["fuel"]) + abs(e["electrochemical"]), 1e-9)
        return {
            "fuel_J": e["fuel"],
            "electrochemical_J": e["electrochemical"],
            "wheel_J": e["wheel"],
            "losses_J": losses,
            **{f"loss_{k}_J": e[f"loss_{k}"] for k in LOSS_NAMES},
            "relative_error": (inputs - out) / scale,
        }
