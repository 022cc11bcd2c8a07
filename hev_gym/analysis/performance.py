"""Pure longitudinal performance tests — thesis Part II §2, (100)–(111), Part III T17/T21/T25.

Returns, for a built vehicle, the "pure performances" table of the thesis: top speed,
0–100 km/h, 40–120 km/h and 100–0 km/h times and distances, and the gradeability.

Road and car (Part II §2.1): a straight, flat road (α = 0), the car a rigid body with the
driveline inertia folded into the effective mass. Every test runs forward in time from
SOC = ``battery.soc_init`` with the powertrain kernel (:mod:`hev_gym.kernels.powertrain`,
one state per call):

* longitudinal dynamics (1) with the effective mass (90), me·dv/dt = Fw − Rx,f − Rx,r − Daero,
  Fw = C_axle/Re the powertrain's axle torque at the wheel radius; rolling resistance (9)
  Rx = ϕ·ΣWi with ΣWi = m·g − Laero (2); drag (96) plus the wing's induced drag (99);
* (90) with the engaged gear while the engine is clutched in, with the motor-shaft ratio
  alone (me = (1.04 + 0.0025·idiff²)·m) while it is declutched and off, as the 1-D chassis
  of HEVCycle-v0 (docs/deviations/cycle_env.md);
* the traction limit of the driven rear axle: the tyres transmit at most
  2·Dx(Wr/2), the peak of the Bakker–Nyborg–Pacejka Fx curve (``Tire.max_longitudinal_N``,
  µttg included), with the rear load Wr of (5) — static share, longitudinal load transfer
  m·ax·h/L, drag at the CG height, lift share and aero pitch moment. Of the powertrain's
  force, (me − m)·a spins up the rotating parts; only the rest, Fw − (me − m)·a, reaches the
  road, so a traction-limited car accelerates at (Fx,max − R − D)/m and the powertrain is
  asked for exactly me·a + R + D (ideal traction control: the throttle k is reduced, the
  wheels never spin beyond the tyre's peak);
* full pedal k = 1 and the split that maximises wheel torque: at k = 1 the PSD demand
  Cw = Ce,Max + Ct,Max saturates both paths whatever u ∈ [0, 1] (Fig. 18); u = 1 is passed,
  so when traction control lowers k the motor carries the torque first and the engine the
  rest;
* gears: the vehicle's shift schedule (``Powertrain.select_gear``, the driver's pedal held
  at 1, 0.1 s dual-clutch shifts) — ``gears="schedule"``, the default — or the gear with
  the largest acceleration at every step (not the largest force: a low gear also has its
  larger reflected inertia (90) to spin up), through the same 0.1 s shift
  (``gears="best"``, the greedy form of the thesis's Fig. 66 up-shift criterion);
* braking at full pedal kb = 1: disc torques (25)–(28), regeneration first on the rear
  axle (29) through the powertrain; each axle transmits at most its tyres' peak force at
  its load of (4)(5) (ideal ABS: no wheel locks, the excess pedal torque is not applied).
  The rotating inertia is taken on the rear (driven) side, which must brake it as well;
* the mass is the full-tank mass (the < 0.5 kg of fuel a run burns is not taken off);
  explicit Euler at ``dt_s`` = 0.01 s (halving it changes every result by < 0.03 %).

Top speed: the forward run from rest continues at full pedal until the car is within
1 km/h of the speed where the full-pedal force equals the road load (103); vmax is that
balance speed (the asymptote of the run), or the speed limit if the car reaches it with
force to spare: the engine's 6000 rpm (50) in the top gear — the powertrain drops the
thermal path above it — or the ETM's maximum shaft speed ωsh,Max of (50) (the same wheel
speed by construction; ``powertrain.solve`` does not cut the motor there, so the runs
here release the pedal above it, an over-speed governor). ``vmax_limit`` says which binds.

Gradeability: (105)–(107) powertrain condition with the clutch slipping at the engine's
peak torque and the ETM's starting torque, solved exactly with Rx = ϕ·m·g·cos α (the
printed (107) leaves Rx(α) implicit); (108)–(110) tyre condition with µttg the tyre
model's peak friction Dx(Wr/2)/(Wr/2) at the rear corner load (109) on the slope
(iterated: µ depends on the load); (111) the smaller angle; reported as 100·tan α.

Thesis results (Part III, pure performances) against the model with the bundled vehicles
(dt 0.01 s, gear schedule; ``hev-gym perf``), thesis value first:

==================  ===========================  ===========================  ===========================
test                eco T17 / model              neutral T21 / model          sport T25 / model
==================  ===========================  ===========================  ===========================
vmax [km/h]         194.9 / 234.8 (road load)    241.0 / 213.0 (speed limit)  227.6 / 213.0 (speed limit)
0–100 [s], [m]      9.10, 117 / 9.76, 136        5.85, 88 / 8.33, 118         6.13, 92 / 7.67, 108
40–120 [s], [m]     8.56, 185 / 8.38, 193        10.23, 293 / 7.56, 178       6.12, 146 / 6.91, 163
100–0 [s], [m]      2.85, 39.5 / 2.75, 37.9      2.63, 36.5 / 2.73, 37.6      — / 2.70, 37.3
==================  ===========================  ===========================  ===========================

No constant is fitted to these numbers; the gaps are discussed in
docs/deviations/performance.md.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import Vehicle, VehicleDesign, load_vehicle
from hev_gym.core.checks import require_range
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.powertrain import FlowRow, Powertrain, path_limits

KMH = 1.0 / 3.6
"""One km/h in m/s."""

PERFORMANCE_KEYS = (
    "vmax_kmh",
    "t_0_100_s",
    "d_0_100_m",
    "t_40_120_s",
    "d_40_120_m",
    "t_100_0_s",
    "d_100_0_m",
    "max_grade_pct",
)
"""Keys of :func:`run_performance`, in table order (SPEC §6 ``hev-gym perf --json``)."""

GEAR_MODES = ("schedule", "best")
"""Gear choices of the acceleration runs (module docstring)."""

THESIS_RESULTS: dict[str, dict[str, float | None]] = {
    # Table 17, economical use (T16 vehicle)
    "thesis_eco": {
        "vmax_kmh": 194.940,
        "t_0_100_s": 9.1027,
        "d_0_100_m": 116.721,
        "t_40_120_s": 8.563,
        "d_40_120_m": 185.168,
        "t_100_0_s": 2.845,
        "d_100_0_m": 39.517,
        "max_grade_pct": None,
    },
    # Table 21, neutral driving (T20 vehicle)
    "thesis_neutral": {
        "vmax_kmh": 241.003,
        "t_0_100_s": 5.853,
        "d_0_100_m": 87.688,
        "t_40_120_s": 10.225,
        "d_40_120_m": 293.004,
        "t_100_0_s": 2.627,
        "d_100_0_m": 36.484,
        "max_grade_pct": None,
    },
    # Table 25, sportive use (T24 vehicle); the thesis gives no 100-0 column there
    "thesis_sport": {
        "vmax_kmh": 227.615,
        "t_0_100_s": 6.129,
        "d_0_100_m": 92.109,
        "t_40_120_s": 6.116,
        "d_40_120_m": 145.95,
        "t_100_0_s": None,
        "d_100_0_m": None,
        "max_grade_pct": None,
    },
}
"""Pure-performance results of the thesis (Part III T17, T21, T25); None where not given.
The thesis gives no gradeability number for its vehicles."""

_FIXED_POINT_ITERATIONS = 40
"""Cap on the iterations of the load-transfer fixed points (each contracts by ≈ µ·h/L ≈ 0.2)."""

_FIXED_POINT_TOL_M_S2 = 1e-10
"""The load-transfer fixed points stop when the acceleration changes by less than this."""


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class RunTrace:
    """Time history of one forward run (arrays of equal length, one entry per step end).

    Attributes:
        time_s, speed_m_s, distance_m, accel_m_s2: kinematics of the car.
        gear: engaged gear.
        soc: battery state of charge.
        axle_force_N: powertrain axle torque / Re [N] (< 0: regeneration).
        ground_force_N: total longitudinal tyre force on the road [N] (< 0 braking).
        limited: True where the tyres (traction control / ABS) limited the force.
        road_load_N: rolling resistance (9) + drag (96) at the step's start speed [N].
        regen_power_W: power taken by regeneration at the axle over the step [W] (braking).
        friction_brake_power_W: power dissipated in the discs over the step [W] (braking).

    The step powers are at the step's mean speed (the speed the distance integrates), so
    a stop's kinetic energy ½·me·v0² equals Σ (regen + discs + road load·v̄)·Δt exactly.
    """

    time_s: np.ndarray
    speed_m_s: np.ndarray
    distance_m: np.ndarray
    accel_m_s2: np.ndarray
    gear: np.ndarray
    soc: np.ndarray
    axle_force_N: np.ndarray
    ground_force_N: np.ndarray
    limited: np.ndarray
    road_load_N: np.ndarray
    regen_power_W: np.ndarray
    friction_brake_power_W: np.ndarray


@dataclass(frozen=True)
class PerformanceResult:
    """Everything one performance study computes (:func:`run_performance_detailed`).

    The eight SPEC keys are fields of the same name; the rest explain them.

    Attributes:
        vehicle: vehicle name.
        gears: gear mode of the acceleration runs (``GEAR_MODES``).
        vmax_limit: what sets vmax: ``"road_load"``, ``"speed_limit"`` (the engine's
            6000 rpm in the top gear = the ETM's ωsh,Max, the same wheel speed by (50)),
            ``"engine_speed_limit"``, ``"motor_speed_limit"`` (when they differ) or
            ``"stalled"`` (the run stopped gaining speed short of the balance).
        t_vmax_s, d_vmax_m: time and distance of the standing start to vmax − 1 km/h.
        grade_powertrain_pct, grade_tyre_pct: (107) and (110) as 100·tan α.
        grade_limit: ``"powertrain"`` or ``"tyres"``, the smaller of (111).
        traction_limited_s: time of the 0–100 run spent at the tyres' limit.
        regen_100_0_J: energy regenerated at the axle during the 100–0 stop.
        braking_energy_100_0_J: total energy taken out by the brakes (discs + regen).
        audit_relative_error: powertrain energy audit of the standing-start run.
        standing_start, rolling_40_120, braking_100_0: the traces of the three runs.
    """

    vehicle: str
    gears: str
    vmax_kmh: float
    t_0_100_s: float
    d_0_100_m: float
    t_40_120_s: float
    d_40_120_m: float
    t_100_0_s: float
    d_100_0_m: float
    max_grade_pct: float
    vmax_limit: str
    t_vmax_s: float
    d_vmax_m: float
    grade_powertrain_pct: float
    grade_tyre_pct: float
    grade_limit: str
    traction_limited_s: float
    regen_100_0_J: float
    braking_energy_100_0_J: float
    audit_relative_error: float
    standing_start: RunTrace = field(repr=False)
    rolling_40_120: RunTrace = field(repr=False)
    braking_100_0: RunTrace = field(repr=False)

    def as_dict(self) -> dict[str, float]:
        """Return the eight SPEC keys (``PERFORMANCE_KEYS``) as plain floats."""
        return {k: float(getattr(self, k)) for k in PERFORMANCE_KEYS}


# --------------------------------------------------------------------------- the car


class _Car:
    """Longitudinal model of one built vehicle: loads (4)(5), resistances, tyre limits."""

    def __init__(self, vehicle: Vehicle) -> None:
        d = vehicle.design
        ch = d.chassis
        self.vehicle = vehicle
        self.mass_kg = float(vehicle.mass_kg)
        self.weight_N = self.mass_kg * GRAVITY_M_S2
        self.radius_m = float(vehicle.wheel_radius_m)
        self.wheelbase_m = float(ch.wheelbase_m)
        self.cg_height_m = float(ch.cg_height_m)
        # (4)(5): Wf ∝ c/L, Wr ∝ b/L; c/L is the static front share, b/L = 1 − c/L
        self.front_share = float(ch.front_weight_fraction)
        self.rear_share = 1.0 - self.front_share
        self.rolling_resistance = float(d.tire.rolling_resistance)
        self.aero = vehicle.aero
        self.tire = vehicle.tire
        self.diff_ratio = float(d.differential.ratio)
        self.gearbox = vehicle.gearbox
        self.ratios = np.asarray(d.gearbox.ratios, dtype=float)
        # (90) per gear with the engine clutched in, and with the motor shaft alone
        self.coupled_factor = self.gearbox.effective_mass_factor(self.diff_ratio, np.arange(1, 7))
        self.declutched_factor = float(
            self.gearbox.effective_mass_factor_at_ratio(self.diff_ratio, 1.0)
        )
        self.motor_max_shaft_rad_s = float(vehicle.etm.max_speed_rad_s)
        self.tables = powertrain_tables(vehicle)
        self.brakes = vehicle.brakes

    # ----------------------------------------------------------------- (4)(5), (9), (96)

    def aero_N(self, speed_m_s: float) -> tuple[float, float, float]:
        """Return (drag, lift, Maero) [N, N, N·m]; Maero nose-up positive as in (3)-(5)."""
        drag, _, lift, pitch = self.aero.forces(speed_m_s, 0.0)
        return float(drag), float(lift), -float(pitch)

    def axle_loads_N(self, accel_m_s2, aero: tuple[float, float, float], grade_rad: float = 0.0):
        """Return (Wf, Wr) [N] of (4)(5) for the acceleration ax and ``aero_N`` at the speed."""
        drag, lift, m_aero = aero
        m, g, h, wb = self.mass_kg, GRAVITY_M_S2, self.cg_height_m, self.wheelbase_m
        a = np.asarray(accel_m_s2, dtype=float)
        ca, sa = math.cos(grade_rad), math.sin(grade_rad)
        # (4) front and (5) rear; c/L = front share, b/L = rear share
        wf = (
            m * g * ca * self.front_share
            - m * g * sa * h / wb
            - m * a * h / wb
            - (m_aero + drag * h) / wb
            - lift * self.front_share
        )
        wr = (
            m * g * ca * self.rear_share
            + m * g * sa * h / wb
            + m * a * h / wb
            + (m_aero + drag * h) / wb
            - lift * self.rear_share
        )
        return np.maximum(wf, 0.0), np.maximum(wr, 0.0)

    def resistance_N(self, aero: tuple[float, float, float]) -> tuple[float, float]:
        """Return (Rx,f + Rx,r, Daero) [N] on the flat road: (9) with ΣWi = m·g − Laero (2)."""
        drag, lift, _ = aero
        rolling = self.rolling_resistance * max(self.weight_N - lift, 0.0)  # (9), (2)
        return rolling, drag

    def axle_grip_N(self, axle_load_N):
        """Return the peak longitudinal force of one axle's two tyres 2·Dx(W/2) [N]."""
        return 2.0 * self.tire.max_longitudinal_N(0.5 * np.asarray(axle_load_N, dtype=float))

    def effective_mass_kg(self, gear: int, engine_on: bool) -> float:
        """Return me of (90) [kg]: engaged gear when clutched in, motor shaft alone when not."""
        f = self.coupled_factor[gear - 1] if engine_on else self.declutched_factor
        return float(f) * self.mass_kg

    def _solve(self, gear: int, w: float, k: float, kb: float, u: float, soc: float, dt_s: float):
        """Return the powertrain flows of one step (the kernel's :func:`~hev_gym.kernels.powertrain.solve`)."""
        row = np.empty(pk.N_FLOWS)
        pk.solve(self.tables, int(gear), float(w), float(k), float(kb), float(u), float(soc),
                 float(dt_s), row)
        return FlowRow(row, self.tables.diff_ratio)

    # ----------------------------------------------------------------- traction

    def full_pedal(self, gear: int, speed_m_s: float, soc: float, dt_s: float):
        """Return the powertrain flows at full pedal (k = 1, u = 1) for this gear and speed."""
        w = speed_m_s / self.radius_m
        k = 1.0 if self.diff_ratio * w <= self.motor_max_shaft_rad_s else 0.0  # ETM governor
        return self._solve(gear, w, k, 0.0, 1.0, soc, dt_s)

    def drive(self, gear: int, speed_m_s: float, soc: float, dt_s: float):
        """Return (accel, flows, limited): one full-pedal traction step with traction control."""
        m = self.mass_kg
        w = speed_m_s / self.radius_m
        full = self.full_pedal(gear, speed_m_s, soc, dt_s)
        aero = self.aero_N(speed_m_s)
        resist = sum(self.resistance_N(aero))
        f_axle = full.axle_torque_Nm / self.radius_m
        me = self.effective_mass_kg(gear, full.engine_on)
        a_free = (f_axle - resist) / me  # (1) with (90)
        ground = f_axle - (me - m) * a_free
        grip = float(self.axle_grip_N(self.axle_loads_N(a_free, aero)[1]))
        if ground <= grip or f_axle <= 0.0:
            return a_free, full, False
        # the rear tyres saturate: m·a = Fx,max(Wr(a)) − R − D, fixed point on the load (5)
        a = a_free
        for _ in range(_FIXED_POINT_ITERATIONS):
            a_new = (float(self.axle_grip_N(self.axle_loads_N(a, aero)[1])) - resist) / m
            done = abs(a_new - a) <= _FIXED_POINT_TOL_M_S2
            a = a_new
            if done:
                break
        # ask the powertrain for exactly what the road takes plus the rotating inertia;
        # the motor alone (engine declutched) when it can, else with the engine clutched in
        need_decl = self.declutched_factor * m * a + resist
        if need_decl * self.radius_m <= full.electric_max_Nm:
            need = need_decl
        else:
            need = self.effective_mass_kg(gear, True) * a + resist
        k = min(max(need * self.radius_m / max(full.demand_Nm, 1e-9), 0.0), 1.0)
        flows = self._solve(gear, w, k, 0.0, 1.0, soc, dt_s)
        me = self.effective_mass_kg(gear, flows.engine_on)
        a_act = (flows.axle_torque_Nm / self.radius_m - resist) / me
        return min(a, a_act), flows, True

    # ----------------------------------------------------------------- braking

    def brake(self, gear: int, speed_m_s: float, soc: float, dt_s: float):
        """Return (decel > 0, flows, front_N, rear_N, limited) at full brake pedal with ABS.

        front_N / rear_N are the tyre forces on the road; the rear side also brakes the
        rotating inertia (me − m)·b, taken by the rear discs and the regeneration (29).
        """
        m = self.mass_kg
        re = self.radius_m
        aero = self.aero_N(speed_m_s)
        resist = sum(self.resistance_N(aero))
        front_demand_N = 2.0 * self.brakes.max_front_per_wheel_Nm / re  # (26) both wheels
        rear_demand_N = self.brakes.max_rear_axle_Nm / re  # (28)
        extra = (self.declutched_factor - 1.0) * m  # engine declutched while braking
        b = (front_demand_N + rear_demand_N + resist) / (m + extra)
        for _ in range(_FIXED_POINT_ITERATIONS):
            wf, wr = self.axle_loads_N(-b, aero)
            grip = self.axle_grip_N(np.array([wf, wr]))
            front = min(front_demand_N, float(grip[0]))
            rear = min(rear_demand_N - extra * b, float(grip[1]))
            b_new = (front + rear + resist) / m
            done = abs(b_new - b) <= _FIXED_POINT_TOL_M_S2
            b = b_new
            if done:
                break
        wf, wr = self.axle_loads_N(-b, aero)
        limited = (front_demand_N > float(self.axle_grip_N(wf))) or (
            rear_demand_N - extra * b > float(self.axle_grip_N(wr))
        )
        # the rear axle torque ABS lets through, blended with regeneration by (29)
        rear_torque_Nm = (rear + extra * b) * re
        kb_rear = min(max(rear_torque_Nm / self.brakes.max_rear_axle_Nm, 0.0), 1.0)
        flows = self._solve(gear, speed_m_s / re, 0.0, kb_rear, 0.0, soc, dt_s)
        return b, flows, front, rear, limited


# --------------------------------------------------------------------------- runs


def _resolve(vehicle: Vehicle | VehicleDesign | str) -> Vehicle:
    if isinstance(vehicle, Vehicle):
        return vehicle
    if isinstance(vehicle, VehicleDesign):
        return vehicle.build()
    return load_vehicle(vehicle).build()


class _Recorder:
    """Collects one run's trace entries."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(self, *row) -> None:
        self.rows.append(row)

    def trace(self) -> RunTrace:
        cols = [np.array(c) for c in zip(*self.rows, strict=True)]
        for c in cols:
            c.setflags(write=False)  # results are cached and shared
        return RunTrace(*cols)


class _GearBox:
    """Gear choice of an acceleration run: the vehicle's schedule or the best gear."""

    def __init__(self, car: _Car, mode: str, speed_m_s: float, soc: float) -> None:
        self.car = car
        self.mode = mode
        self.pt = Powertrain(car.vehicle, soc_init=soc)
        w_sh = car.diff_ratio * speed_m_s / car.radius_m
        if mode == "schedule":
            # the gear the schedule reaches at this speed with the pedal floored
            gear = int(car.gearbox.select_gear(1, w_sh, 1.0, 0.0))
        else:
            gear = self._best(speed_m_s, soc, 0.01)
        self.pt.state.gear = gear
        self.pt.state.target_gear = gear

    def _best(self, speed_m_s: float, soc: float, dt_s: float) -> int:
        # the largest acceleration, not the largest force: a low gear's force also has to
        # spin up its larger reflected inertia (90), and the tyres cap it
        accel = [self.car.drive(g, speed_m_s, soc, dt_s)[0] for g in range(1, 7)]
        top = max(accel)
        # ties (engine unavailable in several gears) go to the highest gear
        return max(g for g, a in zip(range(1, 7), accel, strict=True) if a >= top - 1e-12)

    def gear(self, speed_m_s: float, soc: float, dt_s: float) -> int:
        """Return the gear engaged for this step, advancing the 0.1 s shift."""
        w = speed_m_s / self.car.radius_m
        if self.mode == "schedule":
            return self.pt.select_gear(w, 1.0, 0.0, dt_s)
        st = self.pt.state
        if st.shift_timer_s > 0.0:
            st.shift_timer_s -= dt_s
            if st.shift_timer_s <= 1e-12:
                st.shift_timer_s = 0.0
                st.gear = st.target_gear
            return st.gear
        best = self._best(speed_m_s, soc, dt_s)
        if best != st.gear:
            st.target_gear = best
            st.shift_timer_s = self.car.vehicle.design.gearbox.shift_time_s
        return st.gear


def _crossing(trace: RunTrace, speed_m_s: float) -> tuple[float, float]:
    """Return (time, distance) where the trace first reaches ``speed_m_s`` (linear in the step)."""
    v = trace.speed_m_s
    idx = np.flatnonzero(v >= speed_m_s)
    if idx.size == 0:
        return math.inf, math.inf
    i = int(idx[0])
    if i == 0:
        return float(trace.time_s[0]), float(trace.distance_m[0])
    s = (speed_m_s - v[i - 1]) / (v[i] - v[i - 1])
    t = trace.time_s[i - 1] + s * (trace.time_s[i] - trace.time_s[i - 1])
    x = trace.distance_m[i - 1] + s * (trace.distance_m[i] - trace.distance_m[i - 1])
    return float(t), float(x)


def accelerate(
    vehicle: Vehicle | VehicleDesign | str,
    start_kmh: float,
    stop_kmh: float,
    *,
    gears: str = "schedule",
    dt_s: float = 0.01,
    soc: float | None = None,
    max_time_s: float = 120.0,
) -> tuple[RunTrace, Powertrain]:
    """Return (trace, powertrain) of a full-pedal run from ``start_kmh`` until ``stop_kmh``.

    The run starts at a steady ``start_kmh`` in the gear the schedule (or the best-gear
    rule) holds there with the pedal floored, SOC = ``soc`` (default ``battery.soc_init``),
    and ends at ``stop_kmh``, at ``max_time_s`` or when the car stops gaining speed
    (acceleration < 1e-3 m/s² for 5 s). The powertrain's energy audit is booked in the
    returned :class:`~hev_gym.sim.powertrain.Powertrain`.
    """
    require_range("start_kmh", start_kmh, 0.0, 400.0, unit="km/h")
    require_range("stop_kmh", stop_kmh, start_kmh, None, low_open=True, unit="km/h")
    car = _Car(_resolve(vehicle))
    return _accelerate(car, start_kmh * KMH, stop_kmh * KMH, gears, dt_s, soc, max_time_s)


def _check_gears(gears: str) -> None:
    if gears not in GEAR_MODES:
        raise ValueError(f"gears={gears!r} is not a gear mode; allowed: {', '.join(GEAR_MODES)}")


def _accelerate(car, v0, v_stop, gears, dt_s, soc, max_time_s, top_dt_s=None, vmax_check=None):
    _check_gears(gears)
    require_range("dt_s", dt_s, 0.0, 0.1, low_open=True, unit="s")
    require_range("max_time_s", max_time_s, 0.0, 3600.0, low_open=True, unit="s")
    soc0 = car.vehicle.design.battery.soc_init if soc is None else float(soc)
    box = _GearBox(car, gears, v0, soc0)
    pt = box.pt
    rec = _Recorder()
    t, v, x = 0.0, float(v0), 0.0
    stall_s = 0.0
    rec.add(t, v, x, 0.0, pt.state.gear, pt.state.soc, 0.0, 0.0, False, 0.0, 0.0, 0.0)
    while t < max_time_s and v < v_stop:
        h = top_dt_s if (top_dt_s is not None and v >= 120.0 * KMH) else dt_s
        gear = box.gear(v, pt.state.soc, h)
        a, flows, limited = car.drive(gear, v, pt.state.soc, h)
        pt.account(flows, v / car.radius_m, h)
        v1 = max(v + a * h, 0.0)
        x += 0.5 * (v + v1) * h
        t += h
        resist = sum(car.resistance_N(car.aero_N(v)))
        v = v1
        rec.add(
            t,
            v,
            x,
            a,
            gear,
            pt.state.soc,
            flows.axle_torque_Nm / car.radius_m,
            car.mass_kg * a + resist,
            limited,
            resist,
            0.0,
            0.0,
        )
        stall_s = stall_s + h if a < 1e-3 else 0.0
        if stall_s >= 5.0:
            break
        if vmax_check is not None and vmax_check(t, v, pt.state.soc):
            break
    return rec.trace(), pt


def brake_to_stop(
    vehicle: Vehicle | VehicleDesign | str,
    start_kmh: float = 100.0,
    *,
    dt_s: float = 0.01,
    soc: float | None = None,
) -> RunTrace:
    """Return the trace of a full-brake-pedal stop from ``start_kmh`` (ABS, regeneration (29)).

    The car cruises at ``start_kmh`` in the gear the schedule holds at light load; the
    gear logic then runs with kb = 1 (down-shifts while braking). The last entry is the
    exact stop (the step in which the speed reaches 0 is shortened to v/b).
    """
    require_range("start_kmh", start_kmh, 0.0, 400.0, low_open=True, unit="km/h")
    car = _Car(_resolve(vehicle))
    return _brake(car, start_kmh * KMH, dt_s, soc)


def _brake(car: _Car, v0: float, dt_s: float, soc: float | None) -> RunTrace:
    require_range("dt_s", dt_s, 0.0, 0.1, low_open=True, unit="s")
    soc0 = car.vehicle.design.battery.soc_init if soc is None else float(soc)
    pt = Powertrain(car.vehicle, soc_init=soc0)
    w_sh = car.diff_ratio * v0 / car.radius_m
    pt.state.gear = pt.state.target_gear = int(car.gearbox.select_gear(1, w_sh, 0.0, 0.0))
    rec = _Recorder()
    t, v, x = 0.0, float(v0), 0.0
    rec.add(t, v, x, 0.0, pt.state.gear, pt.state.soc, 0.0, 0.0, False, 0.0, 0.0, 0.0)
    while v > 0.0 and t < 60.0:
        gear = pt.select_gear(v / car.radius_m, 0.0, 1.0, dt_s)
        b, flows, front, rear, limited = car.brake(gear, v, pt.state.soc, dt_s)
        h = dt_s if v - b * dt_s > 0.0 else v / b  # the car stops inside this step
        pt.account(flows, v / car.radius_m, h)
        v1 = max(v - b * h, 0.0)
        v_mean = 0.5 * (v + v1)
        resist = sum(car.resistance_N(car.aero_N(v)))
        regen_W = flows.regen_axle_Nm / car.radius_m * v_mean
        # the wheels' braking torque: both tyre forces and the rotating inertia (me − m)·b;
        # the discs take what the regeneration does not
        wheel_W = (front + rear + (car.declutched_factor - 1.0) * car.mass_kg * b) * v_mean
        x += v_mean * h
        t += h
        rec.add(
            t,
            v1,
            x,
            -b,
            gear,
            pt.state.soc,
            flows.axle_torque_Nm / car.radius_m,
            -(front + rear),
            limited,
            resist,
            regen_W,
            wheel_W - regen_W,
        )
        v = v1
    return rec.trace()


# --------------------------------------------------------------------------- top speed


def tractive_force_N(
    vehicle: Vehicle | VehicleDesign | str,
    speed_m_s: ArrayLike,
    gear: ArrayLike,
    soc: float | None = None,
    dt_s: float = 0.01,
) -> np.ndarray:
    """Return the full-pedal powertrain force at the wheels (Ct,Max + Ce,Max)/Re [N] (101).

    Vectorised over ``speed_m_s`` and ``gear`` (they broadcast, e.g. speeds (N, 1) against
    gears (1, 6): the tractive-force curves of Fig. 67). The thermal path is zero outside
    the engine's speed range in that gear (``powertrain.path_limits``), the electric path
    zero above the ETM's maximum shaft speed (50); battery limits at ``soc``.
    """
    v_obj = _resolve(vehicle)
    soc0 = v_obj.design.battery.soc_init if soc is None else float(soc)
    re = float(v_obj.wheel_radius_m)
    w = np.asarray(speed_m_s, dtype=float) / re
    ct, ce, _, w_sh, _, _, _ = path_limits(v_obj, np.asarray(gear), w, soc0, dt_s)
    ce = np.where(w_sh <= v_obj.etm.max_speed_rad_s, ce, 0.0)
    return (ct + ce) / re  # (101)


def road_load_N(
    vehicle: Vehicle | VehicleDesign | str, speed_m_s: ArrayLike, grade_rad: float = 0.0
) -> np.ndarray:
    """Return Rroad = Rx,f + Rx,r + m·g·sin α + Daero [N] (103) at steady speed.

    Rolling resistance (9) on ΣWi = m·g·cos α − Laero (2), drag (96) + (99).
    """
    v_obj = _resolve(vehicle)
    v = np.asarray(speed_m_s, dtype=float)
    drag, _, lift, _ = v_obj.aero.forces(v, np.zeros_like(v))
    m_g = float(v_obj.mass_kg) * GRAVITY_M_S2
    rolling = v_obj.design.tire.rolling_resistance * np.maximum(
        m_g * math.cos(grade_rad) - lift, 0.0
    )
    return rolling + m_g * math.sin(grade_rad) + drag  # (103)


def top_speed(
    vehicle: Vehicle | VehicleDesign | str,
    *,
    gears: str = "schedule",
    soc: float | None = None,
    resolution_m_s: float = 0.02,
) -> tuple[float, str, int]:
    """Return (vmax [m/s], binding limit, gear): where full pedal no longer beats (103).

    The full-pedal force (101) in the gear the schedule holds at each speed with the
    pedal floored (``gears="schedule"``) or in the best gear (``"best"``) is compared with
    the road load on a speed grid up to the ETM's speed limit; vmax is the first speed
    where it falls to the road load (linear between grid points), or the engine's speed
    limit in the top gear / the ETM's speed limit if the car reaches it with force to spare.
    """
    _check_gears(gears)
    require_range("resolution_m_s", resolution_m_s, 0.0, 1.0, low_open=True, unit="m/s")
    v_obj = _resolve(vehicle)
    d = v_obj.design
    re = float(v_obj.wheel_radius_m)
    i_diff = float(d.differential.ratio)
    v_motor = float(v_obj.etm.max_speed_rad_s) * re / i_diff
    v_engine = float(v_obj.ice.max_speed_rad_s) * re / (i_diff * min(d.gearbox.ratios))
    grid = np.arange(resolution_m_s, v_motor, resolution_m_s)
    specials = [v_engine * (1 - 1e-9), v_engine * (1 + 1e-9), v_motor * (1 - 1e-9)]
    grid = np.unique(np.concatenate([grid, [s for s in specials if s <= v_motor]]))
    forces = tractive_force_N(v_obj, grid[:, None], np.arange(1, 7)[None, :], soc)
    if gears == "schedule":
        w_sh = i_diff * grid / re
        sched = np.asarray(v_obj.gearbox.select_gear(np.ones(grid.shape, int), w_sh, 1.0, 0.0))
        force = np.take_along_axis(forces, (sched - 1)[:, None], axis=1)[:, 0]
        gear_at = sched
    else:
        force = forces.max(axis=1)
        gear_at = forces.argmax(axis=1) + 1
    surplus = force - road_load_N(v_obj, grid)
    below = np.flatnonzero(surplus <= 0.0)
    if below.size == 0:
        # (50) makes the two limits the same wheel speed; say so when they coincide
        both = abs(v_engine - v_motor) <= 1e-6 * v_motor
        return v_motor, "speed_limit" if both else "motor_speed_limit", int(gear_at[-1])
    j = int(below[0])
    if j == 0:
        return 0.0, "road_load", int(gear_at[0])
    if abs(grid[j - 1] - v_engine) <= 1e-6 * v_engine:
        # the force drops to the motor's alone past the engine's limit, too little to go on
        return v_engine, "engine_speed_limit", int(gear_at[j - 1])
    s = surplus[j - 1] / (surplus[j - 1] - surplus[j])
    return float(grid[j - 1] + s * (grid[j] - grid[j - 1])), "road_load", int(gear_at[j - 1])


# --------------------------------------------------------------------------- gradeability


def gradeability(
    vehicle: Vehicle | VehicleDesign | str, soc: float | None = None
) -> dict[str, float | str]:
    """Return the maximum slope by (105)–(111): angles [rad], grades [%] and the limit.

    Keys: ``powertrain_rad`` (107), ``tyre_rad`` (110), ``max_rad`` (111), the same as
    ``*_pct`` = 100·tan α, ``limit`` (``"powertrain"`` or ``"tyres"``), the hill-start
    force ``start_force_N`` of (106) and the tyre friction ``tyre_friction`` used in (110).
    """
    v_obj = _resolve(vehicle)
    car = _Car(v_obj)
    d = v_obj.design
    soc0 = d.battery.soc_init if soc is None else float(soc)
    # (106): ETM starting torque (with the battery limits) + the engine's peak torque
    # through the slipping clutch and the first gear
    _, ce0, _, _, _, _, _ = path_limits(v_obj, 1, 0.0, soc0, 0.01)
    eng = v_obj.ice.summary()
    c_ice_max = float(eng["max_torque_Nm"])
    w_peak = float(eng["max_torque_rpm"]) * 2.0 * math.pi / 60.0
    eta_gb = float(v_obj.gearbox.efficiency(w_peak, 1.0))
    # (7) in first gear at the peak torque: ηdiff·idiff·ηclutch² (the tables' gain)·ηgb·ig,1
    thermal_Nm = powertrain_tables(v_obj).thermal_gain * eta_gb * car.ratios[0] * c_ice_max
    start_force = (float(ce0) + thermal_Nm) / car.radius_m  # (106)
    phi = car.rolling_resistance
    # (105) F = m·g·(sin α + ϕ·cos α), exactly: √(1+ϕ²)·sin(α + atan ϕ) = F/(m·g)
    ratio = start_force / (car.weight_N * math.sqrt(1.0 + phi * phi))
    alpha_pwt = (math.asin(min(ratio, 1.0)) - math.atan(phi)) if ratio > 0 else 0.0  # (107)
    alpha_pwt = min(max(alpha_pwt, 0.0), math.pi / 2 - math.atan(phi))
    # (108)-(110) with µ = Dx(Wr/2)/(Wr/2) at the rear load (109) on the slope
    h_l = car.cg_height_m / car.wheelbase_m
    b_l = car.rear_share
    alpha_ttg = 0.0
    mu = 1.0
    for _ in range(_FIXED_POINT_ITERATIONS):
        wr = car.weight_N * (math.cos(alpha_ttg) * b_l + math.sin(alpha_ttg) * h_l)  # (109)
        mu = float(car.axle_grip_N(wr)) / wr
        alpha_ttg = math.atan2(mu * b_l - phi, 1.0 - mu * h_l)  # (110)
        alpha_ttg = min(max(alpha_ttg, 0.0), math.pi / 2)
    alpha_max = min(alpha_pwt, alpha_ttg)  # (111)

    def pct(a: float) -> float:
        return 100.0 * math.tan(a) if a < math.pi / 2 else math.inf

    return {
        "powertrain_rad": alpha_pwt,
        "tyre_rad": alpha_ttg,
        "max_rad": alpha_max,
        "powertrain_pct": pct(alpha_pwt),
        "tyre_pct": pct(alpha_ttg),
        "max_pct": pct(alpha_max),
        "limit": "powertrain" if alpha_pwt <= alpha_ttg else "tyres",
        "start_force_N": float(start_force),
        "tyre_friction": float(mu),
    }


# --------------------------------------------------------------------------- the study


def run_performance_detailed(
    vehicle: Vehicle | VehicleDesign | str,
    *,
    gears: str = "schedule",
    dt_s: float = 0.01,
    top_speed_dt_s: float = 0.05,
) -> PerformanceResult:
    """Return the :class:`PerformanceResult` of the four tests (module docstring).

    Args:
        vehicle: a built vehicle, a design, or a bundled name / TOML path.
        gears: ``"schedule"`` (the vehicle's shift schedule) or ``"best"``.
        dt_s: time step of the runs up to 120 km/h and of the stop [s] (≤ 0.1 s).
        top_speed_dt_s: time step above 120 km/h in the run to vmax [s] (≤ 0.1 s).
    """
    _check_gears(gears)
    require_range("dt_s", dt_s, 0.0, 0.1, low_open=True, unit="s")
    require_range("top_speed_dt_s", top_speed_dt_s, 0.0, 0.1, low_open=True, unit="s")
    v_obj = _resolve(vehicle)
    # deterministic and a few seconds per vehicle: cached by the (frozen, hashable) design
    return _study(v_obj.design, gears, float(dt_s), float(top_speed_dt_s))


@functools.lru_cache(maxsize=32)
def _study(
    design: VehicleDesign, gears: str, dt_s: float, top_speed_dt_s: float
) -> PerformanceResult:
    v_obj = design.build()
    car = _Car(v_obj)
    # standing start: to 100 km/h and on to within 1 km/h of the top speed; the target
    # is refreshed from the current SOC every 5 s of the run
    coarse = 0.1  # m/s: the stop test only needs the target to a fraction of its 1 km/h
    target = {"v": top_speed(v_obj, gears=gears, resolution_m_s=coarse)[0], "t": 0.0}

    def reached(t: float, v: float, soc: float) -> bool:
        if v < 100.0 * KMH:
            return False
        if t - target["t"] >= 5.0:
            target["v"] = top_speed(v_obj, gears=gears, soc=soc, resolution_m_s=coarse)[0]
            target["t"] = t
        return v >= target["v"] - 1.0 * KMH

    standing, pt = _accelerate(
        car, 0.0, math.inf, gears, dt_s, None, 600.0, top_speed_dt_s, reached
    )
    t100, d100 = _crossing(standing, 100.0 * KMH)
    vmax, limit, _ = top_speed(v_obj, gears=gears, soc=float(standing.soc[-1]))
    if standing.speed_m_s.max() < vmax - 1.0 * KMH:
        # the run stalled short of the balance speed (e.g. the battery's SOC window):
        # the speed it held is the top speed
        vmax, limit = float(standing.speed_m_s.max()), "stalled"
    t_vmax, d_vmax = _crossing(standing, vmax - 1.0 * KMH)
    in_0_100 = standing.time_s <= t100
    steps = np.diff(standing.time_s, prepend=0.0)
    traction_s = float(np.sum(steps[in_0_100 & standing.limited]))
    rolling, _ = _accelerate(car, 40.0 * KMH, 120.0 * KMH, gears, dt_s, None, 120.0)
    t120, d120 = _crossing(rolling, 120.0 * KMH)
    stop = _brake(car, 100.0 * KMH, dt_s, None)
    steps_b = np.diff(stop.time_s, prepend=0.0)
    regen_J = float(np.sum(stop.regen_power_W * steps_b))
    disc_J = float(np.sum(stop.friction_brake_power_W * steps_b))
    grade = gradeability(v_obj)
    return PerformanceResult(
        vehicle=v_obj.name,
        gears=gears,
        vmax_kmh=vmax / KMH,
        t_0_100_s=t100,
        d_0_100_m=d100,
        t_40_120_s=t120,
        d_40_120_m=d120,
        t_100_0_s=float(stop.time_s[-1]),
        d_100_0_m=float(stop.distance_m[-1]),
        max_grade_pct=float(grade["max_pct"]),
        vmax_limit=limit,
        t_vmax_s=t_vmax,
        d_vmax_m=d_vmax,
        grade_powertrain_pct=float(grade["powertrain_pct"]),
        grade_tyre_pct=float(grade["tyre_pct"]),
        grade_limit=str(grade["limit"]),
        traction_limited_s=traction_s,
        regen_100_0_J=regen_J,
        braking_energy_100_0_J=regen_J + disc_J,
        audit_relative_error=float(pt.audit()["relative_error"]),
        standing_start=standing,
        rolling_40_120=rolling,
        braking_100_0=stop,
    )


def run_performance(
    vehicle: Vehicle | VehicleDesign | str, *, gears: str = "schedule"
) -> dict[str, float]:
    """Return the pure-performance table: ``vmax_kmh, t_0_100_s, d_0_100_m, t_40_120_s,
    d_40_120_m, t_100_0_s, d_100_0_m, max_grade_pct`` (SPEC §6, Part II §2).

    See :func:`run_performance_detailed` for the runs and the explanations.
    """
    return run_performance_detailed(vehicle, gears=gears).as_dict()


def thesis_results(name: str | Path) -> dict[str, float | None] | None:
    """Return the thesis's pure-performance numbers for a bundled thesis vehicle, else None."""
    return THESIS_RESULTS.get(str(name))
