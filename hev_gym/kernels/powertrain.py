"""The powertrain step, compiled: path limits, Fig. 18 saturation, brakes, engine, ETM,
DC/DC, battery, differential, A-ECMS (22)(24), the shift schedule and its timer, the
thermal read (Part I §3, §6–§14).

Forward-facing, as the thesis: the driver's pedal (throttle k or brake kb) and the split
u come in with the speed of the driven wheels; out come the axle torque, the friction
brake torques, the fuel rate, the battery current, the next SOC and every loss on the
way, so that per step

    LHV·ṁφ + P_ec = C_axle·ω_wheel + Σ losses          (energy audit, SPEC §9)

holds to float precision (P_ec = −Ebat·dSOC/dt, the electrochemical power of (19)).

Path torques: thermal (7) Ct = ηdiff·idiff·ηclutch·ηgb·ig·ηclutch·Cice, electric (8)
Ce = ηdiff·idiff·Cetm; the differential efficiency acts on the net shaft torque (93)(94),
so an engine charging the battery through the motor does not pay the differential twice.
Braking: (25)–(29), regeneration first on the rear axle.

Every function reads a :class:`PowertrainTables` (``hev_gym.kernels.tables``) and plain
floats. :func:`solve` writes one step's flows into a float64 row whose fields are
:data:`FLOW_FIELDS` (``F_*`` the column indices). ``hev_gym.sim.powertrain.solve`` is the
numpy front end over the same kernel (broadcast arrays in, :class:`~hev_gym.sim.powertrain.Flows`
out); the envs call the kernels from their own compiled step loops.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np

from hev_gym.kernels.jit import jit, parallel_jit, prange

if TYPE_CHECKING:
    from hev_gym.kernels.tables import PowertrainTables

FLOW_FIELDS = (
    "gear",
    "shaft_speed_rad_s",
    "engine_speed_rad_s",
    "engine_on",
    "throttle",
    "motor_load",
    "engine_torque_Nm",
    "motor_torque_Nm",
    "axle_torque_Nm",
    "demand_Nm",
    "thermal_max_Nm",
    "electric_max_Nm",
    "electric_min_Nm",
    "front_brake_per_wheel_Nm",
    "rear_brake_per_wheel_Nm",
    "regen_axle_Nm",
    "fuel_rate_kg_s",
    "bus_power_W",
    "battery_power_W",
    "battery_current_A",
    "electrochemical_power_W",
    "soc_next",
    "loss_ice_W",
    "loss_clutches_W",
    "loss_gearbox_W",
    "loss_differential_W",
    "loss_etm_W",
    "loss_vsi_W",
    "loss_dcdc_W",
    "loss_battery_W",
)
"""The columns of a flow row written by :func:`solve` (units in the names; ``engine_on``
is 0/1, ``gear`` a whole number, ``throttle`` the engine throttle kt)."""

(
    F_GEAR, F_SHAFT_SPEED, F_ENGINE_SPEED, F_ENGINE_ON, F_THROTTLE, F_MOTOR_LOAD,
    F_ENGINE_TORQUE, F_MOTOR_TORQUE, F_AXLE_TORQUE, F_DEMAND, F_THERMAL_MAX,
    F_ELECTRIC_MAX, F_ELECTRIC_MIN, F_FRONT_BRAKE, F_REAR_BRAKE, F_REGEN, F_FUEL_RATE,
    F_BUS_POWER, F_BATTERY_POWER, F_BATTERY_CURRENT, F_EC_POWER, F_SOC_NEXT,
    F_LOSS_ICE, F_LOSS_CLUTCHES, F_LOSS_GEARBOX, F_LOSS_DIFFERENTIAL, F_LOSS_ETM,
    F_LOSS_VSI, F_LOSS_DCDC, F_LOSS_BATTERY,
) = range(len(FLOW_FIELDS))
N_FLOWS = len(FLOW_FIELDS)
LOSS_COLUMNS = slice(F_LOSS_ICE, F_LOSS_BATTERY + 1)
"""The loss columns, in the order of ``hev_gym.sim.powertrain.LOSS_NAMES``."""

SHIFT_DONE_S = 1e-12
"""A shift timer at or below this has run out."""

SHORTFALL_KG_S_PER_NM = 1e-3
"""A-ECMS penalty per N·m of demand a split fails to deliver: far above any fuel-rate
difference, so a split that cannot deliver is never the optimum."""

TIE_KG_S = 1e-15
"""A-ECMS: every split within this of the best J counts as optimal; the largest wins
(the one closest to pure electric)."""


# --------------------------------------------------------------------------- map reads


@jit
def locate(nodes: np.ndarray, q: float) -> tuple[int, float]:
    """Return (cell, fraction) of ``q`` on a strictly increasing axis, clamped to it.

    The cell i has nodes[i] <= q < nodes[i + 1] (the top cell at the last node). It is
    guessed from the mean spacing and walked to (one comparison on an even axis).
    """
    n = nodes.shape[0]
    qc = nodes[0] if q < nodes[0] else q
    qc = nodes[n - 1] if qc > nodes[n - 1] else qc
    if qc != qc:  # NaN
        return 0, qc
    i = int((qc - nodes[0]) / (nodes[n - 1] - nodes[0]) * (n - 1))
    i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
    while i > 0 and qc < nodes[i]:
        i -= 1
    while i < n - 2 and qc >= nodes[i + 1]:
        i += 1
    return i, (qc - nodes[i]) / (nodes[i + 1] - nodes[i])


@jit
def bilinear(v: np.ndarray, i: int, tx: float, j: int, ty: float) -> float:
    """Return the bilinear blend of table ``v`` at the located point (i, tx) × (j, ty)."""
    return (v[i, j] * (1 - tx) + v[i + 1, j] * tx) * (1 - ty) + (
        v[i, j + 1] * (1 - tx) + v[i + 1, j + 1] * tx
    ) * ty


# --------------------------------------------------------------------------- engine


@jit
def engine_max_torque_Nm(tb: PowertrainTables, j: int, ty: float) -> float:
    """Return Cice,max [N·m] at a located engine speed: the torque map at kt = 1 (82)."""
    i, tx = locate(tb.engine_throttle, 1.0)
    return bilinear(tb.engine_torque_Nm, i, tx, j, ty)


@jit
def engine_throttle_for_torque(tb: PowertrainTables, torque_Nm: float, j: int, ty: float) -> float:
    """Return kt delivering ``torque_Nm`` at a located speed: the inverse along kt of the
    torque envelope (its running maximum along kt), blended to the speed; kt ∈ [0, 1]."""
    kts = tb.engine_throttle
    env = tb.engine_envelope_Nm
    n = kts.shape[0]
    lo = 1
    hi = n - 1
    while lo < hi:  # bisect_right over the inner nodes of the blended column
        mid = (lo + hi) >> 1
        if torque_Nm < env[mid, j] * (1.0 - ty) + env[mid, j + 1] * ty:
            hi = mid
        else:
            lo = mid + 1
    k = lo - 1
    c_lo = env[k, j] * (1.0 - ty) + env[k, j + 1] * ty
    c_hi = env[k + 1, j] * (1.0 - ty) + env[k + 1, j + 1] * ty
    num = torque_Nm - c_lo
    if c_hi != c_lo:
        frac = num / (c_hi - c_lo)
    elif num != 0.0:
        frac = math.copysign(math.inf, num)
    else:
        frac = math.nan
    frac = 0.0 if frac < 0.0 else (1.0 if frac > 1.0 else frac)
    kt = kts[k] + frac * (kts[k + 1] - kts[k])
    return 0.0 if kt < 0.0 else (1.0 if kt > 1.0 else kt)


@jit
def engine_torque_and_fuel(
    tb: PowertrainTables, kt: float, w_t: float, j: int, ty: float
) -> tuple[float, float]:
    """Return (Cice [N·m] (82), ṁφ [kg/s] (83)) of the firing engine at (kt, located ωt)."""
    i, tx = locate(tb.engine_throttle, kt)
    c = bilinear(tb.engine_torque_Nm, i, tx, j, ty)
    fuel = bilinear(tb.engine_fuel_per_cycle_kg, i, tx, j, ty) * w_t * tb.engine_cycles_per_rad
    return c, fuel


# --------------------------------------------------------------------------- motor


@jit
def motor_max_torque_Nm(tb: PowertrainTables, w_sh: float) -> float:
    """Return Ce,Max(ωsh) [N·m] (34)(50): constant torque to ωb, constant power above."""
    r = tb.motor_base_speed_rad_s / (w_sh if w_sh > 1e-300 else 1e-300)
    return tb.motor_max_torque_Nm * (1.0 if r > 1.0 else r)


@jit
def _motor_torque_at_power(
    tb: PowertrainTables, w: float, tmax: float, i: int, tx: float, low: float, j0: int,
    target: float,
) -> float:
    """Return the motor torque [N·m] whose AC power (torque·ω + losses) is ``target`` on
    the rising branch: the running maximum of the power from its minimum ``low`` (at
    fraction node ``j0``), inverted linearly; held at the branch's ends."""
    fr = tb.motor_fraction
    loss = tb.motor_loss_W
    t0 = fr[j0] * tmax
    if target < low:
        return t0
    omtx = 1 - tx
    run = low
    q_prev = low
    t_prev = t0
    for j in range(j0 + 1, fr.shape[0]):
        p = fr[j] * tmax * w + (loss[i, j] * omtx + loss[i + 1, j] * tx)
        run = p if p > run else run
        t = fr[j] * tmax
        if run > target:
            a = (target - q_prev) / (run - q_prev) if run > q_prev else 0.0
            a = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
            return t_prev + a * (t - t_prev)
        q_prev = run
        t_prev = t
    return fr[fr.shape[0] - 1] * tmax


@jit
def _motor_limits_Nm(
    tb: PowertrainTables, w: float, tmax: float, i: int, tx: float, p_bus_min: float,
    p_bus_max: float,
) -> tuple[float, float]:
    """Return (t_lo, t_hi): the motor torques [N·m] whose bus power (57) meets the
    battery-side limits, on the branch where bus power rises with torque, inside the
    envelope; the loss map is read at its fraction nodes blended to the located speed."""
    fr = tb.motor_fraction
    loss = tb.motor_loss_W
    omtx = 1 - tx
    low = math.inf
    j0 = 0
    for j in range(fr.shape[0]):
        p = fr[j] * tmax * w + (loss[i, j] * omtx + loss[i + 1, j] * tx)
        if p < low:
            low = p
            j0 = j
    eta = tb.vsi_efficiency
    target_hi = p_bus_max * eta if p_bus_max >= 0.0 else p_bus_max / eta  # (57)
    target_lo = p_bus_min * eta if p_bus_min >= 0.0 else p_bus_min / eta
    t_hi = _motor_torque_at_power(tb, w, tmax, i, tx, low, j0, target_hi)
    t_lo = _motor_torque_at_power(tb, w, tmax, i, tx, low, j0, target_lo)
    t_first = fr[j0] * tmax
    t_lo = t_lo if t_lo <= t_hi else t_hi
    span = 1e-9 * tmax
    t_hi = t_hi - span
    t_hi = t_hi if t_hi >= t_first else t_first
    t_lo = t_lo + span
    t_lo = t_lo if t_lo <= t_hi else t_hi
    return t_lo, t_hi


@jit
def motor_temperatures_C(
    tb: PowertrainTables, torque_Nm: float, speed_rad_s: float
) -> tuple[float, float]:
    """Return the steady (winding Tw, magnet TPM) temperatures [°C] (143)-(147) at a
    motor torque and shaft speed (the thermal network's map)."""
    i, tx = locate(tb.motor_speed_rad_s, speed_rad_s)
    f = torque_Nm / motor_max_torque_Nm(tb, speed_rad_s)
    f = -1.0 if f < -1.0 else (1.0 if f > 1.0 else f)
    j, ty = locate(tb.motor_fraction, f)
    return bilinear(tb.motor_winding_C, i, tx, j, ty), bilinear(tb.motor_magnet_C, i, tx, j, ty)


# --------------------------------------------------------------------------- battery


@jit
def combined_model_ocv_V(u0_V: float, k0_V: float, k1_V: float, k2_V: float, k3_V: float,
                         eps: float, soc: float) -> float:
    """Return Uc(SOC, Ic = 0) [V] of the combined model (64) (Shepherd, universal and Nernst
    terms, in the source form: see ``components.battery``), SOC clipped to [ε, 1 − ε]."""
    s = eps if soc < eps else soc
    s = 1.0 - eps if s > 1.0 - eps else s
    return u0_V - k0_V / s - k1_V * s + k2_V * math.log(s) + k3_V * math.log1p(-s)


@jit
def combined_model_ocv_many(u0_V: float, k0_V: float, k1_V: float, k2_V: float, k3_V: float,
                            eps: float, soc: np.ndarray, out: np.ndarray) -> None:
    """Write :func:`combined_model_ocv_V` of every SOC (1-D) into ``out``."""
    for n in range(soc.shape[0]):
        out[n] = combined_model_ocv_V(u0_V, k0_V, k1_V, k2_V, k3_V, eps, soc[n])


@jit
def cell_ocv_V(tb: PowertrainTables, soc: float) -> float:
    """Return the cell open-circuit voltage Uc(SOC, 0) [V] of the combined model (64)."""
    return combined_model_ocv_V(tb.cell_u0_V, tb.cell_k0_V, tb.cell_k1_V, tb.cell_k2_V,
                                tb.cell_k3_V, tb.battery_soc_model_eps, soc)


@jit
def terminal_voltage_V(tb: PowertrainTables, ocv_cell: float, current_A: float) -> float:
    """Return Ubat [V] (60)(66) from the cell OCV and the pack current (> 0 discharge)."""
    return tb.battery_n_series * (ocv_cell - tb.cell_resistance_ohm * (current_A / tb.battery_n_parallel))


@jit
def battery_current_limits_A(tb: PowertrainTables, soc: float, dt: float) -> tuple[float, float]:
    """Return (max discharge, max charge) current [A] (67), cut by the SOC window (65)."""
    i_dis = soc - tb.battery_soc_min
    i_dis = (i_dis if i_dis >= 0.0 else 0.0) * tb.battery_eta_discharge * tb.battery_charge_C / dt
    i_chg = tb.battery_soc_max - soc
    i_chg = (i_chg if i_chg >= 0.0 else 0.0) * tb.battery_charge_C / (tb.battery_eta_charge * dt)
    i_dis *= tb.battery_window_shrink
    i_chg *= tb.battery_window_shrink
    m = tb.battery_max_current_A
    return (i_dis if i_dis <= m else m), (i_chg if i_chg <= m else m)


# --------------------------------------------------------------------------- observations

SHARED_OBS_SLOTS = (
    "speed_m_s",
    "accel_m_s2",
    "soc",
    "soc_error",
    "throttle_pedal",
    "brake_pedal",
    "gear",
    "ice_speed_frac",
    "thermal_max_kNm",
    "electric_max_kNm",
    "winding_frac",
    "magnet_frac",
)
"""The first raw observation slots of both envs' kernels (``kernels.lap.OBS_SLOTS``,
``kernels.cycle.OBS_SLOTS``): the car's speed and acceleration and what a powertrain
controller reads on the CAN bus."""


# --------------------------------------------------------------------------- path limits

PathLimits = namedtuple("PathLimits", (
    "thermal_max_Nm", "electric_max_Nm", "electric_min_Nm", "shaft_speed_rad_s",
    "engine_speed_rad_s", "gear_ratio", "engine_available", "gearbox_efficiency",
    "engine_speed_index", "ice_speed_frac", "pack_ocv_V", "battery_discharge_max_W",
    "battery_charge_max_W", "motor_max_torque_Nm", "motor_speed_index", "motor_speed_frac",
    "cell_ocv_V",
))
"""What :func:`path_limits` returns: Ct,Max, Ce,Max, Ce,Min at the axle [N·m], ωsh, ωt
[rad/s], ig, whether the engine can run, ηgb, the map cell of ωt (index, fraction), the pack
OCV E (66) [V], the pack's largest discharge and charge powers [W], the motor's envelope
torque at ωsh [N·m], the map cell of ωsh, the cell OCV Uc (64) [V]. A numba namedtuple: the
kernels read it by name."""


@jit
def path_limits(
    tb: PowertrainTables, gear: int, wheel_speed_rad_s: float, soc: float, dt: float
) -> PathLimits:
    """Return the path limits at the axle [N·m] and what the step reuses from them
    (:data:`PathLimits`). Ct,Max by (7) with the full-load curve,
    zero when ig·ωsh is below idle or above the engine's maximum (the clutch would have
    to slip; the motor launches the car). Ce,Max / Ce,Min by (8) from the motor envelope,
    cut by the battery current limits (67) and the SOC window through the DC/DC
    efficiencies. (j_t, ty_t) and (i_sh, tx_sh) locate ωt and ωsh in the maps; E is the
    pack OCV (66), Uc the cell OCV (64).
    """
    g = 1 if gear < 1 else (6 if gear > 6 else gear)
    ig = tb.gear_ratios[g - 1]
    w_sh = tb.diff_ratio * wheel_speed_rad_s  # (93)
    w_sh = w_sh if w_sh >= 0.0 else 0.0
    w_t = ig * w_sh  # (87)
    available = tb.engine_idle_speed_rad_s <= w_t <= tb.engine_max_speed_rad_s
    w_gb = abs(w_t)
    w_gb = w_gb if w_gb <= tb.gearbox_max_speed_rad_s else tb.gearbox_max_speed_rad_s
    eta_gb = tb.gearbox_eta0 - tb.gearbox_eta_slope * w_gb  # (88), driving
    j_t, ty_t = locate(tb.engine_speed_rad_s, w_t)
    if available:
        c_max = engine_max_torque_Nm(tb, j_t, ty_t)
        ct_max = tb.thermal_gain * eta_gb * ig * (c_max if c_max >= 0.0 else 0.0)  # (7)
    else:
        ct_max = 0.0
    ocv_cell = cell_ocv_V(tb, soc)
    ocv = tb.battery_n_series * ocv_cell  # (66)
    r = tb.battery_resistance_ohm
    i_peak = ocv / (2.0 * r)  # P = U(I)·I peaks at E/(2R)
    i_peak = tb.battery_max_current_A if tb.battery_max_current_A <= i_peak else i_peak
    p_dis_max = (ocv - r * i_peak) * i_peak
    p_chg_max = (ocv + r * tb.battery_max_current_A) * tb.battery_max_current_A
    i_dis, i_chg = battery_current_limits_A(tb, soc, dt)
    p_bat_max = i_dis * terminal_voltage_V(tb, ocv_cell, i_dis)
    p_bat_max = p_bat_max if p_bat_max <= p_dis_max else p_dis_max
    p_bat_min = i_chg * terminal_voltage_V(tb, ocv_cell, -i_chg)
    p_bat_min = -(p_bat_min if p_bat_min <= p_chg_max else p_chg_max)
    p_bus_max = p_bat_max * tb.boost_efficiency
    p_bus_min = p_bat_min / tb.buck_efficiency
    tmax_sh = motor_max_torque_Nm(tb, w_sh)
    i_sh, tx_sh = locate(tb.motor_speed_rad_s, w_sh)
    t_gen, t_mot = _motor_limits_Nm(tb, w_sh, tmax_sh, i_sh, tx_sh, p_bus_min, p_bus_max)
    # (8) for traction; a negative motor torque is power flowing wheel -> motor
    ce_max = tb.path_gain * t_mot if t_mot >= 0 else tb.diff_ratio * t_mot / tb.diff_efficiency
    ce_min = tb.path_gain * t_gen if t_gen >= 0 else tb.diff_ratio * t_gen / tb.diff_efficiency
    return PathLimits(
        ct_max, ce_max, ce_min, w_sh, w_t, ig, available, eta_gb, j_t, ty_t, ocv,
        p_dis_max, p_chg_max, tmax_sh, i_sh, tx_sh, ocv_cell,
    )


@jit
def saturate_split(
    cw: float, u: float, e_max: float, e_min: float, ct_max: float
) -> tuple[float, float]:
    """Return (Ce, Ct) [N·m at the wheels]: the demand Cw split by u (23) and saturated
    per Fig. 18.

    ``cw`` is Cw ≥ 0, ``u`` ∈ [-1, 1]; ``e_max`` is Ce,Max (motoring), ``e_min`` ≤ 0 the
    generating limit, ``ct_max`` ≥ 0 is Ct,Max. The path asked for more than it has runs
    at its limit and the rest goes to the other path; if both saturate the demand is not
    met. For u < 0 the engine covers Cw plus the charging torque; a charging torque beyond
    the generator limit is cut. Ce,Max < 0 means the motor cannot even feed its own losses
    from the battery: it then drags, and the engine carries the demand (never the drag).
    """
    ce = u * cw  # (23)
    ce = ce if ce >= e_min else e_min
    ct = cw - ce
    if ce > e_max:
        ce = e_max
        ct = cw - (e_max if e_max >= 0.0 else 0.0)
    if ct > ct_max:
        ct = ct_max
        ce = cw - ct_max
        ce = ce if ce <= e_max else e_max
    return ce, ct


@jit
def traction_limits(tb: PowertrainTables, ce_max: float, ce_min: float) -> tuple[float, float]:
    """Return (E_max, E_min): the electric limits in the traction convention of (8), in
    which Ce = ηdiff·idiff·Cetm for both signs (charging power never crosses the
    differential)."""
    eta2 = tb.diff_efficiency * tb.diff_efficiency
    return (ce_max if ce_max >= 0.0 else ce_max * eta2), (ce_min if ce_min >= 0.0 else ce_min * eta2)


# --------------------------------------------------------------------------- the step


@jit
def _electric_chain(
    tb: PowertrainTables, c_etm: float, w_sh: float, tmax_sh: float, i_sh: int, tx_sh: float,
    ocv: float, p_dis_max: float, p_chg_max: float,
) -> tuple[float, float, float, float, float, float]:
    """Return (motor loss, VSI loss, P_bus, P_bat, I_bat, P_ec) for a motor torque:
    motor map + VSI (57) -> DC/DC (69)(70) -> battery (64)-(66), (19)."""
    f = c_etm / (tmax_sh if tmax_sh >= 1e-9 else 1e-9)
    f = -1.0 if f < -1.0 else (1.0 if f > 1.0 else f)
    j_f, ty_f = locate(tb.motor_fraction, f)
    l_etm = bilinear(tb.motor_loss_W, i_sh, tx_sh, j_f, ty_f)
    p_ac = c_etm * w_sh + l_etm
    l_vsi = p_ac * tb.vsi_motoring_loss if p_ac >= 0.0 else -p_ac * tb.vsi_generating_loss  # (57)
    p_bus = p_ac + l_vsi
    p_bat = p_bus / tb.boost_efficiency if p_bus > 0.0 else p_bus * tb.buck_efficiency
    if p_bat <= p_dis_max and p_bat >= -p_chg_max:
        disc = ocv * ocv - 4.0 * tb.battery_resistance_ohm * p_bat
        i_bat = 2.0 * p_bat / (ocv + math.sqrt(disc if disc >= 0.0 else 0.0))  # small root
    else:
        i_bat = 0.0  # beyond the pack's power: no real current
    eta = tb.battery_inv_eta_discharge if i_bat > 0.0 else tb.battery_eta_charge
    p_ec = -tb.battery_energy_J * (-eta * i_bat / tb.battery_charge_C)  # (65), (19)
    return l_etm, l_vsi, p_bus, p_bat, i_bat, p_ec


@jit
def _thermal_path(
    tb: PowertrainTables, ct: float, available: bool, ig: float, eta_gb: float, w_t: float,
    w_sh: float, j_t: int, ty_t: float,
) -> tuple:
    """Return (on, kt, Cice, ṁφ, P_ice, P into the gearbox, P out of it, P after clutch 2,
    Csh) for a thermal-path torque Ct at the wheels (7)."""
    on = ct > 1e-9 and available
    if on:
        kt = engine_throttle_for_torque(tb, ct / (tb.thermal_gain * eta_gb * ig), j_t, ty_t)
        c_ice, fuel = engine_torque_and_fuel(tb, kt, w_t, j_t, ty_t)
        c_ice = c_ice if c_ice >= 0.0 else 0.0
        fuel = fuel if fuel >= 0.0 else 0.0
    else:
        kt = 0.0
        c_ice = 0.0
        fuel = 0.0
    p_ice = c_ice * w_t
    p_into_gb = tb.clutch_efficiency * p_ice
    p_shaft = eta_gb * p_into_gb
    p_after_c2 = tb.clutch_efficiency * p_shaft
    c_sh = p_after_c2 / w_sh if w_sh > 0 else 0.0
    return on, kt, c_ice, fuel, p_ice, p_into_gb, p_shaft, p_after_c2, c_sh


@jit
def axle_torque_Nm(tb: PowertrainTables, c_hev: float) -> float:
    """Return Cw = idiff·ηdiff^sign(Chev)·Chev [N·m] (93) for the net shaft torque (94)."""
    if c_hev > 0.0:
        return tb.axle_drive * c_hev
    if c_hev < 0.0:
        return tb.axle_overrun * c_hev
    return tb.diff_ratio * c_hev


@jit
def solve(
    tb: PowertrainTables, gear: int, wheel_speed_rad_s: float, throttle_pedal: float,
    brake_pedal: float, split: float, soc: float, dt: float, out: np.ndarray,
) -> None:
    """Write one powertrain step's flows into ``out`` (a :data:`FLOW_FIELDS` row).

    Args:
        tb: the vehicle's :class:`~hev_gym.kernels.tables.PowertrainTables`.
        gear: engaged gear (clipped to 1..6 for the ratio).
        wheel_speed_rad_s: mean speed of the driven wheels ω_w (negative reads as 0).
        throttle_pedal: driver throttle k (Fig. 18: Cw = k·(Ce,Max + Ct,Max)), clipped to [0, 1].
        brake_pedal: driver brake load kb (25), clipped to [0, 1]; when > 0 the throttle is ignored.
        split: u of (23), clipped to [-1, 1].
        soc: battery state of charge.
        dt: step length [s] > 0 (the SOC-window current limits).
        out: float64 array of at least :data:`N_FLOWS` entries.
    """
    solve_at_limits(
        tb, path_limits(tb, gear, wheel_speed_rad_s, soc, dt), gear, wheel_speed_rad_s,
        throttle_pedal, brake_pedal, split, soc, dt, out,
    )


@jit
def solve_at_limits(
    tb: PowertrainTables, limits: PathLimits, gear: int, wheel_speed_rad_s: float,
    throttle_pedal: float, brake_pedal: float, split: float, soc: float, dt: float,
    out: np.ndarray,
) -> None:
    """Write :func:`solve`'s flows into ``out`` with the :func:`path_limits` of these inputs
    already computed (``limits``), so a caller that also needs them computes them once."""
    (
        ct_max, ce_max, ce_min, w_sh, w_t, ig, available, eta_gb, j_t, ty_t, ocv,
        p_dis_max, p_chg_max, tmax_sh, i_sh, tx_sh, ocv_cell,
    ) = limits
    w_w = wheel_speed_rad_s if wheel_speed_rad_s >= 0.0 else 0.0
    kb = 0.0 if brake_pedal < 0.0 else (1.0 if brake_pedal > 1.0 else brake_pedal)
    braking = kb > 0.0
    k = 0.0 if braking else (0.0 if throttle_pedal < 0.0 else (1.0 if throttle_pedal > 1.0 else throttle_pedal))
    u = -1.0 if split < -1.0 else (1.0 if split > 1.0 else split)

    # -- traction: demand and split (Fig. 18, (23))
    e_max, e_min = traction_limits(tb, ce_max, ce_min)
    cw = k * (e_max + ct_max)
    ce, ct = saturate_split(cw, u, e_max, e_min, ct_max)

    # -- braking: (25)-(29), regeneration first on the rear axle
    if braking:
        pb = kb * tb.brake_max_pressure_Pa / 4.0  # (25)
        front_pw = tb.brake_front_per_Pa * pb  # (26)
        rear_axle = tb.brake_rear_axle_per_Pa * pb  # (28)
        regen_cap = -ce_min if -ce_min >= 0.0 else 0.0
        demand = rear_axle if rear_axle >= 0.0 else 0.0
        regen = demand if demand <= regen_cap else regen_cap  # (29a)
        rear_pw = 0.5 * (demand - regen)  # (29b)
        # the motor never runs above what the battery can feed, even when braking lightly
        ce = -regen if -regen <= ce_max else ce_max
        ct = 0.0
    else:
        front_pw = 0.0
        rear_pw = 0.0
        regen = 0.0

    # -- engine: on when the thermal path carries torque
    on, kt, c_ice, fuel, p_ice, p_into_gb, p_shaft, p_after_c2, c_sh = _thermal_path(
        tb, ct, available, ig, eta_gb, w_t, w_sh, j_t, ty_t
    )

    # -- motor torque from the electric path share: (8); braking: the wheels drive it
    c_etm = ce * tb.diff_efficiency / tb.diff_ratio if braking else ce / tb.path_gain
    c_hev = c_sh + c_etm  # (94)
    c_axle = axle_torque_Nm(tb, c_hev)  # (93)
    l_etm, l_vsi, p_bus, p_bat, i_bat, p_ec = _electric_chain(
        tb, c_etm, w_sh, tmax_sh, i_sh, tx_sh, ocv, p_dis_max, p_chg_max
    )
    l_dcdc = p_bat - p_bus
    l_bat = p_ec - terminal_voltage_V(tb, ocv_cell, i_bat) * i_bat
    eta = tb.battery_inv_eta_discharge if i_bat > 0.0 else tb.battery_eta_charge
    soc_next = soc + (-eta * i_bat / tb.battery_charge_C) * dt  # (65)

    g = 1 if gear < 1 else (6 if gear > 6 else gear)
    out[F_GEAR] = g
    out[F_SHAFT_SPEED] = w_sh
    out[F_ENGINE_SPEED] = w_t
    out[F_ENGINE_ON] = 1.0 if on else 0.0
    out[F_THROTTLE] = kt
    out[F_MOTOR_LOAD] = c_etm / (tmax_sh if tmax_sh >= 1e-9 else 1e-9)
    out[F_ENGINE_TORQUE] = c_ice
    out[F_MOTOR_TORQUE] = c_etm
    out[F_AXLE_TORQUE] = c_axle
    out[F_DEMAND] = cw
    out[F_THERMAL_MAX] = ct_max
    out[F_ELECTRIC_MAX] = ce_max
    out[F_ELECTRIC_MIN] = ce_min
    out[F_FRONT_BRAKE] = front_pw
    out[F_REAR_BRAKE] = rear_pw
    out[F_REGEN] = regen
    out[F_FUEL_RATE] = fuel
    out[F_BUS_POWER] = p_bus
    out[F_BATTERY_POWER] = p_bat
    out[F_BATTERY_CURRENT] = i_bat
    out[F_EC_POWER] = p_ec
    out[F_SOC_NEXT] = soc_next
    out[F_LOSS_ICE] = tb.lhv_J_kg * fuel - p_ice
    out[F_LOSS_CLUTCHES] = p_ice - p_into_gb + p_shaft - p_after_c2
    out[F_LOSS_GEARBOX] = p_into_gb - p_shaft
    out[F_LOSS_DIFFERENTIAL] = c_hev * w_sh - c_axle * w_w
    out[F_LOSS_ETM] = l_etm
    out[F_LOSS_VSI] = l_vsi
    out[F_LOSS_DCDC] = l_dcdc
    out[F_LOSS_BATTERY] = l_bat


# --------------------------------------------------------------------------- A-ECMS


@jit
def aecms_costs(
    tb: PowertrainTables, gear: int, wheel_speed_rad_s: float, throttle_pedal: float, soc: float,
    s: float, dt: float, grid: np.ndarray, costs: np.ndarray,
) -> None:
    """Write the A-ECMS cost J [kg/s] of each split of ``grid`` into ``costs``.

    J = ṁφ + s·P_ec/LHV (22) of the step :func:`solve` would take with that split (no
    braking), plus :data:`SHORTFALL_KG_S_PER_NM` per N·m of demand the split fails to
    deliver. The thesis writes + s·Ebat/LHV·dSOC/dt, which rewards discharging; the sign
    is corrected (:func:`equivalent_fuel_rate_kg_s`). The path limits are computed once.
    """
    (
        ct_max, ce_max, ce_min, w_sh, w_t, ig, available, eta_gb, j_t, ty_t, ocv,
        p_dis_max, p_chg_max, tmax_sh, i_sh, tx_sh, ocv_cell,
    ) = path_limits(tb, gear, wheel_speed_rad_s, soc, dt)
    k = 0.0 if throttle_pedal < 0.0 else (1.0 if throttle_pedal > 1.0 else throttle_pedal)
    e_max, e_min = traction_limits(tb, ce_max, ce_min)
    cw = k * (e_max + ct_max)
    prev_ce = math.nan
    prev_ct = math.nan
    prev_j = 0.0
    for n in range(grid.shape[0]):
        u = grid[n]
        u = -1.0 if u < -1.0 else (1.0 if u > 1.0 else u)
        ce, ct = saturate_split(cw, u, e_max, e_min, ct_max)
        if ce == prev_ce and ct == prev_ct:  # saturated alike: the same J
            costs[n] = prev_j
            continue
        on, kt, c_ice, fuel, p_ice, p_into_gb, p_shaft, p_after_c2, c_sh = _thermal_path(
            tb, ct, available, ig, eta_gb, w_t, w_sh, j_t, ty_t
        )
        c_etm = ce / tb.path_gain  # (8), traction
        c_axle = axle_torque_Nm(tb, c_sh + c_etm)
        l_etm, l_vsi, p_bus, p_bat, i_bat, p_ec = _electric_chain(
            tb, c_etm, w_sh, tmax_sh, i_sh, tx_sh, ocv, p_dis_max, p_chg_max
        )
        j = equivalent_fuel_rate_kg_s(fuel, p_ec, s, tb.lhv_J_kg)  # (22)
        shortfall = cw - c_axle
        j = j + SHORTFALL_KG_S_PER_NM * (shortfall if shortfall >= 0.0 else 0.0)
        costs[n] = j
        prev_ce = ce
        prev_ct = ct
        prev_j = j


@jit
def best_split(grid: np.ndarray, costs: np.ndarray) -> float:
    """Return the split of least cost; ties within :data:`TIE_KG_S` go to the largest u."""
    low = math.inf
    for n in range(costs.shape[0]):
        if costs[n] < low:
            low = costs[n]
    limit = low + TIE_KG_S
    best = -math.inf
    for n in range(costs.shape[0]):
        if costs[n] <= limit and grid[n] > best:
            best = grid[n]
    return best


@jit
def aecms_split(
    tb: PowertrainTables, gear: int, wheel_speed_rad_s: float, throttle_pedal: float, soc: float,
    s: float, dt: float, costs: np.ndarray,
) -> float:
    """Return u* minimising J of (22) over the vehicle's split grid (``costs``: scratch of
    the grid's size)."""
    aecms_costs(tb, gear, wheel_speed_rad_s, throttle_pedal, soc, s, dt, tb.split_grid, costs)
    return best_split(tb.split_grid, costs)


@jit
def equivalence_factor(s_prev: float, s_prev2: float, soc: float, kp: float,
                       soc_ref: float) -> float:
    """Return s(t) by (24): the mean of the two previous values plus kP·(SOCref − SOC)."""
    return 0.5 * (s_prev + s_prev2) + kp * (soc_ref - soc)


@jit
def adapt_equivalence_factor(
    tb: PowertrainTables, s_prev: float, s_prev2: float, soc: float
) -> float:
    """Return s(t) by (24) with the vehicle's kP and SOCref (:func:`equivalence_factor`)."""
    return equivalence_factor(s_prev, s_prev2, soc, tb.psd_kp, tb.psd_soc_ref)


@jit
def equivalent_fuel_rate_kg_s(fuel_rate_kg_s: float, electrochemical_power_W: float, s: float,
                              lhv_J_kg: float) -> float:
    """Return the equivalent fuel rate J = ṁφ + s·P_ec/LHV of (22) [kg/s].

    P_ec = −Ebat·dSOC/dt is the electrochemical power taken from the battery (> 0 when
    discharging). The thesis writes + s·Ebat/LHV·dSOC/dt, which would reward discharging;
    the sign is corrected (docs/deviations).
    """
    return fuel_rate_kg_s + s * electrochemical_power_W / lhv_J_kg


# --------------------------------------------------------------------------- gearbox


@jit
def schedule_gear_at(
    ratios: np.ndarray, idle_rad_s: float, idle_up_rad_s: float, max_speed_rad_s: float,
    speed_min_rad_s: float, speed_span_rad_s: float, throttle_min: float, throttle_span: float,
    brake_min: float, brake_span: float, keep: float, gear: int, shaft_speed_rad_s: float,
    throttle: float, brake: float,
) -> int:
    """Return the gear the shift schedule of §13.1 selects from ``gear``.

    Up-shift line ω_up(kt) = ωt,min + (ωt,max − ωt,min)·clip((kt − kt,min)/(kt,max −
    kt,min), 0, 1), the down-shift line (1 − h)·ω_up(kt), or (1 − h)·ω(kb) with the brake
    load when braking (kb > 0, which never up-shifts); up-shift to the first gear whose
    engine speed is not above the line (and at least ``idle_up`` = idle/(1 − h)),
    down-shift to the lowest gear keeping it under the down-shift line; then the guards:
    idle (a lower gear exists), then over-speed (a higher gear exists) wins. The shaft
    speed is taken as |ωsh|; NaN inputs leave the gear where the comparisons put it.
    """
    n = ratios.shape[0]
    g = 1 if gear < 1 else (n if gear > n else gear)
    w_sh = abs(shaft_speed_rad_s)
    x = (throttle - throttle_min) / throttle_span
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    w_up = speed_min_rad_s + speed_span_rad_s * x
    if brake > 0.0:
        x = (brake - brake_min) / brake_span
        x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
        w_dn = keep * (speed_min_rad_s + speed_span_rad_s * x)
    else:
        w_dn = keep * w_up
    n_above = 0
    n_idle_ok = 0
    n_below = 0
    for r in ratios:
        wi = w_sh * r  # (87) engine speed in every gear
        if wi > w_up:
            n_above += 1
        if wi >= idle_up_rad_s:
            n_idle_ok += 1
        if wi < w_dn:
            n_below += 1
    if brake > 0.0:
        up = g
    else:
        up = n_above + 1 if n_above + 1 < n else n
        up = up if up <= n_idle_ok else n_idle_ok
        up = g if g >= up else up
    new = up if up > g else (g if g < n + 1 - n_below else n + 1 - n_below)
    w_new = w_sh * ratios[new - 1]
    if w_new < idle_rad_s:
        n_at_idle = 0
        for r in ratios:
            if w_sh * r >= idle_rad_s:
                n_at_idle += 1
        new = new if new < n_at_idle else n_at_idle
        new = 1 if new < 1 else new
        w_new = w_sh * ratios[new - 1]
    if w_new > max_speed_rad_s:
        n_over = 0
        for r in ratios:
            if w_sh * r > max_speed_rad_s:
                n_over += 1
        new = n if n < n_over + 1 else n_over + 1
    return new


@jit
def schedule_gear(
    tb: PowertrainTables, gear: int, shaft_speed_rad_s: float, throttle: float, brake: float
) -> int:
    """Return the gear the vehicle's shift schedule selects (:func:`schedule_gear_at`);
    ``throttle`` is what the schedule reads as load (the driver's pedal k)."""
    return schedule_gear_at(
        tb.gear_ratios, tb.shift_idle_rad_s, tb.shift_idle_up_rad_s, tb.gearbox_max_speed_rad_s,
        tb.shift_speed_min_rad_s, tb.shift_speed_span_rad_s, tb.shift_throttle_min,
        tb.shift_throttle_span, tb.shift_brake_min, tb.shift_brake_span, tb.shift_keep, gear,
        shaft_speed_rad_s, throttle, brake,
    )


@jit
def schedule_gear_many(
    ratios: np.ndarray, idle_rad_s: float, idle_up_rad_s: float, max_speed_rad_s: float,
    speed_min_rad_s: float, speed_span_rad_s: float, throttle_min: float, throttle_span: float,
    brake_min: float, brake_span: float, keep: float, gear: np.ndarray,
    shaft_speed_rad_s: np.ndarray, throttle: np.ndarray, brake: np.ndarray, out: np.ndarray,
) -> None:
    """Write :func:`schedule_gear_at` of every entry (1-D inputs of one length)."""
    for k in range(gear.shape[0]):
        out[k] = schedule_gear_at(
            ratios, idle_rad_s, idle_up_rad_s, max_speed_rad_s, speed_min_rad_s,
            speed_span_rad_s, throttle_min, throttle_span, brake_min, brake_span, keep,
            gear[k], shaft_speed_rad_s[k], throttle[k], brake[k],
        )


@jit
def shift_step(
    tb: PowertrainTables, gear: int, target_gear: int, timer_s: float, wheel_speed_rad_s: float,
    throttle_pedal: float, brake_pedal: float, dt: float,
) -> tuple[int, int, float]:
    """Return (gear engaged this step, target gear, shift timer) after one step (§13.1).

    A running 0.1 s dual-clutch shift counts down and engages its target when it runs
    out (no new shift that step); otherwise the schedule reads the driver's pedal k (the
    engine throttle kt of the thesis's schedule jumps with every A-ECMS decision and
    would make the box hunt) and a new gear starts the timer, the old gear still engaged.
    """
    if timer_s > 0.0:
        timer_s -= dt
        if timer_s <= SHIFT_DONE_S:
            return target_gear, target_gear, 0.0
        return gear, target_gear, timer_s
    w_sh = tb.diff_ratio * (wheel_speed_rad_s if wheel_speed_rad_s > 0.0 else 0.0)
    load = throttle_pedal if brake_pedal <= 0.0 else 0.0
    new = schedule_gear(tb, gear, w_sh, load, brake_pedal)
    if new != gear:
        return gear, new, tb.shift_time_s
    return gear, target_gear, 0.0


# --------------------------------------------------------------------------- batches

LIMIT_FIELDS = PathLimits._fields[:7]
"""Columns of :func:`path_limits_many`'s output (``engine_available`` 0/1)."""


@jit
def path_limits_many(
    tb: PowertrainTables, gear: np.ndarray, wheel_speed_rad_s: np.ndarray, soc: np.ndarray,
    dt: float, out: np.ndarray,
) -> None:
    """Write :func:`path_limits` of every state (1-D inputs of one length) into the rows
    of ``out`` (columns :data:`LIMIT_FIELDS`)."""
    for n in range(gear.shape[0]):
        lim = path_limits(tb, gear[n], wheel_speed_rad_s[n], soc[n], dt)
        out[n, 0] = lim.thermal_max_Nm
        out[n, 1] = lim.electric_max_Nm
        out[n, 2] = lim.electric_min_Nm
        out[n, 3] = lim.shaft_speed_rad_s
        out[n, 4] = lim.engine_speed_rad_s
        out[n, 5] = lim.gear_ratio
        out[n, 6] = 1.0 if lim.engine_available else 0.0


@jit
def solve_many(
    tb: PowertrainTables, gear: np.ndarray, wheel_speed_rad_s: np.ndarray,
    throttle_pedal: np.ndarray, brake_pedal: np.ndarray, split: np.ndarray, soc: np.ndarray,
    dt: float, out: np.ndarray,
) -> None:
    """Write :func:`solve` of every state (1-D inputs of one length) into the rows of
    ``out`` (columns :data:`FLOW_FIELDS`)."""
    for n in range(gear.shape[0]):
        solve(tb, gear[n], wheel_speed_rad_s[n], throttle_pedal[n], brake_pedal[n], split[n],
              soc[n], dt, out[n])


@parallel_jit
def solve_many_parallel(
    tb: PowertrainTables, gear: np.ndarray, wheel_speed_rad_s: np.ndarray,
    throttle_pedal: np.ndarray, brake_pedal: np.ndarray, split: np.ndarray, soc: np.ndarray,
    dt: float, out: np.ndarray,
) -> None:
    """:func:`solve_many` spread over the cores (``prange``)."""
    for n in prange(gear.shape[0]):
        solve(tb, gear[n], wheel_speed_rad_s[n], throttle_pedal[n], brake_pedal[n], split[n],
              soc[n], dt, out[n])


# --------------------------------------------------------------------------- one car's state

POWERTRAIN_STATE = (
    "soc",
    "gear",
    "time_s",
    "fuel_used_kg",
    "last_throttle",
    "shift_timer_s",
    "target_gear",
    "s",
    "s_prev",
    "s_prev2",
    "since_adapt_s",
    "energy_fuel_J",
    "energy_electrochemical_J",
    "energy_wheel_J",
    "energy_wheel_positive_J",
    "energy_regen_J",
    "energy_friction_brake_J",
    "energy_loss_ice_J",
    "energy_loss_clutches_J",
    "energy_loss_gearbox_J",
    "energy_loss_differential_J",
    "energy_loss_etm_J",
    "energy_loss_vsi_J",
    "energy_loss_dcdc_J",
    "energy_loss_battery_J",
)
"""One car's powertrain memory as a float64 row (``hev_gym.sim.powertrain.PowertrainState``):
SOC, gear and shift, fuel, A-ECMS equivalence factors, and the audit's energies [J]."""
(
    P_SOC, P_GEAR, P_TIME, P_FUEL_USED, P_LAST_THROTTLE, P_SHIFT_TIMER, P_TARGET_GEAR, P_S,
    P_S_PREV, P_S_PREV2, P_SINCE_ADAPT, P_E_FUEL, P_E_EC, P_E_WHEEL, P_E_WHEEL_POSITIVE,
    P_E_REGEN, P_E_FRICTION_BRAKE, P_E_LOSS_ICE,
) = range(18)
"""Indices of :data:`POWERTRAIN_STATE`; the eight losses follow P_E_LOSS_ICE in the order
of ``hev_gym.sim.powertrain.LOSS_NAMES``."""
N_POWERTRAIN_STATE = len(POWERTRAIN_STATE)


@jit
def account(tb: PowertrainTables, P: np.ndarray, flows: np.ndarray, wheel_speed_rad_s: float,
            dt: float) -> None:
    """Book one step's flows into a car's powertrain row ``P``: the audit's energies, SOC,
    fuel, the engine throttle and the clock."""
    w = wheel_speed_rad_s if wheel_speed_rad_s > 0.0 else 0.0
    fuel = flows[F_FUEL_RATE]
    P[P_E_FUEL] += tb.lhv_J_kg * fuel * dt
    P[P_E_EC] += flows[F_EC_POWER] * dt
    p_wheel = flows[F_AXLE_TORQUE] * w
    P[P_E_WHEEL] += p_wheel * dt
    P[P_E_WHEEL_POSITIVE] += (p_wheel if p_wheel > 0.0 else 0.0) * dt
    P[P_E_REGEN] += flows[F_REGEN] * w * dt
    P[P_E_FRICTION_BRAKE] += 2.0 * (flows[F_FRONT_BRAKE] + flows[F_REAR_BRAKE]) * w * dt
    for j in range(8):
        P[P_E_LOSS_ICE + j] += flows[F_LOSS_ICE + j] * dt
    P[P_SOC] = flows[F_SOC_NEXT]
    P[P_FUEL_USED] += fuel * dt
    P[P_LAST_THROTTLE] = flows[F_THROTTLE]
    P[P_TIME] += dt


@jit
def shift_state(tb: PowertrainTables, P: np.ndarray, wheel_speed_rad_s: float,
                throttle_pedal: float, brake_pedal: float, dt: float) -> int:
    """Return the gear engaged for this step from a car's powertrain row, advancing its
    shift (:func:`shift_step`)."""
    g, target, timer = shift_step(tb, int(P[P_GEAR]), int(P[P_TARGET_GEAR]), P[P_SHIFT_TIMER],
                                  wheel_speed_rad_s, throttle_pedal, brake_pedal, dt)
    P[P_GEAR] = g
    P[P_TARGET_GEAR] = target
    P[P_SHIFT_TIMER] = timer
    return g


@jit
def saturate_split_many(cw: np.ndarray, u: np.ndarray, e_max: np.ndarray, e_min: np.ndarray,
                        ct_max: np.ndarray, ce_out: np.ndarray, ct_out: np.ndarray) -> None:
    """Write :func:`saturate_split` of every entry (1-D inputs of one length)."""
    for n in range(cw.shape[0]):
        ce_out[n], ct_out[n] = saturate_split(cw[n], u[n], e_max[n], e_min[n], ct_max[n])
