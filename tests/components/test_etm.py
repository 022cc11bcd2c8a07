"""Tests of the electric traction motor (thesis §8, App. A): design checks, geometry,
material laws, envelope, energy audit, efficiency, temperatures and the exact solve."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components import etm
from hev_gym.components.etm import (
    AIR_GAP_M,
    CURRENT_DENSITY_LIMIT_A_M2,
    ETMDesign,
    copper_resistivity_ohm_m,
    magnet_flux_density_T,
)
from hev_gym.core.constants import AMBIENT_C, RPM_TO_RAD_S


@pytest.fixture(scope="module")
def motor():
    return ETMDesign().build()


def _envelope_grid(m, n_speed=25, n_frac=21, min_speed_fraction=0.02):
    w = np.linspace(min_speed_fraction, 1.0, n_speed)[:, None] * m.max_speed_rad_s
    k = np.linspace(-1.0, 1.0, n_frac)[None, :]
    return k * m.max_torque_Nm_at(w), np.broadcast_to(w, (n_speed, n_frac))


# --------------------------------------------------------------------------- design checks

BAD_VALUES = [
    ("pole_pairs", 0),
    ("pole_pairs", 17),
    ("pole_pairs", 2.5),
    ("pole_pairs", True),
    ("pole_pairs", "four"),
    ("pole_pairs", math.nan),
    ("rotor_length_m", 0.0),
    ("rotor_length_m", -0.4),
    ("rotor_length_m", math.inf),
    ("rotor_length_m", "long"),
    ("inner_rotor_radius_m", 0.03),  # equal to the shaft radius
    ("inner_rotor_radius_m", 0.0),
    ("inner_rotor_radius_m", math.nan),
    ("magnet_thickness_m", 0.0),
    ("magnet_thickness_m", -0.01),
    ("magnet_thickness_m", math.inf),
    ("outer_stator_radius_m", 0.092),  # equal to the stator bore Rir + ePM + eag
    ("outer_stator_radius_m", 0.05),
    ("outer_stator_radius_m", math.nan),
    ("wire_section_mm2", 0.0),
    ("wire_section_mm2", -12.0),
    ("wire_section_mm2", 278.0),  # > 0.75·Sslot: no whole turn fits
    ("wire_section_mm2", math.nan),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_every_bad_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"etm.{field}"):
        ETMDesign(**{field: value})


def test_outer_radius_error_states_the_bore_bound():
    with pytest.raises(ValueError, match=r"etm\.outer_stator_radius_m.*0\.092"):
        ETMDesign(outer_stator_radius_m=0.09)


def test_wire_section_error_states_the_largest_section():
    largest = ETMDesign().max_wire_section_mm2
    with pytest.raises(ValueError, match=rf"etm\.wire_section_mm2.*{largest:g} mm2"):
        ETMDesign(wire_section_mm2=largest * 1.001)


def test_largest_wire_section_gives_one_turn():
    d0 = ETMDesign()
    assert ETMDesign(wire_section_mm2=d0.max_wire_section_mm2).turns_per_coil == 1


def test_pole_pairs_float_is_normalised_to_int():
    d = ETMDesign(pole_pairs=4.0)
    assert d.pole_pairs == 4 and isinstance(d.pole_pairs, int)
    assert d == ETMDesign() and hash(d) == hash(ETMDesign())


def test_numeric_fields_are_normalised_to_float():
    d = ETMDesign(rotor_length_m="0.4", wire_section_mm2=12)
    assert isinstance(d.rotor_length_m, float) and isinstance(d.wire_section_mm2, float)
    assert d == ETMDesign()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"max_shaft_speed_rad_s": 0.0}, "etm.max_shaft_speed_rad_s"),
        ({"bus_voltage_V": -600.0}, "etm.bus_voltage_V"),
    ],
)
def test_bad_build_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ETMDesign().build(**kwargs)


def test_design_that_overheats_at_the_current_limit_is_refused():
    # p = 1 with huge slots: ~24 kW of copper loss at 5 A/mm2, the magnets demagnetise
    d = ETMDesign(
        pole_pairs=1,
        inner_rotor_radius_m=0.086,
        magnet_thickness_m=0.05,
        outer_stator_radius_m=0.281,
        wire_section_mm2=5.0,
    )
    with pytest.raises(ValueError, match="overheats"):
        d.build()


# --------------------------------------------------------------------------- geometry (129)-(134)


def test_geometry_matches_hand_calculation_133_134():
    d = ETMDesign()
    ror = 0.06 + 0.03
    ris = ror + 0.002
    lt = 5.0 / 7.0 * (0.16 - ris)
    rms = ris + lt
    s = 2 * 2 * 4 * 3
    bms = math.sqrt(2 * rms**2 * (1 - math.cos(2 * math.pi / (2 * s))))
    bis = math.sqrt(2 * ris**2 * (1 - math.cos(2 * math.pi / (2 * s))))
    sslot = (bms + bis) * lt / 2
    assert d.rotor_outer_radius_m == pytest.approx(ror)
    assert d.stator_inner_radius_m == pytest.approx(ris)
    assert d.teeth_length_m == pytest.approx(lt)
    assert d.yoke_inner_radius_m == pytest.approx(rms)
    assert d.n_slots == s == 48
    assert d.n_coils == 24
    assert d.slot_outer_width_m == pytest.approx(bms)
    assert d.slot_inner_width_m == pytest.approx(bis)
    assert d.slot_area_m2 == pytest.approx(sslot)
    assert d.slot_area_m2 * 1e6 == pytest.approx(369.6, abs=0.1)
    assert d.turns_per_coil == math.floor(0.75 * sslot / 12e-6) == 23


def test_chord_is_al_kashi_and_coil_width_132():
    d = ETMDesign()
    rms = d.yoke_inner_radius_m
    # √(2R²(1 - cos θ)) = 2R·sin(θ/2)
    assert d.coil_width_m == pytest.approx(2 * rms * math.sin(math.pi / 3))
    assert d.turn_length_m == pytest.approx(2 * (0.4 + d.coil_width_m))  # (131)


@pytest.mark.parametrize("p", [1, 2, 4, 8, 16])
def test_slot_count_and_coils_scale_with_pole_pairs(p):
    d = ETMDesign(pole_pairs=p, outer_stator_radius_m=0.2, wire_section_mm2=1.0)
    assert d.n_slots == 12 * p
    assert d.n_coils == 6 * p
    assert d.turns_per_coil == math.floor(0.75 * d.slot_area_m2 / 1e-6 * (1 + 1e-9))


def test_turns_fall_as_the_wire_thickens():
    turns = [ETMDesign(wire_section_mm2=s).turns_per_coil for s in (3.0, 6.0, 12.0, 24.0)]
    assert turns == sorted(turns, reverse=True) and turns[0] > turns[-1]


def test_mass_58_matches_hand_calculation():
    d = ETMDesign()
    v_cu = 2 * 23 * (d.coil_width_m + 0.4) * 12e-6 * 24
    v_sfe = math.pi * (0.16**2 - 0.092**2) * 0.4 - v_cu
    v_rfe = math.pi * (0.06**2 - 0.03**2) * 0.4
    v_pm = math.pi * (0.09**2 - 0.06**2) * 0.4
    assert d.copper_volume_m3 == pytest.approx(v_cu)
    assert d.mass_kg == pytest.approx(9000 * v_cu + 7700 * (v_sfe + v_rfe + v_pm))
    assert d.mass_kg == pytest.approx(254.2, rel=0.10)  # thesis Fig. 91 (same geometry as T4)


def test_magnet_surface_is_the_pole_arc_at_the_rotor_face_142():
    d = ETMDesign()
    assert d.magnet_surface_m2 == pytest.approx(2 * math.pi * 0.09 / 8 * 0.4)


def test_rated_inductance_is_dimensionally_consistent_137():
    d = ETMDesign()
    expected = 23**2 * 4e-7 * math.pi * d.coil_width_m * 0.4 / AIR_GAP_M
    assert d.rated_inductance_H == pytest.approx(expected)
    # doubling the turns at the same coil area quadruples L
    thin = ETMDesign(wire_section_mm2=6.0)
    assert thin.rated_inductance_H / d.rated_inductance_H == pytest.approx(
        (thin.turns_per_coil / 23) ** 2
    )


# --------------------------------------------------------------------------- material laws


def test_copper_resistivity_130():
    assert copper_resistivity_ohm_m(20.0) == pytest.approx(1.68e-8)
    assert copper_resistivity_ohm_m(120.0) == pytest.approx(1.68e-8 * (1 + 0.3862))
    t = np.array([0.0, 50.0, 100.0, 150.0])
    r = copper_resistivity_ohm_m(t)
    assert np.allclose(np.diff(r), 1.68e-8 * 0.003862 * 50.0)


def test_magnet_operating_point_on_the_recoil_line_138_141():
    # cold magnet: the load line B = -µ0·(ePM/eag)·H meets B = Br + µ0·µrec·H
    b = magnet_flux_density_T(20.0, 0.03)
    assert b == pytest.approx(1.28 / (1 + 1.05 * 0.002 / 0.03))
    # thinner magnets sit lower on the curve
    assert magnet_flux_density_T(20.0, 0.005) < b


def test_magnet_flux_falls_with_temperature_and_collapses_past_the_knee():
    t = np.array([20.0, 80.0, 150.0, 200.0, 230.0])
    b = magnet_flux_density_T(t, 0.03)
    assert np.all(np.diff(b) < 0)
    assert b[1] / b[0] == pytest.approx(1 - 0.0012 * 60, rel=1e-9)  # recoil line: Br(T)
    assert b[-1] < 0.05 * b[0]  # HcJ ~ 0 at 220 °C: demagnetised


# --------------------------------------------------------------------------- envelope


def test_envelope_constant_torque_then_constant_power(motor):
    wb = motor.base_speed_rad_s
    low = motor.max_torque_Nm_at(np.linspace(0.0, wb, 11))
    assert np.allclose(low, motor.max_torque_Nm)
    high = np.linspace(wb, motor.max_speed_rad_s, 11)
    assert np.allclose(motor.max_torque_Nm_at(high) * high, motor.max_power_W)
    assert np.all(np.diff(motor.max_torque_Nm_at(high)) < 0)
    assert motor.max_power_W == pytest.approx(motor.max_torque_Nm * wb)
    assert np.allclose(motor.max_generating_torque_Nm_at(high), motor.max_torque_Nm_at(high))


def test_base_speed_is_a_third_of_top_speed_50():
    m = ETMDesign().build(max_shaft_speed_rad_s=6000 * RPM_TO_RAD_S / 0.95)
    assert m.base_speed_rad_s == pytest.approx(6000 * RPM_TO_RAD_S / 0.95 / 3)
    assert m.summary()["base_speed_rpm"] == pytest.approx(6000 / 0.95 / 3)


def test_rated_point_sits_at_the_current_density_limit(motor):
    op = motor.operating_point(motor.max_torque_Nm, motor.base_speed_rad_s)
    assert float(op.stator_current_A) == pytest.approx(CURRENT_DENSITY_LIMIT_A_M2 * 12e-6, rel=1e-6)
    assert float(op.direct_current_A) == 0.0  # (46)
    assert float(op.phase_voltage_V) == pytest.approx(motor.voltage_limit_V, rel=1e-6)


def test_flux_weakening_above_base_speed_only(motor):
    wb = motor.base_speed_rad_s
    below = motor.operating_point(0.9 * motor.max_torque_Nm, np.linspace(0.1, 1.0, 5) * wb)
    assert np.all(below.direct_current_A == 0.0)  # (46)
    w = np.linspace(1.2, 3.0, 6) * wb
    above = motor.operating_point(motor.max_torque_Nm_at(w), w)
    assert np.all(above.direct_current_A < 0.0)  # demagnetising d-axis current (53)
    assert np.allclose(above.phase_voltage_V, motor.voltage_limit_V, rtol=1e-9)  # (56)
    # generating: a negative Iq lowers Uq, so weakening starts later, but the voltage
    # never exceeds the limit and Id is never magnetising
    gen = motor.operating_point(-motor.max_torque_Nm_at(w), w)
    assert np.all(gen.direct_current_A <= 0.0)
    assert np.all(gen.phase_voltage_V <= motor.voltage_limit_V * (1 + 1e-9))
    assert np.all(np.abs(gen.direct_current_A) < np.abs(above.direct_current_A))
    assert np.all(gen.direct_current_A[1:] < 0.0)


def test_light_load_above_base_speed_needs_no_d_current(motor):
    w = 1.5 * motor.base_speed_rad_s
    op = motor.operating_point(0.05 * motor.max_torque_Nm_at(w), w)
    assert float(op.direct_current_A) == 0.0
    assert float(op.phase_voltage_V) < motor.voltage_limit_V


# --------------------------------------------------------------------------- energy audit


def test_energy_audit_identity_is_exact(motor):
    t, w = _envelope_grid(motor)
    lhs = motor.bus_power_W(t, w)
    rhs = t * w + motor.losses_W(t, w) + motor.vsi_loss_W(t, w)
    assert np.array_equal(lhs, rhs)
    rng = np.random.default_rng(3)
    tr = rng.uniform(-700.0, 700.0, 500)  # also beyond the envelope
    wr = rng.uniform(0.0, 1.2 * motor.max_speed_rad_s, 500)
    assert np.array_equal(
        motor.bus_power_W(tr, wr), tr * wr + motor.losses_W(tr, wr) + motor.vsi_loss_W(tr, wr)
    )


def test_losses_are_nonnegative_and_components_add_up(motor):
    t, w = _envelope_grid(motor)
    total = motor.losses_W(t, w)
    parts = motor.loss_components_W(t, w)
    assert set(parts) == {"copper", "stator_iron", "rotor_iron", "windage_friction"}
    assert all(np.all(v >= 0.0) for v in parts.values())
    assert np.allclose(sum(parts.values()), total, rtol=1e-12, atol=1e-9)
    assert np.all(motor.vsi_loss_W(t, w) >= 0.0)


def test_vsi_efficiency_57(motor):
    w = motor.base_speed_rad_s
    p_ac_mot = float(motor.ac_power_W(300.0, w))
    assert float(motor.bus_power_W(300.0, w)) == pytest.approx(p_ac_mot / 0.95, rel=1e-12)
    p_ac_gen = float(motor.ac_power_W(-300.0, w))
    assert p_ac_gen < 0
    assert float(motor.bus_power_W(-300.0, w)) == pytest.approx(0.95 * p_ac_gen, rel=1e-12)
    assert float(motor.bus_current_A(300.0, w)) == pytest.approx(
        float(motor.bus_power_W(300.0, w)) / 600.0
    )


def test_exact_solve_balances_power_at_terminals_and_bus(motor):
    rng = np.random.default_rng(5)
    w = rng.uniform(0.0, motor.max_speed_rad_s, 200)
    t = rng.uniform(-1.0, 1.0, 200) * motor.max_torque_Nm_at(w)
    op = motor.operating_point(t, w)
    # mph·(Ud·Id + Uq·Iq) = QCu + Cem·ωsh, from (43)-(45) and (148)
    assert np.allclose(
        op.ac_power_W, op.copper_loss_W + op.em_torque_Nm * op.speed_rad_s, rtol=1e-9, atol=1e-6
    )
    # Cem covers the shaft torque and the iron and windage drag
    assert np.allclose(
        op.ac_power_W, op.torque_Nm * op.speed_rad_s + op.losses_W, rtol=1e-9, atol=1e-6
    )
    assert np.allclose(op.bus_power_W, op.ac_power_W + op.vsi_loss_W, rtol=1e-12, atol=1e-9)
    assert np.allclose(op.bus_current_A * 600.0, op.bus_power_W)
    assert np.allclose(op.stator_current_A, np.hypot(op.direct_current_A, op.quadrature_current_A))
    assert np.allclose(op.modulation_index, op.phase_voltage_V / 600.0)


def test_maps_follow_the_exact_solve(motor):
    rng = np.random.default_rng(7)
    w = rng.uniform(0.05, 1.0, 300) * motor.max_speed_rad_s
    t = rng.uniform(-1.0, 1.0, 300) * motor.max_torque_Nm_at(w)
    op = motor.operating_point(t, w)
    assert np.allclose(motor.losses_W(t, w), op.losses_W, rtol=0.03, atol=10.0)
    tw, tpm = motor.temperatures_C(t, w)
    assert np.allclose(tw, op.winding_C, atol=0.5)
    assert np.allclose(tpm, op.magnet_C, atol=0.5)


# --------------------------------------------------------------------------- efficiency, temperatures


def test_efficiency_in_open_unit_interval_over_the_motoring_envelope(motor):
    w = np.linspace(0.01, 1.0, 30)[:, None] * motor.max_speed_rad_s
    t = np.linspace(0.02, 1.0, 25)[None, :] * motor.max_torque_Nm_at(w)
    eff = motor.efficiency(t, w)
    assert np.all(eff > 0.0) and np.all(eff < 1.0)
    assert eff.max() > 0.95  # a PMSM of this size peaks in the high 90s (Fig. 29)


def test_efficiency_in_open_unit_interval_generating_at_moderate_torque(motor):
    w = np.linspace(0.2, 1.0, 20)[:, None] * motor.max_speed_rad_s
    t = -np.linspace(0.2, 1.0, 17)[None, :] * motor.max_generating_torque_Nm_at(w)
    eff = motor.efficiency(t, w)
    assert np.all(eff > 0.0) and np.all(eff < 1.0)


def test_efficiency_zero_without_mechanical_power(motor):
    assert float(motor.efficiency(0.0, 300.0)) == 0.0
    assert float(motor.efficiency(200.0, 0.0)) == 0.0


def test_generating_returns_power_to_the_bus(motor):
    w = np.linspace(0.2, 1.0, 15) * motor.max_speed_rad_s
    p = motor.bus_power_W(-0.5 * motor.max_generating_torque_Nm_at(w), w)
    assert np.all(p < 0.0)
    # and returns less than the mechanical input
    assert np.all(-p < 0.5 * motor.max_generating_torque_Nm_at(w) * w)


def test_winding_temperature_rises_with_torque(motor):
    for w in (0.5 * motor.base_speed_rad_s, motor.base_speed_rad_s, 2.0 * motor.base_speed_rad_s):
        k = np.linspace(0.0, 1.0, 9)
        tw, _ = motor.temperatures_C(k * motor.max_torque_Nm_at(w), w)
        assert np.all(np.diff(tw) > 0.0)
        op = motor.operating_point(k * motor.max_torque_Nm_at(w), w)
        assert np.all(np.diff(op.winding_C) > 0.0)


def test_magnets_warm_with_speed(motor):
    w = np.linspace(0.1, 1.0, 8) * motor.max_speed_rad_s
    _, tpm = motor.temperatures_C(0.5 * motor.max_torque_Nm_at(w), w)
    assert np.all(np.diff(tpm) > 0.0)


def test_standstill_without_torque_stays_at_ambient(motor):
    op = motor.operating_point(0.0, 0.0)
    temps = [op.winding_C, op.stator_C, op.magnet_C, op.rotor_C, op.shaft_C]
    assert np.allclose(temps, AMBIENT_C)
    assert float(op.losses_W) == 0.0 and float(op.bus_power_W) == 0.0


def test_temperatures_never_below_ambient(motor):
    t, w = _envelope_grid(motor)
    op = motor.operating_point(t, w)
    for a in (op.winding_C, op.stator_C, op.magnet_C, op.rotor_C, op.shaft_C):
        assert np.all(a >= AMBIENT_C - 1e-9)


def test_stall_torque_heats_only_through_copper(motor):
    op = motor.operating_point(motor.max_torque_Nm, 0.0)
    assert float(op.stator_iron_loss_W) == 0.0 and float(op.windage_friction_loss_W) == 0.0
    assert float(op.copper_loss_W) > 0.0
    assert float(op.em_torque_Nm) == pytest.approx(motor.max_torque_Nm)


# --------------------------------------------------------------------------- runtime API


def test_summary_keys_and_types(motor):
    s = motor.summary()
    assert list(s) == [
        "max_torque_Nm",
        "base_speed_rpm",
        "max_power_kW",
        "turns_per_coil",
        "n_coils",
        "mass_kg",
        "rated_bus_power_kW",
        "rated_bus_current_A",
        "rated_phase_voltage_V",
        "rated_modulation_index",
        "bus_turns_per_coil",
    ]
    assert isinstance(s["turns_per_coil"], int) and isinstance(s["n_coils"], int)
    assert isinstance(s["bus_turns_per_coil"], int)
    assert s["rated_bus_current_A"] == pytest.approx(s["rated_bus_power_kW"] * 1e3 / 600.0)


def test_attributes(motor):
    assert motor.design == ETMDesign()
    assert motor.turns_per_coil == 23 and motor.n_coils == 24
    assert motor.mass_kg == pytest.approx(ETMDesign().mass_kg)
    assert motor.bus_voltage_V == 600.0
    assert motor.max_speed_rad_s == pytest.approx(7500 * RPM_TO_RAD_S)


def test_build_is_cached():
    assert ETMDesign().build() is ETMDesign().build()
    assert ETMDesign().build(bus_voltage_V=570.0) is not ETMDesign().build()


def test_bus_voltage_changes_current_not_power():
    a = ETMDesign().build(bus_voltage_V=600.0)
    b = ETMDesign().build(bus_voltage_V=400.0)
    assert b.rated_bus_power_W == pytest.approx(a.rated_bus_power_W)
    assert b.rated_bus_current_A == pytest.approx(a.rated_bus_current_A * 1.5)


def test_scalars_and_broadcasting(motor):
    assert np.ndim(motor.losses_W(100.0, 200.0)) == 0
    out = motor.bus_power_W(np.array([[50.0], [100.0]]), np.array([100.0, 200.0, 300.0]))
    assert out.shape == (2, 3)
    op = motor.operating_point(np.array([[50.0], [100.0]]), np.array([100.0, 200.0, 300.0]))
    assert op.winding_C.shape == (2, 3)


@pytest.mark.parametrize(
    "call",
    [
        lambda m: m.losses_W(100.0, -1.0),
        lambda m: m.bus_power_W(math.nan, 100.0),
        lambda m: m.efficiency(100.0, math.inf),
        lambda m: m.operating_point(100.0, -5.0),
    ],
)
def test_bad_runtime_inputs_raise(motor, call):
    with pytest.raises(ValueError, match="etm"):
        call(motor)


def test_torque_beyond_the_envelope_reads_the_edge(motor):
    w = 2.0 * motor.base_speed_rad_s
    edge = motor.max_torque_Nm_at(w)
    assert float(motor.losses_W(2 * edge, w)) == pytest.approx(float(motor.losses_W(edge, w)))


def test_other_designs_build_and_stay_finite():
    for d in (
        ETMDesign(inner_rotor_radius_m=0.073, outer_stator_radius_m=0.183, wire_section_mm2=7.45),
        ETMDesign(inner_rotor_radius_m=0.034, outer_stator_radius_m=0.151, wire_section_mm2=16.7),
        ETMDesign(pole_pairs=8, outer_stator_radius_m=0.2, wire_section_mm2=4.0),
    ):
        m = d.build()
        t, w = _envelope_grid(m, 15, 11)
        for arr in (m.losses_W(t, w), *m.temperatures_C(t, w), m.efficiency(t, w)):
            assert np.all(np.isfinite(arr))
        assert m.max_torque_Nm > 0.0


def test_module_has_no_gym_or_mujoco_import():
    src = open(etm.__file__, encoding="utf-8").read()
    assert "gymnasium" not in src and "mujoco" not in src
