"""Fast scalar path of one powertrain step: :func:`hev_gym.powertrain.solve` for one state.

``powertrain.solve`` is vectorised numpy; called with scalars (one env step) it spends
about 1 ms in the overhead of hundreds of ufunc calls on 0-d arrays. An env step needs
one state, so :class:`FastPowertrain` repeats the same computation in plain Python
floats: the component maps are read once into lists and interpolated with
``bisect`` + arithmetic, no numpy in the hot path (A-ECMS reads numpy's ``log``/``log1p``
once per decision, to match its J bit for bit).

It is a re-statement, not a new model: every line mirrors a line of
``powertrain.path_limits`` / ``powertrain.solve`` and of the component methods they call
(equation numbers as there), with the same operations in the same order, so that the
results agree with numpy to float round-off (``tests/test_powertrain_fast.py`` compares
every field on random states of every bundled vehicle). Where the numpy code evaluates
both branches of an ``np.where`` this code evaluates only the taken one.

Inputs are validated up front: any non-finite input raises ``ValueError`` (numpy raises
in the motor map for most of them, but a NaN throttle while braking would pass there),
and ``dt_s <= 0`` raises as in ``Battery.current_limits_A``.

Beside the step, the two other powertrain calls of an env step have scalar twins:
:meth:`FastPowertrain.aecms_split` (``powertrain.aecms_split``: the path limits once, then
only what the cost J of (22) needs per split, about 40 µs instead of about 0.9 ms for 41
splits, the same u* bit for bit) and :meth:`FastPowertrain.select_gear`
(``Powertrain.select_gear`` on ``Gearbox.select_gear_scalar``).

Build cost is about 1 ms per vehicle; :func:`fast_powertrain` caches one per
:class:`~hev_gym.vehicle.Vehicle` object.
"""

from __future__ import annotations

import math
import operator
import weakref
from bisect import bisect_right
from itertools import accumulate
from typing import TYPE_CHECKING

import numpy as np

from hev_gym.components.battery import _SOC_MODEL_EPS, _WINDOW_MARGIN
from hev_gym.components.etm import VSI_EFFICIENCY
from hev_gym.constants import GASOLINE_LHV_J_KG

if TYPE_CHECKING:
    from hev_gym.powertrain import PowertrainState
    from hev_gym.vehicle import Vehicle

_np_log = np.log
_np_log1p = np.log1p

_VSI_MOTORING_LOSS = 1.0 / VSI_EFFICIENCY - 1.0
"""(57) VSI loss per W of terminal power when motoring, as ``etm._vsi_loss_W``."""
_VSI_GENERATING_LOSS = 1.0 - VSI_EFFICIENCY
"""(57) VSI loss per W of terminal power returned when generating."""


class FastFlows:
    """Everything one scalar powertrain step computes: :class:`~hev_gym.powertrain.Flows` in floats.

    Same attribute names and meaning as ``Flows`` (torques in N·m, speeds in rad/s, powers
    in W, ``axle_torque_Nm`` for the whole driven axle), Python ``float`` instead of 0-d
    arrays, ``gear`` an ``int``, ``engine_on`` a ``bool``, ``losses_W`` a dict of floats
    keyed by ``powertrain.LOSS_NAMES``. Treat it as read-only.
    """

    __slots__ = (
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
        "losses_W",
        "_diff_ratio",
    )

    def __init__(
        self,
        gear: int,
        shaft_speed_rad_s: float,
        engine_speed_rad_s: float,
        engine_on: bool,
        throttle: float,
        motor_load: float,
        engine_torque_Nm: float,
        motor_torque_Nm: float,
        axle_torque_Nm: float,
        demand_Nm: float,
        thermal_max_Nm: float,
        electric_max_Nm: float,
        electric_min_Nm: float,
        front_brake_per_wheel_Nm: float,
        rear_brake_per_wheel_Nm: float,
        regen_axle_Nm: float,
        fuel_rate_kg_s: float,
        bus_power_W: float,
        battery_power_W: float,
        battery_current_A: float,
        electrochemical_power_W: float,
        soc_next: float,
        losses_W: dict[str, float],
        _diff_ratio: float = 1.0,
    ) -> None:
        self.gear = gear
        self.shaft_speed_rad_s = shaft_speed_rad_s
        self.engine_speed_rad_s = engine_speed_rad_s
        self.engine_on = engine_on
        self.throttle = throttle
        self.motor_load = motor_load
        self.engine_torque_Nm = engine_torque_Nm
        self.motor_torque_Nm = motor_torque_Nm
        self.axle_torque_Nm = axle_torque_Nm
        self.demand_Nm = demand_Nm
        self.thermal_max_Nm = thermal_max_Nm
        self.electric_max_Nm = electric_max_Nm
        self.electric_min_Nm = electric_min_Nm
        self.front_brake_per_wheel_Nm = front_brake_per_wheel_Nm
        self.rear_brake_per_wheel_Nm = rear_brake_per_wheel_Nm
        self.regen_axle_Nm = regen_axle_Nm
        self.fuel_rate_kg_s = fuel_rate_kg_s
        self.bus_power_W = bus_power_W
        self.battery_power_W = battery_power_W
        self.battery_current_A = battery_current_A
        self.electrochemical_power_W = electrochemical_power_W
        self.soc_next = soc_next
        self.losses_W = losses_W
        self._diff_ratio = _diff_ratio

    @property
    def wheel_power_W(self) -> float:
        """Return the powertrain power delivered to the driven axle [W]."""
        return self.axle_torque_Nm * self.shaft_speed_rad_s / self._diff_ratio

    def as_dict(self) -> dict[str, object]:
        """Return the public fields as a dict (``losses_W`` copied)."""
        out: dict[str, object] = {k: getattr(self, k) for k in self.__slots__[:-2]}
        out["losses_W"] = dict(self.losses_W)
        return out

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, k)!r}" for k in self.__slots__[:-1])
        return f"FastFlows({fields})"


# --------------------------------------------------------------------------- map reads


class _Axis:
    """A strictly increasing grid axis as Python floats, located like ``maps._locate``."""

    __slots__ = ("nodes", "steps", "first", "last", "top_cell")

    def __init__(self, nodes) -> None:
        self.nodes = [float(v) for v in nodes]
        self.steps = [b - a for a, b in zip(self.nodes[:-1], self.nodes[1:], strict=True)]
        self.first = self.nodes[0]
        self.last = self.nodes[-1]
        self.top_cell = len(self.nodes) - 2

    def locate(self, q: float) -> tuple[int, float]:
        """Return the cell index and fractional position of ``q`` (clamped to the axis)."""
        qc = self.first if q < self.first else q
        qc = self.last if qc > self.last else qc
        i = bisect_right(self.nodes, qc) - 1
        i = 0 if i < 0 else (self.top_cell if i > self.top_cell else i)
        return i, (qc - self.nodes[i]) / self.steps[i]


def _rows(values) -> list[list[float]]:
    """Return a 2-D array as a list of rows of Python floats."""
    return [[float(v) for v in row] for row in values]


def _bilinear(v: list[list[float]], i: int, tx: float, j: int, ty: float) -> float:
    """Return ``GridMap2D.__call__`` at a located point (same operations, same order)."""
    r0 = v[i]
    r1 = v[i + 1]
    return (r0[j] * (1 - tx) + r1[j] * tx) * (1 - ty) + (r0[j + 1] * (1 - tx) + r1[j + 1] * tx) * ty


class _ScalarEngine:
    """Scalar reads of :class:`~hev_gym.components.ice.Engine` (maps over (kt, ωt))."""

    def __init__(self, engine) -> None:
        m = engine.map_tables()
        self.throttle = _Axis(m["throttle"])
        self.speed = _Axis(m["speed_rad_s"])
        self.torque = _rows(m["torque_Nm"])
        self.fuel_per_cycle = _rows(m["fuel_per_cycle_kg"])
        envelope = _rows(m["torque_envelope_Nm"])
        # per speed node, the envelope along kt: the column throttle_for_torque blends
        self.envelope_by_speed = [list(col) for col in zip(*envelope, strict=True)]
        self.cycles_per_rad = float(m["cycles_per_rad"])
        self.idle_speed_rad_s = float(engine.idle_speed_rad_s)
        self.max_speed_rad_s = float(engine.max_speed_rad_s)
        self.full_load_cell = self.throttle.locate(1.0)  # max_torque_Nm reads kt = 1

    def max_torque_Nm(self, j: int, ty: float) -> float:
        """Return Cice,max at a located speed (``Engine.max_torque_Nm``)."""
        i, tx = self.full_load_cell
        return _bilinear(self.torque, i, tx, j, ty)

    def throttle_for_torque(self, torque_Nm: float, j: int, ty: float) -> float:
        """Return kt for a torque at a located speed (``Engine.throttle_for_torque``)."""
        return self.throttle_in_column(torque_Nm, self.envelope_column(j, ty))

    def envelope_column(self, j: int, ty: float) -> list[float]:
        """Return the torque envelope at each kt node, blended to a located speed [N·m]."""
        a = self.envelope_by_speed[j]
        b = self.envelope_by_speed[j + 1]
        return [p * (1.0 - ty) + q * ty for p, q in zip(a, b, strict=True)]

    def throttle_in_column(self, torque_Nm: float, col: list[float]) -> float:
        """Return kt for a torque from an :meth:`envelope_column` (the inverse along kt)."""
        kts = self.throttle.nodes
        n = len(kts)
        # the blended envelope is non-decreasing along kt, so counting the inner nodes
        # <= torque is a bisection
        k = bisect_right(col, torque_Nm, 1, n - 1) - 1
        lo = col[k]
        hi = col[k + 1]
        num = torque_Nm - lo
        if hi != lo:
            frac = num / (hi - lo)
        else:  # numpy's x/0: ±inf, or NaN for 0/0
            frac = math.copysign(math.inf, num) if num != 0.0 else math.nan
        frac = 0.0 if frac < 0.0 else (1.0 if frac > 1.0 else frac)
        kt = kts[k] + frac * (kts[k + 1] - kts[k])
        return 0.0 if kt < 0.0 else (1.0 if kt > 1.0 else kt)

    def torque_and_fuel(self, kt: float, w: float, j: int, ty: float) -> tuple[float, float]:
        """Return (Cice [N·m] (82), ṁφ [kg/s]) of the firing engine at (kt, a located ωt)."""
        i, tx = self.throttle.locate(kt)
        c = _bilinear(self.torque, i, tx, j, ty)
        fuel = _bilinear(self.fuel_per_cycle, i, tx, j, ty) * w * self.cycles_per_rad
        return c, fuel


class _ScalarMotor:
    """Scalar reads of :class:`~hev_gym.components.etm.Motor` (maps over (ωsh, fraction))."""

    def __init__(self, motor) -> None:
        m = motor.map_tables()
        self.speed = _Axis(m["speed_rad_s"])
        self.fraction = _Axis(m["torque_fraction"])
        self.fractions = self.fraction.nodes
        self.total_loss = _rows(m["total_loss_W"])
        self.winding = _rows(m["winding_C"])
        self.magnet = _rows(m["magnet_C"])
        self.max_torque = float(motor.max_torque_Nm)
        self.base_speed = float(motor.base_speed_rad_s)

    def max_torque_Nm_at(self, w: float) -> float:
        """Return Ce,Max(ωsh) (34)(50): constant torque to ωb, constant power above."""
        r = self.base_speed / (w if w > 1e-300 else 1e-300)
        return self.max_torque * (1.0 if r > 1.0 else r)

    def torque_limits_Nm(
        self, w: float, tmax: float, i: int, tx: float, p_bus_min: float, p_bus_max: float
    ) -> tuple[float, float]:
        """Return ``Motor.torque_limits_Nm`` (t_lo, t_hi) at a located speed."""
        fr = self.fractions
        n = len(fr)
        # the loss map read at the fraction nodes is its 1-D blend along speed (ty = 0 or 1)
        r0 = self.total_loss[i]
        r1 = self.total_loss[i + 1]
        omtx = 1 - tx
        t = [f * tmax for f in fr]
        p_ac = [tj * w + (a * omtx + b * tx) for tj, a, b in zip(t, r0, r1, strict=True)]
        low = min(p_ac)
        j0 = p_ac.index(low)
        if j0:  # only the branch where bus power rises with torque
            p_ac[:j0] = [low] * j0
            t[:j0] = [t[j0]] * j0
        p_ac = list(accumulate(p_ac, max))

        def inverse(p_bus: float) -> float:
            target = p_bus * VSI_EFFICIENCY if p_bus >= 0.0 else p_bus / VSI_EFFICIENCY  # (57)
            cnt = bisect_right(p_ac, target)
            if cnt >= n:
                return t[-1]
            if cnt == 0:
                return t[0]
            k = cnt - 1
            q0 = p_ac[k]
            q1 = p_ac[k + 1]
            a = (target - q0) / (q1 - q0) if q1 > q0 else 0.0
            a = 0.0 if a < 0.0 else (1.0 if a > 1.0 else a)
            return t[k] + a * (t[k + 1] - t[k])

        t_hi = inverse(p_bus_max)
        t_lo = inverse(p_bus_min)
        t_lo = t_lo if t_lo <= t_hi else t_hi
        span = 1e-9 * tmax
        t_hi = t_hi - span
        t_hi = t_hi if t_hi >= t[0] else t[0]
        t_lo = t_lo + span
        t_lo = t_lo if t_lo <= t_hi else t_hi
        return t_lo, t_hi

    def loss_column(self, i: int, tx: float) -> list[float]:
        """Return the total loss at each fraction node, blended to a located speed [W].

        ``c[j]·(1 - ty) + c[j + 1]·ty`` of this column is ``_bilinear(total_loss, i, tx,
        j, ty)`` bit for bit (the same sub-expressions in the same order).
        """
        omtx = 1 - tx
        return [a * omtx + b * tx for a, b in zip(self.total_loss[i], self.total_loss[i + 1],
                                                  strict=True)]

    def fraction_cell(self, torque_Nm: float, tmax: float) -> tuple[int, float]:
        """Return the located torque fraction clip(T/Ce,Max, -1, 1) (``Motor._map_coords``)."""
        f = torque_Nm / tmax
        f = -1.0 if f < -1.0 else (1.0 if f > 1.0 else f)
        return self.fraction.locate(f)


class _ScalarBattery:
    """Scalar :class:`~hev_gym.components.battery.Battery` (64)-(67), I > 0 discharge."""

    def __init__(self, battery) -> None:
        d = battery.design
        cell = battery.cell
        self.u0 = float(cell.open_circuit_voltage_V)
        self.k0 = float(cell.k0_V)
        self.k1 = float(cell.k1_V)
        self.k2 = float(cell.k2_V)
        self.k3 = float(cell.k3_V)
        self.cell_resistance = float(cell.resistance_ohm)
        self.n_series = battery.n_series
        self.n_parallel = battery.n_parallel
        self.resistance = float(battery.resistance_ohm)
        self.max_current = float(battery.max_current_A)
        self.energy = float(battery.energy_J)
        self.soc_min = float(battery.soc_min)
        self.soc_max = float(battery.soc_max)
        self.charge_C = 3600.0 * d.capacity_Ah  # as Battery._charge_C, (65)
        self.eta_charge = float(d.charge_efficiency)
        self.eta_discharge = float(d.discharge_efficiency)
        self.inv_eta_discharge = 1.0 / self.eta_discharge
        self.shrink = 1.0 - _WINDOW_MARGIN

    def cell_ocv_V(self, soc: float) -> float:
        """Return Uc(SOC, 0) [V] of the combined model (64), SOC clipped to [0.01, 0.99]."""
        s = _SOC_MODEL_EPS if soc < _SOC_MODEL_EPS else soc
        s = 1.0 - _SOC_MODEL_EPS if s > 1.0 - _SOC_MODEL_EPS else s
        return (
            self.u0 - self.k0 / s - self.k1 * s + self.k2 * math.log(s) + self.k3 * math.log1p(-s)
        )

    def cell_ocv_numpy_V(self, soc: float) -> float:
        """Return :meth:`cell_ocv_V` with numpy's ``log``/``log1p``: bit-equal to ``Battery``.

        ``math.log1p`` and numpy's SIMD ``log1p`` differ in the last bit for about one SOC
        in a thousand; A-ECMS uses this one so that its J is numpy's bit for bit.
        """
        s = _SOC_MODEL_EPS if soc < _SOC_MODEL_EPS else soc
        s = 1.0 - _SOC_MODEL_EPS if s > 1.0 - _SOC_MODEL_EPS else s
        return (
            self.u0
            - self.k0 / s
            - self.k1 * s
            + self.k2 * float(_np_log(s))
            + self.k3 * float(_np_log1p(-s))
        )

    def terminal_voltage_V(self, ocv_cell: float, current_A: float) -> float:
        """Return Ubat [V] (60)(66) from the cell open-circuit voltage and the pack current."""
        return self.n_series * (ocv_cell - self.cell_resistance * (current_A / self.n_parallel))

    def power_limits_W(self, ocv: float) -> tuple[float, float]:
        """Return (max discharge, max charge) terminal power [W] at pack OCV ``ocv``."""
        r = self.resistance
        i = ocv / (2.0 * r)
        i = self.max_current if self.max_current <= i else i
        i_chg = self.max_current
        return (ocv - r * i) * i, (ocv + r * i_chg) * i_chg

    def current_limits_A(self, soc: float, dt: float) -> tuple[float, float]:
        """Return (max discharge, max charge) current [A] (67) and the SOC window by (65)."""
        i_dis = soc - self.soc_min
        i_dis = (i_dis if i_dis >= 0.0 else 0.0) * self.eta_discharge * self.charge_C / dt
        i_chg = self.soc_max - soc
        i_chg = (i_chg if i_chg >= 0.0 else 0.0) * self.charge_C / (self.eta_charge * dt)
        i_dis *= self.shrink
        i_chg *= self.shrink
        return (
            i_dis if i_dis <= self.max_current else self.max_current,
            i_chg if i_chg <= self.max_current else self.max_current,
        )


# --------------------------------------------------------------------------- the step


class FastPowertrain:
    """Scalar twin of :func:`hev_gym.powertrain.solve` for one built vehicle.

    Built once per vehicle (use :func:`fast_powertrain` for the cached one); then
    :meth:`solve` takes Python scalars and returns :class:`FastFlows` equal to numpy's
    ``Flows`` to float round-off, in a few tens of µs instead of about 1 ms.
    """

    def __init__(self, vehicle: Vehicle) -> None:
        # imported here, not at the top: hev_gym.powertrain may import this module
        from hev_gym.powertrain import CLUTCH_EFFICIENCY, LOSS_NAMES

        d = vehicle.design
        self.vehicle = vehicle
        self.loss_names = tuple(LOSS_NAMES)
        clutch = float(CLUTCH_EFFICIENCY)
        self._clutch = clutch
        self._i_diff = float(d.differential.ratio)
        self._eta_diff = float(d.differential.efficiency)
        self._path_gain = self._eta_diff * self._i_diff  # ηdiff·idiff of (7)(8)
        self._thermal_gain = self._eta_diff * self._i_diff * clutch**2  # ηdiff·idiff·ηclutch² (7)
        self._ratios = [float(r) for r in d.gearbox.ratios]
        gb = vehicle.gearbox
        self._eta0 = float(gb.design.eta0)
        self._eta_slope = gb.design.eta1_per_rad_s / gb.design.omega1_rad_s  # (88)
        self._gb_max_speed = float(gb.max_engine_speed_rad_s)
        diff = vehicle.differential
        eta = float(diff.design.efficiency)
        ratio = float(diff.ratio)
        # (93) Cw = idiff·ηdiff^sign(Chev)·Chev, the factor per sign of Chev
        self._axle_drive = ratio * eta**1.0
        self._axle_overrun = ratio * eta**-1.0
        self._axle_zero = ratio * eta**0.0
        br = vehicle.brakes.design
        self._brake_pressure_max = float(br.max_pressure_Pa)
        self._front_per_Pa = 2.0 * br.pad_friction * br.front_disc_radius_m * br.pad_area_m2  # (26)
        self._rear_axle_per_Pa = (
            4.0 * br.pad_friction * br.rear_disc_radius_m * br.pad_area_m2
        )  # (28)
        pe = vehicle.power_electronics.design
        self._boost = float(pe.boost_efficiency)
        self._buck = float(pe.buck_efficiency)
        self._gearbox = gb
        self._shift_time_s = d.gearbox.shift_time_s
        # A-ECMS candidates (value, value clipped to [-1, 1] as solve clips u)
        self._split_grid = [
            (float(v), -1.0 if v < -1.0 else (1.0 if v > 1.0 else float(v)))
            for v in d.psd.split_grid()
        ]
        self._engine = _ScalarEngine(vehicle.engine)
        self._motor = _ScalarMotor(vehicle.motor)
        self._battery = _ScalarBattery(vehicle.battery)

    def _path_limits(self, g: int, w_in: float, soc: float, dt: float, ocv_cell: float) -> tuple:
        """Return ``powertrain.path_limits`` and what the step reuses from it, on floats.

        ``(ig, ωsh, ωt, available, ηgb, j_t, ty_t, Ct,Max, E, P_dis,max, P_chg,max,
        Ce,Max(ωsh) of the motor, i_sh, tx_sh, Ce,Max, Ce,Min)``: (j_t, ty_t) and (i_sh, tx_sh) locate ωt in
        the engine maps and ωsh in the motor maps; E is the pack OCV (66) from the cell
        OCV ``ocv_cell`` (64) the caller computed.
        """
        eng = self._engine
        mot = self._motor
        bat = self._battery
        i_diff = self._i_diff
        eta_diff = self._eta_diff
        path_gain = self._path_gain
        ig = self._ratios[(1 if g < 1 else (6 if g > 6 else g)) - 1]
        w_sh = i_diff * w_in  # (93)
        w_sh = w_sh if w_sh >= 0.0 else 0.0
        w_t = ig * w_sh  # (87)
        available = eng.idle_speed_rad_s <= w_t <= eng.max_speed_rad_s
        w_gb = abs(w_t)
        w_gb = w_gb if w_gb <= self._gb_max_speed else self._gb_max_speed
        eta_gb = self._eta0 - self._eta_slope * w_gb  # (88), driving
        j_t, ty_t = eng.speed.locate(w_t)
        if available:
            c_ice_max = eng.max_torque_Nm(j_t, ty_t)
            ct_max = (
                self._thermal_gain * eta_gb * ig * (c_ice_max if c_ice_max >= 0.0 else 0.0)
            )  # (7)
        else:
            ct_max = 0.0
        ocv = bat.n_series * ocv_cell  # (66)
        p_dis_max, p_chg_max = bat.power_limits_W(ocv)
        i_dis, i_chg = bat.current_limits_A(soc, dt)
        p_bat_max = i_dis * bat.terminal_voltage_V(ocv_cell, i_dis)
        p_bat_max = p_bat_max if p_bat_max <= p_dis_max else p_dis_max
        p_bat_min = i_chg * bat.terminal_voltage_V(ocv_cell, -i_chg)
        p_bat_min = -(p_bat_min if p_bat_min <= p_chg_max else p_chg_max)
        p_bus_max = p_bat_max * self._boost
        p_bus_min = p_bat_min / self._buck
        tmax_sh = mot.max_torque_Nm_at(w_sh)
        i_sh, tx_sh = mot.speed.locate(w_sh)
        t_gen_max, t_mot_max = mot.torque_limits_Nm(
            w_sh, tmax_sh, i_sh, tx_sh, p_bus_min, p_bus_max
        )
        # (8) for traction; a negative motor torque is power flowing wheel -> motor
        ce_max = path_gain * t_mot_max if t_mot_max >= 0 else i_diff * t_mot_max / eta_diff
        ce_min = path_gain * t_gen_max if t_gen_max >= 0 else i_diff * t_gen_max / eta_diff
        return (
            ig, w_sh, w_t, available, eta_gb, j_t, ty_t, ct_max, ocv, p_dis_max, p_chg_max,
            tmax_sh, i_sh, tx_sh, ce_max, ce_min,
        )

    def solve(
        self,
        gear: int,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        brake_pedal: float,
        split: float,
        soc: float,
        dt_s: float,
    ) -> FastFlows:
        """Return the :class:`FastFlows` of one step, as ``powertrain.solve`` for scalars.

        Args:
            gear: engaged gear 1..6 (an integer; clipped to 1..6 for the ratio).
            wheel_speed_rad_s: mean speed of the driven wheels ω_w (negative reads as 0).
            throttle_pedal: driver throttle k, clipped to [0, 1]; ignored when braking.
            brake_pedal: driver brake load kb, clipped to [0, 1].
            split: u of (23), clipped to [-1, 1].
            soc: battery state of charge.
            dt_s: step length [s] > 0 (for the SOC-window current limits).

        Raises:
            ValueError: a non-finite input or ``dt_s <= 0``.
        """
        g = operator.index(gear)
        w_in = float(wheel_speed_rad_s)
        k_in = float(throttle_pedal)
        kb_in = float(brake_pedal)
        u_in = float(split)
        soc = float(soc)
        dt = float(dt_s)
        if not math.isfinite(w_in + k_in + kb_in + u_in + soc + dt):
            _raise_non_finite(w_in, k_in, kb_in, u_in, soc, dt)
        if not dt > 0.0:
            raise ValueError(f"dt_s={dt_s!r} must be > 0 s")
        eng = self._engine
        mot = self._motor
        bat = self._battery
        clutch = self._clutch
        i_diff = self._i_diff
        eta_diff = self._eta_diff
        path_gain = self._path_gain

        # -- path limits (powertrain.path_limits) -------------------------------------
        ocv_cell = bat.cell_ocv_V(soc)
        (
            ig, w_sh, w_t, available, eta_gb, j_t, ty_t, ct_max, ocv, p_dis_max, p_chg_max,
            tmax_sh, i_sh, tx_sh, ce_max, ce_min,
        ) = self._path_limits(g, w_in, soc, dt, ocv_cell)

        # -- pedals -----------------------------------------------------------------
        w_w = w_in if w_in >= 0.0 else 0.0
        kb = 0.0 if kb_in < 0.0 else (1.0 if kb_in > 1.0 else kb_in)
        braking = kb > 0.0
        k = 0.0 if braking else (0.0 if k_in < 0.0 else (1.0 if k_in > 1.0 else k_in))
        u = -1.0 if u_in < -1.0 else (1.0 if u_in > 1.0 else u_in)

        # -- traction: demand and split (Fig. 18, (23)), psd.saturate_split ------------
        # in traction (8) holds for both signs: limits in the traction convention
        e_max = ce_max if ce_max >= 0.0 else ce_max * eta_diff**2
        e_min = ce_min if ce_min >= 0.0 else ce_min * eta_diff**2
        cw = k * (e_max + ct_max)
        ce, ct = _saturate_split(cw, u, e_max, e_min, ct_max)

        # -- braking: (25)-(29), regeneration first on the rear axle ---------------------
        if braking:
            pb = kb * self._brake_pressure_max / 4.0  # (25)
            front_pw = self._front_per_Pa * pb  # (26)
            rear_axle = self._rear_axle_per_Pa * pb  # (28)
            regen_cap = -ce_min if -ce_min >= 0.0 else 0.0
            demand = rear_axle if rear_axle >= 0.0 else 0.0
            regen = demand if demand <= regen_cap else regen_cap  # (29a)
            rear_pw = 0.5 * (demand - regen)  # (29b)
            ce = -regen if -regen <= ce_max else ce_max
            ct = 0.0
        else:
            front_pw = rear_pw = regen = 0.0

        # -- engine: on when the thermal path carries torque ------------------------------
        engine_on = ct > 1e-9 and available
        if engine_on:
            c_ice_req = ct / (self._thermal_gain * eta_gb * ig)
            kt = eng.throttle_for_torque(c_ice_req, j_t, ty_t)
            c_ice, fuel = eng.torque_and_fuel(kt, w_t, j_t, ty_t)
            c_ice = c_ice if c_ice >= 0.0 else 0.0
            fuel = fuel if fuel >= 0.0 else 0.0
        else:
            kt = c_ice = fuel = 0.0
        p_ice = c_ice * w_t
        p_into_gb = clutch * p_ice
        p_shaft_thermal = eta_gb * p_into_gb
        p_after_c2 = clutch * p_shaft_thermal
        c_sh = p_after_c2 / w_sh if w_sh > 0 else 0.0

        # -- motor torque from the electric path share ----------------------------------
        c_etm = ce * eta_diff / i_diff if braking else ce / path_gain  # (8); braking: wheel -> motor
        c_hev = c_sh + c_etm  # (94)
        if c_hev > 0.0:  # (93)
            c_axle = self._axle_drive * c_hev
        elif c_hev < 0.0:
            c_axle = self._axle_overrun * c_hev
        else:
            c_axle = self._axle_zero * c_hev
        ke = c_etm / (tmax_sh if tmax_sh >= 1e-9 else 1e-9)

        # -- electric chain: motor + VSI -> DC/DC -> battery --------------------------------
        if not math.isfinite(c_etm):
            raise ValueError(f"etm: torque and speed must be finite, got torque={c_etm!r}")
        j_f, ty_f = mot.fraction_cell(c_etm, tmax_sh)
        l_etm = _bilinear(mot.total_loss, i_sh, tx_sh, j_f, ty_f)
        p_ac = c_etm * w_sh + l_etm
        l_vsi = p_ac * _VSI_MOTORING_LOSS if p_ac >= 0.0 else -p_ac * _VSI_GENERATING_LOSS  # (57)
        p_bus = p_ac + l_vsi
        p_bat = p_bus / self._boost if p_bus > 0.0 else p_bus * self._buck
        l_dcdc = p_bat - p_bus
        r = bat.resistance
        disc = ocv * ocv - 4.0 * r * p_bat
        root = math.sqrt(disc if disc >= 0.0 else 0.0)
        if p_bat <= p_dis_max and p_bat >= -p_chg_max:
            i_bat = 2.0 * p_bat / (ocv + root)  # small root of (E - R·I)·I = P
        else:
            i_bat = 0.0  # numpy: NaN -> nan_to_num -> 0
        eta = bat.inv_eta_discharge if i_bat > 0.0 else bat.eta_charge
        dsoc_dt = -eta * i_bat / bat.charge_C  # (65)
        p_ec = -bat.energy * dsoc_dt  # (19)
        l_bat = p_ec - bat.terminal_voltage_V(ocv_cell, i_bat) * i_bat
        soc_next = soc + dsoc_dt * dt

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
        return FastFlows(
            g,
            w_sh,
            w_t,
            engine_on,
            kt,
            ke,
            c_ice,
            c_etm,
            c_axle,
            cw,
            ct_max,
            ce_max,
            ce_min,
            front_pw,
            rear_pw,
            regen,
            fuel,
            p_bus,
            p_bat,
            i_bat,
            p_ec,
            soc_next,
            losses,
            i_diff,
        )

    def aecms_split(
        self,
        *,
        gear: int,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        soc: float,
        s: float,
        dt_s: float,
        split_grid: np.ndarray | None = None,
    ) -> float:
        """Return u* minimising J of (22) over the split grid, as ``powertrain.aecms_split``.

        J per split is :meth:`aecms_costs`; the tie-break is numpy's: every split within
        1e-15 kg/s of the best counts as optimal and the one closest to pure electric
        (the largest u) wins. Arguments and errors as :meth:`aecms_costs`.
        """
        grid, costs = self.aecms_costs(
            gear=gear,
            wheel_speed_rad_s=wheel_speed_rad_s,
            throttle_pedal=throttle_pedal,
            soc=soc,
            s=s,
            dt_s=dt_s,
            split_grid=split_grid,
        )
        limit = min(costs) + 1e-15
        best = -math.inf
        for value, j in zip(grid, costs, strict=True):
            if j <= limit and value > best:
                best = value
        return best

    def aecms_costs(
        self,
        *,
        gear: int,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        soc: float,
        s: float,
        dt_s: float,
        split_grid: np.ndarray | None = None,
    ) -> tuple[list[float], list[float]]:
        """Return (the splits u, the A-ECMS cost J [kg/s] of each) as ``powertrain.aecms_split``.

        The cost of ``powertrain.aecms_split``: J = ṁφ + s·P_ec/LHV (22) of the step
        ``powertrain.solve`` would take with that split (no braking), plus 1e-3 kg/s per
        N·m of demand the split fails to deliver. The path limits are computed once per
        call; per split only what J needs (saturation of Fig. 18, the engine's throttle
        and fuel, the motor loss, the battery current) runs, and a split whose saturated
        (Ce, Ct) pair an earlier split already had reuses its J. The cell OCV uses numpy's
        logarithms (:meth:`_ScalarBattery.cell_ocv_numpy_V`), so J equals numpy's bit for
        bit and u* is numpy's even at exact ties.

        Args:
            gear: engaged gear (an integer; clipped to 1..6 for the ratio).
            wheel_speed_rad_s: mean speed of the driven wheels ω_w (negative reads as 0).
            throttle_pedal: driver throttle k, clipped to [0, 1] (no braking).
            soc: battery state of charge.
            s: equivalence factor of (22).
            dt_s: step length [s] > 0 (for the SOC-window current limits).
            split_grid: candidate splits (flattened); None for ``psd.split_grid()``.

        Raises:
            ValueError: a non-finite input, ``dt_s <= 0`` or an empty or non-finite grid.
        """
        g = operator.index(gear)
        w_in = float(wheel_speed_rad_s)
        k_in = float(throttle_pedal)
        soc = float(soc)
        s = float(s)
        dt = float(dt_s)
        if not math.isfinite(w_in + k_in + soc + dt + s):
            names = ("wheel_speed_rad_s", "throttle_pedal", "soc", "dt_s", "s")
            for name, v in zip(names, (w_in, k_in, soc, dt, s), strict=True):
                if not math.isfinite(v):
                    raise ValueError(f"powertrain: {name}={v!r} must be finite")
            raise ValueError("powertrain: A-ECMS inputs too large to add up finitely")
        if not dt > 0.0:
            raise ValueError(f"dt_s={dt_s!r} must be > 0 s")
        if split_grid is None:
            grid = self._split_grid
        else:
            values = [float(v) for v in np.asarray(split_grid, dtype=float).ravel()]
            if not values or not all(math.isfinite(v) for v in values):
                raise ValueError(f"split_grid={split_grid!r} must hold one or more finite splits")
            grid = [(v, -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)) for v in values]
        eng = self._engine
        mot = self._motor
        bat = self._battery
        eta_diff = self._eta_diff
        path_gain = self._path_gain
        clutch = self._clutch

        # -- once per call: path limits and the map columns at this speed ------------------
        (
            ig, w_sh, w_t, available, eta_gb, j_t, ty_t, ct_max, ocv, p_dis_max, p_chg_max,
            tmax_sh, i_sh, tx_sh, ce_max, ce_min,
        ) = self._path_limits(g, w_in, soc, dt, bat.cell_ocv_numpy_V(soc))
        k = 0.0 if k_in < 0.0 else (1.0 if k_in > 1.0 else k_in)
        e_max = ce_max if ce_max >= 0.0 else ce_max * eta_diff**2
        e_min = ce_min if ce_min >= 0.0 else ce_min * eta_diff**2
        cw = k * (e_max + ct_max)
        if available:
            envelope = eng.envelope_column(j_t, ty_t)
            thermal_den = self._thermal_gain * eta_gb * ig
        loss_col = mot.loss_column(i_sh, tx_sh)
        fr = mot.fraction
        fr_nodes, fr_steps, fr_first, fr_last, fr_top = (
            fr.nodes, fr.steps, fr.first, fr.last, fr.top_cell
        )
        axle_drive, axle_overrun, axle_zero = self._axle_drive, self._axle_overrun, self._axle_zero
        boost, buck = self._boost, self._buck
        ocv2 = ocv * ocv
        r4 = 4.0 * bat.resistance
        inv_eta_dis, eta_chg = bat.inv_eta_discharge, bat.eta_charge
        charge_C, energy = bat.charge_C, bat.energy
        lhv = GASOLINE_LHV_J_KG

        # -- per split: J of (22) ----------------------------------------------------------
        seen: dict[tuple[float, float], float] = {}
        costs = []
        for _, u in grid:
            ce, ct = _saturate_split(cw, u, e_max, e_min, ct_max)
            # J depends on u only through (Ce, Ct): splits that saturate alike share it
            key = (ce, ct)
            j = seen.get(key)
            if j is not None:
                costs.append(j)
                continue
            # engine: on when the thermal path carries torque
            if ct > 1e-9 and available:
                kt = eng.throttle_in_column(ct / thermal_den, envelope)
                c_ice, fuel = eng.torque_and_fuel(kt, w_t, j_t, ty_t)
                c_ice = c_ice if c_ice >= 0.0 else 0.0
                fuel = fuel if fuel >= 0.0 else 0.0
                p_after_c2 = clutch * (eta_gb * (clutch * (c_ice * w_t)))
                c_sh = p_after_c2 / w_sh if w_sh > 0 else 0.0
            else:
                fuel = c_sh = 0.0
            # motor torque (8), net shaft torque (94), axle torque (93)
            c_etm = ce / path_gain  # (8), traction
            c_hev = c_sh + c_etm
            if c_hev > 0.0:
                c_axle = axle_drive * c_hev
            elif c_hev < 0.0:
                c_axle = axle_overrun * c_hev
            else:
                c_axle = axle_zero * c_hev
            # motor + VSI (57) -> DC/DC -> battery (65)
            f = c_etm / tmax_sh
            f = -1.0 if f < -1.0 else (1.0 if f > 1.0 else f)
            f = fr_first if f < fr_first else f
            f = fr_last if f > fr_last else f
            i = bisect_right(fr_nodes, f) - 1
            i = 0 if i < 0 else (fr_top if i > fr_top else i)
            ty = (f - fr_nodes[i]) / fr_steps[i]
            p_ac = c_etm * w_sh + (loss_col[i] * (1 - ty) + loss_col[i + 1] * ty)
            p_bus = p_ac + (
                p_ac * _VSI_MOTORING_LOSS if p_ac >= 0.0 else -p_ac * _VSI_GENERATING_LOSS
            )
            p_bat = p_bus / boost if p_bus > 0.0 else p_bus * buck
            if p_bat <= p_dis_max and p_bat >= -p_chg_max:
                disc = ocv2 - r4 * p_bat
                i_bat = 2.0 * p_bat / (ocv + math.sqrt(disc if disc >= 0.0 else 0.0))
            else:
                i_bat = 0.0
            eta = inv_eta_dis if i_bat > 0.0 else eta_chg
            p_ec = -energy * (-eta * i_bat / charge_C)  # (19)
            j = fuel + s * p_ec / lhv  # (22)
            # a split that fails to deliver the demand is not a valid optimum
            shortfall = cw - c_axle
            j = j + 1e-3 * (shortfall if shortfall >= 0.0 else 0.0)
            seen[key] = j
            costs.append(j)
        return [value for value, _ in grid], costs

    def select_gear(
        self,
        state: PowertrainState,
        wheel_speed_rad_s: float,
        throttle_pedal: float,
        brake_pedal: float,
        dt_s: float,
    ) -> int:
        """Return the gear engaged for this step, as ``Powertrain.select_gear`` (§13.1).

        Scalar twin for a :class:`~hev_gym.powertrain.PowertrainState`: advances its 0.1 s
        shift timer, or consults the schedule (``Gearbox.select_gear_scalar``) with the
        driver's pedal and starts a shift; mutates ``state`` exactly as the original does.
        """
        st = state
        w_sh = self._i_diff * max(wheel_speed_rad_s, 0.0)
        if st.shift_timer_s > 0.0:
            st.shift_timer_s -= dt_s
            if st.shift_timer_s <= 1e-12:
                st.shift_timer_s = 0.0
                st.gear = st.target_gear
            return st.gear
        # the schedule reads the driver's pedal k (see Powertrain.select_gear)
        load = throttle_pedal if brake_pedal <= 0 else 0.0
        new = self._gearbox.select_gear_scalar(st.gear, w_sh, load, brake_pedal)
        if new != st.gear:
            st.target_gear = new
            st.shift_timer_s = self._shift_time_s
        return st.gear

    def motor_temperatures_C(self, torque_Nm: float, speed_rad_s: float) -> tuple[float, float]:
        """Return the steady (winding Tw, magnet TPM) temperatures [°C], as ``Motor.temperatures_C``.

        Scalar twin of the map read the env does after each step (143)-(147).

        Raises:
            ValueError: a non-finite input or a negative speed.
        """
        t = float(torque_Nm)
        w = float(speed_rad_s)
        if not (math.isfinite(t) and math.isfinite(w)):
            raise ValueError(
                f"etm: torque and speed must be finite, got torque={torque_Nm!r}, speed={speed_rad_s!r}"
            )
        if w < 0.0:
            raise ValueError(f"etm: speed_rad_s must be >= 0, got {speed_rad_s!r}")
        mot = self._motor
        i, tx = mot.speed.locate(w)
        j, ty = mot.fraction_cell(t, mot.max_torque_Nm_at(w))
        return _bilinear(mot.winding, i, tx, j, ty), _bilinear(mot.magnet, i, tx, j, ty)



def _saturate_split(cw: float, u: float, e_max: float, e_min: float, ct_max: float) -> tuple[float, float]:
    """Return (Ce, Ct): :func:`hev_gym.psd.saturate_split` for one split (Fig. 18, (23))."""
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

def _raise_non_finite(w: float, k: float, kb: float, u: float, soc: float, dt: float) -> None:
    """Raise ``ValueError`` naming the first non-finite step input."""
    names = ("wheel_speed_rad_s", "throttle_pedal", "brake_pedal", "split", "soc", "dt_s")
    for name, v in zip(names, (w, k, kb, u, soc, dt), strict=True):
        if not math.isfinite(v):
            raise ValueError(f"powertrain: {name}={v!r} must be finite")
    raise ValueError(
        "powertrain: step inputs too large to add up finitely "
        f"({w!r}, {k!r}, {kb!r}, {u!r}, {soc!r}, {dt!r})"
    )


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def fast_powertrain(vehicle: Vehicle) -> FastPowertrain:
    """Return the :class:`FastPowertrain` of a vehicle, built on first use and cached per object."""
    fp = _CACHE.get(vehicle)
    if fp is None:
        fp = _CACHE[vehicle] = FastPowertrain(vehicle)
    return fp
