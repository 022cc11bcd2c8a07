"""One inner step of HEVLap-v0, compiled: driver, powertrain, driveline, chassis, bookkeeping.

An inner step of ``inner_dt`` (Part I §3, §4, Part II §3.5):

1. :func:`before_chassis`: the pedal (the thesis driver (11)–(16) or the agent's), the
   steering (10), the gear (§13.1), the powertrain step and its booking (§6–§14), the
   differential's split of the axle torque (91)–(93) and the ESP's single-wheel braking
   (32)(33) → the wheel torques and the rack travel for the chassis;
2. the chassis step (the point chassis's :func:`hev_gym.kernels.chassis.point_step`, or
   MuJoCo's, whose ``mj_step`` is driven from Python);
3. :func:`after_chassis`: the clock, the regenerated energy, the motor's steady
   temperatures (143)–(147), the track geometry the driver reads next (projection,
   heading error at the look-ahead point, curvature, the turn radius ahead, the distance
   Lrs to the roadside straight ahead) and the failure checks of Part II §3.5.

:func:`point_steps` runs up to ``n`` inner steps with the point chassis in one call,
:func:`mujoco_steps` with the MuJoCo chassis (its C ``mj_step`` called from compiled code).

The lap's memory is a float64 row (:data:`LAP_STATE`, ``L_*`` indices); the chassis is
read through a readout row of ``kernels.chassis.MUJOCO_STATE``'s layout (x, y, yaw, vx,
vy, yaw rate, speed, four wheel speeds, two steer angles), which both chassis fill.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from hev_gym.kernels import chassis as kch
from hev_gym.kernels import driveline as kdl
from hev_gym.kernels import driver as kd
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels import track as kt
from hev_gym.kernels.jit import jit

if TYPE_CHECKING:
    from hev_gym.kernels.chassis import PointTables
    from hev_gym.kernels.driveline import DrivelineTables
    from hev_gym.kernels.driver import DriverTables
    from hev_gym.kernels.tables import PowertrainTables
    from hev_gym.kernels.track import TrackTables

FAILURES = ("lane_departure", "rack_limit", "etm_overtemp", "too_slow", "instability", "fuel_empty",
            "soc_floor")
"""Failure names of Part II §3.5; the lap row stores index + 1 (0: none)."""

LAP_STATE = (
    "t_s",
    "s_m",
    "armed",
    "failure",
    "regen_J",
    "last_accel_m_s2",
    "throttle",
    "brake",
    "split",
    "winding_C",
    "magnet_C",
    "esp_active",
    "rack_demand_m",
    "lateral_m",
    "heading_error_rad",
    "curvature_per_m",
    "turn_radius_m",
    "roadside_m",
    "braking_s",
    "pedal_reversals",
    "pedal_sign",
    "chassis_energy_start_J",
)
"""The lap's memory: clock, distance along the centreline, whether the car has passed
20 km/h, the failure code, the regenerated energy, the last acceleration; the last inner
step's pedals, split, motor temperatures, ESP flag and rack demand; the geometry the driver
reads next; the time spent braking, the pedal's reversals (sign changes of throttle − brake,
standstill ignored) and its last nonzero sign; the energy the chassis stored at reset (the
energy audit's reference)."""
(
    L_T, L_S, L_ARMED, L_FAILURE, L_REGEN, L_ACCEL, L_THROTTLE, L_BRAKE, L_SPLIT, L_WINDING,
    L_MAGNET, L_ESP, L_RACK, L_LATERAL, L_HEADING_ERROR, L_CURVATURE, L_TURN_RADIUS,
    L_ROADSIDE, L_BRAKING_S, L_PEDAL_REVERSALS, L_PEDAL_SIGN, L_CHASSIS_ENERGY_START,
) = range(len(LAP_STATE))
N_LAP_STATE = len(LAP_STATE)

(R_X, R_Y, R_YAW, R_VX, R_VY, R_YAW_RATE, R_SPEED, R_W_FL, R_W_FR, R_W_RL, R_W_RR,
 R_STEER_L, R_STEER_R) = range(kch.MUJOCO_STATE_SIZE)
N_READOUT = kch.MUJOCO_STATE_SIZE

COMMAND = ("drive_fl_Nm", "drive_fr_Nm", "drive_rl_Nm", "drive_rr_Nm", "brake_fl_Nm",
           "brake_fr_Nm", "brake_rl_Nm", "brake_rr_Nm", "rack_m", "wheel_speed_rad_s")
"""What :func:`before_chassis` hands the chassis: wheel torques, the rack travel (+ right,
unclipped) and the driven wheels' mean speed the powertrain was read at."""
N_COMMAND = len(COMMAND)


class LapTables(NamedTuple):
    """The lap's constants (Part II §3.5 limits, the car's geometry; units in the names)."""

    wheelbase_m: float
    track_front_m: float
    rack_limit_m: float
    steering_ratio_rad_per_m: float
    lane_departure_m: float
    too_slow_kmh: float
    armed_kmh: float
    winding_limit_C: float
    magnet_limit_C: float
    fuel_capacity_kg: float
    total_distance_m: float
    max_time_s: float
    feed_forward_fraction: float
    """(10)'s curvature feed-forward is read this fraction of the look-ahead ahead."""
    roadside_max_m: float
    soc_floor: float
    """The episode fails below this SOC (the endurance task's window; -1: none)."""


@jit
def point_readout(cht: PointTables, C: np.ndarray, steer_left_rad: float,
                  steer_right_rad: float, R: np.ndarray) -> None:
    """Write the point chassis's readout: pose, body velocities, speed, the per-wheel
    speeds (the axle's spin ∓ the kinematic turn difference r·wv/2/Re) and the steer
    angles."""
    r = C[kch.P_R]
    w_f = C[kch.P_WF]
    w_r = C[kch.P_WR]
    R[R_X] = C[kch.P_X]
    R[R_Y] = C[kch.P_Y]
    R[R_YAW] = C[kch.P_YAW]
    R[R_VX] = C[kch.P_VX]
    R[R_VY] = C[kch.P_VY]
    R[R_YAW_RATE] = r
    R[R_SPEED] = math.hypot(C[kch.P_VX], C[kch.P_VY])
    cd = math.cos(0.5 * (steer_left_rad + steer_right_rad))
    df = r * cht.half_track_front_m * cd / cht.rolling_radius_front_m
    dr = r * cht.half_track_rear_m / cht.rolling_radius_rear_m
    R[R_W_FL] = w_f - df
    R[R_W_FR] = w_f + df
    R[R_W_RL] = w_r - dr
    R[R_W_RR] = w_r + dr
    R[R_STEER_L] = steer_left_rad
    R[R_STEER_R] = steer_right_rad


@jit
def geometry(tt: TrackTables, dtab: DriverTables, lc: LapTables, L: np.ndarray,
             R: np.ndarray) -> None:
    """Store what the driver reads next: the projection on the centreline (lateral error,
    distance), the heading error at the look-ahead point, the curvature for (10)'s
    feed-forward, the turn radius within the braking horizon and Lrs (11)–(16)."""
    x = R[R_X]
    y = R[R_Y]
    yaw = R[R_YAW]
    s_m, lateral, _ = kt.project(tt, x, y, L[L_S])
    L[L_S] = s_m
    v = R[R_SPEED] if R[R_SPEED] > 0.0 else 0.0
    look = kd.look_ahead_m(dtab, v)
    horizon = 2.5 * kd.stopping_distance_m(dtab, v) + 20.0
    L[L_LATERAL] = lateral
    L[L_HEADING_ERROR] = kt.wrap_angle(kt.heading_at(tt, s_m + look) - yaw)
    L[L_CURVATURE] = kt.curvature_at(tt, s_m + lc.feed_forward_fraction * look)
    L[L_TURN_RADIUS] = kt.turn_radius_ahead(tt, s_m, horizon if horizon > 30.0 else 30.0)
    L[L_ROADSIDE] = kt.roadside_distance(tt, x, y, yaw, s_m, lc.roadside_max_m)


@jit
def before_chassis(
    pt: PowertrainTables, dtab: DriverTables, dl: DrivelineTables, lc: LapTables,
    L: np.ndarray, P: np.ndarray, flows: np.ndarray, pedal_state: np.ndarray,
    steer_state: np.ndarray, R: np.ndarray, pedal_cmd: float, driver_pedal: bool,
    split: float, dt: float, cmd: np.ndarray,
) -> None:
    """Write the chassis command of one inner step into ``cmd`` (:data:`COMMAND`)."""
    vx = R[R_VX]
    v = vx if vx > 0.0 else 0.0
    # pedal: the thesis driver (11)-(16) or the agent
    if driver_pedal:
        k, kb = kd.pedals(dtab, pedal_state, v, L[L_ROADSIDE], L[L_TURN_RADIUS], dt)
    elif pedal_cmd >= 0.0:
        k, kb = pedal_cmd, 0.0
    else:
        k, kb = 0.0, -pedal_cmd
    # steering (10)
    rack = kd.rack_m(dtab, steer_state, L[L_LATERAL], L[L_HEADING_ERROR], L[L_CURVATURE], dt)
    rear_l = R[R_W_RL]
    rear_r = R[R_W_RR]
    w = 0.5 * (rear_l + rear_r)
    w = w if w > 0.0 else 0.0
    gear = pk.shift_state(pt, P, w, k, kb, dt)
    pk.solve(pt, gear, w, k, kb, split, P[pk.P_SOC], dt, flows)
    pk.account(pt, P, flows, w, dt)
    # differential (91)-(93) on the rear axle, ESP on single wheels (32)(33)
    left, right = kdl.differential_split(dl, flows[pk.F_AXLE_TORQUE], rack, rear_l, rear_r)
    want = kdl.esp_desired_yaw_rate(dl, vx, R[R_STEER_L], lc.wheelbase_m, lc.track_front_m)
    e_fl, e_fr, e_rl, e_rr, active = kdl.esp_wheel_brake_torques(dl, want, R[R_YAW_RATE], vx)
    front = flows[pk.F_FRONT_BRAKE]
    rear = flows[pk.F_REAR_BRAKE]
    cmd[0] = 0.0
    cmd[1] = 0.0
    cmd[2] = left
    cmd[3] = right
    cmd[4] = front + e_fl
    cmd[5] = front + e_fr
    cmd[6] = rear + e_rl
    cmd[7] = rear + e_rr
    cmd[8] = rack
    cmd[9] = w
    L[L_THROTTLE] = k
    L[L_BRAKE] = kb
    L[L_SPLIT] = split
    sign = -1.0 if kb > 0.0 else (1.0 if k > 0.0 else 0.0)
    if sign != 0.0:
        if L[L_PEDAL_SIGN] != 0.0 and sign != L[L_PEDAL_SIGN]:
            L[L_PEDAL_REVERSALS] += 1.0
        L[L_PEDAL_SIGN] = sign
    if kb > 0.0:
        L[L_BRAKING_S] += dt
    L[L_ESP] = 1.0 if active else 0.0
    L[L_RACK] = rack


@jit
def after_chassis(
    pt: PowertrainTables, tt: TrackTables, dtab: DriverTables, lc: LapTables, L: np.ndarray,
    P: np.ndarray, flows: np.ndarray, R: np.ndarray, healthy: bool, vx_before: float,
    wheel_speed_rad_s: float, dt: float,
) -> bool:
    """Book the inner step after the chassis moved (readout ``R``); return True when the
    decision step must end (a failure, the laps done, or the time limit)."""
    L[L_T] += dt
    L[L_ACCEL] = (R[R_VX] - vx_before) / dt
    L[L_REGEN] += flows[pk.F_REGEN] * wheel_speed_rad_s * dt
    L[L_WINDING], L[L_MAGNET] = pk.motor_temperatures_C(
        pt, flows[pk.F_MOTOR_TORQUE], flows[pk.F_SHAFT_SPEED]
    )
    geometry(tt, dtab, lc, L, R)
    # Part II §3.5
    speed_kmh = R[R_SPEED] * 3.6
    if speed_kmh > lc.armed_kmh:
        L[L_ARMED] = 1.0
    done = L[L_S] >= lc.total_distance_m
    fail = 0
    if not healthy:
        fail = 5  # instability
    elif abs(L[L_LATERAL]) > lc.lane_departure_m:
        fail = 1
    elif abs(L[L_RACK]) > lc.rack_limit_m:
        fail = 2
    elif L[L_WINDING] > lc.winding_limit_C or L[L_MAGNET] > lc.magnet_limit_C:
        fail = 3
    elif L[L_ARMED] > 0.0 and speed_kmh < lc.too_slow_kmh and not done:
        fail = 4
    elif P[pk.P_FUEL_USED] >= lc.fuel_capacity_kg:
        fail = 6
    elif P[pk.P_SOC] < lc.soc_floor:
        fail = 7
    if fail:
        L[L_FAILURE] = fail
    return L[L_FAILURE] > 0.0 or done or L[L_T] >= lc.max_time_s - 1e-9


@jit
def steer(lc: LapTables, rack_demand_m: float) -> tuple[float, float, float]:
    """Return (the rack travel the chassis gets, clipped to its limit [m], the left and right
    road-wheel angles [rad] of its Ackermann geometry)."""
    lim = lc.rack_limit_m
    rack = -lim if rack_demand_m < -lim else (lim if rack_demand_m > lim else rack_demand_m)
    sl, sr = kch.ackermann_angles_rad(rack, lc.steering_ratio_rad_per_m, lc.wheelbase_m,
                                      lc.track_front_m)
    return rack, sl, sr


@jit
def point_steps(
    pt: PowertrainTables, tt: TrackTables, dtab: DriverTables, dl: DrivelineTables,
    cht: PointTables, lc: LapTables, L: np.ndarray, P: np.ndarray, flows: np.ndarray,
    pedal_state: np.ndarray, steer_state: np.ndarray, C: np.ndarray, R: np.ndarray,
    pedal_cmd: float, driver_pedal: bool, split: float, n: int, dt: float, n_physics: int,
    mass_kg: float, healthy: bool, trace: np.ndarray,
) -> tuple[int, bool]:
    """Run up to ``n`` inner steps of the lap with the point chassis (state ``C``).

    ``healthy``: whether the chassis is sound at the start (an unsound one is not stepped
    and fails the lap). Returns (the inner steps taken, whether it is still sound); writes
    each step's position into ``trace`` (n, 2).
    """
    cmd = np.empty(N_COMMAND)
    taken = 0
    for i in range(n):
        before_chassis(pt, dtab, dl, lc, L, P, flows, pedal_state, steer_state, R, pedal_cmd,
                       driver_pedal, split, dt, cmd)
        vx0 = R[R_VX]
        if healthy:
            rack, sl, sr = steer(lc, cmd[8])
            healthy = kch.point_step(cht, C, cmd[0:4], cmd[4:8], sl, sr, mass_kg, n_physics)
            point_readout(cht, C, sl, sr, R)
        trace[i, 0] = R[R_X]
        trace[i, 1] = R[R_Y]
        taken = i + 1
        if after_chassis(pt, tt, dtab, lc, L, P, flows, R, healthy, vx0, cmd[9], dt):
            break
    return taken, healthy


OBS_SLOTS = (
    *pk.SHARED_OBS_SLOTS,
    "roadside_m",
    "lateral_m",
    "lap_progress",
    "curvature_per_m",
)
"""The raw quantities :func:`observe` writes, by slot (``O_*``; units in the names): speed,
the last inner step's acceleration, SOC and its offset from the SOC reference, the pedals,
gear, engine speed over its maximum, the path limits Ct,Max and Ce,Max at the axle [kN·m],
the winding and magnet temperatures over their limits, Lrs, the lateral error, the distance
covered over the laps' length; from :data:`O_CURVATURE` on, the road curvature at each
look-ahead distance."""
(
    O_SPEED, O_ACCEL, O_SOC, O_SOC_ERROR, O_THROTTLE_PEDAL, O_BRAKE_PEDAL, O_GEAR, O_ICE_SPEED_FRAC,
    O_THERMAL_MAX, O_ELECTRIC_MAX, O_WINDING_FRAC, O_MAGNET_FRAC, O_ROADSIDE, O_LATERAL,
    O_PROGRESS, O_CURVATURE,
) = range(len(OBS_SLOTS))


@jit
def observe(
    pt: PowertrainTables, tt: TrackTables, lc: LapTables, L: np.ndarray, P: np.ndarray,
    flows: np.ndarray, has_flows: bool, R: np.ndarray, look_ahead_m: np.ndarray,
    soc_ref: float, max_engine_speed_rad_s: float, slots: np.ndarray, scale: np.ndarray,
    out: np.ndarray,
) -> None:
    """Write the observation into ``out``: entry j is the raw quantity at slot ``slots[j]``
    (:data:`OBS_SLOTS`; the curvature at ``look_ahead_m`` ahead from :data:`O_CURVATURE`)
    × ``scale[j]``, clipped to [-10, 10]; an entry with slot < 0 (read outside the kernel)
    is 0."""
    soc = P[pk.P_SOC]
    raw = np.empty(O_CURVATURE + look_ahead_m.shape[0])
    raw[O_SPEED] = R[R_SPEED]
    raw[O_ACCEL] = L[L_ACCEL]
    raw[O_SOC] = soc
    raw[O_SOC_ERROR] = soc - soc_ref
    raw[O_THROTTLE_PEDAL] = L[L_THROTTLE]
    raw[O_BRAKE_PEDAL] = L[L_BRAKE]
    raw[O_GEAR] = P[pk.P_GEAR]
    raw[O_ICE_SPEED_FRAC] = flows[pk.F_ENGINE_SPEED] / max_engine_speed_rad_s if has_flows else 0.0
    raw[O_THERMAL_MAX] = flows[pk.F_THERMAL_MAX] / 1000.0 if has_flows else 0.0
    raw[O_ELECTRIC_MAX] = flows[pk.F_ELECTRIC_MAX] / 1000.0 if has_flows else 0.0
    raw[O_WINDING_FRAC] = L[L_WINDING] / lc.winding_limit_C
    raw[O_MAGNET_FRAC] = L[L_MAGNET] / lc.magnet_limit_C
    for j in range(look_ahead_m.shape[0]):
        raw[O_CURVATURE + j] = kt.curvature_at(tt, L[L_S] + look_ahead_m[j])
    raw[O_ROADSIDE] = L[L_ROADSIDE]
    raw[O_LATERAL] = L[L_LATERAL]
    d = L[L_S] if L[L_S] > 0.0 else 0.0
    raw[O_PROGRESS] = d / lc.total_distance_m
    for j in range(out.shape[0]):
        if slots[j] < 0:
            out[j] = 0.0
            continue
        x = raw[slots[j]] * scale[j]
        out[j] = -10.0 if x < -10.0 else (10.0 if x > 10.0 else x)


@jit
def mujoco_steps(
    pt: PowertrainTables, tt: TrackTables, dtab: DriverTables, dl: DrivelineTables,
    mt: kch.MujocoTables, lc: LapTables, L: np.ndarray, P: np.ndarray, flows: np.ndarray,
    pedal_state: np.ndarray, steer_state: np.ndarray, R: np.ndarray, mj_step: Any,
    model_address: int, data_address: int, qpos: np.ndarray, qvel: np.ndarray,
    ctrl: np.ndarray, xfrc: np.ndarray, qfrc: np.ndarray, warnings: np.ndarray,
    warnings0: np.ndarray, acc: np.ndarray, qfrc_actuator: np.ndarray,
    qfrc_constraint: np.ndarray, pedal_cmd: float, driver_pedal: bool,
    split: float, n: int, dt: float, n_physics: int, healthy: bool, trace: np.ndarray,
) -> tuple[int, int, float]:
    """Run up to ``n`` inner steps of the lap with the MuJoCo chassis (its mjData arrays and
    C ``mj_step``, :func:`hev_gym.kernels.chassis.mujoco_substeps`).

    Returns (the inner steps taken, the chassis code of the last one: 0 sound, 1 not
    finite, 2 a MuJoCo warning, 3 moved impossibly far (a MuJoCo reset), the rack applied
    [m]); writes each step's position into ``trace`` (n, 2).
    """
    cmd = np.empty(N_COMMAND)
    taken = 0
    code = 0
    rack = 0.0
    dt_physics = mt.physics_dt_s
    for i in range(n):
        before_chassis(pt, dtab, dl, lc, L, P, flows, pedal_state, steer_state, R, pedal_cmd,
                       driver_pedal, split, dt, cmd)
        vx0 = R[R_VX]
        if healthy:
            rack, sl, sr = steer(lc, cmd[8])
            ctrl[0] = sl
            ctrl[1] = sr
            code = kch.mujoco_substeps(mj_step, model_address, data_address, mt, qpos, qvel, xfrc,
                                       qfrc, warnings, warnings0, cmd[0:4], cmd[4:8], n_physics,
                                       acc, R[R_YAW], R, qfrc_actuator, qfrc_constraint)
            if code == 0 and acc[kch.M_MOVED] > 200.0 * n_physics * dt_physics + 1.0:
                code = 3
            healthy = code == 0
        trace[i, 0] = R[R_X]
        trace[i, 1] = R[R_Y]
        taken = i + 1
        if after_chassis(pt, tt, dtab, lc, L, P, flows, R, healthy, vx0, cmd[9], dt):
            break
    return taken, code, rack
