"""The chassis, compiled: 1-D road loads and step, the point single-track step, and the
MuJoCo chassis's tyre and aero forces with its physics-step loop.

The physics and the integration schemes are described where the chassis live
(``hev_gym.sim.chassis.longitudinal``, ``point`` and ``mujoco_chassis``); this module is
their one runtime copy. The tyre is ``hev_gym.kernels.tire``.

Aerodynamics (96)-(99): ``aero_drag(k, v) = k·v·|v|`` is the drag (96) + the add-on's
induced drag (99) with k = ½ρ0·(Cx·Sx + Cx,add·Sadd), and the side force (97) with
k = ½ρ0·Cy·Sy; the lift (98) is kl·vx², the add-on's pitch moment −xL·kl,add·vx².

1-D longitudinal chassis (thesis (1), (2), (9), (90), (96)), plain floats, for the cycle
env's compiled step loop (``LongitudinalTables`` from :func:`longitudinal_tables`):

- ``effective_mass_factor(diff_ratio, gear_ratio)``: me/m = 1.04 + 0.0025·(idiff·ig)² (90);
- ``wheel_load(lt, mass_kg, v) -> N``: ΣWi = max(m·g − kl·v², 0) (2);
- ``road_rolling(lt, mass_kg, v) -> N``: Rx = ϕ·ΣWi (9);
- ``aero_drag(lt.drag_N_s2_m2, v) -> N``: Daero (96) + (99);
- ``longitudinal_step(lt, v, drive_force_N, brake_force_N, mass_kg, effective_mass_kg, dt)
  -> (v_next, accel, drive_J, brake_J, rolling_J, drag_J)``: one exact semi-implicit step,
  ``drive_J == ½·me·(v_next² − v²) + brake_J + rolling_J + drag_J`` to float rounding;
- ``longitudinal_step_detail(...)``: the same step with the applied forces, the stop flag
  and the kinetic change (the twelve fields of ``LongitudinalStep``).

Point chassis (``point_step``): advances a flat float64 state (indices ``P_*``; see
``POINT_STATE``) by n physics steps of ``PointTables.physics_dt_s`` under constant wheel
torques, booking the energies; callable from other compiled code.

MuJoCo chassis (``mujoco_substeps``): per physics step, reads ``qpos``/``qvel``, writes the
tyre, aero and anti-roll forces into ``xfrc_applied``/``qfrc_applied`` and calls MuJoCo's C
``mj_step`` through a function pointer passed in, so the whole loop runs compiled; then
books the step's work for the energy audit (``mujoco_audit_power``).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hev_gym.kernels.jit import jit
from hev_gym.kernels.tire import (
    TireTables,
    coefficients_lookup,
    combined_slip,
    rolling_resistance,
    vertical_force,
)

# --------------------------------------------------------------------------- aero (96)-(99)


@jit
def aero_drag(k: float, v: float) -> float:
    """Return the resisting force k·v·|v| [N] of (96)(99) (drag) or (97) (side force)."""
    return k * v * abs(v)


@jit
def ackermann_angles_rad(rack_m: float, steering_ratio_rad_per_m: float, wheelbase_m: float,
                         track_m: float) -> tuple[float, float]:
    """Return the (left, right) front road-wheel angles [rad] (> 0 left) for a rack travel.

    The rack sets the mean (bicycle) angle δ0 = −ratio·Δrp (Δrp > 0 is a right turn,
    §14.2). Ackermann geometry puts both wheel axes through one centre on the rear-axle
    line at R = L/tan δ0 from the car's centreline, so tan δ = L/(R ∓ wv/2):
    ``tan δl = L·tan δ0/(L − wv/2·tan δ0)``, ``tan δr = L·tan δ0/(L + wv/2·tan δ0)``.
    The inner wheel steers more; δ0 = 0 gives exactly 0.
    """
    t0 = math.tan(-steering_ratio_rad_per_m * rack_m)
    lt = wheelbase_m * t0
    half = 0.5 * track_m * t0
    return math.atan2(lt, wheelbase_m - half), math.atan2(lt, wheelbase_m + half)


# --------------------------------------------------------------------------- 1-D chassis


class LongitudinalTables(NamedTuple):
    """What the 1-D chassis kernels read (``LongitudinalChassisDesign`` fields)."""

    rolling_resistance: float
    drag_N_s2_m2: float
    lift_N_s2_m2: float
    gravity_m_s2: float
    coupled_factors: np.ndarray
    """(n_gears,) me/m of (90) in each gear with the engine coupled."""
    declutched_factor: float
    """me/m of (90) with the engine declutched (ig -> 1: the ETM shaft alone)."""


@jit
def effective_mass_factor(diff_ratio: float, gear_ratio: float) -> float:
    """Return me/m = 1.04 + 0.0025·(idiff·ig)² of (90) [-]."""
    return 1.04 + 0.0025 * (diff_ratio * gear_ratio) ** 2


def longitudinal_tables(design: Any) -> LongitudinalTables:
    """Return the :class:`LongitudinalTables` of a ``LongitudinalChassisDesign``."""
    diff = float(design.diff_ratio)
    return LongitudinalTables(
        rolling_resistance=float(design.rolling_resistance),
        drag_N_s2_m2=float(design.drag_N_s2_m2),
        lift_N_s2_m2=float(design.lift_N_s2_m2),
        gravity_m_s2=float(design.gravity_m_s2),
        coupled_factors=np.array([effective_mass_factor(diff, float(r))
                                  for r in design.gear_ratios]),
        declutched_factor=effective_mass_factor(diff, 1.0),
    )


@jit
def wheel_load(lt: LongitudinalTables, mass_kg: float, speed_m_s: float) -> float:
    """Return ΣWi = m·g − Laero [N] (2) on a flat road (>= 0), Laero = kl·v² (98)."""
    return max(mass_kg * lt.gravity_m_s2 - lt.lift_N_s2_m2 * speed_m_s * speed_m_s, 0.0)


@jit
def road_rolling(lt: LongitudinalTables, mass_kg: float, speed_m_s: float) -> float:
    """Return Rx = ϕ·ΣWi [N] (9) with the loads of (2)."""
    return rolling_resistance(lt.rolling_resistance, wheel_load(lt, mass_kg, speed_m_s))


@jit
def longitudinal_step_detail(lt: LongitudinalTables, speed_m_s: float, drive_force_N: float,
                             brake_force_N: float, mass_kg: float, effective_mass_kg: float,
                             dt_s: float) -> tuple[float, float, bool, float, float, float,
                                                   float, float, float, float, float, float]:
    """Return one step of (1) as (v1, accel, stopped, drive_force_N, brake_force_N,
    rolling_force_N, drag_force_N, drive_J, brake_J, rolling_J, drag_J, kinetic_change_J).

    me·(v1 − v0) = Δt·(F − Fb − Rx − c·v0·v1) (linearly implicit drag); the Coulomb forces
    (brakes, rolling, a braking axle) stop the car but never reverse it: when the free
    update ends below zero they are scaled by the one λ in [0, 1] that stops it exactly.
    Energies at the mean speed (v0 + v1)/2, so that they close exactly.
    """
    v0 = max(speed_m_s, 0.0)
    f = drive_force_N
    fb = max(brake_force_N, 0.0)
    me = effective_mass_kg
    fr = road_rolling(lt, mass_kg, v0)  # (9), load at the start of the step
    c = lt.drag_N_s2_m2
    push = max(f, 0.0)
    regen = max(-f, 0.0)
    opposing = fb + fr + regen
    v_free = (me * v0 + dt_s * (push - opposing)) / (me + dt_s * c * v0)
    stopped = v_free <= 0.0
    v1 = 0.0 if stopped else v_free
    lam = 1.0
    if stopped and opposing > 0.0:
        lam = min(max((push + me * v0 / dt_s) / opposing, 0.0), 1.0)
    f_app = f if f >= 0.0 else lam * f
    fb_app = lam * fb
    fr_app = lam * fr
    drag = c * v0 * v1  # (96) semi-implicit
    work = 0.5 * (v0 + v1) * dt_s
    return (v1, (v1 - v0) / dt_s, stopped, f_app, fb_app, fr_app, drag, f_app * work,
            fb_app * work, fr_app * work, drag * work, me * (v1 - v0) * 0.5 * (v0 + v1))


@jit
def longitudinal_step(lt: LongitudinalTables, speed_m_s: float, drive_force_N: float,
                      brake_force_N: float, mass_kg: float, effective_mass_kg: float,
                      dt_s: float) -> tuple[float, float, float, float, float, float]:
    """Return (v_next, accel, drive_J, brake_J, rolling_J, drag_J) of one step of (1)."""
    r = longitudinal_step_detail(lt, speed_m_s, drive_force_N, brake_force_N, mass_kg,
                                 effective_mass_kg, dt_s)
    return r[0], r[1], r[7], r[8], r[9], r[10]


@jit
def road_loads_many(lt: LongitudinalTables, which: int, mass_kg: np.ndarray,
                    speed_m_s: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out``: which 0 ΣWi (2), 1 Rx (9), 2 Daero (96), 3 Rx + Daero (95)."""
    for i in range(out.size):
        m, v = mass_kg[i], speed_m_s[i]
        if which == 0:
            out[i] = wheel_load(lt, m, v)
        elif which == 1:
            out[i] = road_rolling(lt, m, v)
        elif which == 2:
            out[i] = aero_drag(lt.drag_N_s2_m2, v)
        else:
            out[i] = road_rolling(lt, m, v) + aero_drag(lt.drag_N_s2_m2, v)


@jit
def longitudinal_many(lt: LongitudinalTables, speed_m_s: np.ndarray, drive_force_N: np.ndarray,
                      brake_force_N: np.ndarray, mass_kg: np.ndarray,
                      effective_mass_kg: np.ndarray, dt_s: float, out: np.ndarray) -> None:
    """Fill the (12, n) ``out`` with :func:`longitudinal_step_detail` of each car."""
    for i in range(speed_m_s.size):
        r = longitudinal_step_detail(lt, speed_m_s[i], drive_force_N[i], brake_force_N[i],
                                     mass_kg[i], effective_mass_kg[i], dt_s)
        out[0, i], out[1, i], out[2, i], out[3, i] = r[0], r[1], 1.0 if r[2] else 0.0, r[3]
        out[4, i], out[5, i], out[6, i], out[7, i] = r[4], r[5], r[6], r[7]
        out[8, i], out[9, i], out[10, i], out[11, i] = r[8], r[9], r[10], r[11]


# --------------------------------------------------------------------------- point chassis


class PointTables(NamedTuple):
    """What the point-chassis step reads for one design (``ChassisSetup`` and options)."""

    tire: TireTables
    physics_dt_s: float
    gravity_m_s2: float
    inv_wheelbase_per_m: float
    cg_to_front_m: float
    cg_to_rear_m: float
    cg_height_m: float
    slip_speed_floor_m_s: float
    rolling_resistance: float
    drag_N_s2_m2: float
    """(96) body + (99) add-on induced drag."""
    side_N_s2_m2: float
    """(97)."""
    lift_N_s2_m2: float
    """(98) body + add-on."""
    pitch_N_s2: float
    """Add-on pitch moment per vx² [N·s²], −xL·kl,add (nose-down > 0 here)."""
    rolling_radius_front_m: float
    rolling_radius_rear_m: float
    axle_inertia_front_kgm2: float
    axle_inertia_rear_kgm2: float
    half_track_front_m: float
    half_track_rear_m: float
    yaw_inertia_per_kgm2: float
    """Iz/m = kz² [m²]: Iz follows the mass."""


POINT_STATE = (
    "x_m", "y_m", "yaw_rad", "vx_m_s", "vy_m_s", "yaw_rate_rad_s",
    "wheel_speed_front_rad_s", "wheel_speed_rear_rad_s", "ax_m_s2", "ax_mean_m_s2", "time_s",
    "load_front_N", "load_rear_N", "slip_ratio_front", "slip_ratio_rear",
    "slip_angle_front_rad", "slip_angle_rear_rad",
    "drive_J", "brake_J", "rolling_J", "aero_J", "tyre_slip_J",
    "audit_drive_J", "audit_brake_J", "audit_rolling_J", "audit_slip_longitudinal_J",
    "audit_slip_lateral_J", "audit_aero_J", "audit_torque_split_J", "audit_frame_J",
)
"""The point chassis's flat state, in index order (loads, slips per tyre of the axle;
``ax_m_s2`` the last physics step's, which the next step's loads (4)(5) use;
``ax_mean_m_s2`` the mean over the last call). ``drive_J`` .. ``tyre_slip_J`` are the
energies booked at each physics step's end speeds; the ``audit_*`` energies are booked at
each step's mean velocities, so that they close the kinetic energy exactly (to float
rounding; :func:`point_step`)."""
(P_X, P_Y, P_YAW, P_VX, P_VY, P_R, P_WF, P_WR, P_AX, P_AX_MEAN, P_TIME, P_FZF, P_FZR,
 P_KAPF, P_KAPR, P_ALPF, P_ALPR, P_DRIVE, P_BRAKE, P_ROLLING, P_AERO, P_SLIP) = range(22)
(P_A_DRIVE, P_A_BRAKE, P_A_ROLLING, P_A_SLIP_LONG, P_A_SLIP_LAT, P_A_AERO, P_A_SPLIT,
 P_A_FRAME) = range(22, len(POINT_STATE))
POINT_AUDIT = slice(P_A_DRIVE, P_A_FRAME + 1)
"""The ``audit_*`` entries of :data:`POINT_STATE`."""


@jit
def _point_axle(pt: PointTables, fz: float, vl: float, vt: float, w: float, re: float,
                j: float, td_l: float, td_r: float, tb_l: float, tb_r: float,
                split: bool) -> tuple[float, float, float, float, float, float, float]:
    """Return (ω1, κ, α, Fx, Fy, Cr, F_R − F_L) of one axle (two tyres at Fz each).

    Linearly implicit spin with the Coulomb friction torque Cr (brakes + rolling (9)),
    and the left/right force difference of a torque split bounded by the friction ellipse.
    """
    dt = pt.physics_dt_s
    vreg = pt.slip_speed_floor_m_s
    vden = vl if vl > vreg else (-vl if -vl > vreg else vreg)
    kap = (w * re - vl) / vden
    alp = math.atan(-vt / vden)
    fx0 = fy = dfx = dx = dy = 0.0
    if fz > 0.0:
        co = coefficients_lookup(pt.tire, fz)
        fx0, fy, _, dfx = combined_slip(kap, alp, co, False, False)
        dx, dy = co[1], co[4]
    fx0 *= 2.0  # two tyres
    fy *= 2.0
    td = td_l + td_r
    tb = tb_l + tb_r
    kx = (2.0 * dfx * re / vden) if dfx > 0.0 else 0.0
    jp = j + dt * re * kx
    cap = tb + 2.0 * rolling_resistance(pt.rolling_resistance, fz) * re
    tr = -jp * w / dt - (td - re * fx0)
    stuck = False
    if tr > cap:
        tr = cap
        dw = dt * (td - re * fx0 + tr) / jp
    elif tr < -cap:
        tr = -cap
        dw = dt * (td - re * fx0 + tr) / jp
    else:  # stick: the wheel stops and stays at rest
        dw = -w
        stuck = True
    w1 = 0.0 if stuck else w + dw
    fx = fx0 + kx * dw
    dfr = 0.0
    if split and not stuck and dx > 0.0:
        # F_R − F_L from the wheels' net torques; a rolling wheel's friction torques act
        # with their full capacity against the rotation
        dfr = td_r - td_l
        if tb_r != tb_l:  # cap >= tb > 0 here
            dfr += tr * (tb_r - tb_l) / cap
        dfr /= re
        use = 0.5 * fy / dy
        lim = dx * math.sqrt(1.0 - use * use) if use * use < 1.0 else 0.0
        lim = 2.0 * (lim - 0.5 * abs(fx))
        if lim < 0.0:
            lim = 0.0
        dfr = lim if dfr > lim else (-lim if dfr < -lim else dfr)
    return w1, kap, alp, fx, fy, tr, dfr


@jit
def point_step(pt: PointTables, state: np.ndarray, drive_Nm: np.ndarray, brake_Nm: np.ndarray,
               steer_left_rad: float, steer_right_rad: float, mass_kg: float, n: int) -> bool:
    """Advance ``state`` (``POINT_STATE``) by n physics steps; return whether it is finite.

    drive_Nm, brake_Nm: (4,) FL, FR, RL, RR torques, constant over the n steps. Body:
    semi-implicit Euler; axle loads (4)(5) with the previous step's ax; aero (96)-(99).

    The ``audit_*`` entries book each physics step's work at its mean velocities
    (v̄ = (v0 + v1)/2 of vx, vy, r and each axle's spin), for which ½m·(v1² − v0²) =
    m·v̄·Δv holds exactly: the drive torques Cd·ω̄; the Coulomb friction −Cr·ω̄, split
    into the brakes' share Cb/cap and rolling resistance (9); the tyres'
    longitudinal slip Fx·(Re·ω̄ − v̄l) and lateral slip −Fy·v̄t at each axle's contact
    point; aero −(Daero·v̄x + Fy,aero·v̄y) (96)(97) (lift and pitch do no work on a flat
    road); the yaw moment of the left/right force difference, −r̄·wv/2·(F_R − F_L)
    (``torque_split``: the work a torque split or a single-wheel brake does across the
    wheels' kinematic speed difference); and ``frame``, −m·r·(v̄x·vy0 − v̄y·vx0)·dt, the
    work the explicit rotating-frame terms of the Euler step do (zero in continuous
    time, O(dt) over a run). Drive − the others = Δ(½m(vx² + vy²) + ½Iz·r² +
    Σ½Jaxle·ω²) to float rounding.
    """
    dt = pt.physics_dt_s
    m = mass_kg
    inv_m = 1.0 / m
    inv_iz = 1.0 / (pt.yaw_inertia_per_kgm2 * m)
    mg = m * pt.gravity_m_s2
    inv_l = pt.inv_wheelbase_per_m
    b, c, h = pt.cg_to_front_m, pt.cg_to_rear_m, pt.cg_height_m
    kd, ks, kl, kp_pitch = pt.drag_N_s2_m2, pt.side_N_s2_m2, pt.lift_N_s2_m2, pt.pitch_N_s2
    # single-track front steer: the mean of the Ackermann pair
    delta = 0.5 * (steer_left_rad + steer_right_rad)
    cd, sd = math.cos(delta), math.sin(delta)
    re_f, re_r = pt.rolling_radius_front_m, pt.rolling_radius_rear_m
    j_f, j_r = pt.axle_inertia_front_kgm2, pt.axle_inertia_rear_kgm2
    td_fl, td_fr, td_rl, td_rr = drive_Nm[0], drive_Nm[1], drive_Nm[2], drive_Nm[3]
    tb_fl, tb_fr, tb_rl, tb_rr = brake_Nm[0], brake_Nm[1], brake_Nm[2], brake_Nm[3]
    # left/right differences (torque vectoring, ESP braking) -> yaw moment
    split_f = td_fl != td_fr or tb_fl != tb_fr
    split_r = td_rl != td_rr or tb_rl != tb_rr
    x, y, yaw = state[P_X], state[P_Y], state[P_YAW]
    vx, vy, r = state[P_VX], state[P_VY], state[P_R]
    w_f, w_r = state[P_WF], state[P_WR]
    ax = state[P_AX]
    # energy sums: Σω and Σ|ω| per axle (drive and brake work, the torques are constant
    # over the call; a slipping brake acts with its full torque), Σ Cr·ω
    sum_w_f = sum_w_r = abs_w_f = abs_w_r = e_resist = e_aero = e_slip = 0.0
    ax_sum = 0.0
    # the audit's sums at the steps' mean velocities
    phi = pt.rolling_resistance
    tb_f, tb_r = tb_fl + tb_fr, tb_rl + tb_rr
    td_f, td_r = td_fl + td_fr, td_rl + td_rr
    a_drive = a_brake = a_rolling = a_long = a_lat = a_aero = a_split = a_frame = 0.0
    kap_f = kap_r = alp_f = alp_r = fzf = fzr = 0.0
    for _ in range(n):
        vx0, vy0, r0, w_f0, w_r0 = vx, vy, r, w_f, w_r
        drag = aero_drag(kd, vx)  # (96) + (99)
        side = aero_drag(ks, vy)  # (97)
        vx2 = vx * vx
        lift = kl * vx2  # (98) + add-on
        maero = -kp_pitch * vx2  # thesis Maero, nose-up > 0
        # (4)(5) axle loads at α = 0, per tyre
        fzf = 0.5 * (mg * c - m * ax * h - (maero + drag * h + lift * c)) * inv_l
        fzr = 0.5 * (mg * b + m * ax * h + (maero + drag * h - lift * b)) * inv_l
        if fzf < 0.0:
            fzf = 0.0
        if fzr < 0.0:
            fzr = 0.0
        # front axle at (b, 0), steered by δ
        vfy = vy + r * b
        vl = vx * cd + vfy * sd
        vt = -vx * sd + vfy * cd
        w_f, kap_f, alp_f, fx, fy, tr, dfr = _point_axle(
            pt, fzf, vl, vt, w_f, re_f, j_f, td_fl, td_fr, tb_fl, tb_fr, split_f)
        fby = fx * sd + fy * cd
        sum_fx = fx * cd - fy * sd
        sum_fy = fby
        sum_mz = pt.half_track_front_m * dfr * cd + b * fby
        sum_w_f += w_f
        abs_w_f += abs(w_f)
        e_resist += tr * w_f
        e_slip += fx * (w_f * re_f - vl) - fy * vt
        fx_f, fy_f, tr_f, dfr_f = fx, fy, tr, dfr
        # rear axle at (−c, 0)
        vl = vx
        vt = vy - r * c
        w_r, kap_r, alp_r, fx, fy, tr, dfr = _point_axle(
            pt, fzr, vl, vt, w_r, re_r, j_r, td_rl, td_rr, tb_rl, tb_rr, split_r)
        sum_mz += pt.half_track_rear_m * dfr
        sum_fx += fx
        sum_fy += fy
        sum_mz -= c * fy
        sum_w_r += w_r
        abs_w_r += abs(w_r)
        e_resist += tr * w_r
        e_slip += fx * (w_r * re_r - vl) - fy * vt
        # body, semi-implicit Euler
        ax = (sum_fx - drag) * inv_m  # body-x acceleration of the CG
        e_aero += drag * vx + side * vy
        vx_new = vx + dt * (ax + r * vy)
        vy += dt * ((sum_fy - side) * inv_m - r * vx)
        vx = vx_new
        r += dt * sum_mz * inv_iz
        yaw += dt * r
        cyaw, syaw = math.cos(yaw), math.sin(yaw)
        x += dt * (vx * cyaw - vy * syaw)
        y += dt * (vx * syaw + vy * cyaw)
        ax_sum += ax
        # the audit: every force's work at the step's mean velocities
        vxm, vym, rm = 0.5 * (vx0 + vx), 0.5 * (vy0 + vy), 0.5 * (r0 + r)
        wfm, wrm = 0.5 * (w_f0 + w_f), 0.5 * (w_r0 + w_r)
        a_drive += td_f * wfm + td_r * wrm
        cap = tb_f + 2.0 * rolling_resistance(phi, fzf) * re_f
        share = tb_f / cap if cap > 0.0 else 0.0
        a_brake -= share * tr_f * wfm
        a_rolling -= (1.0 - share) * tr_f * wfm
        cap = tb_r + 2.0 * rolling_resistance(phi, fzr) * re_r
        share = tb_r / cap if cap > 0.0 else 0.0
        a_brake -= share * tr * wrm
        a_rolling -= (1.0 - share) * tr * wrm
        vfy = vym + rm * b
        a_long += (fx_f * (wfm * re_f - (vxm * cd + vfy * sd)) + fx * (wrm * re_r - vxm))
        a_lat -= fy_f * (-vxm * sd + vfy * cd) + fy * (vym - rm * c)
        a_aero += drag * vxm + side * vym
        a_split -= rm * (pt.half_track_front_m * dfr_f * cd + pt.half_track_rear_m * dfr)
        a_frame -= m * r0 * (vxm * vy0 - vym * vx0)
    state[P_X], state[P_Y], state[P_YAW] = x, y, yaw
    state[P_VX], state[P_VY], state[P_R] = vx, vy, r
    state[P_WF], state[P_WR] = w_f, w_r
    state[P_AX] = ax
    state[P_AX_MEAN] = ax_sum / n
    state[P_TIME] += n * dt
    state[P_FZF], state[P_FZR] = fzf, fzr
    state[P_KAPF], state[P_KAPR], state[P_ALPF], state[P_ALPR] = kap_f, kap_r, alp_f, alp_r
    e_brake = (tb_fl + tb_fr) * abs_w_f + (tb_rl + tb_rr) * abs_w_r
    state[P_DRIVE] += (td_f * sum_w_f + td_r * sum_w_r) * dt
    state[P_BRAKE] += e_brake * dt
    state[P_ROLLING] += (-e_resist - e_brake) * dt
    state[P_AERO] += e_aero * dt
    state[P_SLIP] += e_slip * dt
    state[P_A_DRIVE] += a_drive * dt
    state[P_A_BRAKE] += a_brake * dt
    state[P_A_ROLLING] += a_rolling * dt
    state[P_A_SLIP_LONG] += a_long * dt
    state[P_A_SLIP_LAT] += a_lat * dt
    state[P_A_AERO] += a_aero * dt
    state[P_A_SPLIT] += a_split * dt
    state[P_A_FRAME] += a_frame * dt
    return math.isfinite(x + y + yaw + vx + vy + r + w_f + w_r)


# --------------------------------------------------------------------------- MuJoCo chassis


class MujocoTables(NamedTuple):
    """What the MuJoCo chassis's force kernel reads: the design and the model's layout."""

    tire: TireTables
    physics_dt_s: float
    wheel_radius_m: float
    slip_speed_floor_m_s: float
    rolling_resistance: float
    wheel_inertia_kgm2: np.ndarray
    """(4,) spin inertia per wheel [kg·m²] (the implicit spin step)."""
    drag_N_s2_m2: float
    side_N_s2_m2: float
    lift_N_s2_m2: float
    pitch_N_s2: float
    antiroll_front_N_m: float
    """Anti-roll rate over the track squared [N/m] (force per m of travel difference)."""
    antiroll_rear_N_m: float
    attach_m: np.ndarray
    """(4, 3) wheel-centre positions in the chassis frame at q = 0 [m]."""
    spin_dof: np.ndarray
    """(4,) qvel index of each wheel's spin joint (int64, like the three below)."""
    susp_qpos: np.ndarray
    susp_dof: np.ndarray
    steer_qpos: np.ndarray
    """(2,) qpos index of the front knuckles' steer joints."""
    wheel_body: np.ndarray
    """(4,) body index of each wheel (rows of xfrc_applied)."""
    chassis_body: int
    chassis_com_m: np.ndarray
    """(3,) the sprung body's centre of mass in its frame [m] (where xfrc_applied acts)."""
    steer_dof: np.ndarray
    """(2,) qvel index of the front knuckles' steer joints (int64)."""
    susp_damping_Ns_m: np.ndarray
    """(4,) the suspension joints' damping [N·s/m] (MuJoCo integrates it implicitly)."""
    steer_damping_Nms_rad: float
    """The steering servos' velocity gain kv [N·m·s/rad] (implicit, like the damping)."""


Rotation = tuple[tuple[float, ...], tuple[float, float, float]]
"""(R row-major (9), world angular velocity (3)) of :func:`body_rotation`."""

MUJOCO_OUT = ("drive_J", "brake_J", "rolling_J", "aero_J", "tyre_slip_J",
              "load_N[4]", "slip_ratio[4]", "slip_angle_rad[4]", "ax_m_s2", "moved_m",
              "audit_drive_J", "audit_brake_J", "audit_rolling_J",
              "audit_slip_longitudinal_J", "audit_slip_lateral_J", "audit_tyre_radial_J",
              "audit_aero_J", "audit_damper_J", "audit_antiroll_J", "audit_steering_J",
              "audit_limits_J", "audit_torque_split_J")
"""Layout of the MuJoCo kernel's accumulator: energies since reset, the last physics
step's wheel loads, slip ratios and slip angles (FL, FR, RL, RR), then over the last
call the CG's mean acceleration along the heading and the distance it moved; then the
audit's energies since reset (:func:`mujoco_audit_power`)."""
M_AX, M_MOVED = 17, 18
(M_A_DRIVE, M_A_BRAKE, M_A_ROLLING, M_A_SLIP_LONG, M_A_SLIP_LAT, M_A_RADIAL, M_A_AERO,
 M_A_DAMPER, M_A_ANTIROLL, M_A_STEERING, M_A_LIMITS, M_A_SPLIT) = range(19, 31)
MUJOCO_OUT_SIZE = 31
MUJOCO_AUDIT = slice(M_A_DRIVE, M_A_SPLIT + 1)
"""The accumulator's ``audit_*`` entries."""
MUJOCO_AUDIT_NAMES = MUJOCO_OUT[10:]
"""Their names, in order."""

MUJOCO_STATE = ("x_m", "y_m", "yaw_rad", "vx_m_s", "vy_m_s", "yaw_rate_rad_s", "speed_m_s",
                "wheel_speed_rad_s[4]", "steer_angle_rad[2]")
"""Layout of :func:`mujoco_readout`'s output (13 values)."""
MUJOCO_STATE_SIZE = 13


@jit
def body_rotation(qpos: np.ndarray, qvel: np.ndarray) -> Rotation:
    """Return (R row-major as 9 floats (world <- body), world angular velocity (3)).

    R from the free joint's unit quaternion qpos[3:7]; MuJoCo's free-joint angular
    velocity qvel[3:6] is in the body frame, so ω_world = R·ω_body.
    """
    qw, qx, qy, qz = qpos[3], qpos[4], qpos[5], qpos[6]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qw * qz)
    r02 = 2.0 * (qx * qz + qw * qy)
    r10 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qw * qx)
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    wlx, wly, wlz = qvel[3], qvel[4], qvel[5]
    return ((r00, r01, r02, r10, r11, r12, r20, r21, r22),
            (r00 * wlx + r01 * wly + r02 * wlz, r10 * wlx + r11 * wly + r12 * wlz,
             r20 * wlx + r21 * wly + r22 * wlz))


@jit
def wheel_kinematics(mt: MujocoTables, qpos: np.ndarray, qvel: np.ndarray, rot: Rotation,
                     i: int) -> tuple[float, float, float, float, float, float]:
    """Return (centre height, v_long, v_lat, v_z, heading x, heading y) of wheel i.

    Centre = body origin + R·(attachment + suspension travel·z); its velocity from the
    free joint's linear and angular velocity and the slide rate; the heading is the
    wheel's (steered) x axis projected on the road. Camber from body roll is neglected
    (the tyre forces lie in the road plane).
    """
    (r00, r01, r02, r10, r11, r12, r20, r21, r22), (wx, wy, wz) = rot
    ax = mt.attach_m[i, 0]
    ay = mt.attach_m[i, 1]
    az = mt.attach_m[i, 2] + qpos[mt.susp_qpos[i]]
    ox = r00 * ax + r01 * ay + r02 * az
    oy = r10 * ax + r11 * ay + r12 * az
    oz = r20 * ax + r21 * ay + r22 * az
    qd = qvel[mt.susp_dof[i]]
    vcx = qvel[0] + wy * oz - wz * oy + qd * r02
    vcy = qvel[1] + wz * ox - wx * oz + qd * r12
    vcz = qvel[2] + wx * oy - wy * ox + qd * r22
    if i < 2:
        dl = qpos[mt.steer_qpos[i]]
        cdl, sdl = math.cos(dl), math.sin(dl)
        hx = r00 * cdl + r01 * sdl
        hy = r10 * cdl + r11 * sdl
    else:
        hx, hy = r00, r10
    hn = math.sqrt(hx * hx + hy * hy)
    if hn > 0.0:
        hx /= hn
        hy /= hn
    return qpos[2] + oz, vcx * hx + vcy * hy, -vcx * hy + vcy * hx, vcz, hx, hy


@jit
def wheel_contact(mt: MujocoTables, h: float, vl: float, vt: float, vz: float,
                  w: float) -> tuple[float, float, float, float, float]:
    """Return (Fz (18), Re, κ, α, v_den) of a wheel whose centre is at height h."""
    radius = mt.wheel_radius_m
    fz = vertical_force(mt.tire, radius - h, -vz)  # penetration pw = Rw − Re
    re = min(max(h, 0.5 * radius), radius)
    vreg = mt.slip_speed_floor_m_s
    vden = vl if vl > vreg else (-vl if -vl > vreg else vreg)
    return fz, re, (w * re - vl) / vden, math.atan(-vt / vden), vden


@jit
def mujoco_measure(mt: MujocoTables, qpos: np.ndarray, qvel: np.ndarray,
                   acc: np.ndarray) -> None:
    """Write the wheel loads and slips of the current state into ``acc[5:17]``."""
    rot = body_rotation(qpos, qvel)
    for i in range(4):
        h, vl, vt, vz, _, _ = wheel_kinematics(mt, qpos, qvel, rot, i)
        fz, _, kappa, alpha, _ = wheel_contact(mt, h, vl, vt, vz, qvel[mt.spin_dof[i]])
        acc[5 + i], acc[9 + i], acc[13 + i] = fz, kappa, alpha


@jit
def mujoco_forces(mt: MujocoTables, qpos: np.ndarray, qvel: np.ndarray, drive_Nm: np.ndarray,
                  brake_Nm: np.ndarray, xfrc: np.ndarray, qfrc: np.ndarray,
                  sums: np.ndarray, acc: np.ndarray, stick: np.ndarray) -> None:
    """Write the forces of one physics step into ``xfrc`` (xfrc_applied) and ``qfrc``.

    Per wheel: (18) load, κ, α, the combined-slip tyre with its cap and Mz at the contact
    point h below the centre (Mz on the body), the linearly implicit spin torque with
    the Coulomb brake + rolling (9) (``stick[i]`` set when the friction holds the wheel);
    the anti-roll bars; aero (96)-(99) at the CG. Adds the step's power terms to ``sums``.
    """
    dt = mt.physics_dt_s
    phi = mt.rolling_resistance
    xfrc[:] = 0.0
    qfrc[:] = 0.0
    rot = body_rotation(qpos, qvel)
    mz_sum = 0.0
    for i in range(4):
        h, vl, vt, vz, hx, hy = wheel_kinematics(mt, qpos, qvel, rot, i)
        dof = mt.spin_dof[i]
        w = qvel[dof]
        fz, re, kappa, alpha, vden = wheel_contact(mt, h, vl, vt, vz, w)
        fx0 = fy = mz = dfx = 0.0
        if fz > 0.0:
            fx0, fy, mz, dfx = combined_slip(kappa, alpha, coefficients_lookup(mt.tire, fz),
                                             True, True)
        # linearly implicit spin with the Coulomb brake + rolling resistance (9)
        kx = (dfx * re / vden) if dfx > 0.0 else 0.0
        jp = mt.wheel_inertia_kgm2[i] + dt * re * kx
        td = drive_Nm[i]
        cap = brake_Nm[i] + rolling_resistance(phi, fz) * re
        tr = -jp * w / dt - (td - re * fx0)
        if tr > cap:
            tr = cap
        elif tr < -cap:
            tr = -cap
        else:
            stick[i] = True
        dw = dt * (td - re * fx0 + tr) / jp
        fx = fx0 + kx * dw
        fwx = fx * hx - fy * hy
        fwy = fx * hy + fy * hx
        # force at the contact point, h below the wheel centre
        row = mt.wheel_body[i]
        xfrc[row, 0], xfrc[row, 1], xfrc[row, 2] = fwx, fwy, fz
        xfrc[row, 3], xfrc[row, 4] = h * fwy, -h * fwx
        qfrc[dof] = td + tr
        mz_sum += mz
        w1 = w + dw
        sums[0] += td * w1
        if cap > 0.0:
            loss = -tr * w1
            share = brake_Nm[i] / cap
            sums[1] += share * loss
            sums[2] += loss - share * loss
        sums[4] += fx * (w1 * re - vl) - fy * vt
        acc[5 + i], acc[9 + i], acc[13 + i] = fz, kappa, alpha
    # anti-roll bars: roll moment from the left/right travel difference
    sq, sv = mt.susp_qpos, mt.susp_dof
    f = mt.antiroll_front_N_m * (qpos[sq[0]] - qpos[sq[1]])
    qfrc[sv[0]] = -f
    qfrc[sv[1]] = f
    f = mt.antiroll_rear_N_m * (qpos[sq[2]] - qpos[sq[3]])
    qfrc[sv[2]] = -f
    qfrc[sv[3]] = f
    # aerodynamics (96)-(99) at the CG, pitch moment about the body y
    r00, r10 = rot[0][0], rot[0][3]
    hn = math.sqrt(r00 * r00 + r10 * r10)
    cx, cy = r00 / hn, r10 / hn
    vxb = qvel[0] * cx + qvel[1] * cy
    vyb = -qvel[0] * cy + qvel[1] * cx
    drag = aero_drag(mt.drag_N_s2_m2, vxb)
    side = aero_drag(mt.side_N_s2_m2, vyb)
    vx2 = vxb * vxb
    pitch = mt.pitch_N_s2 * vx2
    row = mt.chassis_body
    xfrc[row, 0] = -drag * cx + side * cy
    xfrc[row, 1] = -drag * cy - side * cx
    xfrc[row, 2] = mt.lift_N_s2_m2 * vx2
    xfrc[row, 3], xfrc[row, 4], xfrc[row, 5] = -pitch * cy, pitch * cx, mz_sum
    sums[3] += drag * vxb + side * vyb


@jit
def _heading(qpos: np.ndarray) -> tuple[float, float]:
    """Return the unit (x, y) of the body's x axis on the road."""
    qw, qx, qy, qz = qpos[3], qpos[4], qpos[5], qpos[6]
    hx = 1.0 - 2.0 * (qy * qy + qz * qz)
    hy = 2.0 * (qx * qy + qw * qz)
    n = math.hypot(hx, hy)
    if n == 0.0:
        n = 1.0
    return hx / n, hy / n


@jit
def mujoco_audit_power(mt: MujocoTables, q0: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                       xfrc: np.ndarray, qfrc: np.ndarray, qfrc_actuator: np.ndarray,
                       qfrc_constraint: np.ndarray, drive_Nm: np.ndarray,
                       brake_Nm: np.ndarray, stick: np.ndarray, vbar: np.ndarray,
                       out: np.ndarray) -> None:
    """Add one physics step's powers [W] to ``out`` (the order of :data:`MUJOCO_AUDIT`).

    Every force of the step, as ``mj_step`` applied it from the state (q0, v0), works at
    the mean velocity v̄ = (v0 + v1)/2 through the Jacobians at q0, for which
    ½v1ᵀM(q0)v1 − ½v0ᵀM(q0)v0 = dt·v̄ᵀ·(the forces) holds exactly; the damping and the
    servos' velocity gain act at v1 (``implicitfast``). Booked, each as the power taken
    from the car: the drive torques at their axle's mean spin, (Cd,L + Cd,R)·(ω̄L + ω̄R)/2
    (> 0: the power given to it), and ``torque_split``, −(Cd,R − Cd,L)·(ω̄R − ω̄L)/2, the
    work of the left/right torque difference across the wheels' speed difference (the
    two sum to ΣCd·ω̄ per wheel; the vectoring differential (91) gives power to the
    faster wheel that no component pays for: a negative loss); the Coulomb
    torque −Cr·ω̄ split into the brakes' share Cb/cap and rolling resistance (9), plus
    the spin energy ½J·ω1² of a wheel the friction then holds at rest; each tyre's
    longitudinal −Fx·v̄x and lateral −Fy·v̄y slip power at its contact point (the wheel's
    spin and the body's rotation included) and the aligning moment's −Mz·ω̄z; the
    radial force's −Fz·v̄z (18) (the tyre's radial damping and the change of its spring
    energy); aero −(F·v̄com + M·ω̄) (96)-(99); the suspension dampers c·v1·v̄; the
    anti-roll bars' −F·v̄ (the change of their spring energy); the steering servos'
    −(kp·(ctrl − q) − kv·v1)·v̄ and the joint limits' −F·v̄ (MuJoCo's constraint force).
    The joint springs and gravity are MuJoCo's potential energy (``mj_energyPos``).
    """
    for k in range(v1.size):
        vbar[k] = 0.5 * (v0[k] + v1[k])
    rot = body_rotation(q0, vbar)
    (r00, r01, r02, r10, r11, r12, r20, r21, r22), (wx, wy, wz) = rot
    radius = mt.wheel_radius_m
    inv_dt = 1.0 / mt.physics_dt_s
    for i in range(4):
        h, vl, vt, vz, hx, hy = wheel_kinematics(mt, q0, vbar, rot, i)
        row = mt.wheel_body[i]
        fwx, fwy, fz = xfrc[row, 0], xfrc[row, 1], xfrc[row, 2]
        fx = fwx * hx + fwy * hy
        fy = -fwx * hy + fwy * hx
        dof = mt.spin_dof[i]
        spin = vbar[dof]
        # the wheel's angular velocity in the world: body + steer (front) + spin
        if i < 2:
            dl = q0[mt.steer_qpos[i]]
            cdl, sdl = math.cos(dl), math.sin(dl)
            ax_w = -r00 * sdl + r01 * cdl
            ay_w = -r10 * sdl + r11 * cdl
            steer_rate = vbar[mt.steer_dof[i]]
            owx = wx + steer_rate * r02 + spin * ax_w
            owy = wy + steer_rate * r12 + spin * ay_w
        else:
            owx = wx + spin * r01
            owy = wy + spin * r11
        # the contact point h below the centre moves at v + ω × (0, 0, −h)
        cx = -h * owy
        cy = h * owx
        friction = (drive_Nm[i] - qfrc[dof]) * spin  # −Cr·ω̄
        if stick[i]:
            friction += 0.5 * mt.wheel_inertia_kgm2[i] * v1[dof] * v1[dof] * inv_dt
        re = min(max(h, 0.5 * radius), radius)
        cap = brake_Nm[i] + rolling_resistance(mt.rolling_resistance, fz) * re
        share = brake_Nm[i] / cap if cap > 0.0 else 0.0
        out[1] += share * friction
        out[2] += friction - share * friction
        out[3] -= fx * (vl + cx * hx + cy * hy)
        out[4] -= fy * (vt - cx * hy + cy * hx)
        out[5] -= fz * vz
    for a in range(0, 4, 2):
        wl = vbar[mt.spin_dof[a]]
        wr = vbar[mt.spin_dof[a + 1]]
        cl, cr = drive_Nm[a], drive_Nm[a + 1]
        out[0] += 0.5 * (cl + cr) * (wl + wr)
        out[11] -= 0.5 * (cr - cl) * (wr - wl)
    # aero at the sprung body's centre of mass; the tyres' aligning moment Mz
    row = mt.chassis_body
    com = mt.chassis_com_m
    ox = r00 * com[0] + r01 * com[1] + r02 * com[2]
    oy = r10 * com[0] + r11 * com[1] + r12 * com[2]
    oz = r20 * com[0] + r21 * com[1] + r22 * com[2]
    vcx = vbar[0] + wy * oz - wz * oy
    vcy = vbar[1] + wz * ox - wx * oz
    vcz = vbar[2] + wx * oy - wy * ox
    out[6] -= (xfrc[row, 0] * vcx + xfrc[row, 1] * vcy + xfrc[row, 2] * vcz
               + xfrc[row, 3] * wx + xfrc[row, 4] * wy)
    out[4] -= xfrc[row, 5] * wz
    for i in range(4):
        k = mt.susp_dof[i]
        out[7] += mt.susp_damping_Ns_m[i] * v1[k] * vbar[k]
        out[8] -= qfrc[k] * vbar[k]
    kv = mt.steer_damping_Nms_rad
    for i in range(2):
        k = mt.steer_dof[i]
        out[9] += kv * (v1[k] - v0[k]) * vbar[k]
    for k in range(v1.size):
        out[9] -= qfrc_actuator[k] * vbar[k]
        out[10] -= qfrc_constraint[k] * vbar[k]


@jit
def mujoco_substeps(mj_step: Any, model_address: int, data_address: int, mt: MujocoTables,
                    qpos: np.ndarray, qvel: np.ndarray, xfrc: np.ndarray, qfrc: np.ndarray,
                    warnings: np.ndarray, warnings0: np.ndarray, drive_Nm: np.ndarray,
                    brake_Nm: np.ndarray, n: int, acc: np.ndarray, yaw_ref: float,
                    readout: np.ndarray, qfrc_actuator: np.ndarray,
                    qfrc_constraint: np.ndarray) -> int:
    """Run n physics steps: forces (:func:`mujoco_forces`), then ``mj_step(m, d)``.

    The arrays are the mjData's own (qpos, qvel, xfrc_applied, qfrc_applied, the
    warning counters, qfrc_actuator and qfrc_constraint). Returns 0; 1 when the state is
    not finite (before a step: no step taken, or at the end); 2 when MuJoCo raised a
    warning (its step taken). 1 or 2 stop the loop. A wheel that the friction holds is
    set to exactly zero spin after each step. The energies of the steps are added to
    ``acc`` (``MUJOCO_OUT``, the audit's by :func:`mujoco_audit_power`), which also
    receives the mean acceleration along the heading over n·dt and the distance moved;
    ``readout`` receives :func:`mujoco_readout` of the final state.
    """
    sums = np.zeros(5)
    stick = np.zeros(4, dtype=np.bool_)
    power = np.zeros(M_A_SPLIT + 1 - M_A_DRIVE)
    q0 = np.empty(qpos.size)
    v0 = np.empty(qvel.size)
    vbar = np.empty(qvel.size)
    acc[5:M_MOVED + 1] = 0.0
    vx0, vy0 = qvel[0], qvel[1]
    px, py, pz = qpos[0], qpos[1], qpos[2]
    code = 0
    for _ in range(n):
        if not _finite(qpos, qvel):
            code = 1
            break
        stick[:] = False
        mujoco_forces(mt, qpos, qvel, drive_Nm, brake_Nm, xfrc, qfrc, sums, acc, stick)
        q0[:] = qpos
        v0[:] = qvel
        mj_step(model_address, data_address)
        mujoco_audit_power(mt, q0, v0, qvel, xfrc, qfrc, qfrc_actuator, qfrc_constraint,
                           drive_Nm, brake_Nm, stick, vbar, power)
        for i in range(4):
            if stick[i]:  # the friction holds the wheel at rest
                qvel[mt.spin_dof[i]] = 0.0
        changed = False
        for k in range(warnings.size):
            if warnings[k] != warnings0[k]:
                changed = True
        if changed:
            code = 2
            break
    dt = mt.physics_dt_s
    for k in range(5):
        acc[k] += sums[k] * dt
    for k in range(power.size):
        acc[M_A_DRIVE + k] += power[k] * dt
    if code == 0 and not _finite(qpos, qvel):
        code = 1
    hx, hy = _heading(qpos)
    acc[M_AX] = ((qvel[0] - vx0) * hx + (qvel[1] - vy0) * hy) / (n * dt)
    acc[M_MOVED] = math.sqrt((qpos[0] - px) ** 2 + (qpos[1] - py) ** 2 + (qpos[2] - pz) ** 2)
    mujoco_readout(mt, qpos, qvel, yaw_ref, readout)
    return code


@jit
def mujoco_bare_steps(mj_step: Any, model_address: int, data_address: int, n: int) -> None:
    """Call ``mj_step(m, d)`` n times, nothing else (the floor of the MuJoCo chassis)."""
    for _ in range(n):
        mj_step(model_address, data_address)


@jit
def _finite(qpos: np.ndarray, qvel: np.ndarray) -> bool:
    total = 0.0
    for v in qpos:
        total += v
    vel = 0.0
    for v in qvel:
        vel += v
    return math.isfinite(total + vel)


@jit
def mujoco_readout(mt: MujocoTables, qpos: np.ndarray, qvel: np.ndarray, yaw_ref: float,
                   out: np.ndarray) -> None:
    """Write the chassis state (``MUJOCO_STATE``) of qpos/qvel into ``out``.

    The yaw is unwrapped against ``yaw_ref`` (the previous heading); vx, vy are the CG
    velocity in the heading frame; the yaw rate is the world z component of ω.
    """
    qw, qx, qy, qz = qpos[3], qpos[4], qpos[5], qpos[6]
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    if math.isfinite(yaw):  # yaw_ref + the IEEE remainder of (yaw − yaw_ref) by 2π
        tau = 2.0 * math.pi
        d = np.fmod(yaw - yaw_ref, tau)
        if d > 0.5 * tau:
            d -= tau
        elif d < -0.5 * tau:
            d += tau
        yaw = yaw_ref + d
    c, s = math.cos(yaw), math.sin(yaw)
    vx = qvel[0] * c + qvel[1] * s
    vy = -qvel[0] * s + qvel[1] * c
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    out[0], out[1], out[2] = qpos[0], qpos[1], yaw
    out[3], out[4], out[5] = vx, vy, r20 * qvel[3] + r21 * qvel[4] + r22 * qvel[5]
    out[6] = math.hypot(vx, vy)
    for i in range(4):
        out[7 + i] = qvel[mt.spin_dof[i]]
    out[11], out[12] = qpos[mt.steer_qpos[0]], qpos[mt.steer_qpos[1]]
