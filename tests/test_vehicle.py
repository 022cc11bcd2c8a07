"""VehicleDesign: TOML loading and its errors, dotted overrides, the data conditioner."""

from __future__ import annotations

import pytest

from hev_gym.components.vehicle import (
    BUNDLED_VEHICLES,
    VehicleDesign,
    design_from_toml,
    load_vehicle,
)

CANONICAL = [
    "driver.ka_per_s", "driver.kmax", "driver.ksecu", "driver.kturn_m", "driver.kv_per_s",
    "etm.pole_pairs", "etm.rotor_length_m", "etm.inner_rotor_radius_m", "etm.magnet_thickness_m",
    "etm.outer_stator_radius_m", "etm.wire_section_mm2", "battery.open_circuit_voltage_V",
    "battery.total_cell_capacity_Ah", "battery.soc_init", "chassis.mass_kg",
    "ice.displacement_cc", "ice.ignition_deg", "ice.intake_open_deg", "ice.intake_close_deg",
    "ice.exhaust_open_deg", "ice.exhaust_close_deg", "gearbox.min_shift_rpm", "gearbox.max_shift_rpm",
    "gearbox.ratios", "differential.ratio", "differential.lsd_transfer",
    "differential.vectoring_gain_per_mm", "brakes.front_disc_radius_m", "brakes.rear_to_front_radius",
    "aero.addon_lift_coefficient", "aero.lift_point_m", "psd.soc_ref", "psd.kp", "psd.adapt_period_s",
    "fuel_tank.capacity_L",
]


def test_canonical_names_exist():
    names = set(VehicleDesign.parameter_names())
    missing = [n for n in CANONICAL if n not in names]
    assert not missing, missing


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_bundled_vehicles_load_and_round_trip(name, tmp_path):
    d = load_vehicle(name)
    assert d.name == name
    p = d.save(tmp_path / f"{name}.toml")
    assert design_from_toml(p) == d


def test_thesis_values_reach_the_design():
    eco = load_vehicle("thesis_eco")
    assert eco.ice.displacement_cc == 500.0
    assert eco.gearbox.ratios == (3.5, 2.2, 1.7, 1.3, 1.05, 0.95)
    assert eco.differential.ratio == 3.2
    sport = load_vehicle("thesis_sport")
    assert sport.etm.inner_rotor_radius_m == pytest.approx(0.034)
    assert sport.driver.ksecu == pytest.approx(0.18)


def test_dotted_overrides_both_spellings():
    a = load_vehicle("thesis_neutral", **{"battery.soc_init": 0.7})
    b = load_vehicle("thesis_neutral", battery__soc_init=0.7)
    assert a == b
    assert a.battery.soc_init == 0.7
    assert a.get("battery.soc_init") == 0.7


def test_unknown_override_suggests_nearest():
    with pytest.raises(ValueError, match="did you mean 'etm.pole_pairs'"):
        load_vehicle("thesis_neutral", **{"etm.pole_pair": 4})


def test_bad_override_value_names_parameter():
    with pytest.raises(ValueError, match="battery.soc_init"):
        load_vehicle("thesis_neutral", **{"battery.soc_init": 1.5})


def test_unknown_vehicle_name():
    with pytest.raises(ValueError, match="thesis_eco"):
        load_vehicle("thesis_ecoo")


def test_unknown_toml_key_suggests_nearest(tmp_path):
    p = tmp_path / "v.toml"
    p.write_text("[ice]\ndisplacment_cc = 1600\n")
    with pytest.raises(ValueError, match=r"v\.toml.*did you mean 'ice.displacement_cc'"):
        design_from_toml(p)


def test_broken_toml_names_file_and_line(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[ice]\ndisplacement_cc = 1600\nignition_deg = = -11\n")
    with pytest.raises(ValueError, match=r"broken\.toml.*line 3"):
        design_from_toml(p)


def test_wrong_type_in_toml(tmp_path):
    p = tmp_path / "t.toml"
    p.write_text('[etm]\npole_pairs = "four"\n')
    with pytest.raises(ValueError, match="etm.pole_pairs"):
        design_from_toml(p)


def test_missing_file():
    with pytest.raises(ValueError, match="not found"):
        load_vehicle("does/not/exist.toml")


def test_battery_voltage_outside_duty_range():
    # (70): ξ = 1 − Ubat/Ubus must stay in [0.2, 0.7]; 100 V on a 600 V bus needs ξ = 0.83
    with pytest.raises(ValueError, match="battery.open_circuit_voltage_V"):
        load_vehicle("thesis_neutral", **{"battery.open_circuit_voltage_V": 100.0})


def test_conditioner_snaps_battery_to_whole_cells():
    d = load_vehicle("thesis_eco").conditioned()
    b = d.battery
    assert b.total_cell_capacity_Ah == pytest.approx(b.n_cells * b.cell.capacity_Ah)
    assert d.conditioned() == d  # idempotent


def test_conditioner_rounds_pole_pairs():
    d = load_vehicle("thesis_neutral").conditioned()
    assert isinstance(d.etm.pole_pairs, int)
