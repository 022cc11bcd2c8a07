"""One powertrain step (Part I §3, §6–§14): pedal + split -> torques, fuel, currents, SOC.

Forward-facing, as the thesis: the driver's pedal (throttle k or brake kb) and the
power split u come in with the speed of the driven wheels; out come the axle torque,
the friction brake torques, the fuel rate, the battery current and the next SOC, and
every loss on the way, so that per step (and so per episode)

    LHV·ṁφ + P_ec = C_axle·ω_wheel + Σ losses          (energy audit, SPEC §9)

holds to float precision. P_ec = −Ebat·dSOC/dt is the electrochemical power of (19).

Path torques: thermal (7) Ct = ηdiff·idiff·ηclutch·ηgb·ig·ηclutch·Cice, electric (8)
Ce = ηdiff·idiff·Cetm; the differential efficiency acts on the net shaft torque
(93)(94), so an engine charging the battery through the motor does not pay the
differential twice. Braking: (25)–(29) with regeneration first on the rear axle.

:func:`solve` is pure and vectorised: every argument may be an array (a grid of
candidate splits for A-ECMS, or a batch of vehicles' states); :class:`Powertrain`
adds the state (SOC, fuel, gear and its shift timer, A-ECMS equivalence factor).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.constants import GASOLINE_LHV_J_KG
from hev_gym.psd import adapt_equivalence_factor, equivalent_fuel_rate_kg_s, saturate_split
from hev_gym.vehicle import Vehicle

CLUTCH_EFFICIENCY = 0.95
"""ηclutch of (7): each of the two clutches on the thermal path (§3.1)."""

LOSS_NAMES = (
    "ice", "clutches", "gearbox", "differential", "etm", "vsi", "dcdc", "battery",
)
"""Named losses of the energy audit, in the order power meets them."""


@dataclass(frozen=True)
class Flows:
    """Everything one powertrain step computes (arrays broadcast over the inputs).

    Torques in N·m, speeds in rad/s, powers in W; ``axle_torque_Nm`` is the powertrain
    torque on the driven axle (both wheels together), positive driving.
    """

    gear: np.ndarray
    shaft_speed_rad_s: np.ndarray
    engine_speed_rad_s: np.ndarray
    engine_on: np.ndarray
    throttle: np.ndarray
    motor_load: np.ndarray
    engine_torque_Nm: np.ndarray
    motor_torque_Nm: np.ndarray
    axle_torque_Nm: np.ndarray
    demand_Nm: np.ndarray
    thermal_max_Nm: np.ndarray
    electric_max_Nm: np.ndarray
    electric_min_Nm: np.ndarray
    front_brake_per_wheel_Nm: np.ndarray
    rear_brake_per_wheel_Nm: np.ndarray
    regen_axle_Nm: np.ndarray
    fuel_rate_kg_s: np.ndarray
    bus_power_W: np.ndarray
    battery_power_W: np.ndarray
    battery_current_A: np.ndarray
    electrochemical_power_W: np.ndarray
    soc_next: np.ndarray
    losses_W: dict[str, np.ndarray]

    @property
    def wheel_power_W(self) -> np.ndarray:
        """Return the powertrain power delivered to the driven axle [W]."""
        return self.axle_torque_Nm * self.shaft_speed_rad_s / self._diff_ratio

    _diff_ratio: float = 1.0


def path_limits(
    vehicle: Vehicle,
    gear: ArrayLike,
    wheel_speed_rad_s: ArrayLike,
    soc: ArrayLike,
    dt_s: float,
) -> tuple[np.ndarray, ...]:
    """Return (Ct,Max, Ce,Max, Ce,Min) at the axle [N·m] and the engine/shaft speeds.

    Ct,Max by (7) with the full-load curve; zero when the engine speed ig·ωsh is below
    idle or above its maximum (the clutch would have to slip; the thesis is silent —
    the motor launches the car). Ce,Max / Ce,Min by (8) from the motor envelope, cut by
    the battery current limits (67) and the SOC window through the DC/DC efficiencies.
    """
    d = vehicle.design
    i_diff = d.differential.ratio
    eta_diff = d.differential.efficiency
    ratios = np.asarray(d.gearbox.ratios)
    gear = np.asarray(gear)
    ig = ratios[np.clip(gear, 1, 6) - 1]
    w_sh = i_diff * np.asarray(wheel_speed_rad_s, dtype=float)  # (93)
    w_sh = np.maximum(w_sh, 0.0)
    w_t = ig * w_sh  # (87)
    eng = vehicle.engine
    available = (w_t >= eng.idle_speed_rad_s) & (w_t <= eng.max_speed_rad_s)
    eta_gb = vehicle.gearbox.efficiency(w_t, 1.0)
    c_ice_max = eng.max_torque_Nm(w_t)
    ct_max = np.where(
        available,
        eta_diff * i_diff * CLUTCH_EFFICIENCY**2 * eta_gb * ig * np.maximum(c_ice_max, 0.0),  # (7)
        0.0,
    )
    motor = vehicle.motor
    bat = vehicle.battery
    pe = vehicle.power_electronics
    i_dis, i_chg = bat.current_limits_A(soc, dt_s)
    # terminal power at the current limits; P = U(I)·I peaks at E/(2R), beyond which the
    # small root of current_for_power stays below the limit anyway
    p_bat_max = np.minimum(i_dis * bat.terminal_voltage_V(soc, i_dis), bat.max_discharge_power_W(soc))
    p_bat_min = -np.minimum(i_chg * bat.terminal_voltage_V(soc, -i_chg), bat.max_charge_power_W(soc))
    p_bus_max = p_bat_max * pe.design.boost_efficiency
    p_bus_min = p_bat_min / pe.design.buck_efficiency
    t_gen_max, t_mot_max = motor.torque_limits_Nm(w_sh, p_bus_min, p_bus_max)
    # (8) for traction; a negative motor torque is power flowing wheel -> motor
    ce_max = np.where(t_mot_max >= 0, eta_diff * i_diff * t_mot_max, i_diff * t_mot_max / eta_diff)
    ce_min = np.where(t_gen_max >= 0, eta_diff * i_diff * t_gen_max, i_diff * t_gen_max / eta_diff)
    return ct_max, ce_max, ce_min, w_sh, w_t, ig, available


def traction_split(
    eta_diff: float, throttle_pedal: np.ndarray, split: np.ndarray, limits: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (Cw, Ce, Ct) [N·m at the wheels]: the driver's demand Cw = k·(Ce,Max + Ct,Max)
    and its electric and thermal shares, split by u and saturated per Fig. 18 / (23),
    before any braking.

    In traction (8) Ce = ηdiff·idiff·Cetm holds for both signs (the charging power of u < 0
    never crosses the differential), so the electric limits are taken in that convention.
    ``limits`` is the :func:`path_limits` tuple; ``throttle_pedal`` and ``split`` are
    already clipped.
    """
    ct_max, ce_max, ce_min = limits[0], limits[1], limits[2]
    e_max = np.where(ce_max >= 0, ce_max, ce_max * eta_diff**2)
    e_min = np.where(ce_min >= 0, ce_min, ce_min * eta_diff**2)
    cw = throttle_pedal * (e_max + ct_max)
    ce, ct = saturate_split(cw, split, e_max, e_min, ct_max)
    return cw, ce, ct


def solve(
    vehicle: Vehicle,
    *,
    gear: ArrayLike,
    wheel_speed_rad_s: ArrayLike,
    throttle_pedal: ArrayLike,
    brake_pedal: ArrayLike,
    split: ArrayLike,
    soc: ArrayLike,
    dt_s: float,
    limits: tuple[np.ndarray, ...] | None = None,
) -> Flows:
    """Return the :class:`Flows` of one step; pure and vectorised over its arguments.

    Args:
        vehicle: the built vehicle.
        gear: engaged gear 1..6.
        wheel_speed_rad_s: mean speed of the driven wheels ω_w ≥ 0.
        throttle_pedal: driver throttle k ∈ [0, 1] (Fig. 18: Cw = k·(Ce,Max + Ct,Max)).
        brake_pedal: driver brake load kb ∈ [0, 1] (25); when > 0 the throttle is ignored.
        split: u ∈ [-1, 1] of (23).
        soc: battery state of charge.
        dt_s: step length (for the SOC-window current limits).
        limits: optional precomputed :func:`path_limits` result for these inputs.
    """
    d = vehicle.design
    i_diff = d.differential.ratio
    eta_diff = d.differential.efficiency
    if limits is None:
        limits = path_limits(vehicle, gear, wheel_speed_rad_s, soc, dt_s)
    ct_max, ce_max, ce_min, w_sh, w_t, ig, available = limits
    w_w = np.maximum(np.asarray(wheel_speed_rad_s, dtype=float), 0.0)
    kb = np.clip(np.asarray(brake_pedal, dtype=float), 0.0, 1.0)
    braking = kb > 0.0
    k = np.where(braking, 0.0, np.clip(np.asarray(throttle_pedal, dtype=float), 0.0, 1.0))
    u = np.clip(np.asarray(split, dtype=float), -1.0, 1.0)

    # -- traction: demand and split (Fig. 18, (23)) ----------------------------------
    cw, ce, ct = traction_split(eta_diff, k, u, limits)

    # -- braking: (25)-(29), regeneration first on the rear axle ---------------------
    front_pw, rear_axle = vehicle.brakes.torques_Nm(kb)
    regen_cap = np.maximum(-ce_min, 0.0)
    regen, rear_pw = vehicle.brakes.blend_regen(rear_axle, regen_cap)
    # the motor never runs above what the battery can feed, even when braking lightly
    ce = np.where(braking, np.minimum(-regen, ce_max), ce)
    ct = np.where(braking, 0.0, ct)
    front_pw = np.where(braking, front_pw, 0.0)
    rear_pw = np.where(braking, rear_pw, 0.0)
    regen = np.where(braking, regen, 0.0)

    # -- engine: on when the thermal path carries torque ------------------------------
    engine_on = (ct > 1e-9) & available
    eta_gb = vehicle.gearbox.efficiency(w_t, 1.0)
    thermal_gain = eta_diff * i_diff * CLUTCH_EFFICIENCY**2 * eta_gb * ig
    c_ice_req = np.where(engine_on, ct / np.where(engine_on, thermal_gain, 1.0), 0.0)
    eng = vehicle.engine
    kt = np.where(engine_on, eng.throttle_for_torque(c_ice_req, w_t), 0.0)
    c_ice = np.where(engine_on, eng.torque_Nm(kt, w_t), 0.0)
    c_ice = np.where(engine_on, np.maximum(c_ice, 0.0), 0.0)
    fuel = np.where(engine_on, eng.fuel_rate_kg_s(kt, w_t), 0.0)
    fuel = np.maximum(fuel, 0.0)
    p_ice = c_ice * w_t
    p_into_gb = CLUTCH_EFFICIENCY * p_ice
    p_shaft_thermal = eta_gb * p_into_gb
    p_after_c2 = CLUTCH_EFFICIENCY * p_shaft_thermal
    c_sh = np.where(w_sh > 0, p_after_c2 / np.where(w_sh > 0, w_sh, 1.0), 0.0)

    # -- motor torque from the electric path share ----------------------------------
    # traction (8): Ce = ηdiff·idiff·Cetm; braking: the wheels drive the motor
    c_etm = np.where(braking, ce * eta_diff / i_diff, ce / (eta_diff * i_diff))
    c_hev = c_sh + c_etm  # (94)
    c_axle = vehicle.differential.axle_torque_Nm(c_hev)  # (93)
    ke = np.where(c_etm >= 0, c_etm / np.maximum(vehicle.motor.max_torque_Nm_at(w_sh), 1e-9),
                  c_etm / np.maximum(vehicle.motor.max_generating_torque_Nm_at(w_sh), 1e-9))

    # -- electric chain: motor + VSI -> DC/DC -> battery --------------------------------
    motor = vehicle.motor
    p_bus = motor.bus_power_W(c_etm, w_sh)
    l_etm = motor.losses_W(c_etm, w_sh)
    l_vsi = motor.vsi_loss_W(c_etm, w_sh)
    pe = vehicle.power_electronics
    p_bat = pe.battery_power_W(p_bus)
    l_dcdc = pe.converter_loss_W(p_bus)
    bat = vehicle.battery
    i_bat = bat.current_for_power(p_bat, soc)
    i_bat = np.nan_to_num(i_bat, nan=0.0)
    p_ec = bat.electrochemical_power_W(i_bat)
    l_bat = bat.loss_W(soc, i_bat)
    soc_next = bat.next_soc(soc, i_bat, dt_s)

    losses = {
        "ice": GASOLINE_LHV_J_KG * fuel - p_ice,
        "clutches": p_ice - p_into_gb + p_shaft_thermal - p_after_c2,
        "gearbox": p_into_gb - p_shaft_thermal,
        "differential": c_hev * w_sh - c_axle * w_w,
        "etm": l_etm,
        "vsi": l_vsi,
        "dcdc": l_dcdc,
        "battery": l_bat,
    }
    flows = Flows(
        gear=np.asarray(gear),
        shaft_speed_rad_s=w_sh,
        engine_speed_rad_s=w_t,
        engine_on=engine_on,
        throttle=kt,
        motor_load=ke,
        engine_torque_Nm=c_ice,
        motor_torque_Nm=c_etm,
        axle_torque_Nm=c_axle,
        demand_Nm=cw,
        thermal_max_Nm=ct_max,
        electric_max_Nm=ce_max,
        electric_min_Nm=ce_min,
        front_brake_per_wheel_Nm=front_pw,
        rear_brake_per_wheel_Nm=rear_pw,
        regen_axle_Nm=regen,
        fuel_rate_kg_s=fuel,
        bus_power_W=p_bus,
        battery_power_W=p_bat,
        battery_current_A=i_bat,
        electrochemical_power_W=p_ec,
        soc_next=soc_next,
        losses_W=losses,
        _diff_ratio=i_diff,
    )
    return flows


def aecms_split(
    vehicle: Vehicle,
    *,
    gear: int,
    wheel_speed_rad_s: float,
    throttle_pedal: float,
    soc: float,
    s: float,
    dt_s: float,
    split_grid: np.ndarray | None = None,
) -> float:
    """Return u* minimising the equivalent fuel rate J of (22) over a grid of splits.

    Every candidate runs through the same :func:`solve` as the step itself (vectorised
    over the grid), so the choice accounts for every efficiency and limit. Ties (e.g.
    zero demand) resolve to the split closest to pure electric.
    """
    grid = vehicle.design.psd.split_grid() if split_grid is None else np.asarray(split_grid)
    limits = path_limits(vehicle, gear, wheel_speed_rad_s, soc, dt_s)
    f = solve(
        vehicle,
        gear=gear,
        wheel_speed_rad_s=wheel_speed_rad_s,
        throttle_pedal=throttle_pedal,
        brake_pedal=0.0,
        split=grid,
        soc=soc,
        dt_s=dt_s,
        limits=limits,
    )
    j = equivalent_fuel_rate_kg_s(f.fuel_rate_kg_s, f.electrochemical_power_W, s, GASOLINE_LHV_J_KG)
    # a split that fails to deliver the demand is not a valid optimum
    shortfall = np.maximum(f.demand_Nm - (f.axle_torque_Nm), 0.0)
    j = j + 1e-3 * shortfall  # kg/s per N·m: far above any fuel-rate difference
    j = np.broadcast_to(j, grid.shape)
    best = np.flatnonzero(j <= j.min() + 1e-15)
    return float(grid[best[np.argmax(grid[best])]])


@dataclass
class PowertrainState:
    """The powertrain's memory between steps."""

    soc: float
    gear: int = 1
    time_s: float = 0.0
    fuel_used_kg: float = 0.0
    last_throttle: float = 0.0
    shift_timer_s: float = 0.0
    target_gear: int = 1
    s: float = 2.5
    s_prev: float = 2.5
    s_prev2: float = 2.5
    since_adapt_s: float = 0.0
    energy_J: dict[str, float] = field(default_factory=dict)


class Powertrain:
    """Stateful powertrain: gear logic with its shift time, SOC, fuel, A-ECMS memory and
    the energy accumulators of the audit."""

    def __init__(self, vehicle: Vehicle, soc_init: float | None = None) -> None:
        self.vehicle = vehicle
        self.reset(soc_init)

    def reset(self, soc_init: float | None = None) -> PowertrainState:
        """Return a fresh state (gear 1, full tank, SOC from the design unless given)."""
        d = self.vehicle.design
        soc = d.battery.soc_init if soc_init is None else float(soc_init)
        s0 = d.psd.s_init
        self.state = PowertrainState(soc=soc, s=s0, s_prev=s0, s_prev2=s0)
        self.state.energy_J = {k: 0.0 for k in ("fuel", "electrochemical", "wheel", "wheel_positive", "regen", "friction_brake")}
        self.state.energy_J.update({f"loss_{k}": 0.0 for k in LOSS_NAMES})
        return self.state

    def select_gear(self, wheel_speed_rad_s: float, throttle_pedal: float, brake_pedal: float, dt_s: float) -> int:
        """Return the gear engaged for this step, advancing the 0.1 s shift (§13.1)."""
        st = self.state
        gb = self.vehicle.gearbox
        w_sh = self.vehicle.design.differential.ratio * max(wheel_speed_rad_s, 0.0)
        if st.shift_timer_s > 0.0:
            st.shift_timer_s -= dt_s
            if st.shift_timer_s <= 1e-12:
                st.shift_timer_s = 0.0
                st.gear = st.target_gear
            return st.gear
        # the schedule reads the driver's pedal k: the engine throttle kt of the thesis's
        # schedule jumps with every A-ECMS decision and would make the box hunt
        load = throttle_pedal if brake_pedal <= 0 else 0.0
        new = int(gb.select_gear(st.gear, w_sh, load, brake_pedal))
        if new != st.gear:
            st.target_gear = new
            st.shift_timer_s = self.vehicle.design.gearbox.shift_time_s
        return st.gear

    def aecms(self, wheel_speed_rad_s: float, throttle_pedal: float, dt_s: float) -> float:
        """Return the A-ECMS split u* for this step and adapt s every Δt by (24)."""
        st = self.state
        psd = self.vehicle.design.psd
        st.since_adapt_s += dt_s
        if st.since_adapt_s >= psd.adapt_period_s - 1e-12:
            st.since_adapt_s = 0.0
            new_s = adapt_equivalence_factor(st.s_prev, st.s_prev2, st.soc, psd)
            st.s_prev2, st.s_prev = st.s_prev, new_s
            st.s = new_s
        gear = self.state.gear
        if np.ndim(wheel_speed_rad_s) == 0 and np.ndim(throttle_pedal) == 0 and np.ndim(st.soc) == 0:
            # one state: the scalar twin, equal to aecms_split bit for bit (powertrain_fast)
            from hev_gym.powertrain_fast import fast_powertrain

            return fast_powertrain(self.vehicle).aecms_split(
                gear=gear, wheel_speed_rad_s=wheel_speed_rad_s, throttle_pedal=throttle_pedal,
                soc=st.soc, s=st.s, dt_s=dt_s,
            )
        return aecms_split(
            self.vehicle, gear=gear, wheel_speed_rad_s=wheel_speed_rad_s,
            throttle_pedal=throttle_pedal, soc=st.soc, s=st.s, dt_s=dt_s,
        )

    def step(
        self,
        *,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        brake_pedal: float,
        split: float,
        dt_s: float,
    ) -> Flows:
        """Advance one step with the given pedal and split; return its flows."""
        st = self.state
        gear = self.select_gear(wheel_speed_rad_s, throttle_pedal, brake_pedal, dt_s)
        f = solve(
            self.vehicle, gear=gear, wheel_speed_rad_s=wheel_speed_rad_s,
            throttle_pedal=throttle_pedal, brake_pedal=brake_pedal, split=split,
            soc=st.soc, dt_s=dt_s,
        )
        self.account(f, wheel_speed_rad_s, dt_s)
        return f

    def account(self, f: Flows, wheel_speed_rad_s: float, dt_s: float) -> None:
        """Book one step's flows: energies of the audit, SOC, fuel, last throttle, time."""
        st = self.state
        w_w = max(wheel_speed_rad_s, 0.0)
        fuel = float(f.fuel_rate_kg_s)
        e = st.energy_J
        e["fuel"] += GASOLINE_LHV_J_KG * fuel * dt_s
        e["electrochemical"] += float(f.electrochemical_power_W) * dt_s
        p_wheel = float(f.axle_torque_Nm) * w_w
        e["wheel"] += p_wheel * dt_s
        e["wheel_positive"] += max(p_wheel, 0.0) * dt_s
        e["regen"] += float(f.regen_axle_Nm) * w_w * dt_s
        e["friction_brake"] += (
            2.0 * (float(f.front_brake_per_wheel_Nm) + float(f.rear_brake_per_wheel_Nm)) * w_w * dt_s
        )
        for k in LOSS_NAMES:
            e[f"loss_{k}"] += float(f.losses_W[k]) * dt_s
        st.soc = float(f.soc_next)
        st.fuel_used_kg += fuel * dt_s
        st.last_throttle = float(f.throttle)
        st.time_s += dt_s

    def audit(self) -> dict[str, float]:
        """Return the episode energy audit: inputs, outputs, losses and the relative error."""
        e = self.state.energy_J
        inputs = e["fuel"] + e["electrochemical"]
        losses = sum(e[f"loss_{k}"] for k in LOSS_NAMES)
        out = e["wheel"] + losses
        scale = max(abs(e["fuel"]) + abs(e["electrochemical"]), 1e-9)
        return {
            "fuel_J": e["fuel"],
            "electrochemical_J": e["electrochemical"],
            "wheel_J": e["wheel"],
            "losses_J": losses,
            **{f"loss_{k}_J": e[f"loss_{k}"] for k in LOSS_NAMES},
            "relative_error": (inputs - out) / scale,
        }
