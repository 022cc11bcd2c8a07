"""DesignSpace: the thesis's parameters, (114) normalisation, the data conditioner, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components.vehicle import BUNDLED_VEHICLES, VehicleDesign, load_vehicle
from hev_gym.design.space import (
    MIN_TOP_GEAR_RATIO,
    PARAMETERS,
    PRESETS,
    RATIO_GROUP,
    RATIO_NAMES,
    DesignParameter,
    DesignSpace,
    compose_ratios,
    parameter_table,
)

SPEC_NAMES = [  # SPEC §2.12, the canonical names of the thesis's optimisation parameters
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


@pytest.fixture(scope="module")
def neutral():
    return load_vehicle("thesis_neutral")


def test_thesis125_is_the_six_parameters_of_125():
    space = DesignSpace("thesis125")
    assert space.names == (
        "ice.displacement_cc", "gearbox.min_shift_rpm", "gearbox.max_shift_rpm",
        "etm.outer_stator_radius_m", "etm.inner_rotor_radius_m", "etm.wire_section_mm2",
    )
    assert space.dimension == 6 == len(space)


def test_every_spec_name_is_in_the_space():
    space = DesignSpace("all")
    for name in SPEC_NAMES:
        if name == RATIO_GROUP:
            assert set(RATIO_NAMES) <= set(space.names)
        else:
            assert name in space.names, name
    assert DesignSpace(RATIO_GROUP).names == RATIO_NAMES


def test_parameters_are_vehicle_names_with_units_symbols_and_sources():
    vehicle_names = set(VehicleDesign.parameter_names())
    for name, p in PARAMETERS.items():
        assert p.name == name
        assert name in vehicle_names or name in RATIO_NAMES
        assert p.low < p.high and p.thesis_symbol and p.note, name
    assert PARAMETERS["etm.pole_pairs"].integer
    assert PARAMETERS["ice.displacement_cc"].low == 500.0  # Part III §4.1: the eco optimum's limit
    table = parameter_table()
    assert all(n in table for n in PARAMETERS) and "thesis125" in table


@pytest.mark.parametrize("vehicle", BUNDLED_VEHICLES)
def test_every_range_end_builds_on_every_bundled_vehicle(vehicle):
    DesignSpace("all").check_ranges(load_vehicle(vehicle))


def test_normalisation_is_114_and_round_trips():
    space = DesignSpace("all")
    rng = np.random.default_rng(1)
    x = rng.random((50, space.dimension))
    p = space.denormalise(x)
    np.testing.assert_allclose(space.normalise(p), x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p, space.low + x * (space.high - space.low), rtol=1e-15)
    d = PARAMETERS["ice.displacement_cc"]
    one = DesignSpace(["ice.displacement_cc"])
    assert one.normalise([2000.0])[0] == pytest.approx((2000.0 - d.low) / (d.high - d.low))  # (114)
    assert one.normalise({"ice.displacement_cc": 2000.0})[0] == one.normalise([2000.0])[0]


def test_normalisation_clips_to_the_unit_interval():
    one = DesignSpace(["ice.displacement_cc"])
    assert one.normalise([100.0])[0] == 0.0 and one.normalise([9000.0])[0] == 1.0
    assert one.denormalise([-0.5])[0] == 500.0 and one.denormalise([1.5])[0] == 5000.0


def test_bad_points_raise():
    space = DesignSpace("thesis125")
    with pytest.raises(ValueError, match="length 6"):
        space.denormalise([0.5, 0.5])
    with pytest.raises(ValueError, match="NaN"):
        space.denormalise([math.nan] * 6)
    with pytest.raises(ValueError, match="missing"):
        space.normalise({"ice.displacement_cc": 1000.0})


def test_conditioner_rounds_integers_half_up(neutral):
    space = DesignSpace(["etm.pole_pairs", "etm.wire_section_mm2"])  # p in [2, 8]
    ov = space.overrides([0.5 / 6.0, 0.3], neutral)  # p = 2.5 -> 3
    assert ov["etm.pole_pairs"] == 3 and isinstance(ov["etm.pole_pairs"], int)
    np.testing.assert_array_equal(space.condition(space.denormalise([[0.24, 0.0], [0.26, 1.0]]))[:, 0],
                                  [3.0, 4.0])
    design = space.to_design(neutral, [0.99, 0.3])
    assert design.etm.pole_pairs == 8 and isinstance(design.etm.pole_pairs, int)
    assert design.etm.wire_section_mm2 == pytest.approx(2.0 + 0.3 * 23.0)


def test_to_design_is_conditioned(neutral):
    space = DesignSpace(["battery.total_cell_capacity_Ah"])
    design = space.to_design(neutral, [0.37])
    assert design == design.conditioned()
    bat = design.battery
    assert bat.total_cell_capacity_Ah == pytest.approx(bat.n_cells * bat.cell.capacity_Ah)  # whole cells


def test_gear_ratios_always_decrease(neutral):
    space = DesignSpace(RATIO_GROUP)
    assert space.to_design(neutral, space.normalise(space.values_of(neutral))).gearbox.ratios == pytest.approx(
        neutral.gearbox.ratios)
    for x in np.random.default_rng(2).random((200, 6)):
        r = np.array(space.overrides(x, neutral)["gearbox.ratios"])
        assert np.all(np.diff(r) < 0) and r[-1] >= MIN_TOP_GEAR_RATIO - 1e-12
    # the longest first-gear range with a short first gear: the steps are scaled, ig,6 at the floor
    r = space.overrides([0.0, 1, 1, 1, 1, 1], neutral)["gearbox.ratios"]
    assert r[0] == pytest.approx(PARAMETERS["gearbox.ratio_1"].low) and r[-1] == pytest.approx(MIN_TOP_GEAR_RATIO)
    assert space.to_design(neutral, [0.0, 1, 1, 1, 1, 1]).gearbox.ratios == pytest.approx(r)


def test_one_ratio_parameter_keeps_the_others(neutral):
    space = DesignSpace(["gearbox.ratio_step_6"])
    r = space.overrides([1.0], neutral)["gearbox.ratios"]
    assert r[:5] == pytest.approx(neutral.gearbox.ratios[:5]) and r[4] - r[5] == pytest.approx(0.4)
    with pytest.raises(ValueError, match="ranges must be > 0"):
        compose_ratios((3.0, 3.0, 2, 1.5, 1.0, 0.8), {})


def test_unknown_name_suggests_the_nearest():
    with pytest.raises(ValueError, match="did you mean 'ice.displacement_cc'"):
        DesignSpace("ice.displacment_cc")
    with pytest.raises(ValueError, match="did you mean 'thesis125'"):
        DesignSpace("thesis126")
    with pytest.raises(ValueError, match="did you mean 'etm.outer_stator_radius_m'"):
        DesignSpace(["etm.outer_stator_radius=0.1:0.2"])


def test_duplicates_and_empty_spaces_raise():
    with pytest.raises(ValueError, match="listed twice"):
        DesignSpace("thesis125,ice.displacement_cc")
    with pytest.raises(ValueError, match="at least one"):
        DesignSpace(" , ")


@pytest.mark.parametrize("item, match", [
    ("ice.displacement_cc=3000:1000", "LOW < HIGH"),
    ("ice.displacement_cc=1000", "LOW:HIGH"),
    ("ice.displacement_cc=a:b", "LOW:HIGH"),
    ("ice.displacement_cc=nan:1", "finite"),
    ("tire.road_friction", "no default range"),
    ("differential.mode=0:1", "not a number"),
])
def test_bad_ranges_raise(item, match):
    with pytest.raises(ValueError, match=match):
        DesignSpace([item])


def test_user_ranges_and_new_names(neutral):
    space = DesignSpace(["ice.displacement_cc=800:3000", "tire.road_friction=0.8:1.1"])
    assert space.parameters[0].low == 800.0 and space.parameters[1].high == 1.1
    assert space.to_design(neutral, [1.0, 0.0]).tire.road_friction == pytest.approx(0.8)


def test_a_range_end_outside_the_domain_is_a_bad_range(neutral):
    space = DesignSpace(["ice.displacement_cc=100:2000"])
    with pytest.raises(ValueError, match=r"ice.displacement_cc.*low end"):
        space.check_ranges(neutral)


@pytest.mark.parametrize("field, kwargs", [
    ("name", dict(name="")),
    ("name", dict(name="ice.cubic_capacity")),
    ("low", dict(low=math.nan)),
    ("high", dict(high=500.0)),
    ("high", dict(high=math.inf)),
    ("unit", dict(unit=3)),
    ("integer", dict(integer="yes")),
    ("thesis_symbol", dict(thesis_symbol=None)),
    ("note", dict(note=1.0)),
    ("low", dict(name="etm.pole_pairs", low=2.5, high=8.0, integer=True)),
    ("high", dict(name="etm.pole_pairs", low=2.0, high=7.5, integer=True)),
])
def test_design_parameter_rejects_every_bad_field(field, kwargs):
    args = dict(name="ice.displacement_cc", low=500.0, high=5000.0, unit="cc")
    args.update(kwargs)
    with pytest.raises(ValueError) as e:
        DesignParameter(**args)
    assert field in str(e.value) or (field == "name" and "design parameter name" in str(e.value))


def test_presets_only_name_known_parameters():
    for names in PRESETS.values():
        assert all(n in PARAMETERS for n in names)
