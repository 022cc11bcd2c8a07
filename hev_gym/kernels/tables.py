"""Flat per-design tables the kernels read, built once per vehicle from its components.

A table is a ``NamedTuple`` of floats and float64 arrays (numba passes it by value into
every kernel): the component maps (engine torque, fuel and torque envelope over
(kt, ωt); motor loss and temperatures over (ωsh, torque fraction)), the constants of the
battery (64)-(67), the DC/DC and VSI (57)(69)(70), the gearbox (87)(88) and its shift
schedule, the differential (93), the brakes (25)-(29) and A-ECMS (22)(24). Units are in
the field names. :func:`powertrain_tables` caches one table per built
:class:`~hev_gym.components.vehicle.Vehicle` object.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hev_gym.core.constants import GASOLINE_LHV_J_KG

if TYPE_CHECKING:
    from hev_gym.components.vehicle import Vehicle

CLUTCH_EFFICIENCY = 0.95
"""ηclutch of (7): each of the two clutches on the thermal path (§3.1)."""


class PowertrainTables(NamedTuple):
    """Everything the powertrain kernels read for one vehicle design (units in the names)."""

    # differential (93), clutches and the path gains of (7)(8)
    diff_ratio: float
    diff_efficiency: float
    clutch_efficiency: float
    path_gain: float
    """ηdiff·idiff of (8)."""
    thermal_gain: float
    """ηdiff·idiff·ηclutch² of (7) (times ηgb·ig per gear)."""
    axle_drive: float
    """idiff·ηdiff: Cw per N·m of driving shaft torque (93)."""
    axle_overrun: float
    """idiff/ηdiff: Cw per N·m of overrun shaft torque (93)."""
    # gearbox (87)(88) and its schedule (§13.1)
    gear_ratios: np.ndarray
    gearbox_eta0: float
    gearbox_eta_slope: float
    """ηg,1/ωg,1 [s/rad] of (88)."""
    gearbox_max_speed_rad_s: float
    shift_time_s: float
    shift_idle_rad_s: float
    shift_idle_up_rad_s: float
    """Idle / (1 − h): the lowest engine speed an up-shift may land on."""
    shift_speed_min_rad_s: float
    shift_speed_span_rad_s: float
    shift_throttle_min: float
    shift_throttle_span: float
    shift_brake_min: float
    shift_brake_span: float
    shift_keep: float
    """1 − h: the down-shift line as a fraction of the up-shift line."""
    # brakes (25)(26)(28)
    brake_max_pressure_Pa: float
    brake_front_per_Pa: float
    brake_rear_axle_per_Pa: float
    # power electronics (57)(69)(70)
    boost_efficiency: float
    buck_efficiency: float
    vsi_efficiency: float
    vsi_motoring_loss: float
    """(57) VSI loss per W of terminal power when motoring, 1/ηVSI − 1."""
    vsi_generating_loss: float
    """(57) VSI loss per W of terminal power returned when generating, 1 − ηVSI."""
    # engine maps over (kt, ωt)
    engine_throttle: np.ndarray
    engine_speed_rad_s: np.ndarray
    engine_torque_Nm: np.ndarray
    engine_fuel_per_cycle_kg: np.ndarray
    engine_envelope_Nm: np.ndarray
    engine_cycles_per_rad: float
    engine_idle_speed_rad_s: float
    engine_max_speed_rad_s: float
    # motor maps over (ωsh, torque fraction of Ce,Max(ωsh))
    motor_speed_rad_s: np.ndarray
    motor_fraction: np.ndarray
    motor_loss_W: np.ndarray
    motor_winding_C: np.ndarray
    motor_magnet_C: np.ndarray
    motor_max_torque_Nm: float
    motor_base_speed_rad_s: float
    # battery (64)-(67)
    cell_u0_V: float
    cell_k0_V: float
    cell_k1_V: float
    cell_k2_V: float
    cell_k3_V: float
    cell_resistance_ohm: float
    battery_n_series: float
    battery_n_parallel: float
    battery_resistance_ohm: float
    battery_max_current_A: float
    battery_energy_J: float
    battery_soc_min: float
    battery_soc_max: float
    battery_charge_C: float
    battery_eta_charge: float
    battery_eta_discharge: float
    battery_inv_eta_discharge: float
    battery_window_shrink: float
    battery_soc_model_eps: float
    # A-ECMS (22)(24)
    split_grid: np.ndarray
    psd_kp: float
    psd_soc_ref: float
    psd_adapt_period_s: float
    lhv_J_kg: float


def _array(x) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64))


def build_powertrain_tables(vehicle: Vehicle) -> PowertrainTables:
    """Return the :class:`PowertrainTables` of a built vehicle (about 1 ms)."""
    d = vehicle.design
    i_diff = float(d.differential.ratio)
    eta_diff = float(d.differential.efficiency)
    gb = vehicle.gearbox
    gd = gb.design
    eng = vehicle.ice
    em = eng.map_tables()
    mm = vehicle.etm.map_tables()
    bat = vehicle.battery
    cell = bat.cell
    br = vehicle.brakes.design
    pe = vehicle.power_electronics.design
    psd = d.psd
    return PowertrainTables(
        diff_ratio=i_diff,
        diff_efficiency=eta_diff,
        clutch_efficiency=CLUTCH_EFFICIENCY,
        path_gain=eta_diff * i_diff,
        thermal_gain=eta_diff * i_diff * CLUTCH_EFFICIENCY**2,
        axle_drive=i_diff * eta_diff,
        axle_overrun=i_diff / eta_diff,
        gear_ratios=_array(gb.ratios),
        gearbox_eta0=float(gd.eta0),
        gearbox_eta_slope=float(gd.eta1_per_rad_s / gd.omega1_rad_s),
        gearbox_max_speed_rad_s=float(gb.max_engine_speed_rad_s),
        shift_time_s=float(gd.shift_time_s),
        shift_idle_rad_s=float(gb.idle_speed_rad_s),
        shift_idle_up_rad_s=float(gb.idle_speed_rad_s / (1.0 - gd.hysteresis)),
        shift_speed_min_rad_s=float(gb.min_shift_speed_rad_s),
        shift_speed_span_rad_s=float(gb.max_shift_speed_rad_s - gb.min_shift_speed_rad_s),
        shift_throttle_min=float(gd.throttle_min),
        shift_throttle_span=float(gd.throttle_max - gd.throttle_min),
        shift_brake_min=float(gd.brake_min),
        shift_brake_span=float(gd.brake_max - gd.brake_min),
        shift_keep=float(1.0 - gd.hysteresis),
        brake_max_pressure_Pa=float(br.max_pressure_Pa),
        brake_front_per_Pa=float(2.0 * br.pad_friction * br.front_disc_radius_m * br.pad_area_m2),
        brake_rear_axle_per_Pa=float(4.0 * br.pad_friction * br.rear_disc_radius_m * br.pad_area_m2),
        boost_efficiency=float(pe.boost_efficiency),
        buck_efficiency=float(pe.buck_efficiency),
        vsi_efficiency=float(vehicle.etm.vsi_efficiency),
        vsi_motoring_loss=float(1.0 / vehicle.etm.vsi_efficiency - 1.0),
        vsi_generating_loss=float(1.0 - vehicle.etm.vsi_efficiency),
        engine_throttle=_array(em["throttle"]),
        engine_speed_rad_s=_array(em["speed_rad_s"]),
        engine_torque_Nm=_array(em["torque_Nm"]),
        engine_fuel_per_cycle_kg=_array(em["fuel_per_cycle_kg"]),
        engine_envelope_Nm=_array(em["torque_envelope_Nm"]),
        engine_cycles_per_rad=float(em["cycles_per_rad"]),
        engine_idle_speed_rad_s=float(eng.idle_speed_rad_s),
        engine_max_speed_rad_s=float(eng.max_speed_rad_s),
        motor_speed_rad_s=_array(mm["speed_rad_s"]),
        motor_fraction=_array(mm["torque_fraction"]),
        motor_loss_W=_array(mm["total_loss_W"]),
        motor_winding_C=_array(mm["winding_C"]),
        motor_magnet_C=_array(mm["magnet_C"]),
        motor_max_torque_Nm=float(vehicle.etm.max_torque_Nm),
        motor_base_speed_rad_s=float(vehicle.etm.base_speed_rad_s),
        cell_u0_V=float(cell.open_circuit_voltage_V),
        cell_k0_V=float(cell.k0_V),
        cell_k1_V=float(cell.k1_V),
        cell_k2_V=float(cell.k2_V),
        cell_k3_V=float(cell.k3_V),
        cell_resistance_ohm=float(cell.resistance_ohm),
        battery_n_series=float(bat.n_series),
        battery_n_parallel=float(bat.n_parallel),
        battery_resistance_ohm=float(bat.resistance_ohm),
        battery_max_current_A=float(bat.max_current_A),
        battery_energy_J=float(bat.energy_J),
        battery_soc_min=float(bat.soc_min),
        battery_soc_max=float(bat.soc_max),
        battery_charge_C=float(3600.0 * d.battery.capacity_Ah),
        battery_eta_charge=float(d.battery.charge_efficiency),
        battery_eta_discharge=float(d.battery.discharge_efficiency),
        battery_inv_eta_discharge=float(1.0 / d.battery.discharge_efficiency),
        battery_window_shrink=float(1.0 - bat.window_margin),
        battery_soc_model_eps=float(bat.soc_model_eps),
        split_grid=_array(psd.split_grid()),
        psd_kp=float(psd.kp),
        psd_soc_ref=float(psd.soc_ref),
        psd_adapt_period_s=float(psd.adapt_period_s),
        lhv_J_kg=float(GASOLINE_LHV_J_KG),
    )


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def powertrain_tables(vehicle: Vehicle) -> PowertrainTables:
    """Return the vehicle's :class:`PowertrainTables`, built on first use, cached per object."""
    tb = _CACHE.get(vehicle)
    if tb is None:
        tb = _CACHE[vehicle] = build_powertrain_tables(vehicle)
    return tb
