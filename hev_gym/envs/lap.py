"""HEVLap-v0: one or more laps of a track with the full thesis vehicle (SPEC §3.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hev_gym.chassis.base import WheelCommand, make_chassis
from hev_gym.checks import unknown_name_error
from hev_gym.constants import GASOLINE_LHV_J_KG, GRAVITY_M_S2, RAD_S_TO_RPM
from hev_gym.driver import PedalController, SteeringController
from hev_gym.envs.lifecycle import STEP_AFTER_END, STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.envs.observations import POWERTRAIN_OBS_NAMES
from hev_gym.kernels.driveline import (
    differential_split,
    driveline_tables,
    esp_desired_yaw_rate,
    esp_wheel_brake_torques,
)
from hev_gym.kernels.powertrain import motor_temperatures_C
from hev_gym.objective import FO_SCALE_S_PER_SQRT_J, failure_objective, lap_objective
from hev_gym.powertrain import Powertrain
from hev_gym.tracks import Track, load_track
from hev_gym.vehicle import VehicleDesign, load_vehicle

CONTROL_MODES = ("split", "driver", "full")
CHASSIS_KINDS = ("mujoco", "point")
OBJECTIVES = ("thesis", "charge_sustaining")
FAILURES = ("lane_departure", "rack_limit", "etm_overtemp", "too_slow", "instability", "fuel_empty")

LANE_DEPARTURE_M = 1.0
"""Part II §3.5: the lap fails when the car is more than 1 m off its trajectory."""
TOO_SLOW_KMH = 10.0
"""Part II §3.5: below 10 km/h the tyre model is invalid (once the car has passed 20 km/h)."""
ARMED_KMH = 20.0
WINDING_LIMIT_C = 500.0
MAGNET_LIMIT_C = 200.0
LOOK_AHEAD_M = (10.0, 30.0, 60.0)
FF_FRAC = 0.5
"""Curvature feed-forward of (10) is read this fraction of the look-ahead distance ahead."""
DRIVER_GRIP_MARGIN = 0.6
"""Share of the tyres' friction µ·g the driver uses in corners (a margin for combined slip)."""
CHARGE_SUSTAINING_S = 2.5
"""Equivalence factor of the ``charge_sustaining`` objective (fuel-equivalent of battery energy)."""

OBS_NAMES = (
    "speed_m_s",
    "accel_m_s2",
    *POWERTRAIN_OBS_NAMES,
    "curvature_10m",
    "curvature_30m",
    "curvature_60m",
    "roadside_frac",
    "lateral_error_m",
    "lap_progress",
)
_OBS_SCALE = np.array(
    [1 / 50, 1 / 10, 1, 1, 1, 1, 1 / 6, 1, 1, 1, 1, 1, 10, 10, 10, 1 / 300, 1, 1], dtype=np.float64
)


@dataclass
class _StepRecord:
    """What one inner step produced (for info and plots)."""

    throttle: float = 0.0
    brake: float = 0.0
    split: float = 0.0
    flows: Any = None
    winding_C: float = 27.0
    magnet_C: float = 27.0
    esp_active: bool = False
    rack_demand_m: float = 0.0


class HEVLapEnv(gym.Env):
    """## Description

    A lap (or ``laps`` laps) of a track with the thesis's parallel HEV (Part I) driven by
    the thesis's virtual driver (§4). The agent replaces the power-split device
    (``control="split"``), the driver's pedal (``"driver"``) or both (``"full"``).
    Steering is always the thesis steering law (10). Each step lasts ``decision_dt``
    seconds; inside it the driver, the powertrain and the chassis run at ``inner_dt``.

    ## Action Space

    | control | action | meaning |
    |---|---|---|
    | `split` | `[u]` | torque split (23), u ∈ [-1, 1]; u < 0: the engine charges the battery |
    | `driver` | `[pedal]` | > 0 throttle k, < 0 brake kb (A-ECMS splits) |
    | `full` | `[pedal, u]` | both |

    Values outside [-1, 1] are clipped; NaN/inf or a wrongly shaped action raises
    ``ValueError``.

    ## Observation Space

    ``Box(-10, 10, (18,), float32)``; ``env.unwrapped.obs_names`` names the entries:
    speed [m/s]/50, longitudinal acceleration [m/s²]/10, SOC, SOC − SOCref, throttle
    and brake pedals, gear/6, engine speed / max, the thermal and electric paths'
    available wheel torques [kN·m], winding and magnet temperature as fractions of their
    limits (500 °C, 200 °C), road curvature [1/m]·10 at 10, 30 and 60 m ahead, the
    distance to the roadside straight ahead Lrs/300 m, the lateral error [m] and the lap
    progress. Nothing beyond the road ahead (which a driver sees) is observed.

    ## Rewards

    ``objective="thesis"``: r = −(Δt + αFO·sFO·(√E(t+Δt) − √E(t))), E = Et + Ee ≥ 0, so
    the undiscounted return of a finished lap is −FO of (120) exactly. A failed lap adds
    a terminal term that makes the return −FO_fail (worse than any finisher, growing as
    the distance covered shrinks; Part II §3.5). ``objective="charge_sustaining"``:
    r = −(fuel + 2.5·battery electrochemical energy / LHV) per step in grams, plus a
    terminal penalty on the SOC deviation. The reward always equals the sum of
    ``info["reward_terms"]``.

    ## Episode End

    ``terminated`` when the laps are done or on failure (``info["failure"]`` in
    lane_departure, rack_limit, etm_overtemp, too_slow, instability, fuel_empty);
    ``truncated`` at ``max_time_s``; an unfinished lap is scored like a failed one (the
    failure term of the reward), so standing still never beats finishing.

    ## Info

    Every step (SPEC §3.1): ``t_s``, ``distance_m``, ``speed_kmh``, ``gear``, ``soc``,
    ``fuel_g``, ``Et_J``, ``Ee_J``, ``FO``, ``ice_torque_Nm``, ``ice_rpm``,
    ``etm_torque_Nm``, ``etm_rpm``, ``brake_torque_Nm``, ``regen_J``, ``winding_C``,
    ``magnet_C``, ``esp_active``, ``failure`` (None or its name), ``reward_terms``; also
    the car's position ``x_m``, ``y_m`` [m], ``accel_m_s2``, and the step's
    ``throttle_pedal``, ``brake_pedal`` and ``split``. On the step that finishes the laps,
    ``lap_time_s`` [s]. ``docs/envs.md`` lists each key with its type.

    ## Arguments

    | kwarg | default | |
    |---|---|---|
    | `vehicle` | `"thesis_neutral"` | bundled name, TOML path or VehicleDesign |
    | `track` | `"reference"` | bundled name, JSON path, `random:SEED` or a Track |
    | `control` | `"split"` | `split`, `driver`, `full` |
    | `chassis` | `"mujoco"` | `mujoco`, `point` |
    | `objective` | `"thesis"` | `thesis`, `charge_sustaining` |
    | `alpha` | `1.0` | αFO of (120) |
    | `laps` | `1` | |
    | `decision_dt` | `0.1` | s |
    | `inner_dt` | `0.02` | s, driver/powertrain/chassis step |
    | `soc_init` | `0.6` | |
    | `max_time_s` | `240·laps` | truncation |
    | `render_mode` | `None` | `rgb_array`, `human` |

    ``human`` shows MuJoCo's viewer (MuJoCo chassis) or a window of the ``rgb_array``
    frame (point chassis); without a usable display it draws the frames offscreen and
    warns once (never ends the process).

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(
        self,
        vehicle: str | VehicleDesign = "thesis_neutral",
        track: str | Track = "reference",
        control: str = "split",
        chassis: str = "mujoco",
        objective: str = "thesis",
        alpha: float = 1.0,
        laps: int = 1,
        decision_dt: float = 0.1,
        inner_dt: float = 0.02,
        soc_init: float = 0.6,
        max_time_s: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        self._init_kwargs = dict(
            vehicle=vehicle, track=track, control=control, chassis=chassis, objective=objective,
            alpha=alpha, laps=laps, decision_dt=decision_dt, inner_dt=inner_dt, soc_init=soc_init,
            max_time_s=max_time_s, render_mode=render_mode,
        )
        if control not in CONTROL_MODES:
            raise unknown_name_error("control mode", control, CONTROL_MODES)
        if chassis not in CHASSIS_KINDS:
            raise unknown_name_error("chassis", chassis, CHASSIS_KINDS)
        if objective not in OBJECTIVES:
            raise unknown_name_error("objective", objective, OBJECTIVES)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise unknown_name_error("render_mode", render_mode, self.metadata["render_modes"])
        if not (isinstance(laps, (int, np.integer)) and 1 <= laps <= 100):
            raise ValueError(f"laps={laps!r} must be a whole number in [1, 100]")
        if not (isinstance(alpha, (int, float)) and math.isfinite(alpha) and alpha >= 0):
            raise ValueError(f"alpha={alpha!r} must be a finite number >= 0")
        if not (0.001 <= inner_dt <= 0.1):
            raise ValueError(f"inner_dt={inner_dt!r} is out of range; allowed [0.001, 0.1] s")
        n_inner = decision_dt / inner_dt
        if not (0.001 <= decision_dt <= 10.0) or abs(n_inner - round(n_inner)) > 1e-9:
            raise ValueError(
                f"decision_dt={decision_dt!r} must be in [0.001, 10] s and a multiple of inner_dt={inner_dt}"
            )
        if not (0.0 <= soc_init <= 1.0):
            raise ValueError(f"soc_init={soc_init!r} is out of range; allowed [0, 1]")
        self.design = load_vehicle(vehicle, **{"battery.soc_init": float(soc_init)})
        self.vehicle = self.design.build()
        self.track = load_track(track)
        self.control = control
        self.chassis_kind = chassis
        self.objective = objective
        self.alpha = float(alpha)
        self.laps = int(laps)
        self.decision_dt = float(decision_dt)
        self.inner_dt = float(inner_dt)
        self.n_inner = int(round(n_inner))
        self.soc_init = float(soc_init)
        self.max_time_s = float(max_time_s) if max_time_s is not None else 240.0 * self.laps
        self.render_mode = render_mode
        self.obs_names = list(OBS_NAMES)

        n_act = {"split": 1, "driver": 1, "full": 2}[control]
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(-10.0, 10.0, (len(OBS_NAMES),), dtype=np.float32)

        d = self.design
        self.chassis = make_chassis(chassis, self.vehicle)
        tyre_grip = self.vehicle.tire.design.road_friction * self.vehicle.mass_kg * GRAVITY_M_S2
        front, rear = self.vehicle.brakes.torques_Nm(1.0)
        brake_system = (2.0 * float(front) + float(rear)) / self.vehicle.wheel_radius_m
        self.pedal = PedalController(
            d.driver, self.vehicle.mass_kg, brake_system,
            lateral_grip_m_s2=DRIVER_GRIP_MARGIN * self.vehicle.tire.design.road_friction * GRAVITY_M_S2,
            grip_force_N=DRIVER_GRIP_MARGIN * tyre_grip,
        )
        self.steering = SteeringController(
            d.chassis.wheelbase_m, d.chassis.steering_ratio_rad_per_m, d.chassis.rack_limit_m
        )
        self.powertrain = Powertrain(self.vehicle, soc_init=self.soc_init)
        self._pt_tables = self.powertrain.tables
        self._driveline = driveline_tables(self.vehicle)
        self._fuel_capacity_kg = float(self.vehicle.fuel_tank.initial_mass_kg)
        self.total_distance_m = self.laps * self.track.length_m
        self.energy_cap_J = (
            self.vehicle.fuel_tank.initial_mass_kg * GASOLINE_LHV_J_KG + d.battery.energy_J
        )
        self._renderer = None
        self._camera = None
        self._viewer = None
        self._window = None
        self._trace: list[tuple[float, float]] = []
        self._has_reset = False

    # -- gym API -----------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        x, y = self.track.position(0.0)
        heading = float(self.track.heading_rad(0.0))
        self.state = self.chassis.reset(float(x), float(y), heading, 0.0)
        self.powertrain.reset(self.soc_init)
        self.pedal.reset()
        self.steering.reset()
        self.s_m = 0.0
        self.t_s = 0.0
        self.armed = False
        self.failure: str | None = None
        self.fo = 0.0
        self.energy_prev_J = 0.0
        self.regen_J = 0.0
        self.done = False
        self.record = _StepRecord()
        self.last_accel = 0.0
        self._cs_prev = (0.0, 0.0)
        self._trace = [(float(x), float(y))]
        self._geometry()
        self._has_reset = True
        return self._obs(), self._info({})

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        if self.done:
            raise ResetNeeded(STEP_AFTER_END)
        a = self._check_action(action)
        pedal_cmd = split_cmd = None
        if self.control == "split":
            split_cmd = float(a[0])
        elif self.control == "driver":
            pedal_cmd = float(a[0])
        else:
            pedal_cmd, split_cmd = float(a[0]), float(a[1])

        if split_cmd is None:  # driver mode: A-ECMS splits, once per decision step
            split_cmd = self.aecms_split(max(pedal_cmd, 0.0))
        t0 = self.t_s
        e0 = self._energy_J()
        terms: dict[str, float] = {}
        for _ in range(self.n_inner):
            self._inner_step(pedal_cmd, split_cmd)
            if self.failure or self._laps_done() or self.t_s >= self.max_time_s - 1e-9:
                break
        dt = self.t_s - t0
        e1 = self._energy_J()
        terminated = bool(self.failure) or self._laps_done()
        truncated = (not terminated) and self.t_s >= self.max_time_s - 1e-9
        if self.objective == "thesis":
            terms["time"] = -dt
            terms["energy"] = -self.alpha * FO_SCALE_S_PER_SQRT_J * (
                math.sqrt(max(e1, 0.0)) - math.sqrt(max(e0, 0.0))
            )
            self.fo += -(terms["time"] + terms["energy"])
            # a lap cut by the time limit has not finished either: it scores like a failure
            if self.failure or truncated:
                fo_fail = failure_objective(
                    self.distance_m, self.total_distance_m, self.max_time_s, self.alpha, self.energy_cap_J
                )
                terms["failure"] = -(fo_fail - self.fo)
                self.fo = fo_fail
        else:
            fl = self.powertrain.state.energy_J
            fuel_g = (fl["fuel"] - self._cs_prev[0]) / GASOLINE_LHV_J_KG * 1000.0
            elec_g = CHARGE_SUSTAINING_S * (fl["electrochemical"] - self._cs_prev[1]) / GASOLINE_LHV_J_KG * 1000.0
            self._cs_prev = (fl["fuel"], fl["electrochemical"])
            terms["fuel"] = -fuel_g
            terms["electric_equivalent"] = -elec_g
            if terminated or truncated:
                dsoc = self.powertrain.state.soc - self.soc_init
                terms["soc_terminal"] = -10.0 * abs(dsoc) * self.design.battery.energy_J / GASOLINE_LHV_J_KG * 1000.0
                if self.failure or truncated:
                    terms["failure"] = -1000.0 * (1.0 - self.distance_m / self.total_distance_m)
            self.fo = lap_objective(self.t_s, e1, self.alpha)
        reward = float(sum(terms.values()))
        self.done = terminated or truncated
        info = self._info(terms)
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, terminated, truncated, info

    # -- one inner step ------------------------------------------------------------------
    def _inner_step(self, pedal_cmd: float | None, split_cmd: float | None) -> None:
        dt = self.inner_dt
        st = self.state
        v = max(st.vx_m_s, 0.0)
        geo = self.geo
        # pedal: the thesis driver (11)-(16) or the agent
        if pedal_cmd is None:
            k, kb = self.pedal.pedals(v, geo["roadside_m"], geo["turn_radius_m"], dt)
        else:
            k, kb = (pedal_cmd, 0.0) if pedal_cmd >= 0 else (0.0, -pedal_cmd)
        # steering (10)
        rack = self.steering.rack_m(geo["lateral_m"], geo["heading_error_rad"], geo["curvature_m"], dt)
        wheels = st.wheel_speed_rad_s
        rear_l, rear_r = float(wheels[2]), float(wheels[3])
        w_wheel = max(0.5 * (rear_l + rear_r), 0.0)
        gear = self.powertrain.select_gear(w_wheel, k, kb, dt)
        u = split_cmd
        f = self._powertrain_step(w_wheel, k, kb, u, dt, gear)
        # differential (91)-(93) on the rear axle, ESP on single wheels (32)(33)
        left, right = differential_split(self._driveline, float(f.axle_torque_Nm), rack, rear_l, rear_r)
        front_pw = float(f.front_brake_per_wheel_Nm)
        rear_pw = float(f.rear_brake_per_wheel_Nm)
        chassis = self.design.chassis
        want = esp_desired_yaw_rate(
            self._driveline, float(st.vx_m_s), float(st.steer_angle_rad[0]),
            float(chassis.wheelbase_m), float(chassis.track_front_m),
        )
        e_fl, e_fr, e_rl, e_rr, active = esp_wheel_brake_torques(
            self._driveline, want, float(st.yaw_rate_rad_s), float(st.vx_m_s)
        )
        drive = [0.0, 0.0, left, right]
        brake = [front_pw + e_fl, front_pw + e_fr, rear_pw + e_rl, rear_pw + e_rr]
        v_prev = st.vx_m_s
        self.state = self.chassis.step(WheelCommand(drive, brake, rack), dt)
        self.t_s += dt
        self.last_accel = (self.state.vx_m_s - v_prev) / dt
        self.regen_J += float(f.regen_axle_Nm) * w_wheel * dt
        tw, tpm = motor_temperatures_C(self._pt_tables, f.motor_torque_Nm, f.shaft_speed_rad_s)
        self.record = _StepRecord(k, kb, u, f, tw, tpm, active, rack)
        self._trace.append((self.state.x_m, self.state.y_m))
        self._geometry()
        self._check_failure(rack)

    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22)-(24) for the coming decision step.

        The throttle is the given one, or the driver's last. The equivalence factor s is
        the powertrain's, adapted every Δt by (24).
        """
        k = self.record.throttle if throttle_pedal is None else float(throttle_pedal)
        rear = self.state.wheel_speed_rad_s[2:]
        w_wheel = float(max(0.5 * (rear[0] + rear[1]), 0.0))
        return self.powertrain.aecms(w_wheel, k, self.decision_dt)

    def _powertrain_step(self, w_wheel, k, kb, u, dt, gear):
        pt = self.powertrain
        f = pt.solve(gear, w_wheel, k, kb, u, dt)
        pt.account(f, w_wheel, dt)
        return f

    def _check_failure(self, rack_demand: float) -> None:
        st = self.state
        speed_kmh = st.speed_m_s * 3.6
        if speed_kmh > ARMED_KMH:
            self.armed = True
        health = self.chassis.health()
        if health is not None:
            self.failure = "instability"
        elif abs(self.geo["lateral_m"]) > LANE_DEPARTURE_M:
            self.failure = "lane_departure"
        elif abs(rack_demand) > self.design.chassis.rack_limit_m:
            self.failure = "rack_limit"
        elif self.record.winding_C > WINDING_LIMIT_C or self.record.magnet_C > MAGNET_LIMIT_C:
            self.failure = "etm_overtemp"
        elif self.armed and speed_kmh < TOO_SLOW_KMH and not self._laps_done():
            self.failure = "too_slow"
        elif self.powertrain.state.fuel_used_kg >= self._fuel_capacity_kg:  # FuelTank.is_empty
            self.failure = "fuel_empty"

    # -- geometry, observation, info --------------------------------------------------
    def _geometry(self) -> None:
        st = self.state
        tr = self.track
        x, y, yaw = st.x_m, st.y_m, st.yaw_rad
        # the scalar track queries equal project / look_ahead / ... bit for bit (test_tracks.py)
        s_m, lateral_m, _ = tr.project_scalar(x, y, self.s_m)
        self.s_m = s_m
        v = max(st.speed_m_s, 0.0)
        look = self.steering.look_ahead_m(v)
        heading_err = _wrap(tr.heading_rad_scalar(s_m + look) - yaw)
        horizon = max(30.0, 2.5 * self.pedal.stopping_distance_m(v) + 20.0)
        self.geo = {
            "lateral_m": lateral_m,
            "heading_error_rad": heading_err,
            "curvature_m": tr.curvature_per_m_scalar(s_m + FF_FRAC * look),
            "turn_radius_m": tr.turn_radius_ahead_scalar(s_m, horizon),
            "roadside_m": tr.roadside_distance_scalar(x, y, yaw, s_m),
        }

    @property
    def distance_m(self) -> float:
        """Return the distance covered along the centreline [m] (≥ 0)."""
        return max(self.s_m, 0.0)

    def _laps_done(self) -> bool:
        return self.s_m >= self.total_distance_m

    def _energy_J(self) -> float:
        e = self.powertrain.state.energy_J
        return e["fuel"] + e["electrochemical"]

    def _obs(self) -> np.ndarray:
        st = self.state
        r = self.record
        f = r.flows
        pt = self.powertrain.state
        eng = self.vehicle.engine
        tr = self.track
        curv = [tr.curvature_per_m_scalar(self.s_m + d) for d in LOOK_AHEAD_M]
        w_t = float(f.engine_speed_rad_s) if f is not None else 0.0
        raw = np.array(
            [
                st.speed_m_s,
                self.last_accel,
                pt.soc,
                pt.soc - self.design.psd.soc_ref,
                r.throttle,
                r.brake,
                pt.gear,
                w_t / eng.max_speed_rad_s,
                float(f.thermal_max_Nm) / 1000.0 if f is not None else 0.0,
                float(f.electric_max_Nm) / 1000.0 if f is not None else 0.0,
                r.winding_C / WINDING_LIMIT_C,
                r.magnet_C / MAGNET_LIMIT_C,
                *curv,
                self.geo["roadside_m"],
                self.geo["lateral_m"],
                self.distance_m / self.total_distance_m,
            ]
        )
        return np.clip(raw * _OBS_SCALE, -10.0, 10.0).astype(np.float32)

    def _info(self, terms: dict[str, float]) -> dict[str, Any]:
        st = self.state
        f = self.record.flows
        e = self.powertrain.state.energy_J
        pt = self.powertrain.state
        brake = 0.0
        if f is not None:
            brake = 2.0 * (float(f.front_brake_per_wheel_Nm) + float(f.rear_brake_per_wheel_Nm))
        info = {
            "t_s": self.t_s,
            "distance_m": self.distance_m,
            "speed_kmh": st.speed_m_s * 3.6,
            "gear": int(pt.gear),
            "soc": pt.soc,
            "fuel_g": pt.fuel_used_kg * 1000.0,
            "Et_J": e["fuel"],
            "Ee_J": e["electrochemical"],
            "FO": self.fo,
            "ice_torque_Nm": float(f.engine_torque_Nm) if f is not None else 0.0,
            "ice_rpm": float(f.engine_speed_rad_s) * RAD_S_TO_RPM if f is not None else 0.0,
            "etm_torque_Nm": float(f.motor_torque_Nm) if f is not None else 0.0,
            "etm_rpm": float(f.shaft_speed_rad_s) * RAD_S_TO_RPM if f is not None else 0.0,
            "brake_torque_Nm": brake,
            "regen_J": self.regen_J,
            "winding_C": self.record.winding_C,
            "magnet_C": self.record.magnet_C,
            "esp_active": self.record.esp_active,
            "failure": self.failure,
            "reward_terms": dict(terms),
            "x_m": st.x_m,
            "y_m": st.y_m,
            "throttle_pedal": self.record.throttle,
            "brake_pedal": float(self.record.brake),
            "split": self.record.split,
            "accel_m_s2": self.last_accel,
        }
        if self._laps_done():
            info["lap_time_s"] = self.t_s
        return info

    def _check_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action has shape {a.shape}; {self.control!r} control expects shape {self.action_space.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action {a.tolist()!r} contains NaN or inf; allowed values are in [-1, 1]")
        return np.clip(a, -1.0, 1.0)

    # -- rendering ----------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import render_frame

        frame = render_frame(self)
        if self.render_mode == "human":
            from hev_gym.envs.render import show_human

            show_human(self, frame)
            return None
        return frame

    def close(self) -> None:
        from hev_gym.envs.render import close_renderers

        close_renderers(self)

    # -- copies ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Return the whole episode state (``copy.deepcopy``, ``pickle``): the chassis with its
        MuJoCo model and data, the powertrain, the driver, the accounting and ``np_random``,
        so a copy continues exactly as the original; not the renderer or viewer (a copy
        opens its own when it renders)."""
        return copyable_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi
