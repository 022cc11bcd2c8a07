"""HEVCycle-v0: a drive cycle with the full thesis powertrain on a 1-D chassis (SPEC §3.2).

The physics of a whole batch of cars lives in :class:`CycleBatch` (numpy arrays of shape
(N,), no Python loop over cars). :class:`HEVCycleEnv` is that batch with N = 1 and
``hev_gym.envs.vector.HEVCycleVectorEnv`` the same batch with N cars, so the two give the
same trajectories by construction.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hev_gym.sim.chassis.longitudinal import LongitudinalChassisDesign
from hev_gym.core.checks import unknown_name_error
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.sim.cycle_driver import CycleFollowerDesign
from hev_gym.sim.cycles import DriveCycle, load_cycle
from hev_gym.envs.lifecycle import STEP_AFTER_END, STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.envs.observations import POWERTRAIN_OBS_NAMES
from hev_gym.kernels import cycle as kc
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.kernels.objective import (
    failure_objective,
    fuel_L_per_100km,
    soc_corrected_fuel_kg,
)
from hev_gym.sim.powertrain import LOSS_NAMES
from hev_gym.components.vehicle import Vehicle, VehicleDesign, load_vehicle

CONTROL_MODES = ("split", "driver", "full")
OBJECTIVES = ("charge_sustaining", "soc_corrected", "thesis")
KWARGS = (
    "vehicle",
    "cycle",
    "control",
    "objective",
    "alpha",
    "soc_init",
    "dt",
    "inner_dt",
    "preview_s",
    "render_mode",
)

RENDER_MODES = ("rgb_array", "human")
"""``rgb_array``: the speed trace with the car on it (:func:`hev_gym.envs.render.cycle_frame`);
``human``: the same in a window, offscreen only where no display is usable."""

CHARGE_SUSTAINING_S = 2.5
"""Equivalence factor of the ``charge_sustaining`` objective (as HEVLap-v0's)."""
SOC_TERMINAL_WEIGHT = 10.0
"""Terminal SOC penalty of ``charge_sustaining``: 10× the fuel of the pack energy moved
(as HEVLap-v0's), so ending off the initial SOC never pays."""
SOC_CORRECTION_EFFICIENCY = 0.26
"""Equivalent engine-to-battery efficiency η of ``objective="soc_corrected"``: each joule of
electrochemical energy costs 1/(η·LHV) of fuel, and no terminal term is paid, so the return
is minus the SOC-corrected fuel (SAE J1711-style, :func:`hev_gym.kernels.objective.soc_corrected_fuel_kg`)
in grams, less the tracking term. 0.26 is the marginal efficiency the charge-sustaining DP
finds for ``thesis_neutral`` on WLTC, UDDS, HWFET and NEDC (0.253–0.272, ``compare``'s
``soc_correction_efficiency``): the price at which `compare` scores a run's SOC change."""
TRACKING_WEIGHT_G_S_M2 = 1.0
"""Speed-tracking penalty of ``charge_sustaining`` [g of fuel per (m/s)²·s]. At the edge of
the regulations' ±2 km/h band (0.56 m/s) it costs 0.31 g/s, the engine's fuel rate at a
light cruise load, so an agent cannot buy fuel by leaving the trace; a follower within
0.3 km/h RMS pays < 10 g on a UDDS."""
TRACKING_WEIGHT_S_S_M2 = 0.1
"""The same penalty for ``objective="thesis"`` [s of FO per (m/s)²·s]: 1 g of fuel is
≈ 0.08 s of FO (120) at a UDDS-size energy (dFO/dE = αFO·sFO/(2√E), E ≈ 20 MJ)."""
PREVIEW_SPACING_S = 1.0
"""About one preview point per second of horizon (the trace is given at 1 Hz)."""
WINDING_LIMIT_C = 500.0
MAGNET_LIMIT_C = 200.0
FAILURES = ("fuel_empty",)

BASE_OBS_NAMES = (
    "speed_m_s",
    "accel_m_s2",
    "target_speed_m_s",
    "target_accel_m_s2",
    "speed_error_m_s",
    *POWERTRAIN_OBS_NAMES,
    "cycle_progress",
    "follower_pedal",
)
_BASE_SCALE = (1 / 50, 1 / 5, 1 / 50, 1 / 5, 1 / 5, 1, 1, 1, 1, 1 / 6, 1, 1, 1, 1, 1, 1, 1)
_PREVIEW_SCALE = 1 / 50



def preview_offsets_s(preview_s: float) -> np.ndarray:
    """Return the preview times ahead [s]: n = max(1, round(preview_s)) points evenly on
    (0, preview_s], the last at the horizon (none when ``preview_s`` is 0)."""
    if preview_s <= 0.0:
        return np.zeros(0)
    n = max(1, int(round(preview_s / PREVIEW_SPACING_S)))
    return preview_s * np.arange(1, n + 1) / n


def obs_names_for(preview_s: float) -> list[str]:
    """Return the observation names for a preview horizon (``preview_s`` seconds)."""
    return list(BASE_OBS_NAMES) + [
        f"target_speed_m_s_in_{o:g}s" for o in preview_offsets_s(preview_s)
    ]


def validate_kwargs(
    *,
    control: str,
    objective: str,
    alpha: float,
    soc_init: float,
    dt: float,
    inner_dt: float,
    preview_s: float,
    render_mode: str | None,
    unknown: dict[str, Any],
    render_modes: tuple[str, ...] = RENDER_MODES,
) -> int:
    """Return the number of physics sub-steps per env step; raise ``ValueError`` naming a
    bad or unknown kwarg (shared by the single and the vector env, whose ``render_modes``
    differ)."""
    if unknown:
        name = sorted(unknown)[0]
        raise unknown_name_error("HEVCycle-v0 kwarg", name, KWARGS)
    if control not in CONTROL_MODES:
        raise unknown_name_error("control mode", control, CONTROL_MODES)
    if objective not in OBJECTIVES:
        raise unknown_name_error("objective", objective, OBJECTIVES)
    if render_mode is not None and render_mode not in render_modes:
        raise unknown_name_error("render_mode", str(render_mode), render_modes)
    for name, value in (
        ("alpha", alpha),
        ("soc_init", soc_init),
        ("dt", dt),
        ("inner_dt", inner_dt),
        ("preview_s", preview_s),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise ValueError(f"{name}={value!r} must be a number")
        if not math.isfinite(float(value)):
            raise ValueError(f"{name}={value!r} must be finite")
    if alpha < 0:
        raise ValueError(f"alpha={alpha!r} is out of range; allowed [0, inf)")
    if not 0.0 <= soc_init <= 1.0:
        raise ValueError(f"soc_init={soc_init!r} is out of range; allowed [0, 1]")
    if not 0.001 <= inner_dt <= 1.0:
        raise ValueError(f"inner_dt={inner_dt!r} is out of range; allowed [0.001, 1] s")
    n_inner = dt / inner_dt
    if not (0.001 <= dt <= 60.0) or abs(n_inner - round(n_inner)) > 1e-9 * max(n_inner, 1.0):
        raise ValueError(
            f"dt={dt!r} must be in [0.001, 60] s and a whole multiple of inner_dt={inner_dt!r}"
        )
    if not 0.0 <= preview_s <= 60.0:
        raise ValueError(f"preview_s={preview_s!r} is out of range; allowed [0, 60] s")
    return int(round(n_inner))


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
        self.obs_scale = np.array(list(_BASE_SCALE) + [_PREVIEW_SCALE] * self.preview.size)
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
        """Return the (N, n_obs) float32 observations (scaled, clipped to [-10, 10])."""
        out = np.empty((self.n, self.obs_scale.size), dtype=np.float32)
        _observe_rows(
            self.tables, self.cycle_tables, self.S, self.preview, self.obs_scale, self.dt_s,
            float(self.vehicle.engine.max_speed_rad_s), WINDING_LIMIT_C, MAGNET_LIMIT_C, out,
        )
        return out

    def reward_matrix(
        self, objective: str, alpha: float, terminated: np.ndarray
    ) -> tuple[tuple[str, ...], np.ndarray]:
        """Return (the term names, the (N, n_terms) reward terms of the step just taken) and
        book them (:func:`hev_gym.kernels.cycle.reward_rows`)."""
        thesis = objective == "thesis"
        names = kc.THESIS_TERMS if thesis else kc.CHARGE_SUSTAINING_TERMS
        corrected = objective == "soc_corrected"
        out = np.empty((self.n, len(names)))
        total_m, worst = self._failure_scale(float(alpha))
        _reward_rows(
            self.cycle_tables, self.S, self.E, thesis, float(alpha), _flags(terminated, self.n),
            self.dt_s, self.soc_init, float(self.pack_energy_J), float(worst), float(total_m),
            TRACKING_WEIGHT_S_S_M2 if thesis else TRACKING_WEIGHT_G_S_M2,
            1.0 / SOC_CORRECTION_EFFICIENCY if corrected else CHARGE_SUSTAINING_S,
            0.0 if corrected else SOC_TERMINAL_WEIGHT, GASOLINE_LHV_J_KG, out,
        )
        return names, out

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


class HEVCycleEnv(gym.Env):
    """## Description

    A drive cycle (WLTC, NEDC, UDDS, HWFET, FTP-75 or any speed trace) driven by the
    thesis's parallel HEV (Part I) on a 1-D longitudinal chassis: me·dv/dt = F_axle −
    rolling resistance (9) − drag (96) − friction brakes, with the effective mass of (90)
    in the engaged gear. A feed-forward + PI follower (``hev_gym.sim.cycle_driver``) presses
    the pedal to follow the trace; the agent replaces the power-split device
    (``control="split"``), the pedal (``"driver"``) or both (``"full"``). Each env step
    lasts ``dt`` seconds; inside it the pedal, gearbox, powertrain and chassis run at
    ``inner_dt``. The physics is :class:`CycleBatch` with one car; the vector env
    (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) is the same batch
    with N cars and gives the same trajectories.

    ## Action Space

    | control | action | meaning |
    |---|---|---|
    | `split` | `[u]` | torque split (23), u ∈ [-1, 1]; u < 0: the engine charges the battery; the follower drives |
    | `driver` | `[pedal]` | > 0 throttle k, < 0 brake kb, held over the step; A-ECMS splits |
    | `full` | `[pedal, u]` | both |

    Values outside [-1, 1] are clipped; NaN/inf or a wrongly shaped action raises
    ``ValueError`` (the state is untouched).

    ## Observation Space

    ``Box(-10, 10, (16 + n_preview,), float32)``; ``env.unwrapped.obs_names`` names them:

    | name | unit / scale |
    |---|---|
    | speed_m_s, target_speed_m_s | m/s ÷ 50 |
    | accel_m_s2 (last sub-step), target_accel_m_s2 (trace over the next step) | m/s² ÷ 5 |
    | speed_error_m_s (target − speed) | m/s ÷ 5 |
    | soc, soc_error (SOC − SOCref) | - |
    | throttle_pedal, brake_pedal (last applied) | - |
    | gear | gear ÷ 6 |
    | engine_speed_frac | ωt ÷ 6000 rpm |
    | thermal_max_kNm, electric_max_kNm (Ct,Max, Ce,Max now, at the axle) | kN·m |
    | winding_frac, magnet_frac | Tw ÷ 500 °C, TPM ÷ 200 °C |
    | cycle_progress | t ÷ T |
    | follower_pedal (the follower's pedal for the coming step, > 0 throttle, < 0 brake: the throttle A-ECMS splits) | - |
    | target_speed_m_s_in_Xs (preview, ``round(preview_s)`` points up to ``preview_s``) | m/s ÷ 50 |

    ## Rewards

    ``objective="charge_sustaining"`` (default), in grams of fuel: r = −(fuel burnt +
    2.5·electrochemical energy/LHV) − 1 g·s/m²·∫(v − v*)² dt, plus at the end
    −10·|SOC_end − SOC_init|·E_pack/LHV. ``objective="soc_corrected"``, in grams: r =
    −(fuel burnt + electrochemical energy/(η·LHV)) − 1 g·s/m²·∫(v − v*)² dt with η =
    :data:`SOC_CORRECTION_EFFICIENCY` (0.26) and no terminal term, so without the tracking
    term the return is minus the SOC-corrected fuel in grams, the quantity ``compare`` ranks
    cycles by (a dense reward whose every step is priced as the score is).
    ``objective="thesis"``, in seconds: r = −(Δt +
    αFO·sFO·(√E(t+Δt) − √E(t))) − 0.1 s·s/m²·∫(v − v*)² dt, so without the tracking term
    the return is −FO of (120). ``fuel_empty`` adds a failure term. The reward always
    equals ``sum(info["reward_terms"].values())`` (every key is present every step).

    ## Episode End

    ``terminated`` when the cycle's last sample is reached (or on ``fuel_empty``,
    ``info["failure"]``); never ``truncated`` (the cycle is finite). At the end
    ``info["energy_audit"]`` holds fuel + electrochemical = kinetic change + named
    losses (powertrain, friction brakes, rolling, drag, driveline coupling) and its
    ``relative_error`` (< 0.2 %).

    ## Info

    Every step: ``t_s``, ``distance_m``, ``speed_kmh``, ``target_speed_kmh``,
    ``speed_error_kmh``, ``speed_rmse_kmh`` (so far), ``accel_m_s2``, ``gear``, ``soc``,
    ``fuel_g``, ``Et_J``, ``Ee_J``, ``FO``, ``ice_torque_Nm``, ``ice_rpm``,
    ``etm_torque_Nm``, ``etm_rpm``, ``brake_torque_Nm``, ``regen_J``, ``winding_C``,
    ``magnet_C``, ``esp_active`` (always False), ``x_m`` (= distance), ``y_m`` (0),
    ``throttle_pedal``, ``brake_pedal``, ``split``, ``equivalence_factor``, ``failure``,
    ``reward_terms``.

    ## Arguments

    | kwarg | default | |
    |---|---|---|
    | `vehicle` | `"thesis_neutral"` | bundled name, TOML path or VehicleDesign |
    | `cycle` | `"WLTC"` | name (WLTC, WLTC3a, NEDC, UDDS, HWFET, FTP75), CSV path (time_s, speed_kmh), (t [s], v [m/s]) arrays or a DriveCycle |
    | `control` | `"split"` | `split`, `driver`, `full` |
    | `objective` | `"charge_sustaining"` | `charge_sustaining`, `soc_corrected`, `thesis` |
    | `alpha` | `1.0` | αFO of (120) |
    | `soc_init` | `0.6` | |
    | `dt` | `1.0` | s, env step |
    | `inner_dt` | `0.1` | s, pedal/gearbox/powertrain/chassis step |
    | `preview_s` | `10.0` | s of trace ahead in the observation (0: none) |
    | `render_mode` | `None` | `rgb_array` (the speed trace with the car on it), `human` (the same in a window) |

    Unknown kwargs raise ``ValueError`` with the nearest valid name. Without a usable
    display, ``human`` draws its frames offscreen and warns once (never ends the process).

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 1}
    env_id = "HEVCycle-v0"
    soc_floor = -1.0
    """No SOC floor on a cycle (the charge-sustaining terminal term prices the SOC)."""

    def __init__(
        self,
        vehicle: str | VehicleDesign = "thesis_neutral",
        cycle: Any = "WLTC",
        control: str = "split",
        objective: str = "charge_sustaining",
        alpha: float = 1.0,
        soc_init: float = 0.6,
        dt: float = 1.0,
        inner_dt: float = 0.1,
        preview_s: float = 10.0,
        render_mode: str | None = None,
        **unknown: Any,
    ) -> None:
        self._init_kwargs = dict(
            vehicle=vehicle,
            cycle=cycle,
            control=control,
            objective=objective,
            alpha=alpha,
            soc_init=soc_init,
            dt=dt,
            inner_dt=inner_dt,
            preview_s=preview_s,
            render_mode=render_mode,
            **unknown,
        )
        validate_kwargs(
            control=control,
            objective=objective,
            alpha=alpha,
            soc_init=soc_init,
            dt=dt,
            inner_dt=inner_dt,
            preview_s=preview_s,
            render_mode=render_mode,
            unknown=unknown,
        )
        self.design = load_vehicle(vehicle, **{"battery.soc_init": float(soc_init)})
        self.vehicle = self.design.build()
        self.cycle = load_cycle(cycle)
        self.control = control
        self.objective = objective
        self.alpha = float(alpha)
        self.soc_init = float(soc_init)
        self.decision_dt = float(dt)
        self.inner_dt = float(inner_dt)
        self.preview_s = float(preview_s)
        self.render_mode = render_mode
        self.batch = CycleBatch(
            self.vehicle,
            self.cycle,
            1,
            self.decision_dt,
            self.inner_dt,
            self.soc_init,
            self.preview_s,
        )
        self.obs_names = obs_names_for(self.preview_s)
        n_act = {"split": 1, "driver": 1, "full": 2}[control]
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(-10.0, 10.0, (len(self.obs_names),), dtype=np.float32)
        self.done = False
        self._has_reset = False
        self._window = None

    @property
    def dt(self) -> float:
        """Return the env step [s] (``n_inner × inner_dt``)."""
        return self.batch.n_inner * self.inner_dt

    # -- gym API -----------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.batch.reset(np.ones(1, dtype=bool))
        self.done = False
        self._has_reset = True
        if self.render_mode == "human":
            self.render()
        return self.batch.observe()[0], self._info({}, terminated=False)

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        if self.done:
            raise ResetNeeded(STEP_AFTER_END)
        pedal, split = split_action(
            self.control, check_action(action, self.action_space.shape, self.control)[None, :]
        )
        b = self.batch
        b.step(pedal, split)
        row = b.S[0]
        terminated = bool(row[kc.S_T] >= b.duration_s - 1e-9 or row[kc.S_FAILED] != 0.0)
        names, m = b.reward_matrix(self.objective, self.alpha, np.array([terminated]))
        terms = dict(zip(names, m[0].tolist(), strict=True))
        reward = float(sum(terms.values()))
        self.done = terminated
        if self.render_mode == "human":
            self.render()
        return b.observe()[0], reward, terminated, False, self._info(terms, terminated)

    # -- rendering ----------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """Return the ``rgb_array`` frame (the speed trace with the car on it); show it in
        ``human`` mode (returns None); None without a render mode."""
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import cycle_frame, present

        return present(self, cycle_frame(self.batch, 0))

    def close(self) -> None:
        """Close the window if one is open."""
        from hev_gym.envs.render import close_renderers

        close_renderers(self)

    def _info(self, terms: dict[str, float], terminated: bool) -> dict[str, Any]:
        b = self.batch
        info: dict[str, Any] = b.info_row(0)
        info["failure"] = "fuel_empty" if bool(b.state["failed"][0]) else None
        info["reward_terms"] = dict(terms)
        if terminated:
            info["energy_audit"] = {k: float(v[0]) for k, v in b.audit().items()}
        return info

    # -- baselines' hooks ----------------------------------------------------------------
    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22) for the coming env step.

        The throttle is the given one, or the follower's for the coming step. s is the
        env's equivalence factor, adapted by (24) every Δt of simulated time.
        """
        k = None if throttle_pedal is None else np.array([float(throttle_pedal)])
        return float(self.batch.aecms_split(k)[0])

    @property
    def kwargs(self) -> dict[str, Any]:
        """Return a copy of the constructor's keyword arguments (to build the same env)."""
        return dict(self._init_kwargs)

    @property
    def t_s(self) -> float:
        """Return the cycle's clock [s] at the start of the coming env step."""
        return float(self.batch.state["t_s"][0])

    def driver_pedal(self) -> float:
        """Return the follower's pedal (> 0 throttle, < 0 brake) for the coming env step."""
        return float(self.batch.driver_pedal()[0])

    def split_inputs(self) -> dict[str, Any]:
        """Return what a power-split controller reads for the coming env step.

        The keyword arguments of :func:`hev_gym.sim.powertrain.aecms_split` (less ``s``): the
        engaged gear, the wheel speed the powertrain is read at, the follower's throttle
        for the coming step (0 when it brakes), the SOC and the sub-step length — the same
        inputs :meth:`aecms_split` uses.
        """
        b = self.batch
        return {
            "gear": int(b.state["gear"][0]),
            "wheel_speed_rad_s": float(b.powertrain_wheel_speed_rad_s()[0]),
            "throttle_pedal": max(self.driver_pedal(), 0.0),
            "soc": float(b.state["soc"][0]),
            "dt_s": b.inner_dt_s,
        }

    def energy_audit(self) -> dict[str, float]:
        """Return the energy audit of the episode so far (see :meth:`CycleBatch.audit`)."""
        return {k: float(v[0]) for k, v in self.batch.audit().items()}

    def result_row(
        self, info: dict[str, Any], wall_s: float, episode_return: float
    ) -> dict[str, Any]:
        """Return the ``cycle --json`` row of SPEC §6 from the last info."""
        return cycle_result_row(self, info, wall_s)

    # -- copies ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Return the whole episode state (``copy.deepcopy``, ``pickle``): the batch's
        arrays, the episode flags and ``np_random``, so a copy continues exactly as the
        original; not the display window (a copy opens its own when it renders)."""
        return copyable_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def cycle_result_row(env: HEVCycleEnv, info: dict[str, Any], wall_s: float) -> dict[str, Any]:
    """Return the ``cycle --json`` row of SPEC §6 (``cycle``, ``speed_rmse_kmh``, no
    ``lap_time_s``) from a single cycle env and its last info."""
    b = env.batch
    e = b.energy_J
    fuel_kg = float(b.state["fuel_used_kg"][0])
    dist = float(info["distance_m"])
    soc1 = float(info["soc"])
    corrected = soc_corrected_fuel_kg(fuel_kg, env.soc_init, soc1, env.design.battery.energy_J)
    sim = float(info["t_s"])
    return {
        "policy": None,
        "vehicle": env.design.name,
        "cycle": env.cycle.name,
        "completed": bool(info["failure"] is None and sim >= env.cycle.duration_s - 1e-9),
        "failure": info["failure"],
        "distance_m": dist,
        "fuel_g": fuel_kg * 1000.0,
        "fuel_L_per_100km": fuel_L_per_100km(fuel_kg, dist),
        "Et_MJ": float(e["fuel"][0]) / 1e6,
        "Ee_MJ": float(e["electrochemical"][0]) / 1e6,
        "energy_MJ": float(e["fuel"][0] + e["electrochemical"][0]) / 1e6,
        "regen_MJ": float(e["regen"][0]) / 1e6,
        "soc_start": env.soc_init,
        "soc_end": soc1,
        "FO": float(info["FO"]),
        "alpha": env.alpha,
        "sim_s": sim,
        "wall_s": wall_s,
        "realtime_factor": sim / wall_s if wall_s > 0 else float("inf"),
        "speed_rmse_kmh": float(info["speed_rmse_kmh"]),
        "soc_corrected_fuel_L_per_100km": fuel_L_per_100km(corrected, dist),
        "wheel_positive_MJ": float(e["wheel_positive"][0]) / 1e6,
    }


# -- action handling shared with the vector env -------------------------------------------
def check_action(action: ArrayLike, shape: tuple[int, ...], control: str) -> np.ndarray:
    """Return the action as float64, clipped to [-1, 1]; raise ``ValueError`` on a wrong
    shape or NaN/inf (naming the offending value)."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != tuple(shape):
        raise ValueError(
            f"action has shape {a.shape}; {control!r} control expects shape {tuple(shape)}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(
            f"action {a.tolist()!r} contains NaN or inf; allowed values are in [-1, 1]"
        )
    return np.clip(a, -1.0, 1.0)


def split_action(control: str, a: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Return (pedal, split), each (N,) or None, from an (N, n_act) action batch."""
    if control == "split":
        return None, a[:, 0].copy()
    if control == "driver":
        return a[:, 0].copy(), None
    return a[:, 0].copy(), a[:, 1].copy()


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
