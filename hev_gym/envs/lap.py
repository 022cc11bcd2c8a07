"""HEVLap-v0: one or more laps of a track with the full thesis vehicle (SPEC §3.1)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hev_gym.components.driver import PedalController, SteeringController
from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.core.checks import unknown_name_error
from hev_gym.core.constants import GASOLINE_LHV_J_KG, GRAVITY_M_S2, RAD_S_TO_RPM
from hev_gym.envs.lifecycle import STEP_AFTER_END, STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.envs.observations import POWERTRAIN_OBS_NAMES
from hev_gym.envs.render import CAMERAS as RENDER_CAMERAS
from hev_gym.envs.render import check_render_size
from hev_gym.kernels import lap as kl
from hev_gym.kernels.driveline import driveline_tables
from hev_gym.kernels.driver import DriverTables, join_driver_tables
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.objective import FO_SCALE_S_PER_SQRT_J, failure_objective, lap_objective
from hev_gym.kernels.powertrain import (
    F_ENGINE_SPEED,
    F_ENGINE_TORQUE,
    F_FRONT_BRAKE,
    F_MOTOR_TORQUE,
    F_REAR_BRAKE,
    F_SHAFT_SPEED,
    N_FLOWS,
    P_E_EC,
    P_E_FUEL,
    P_E_LOSS_ICE,
    P_E_WHEEL,
    P_FUEL_USED,
    P_GEAR,
    P_SOC,
)
from hev_gym.sim.chassis.base import make_chassis
from hev_gym.sim.powertrain import LOSS_NAMES, FlowRow, Powertrain
from hev_gym.sim.tracks import Track, load_track

CONTROL_MODES = ("split", "driver", "full")
CHASSIS_KINDS = ("mujoco", "point")
OBJECTIVES = ("endurance", "thesis", "charge_sustaining")
FAILURES = kl.FAILURES

LANE_DEPARTURE_M = 1.0
"""Part II §3.5: the lap fails when the car is more than 1 m off its trajectory."""
TOO_SLOW_KMH = 10.0
"""Part II §3.5: below 10 km/h the tyre model is invalid (once the car has passed 20 km/h)."""
ARMED_KMH = 20.0
WINDING_LIMIT_C = 500.0
MAGNET_LIMIT_C = 200.0
LOOK_AHEAD_M = (10.0, 30.0, 60.0)
ROADSIDE_MAX_M = 300.0
"""Lrs is measured up to this distance [m] (farther roadsides read as this)."""
FF_FRAC = 0.5
"""Curvature feed-forward of (10) is read this fraction of the look-ahead distance ahead."""
DRIVER_GRIP_MARGIN = 0.6
"""Share of the tyres' friction µ·g the driver plans with, in corners (agrip of (15)) and in
braking (Flong,MAX of (12)): the margin for combined slip and load transfer."""
CHARGE_SUSTAINING_S = 2.5
"""Equivalence factor of the ``endurance`` and ``charge_sustaining`` objectives: the fuel
energy that buys one joule of electrochemical energy (the engine's ~36 % best efficiency
through the motor and the pack and back, ≈ 1/0.4)."""

ENDURANCE_STINT_KM = 20.0
"""Length of the endurance task's stint [km]: ``laps`` defaults to the whole number of laps
closest to it (10 on a 2-km track), so that the SOC window binds alike on every track."""
ENDURANCE_PACE_KMH = 50.0
"""The stint's pace cap [km/h]: a fuel-saving pace at which the straights need a few kW,
deep in the engine's low-load region where its efficiency is poor, so how the demand is met
(load-point shifting, electric driving, regeneration) is the decision, not Fig. 18's
saturation."""
ENDURANCE_KMAX = 0.7
"""The stint's largest throttle kmax: the thesis's eco driver's (T16), below the full
scale at which Fig. 18 saturates both paths whatever the split."""
ENDURANCE_PSD_KP = 2.0
"""(24)'s SOC gain kP,psd for the stint, whose A-ECMS pulls toward a SOC reference that
falls with the distance covered (:meth:`HEVLapEnv.aecms_soc_ref`). (24) integrates the SOC
error every Δt; the default 20 (sized to pull one 50-s lap back within the lap) winds s up
over a stint. Tuned on the task (0.2–5 on the reference track and random:1001–1003,
thesis_neutral): 2.0."""
ENDURANCE_SOC_TARGET_MARGIN = 0.01
"""The stint's A-ECMS aims to end this far above the SOC floor [-]."""
ENDURANCE_SOC_WINDOW = 0.05
"""The stint fails (``soc_floor``) when the SOC falls this far below its initial value."""
ENDURANCE_FAILURE_G = 2000.0
"""Fuel [g] a failed stint is charged per unit of the distance it did not cover: more than
the whole stint costs at any pace, so every finisher beats every failure."""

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

CHASSIS_LOSSES = ("friction_brakes", "rolling", "drag", "driveline_coupling")
"""The chassis losses of HEVCycle-v0's audit, also in the lap's (``loss_<name>_J``)."""
AUDIT_EXTRA_LOSSES = (
    "tyre_slip_longitudinal",
    "tyre_slip_lateral",
    "tyre_radial",
    "suspension",
    "steering",
    "torque_split",
    "integration",
    "step_coupling",
)
"""The lap audit's losses beyond HEVCycle-v0's (``loss_<name>_J``; the env docstring's Info)."""
CHASSIS_SIDE_LOSSES = CHASSIS_LOSSES + tuple(k for k in AUDIT_EXTRA_LOSSES if k != "step_coupling")
"""The losses the chassis books (``step_coupling`` links the powertrain's side to them)."""
_AUDIT_TERMS = {
    "point": {
        "friction_brakes": ("brake_J",),
        "rolling": ("rolling_J",),
        "drag": ("aero_J",),
        "tyre_slip_longitudinal": ("slip_longitudinal_J",),
        "tyre_slip_lateral": ("slip_lateral_J",),
        "torque_split": ("torque_split_J",),
        "integration": ("frame_J",),
    },
    "mujoco": {
        "friction_brakes": ("brake_J",),
        "rolling": ("rolling_J",),
        "drag": ("aero_J",),
        "tyre_slip_longitudinal": ("slip_longitudinal_J",),
        "tyre_slip_lateral": ("slip_lateral_J",),
        "tyre_radial": ("tyre_radial_J",),
        "suspension": ("damper_J", "antiroll_J", "limits_J"),
        "steering": ("steering_J",),
        "torque_split": ("torque_split_J",),
    },
}
"""Per chassis: each chassis-side audit loss and the entries of the chassis's ``audit_J``
it sums (a loss not listed is 0.0 on that chassis)."""


def _lap_property(index: int, doc: str, kind: type = float) -> property:
    def get(self: Any) -> Any:
        return kind(self._lap[index]) if kind is not bool else bool(self._lap[index] != 0.0)

    def put(self: Any, value: Any) -> None:
        self._lap[index] = float(value)

    return property(get, put, doc=doc)


_point_steps = FixedTypes(kl.point_steps)
_mujoco_steps = FixedTypes(kl.mujoco_steps)
_observe = FixedTypes(kl.observe)
_LOOK_AHEAD = np.array(LOOK_AHEAD_M)


class _StepRecord:
    """What the last inner step produced (for observations, info and plots), read from and
    written to the lap's memory row."""

    __slots__ = ("_lap", "flows")

    def __init__(self, lap: np.ndarray, flows: Any) -> None:
        self._lap = lap
        self.flows = flows

    throttle = _lap_property(kl.L_THROTTLE, "Driver throttle k.")
    brake = _lap_property(kl.L_BRAKE, "Driver brake kb.")
    split = _lap_property(kl.L_SPLIT, "Split u (23).")
    winding_C = _lap_property(kl.L_WINDING, "Motor winding temperature [°C].")
    magnet_C = _lap_property(kl.L_MAGNET, "Magnet temperature [°C].")
    esp_active = _lap_property(kl.L_ESP, "Whether the ESP braked a wheel.", bool)
    rack_demand_m = _lap_property(kl.L_RACK, "The steering's rack demand [m] (unclipped).")


class HEVLapEnv(gym.Env):
    """## Description

    Laps of a track with the thesis's parallel HEV (Part I) driven by the thesis's virtual
    driver (§4). The agent replaces the power-split device (``control="split"``), the
    driver's pedal (``"driver"``) or both (``"full"``). Steering is always the thesis
    steering law (10). Each step lasts ``decision_dt`` seconds; inside it the driver, the
    powertrain and the chassis run at ``inner_dt``.

    ## Tasks (SPEC §3.1)

    | objective | episode | the agent minimises |
    |---|---|---|
    | `endurance` (default) | a 20-km stint (22 laps of `reference`) at a 50 km/h pace cap, kmax = 0.7; fails below SOC_init − 0.05 | fuel + 2.5·Ee/LHV [g] |
    | `thesis` | one lap, the vehicle's own driver | FO (120): lap time + αFO·sFO·√(Et + Ee) [s] |
    | `charge_sustaining` | one lap | fuel + 2.5·Ee/LHV + 10·abs(ΔSOC)·E_pack/LHV [g] |

    In the endurance stint the driver's speed trace does not depend on the split, the
    final SOC is priced and the window binds, so the split is the decision: the DP
    (``hev_gym.agents.dp.solve_lap_dp``) beats every constant split by about 10–15 % and A-ECMS beats them
    too (tested on four tracks). ``control="full"`` with ``objective="thesis"`` is time
    against energy: where to lift, coast, regenerate and deploy.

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
    speed [m/s]/50, longitudinal acceleration [m/s²]/10, SOC, SOC − SOCref (the design's
    SOCref; on the endurance stint the reference falling with the distance covered,
    :meth:`aecms_soc_ref`), throttle
    and brake pedals, gear/6, engine speed / max, the thermal and electric paths'
    available wheel torques [kN·m], winding and magnet temperature as fractions of their
    limits (500 °C, 200 °C), road curvature [1/m]·10 at 10, 30 and 60 m ahead, the
    distance to the roadside straight ahead Lrs/300 m, the lateral error [m] and the lap
    progress. Nothing beyond the road ahead (which a driver sees) is observed.

    ## Rewards

    ``objective="endurance"`` (default), in grams: r = −(fuel + 2.5·Ee/LHV) per step; a
    failed or truncated stint adds −2000 g·(1 − d/D), more than any whole stint costs.
    ``objective="thesis"``: r = −(Δt + αFO·sFO·(√E(t+Δt) − √E(t))), E = Et + Ee ≥ 0, so
    the undiscounted return of a finished lap is −FO of (120) exactly. A failed lap adds
    a terminal term that makes the return −FO_fail (worse than any finisher, growing as
    the distance covered shrinks; Part II §3.5). ``objective="charge_sustaining"``:
    r = −(fuel + 2.5·battery electrochemical energy / LHV) per step in grams, plus a
    terminal penalty on the SOC deviation. The reward always equals the sum of
    ``info["reward_terms"]``.

    ## Episode End

    ``terminated`` when the laps are done or on failure (``info["failure"]`` in
    lane_departure, rack_limit, etm_overtemp, too_slow, instability, fuel_empty, and on
    the endurance stint soc_floor);
    ``truncated`` at ``max_time_s``; an unfinished lap is scored like a failed one (the
    failure term of the reward), so standing still never beats finishing. At the end
    ``info["energy_audit"]`` holds fuel + electrochemical = kinetic change + named losses
    (powertrain, brakes, tyres, aero, suspension, ...) and its ``relative_error``
    (float rounding on the point chassis, < 1e-8 on MuJoCo).

    ## Info

    Every step (SPEC §3.1): ``t_s``, ``distance_m``, ``speed_kmh``, ``gear``, ``soc``,
    ``fuel_g``, ``Et_J``, ``Ee_J``, ``FO``, ``ice_torque_Nm``, ``ice_rpm``,
    ``etm_torque_Nm``, ``etm_rpm``, ``brake_torque_Nm``, ``regen_J``, ``winding_C``,
    ``magnet_C``, ``esp_active``, ``failure`` (None or its name), ``reward_terms``; also
    the car's position ``x_m``, ``y_m`` [m], ``accel_m_s2``, and the step's
    ``throttle_pedal``, ``brake_pedal`` and ``split``; the share of the time so far spent
    braking ``braking_time_fraction`` and the pedal's sign changes ``pedal_reversals``. On
    the step that finishes the laps, ``lap_time_s`` [s]. ``docs/envs.md`` lists each key with its type.

    On the step that ends the episode (terminated or truncated), ``energy_audit``: the
    energies since reset [J] (``env.unwrapped.energy_audit()`` returns them at any time),
    with HEVCycle-v0's keys and the lap's extra losses; a loss with no meaning on a
    chassis is 0.0 there. fuel_J + electrochemical_J = kinetic_change_J + losses_J, the
    sum of every ``loss_*_J``. The chassis books its side in its compiled physics steps,
    each force at the step's mean velocities, so that the work closes the change of the
    kinetic energy exactly:

    | key | energy |
    |---|---|
    | `fuel_J`, `electrochemical_J` | LHV·∫ṁφ dt and ∫P_ec dt (19), the powertrain's booking |
    | `wheel_J` | ∫Caxle·ω dt, the powertrain's output at each inner step's start speed |
    | `chassis_drive_J` | the drive torques' work on the chassis: Caxle × the axle's mean spin over each physics step |
    | `kinetic_change_J` | the change of what the chassis stores. Point: ½m(vx² + vy²) + ½Iz·r² + Σ½Jaxle·ω². MuJoCo: its kinetic energy (every body, the wheels' spin and the driveline armature) + potential energy (gravity, suspension springs) |
    | `loss_ice_J` … `loss_battery_J` | the powertrain's losses (as HEVCycle-v0's) |
    | `loss_friction_brakes_J` | the friction brakes, the ESP's single-wheel braking (32)(33) included |
    | `loss_rolling_J` | rolling resistance (9) |
    | `loss_drag_J` | aero (96)–(99): drag and side force (MuJoCo: with the lift and pitch moment) |
    | `loss_driveline_coupling_J` | 0.0 (HEVCycle-v0's driveline-inertia jumps; here the driveline inertia turns with the wheels) |
    | `loss_tyre_slip_longitudinal_J`, `loss_tyre_slip_lateral_J` | Fx and Fy × the slip velocity of the contact point (MuJoCo: the aligning moment's work with the lateral) |
    | `loss_tyre_radial_J` | MuJoCo: the work into the tyres' radial spring-dampers (18) (their damping and the change of their spring energy); point 0.0 |
    | `loss_suspension_J` | MuJoCo: the dampers, the anti-roll bars (the change of their spring energy) and the travel stops; point 0.0 |
    | `loss_steering_J` | MuJoCo: −the steering servos' work on the knuckles (their damping included); point 0.0 |
    | `loss_torque_split_J` | −the work of the left/right drive torque difference across the wheels' speed difference; < 0 with the vectoring differential (91)(92), which gives the faster wheel power no component pays for. Point: −the work of the yaw moment of the left/right force difference, the ESP's single-wheel braking's included |
    | `loss_integration_J` | point: the work of the Euler step's explicit rotating-frame terms (→ 0 with the physics step); MuJoCo 0.0 |
    | `loss_step_coupling_J` | `wheel_J` − `chassis_drive_J`: the powertrain is read at each inner step's start speed, the wheels turn faster (drive) or slower (regeneration) within it; not a physical loss, < 0, → 0 with `inner_dt` (−0.1 % of the input energy at 0.02 s) |
    | `losses_J` | the sum of the `loss_*_J` |
    | `relative_error` | (fuel + electrochemical − kinetic change − losses) / (abs(fuel) + abs(electrochemical)): float rounding on the point chassis, MuJoCo's integration error (its mass matrix and gravity moving within a step, ~2e-9) on MuJoCo |
    | `powertrain_relative_error` | (fuel + electrochemical − wheel − the powertrain's losses) / the same: float rounding |
    | `chassis_relative_error` | (chassis drive − kinetic change − the chassis's losses) / (abs(drive) + Σ abs(loss) + abs(kinetic change)) |

    ## Arguments

    | kwarg | default | |
    |---|---|---|
    | `vehicle` | `"thesis_neutral"` | bundled name, TOML path or VehicleDesign |
    | `track` | `"reference"` | bundled name, JSON path, `random:SEED` or a Track |
    | `control` | `"split"` | `split`, `driver`, `full` |
    | `chassis` | `"mujoco"` | `mujoco`, `point` |
    | `objective` | `"endurance"` | `endurance`, `thesis`, `charge_sustaining` |
    | `alpha` | `1.0` | αFO of (120) |
    | `laps` | `None` | the task's: endurance the laps nearest 20 km, else 1 |
    | `decision_dt` | `0.1` | s |
    | `inner_dt` | `0.02` | s, driver/powertrain/chassis step |
    | `soc_init` | `0.6` | |
    | `max_time_s` | `240·laps` | truncation |
    | `pace_kmh` | `None` | the driver's pace cap [km/h]; endurance 50, else none |
    | `render_mode` | `None` | `rgb_array`, `human` |
    | `render_camera` | `"chase"` | `chase` (behind the car), `top` (the whole track) |
    | `hud` | `True` | draw the HUD (speed, gear, SOC, engine and motor power, split u, lap clock) over `rgb_array` frames |
    | `render_size` | `(480, 360)` | (width, height) of the frames [px], even, 64–1920 |

    ``rgb_array`` frames: with the MuJoCo chassis, the track in MuJoCo (road mesh, edge
    lines, kerbs, start/finish line, 100 m posts, a 50 m scale) and the car with steered,
    spinning wheels, built when the first frame is drawn (the physics model is never
    changed: rendering does not alter a lap's results); with the point chassis, or where
    OpenGL does not work, a top-down image of the same track with the trace coloured by
    speed and the car. ``human`` shows MuJoCo's viewer (MuJoCo chassis) or a window of the
    ``rgb_array`` frame (point chassis); without a usable display it draws the frames
    offscreen and warns once (never ends the process).

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
    env_id = "HEVLap-v0"

    def __init__(
        self,
        vehicle: str | VehicleDesign = "thesis_neutral",
        track: str | Track = "reference",
        control: str = "split",
        chassis: str = "mujoco",
        objective: str = "endurance",
        alpha: float = 1.0,
        laps: int | None = None,
        decision_dt: float = 0.1,
        inner_dt: float = 0.02,
        soc_init: float = 0.6,
        max_time_s: float | None = None,
        pace_kmh: float | None = None,
        render_mode: str | None = None,
        render_camera: str = "chase",
        hud: bool = True,
        render_size: tuple[int, int] = (480, 360),
    ) -> None:
        self._init_kwargs = dict(
            vehicle=vehicle, track=track, control=control, chassis=chassis, objective=objective,
            alpha=alpha, laps=laps, decision_dt=decision_dt, inner_dt=inner_dt, soc_init=soc_init,
            max_time_s=max_time_s, pace_kmh=pace_kmh, render_mode=render_mode,
            render_camera=render_camera, hud=hud, render_size=render_size,
        )
        if control not in CONTROL_MODES:
            raise unknown_name_error("control mode", control, CONTROL_MODES)
        if chassis not in CHASSIS_KINDS:
            raise unknown_name_error("chassis", chassis, CHASSIS_KINDS)
        if objective not in OBJECTIVES:
            raise unknown_name_error("objective", objective, OBJECTIVES)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise unknown_name_error("render_mode", render_mode, self.metadata["render_modes"])
        if not isinstance(render_camera, str) or render_camera not in RENDER_CAMERAS:
            raise unknown_name_error("render_camera", str(render_camera), RENDER_CAMERAS)
        if not isinstance(hud, (bool, np.bool_)):
            raise ValueError(f"hud={hud!r} must be True or False (draw the HUD over rgb_array frames)")
        render_size = check_render_size(render_size)
        endurance = objective == "endurance"
        track_obj = load_track(track)
        if laps is None:
            laps = max(1, round(ENDURANCE_STINT_KM * 1000.0 / track_obj.length_m)) if endurance else 1
        if not (isinstance(laps, (int, np.integer)) and not isinstance(laps, bool) and 1 <= laps <= 100):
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
        if pace_kmh is not None and not (isinstance(pace_kmh, (int, float)) and 0.0 < pace_kmh <= 400.0):
            raise ValueError(f"pace_kmh={pace_kmh!r} is out of range; allowed (0, 400] km/h or None")
        overrides: dict[str, Any] = {"battery.soc_init": float(soc_init)}
        base = load_vehicle(vehicle)
        if endurance:  # the stint's driver: eco throttle, the pace cap
            overrides["driver.kmax"] = min(float(base.driver.kmax), ENDURANCE_KMAX)
            overrides["driver.pace_kmh"] = float(pace_kmh if pace_kmh is not None else ENDURANCE_PACE_KMH)
            overrides["psd.kp"] = ENDURANCE_PSD_KP
        elif pace_kmh is not None:
            overrides["driver.pace_kmh"] = float(pace_kmh)
        self.design = load_vehicle(base, **overrides)
        self.vehicle = self.design.build()
        self.track = track_obj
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
        self.soc_floor = self.soc_init - ENDURANCE_SOC_WINDOW if endurance else -1.0
        """The SOC below which the episode fails (``soc_floor``; -1: no floor)."""
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.hud = bool(hud)
        self.render_size = render_size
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
        self._lap = np.zeros(kl.N_LAP_STATE)
        self._flows = np.zeros(N_FLOWS)
        self._has_flows = False
        # the chassis readout row (kernels.lap R_*): the MuJoCo chassis's own, which its
        # kernels write; the point chassis's is filled by the lap kernel
        self._readout = (self.chassis.readout if chassis == "mujoco" else np.zeros(kl.N_READOUT))
        self._trace_buffer = np.zeros((self.n_inner, 2))
        self._n_physics = int(round(self.inner_dt / self.chassis.physics_dt_s))
        self._lap_tables = kl.LapTables(
            wheelbase_m=float(d.chassis.wheelbase_m),
            track_front_m=float(d.chassis.track_front_m),
            rack_limit_m=float(d.chassis.rack_limit_m),
            steering_ratio_rad_per_m=float(d.chassis.steering_ratio_rad_per_m),
            lane_departure_m=LANE_DEPARTURE_M,
            too_slow_kmh=TOO_SLOW_KMH,
            armed_kmh=ARMED_KMH,
            winding_limit_C=WINDING_LIMIT_C,
            magnet_limit_C=MAGNET_LIMIT_C,
            fuel_capacity_kg=self._fuel_capacity_kg,
            total_distance_m=float(self.total_distance_m),
            max_time_s=self.max_time_s,
            feed_forward_fraction=FF_FRAC,
            roadside_max_m=ROADSIDE_MAX_M,
            soc_floor=self.soc_floor,
        )
        self._joint_driver: tuple[Any, Any, DriverTables] | None = None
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
        self.chassis.reset(float(x), float(y), heading, 0.0)
        self.powertrain.reset(self.soc_init)
        self.pedal.reset()
        self.steering.reset()
        self._lap[:] = 0.0
        self._lap[kl.L_WINDING] = self._lap[kl.L_MAGNET] = 27.0
        self._lap[kl.L_CHASSIS_ENERGY_START] = self.chassis.stored_energy_J()
        self._has_flows = False
        self.fo = 0.0
        self.energy_prev_J = 0.0
        self.done = False
        self._cs_prev = (0.0, 0.0)
        self._trace = [(float(x), float(y))]
        self._read_chassis()
        kl.geometry(self.track.tables, self._driver_tables, self._lap_tables, self._lap,
                    self._readout)
        self._has_reset = True
        self._steps = 0
        self._driver_pedal: tuple[int, float] | None = None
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
        lap, pt = self._lap, self.powertrain.state.values
        t0 = float(lap[kl.L_T])
        e0 = float(pt[P_E_FUEL] + pt[P_E_EC])
        terms: dict[str, float] = {}
        self._inner_steps(pedal_cmd, split_cmd)
        t1 = float(lap[kl.L_T])
        dt = t1 - t0
        e1 = float(pt[P_E_FUEL] + pt[P_E_EC])
        failed = lap[kl.L_FAILURE] > 0.0
        terminated = bool(failed or lap[kl.L_S] >= self.total_distance_m)
        truncated = (not terminated) and t1 >= self.max_time_s - 1e-9
        if self.objective == "thesis":
            terms["time"] = -dt
            terms["energy"] = -self.alpha * FO_SCALE_S_PER_SQRT_J * (
                math.sqrt(max(e1, 0.0)) - math.sqrt(max(e0, 0.0))
            )
            self.fo += -(terms["time"] + terms["energy"])
            # a lap cut by the time limit has not finished either: it scores like a failure
            if failed or truncated:
                fo_fail = failure_objective(
                    self.distance_m, self.total_distance_m, self.max_time_s, self.alpha, self.energy_cap_J
                )
                terms["failure"] = -(fo_fail - self.fo)
                self.fo = fo_fail
        else:
            fuel_J, ec_J = float(pt[P_E_FUEL]), float(pt[P_E_EC])
            fuel_g = (fuel_J - self._cs_prev[0]) / GASOLINE_LHV_J_KG * 1000.0
            elec_g = CHARGE_SUSTAINING_S * (ec_J - self._cs_prev[1]) / GASOLINE_LHV_J_KG * 1000.0
            self._cs_prev = (fuel_J, ec_J)
            terms["fuel"] = -fuel_g
            terms["electric_equivalent"] = -elec_g
            if self.objective == "endurance":
                if failed or truncated:
                    terms["failure"] = -ENDURANCE_FAILURE_G * (1.0 - self.distance_m / self.total_distance_m)
            elif terminated or truncated:
                dsoc = float(pt[P_SOC]) - self.soc_init
                terms["soc_terminal"] = -10.0 * abs(dsoc) * self.design.battery.energy_J / GASOLINE_LHV_J_KG * 1000.0
                if failed or truncated:
                    terms["failure"] = -1000.0 * (1.0 - self.distance_m / self.total_distance_m)
            self.fo = lap_objective(t1, e1, self.alpha)
        reward = float(sum(terms.values()))
        self._steps += 1
        self.done = terminated or truncated
        info = self._info(terms)
        if self.done:
            info["energy_audit"] = self.energy_audit()
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, terminated, truncated, info

    # -- the inner steps of a decision step --------------------------------------------
    def _inner_steps(self, pedal_cmd: float | None, split_cmd: float) -> None:
        """Run the decision step's inner steps (``kernels.lap``: driver, powertrain,
        driveline, chassis, geometry, failure checks), until the step's end, a failure,
        the laps done or the time limit."""
        driver = pedal_cmd is None
        pedal = 0.0 if driver else float(pedal_cmd)
        u = float(split_cmd)
        lap, pt_state, flows = self._lap, self.powertrain.state.values, self._flows
        pedal_state, steer_state, readout = self.pedal.state, self.steering.state, self._readout
        tb, tt, dtab, dl, lc = (self._pt_tables, self.track.tables, self._driver_tables,
                                self._driveline, self._lap_tables)
        dt = self.inner_dt
        if self.chassis_kind == "point":
            ch = self.chassis
            trace = self._trace_buffer
            n, healthy = _point_steps(
                tb, tt, dtab, dl, ch.tables, lc, lap, pt_state, flows, pedal_state, steer_state,
                ch.flat_state, readout, pedal, driver, u, self.n_inner, dt, self._n_physics,
                float(ch.mass_kg), ch.health() is None, trace,
            )
            self._has_flows = True
            ch.adopt(readout[kl.R_STEER_L], readout[kl.R_STEER_R], lap[kl.L_RACK], healthy)
            self._trace.extend(map(tuple, trace[:n].tolist()))
            return
        ch = self.chassis
        trace = self._trace_buffer
        t0 = float(ch.data.time)
        n, code, rack = _mujoco_steps(
            tb, tt, dtab, dl, ch.tables, lc, lap, pt_state, flows, pedal_state, steer_state,
            readout, *ch.loop_arguments(), pedal, driver, u, self.n_inner, dt, self._n_physics,
            ch.health() is None, trace,
        )
        self._has_flows = True
        ch.adopt(rack, code, t0, n * self._n_physics)
        self._trace.extend(map(tuple, trace[:n].tolist()))

    def _read_chassis(self) -> None:
        """Fill the chassis readout row (``kernels.lap``) from the chassis state."""
        st = self.state
        r = self._readout
        r[:7] = (st.x_m, st.y_m, st.yaw_rad, st.vx_m_s, st.vy_m_s, st.yaw_rate_rad_s, st.speed_m_s)
        r[7:11] = st.wheel_speed_rad_s
        r[11:13] = st.steer_angle_rad

    @property
    def _driver_tables(self) -> DriverTables:
        """Return the pedal's and the steering's kernel tables joined (rebuilt when either
        controller's parameters change)."""
        p, st = self.pedal.tables, self.steering.tables
        j = self._joint_driver
        if j is None or j[0] is not p or j[1] is not st:
            j = self._joint_driver = (p, st, join_driver_tables(p, st))
        return j[2]

    @property
    def state(self) -> Any:
        """Return the chassis state (``ChassisState``: pose, velocities, wheels)."""
        return self.chassis.state

    # -- the lap's memory, by name ----------------------------------------------------
    t_s = _lap_property(kl.L_T, "Lap clock [s].")
    s_m = _lap_property(kl.L_S, "Distance along the centreline [m] (unwrapped).")
    armed = _lap_property(kl.L_ARMED, "Whether the car has passed 20 km/h.", bool)
    regen_J = _lap_property(kl.L_REGEN, "Energy regenerated at the axle [J].")
    last_accel = _lap_property(kl.L_ACCEL, "Acceleration of the last inner step [m/s²].")

    @property
    def failure(self) -> str | None:
        """Return the failure of Part II §3.5 that ended the lap, or None."""
        code = int(self._lap[kl.L_FAILURE])
        return kl.FAILURES[code - 1] if code else None

    @property
    def record(self) -> _StepRecord:
        """Return what the last inner step produced (pedals, split, flows, temperatures)."""
        flows = FlowRow(self._flows.copy(), self._pt_tables.diff_ratio) if self._has_flows else None
        return _StepRecord(self._lap, flows)

    @property
    def geo(self) -> dict[str, float]:
        """Return the track geometry the driver reads next (lateral error, heading error at
        the look-ahead point, curvature, turn radius ahead, distance to the roadside)."""
        lap = self._lap
        return {
            "lateral_m": float(lap[kl.L_LATERAL]),
            "heading_error_rad": float(lap[kl.L_HEADING_ERROR]),
            "curvature_m": float(lap[kl.L_CURVATURE]),
            "turn_radius_m": float(lap[kl.L_TURN_RADIUS]),
            "roadside_m": float(lap[kl.L_ROADSIDE]),
        }

    # -- the public inputs of a controller ------------------------------------------------
    @property
    def dt(self) -> float:
        """Return the length of an env step [s] (``decision_dt``)."""
        return self.decision_dt

    @property
    def kwargs(self) -> dict[str, Any]:
        """Return a copy of the constructor's keyword arguments (to build the same env)."""
        return dict(self._init_kwargs)

    def split_inputs(self) -> dict[str, Any]:
        """Return what a power-split controller reads for the coming env step.

        The keyword arguments of :func:`hev_gym.sim.powertrain.aecms_split` (less ``s``):
        the engaged gear, the driven (rear) wheels' mean speed, the driver's last throttle,
        the SOC and the decision step's length — what a supervisory controller reads from
        the CAN bus.
        """
        rear = self.state.wheel_speed_rad_s[2:]
        return {
            "gear": self.powertrain.state.gear,
            "wheel_speed_rad_s": float(max(0.5 * (rear[0] + rear[1]), 0.0)),
            "throttle_pedal": float(self._lap[kl.L_THROTTLE]),
            "soc": float(self.powertrain.state.soc),
            "dt_s": float(self.decision_dt),
        }

    def driver_pedal(self) -> float:
        """Return the thesis driver's signed pedal for the coming env step (> 0 throttle k,
        < 0 brake kb; (14)-(16) at the road ahead).

        The driver's throttle ramp (14) advances once per env step: the first call of a
        step computes it, later calls in the same step return the same value.
        """
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        memo = self._driver_pedal
        if memo is not None and memo[0] == self._steps:
            return memo[1]
        lap = self._lap
        k, kb = self.pedal.pedals(max(self.state.vx_m_s, 0.0), float(lap[kl.L_ROADSIDE]),
                                  float(lap[kl.L_TURN_RADIUS]), self.decision_dt)
        pedal = k if kb <= 0 else -kb
        self._driver_pedal = (self._steps, pedal)
        return pedal

    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22)-(24) for the coming decision step.

        The throttle is the given one, or the driver's last. The equivalence factor s is
        the powertrain's, adapted every Δt by (24).
        """
        k = float(self._lap[kl.L_THROTTLE]) if throttle_pedal is None else float(throttle_pedal)
        return self.powertrain.aecms(self.wheel_speed_rad_s(), k, self.decision_dt,
                                     self.aecms_soc_ref())

    def aecms_soc_ref(self) -> float:
        """Return the SOC that (24) pulls toward: the design's SOCref, or on the endurance
        task a reference that falls with the distance covered from SOC_init to
        :data:`ENDURANCE_SOC_TARGET_MARGIN` above the floor at the stint's end (the
        blended discharge a priced final SOC and a floor call for)."""
        if self.objective != "endurance":
            return float(self.design.psd.soc_ref)
        progress = min(self.distance_m / self.total_distance_m, 1.0)
        end = self.soc_floor + ENDURANCE_SOC_TARGET_MARGIN
        return self.soc_init + (end - self.soc_init) * progress

    def wheel_speed_rad_s(self) -> float:
        """Return the driven (rear) wheels' mean speed [rad/s], ≥ 0, that the powertrain
        reads in the next inner step."""
        r = self._readout
        return max(0.5 * (float(r[kl.R_W_RL]) + float(r[kl.R_W_RR])), 0.0)

    def energy_audit(self) -> dict[str, float]:
        """Return the energy audit of the episode so far [J] (``info["energy_audit"]`` at its
        end; the keys are described in the Info section of the class docstring).

        fuel + electrochemical = kinetic change + ``losses_J`` (the powertrain's losses, the
        chassis's and ``loss_step_coupling_J``, the link between them); the powertrain's side
        is ``hev_gym.kernels.powertrain.account``'s booking, the chassis's its own
        ``audit_J`` (booked in the compiled physics steps).
        """
        pt = self.powertrain.state.values
        fuel, ec, wheel = float(pt[P_E_FUEL]), float(pt[P_E_EC]), float(pt[P_E_WHEEL])
        pt_losses = {k: float(pt[P_E_LOSS_ICE + j]) for j, k in enumerate(LOSS_NAMES)}
        booked = self.chassis.audit_J
        drive = booked["drive_J"]
        kinetic = booked["stored_J"] - float(self._lap[kl.L_CHASSIS_ENERGY_START])
        terms = _AUDIT_TERMS[self.chassis_kind]
        chassis = {k: float(sum((booked[e] for e in terms.get(k, ())), 0.0))
                   for k in CHASSIS_SIDE_LOSSES}
        chassis_sum = sum(chassis.values())
        coupling = wheel - drive
        pt_sum = sum(pt_losses.values())
        losses = pt_sum + chassis_sum + coupling
        scale = max(abs(fuel) + abs(ec), 1e-9)
        drive_scale = max(abs(drive) + sum(abs(v) for v in chassis.values()) + abs(kinetic), 1e-9)
        return {
            "fuel_J": fuel,
            "electrochemical_J": ec,
            "wheel_J": wheel,
            "chassis_drive_J": drive,
            "kinetic_change_J": kinetic,
            **{f"loss_{k}_J": v for k, v in pt_losses.items()},
            **{f"loss_{k}_J": v for k, v in chassis.items()},
            "loss_step_coupling_J": coupling,
            "losses_J": losses,
            "relative_error": (fuel + ec - kinetic - losses) / scale,
            "powertrain_relative_error": (fuel + ec - wheel - pt_sum) / scale,
            "chassis_relative_error": (drive - kinetic - chassis_sum) / drive_scale,
        }

    @property
    def distance_m(self) -> float:
        """Return the distance covered along the centreline [m] (≥ 0)."""
        return max(self.s_m, 0.0)

    def _laps_done(self) -> bool:
        return self.s_m >= self.total_distance_m

    def _obs(self) -> np.ndarray:
        out = np.empty(len(OBS_NAMES), dtype=np.float32)
        _observe(self._pt_tables, self.track.tables, self._lap_tables, self._lap,
                 self.powertrain.state.values, self._flows, self._has_flows, self._readout,
                 _LOOK_AHEAD, self.aecms_soc_ref(),
                 float(self.vehicle.ice.max_speed_rad_s), _OBS_SCALE, out)
        return out

    def _info(self, terms: dict[str, float]) -> dict[str, Any]:
        r = self._readout
        lap = self._lap.tolist()
        pt = self.powertrain.state.values.tolist()
        if self._has_flows:
            f = self._flows.tolist()
            brake = 2.0 * (f[F_FRONT_BRAKE] + f[F_REAR_BRAKE])
            ice_torque, ice_rpm = f[F_ENGINE_TORQUE], f[F_ENGINE_SPEED] * RAD_S_TO_RPM
            etm_torque, etm_rpm = f[F_MOTOR_TORQUE], f[F_SHAFT_SPEED] * RAD_S_TO_RPM
        else:
            brake = ice_torque = ice_rpm = etm_torque = etm_rpm = 0.0
        code = int(lap[kl.L_FAILURE])
        t = lap[kl.L_T]
        info = {
            "t_s": t,
            "distance_m": max(lap[kl.L_S], 0.0),
            "speed_kmh": float(r[kl.R_SPEED]) * 3.6,
            "gear": int(pt[P_GEAR]),
            "soc": pt[P_SOC],
            "fuel_g": pt[P_FUEL_USED] * 1000.0,
            "Et_J": pt[P_E_FUEL],
            "Ee_J": pt[P_E_EC],
            "FO": self.fo,
            "ice_torque_Nm": ice_torque,
            "ice_rpm": ice_rpm,
            "etm_torque_Nm": etm_torque,
            "etm_rpm": etm_rpm,
            "brake_torque_Nm": brake,
            "regen_J": lap[kl.L_REGEN],
            "winding_C": lap[kl.L_WINDING],
            "magnet_C": lap[kl.L_MAGNET],
            "esp_active": lap[kl.L_ESP] != 0.0,
            "failure": kl.FAILURES[code - 1] if code else None,
            "reward_terms": dict(terms),
            "x_m": float(r[kl.R_X]),
            "y_m": float(r[kl.R_Y]),
            "throttle_pedal": lap[kl.L_THROTTLE],
            "brake_pedal": lap[kl.L_BRAKE],
            "split": lap[kl.L_SPLIT],
            "accel_m_s2": lap[kl.L_ACCEL],
        }
        if lap[kl.L_S] >= self.total_distance_m:
            info["lap_time_s"] = t
        info["braking_time_fraction"] = lap[kl.L_BRAKING_S] / t if t > 0.0 else 0.0
        info["pedal_reversals"] = int(lap[kl.L_PEDAL_REVERSALS])
        return info

    def _check_action(self, action) -> list[float]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action has shape {a.shape}; {self.control!r} control expects shape {self.action_space.shape}"
            )
        values = a.tolist()
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"action {values!r} contains NaN or inf; allowed values are in [-1, 1]")
        return [-1.0 if v < -1.0 else (1.0 if v > 1.0 else v) for v in values]

    # -- rendering ----------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import present, render_frame

        return present(self, render_frame(self))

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
