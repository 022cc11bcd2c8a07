"""The lap simulator of HEVLap-v0, gym-free: :class:`LapSim`, one car on laps of a track.

Everything of the lap below the env lives here: the set-up of the design, vehicle, track,
chassis (MuJoCo or point), the thesis's driver and the powertrain; reset; the decision
step's inner steps (``hev_gym.kernels.lap``: driver, powertrain, driveline, chassis,
geometry, the failure checks of Part II §3.5); the observation (the registry
``hev_gym.sim.observations.LAP``), the reward terms (``hev_gym.sim.rewards``), the info
values and the energy audit; and the inputs a controller reads (``split_inputs``,
``driver_pedal``, ``aecms_split``; ``coming_pedal`` for the observation). ``hev_gym.envs.lap.HEVLapEnv`` wraps it with the spaces,
the action checks, the episode's end and rendering. Imports no gymnasium.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hev_gym.components.driver import PedalController, SteeringController
from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.core.checks import unknown_name_error
from hev_gym.core.constants import GASOLINE_LHV_J_KG, GRAVITY_M_S2, RAD_S_TO_RPM
from hev_gym.kernels import driver as kd
from hev_gym.kernels import lap as kl
from hev_gym.kernels import rewards as kr
from hev_gym.kernels.driveline import driveline_tables
from hev_gym.kernels.driver import DriverTables, join_driver_tables
from hev_gym.kernels.jit import FixedTypes
from hev_gym.kernels.objective import lap_objective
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
from hev_gym.sim.config import MAGNET_LIMIT_C, WINDING_LIMIT_C
from hev_gym.sim.observations import LAP, ObservationRegistry
from hev_gym.sim.powertrain import LOSS_NAMES, FlowRow, Powertrain
from hev_gym.sim.rewards import objective as get_objective
from hev_gym.sim.tracks import Track, load_track

CHASSIS_KINDS = ("mujoco", "point")
"""The lap's chassis: MuJoCo's multibody car or the point (single-track) chassis."""
FAILURES = kl.FAILURES
"""The failures of Part II §3.5 (``info["failure"]``)."""
MAX_DT_S = 10.0
"""The longest env step of the lap [s]."""
MAX_INNER_DT_S = 0.1
"""The longest inner step of the lap [s] (the driver's and the chassis's step)."""

LANE_DEPARTURE_M = 1.0
"""Part II §3.5: the lap fails when the car is more than 1 m off its trajectory."""
TOO_SLOW_KMH = 10.0
"""Part II §3.5: below 10 km/h the tyre model is invalid (once the car has passed 20 km/h)."""
ARMED_KMH = 20.0
"""Part II §3.5: the too-slow check is armed once the car has passed this speed [km/h]."""
LOOK_AHEAD_M = (10.0, 30.0, 60.0)
"""Distances ahead [m] at which the observation reads the road curvature."""
ROADSIDE_MAX_M = 300.0
"""Lrs is measured up to this distance [m] (farther roadsides read as this)."""
FF_FRAC = 0.5
"""Curvature feed-forward of (10) is read this fraction of the look-ahead distance ahead."""
DRIVER_GRIP_MARGIN = 0.6
"""Share of the tyres' friction µ·g the driver plans with, in corners (agrip of (15)) and in
braking (Flong,MAX of (12)): the margin for combined slip and load transfer."""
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
falls with the distance covered (:meth:`LapSim.aecms_soc_ref`). (24) integrates the SOC
error every Δt; the default 20 (sized to pull one 50-s lap back within the lap) winds s up
over a stint. Tuned on the task (0.2–5 on the reference track and random:1001–1003,
thesis_neutral): 2.0."""
ENDURANCE_SOC_TARGET_MARGIN = 0.01
"""The stint's A-ECMS aims to end this far above the SOC floor [-]."""
ENDURANCE_SOC_WINDOW = 0.05
"""The stint fails (``soc_floor``) when the SOC falls this far below its initial value."""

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
_reward_terms = FixedTypes(kr.reward_terms)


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



class LapSim:
    """One car on laps of a track: the thesis vehicle (Part I), driven by the thesis's driver
    (§4), with the failure checks of Part II §3.5.

    The same protocol as :class:`hev_gym.sim.cycle.CycleBatch` (``reset``, ``step``,
    ``observe``, ``rewards``, ``audit``, ``info_row``, ``driver_pedal``, ``aecms_split``),
    read as a batch of one car (``n = 1``) whose values are unbatched (floats, an (n_obs,)
    observation): the lap kernel is scalar, because the MuJoCo chassis is one ``mjData``
    stepped by MuJoCo's C ``mj_step``.

    Each :meth:`step` of ``dt`` [s] runs ``n_inner`` inner steps of ``inner_dt`` (driver,
    powertrain, driveline, chassis, geometry, failure checks) until the step's end, a
    failure, the laps done or the time limit. The lap's memory is a float64 row
    (``kernels.lap.LAP_STATE``) read by name through the properties below.

    Args:
        vehicle: bundled name, TOML path or VehicleDesign.
        track: bundled name, JSON path, ``random:SEED`` or a Track.
        chassis: ``mujoco`` or ``point``.
        objective: the task (``hev_gym.sim.rewards.LAP_OBJECTIVES``); ``endurance`` sets up
            the stint (eco driver, pace cap, SOC window, a falling A-ECMS reference).
        alpha: αFO of (120).
        laps: number of laps; None: the task's (endurance the laps nearest 20 km, else 1).
        dt: the env step [s], a multiple of ``inner_dt``.
        inner_dt: the driver's, powertrain's and chassis's step [s].
        soc_init: initial SOC.
        max_time_s: the time limit [s]; None: 240 s per lap.
        pace_kmh: the driver's pace cap [km/h]; None: the task's (endurance 50, else none).
        observations: the observation registry.
    """

    n = 1
    """The number of cars (the lap is a batch of one)."""

    def __init__(
        self,
        vehicle: str | VehicleDesign = "thesis_neutral",
        track: str | Track = "reference",
        chassis: str = "mujoco",
        objective: str = "endurance",
        alpha: float = 1.0,
        laps: int | None = None,
        dt: float = 0.1,
        inner_dt: float = 0.02,
        soc_init: float = 0.6,
        max_time_s: float | None = None,
        pace_kmh: float | None = None,
        observations: ObservationRegistry = LAP,
    ) -> None:
        if chassis not in CHASSIS_KINDS:
            raise unknown_name_error("chassis", chassis, CHASSIS_KINDS)
        self.objective = objective
        self.reward_objective = get_objective(objective)
        """The objective's terms and weights (``hev_gym.sim.rewards``)."""
        endurance = objective == "endurance"
        track_obj = load_track(track)
        if laps is None:
            laps = max(1, round(ENDURANCE_STINT_KM * 1000.0 / track_obj.length_m)) if endurance else 1
        if not (isinstance(laps, (int, np.integer)) and not isinstance(laps, bool) and 1 <= laps <= 100):
            raise ValueError(f"laps={laps!r} must be a whole number in [1, 100]")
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
        self.chassis_kind = chassis
        self.alpha = float(alpha)
        self.laps = int(laps)
        self.dt_s = float(dt)
        self.inner_dt = float(inner_dt)
        self.n_inner = int(round(self.dt_s / self.inner_dt))
        self.soc_init = float(soc_init)
        self.max_time_s = float(max_time_s) if max_time_s is not None else 240.0 * self.laps
        self.soc_floor = self.soc_init - ENDURANCE_SOC_WINDOW if endurance else -1.0
        """The SOC below which the episode fails (``soc_floor``; -1: no floor)."""
        self.look_ahead_m = np.array(LOOK_AHEAD_M)
        """The distances ahead [m] at which the observation reads the curvature."""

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
        self._weights = self.reward_objective.weights(
            self.alpha, lap_objective(self.max_time_s, self.energy_cap_J, self.alpha)
        )
        self.trace: list[tuple[float, float]] = []
        """The car's positions (x, y) [m], one per inner step since reset."""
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
        self._reward_row = np.zeros(kr.N_TERMS)
        self.observation = observations.layout(self)
        """The observation's entries (the registry's terms)."""
        self.obs_names = list(self.observation.names)
        self._joint_driver: tuple[Any, Any, DriverTables] | None = None
        self.has_reset = False
        self.steps = 0
        """Env steps since reset."""
        self.fo = 0.0
        """FO (120) so far [s] (booked by :meth:`rewards`; a failure's on a failed step)."""

    # -- reset and step ---------------------------------------------------------------------
    def reset(self) -> None:
        """Put the car at the start line, at rest, with a full tank and SOC ``soc_init``."""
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
        self._before = (0.0, 0.0, 0.0)
        self.trace = [(float(x), float(y))]
        self._read_chassis()
        kl.geometry(self.track.tables, self._driver_tables, self._lap_tables, self._lap,
                    self._readout)
        self.has_reset = True
        self.steps = 0
        self._driver_pedal: tuple[int, float] | None = None

    def step(self, pedal: float | None, split: float | None) -> None:
        """Advance the car by one env step.

        Args:
            pedal: the pedal held over the step (> 0 throttle k, < 0 brake kb), or None: the
                thesis driver drives (11)–(16).
            split: the split u (23) held over the step, or None: A-ECMS splits (22)–(24),
                once per step, with the given pedal's throttle or the driver's last.
        """
        if not self.has_reset:
            raise RuntimeError("LapSim.step() called before reset(); call reset() first")
        if split is None:
            split = self.aecms_split(None if pedal is None else max(float(pedal), 0.0))
        pt = self.powertrain.state.values
        self._before = (self.t_s, float(pt[P_E_FUEL]), float(pt[P_E_EC]))
        self._inner_steps(pedal, float(split))
        self.steps += 1

    def _inner_steps(self, pedal_cmd: float | None, split_cmd: float) -> None:
        """Run the step's inner steps (``kernels.lap``: driver, powertrain, driveline,
        chassis, geometry, failure checks), until the step's end, a failure, the laps done
        or the time limit."""
        driver = pedal_cmd is None
        pedal = 0.0 if driver else float(pedal_cmd)
        u = float(split_cmd)
        lap, pt_state, flows = self._lap, self.powertrain.state.values, self._flows
        pedal_state, steer_state, readout = self.pedal.state, self.steering.state, self._readout
        tb, tt, dtab, dl, lc = (self._pt_tables, self.track.tables, self._driver_tables,
                                self._driveline, self._lap_tables)
        dt = self.inner_dt
        ch = self.chassis
        trace = self._trace_buffer
        if self.chassis_kind == "point":
            n, healthy = _point_steps(
                tb, tt, dtab, dl, ch.tables, lc, lap, pt_state, flows, pedal_state, steer_state,
                ch.flat_state, readout, pedal, driver, u, self.n_inner, dt, self._n_physics,
                float(ch.mass_kg), ch.health() is None, trace,
            )
            self._has_flows = True
            ch.adopt(readout[kl.R_STEER_L], readout[kl.R_STEER_R], lap[kl.L_RACK], healthy)
            self.trace.extend(map(tuple, trace[:n].tolist()))
            return
        t0 = float(ch.data.time)
        n, code, rack = _mujoco_steps(
            tb, tt, dtab, dl, ch.tables, lc, lap, pt_state, flows, pedal_state, steer_state,
            readout, *ch.loop_arguments(), pedal, driver, u, self.n_inner, dt, self._n_physics,
            ch.health() is None, trace,
        )
        self._has_flows = True
        ch.adopt(rack, code, t0, n * self._n_physics)
        self.trace.extend(map(tuple, trace[:n].tolist()))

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

    # -- the lap's memory, by name ----------------------------------------------------
    t_s = _lap_property(kl.L_T, "Lap clock [s].")
    s_m = _lap_property(kl.L_S, "Distance along the centreline [m] (unwrapped).")
    armed = _lap_property(kl.L_ARMED, "Whether the car has passed 20 km/h.", bool)
    regen_J = _lap_property(kl.L_REGEN, "Energy regenerated at the axle [J].")
    last_accel = _lap_property(kl.L_ACCEL, "Acceleration of the last inner step [m/s²].")

    @property
    def state(self) -> Any:
        """Return the chassis state (``ChassisState``: pose, velocities, wheels)."""
        return self.chassis.state

    @property
    def failure(self) -> str | None:
        """Return the failure of Part II §3.5 that ended the lap, or None."""
        code = int(self._lap[kl.L_FAILURE])
        return kl.FAILURES[code - 1] if code else None

    @property
    def distance_m(self) -> float:
        """Return the distance covered along the centreline [m] (≥ 0)."""
        return max(self.s_m, 0.0)

    @property
    def finished(self) -> bool:
        """Return True when the laps are done."""
        return self.s_m >= self.total_distance_m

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

    # -- the inputs of a controller ------------------------------------------------------
    def split_inputs(self) -> dict[str, Any]:
        """Return what a power-split controller reads for the coming env step.

        The keyword arguments of :func:`hev_gym.sim.powertrain.aecms_split` (less ``s``):
        the engaged gear, the driven (rear) wheels' mean speed, the driver's last throttle,
        the SOC and the env step's length — what a supervisory controller reads from the
        CAN bus.
        """
        rear = self.state.wheel_speed_rad_s[2:]
        return {
            "gear": self.powertrain.state.gear,
            "wheel_speed_rad_s": float(max(0.5 * (rear[0] + rear[1]), 0.0)),
            "throttle_pedal": float(self._lap[kl.L_THROTTLE]),
            "soc": float(self.powertrain.state.soc),
            "dt_s": float(self.dt_s),
        }

    def driver_pedal(self) -> float:
        """Return the thesis driver's signed pedal for the coming env step (> 0 throttle k,
        < 0 brake kb; (14)-(16) at the road ahead).

        The driver's throttle ramp (14) advances once per env step: the first call of a
        step computes it, later calls in the same step return the same value.
        """
        if not self.has_reset:
            raise RuntimeError("LapSim.driver_pedal() called before reset(); call reset() first")
        memo = self._driver_pedal
        if memo is not None and memo[0] == self.steps:
            return memo[1]
        lap = self._lap
        k, kb = self.pedal.pedals(max(self.state.vx_m_s, 0.0), float(lap[kl.L_ROADSIDE]),
                                  float(lap[kl.L_TURN_RADIUS]), self.dt_s)
        pedal = k if kb <= 0 else -kb
        self._driver_pedal = (self.steps, pedal)
        return pedal

    def coming_pedal(self) -> float:
        """Return the signed pedal (> 0 throttle k, < 0 brake kb) the thesis driver (14)–(16)
        will apply in the coming inner step, read on a copy of its state: the driver that
        drives the car in ``split`` control is not advanced (unlike :meth:`driver_pedal`,
        which hands the driver to a policy)."""
        if not self.has_reset:
            raise RuntimeError("LapSim.coming_pedal() called before reset(); call reset() first")
        lap = self._lap
        vx = float(self._readout[kl.R_VX])
        k, kb = kd.pedals(self._driver_tables, self.pedal.state.copy(), max(vx, 0.0),
                          float(lap[kl.L_ROADSIDE]), float(lap[kl.L_TURN_RADIUS]),
                          float(self.inner_dt))
        return float(k) if kb <= 0.0 else -float(kb)

    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22)-(24) for the coming env step.

        The throttle is the given one, or the driver's last. The equivalence factor s is
        the powertrain's, adapted every Δt by (24).
        """
        k = float(self._lap[kl.L_THROTTLE]) if throttle_pedal is None else float(throttle_pedal)
        return self.powertrain.aecms(self.wheel_speed_rad_s(), k, self.dt_s,
                                     self.aecms_soc_ref())

    def ecms_split(self, s: float, throttle_pedal: float | None = None) -> float:
        """Return the ECMS split u* (22) for the coming env step at the equivalence factor
        ``s`` (``equivalence`` control: the agent sets s in place of (24)); the throttle is
        the given one or the driver's last, as in :meth:`aecms_split`."""
        k = float(self._lap[kl.L_THROTTLE]) if throttle_pedal is None else float(throttle_pedal)
        return self.powertrain.ecms(self.wheel_speed_rad_s(), k, self.dt_s, float(s))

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

    # -- what the env reads ------------------------------------------------------------------
    def observe(self) -> np.ndarray:
        """Return the (n_obs,) float32 observation (:attr:`observation`'s entries: value ×
        scale, clipped to [-10, 10])."""
        ob = self.observation
        out = np.empty(ob.size, dtype=np.float32)
        _observe(self._pt_tables, self.track.tables, self._lap_tables, self._lap,
                 self.powertrain.state.values, self._flows, self._has_flows, self._readout,
                 self.look_ahead_m, self.aecms_soc_ref(),
                 float(self.vehicle.ice.max_speed_rad_s), ob.slots, ob.scale, out)
        if ob.readers:
            ob.read_python(self, out)
        return out

    def rewards(self, ended: bool, failed: bool) -> dict[str, float]:
        """Return the reward terms of the step just taken (``hev_gym.sim.rewards``) and book
        FO (:attr:`fo`).

        ``ended``: the episode ends with this step (``soc_terminal`` is paid); ``failed``: it
        ends unfinished, on a failure or the time limit (``failure`` is paid). The lap
        reports a term only where it applies: the step terms every step, ``soc_terminal``
        at the end, ``failure`` on a failed step.
        """
        t0, fuel0, ec0 = self._before
        pt = self.powertrain.state.values
        t1 = self.t_s
        row = self._reward_row
        self.fo = _reward_terms(
            self._weights, t1 - t0, fuel0, ec0, float(pt[P_E_FUEL]), float(pt[P_E_EC]), 0.0, t1,
            float(pt[P_SOC]) - self.soc_init, float(self.design.battery.energy_J),
            self.distance_m, float(self.total_distance_m),
            self.distance_m / self.total_distance_m, bool(ended), bool(failed), row,
        )
        obj = self.reward_objective
        names = obj.step_terms + (obj.end_terms if ended else ()) + (("failure",) if failed else ())
        return {k: float(row[kr.TERM_FIELDS.index(k)]) for k in names}

    def audit(self) -> dict[str, float]:
        """Return the energy audit of the episode so far [J] (the keys are described in the
        Info section of ``HEVLapEnv``'s docstring).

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

    def info_row(self) -> dict[str, Any]:
        """Return the step's info values (``HEVLapEnv``'s Info, less ``reward_terms``)."""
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
