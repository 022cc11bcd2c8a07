"""The thesis's virtual driver (§4), compiled: steering (10) and pedal (11)–(16).

Steering (10): Δrp = PID(εsc) + PD(σt − σv) + fR,sc(1/Rturn), with the lateral error εsc
(+ left of the centreline), the heading error σt − σv read at a look-ahead point
max(3 m, tla·v) ahead, and the kinematic feed-forward fR,sc = −L·κ/(steering ratio). The
rack Δrp is + for a right turn (§14.2); the value returned is unclipped (the chassis
clips it to the rack limit, the lap fails beyond it).

Pedal (11)–(16), a driver that races: vturn (15) is kv·Rturn under the tyres' lateral grip
(a smooth cap, so kv acts on every corner); the brake point is where the roadside straight
ahead Lrs comes within the distance (16) needs to slow from vx to vturn at the full
deceleration a = min(Fb,max, Flong,MAX)/m of (12), plus the security distance (13) at the
turn's speed, Lsecu(vturn) = (1 + ksecu·(1 + kturn/Rturn))·vturn²/(2a). From the brake
point the driver brakes decisively, with the constant deceleration that reaches vturn with
Lsecu(vturn) left (16b) (a at the brake point, never more than the grip), and holds the brake until vx ≤
vturn; he presses the throttle again only below the braking envelope (no brake/throttle
chatter). The throttle ramps by ka·Δt up to kmax (14)(16a), eased by a speed governor as
vx nears the envelope or the driver's pace cap (an endurance stint's target speed;
none for the thesis driver). docs/deviations/lap.md gives the reasons.

Every kernel reads a :class:`DriverTables` (built by :func:`driver_tables` from a
``hev_gym.components.driver.PedalController`` and ``SteeringController``) and the driver's memory,
a float64 array: the pedal's of :data:`N_PEDAL_STATE` entries (``PEDAL_*`` indices), the
steering's of :data:`N_STEER_STATE` (``STEER_*``). The kernels update the memory in place.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hev_gym.kernels.jit import jit

if TYPE_CHECKING:
    from hev_gym.components.driver import PedalController, SteeringController

PEDAL_STATE = ("throttle", "braking")
"""The pedal controller's memory, in index order: the throttle k of the ramp (14), and 1.0
while the driver brakes for a turn (from the brake point until vx ≤ vturn), else 0.0."""
PEDAL_THROTTLE, PEDAL_BRAKING = range(len(PEDAL_STATE))
N_PEDAL_STATE = len(PEDAL_STATE)

STEER_STATE = ("integral_m_s", "prev_lateral_m", "prev_heading_rad", "has_prev")
"""The steering controller's memory, in index order: the integral of εsc (clamped), the
last step's lateral and heading errors, and 1.0 once there is a last step (0.0 after a
reset: the first step's derivative terms are 0)."""
STEER_INTEGRAL, STEER_PREV_LATERAL, STEER_PREV_HEADING, STEER_HAS_PREV = range(len(STEER_STATE))
N_STEER_STATE = len(STEER_STATE)

MIN_LOOK_AHEAD_M = 3.0
"""The steering's look-ahead point is at least this far ahead [m] (10)."""

MIN_ROADSIDE_M = 0.5
"""(16b) divides by Lrs; closer roadsides brake as if at this distance [m]."""

MIN_TURN_RADIUS_M = 1e-3
"""(13) divides by Rturn; tighter turns count as this radius [m]."""

GOVERNOR_BAND_M_S = 1.0
"""The throttle reaches kmax this far [m/s] below the governor's target speed (the braking
envelope or the pace cap) and falls linearly to 0 at the target."""

BRAKE_ENTRY_M_S = 0.25
"""The driver starts braking only once vx is this far [m/s] above the braking envelope:
the hysteresis that keeps the governor's coasting from flicking the brake on and off."""


class DriverTables(NamedTuple):
    """Every constant of the pedal law (11)–(16) and the steering law (10) (units in names)."""

    # pedal (11)-(16): DriverDesign and the car
    ka_per_s: float
    """ka [1/s]: slope of the throttle ramp (14)."""
    kmax: float
    """kmax [-]: the largest throttle (14)."""
    ksecu: float
    """ksecu [-]: security factor on the stopping distance (13)."""
    kturn_m: float
    """kturn [m]: extra margin for tight turns (13)."""
    kv_per_s: float
    """kv [1/s]: corner entry speed vturn = kv·Rturn (15)."""
    mass_kg: float
    """m [kg] of (12) and (16b)."""
    max_brake_force_N: float
    """Fb,max [N]: the brake system's force at kb = 1 (16b)."""
    grip_force_N: float
    """Flong,MAX [N]: what the tyres transmit (12); kb never asks for more."""
    lateral_grip_capped: float
    """1.0 when vturn is capped by ``lateral_grip_m_s2`` (15), 0.0 when not."""
    lateral_grip_m_s2: float
    """agrip [m/s²]: the lateral acceleration vturn never exceeds (15)."""
    speed_cap_m_s: float
    """The driver's pace cap [m/s] (inf: none, the thesis driver)."""
    # steering (10): SteeringGains and the chassis
    lateral_kp_m_per_m: float
    lateral_ki_m_per_m_s: float
    lateral_kd_m_s_per_m: float
    """PID on the lateral error εsc [rack m per m of error] (10)."""
    heading_kp_m_per_rad: float
    heading_kd_m_s_per_rad: float
    """PD on the heading error σt − σv [rack m per rad] (10)."""
    look_ahead_s: float
    """tla [s]: the target point is tla·v ahead (at least :data:`MIN_LOOK_AHEAD_M`)."""
    integral_limit_m_s: float
    """Anti-windup bound on the integral of εsc [m·s]."""
    wheelbase_m: float
    """L [m] of the feed-forward (10)."""
    steering_ratio_rad_per_m: float
    """Road-wheel angle per rack travel [rad/m] of the feed-forward (10)."""
    rack_limit_m: float
    """|Δrp| limit [m] (7.5 cm, §4.2)."""


_PEDAL_FIELDS = DriverTables._fields[:11]
_STEER_FIELDS = DriverTables._fields[11:]


def driver_tables(pedal: PedalController | None, steering: SteeringController | None) -> DriverTables:
    """Return the :class:`DriverTables` of a pedal and a steering controller.

    Either may be None: its fields are then NaN (its kernels are not meant to be called);
    each controller of ``hev_gym.components.driver`` keeps such a half table for its own calls.
    """
    nan = math.nan
    if pedal is None:
        p = dict.fromkeys(_PEDAL_FIELDS, nan)
    else:
        d = pedal.design
        grip = pedal.lateral_grip_m_s2
        p = {
            "ka_per_s": float(d.ka_per_s),
            "kmax": float(d.kmax),
            "ksecu": float(d.ksecu),
            "kturn_m": float(d.kturn_m),
            "kv_per_s": float(d.kv_per_s),
            "mass_kg": float(pedal.mass_kg),
            "max_brake_force_N": float(pedal.max_brake_force_N),
            "grip_force_N": float(pedal.grip_force_N),
            "lateral_grip_capped": 0.0 if grip is None else 1.0,
            "lateral_grip_m_s2": 0.0 if grip is None else float(grip),
            "speed_cap_m_s": float(d.pace_kmh) / 3.6,
        }
    if steering is None:
        s = dict.fromkeys(_STEER_FIELDS, nan)
    else:
        g = steering.gains
        s = {
            "lateral_kp_m_per_m": float(g.lateral_kp_m_per_m),
            "lateral_ki_m_per_m_s": float(g.lateral_ki_m_per_m_s),
            "lateral_kd_m_s_per_m": float(g.lateral_kd_m_s_per_m),
            "heading_kp_m_per_rad": float(g.heading_kp_m_per_rad),
            "heading_kd_m_s_per_rad": float(g.heading_kd_m_s_per_rad),
            "look_ahead_s": float(g.look_ahead_s),
            "integral_limit_m_s": float(g.integral_limit_m_s),
            "wheelbase_m": float(steering.wheelbase_m),
            "steering_ratio_rad_per_m": float(steering.ratio),
            "rack_limit_m": float(steering.rack_limit_m),
        }
    return DriverTables(**p, **s)


def join_driver_tables(pedal: DriverTables, steering: DriverTables) -> DriverTables:
    """Return the pedal half of ``pedal`` and the steering half of ``steering`` as one table
    (each controller of ``hev_gym.components.driver`` holds a half table; a lap loop needs both)."""
    n = len(_PEDAL_FIELDS)
    return DriverTables(*pedal[:n], *steering[n:])


# --------------------------------------------------------------------------- pedal (11)-(16)


@jit
def pedal_reset(state: np.ndarray) -> None:
    """Release both pedals: the throttle ramp starts again from 0."""
    state[PEDAL_THROTTLE] = 0.0
    state[PEDAL_BRAKING] = 0.0


@jit
def deceleration_m_s2(dt_tab: DriverTables) -> float:
    """Return the driver's full deceleration min(Fb,max, Flong,MAX)/m of (12) [m/s²]."""
    return min(dt_tab.max_brake_force_N, dt_tab.grip_force_N) / dt_tab.mass_kg


@jit
def stopping_distance_m(dt_tab: DriverTables, speed_m_s: float) -> float:
    """Return Lstop of (12): v²/(2·F/m) with F the smaller of Fb,max and Flong,MAX [m]."""
    return speed_m_s * speed_m_s / (2.0 * deceleration_m_s2(dt_tab))


@jit
def security_factor(dt_tab: DriverTables, turn_radius_m: float) -> float:
    """Return the reserve factor of (13), ksecu·(1 + kturn/Rturn) [-]."""
    r = max(turn_radius_m, MIN_TURN_RADIUS_M)
    return dt_tab.ksecu * (1.0 + dt_tab.kturn_m / r)


@jit
def security_distance_m(dt_tab: DriverTables, speed_m_s: float, turn_radius_m: float) -> float:
    """Return Lsecu of (13): (1 + ksecu·(1 + kturn/Rturn))·Lstop [m]."""
    return (1.0 + security_factor(dt_tab, turn_radius_m)) * stopping_distance_m(dt_tab, speed_m_s)


@jit
def turn_speed_m_s(dt_tab: DriverTables, turn_radius_m: float) -> float:
    """Return vturn of (15), kv·Rturn, capped smoothly by the tyres' lateral grip [m/s].

    kv·Rturn asks for a lateral acceleration kv²·Rturn that grows with the radius; a driver
    who knows his car never asks for more than agrip, i.e. v_grip = sqrt(agrip·R). The two
    combine as a smooth minimum, 1/vturn⁴ = 1/(kv·R)⁴ + 1/v_grip⁴: vturn → kv·R where
    kv·R is well below v_grip and → v_grip where it is well above, and kv still moves the
    corner speed where the two are close (a hard min() made kv irrelevant wherever
    kv²·R > agrip, i.e. on every turn wider than a few metres at the thesis's kv).
    """
    r = max(turn_radius_m, 0.0)
    v = dt_tab.kv_per_s * r  # (15)
    if dt_tab.lateral_grip_capped != 0.0 and r > 0.0:
        q = dt_tab.kv_per_s * dt_tab.kv_per_s * r / dt_tab.lateral_grip_m_s2  # (kv·R / v_grip)²
        v = v / (1.0 + q * q) ** 0.25
    return v


@jit
def braking_room_m(dt_tab: DriverTables, roadside_m: float, turn_radius_m: float,
                   v_turn: float) -> float:
    """Return the road [m] left for braking to vturn: Lrs less the security distance (13)
    at vturn, Lsecu(vturn) (negative once the car is inside that reserve)."""
    return roadside_m - security_distance_m(dt_tab, v_turn, turn_radius_m)


@jit
def braking_envelope_m_s(dt_tab: DriverTables, room_m: float, v_turn: float) -> float:
    """Return the highest speed [m/s] from which full braking (12) still reaches vturn within
    ``room_m`` (:func:`braking_room_m`): the brake point is where vx exceeds it."""
    room = room_m if room_m > 0.0 else 0.0
    return math.sqrt(v_turn * v_turn + 2.0 * deceleration_m_s2(dt_tab) * room)


@jit
def governed_throttle(dt_tab: DriverTables, pedal_state: np.ndarray, speed_m_s: float,
                      target_m_s: float, dt_s: float) -> float:
    """Return the throttle of the ramp (14) (ka·Δt per step up to kmax), eased linearly to 0
    over :data:`GOVERNOR_BAND_M_S` below ``target_m_s``; updates the ramp's memory."""
    room = (target_m_s - speed_m_s) / GOVERNOR_BAND_M_S
    room = 0.0 if room < 0.0 else (1.0 if room > 1.0 else room)
    k = min(pedal_state[PEDAL_THROTTLE] + dt_tab.ka_per_s * dt_s, dt_tab.kmax * room)
    pedal_state[PEDAL_THROTTLE] = k
    return k


@jit
def pedals(dt_tab: DriverTables, pedal_state: np.ndarray, speed_m_s: float, roadside_m: float,
           turn_radius_m: float, dt_s: float) -> tuple[float, float]:
    """Return (throttle k, brake kb) for this step by (12)–(16); updates ``pedal_state``.

    Args:
        speed_m_s: vx >= 0 [m/s]; roadside_m: Lrs, the roadside straight ahead [m];
        turn_radius_m: Rturn of the next turn [m]; dt_s: the step [s].
    """
    v = speed_m_s
    v_turn = turn_speed_m_s(dt_tab, turn_radius_m)  # (15)
    room = braking_room_m(dt_tab, roadside_m, turn_radius_m, v_turn)
    envelope = braking_envelope_m_s(dt_tab, room, v_turn)
    braking = pedal_state[PEDAL_BRAKING] != 0.0
    if braking and v <= v_turn:  # the turn's speed is reached: off the brake
        braking = False
    elif not braking and v > v_turn and v > envelope + BRAKE_ENTRY_M_S:  # the brake point
        braking = True
    if braking:  # (16b): the constant deceleration that reaches vturn with Lsecu(vturn) left
        if room < MIN_ROADSIDE_M:  # already inside the reserve (the turn tightens ahead):
            room = max(roadside_m, MIN_ROADSIDE_M)  # (16b) over the whole of Lrs
        kb = dt_tab.mass_kg * (v * v - v_turn * v_turn) / (2.0 * room) / dt_tab.max_brake_force_N
        kb = min(max(kb, 0.0), dt_tab.grip_force_N / dt_tab.max_brake_force_N, 1.0)
        pedal_state[PEDAL_BRAKING] = 1.0
        pedal_state[PEDAL_THROTTLE] = 0.0
        return 0.0, kb
    pedal_state[PEDAL_BRAKING] = 0.0
    # (14), (16a): the ramp, governed below the envelope and the pace cap
    target = envelope if envelope < dt_tab.speed_cap_m_s else dt_tab.speed_cap_m_s
    return governed_throttle(dt_tab, pedal_state, v, target, dt_s), 0.0


# --------------------------------------------------------------------------- steering (10)


@jit
def steer_reset(state: np.ndarray) -> None:
    """Clear the integral and derivative memories of the steering law."""
    state[STEER_INTEGRAL] = 0.0
    state[STEER_PREV_LATERAL] = 0.0
    state[STEER_PREV_HEADING] = 0.0
    state[STEER_HAS_PREV] = 0.0


@jit
def look_ahead_m(dt_tab: DriverTables, speed_m_s: float) -> float:
    """Return the distance to the steering's target point, max(3 m, tla·v) [m] (10)."""
    return max(MIN_LOOK_AHEAD_M, dt_tab.look_ahead_s * speed_m_s)


@jit
def rack_m(dt_tab: DriverTables, steer_state: np.ndarray, lateral_error_m: float,
           heading_error_rad: float, curvature_per_m: float, dt_s: float) -> float:
    """Return the unclipped rack displacement Δrp [m] of (10); updates ``steer_state``.

    Args:
        lateral_error_m: εsc, + left of the centreline [m].
        heading_error_rad: σt − σv at the look-ahead point, + when the road heads left of
            the car [rad].
        curvature_per_m: κ = 1/Rturn for the feed-forward, + for a left turn [1/m].
        dt_s: the step [s] of the integral and the derivatives.
    """
    lim = dt_tab.integral_limit_m_s
    integral = max(-lim, min(lim, steer_state[STEER_INTEGRAL] + lateral_error_m * dt_s))
    if steer_state[STEER_HAS_PREV] != 0.0:
        d_lat = (lateral_error_m - steer_state[STEER_PREV_LATERAL]) / dt_s
        d_head = (heading_error_rad - steer_state[STEER_PREV_HEADING]) / dt_s
    else:
        d_lat = 0.0
        d_head = 0.0
    steer_state[STEER_INTEGRAL] = integral
    steer_state[STEER_PREV_LATERAL] = lateral_error_m
    steer_state[STEER_PREV_HEADING] = heading_error_rad
    steer_state[STEER_HAS_PREV] = 1.0
    # left of the line (+) -> steer right (+ rack)
    pid = (dt_tab.lateral_kp_m_per_m * lateral_error_m + dt_tab.lateral_ki_m_per_m_s * integral
           + dt_tab.lateral_kd_m_s_per_m * d_lat)
    # road heading left of the car's (σt − σv > 0) -> steer left (− rack)
    pd = -(dt_tab.heading_kp_m_per_rad * heading_error_rad + dt_tab.heading_kd_m_s_per_rad * d_head)
    # fR,sc: the Ackermann angle L·κ of the current curvature as rack travel
    ff = -dt_tab.wheelbase_m * curvature_per_m / dt_tab.steering_ratio_rad_per_m
    return pid + pd + ff
