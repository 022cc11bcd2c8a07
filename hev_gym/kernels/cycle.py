"""The drive-cycle step, compiled: follower, gearbox, powertrain, 1-D chassis, booking.

One env step of a car of ``HEVCycle-v0`` is ``n_inner`` sub-steps of ``dt``:

1. the pedal: the agent's, or the cycle follower's (feed-forward me·Δv*/Δt + Rx (9) +
   Daero (96) and a PI on the speed error, with anti-windup; ``hev_gym.sim.cycle_driver``);
2. the gearbox: a running 0.1 s shift counts down, else the schedule reads the pedal
   (:func:`~hev_gym.kernels.powertrain.shift_step`);
3. the powertrain (:func:`~hev_gym.kernels.powertrain.solve_at_limits`), read at the
   sub-step's predicted mean wheel speed v + ½·a·Δt (the chassis's work is F·v̄·Δt, so a
   powertrain read at the start speed would deliver less power than the chassis absorbs:
   an O(Δt) audit error; the predictor makes it O(Δt²)); where the prediction misses the
   chassis's mean speed by more than :data:`CORRECTOR_TOL_M_S` (a jump in the pedal), it
   is read once more at that speed;
4. the 1-D chassis (1) (:func:`hev_gym.kernels.chassis.longitudinal_step`) with the effective mass (90) of the engaged gear (the ETM's alone
   when the engine is declutched), linearly implicit drag and Coulomb brakes and rolling
   resistance that only do what stopping needs;
5. the energy audit's bookings (SPEC §9).

Once per env step: the A-ECMS split (22) when the split is not given, s adapted every
Δt by (24), the steady motor temperatures (143)-(147), the path limits of the next step
and the empty-tank check (85).

A car's state is one row of a float64 matrix (columns :data:`STATE_FIELDS`, ``S_*`` the
indices; whole numbers and flags are stored as floats) and its energies one row of
another (:data:`ENERGY_FIELDS`). :func:`cycle_step` runs every car; with ``parallel``
it spreads them over the cores (``prange``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hev_gym.core.constants import RAD_S_TO_RPM
from hev_gym.kernels import chassis as kch
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.jit import jit, parallel_jit, prange
from hev_gym.kernels.rewards import RewardWeights, reward_terms

if TYPE_CHECKING:
    from hev_gym.components.vehicle import Vehicle
    from hev_gym.kernels.tables import PowertrainTables
    from hev_gym.sim.chassis.longitudinal import LongitudinalChassis
    from hev_gym.sim.cycle_driver import CycleFollower
    from hev_gym.sim.cycles import DriveCycle

STATE_FIELDS = (
    "sub_steps",
    "t_s",
    "speed_m_s",
    "accel_m_s2",
    "distance_m",
    "integral_m",
    "gear",
    "target_gear",
    "shift_timer_s",
    "soc",
    "fuel_used_kg",
    "s",
    "s_prev",
    "s_prev2",
    "since_adapt_s",
    "effective_mass_kg",
    "kinetic_start_J",
    "sq_error_m2_s",
    "fo",
    "failed",
    "throttle",
    "brake",
    "split",
    "engine_torque_Nm",
    "engine_speed_rad_s",
    "motor_torque_Nm",
    "shaft_speed_rad_s",
    "brake_torque_Nm",
    "winding_C",
    "magnet_C",
    "reward_fuel_J",
    "reward_ec_J",
    "reward_sq_error",
    "thermal_max_Nm",
    "electric_max_Nm",
    "electric_min_Nm",
)
"""Columns of a car's state row (units in the names; ``gear``/``target_gear``/``sub_steps``
whole numbers, ``failed`` 0/1; the last three are the path limits at the axle for the
coming step)."""

(
    S_SUB_STEPS, S_T, S_SPEED, S_ACCEL, S_DISTANCE, S_INTEGRAL, S_GEAR, S_TARGET_GEAR,
    S_SHIFT_TIMER, S_SOC, S_FUEL_USED, S_S, S_S_PREV, S_S_PREV2, S_SINCE_ADAPT, S_ME,
    S_KINETIC_START, S_SQ_ERROR, S_FO, S_FAILED, S_THROTTLE, S_BRAKE, S_SPLIT,
    S_ENGINE_TORQUE, S_ENGINE_SPEED, S_MOTOR_TORQUE, S_SHAFT_SPEED, S_BRAKE_TORQUE,
    S_WINDING, S_MAGNET, S_REWARD_FUEL, S_REWARD_EC, S_REWARD_SQ, S_CT_MAX, S_CE_MAX,
    S_CE_MIN,
) = range(len(STATE_FIELDS))
INT_FIELDS = ("sub_steps", "gear", "target_gear")
BOOL_FIELDS = ("failed",)

ENERGY_FIELDS = (
    "fuel",
    "electrochemical",
    "wheel",
    "wheel_positive",
    "regen",
    "loss_ice",
    "loss_clutches",
    "loss_gearbox",
    "loss_differential",
    "loss_etm",
    "loss_vsi",
    "loss_dcdc",
    "loss_battery",
    "chassis_drive",
    "friction_brakes",
    "rolling",
    "drag",
    "driveline_inertia",
)
"""Columns of a car's energy row [J] (the audit's terms; the losses in the order of
``hev_gym.sim.powertrain.LOSS_NAMES``)."""

(
    E_FUEL, E_EC, E_WHEEL, E_WHEEL_POSITIVE, E_REGEN, E_LOSS_ICE, E_LOSS_CLUTCHES,
    E_LOSS_GEARBOX, E_LOSS_DIFFERENTIAL, E_LOSS_ETM, E_LOSS_VSI, E_LOSS_DCDC,
    E_LOSS_BATTERY, E_CHASSIS_DRIVE, E_FRICTION_BRAKES, E_ROLLING, E_DRAG,
    E_DRIVELINE_INERTIA,
) = range(len(ENERGY_FIELDS))

LOG_FIELDS = (
    "wheel_speed_rad_s",
    "soc",
    "throttle",
    "brake",
    "split",
    "gear",
    "accel_m_s2",
    "mass_kg",
)
"""Columns of the optional per-sub-step log: the powertrain's inputs (wheel speed and
SOC at the sub-step's start), the chassis's acceleration and the mass."""

CORRECTOR_TOL_M_S = 0.01
"""When the predicted mean speed of a sub-step misses the chassis's by more than this
[m/s] (the acceleration jumped: a new pedal), the powertrain is read again at the
chassis's mean speed, so that its work and the chassis's agree (SPEC §9 audit)."""

ADAPT_TOLERANCE_S = 1e-12
"""s is adapted when the time since the last adaptation reaches Δt within this."""


class CycleTables(NamedTuple):
    """What the cycle kernels read beside the powertrain tables (units in the names)."""

    wheel_radius_m: float
    # the 1-D chassis (``kernels.chassis.LongitudinalTables``, flat: a parallel kernel
    # takes no nested tables): road loads (2)(9)(96) and effective mass (90)
    rolling_resistance: float
    drag_N_s2_m2: float
    lift_N_s2_m2: float
    gravity_m_s2: float
    coupled_factors: np.ndarray
    declutched_factor: float
    empty_mass_kg: float
    fuel_initial_kg: float
    follower_kp_per_s: float
    follower_ki_per_s2: float
    follower_integral_limit_m: float
    follower_standstill_m_s: float
    max_brake_torque_Nm: float
    cycle_time_s: np.ndarray
    cycle_speed_m_s: np.ndarray
    cycle_duration_s: float


# --------------------------------------------------------------------------- helpers


@jit
def interp(xs: np.ndarray, ys: np.ndarray, x: float) -> float:
    """Return the piecewise-linear ys(x), held at the end values outside [xs0, xsn]."""
    i, t = pk.locate(xs, x)
    return ys[i] + t * (ys[i + 1] - ys[i])


@jit
def longitudinal(ct: CycleTables) -> kch.LongitudinalTables:
    """Return the 1-D chassis tables held in the cycle tables."""
    return kch.LongitudinalTables(
        ct.rolling_resistance, ct.drag_N_s2_m2, ct.lift_N_s2_m2, ct.gravity_m_s2,
        ct.coupled_factors, ct.declutched_factor,
    )


@jit
def mass_kg(ct: CycleTables, fuel_used_kg: float) -> float:
    """Return the vehicle mass with the fuel left [kg] (85)."""
    left = ct.fuel_initial_kg - fuel_used_kg
    return ct.empty_mass_kg + (left if left > 0.0 else 0.0)


@jit
def follower_pedal(
    ct: CycleTables, speed_m_s: float, t_s: float, integral_m: float, mass: float,
    effective_mass_kg: float, drive_max_Nm: float, horizon_s: float,
) -> tuple[float, float]:
    """Return (pedal ∈ [-1, 1], the next ∫e dt [m]) of the cycle follower for a horizon.

    Feed-forward me·(v*(t + Δt) − v*(t))/Δt + Rx (9) + Daero (96) (no road load when car
    and target stand still) plus me·(kP·e + kI·∫e dt); a torque over the full-scale drive
    Ce,Max + Ct,Max (Fig. 18) or over the brake torque at kb = 1. Anti-windup: the
    integral holds while the pedal is saturated in the error's direction; at rest
    (car and target stopped) the pedal and the integral are 0.
    """
    v = speed_m_s if speed_m_s > 0.0 else 0.0
    target = interp(ct.cycle_time_s, ct.cycle_speed_m_s, t_s)
    target_next = interp(ct.cycle_time_s, ct.cycle_speed_m_s, t_s + horizon_s)
    still = ct.follower_standstill_m_s
    err = target - v
    accel = (target_next - target) / horizon_s
    moving = v > still or target_next > still
    lt = longitudinal(ct)
    road = kch.road_rolling(lt, mass, v) + kch.aero_drag(lt.drag_N_s2_m2, v) if moving else 0.0
    me = effective_mass_kg
    force = me * accel + road
    force = force + me * (ct.follower_kp_per_s * err + ct.follower_ki_per_s2 * integral_m)
    torque = force * ct.wheel_radius_m
    full = drive_max_Nm if drive_max_Nm > 1e-9 else 1e-9
    raw = torque / full if torque >= 0.0 else torque / ct.max_brake_torque_Nm
    pedal = -1.0 if raw < -1.0 else (1.0 if raw > 1.0 else raw)
    saturated = (raw >= 1.0 and err > 0.0) or (raw <= -1.0 and err < 0.0)
    nxt = integral_m if saturated else integral_m + err * horizon_s
    lim = ct.follower_integral_limit_m
    nxt = -lim if nxt < -lim else (lim if nxt > lim else nxt)
    if v <= still and target <= still and target_next <= still:
        return 0.0, 0.0
    return pedal, nxt


@jit
def predicted_wheel_speed(ct: CycleTables, S: np.ndarray, c: int, dt: float) -> float:
    """Return the wheel speed [rad/s] the powertrain is read at for a sub-step of car c:
    the predicted mean speed v + ½·a·Δt with the last sub-step's acceleration."""
    v_mid = S[c, S_SPEED] + 0.5 * S[c, S_ACCEL] * dt
    return (v_mid if v_mid > 0.0 else 0.0) / ct.wheel_radius_m


@jit
def store_limits(pt: PowertrainTables, ct: CycleTables, S: np.ndarray, c: int, dt: float) -> None:
    """Store the path limits at car c's state for its coming sub-step (S_CT_MAX..S_CE_MIN)."""
    lim = pk.path_limits(pt, int(S[c, S_GEAR]), predicted_wheel_speed(ct, S, c, dt), S[c, S_SOC], dt)
    S[c, S_CT_MAX] = lim.thermal_max_Nm
    S[c, S_CE_MAX] = lim.electric_max_Nm
    S[c, S_CE_MIN] = lim.electric_min_Nm


# --------------------------------------------------------------------------- one car


@jit
def aecms_decision(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, c: int, throttle: float,
    follow: bool, dt_env: float, dt: float, costs: np.ndarray,
) -> float:
    """Return car c's A-ECMS split u* (22) for the coming env step: at its state, with the
    given throttle or (``follow``) the follower's over the whole env step."""
    if follow:
        throttle, _ = follower_pedal(
            ct, S[c, S_SPEED], S[c, S_T], S[c, S_INTEGRAL], mass_kg(ct, S[c, S_FUEL_USED]),
            S[c, S_ME], S[c, S_CT_MAX] + S[c, S_CE_MAX], dt_env,
        )
    k = throttle if throttle > 0.0 else 0.0
    w = predicted_wheel_speed(ct, S, c, dt)
    return pk.aecms_split(pt, int(S[c, S_GEAR]), w, k, S[c, S_SOC], S[c, S_S], dt, costs)


@jit
def _sub_step(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, E: np.ndarray, c: int,
    pedal_cmd: float, follow: bool, u: float, dt: float, flows: np.ndarray,
    log: np.ndarray, i_log: int,
) -> None:
    v = S[c, S_SPEED]
    soc = S[c, S_SOC]
    w = predicted_wheel_speed(ct, S, c, dt)
    # gear: a running shift counts down (the schedule reads the pedal, below)
    gear = int(S[c, S_GEAR])
    target = int(S[c, S_TARGET_GEAR])
    timer = S[c, S_SHIFT_TIMER]
    shifting = timer > 0.0
    if shifting:
        timer -= dt
        if timer <= pk.SHIFT_DONE_S:
            timer = 0.0
            gear = target
    lim = pk.path_limits(pt, gear, w, soc, dt)
    mass = mass_kg(ct, S[c, S_FUEL_USED])
    if follow:
        pedal, integral = follower_pedal(
            ct, v, S[c, S_T], S[c, S_INTEGRAL], mass, S[c, S_ME], lim.thermal_max_Nm + lim.electric_max_Nm, dt
        )
        S[c, S_INTEGRAL] = integral
    else:
        pedal = pedal_cmd
    k = pedal if pedal > 0.0 else 0.0
    kb = -pedal if pedal < 0.0 else 0.0
    if not shifting:
        new = pk.schedule_gear(pt, gear, pt.diff_ratio * w, 0.0 if kb > 0.0 else k, kb)
        if new != gear:
            target = new
            timer = pt.shift_time_s
    S[c, S_GEAR] = gear
    S[c, S_TARGET_GEAR] = target
    S[c, S_SHIFT_TIMER] = timer
    lt = longitudinal(ct)
    re = ct.wheel_radius_m
    for attempt in range(2):
        pk.solve_at_limits(pt, lim, gear, w, k, kb, u, soc, dt, flows)
        # (90) in the engaged gear; the ETM alone when the engine is declutched
        on = flows[pk.F_ENGINE_ON] > 0.0
        me = (lt.coupled_factors[gear - 1] if on else lt.declutched_factor) * mass
        friction_Nm = 2.0 * (flows[pk.F_FRONT_BRAKE] + flows[pk.F_REAR_BRAKE])
        v1, a1, drive_J, brake_J, rolling_J, drag_J = kch.longitudinal_step(
            lt, v, flows[pk.F_AXLE_TORQUE] / re, friction_Nm / re, mass, me, dt
        )
        # corrector: where the acceleration jumped (a new pedal), the predicted mean speed
        # missed the step's; read the powertrain once more at the step's own mean speed
        w_mid = 0.5 * (v + v1) / re
        if attempt == 1 or abs(w_mid - w) * re <= CORRECTOR_TOL_M_S:
            break
        w = w_mid
        lim = pk.path_limits(pt, gear, w, soc, dt)
    E[c, E_DRIVELINE_INERTIA] += 0.5 * (me - S[c, S_ME]) * v * v
    if log.shape[1] > 0:
        log[c, i_log, 0] = w
        log[c, i_log, 1] = soc
        log[c, i_log, 2] = k
        log[c, i_log, 3] = kb
        log[c, i_log, 4] = u
        log[c, i_log, 5] = gear
        log[c, i_log, 6] = (v1 - v) / dt
        log[c, i_log, 7] = mass
    # -- the audit: powertrain flows at the predicted mean speed, chassis work at v̄
    fuel = flows[pk.F_FUEL_RATE]
    p_wheel = flows[pk.F_AXLE_TORQUE] * w
    E[c, E_FUEL] += pt.lhv_J_kg * fuel * dt
    E[c, E_EC] += flows[pk.F_EC_POWER] * dt
    E[c, E_WHEEL] += p_wheel * dt
    E[c, E_WHEEL_POSITIVE] += (p_wheel if p_wheel > 0.0 else 0.0) * dt
    E[c, E_REGEN] += flows[pk.F_REGEN] * w * dt
    for j in range(8):
        E[c, E_LOSS_ICE + j] += flows[pk.F_LOSS_ICE + j] * dt
    E[c, E_CHASSIS_DRIVE] += drive_J
    E[c, E_FRICTION_BRAKES] += brake_J
    E[c, E_ROLLING] += rolling_J
    E[c, E_DRAG] += drag_J
    # -- state
    S[c, S_SOC] = flows[pk.F_SOC_NEXT]
    S[c, S_FUEL_USED] = S[c, S_FUEL_USED] + fuel * dt
    S[c, S_DISTANCE] = S[c, S_DISTANCE] + 0.5 * (v + v1) * dt
    S[c, S_SPEED] = v1
    S[c, S_ACCEL] = a1
    S[c, S_SUB_STEPS] += 1.0
    t = S[c, S_SUB_STEPS] * dt  # counted, not summed: no drift over a long cycle
    S[c, S_T] = t
    err = v1 - interp(ct.cycle_time_s, ct.cycle_speed_m_s, t)
    S[c, S_SQ_ERROR] = S[c, S_SQ_ERROR] + err * err * dt
    S[c, S_ME] = me
    S[c, S_THROTTLE] = k
    S[c, S_BRAKE] = kb
    S[c, S_SPLIT] = u
    S[c, S_ENGINE_TORQUE] = flows[pk.F_ENGINE_TORQUE]
    S[c, S_ENGINE_SPEED] = flows[pk.F_ENGINE_SPEED]
    S[c, S_MOTOR_TORQUE] = flows[pk.F_MOTOR_TORQUE]
    S[c, S_SHAFT_SPEED] = flows[pk.F_SHAFT_SPEED]
    S[c, S_BRAKE_TORQUE] = friction_Nm


@jit
def car_step(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, E: np.ndarray, c: int,
    pedal: float, split: float, follow: bool, aecms: bool, n_inner: int, dt_env: float,
    dt: float, flows: np.ndarray, costs: np.ndarray, log: np.ndarray,
) -> None:
    """Advance car c by one env step of ``n_inner`` sub-steps of ``dt`` (module docstring).

    ``follow``: the follower drives (``pedal`` unused); ``aecms``: A-ECMS splits (once
    per env step, with the agent's throttle or the follower's), else ``split`` is held.
    """
    if aecms:
        u = aecms_decision(pt, ct, S, c, pedal, follow, dt_env, dt, costs)
    else:
        u = -1.0 if split < -1.0 else (1.0 if split > 1.0 else split)
    for i in range(n_inner):
        _sub_step(pt, ct, S, E, c, pedal, follow, u, dt, flows, log, i)
    # (24): s adapted every Δt of simulated time
    S[c, S_SINCE_ADAPT] += dt_env
    if S[c, S_SINCE_ADAPT] >= pt.psd_adapt_period_s - ADAPT_TOLERANCE_S:
        new_s = pk.adapt_equivalence_factor(pt, S[c, S_S_PREV], S[c, S_S_PREV2], S[c, S_SOC])
        S[c, S_S_PREV2] = S[c, S_S_PREV]
        S[c, S_S_PREV] = new_s
        S[c, S_S] = new_s
        S[c, S_SINCE_ADAPT] = 0.0
    # steady-state temperatures (§8) and the path limits for the next step
    S[c, S_WINDING], S[c, S_MAGNET] = pk.motor_temperatures_C(
        pt, S[c, S_MOTOR_TORQUE], S[c, S_SHAFT_SPEED]
    )
    store_limits(pt, ct, S, c, dt)
    if ct.fuel_initial_kg - S[c, S_FUEL_USED] <= 0.0:
        S[c, S_FAILED] = 1.0


# --------------------------------------------------------------------------- batches


@jit
def cycle_step(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, E: np.ndarray, pedal: np.ndarray,
    split: np.ndarray, follow: bool, aecms: bool, n_inner: int, dt_env: float, dt: float,
    log: np.ndarray,
) -> None:
    """Advance every car (rows of S and E) by one env step, one after the other.

    ``pedal``/``split``: (N,) commands (read only where ``follow``/``aecms`` is False);
    ``log``: (N, n_inner, len(LOG_FIELDS)) to record the sub-steps, or (N, 0, 0).
    """
    flows = np.empty(pk.N_FLOWS)
    costs = np.empty(pt.split_grid.shape[0])
    for c in range(S.shape[0]):
        car_step(pt, ct, S, E, c, pedal[c], split[c], follow, aecms, n_inner, dt_env, dt,
                 flows, costs, log)


@parallel_jit
def cycle_step_parallel(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, E: np.ndarray, pedal: np.ndarray,
    split: np.ndarray, follow: bool, aecms: bool, n_inner: int, dt_env: float, dt: float,
    log: np.ndarray,
) -> None:
    """:func:`cycle_step` with the cars spread over the cores (``prange``)."""
    for c in prange(S.shape[0]):
        flows = np.empty(pk.N_FLOWS)
        costs = np.empty(pt.split_grid.shape[0])
        car_step(pt, ct, S, E, c, pedal[c], split[c], follow, aecms, n_inner, dt_env, dt,
                 flows, costs, log)


@jit
def follower_pedals(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, horizon_s: float, out: np.ndarray
) -> None:
    """Write each car's follower pedal for the coming horizon into ``out`` (pure: the
    integral is not advanced), with the stored path limits as the full scale."""
    for c in range(S.shape[0]):
        out[c], _ = follower_pedal(
            ct, S[c, S_SPEED], S[c, S_T], S[c, S_INTEGRAL], mass_kg(ct, S[c, S_FUEL_USED]),
            S[c, S_ME], S[c, S_CT_MAX] + S[c, S_CE_MAX], horizon_s,
        )


@jit
def aecms_splits(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, throttle: np.ndarray,
    follow: bool, dt_env: float, dt: float, out: np.ndarray,
) -> None:
    """Write each car's A-ECMS split u* for the coming env step into ``out`` (pure)."""
    costs = np.empty(pt.split_grid.shape[0])
    for c in range(S.shape[0]):
        out[c] = aecms_decision(pt, ct, S, c, throttle[c], follow, dt_env, dt, costs)


@jit
def reset_cars(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, E: np.ndarray, mask: np.ndarray,
    soc_init: float, s_init: float, dt: float,
) -> None:
    """Put the cars where ``mask`` is True at the start of the cycle: gear 1, speed v*(0),
    full tank, SOC ``soc_init``, s = ``s_init``, energies 0, the limits of that state."""
    v0 = interp(ct.cycle_time_s, ct.cycle_speed_m_s, 0.0)
    me0 = ct.declutched_factor * mass_kg(ct, 0.0)
    for c in range(S.shape[0]):
        if not mask[c]:
            continue
        for j in range(S.shape[1]):
            S[c, j] = 0.0
        for j in range(E.shape[1]):
            E[c, j] = 0.0
        S[c, S_SPEED] = v0
        S[c, S_GEAR] = 1.0
        S[c, S_TARGET_GEAR] = 1.0
        S[c, S_SOC] = soc_init
        S[c, S_S] = s_init
        S[c, S_S_PREV] = s_init
        S[c, S_S_PREV2] = s_init
        S[c, S_ME] = me0
        S[c, S_KINETIC_START] = 0.5 * me0 * v0 * v0
        w0 = v0 / ct.wheel_radius_m
        S[c, S_SHAFT_SPEED] = pt.diff_ratio * w0
        S[c, S_WINDING], S[c, S_MAGNET] = pk.motor_temperatures_C(pt, 0.0, pt.diff_ratio * w0)
        store_limits(pt, ct, S, c, dt)


def cycle_tables(
    vehicle: Vehicle, cycle: DriveCycle, chassis: LongitudinalChassis, follower: CycleFollower,
    max_brake_torque_Nm: float,
) -> CycleTables:
    """Return the :class:`CycleTables` of a built vehicle on a drive cycle, from its 1-D
    chassis (``LongitudinalChassis``) and follower (``CycleFollower``)."""
    return CycleTables(
        wheel_radius_m=float(chassis.wheel_radius_m),
        **kch.longitudinal_tables(chassis.design)._asdict(),
        empty_mass_kg=float(vehicle.mass_without_fuel_kg),
        fuel_initial_kg=float(vehicle.fuel_tank.initial_mass_kg),
        follower_kp_per_s=float(follower.kp_per_s),
        follower_ki_per_s2=float(follower.ki_per_s2),
        follower_integral_limit_m=float(follower.design.integral_limit_m),
        follower_standstill_m_s=float(follower.design.standstill_m_s),
        max_brake_torque_Nm=float(max_brake_torque_Nm),
        cycle_time_s=np.ascontiguousarray(cycle.time_s, dtype=np.float64),
        cycle_speed_m_s=np.ascontiguousarray(cycle.speed_m_s, dtype=np.float64),
        cycle_duration_s=float(cycle.duration_s),
    )


__all__ = [
    "ENERGY_FIELDS",
    "LOG_FIELDS",
    "STATE_FIELDS",
    "INFO_FIELDS",
    "CycleTables",
    "aecms_splits",
    "cycle_step",
    "cycle_step_parallel",
    "cycle_tables",
    "follower_pedals",
    "OBS_SLOTS",
    "info_rows",
    "observe_rows",
    "reward_rows",
    "reset_cars",
]


# --------------------------------------------------------------------------- readouts

INFO_FIELDS = (
    "t_s",
    "distance_m",
    "speed_kmh",
    "target_speed_kmh",
    "speed_error_kmh",
    "speed_rmse_kmh",
    "accel_m_s2",
    "gear",
    "soc",
    "fuel_g",
    "Et_J",
    "Ee_J",
    "FO",
    "ice_torque_Nm",
    "ice_rpm",
    "etm_torque_Nm",
    "etm_rpm",
    "brake_torque_Nm",
    "regen_J",
    "winding_C",
    "magnet_C",
    "esp_active",
    "x_m",
    "y_m",
    "throttle_pedal",
    "brake_pedal",
    "split",
    "equivalence_factor",
)
"""Columns of :func:`info_rows` (units in the names; ``gear`` whole, ``esp_active`` 0/1)."""

OBS_SLOTS = (
    *pk.SHARED_OBS_SLOTS,
    "target_speed_m_s",
    "target_accel_m_s2",
    "speed_error_m_s",
    "cycle_progress",
    "follower_pedal",
    "preview_speed_m_s",
)
"""The raw quantities :func:`observe_rows` writes, by slot (``O_*``; units in the names):
speed and acceleration (last sub-step), SOC and its offset from SOCref, the pedals, gear,
engine speed over its maximum, the path limits Ct,Max and Ce,Max at the axle [kN·m], the
winding and magnet temperatures over their limits, the target speed and its acceleration
over the env step, the speed error (target − speed), t/T (≤ 1), the follower's pedal for
the coming step; from :data:`O_PREVIEW` on, the target speed at each preview time ahead."""
(
    O_SPEED, O_ACCEL, O_SOC, O_SOC_ERROR, O_THROTTLE_PEDAL, O_BRAKE_PEDAL, O_GEAR, O_ICE_SPEED_FRAC,
    O_THERMAL_MAX, O_ELECTRIC_MAX, O_WINDING_FRAC, O_MAGNET_FRAC, O_TARGET_SPEED,
    O_TARGET_ACCEL, O_SPEED_ERROR, O_PROGRESS, O_FOLLOWER_PEDAL, O_PREVIEW,
) = range(len(OBS_SLOTS))


@jit
def observe_rows(
    pt: PowertrainTables, ct: CycleTables, S: np.ndarray, preview_s: np.ndarray,
    slots: np.ndarray, scale: np.ndarray, dt_env: float, max_engine_speed_rad_s: float,
    winding_limit_C: float, magnet_limit_C: float, out: np.ndarray,
) -> None:
    """Write each car's observation into a row of ``out``: entry j is the raw quantity at
    slot ``slots[j]`` (:data:`OBS_SLOTS`; the preview's from :data:`O_PREVIEW`) × ``scale[j]``,
    clipped to [-10, 10]; an entry with slot < 0 (read outside the kernel) is 0."""
    xs = ct.cycle_time_s
    ys = ct.cycle_speed_m_s
    raw = np.empty(O_PREVIEW + preview_s.shape[0])
    for c in range(S.shape[0]):
        t = S[c, S_T]
        v = S[c, S_SPEED]
        target = interp(xs, ys, t)
        prog = t / ct.cycle_duration_s
        raw[O_SPEED] = v
        raw[O_ACCEL] = S[c, S_ACCEL]
        raw[O_TARGET_SPEED] = target
        raw[O_TARGET_ACCEL] = (interp(xs, ys, t + dt_env) - target) / dt_env
        raw[O_SPEED_ERROR] = target - v
        raw[O_SOC] = S[c, S_SOC]
        raw[O_SOC_ERROR] = S[c, S_SOC] - pt.psd_soc_ref
        raw[O_THROTTLE_PEDAL] = S[c, S_THROTTLE]
        raw[O_BRAKE_PEDAL] = S[c, S_BRAKE]
        raw[O_GEAR] = S[c, S_GEAR]
        raw[O_ICE_SPEED_FRAC] = S[c, S_ENGINE_SPEED] / max_engine_speed_rad_s
        raw[O_THERMAL_MAX] = S[c, S_CT_MAX] / 1000.0
        raw[O_ELECTRIC_MAX] = S[c, S_CE_MAX] / 1000.0
        raw[O_WINDING_FRAC] = S[c, S_WINDING] / winding_limit_C
        raw[O_MAGNET_FRAC] = S[c, S_MAGNET] / magnet_limit_C
        raw[O_PROGRESS] = prog if prog < 1.0 else 1.0
        raw[O_FOLLOWER_PEDAL], _ = follower_pedal(  # what the follower presses next step
            ct, v, t, S[c, S_INTEGRAL], mass_kg(ct, S[c, S_FUEL_USED]), S[c, S_ME],
            S[c, S_CT_MAX] + S[c, S_CE_MAX], dt_env,
        )
        for p in range(preview_s.shape[0]):
            raw[O_PREVIEW + p] = interp(xs, ys, t + preview_s[p])
        for j in range(out.shape[1]):
            if slots[j] < 0:
                out[c, j] = 0.0
                continue
            x = raw[slots[j]] * scale[j]
            out[c, j] = -10.0 if x < -10.0 else (10.0 if x > 10.0 else x)


@jit
def info_rows(ct: CycleTables, S: np.ndarray, E: np.ndarray, out: np.ndarray) -> None:
    """Write each car's info values (:data:`INFO_FIELDS`) into a row of ``out``."""
    for c in range(S.shape[0]):
        t = S[c, S_T]
        v = S[c, S_SPEED]
        target = interp(ct.cycle_time_s, ct.cycle_speed_m_s, t)
        o = out[c]
        o[0] = t
        o[1] = S[c, S_DISTANCE]
        o[2] = v * 3.6
        o[3] = target * 3.6
        o[4] = (v - target) * 3.6
        o[5] = np.sqrt(S[c, S_SQ_ERROR] / (t if t > 1e-12 else 1e-12)) * 3.6 if t > 0.0 else 0.0
        o[6] = S[c, S_ACCEL]
        o[7] = S[c, S_GEAR]
        o[8] = S[c, S_SOC]
        o[9] = S[c, S_FUEL_USED] * 1000.0
        o[10] = E[c, E_FUEL]
        o[11] = E[c, E_EC]
        o[12] = S[c, S_FO]
        o[13] = S[c, S_ENGINE_TORQUE]
        o[14] = S[c, S_ENGINE_SPEED] * RAD_S_TO_RPM
        o[15] = S[c, S_MOTOR_TORQUE]
        o[16] = S[c, S_SHAFT_SPEED] * RAD_S_TO_RPM
        o[17] = S[c, S_BRAKE_TORQUE]
        o[18] = E[c, E_REGEN]
        o[19] = S[c, S_WINDING]
        o[20] = S[c, S_MAGNET]
        o[21] = 0.0  # no ESP on a 1-D chassis
        o[22] = S[c, S_DISTANCE]
        o[23] = 0.0
        o[24] = S[c, S_THROTTLE]
        o[25] = S[c, S_BRAKE]
        o[26] = S[c, S_SPLIT]
        o[27] = S[c, S_S]


@jit
def reward_rows(
    ct: CycleTables, S: np.ndarray, E: np.ndarray, w: RewardWeights, terminated: np.ndarray,
    dt_env: float, soc_init: float, pack_energy_J: float, total_m: float, out: np.ndarray,
) -> None:
    """Write each car's reward terms of the env step just taken into a row of ``out``
    (:data:`hev_gym.kernels.rewards.TERM_FIELDS`, :func:`hev_gym.kernels.rewards.reward_terms`)
    and book them (the energies and tracking error rewarded so far, FO).

    A car fails (the failure term) when it ends on ``fuel_empty``; its progress is the
    share of the cycle's time done.
    """
    for c in range(S.shape[0]):
        t = S[c, S_T]
        progress = t / ct.cycle_duration_s
        progress = progress if progress < 1.0 else 1.0
        failed = S[c, S_FAILED] != 0.0 and terminated[c]
        S[c, S_FO] = reward_terms(
            w, dt_env, S[c, S_REWARD_FUEL], S[c, S_REWARD_EC], E[c, E_FUEL], E[c, E_EC],
            S[c, S_SQ_ERROR] - S[c, S_REWARD_SQ], t, S[c, S_SOC] - soc_init, pack_energy_J,
            S[c, S_DISTANCE], total_m, progress, terminated[c], failed, out[c],
        )
        S[c, S_REWARD_FUEL] = E[c, E_FUEL]
        S[c, S_REWARD_EC] = E[c, E_EC]
        S[c, S_REWARD_SQ] = S[c, S_SQ_ERROR]
