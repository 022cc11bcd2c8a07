"""The drive-cycle simulator of HEVCycle-v0, gym-free: :class:`CycleBatch`, N cars on one cycle.

The state of a whole batch of cars lives in numpy arrays (one row per car) and is stepped by
the compiled cycle kernel (``hev_gym.kernels.cycle``; no Python loop over cars).
``hev_gym.envs.cycle.HEVCycleEnv`` wraps it with N = 1 and
``hev_gym.envs.vector.HEVCycleVectorEnv`` with N cars, so the two give the same
trajectories by construction; the DP and the design loop step it directly. Imports no
gymnasium.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import Vehicle
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.kernels import cycle as kc
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.objective import failure_objective
from hev_gym.kernels.rewards import N_TERMS
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.chassis.longitudinal import LongitudinalChassisDesign
from hev_gym.sim.config import MAGNET_LIMIT_C, WINDING_LIMIT_C
from hev_gym.sim.cycle_driver import CycleFollowerDesign
from hev_gym.sim.cycles import DriveCycle
from hev_gym.sim.observations import CYCLE, ObservationRegistry
from hev_gym.sim.powertrain import LOSS_NAMES
from hev_gym.sim.rewards import objective as get_objective

PREVIEW_SPACING_S = 1.0
"""About one preview point per second of horizon (the trace is given at 1 Hz)."""
FAILURES = ("fuel_empty",)
"""The cycle's failures: the tank ran empty (85)."""

def preview_offsets_s(preview_s: float) -> np.ndarray:
    """Return the preview times ahead [s]: n = max(1, round(preview_s)) points evenly on
    (0, preview_s], the last at the horizon (none when ``preview_s`` is 0)."""
    if preview_s <= 0.0:
        return np.zeros(0)
    n = max(1, int(round(preview_s / PREVIEW_SPACING_S)))
    return preview_s * np.arange(1, n + 1) / n


# the kernels, called without numba's per-call type dispatch (module level: not pickled)
_cycle_step = FixedTypes(kc.cycle_step)
_cycle_step_parallel = FixedTypes(kc.cycle_step_parallel)
_reset_cars = FixedTypes(kc.reset_cars)
_follower_pedals = FixedTypes(kc.follower_pedals)
_aecms_splits = FixedTypes(kc.aecms_splits)
_observe_rows = FixedTypes(kc.observe_rows)
_reward_rows = FixedTypes(kc.reward_rows)
_info_rows = FixedTypes(kc.info_rows)

_STATE_INDEX = {k: i for i, k in enumerate(kc.STATE_FIELDS)}
_STATE_INTS = frozenset(kc.INT_FIELDS)
_STATE_BOOLS = frozenset(kc.BOOL_FIELDS)
_ENERGY_INDEX = {k: i for i, k in enumerate(kc.ENERGY_FIELDS)}


class _Columns:
    """A name -> column view of a state matrix (``batch.state["soc"]`` is column S_SOC).

    Reading a float column gives a view; whole-number and flag columns read as int64 and
    bool copies. Assigning writes into the matrix, so the matrix stays the only store
    (a copy or a pickle of the batch carries one array).
    """

    __slots__ = ("_owner", "_attr", "_index", "_ints", "_bools")

    def __init__(self, owner: Any, attr: str, index: dict[str, int], ints=frozenset(),
                 bools=frozenset()) -> None:
        self._owner = owner
        self._attr = attr
        self._index = index
        self._ints = ints
        self._bools = bools

    def __getitem__(self, key: str) -> np.ndarray:
        col = getattr(self._owner, self._attr)[:, self._index[key]]
        if key in self._bools:
            return col != 0.0
        if key in self._ints:
            return col.astype(np.int64)
        return col

    def __setitem__(self, key: str, value: ArrayLike) -> None:
        getattr(self._owner, self._attr)[:, self._index[key]] = value

    def __contains__(self, key: object) -> bool:
        return key in self._index

    def __iter__(self):
        return iter(self._index)

    def keys(self):
        """Return the field names."""
        return self._index.keys()

    def items(self):
        """Return (name, column) pairs."""
        return [(k, self[k]) for k in self._index]


class CycleBatch:
    """N cars following one drive cycle, stepped together by the compiled cycle kernel.

    State: one row per car of :attr:`S` (columns ``kernels.cycle.STATE_FIELDS``: time,
    speed, the follower's error integral, gear and shift timer, SOC, fuel, A-ECMS
    equivalence factors, the tracking error, the path limits of the coming step, ...) and
    of :attr:`E` (the audit's energies, ``kernels.cycle.ENERGY_FIELDS``); ``state`` and
    ``energy_J`` read them by name.

    Each env step of ``dt_s`` runs ``n_inner`` sub-steps of ``inner_dt_s`` in
    :func:`hev_gym.kernels.cycle.car_step`: follower (or the agent's) pedal -> gear
    schedule -> powertrain -> 1-D chassis; the equivalence factor s is adapted by (24)
    every Δt (``psd.adapt_period_s``) of simulated time. Many cars run on every core.
    """

    PARALLEL_FROM = 16
    """Batches of at least this many cars spread over the cores."""

    def __init__(
        self,
        vehicle: Vehicle,
        cycle: DriveCycle,
        num_envs: int,
        dt_s: float,
        inner_dt_s: float,
        soc_init: float,
        preview_s: float = 10.0,
        follower: CycleFollowerDesign | None = None,
        observations: ObservationRegistry = CYCLE,
    ) -> None:
        self.vehicle = vehicle
        self.design = vehicle.design
        self.cycle = cycle
        self.n = int(num_envs)
        self.dt_s = float(dt_s)
        self.inner_dt_s = float(inner_dt_s)
        self.n_inner = int(round(self.dt_s / self.inner_dt_s))
        self.soc_init = float(soc_init)
        self.duration_s = cycle.duration_s
        self.preview = preview_offsets_s(float(preview_s))
        self.chassis = LongitudinalChassisDesign.from_vehicle(vehicle).build()
        self.wheel_radius_m = self.chassis.wheel_radius_m
        brakes = vehicle.brakes
        self.max_brake_torque_Nm = 2.0 * brakes.max_front_per_wheel_Nm + brakes.max_rear_axle_Nm
        self.follower = (follower or CycleFollowerDesign()).build(
            self.chassis, self.max_brake_torque_Nm
        )
        self.empty_mass_kg = vehicle.mass_without_fuel_kg
        self.psd = self.design.psd
        self.split_grid = self.psd.split_grid()
        self.shift_time_s = self.design.gearbox.shift_time_s
        self.diff_ratio = self.design.differential.ratio
        self.pack_energy_J = self.design.battery.energy_J
        self.observation = observations.layout(self)
        """The observation's entries (the registry's terms for this batch's preview)."""
        self.obs_names = list(self.observation.names)
        self.obs_scale = self.observation.scale
        self.tables = powertrain_tables(vehicle)
        self.cycle_tables = kc.cycle_tables(
            vehicle, cycle, self.chassis, self.follower, self.max_brake_torque_Nm
        )
        self.S = np.zeros((self.n, len(kc.STATE_FIELDS)))
        self.E = np.zeros((self.n, len(kc.ENERGY_FIELDS)))
        self._step_kernel: Any = None  # None: the compiled step (the parallel one for many cars)
        self._no_log = np.zeros((self.n, 0, 0))
        self._cache: dict[Any, Any] = {}
        self.reset(np.ones(self.n, dtype=bool))

    @property
    def state(self) -> _Columns:
        """Return the state matrix by name (``state["soc"]``: the (N,) SOC column)."""
        return _Columns(self, "S", _STATE_INDEX, _STATE_INTS, _STATE_BOOLS)

    @property
    def energy_J(self) -> _Columns:
        """Return the energy matrix by name (``energy_J["fuel"]``: fuel energy so far [J])."""
        return _Columns(self, "E", _ENERGY_INDEX)

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (Ct,Max, Ce,Max, Ce,Min) at the axle [N·m] for the coming sub-step."""
        return self.S[:, kc.S_CT_MAX], self.S[:, kc.S_CE_MAX], self.S[:, kc.S_CE_MIN]

    # -- reset -------------------------------------------------------------------------
    def reset(self, mask: np.ndarray) -> None:
        """Put the cars where ``mask`` is True back to the start of the cycle."""
        mask = np.ascontiguousarray(np.broadcast_to(np.asarray(mask, dtype=bool), (self.n,)))
        _reset_cars(
            self.tables, self.cycle_tables, self.S, self.E, mask, self.soc_init,
            float(self.psd.s_init), self.inner_dt_s,
        )

    # -- helpers -----------------------------------------------------------------------
    @property
    def mass_kg(self) -> np.ndarray:
        """Return the vehicle mass with the fuel left [kg] (SPEC §2.10)."""
        return self.empty_mass_kg + self.vehicle.fuel_tank.remaining_kg(self.state["fuel_used_kg"])

    def driver_pedal(self) -> np.ndarray:
        """Return the follower's pedal (> 0 throttle, < 0 brake) for the coming env step.

        Pure (no state changes): feed-forward over the whole step ``dt_s`` and the PI
        correction, with the path limits of the current state.
        """
        out = np.empty(self.n)
        _follower_pedals(self.tables, self.cycle_tables, self.S, self.dt_s, out)
        return out

    def aecms_split(self, throttle_pedal: np.ndarray | None = None) -> np.ndarray:
        """Return the A-ECMS split u* (22) per car for the coming env step, shape (N,).

        Every candidate of the ``psd.split_grid()`` runs through the powertrain kernel:
        J = ṁφ + s·P_ec/LHV plus the shortfall penalty, ties to the split closest to pure
        electric. Pure: s is adapted by (24) in :meth:`step`, not here. The throttle is
        the given one, or the follower's for the coming step.
        """
        out = np.empty(self.n)
        follow = throttle_pedal is None
        k = np.zeros(self.n) if follow else _command(throttle_pedal, self.n)
        _aecms_splits(
            self.tables, self.cycle_tables, self.S, k, follow, self.dt_s, self.inner_dt_s, out
        )
        return out

    # -- stepping ----------------------------------------------------------------------
    def step(
        self, pedal: np.ndarray | None, split: np.ndarray | None, log: np.ndarray | None = None
    ) -> None:
        """Advance every car by one env step (``n_inner`` sub-steps).

        Args:
            pedal: (N,) pedals in [-1, 1] held over the step, or None: the follower drives.
            split: (N,) splits u in [-1, 1] held over the step, or None: A-ECMS splits
                (once per env step, with the agent's throttle).
            log: optional (N, n_inner, len(kernels.cycle.LOG_FIELDS)) array that receives
                each sub-step's powertrain inputs.
        """
        follow = pedal is None
        aecms = split is None
        p = self._zeros if follow else _command(pedal, self.n)
        u = self._zeros if aecms else _command(split, self.n)
        kernel = self._step_kernel or (
            _cycle_step_parallel if self.n >= self.PARALLEL_FROM else _cycle_step
        )
        kernel(
            self.tables, self.cycle_tables, self.S, self.E, p, u, follow, aecms,
            self.n_inner, self.dt_s, self.inner_dt_s, self._no_log if log is None else log,
        )

    @property
    def _zeros(self) -> np.ndarray:
        return np.zeros(self.n)

    def powertrain_wheel_speed_rad_s(self) -> np.ndarray:
        """Return the wheel speed [rad/s] the powertrain is read at in the coming sub-step:
        the predicted mean speed v + ½·a·Δt with the last sub-step's acceleration."""
        st = self.state
        v_mid = np.maximum(st["speed_m_s"] + 0.5 * st["accel_m_s2"] * self.inner_dt_s, 0.0)
        return v_mid / self.wheel_radius_m

    # -- what the env reads --------------------------------------------------------------
    @property
    def finished(self) -> np.ndarray:
        """Return True where the cycle is over (its last sample reached)."""
        return self.state["t_s"] >= self.duration_s - 1e-9

    def observe(self) -> np.ndarray:
        """Return the (N, n_obs) float32 observations (:attr:`observation`'s entries: value ×
        scale, clipped to [-10, 10])."""
        ob = self.observation
        out = np.empty((self.n, ob.size), dtype=np.float32)
        _observe_rows(
            self.tables, self.cycle_tables, self.S, self.preview, ob.slots, ob.scale, self.dt_s,
            float(self.vehicle.ice.max_speed_rad_s), WINDING_LIMIT_C, MAGNET_LIMIT_C, out,
        )
        if ob.readers:
            ob.read_python(self, out)
        return out

    def reward_matrix(
        self, objective: str, alpha: float, terminated: np.ndarray
    ) -> tuple[tuple[str, ...], np.ndarray]:
        """Return (the objective's term names, the (N, n_terms) reward terms of the step just
        taken) and book them (``hev_gym.sim.rewards``, :func:`hev_gym.kernels.cycle.reward_rows`).

        The cycle's terms are the objective's with the tracking term, every one every step.
        """
        key = ("_weights", objective, float(alpha))
        cached = self._cache.get(key)
        if cached is None:
            obj = get_objective(objective)
            total_m, worst = self._failure_scale(float(alpha))
            cached = self._cache[key] = (obj.names(tracking=True), list(obj.columns(tracking=True)),
                                         obj.weights(alpha, worst), total_m)
        names, columns, weights, total_m = cached
        out = np.empty((self.n, N_TERMS))
        _reward_rows(
            self.cycle_tables, self.S, self.E, weights, _flags(terminated, self.n), self.dt_s,
            self.soc_init, float(self.pack_energy_J), float(total_m), out,
        )
        return names, out[:, columns]

    def _failure_scale(self, alpha: float) -> tuple[float, float]:
        """Return (the cycle's distance [m], the FO of a car failing at its start, Part II §3.5)."""
        key = ("_failure", alpha)
        cached = self._cache.get(key)
        if cached is None:
            total_m = float(self.cycle.distance_m)
            cap_J = self.vehicle.fuel_tank.initial_mass_kg * GASOLINE_LHV_J_KG + self.pack_energy_J
            worst = failure_objective(total_m, total_m, self.duration_s, alpha, cap_J)
            cached = self._cache[key] = (total_m, float(worst))
        return cached

    def rewards(
        self, objective: str, alpha: float, terminated: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Return the reward terms of the step just taken (each (N,)) and book them.

        Every objective always returns the same keys (zeros where a term does not apply),
        so a batch of cars has one set of keys.
        """
        names, m = self.reward_matrix(objective, alpha, terminated)
        return {k: m[:, i] for i, k in enumerate(names)}

    def audit(self) -> dict[str, np.ndarray]:
        """Return the energy audit of the episode so far per car (each (N,)) [J].

        fuel + electrochemical = kinetic change + named losses, where the losses are the
        powertrain's (LOSS_NAMES), the chassis's friction brakes, rolling resistance (9)
        and drag (96), and ``loss_driveline_coupling_J`` = −(kinetic energy the coupled
        driveline inertia took at constant road speed when the clutches closed or a gear
        or the fuel mass changed; (90) makes me jump). ``relative_error`` is what is left,
        over |fuel| + |electrochemical|: the coupling of a powertrain evaluated at the
        step's start speed with a chassis whose work runs at the step's mean speed (it
        vanishes as ``inner_dt`` → 0). ``powertrain_relative_error`` and
        ``chassis_relative_error`` check each side alone (float rounding only).
        """
        st = self.state
        e = self.energy_J
        kinetic = 0.5 * st["effective_mass_kg"] * st["speed_m_s"] ** 2 - st["kinetic_start_J"]
        pt_losses = sum(e[f"loss_{k}"] for k in LOSS_NAMES)
        coupling = -e["driveline_inertia"]
        chassis_losses = e["friction_brakes"] + e["rolling"] + e["drag"]
        inputs = e["fuel"] + e["electrochemical"]
        outputs = kinetic + pt_losses + chassis_losses + coupling
        scale = np.maximum(np.abs(e["fuel"]) + np.abs(e["electrochemical"]), 1e-9)
        drive_scale = np.maximum(
            np.abs(e["chassis_drive"]) + chassis_losses + np.abs(kinetic), 1e-9
        )
        out = {
            "fuel_J": e["fuel"].copy(),
            "electrochemical_J": e["electrochemical"].copy(),
            "wheel_J": e["wheel"].copy(),
            "chassis_drive_J": e["chassis_drive"].copy(),
            "kinetic_change_J": kinetic,
            **{f"loss_{k}_J": e[f"loss_{k}"].copy() for k in LOSS_NAMES},
            "loss_friction_brakes_J": e["friction_brakes"].copy(),
            "loss_rolling_J": e["rolling"].copy(),
            "loss_drag_J": e["drag"].copy(),
            "loss_driveline_coupling_J": coupling,
            "losses_J": pt_losses + chassis_losses + coupling,
            "relative_error": (inputs - outputs) / scale,
            "powertrain_relative_error": (inputs - e["wheel"] - pt_losses) / scale,
            "chassis_relative_error": (
                e["chassis_drive"] + e["driveline_inertia"] - kinetic - chassis_losses
            )
            / drive_scale,
        }
        return out

    def info_matrix(self) -> np.ndarray:
        """Return the (N, len(kernels.cycle.INFO_FIELDS)) per-step info values of every car."""
        out = np.empty((self.n, len(kc.INFO_FIELDS)))
        _info_rows(self.cycle_tables, self.S, self.E, out)
        return out

    def info_arrays(self) -> dict[str, np.ndarray]:
        """Return the per-step info values of every car, each of shape (N,)."""
        m = self.info_matrix()
        out = {k: m[:, i] for i, k in enumerate(kc.INFO_FIELDS)}
        out["gear"] = out["gear"].astype(np.int64)
        out["esp_active"] = out["esp_active"] != 0.0
        return out

    def info_row(self, c: int = 0) -> dict[str, Any]:
        """Return car ``c``'s info values as Python scalars (``gear`` int, ``esp_active`` bool)."""
        out = dict(zip(kc.INFO_FIELDS, self.info_matrix()[c].tolist(), strict=True))
        out["gear"] = int(out["gear"])
        out["esp_active"] = bool(out["esp_active"])
        return out


def _flags(value: ArrayLike, n: int) -> np.ndarray:
    """Return per-car flags as a contiguous bool array of shape (n,)."""
    if isinstance(value, np.ndarray) and value.dtype == np.bool_ and value.shape == (n,):
        return np.ascontiguousarray(value)
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=bool), (n,)))


def _command(value: ArrayLike, n: int) -> np.ndarray:
    """Return a per-car command as a contiguous float64 array of shape (n,)."""
    if (isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (n,)
            and value.flags.c_contiguous):
        return value
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)))
