"""The T4 motor against the thesis: T4 (specifications), T5 (losses), T6 (temperatures).

T4: p 4, lr 0.4 m, Rir 0.06 m, ePM 0.03 m, Ros 0.16 m, SCu 12 mm², Ubus 600 V, ωsh,Max 7500 rpm
→ nc = 23 turns, 24 coils, Cetm,max 595 N·m, ωb 2500 rpm, Petm,rated 156 kW, Pbus,rated
163 kW, Ibus,rated 272 A (SPEC §7: ±10 %, ±500 rpm).

The torque, power and bus targets are met within −5 % (569 N·m, 149 kW, 159.5 kW, 266 A)
with the thesis's amplitude reading of (35)–(45): a strict RMS reading gives 400 N·m
(−33 %), and the thesis's numbers sit a near-constant √2 above it for all three geometries
it reports (``THESIS_AMPLITUDE_FACTOR``; see ``docs/deviations/etm.md``), which the
design-scaling test below checks. T5/T6 are compared in that note; only their robust
features are asserted here.
"""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.etm import ETMDesign
from hev_gym.components.power_electronics import PowerElectronicsDesign
from hev_gym.core.constants import RPM_TO_RAD_S


@pytest.fixture(scope="module")
def t4():
    return ETMDesign().build(max_shaft_speed_rad_s=7500 * RPM_TO_RAD_S, bus_voltage_V=600.0)


def test_t4_turns_per_coil_is_23(t4):
    assert t4.turns_per_coil == 23  # T4 text: "each of the S/2 = 24 coils ... nc = 23 turns"


def test_t4_has_24_coils(t4):
    assert t4.n_coils == 24


def test_t4_base_speed_2500_rpm(t4):
    assert t4.summary()["base_speed_rpm"] == pytest.approx(2500.0, abs=500.0)


def test_t4_max_torque_595_Nm(t4):
    assert t4.max_torque_Nm == pytest.approx(595.0, rel=0.10)


def test_t4_rated_mechanical_power_156_kW(t4):
    assert t4.max_power_W == pytest.approx(156e3, rel=0.10)


def test_t4_rated_bus_power_163_kW(t4):
    assert t4.rated_bus_power_W == pytest.approx(163e3, rel=0.10)


def test_t4_rated_bus_current_272_A(t4):
    assert t4.rated_bus_current_A == pytest.approx(272.0, rel=0.10)


def test_t4_bus_to_shaft_power_ratio(t4):
    # T4: Pbus,rated/Petm,rated = 163/156 = 1.045 (the VSI and the motor losses)
    assert t4.rated_bus_power_W / t4.max_power_W == pytest.approx(163.0 / 156.0, rel=0.05)
    assert t4.rated_bus_current_A == pytest.approx(t4.rated_bus_power_W / 600.0)


def test_torque_scales_between_thesis_designs_like_the_thesis(t4):
    # T15/T16 (eco: Rir 73 mm, Ros 183 mm, SCu 7.45 mm², 857.2 N·m) and T23/T24 (sport:
    # Rir 34 mm, Ros 151 mm, SCu 16.7 mm², 416.2 N·m) against T4's 595 N·m
    eco = ETMDesign(
        inner_rotor_radius_m=0.073, outer_stator_radius_m=0.183, wire_section_mm2=7.45
    )
    sport = ETMDesign(
        inner_rotor_radius_m=0.034, outer_stator_radius_m=0.151, wire_section_mm2=16.7
    )
    assert eco.build().max_torque_Nm / t4.max_torque_Nm == pytest.approx(857.2 / 595.0, rel=0.10)
    assert sport.build().max_torque_Nm / t4.max_torque_Nm == pytest.approx(416.2 / 595.0, rel=0.10)


def test_t5_iron_losses_grow_with_speed_like_the_thesis(t4):
    # T5: QS,Fe 1.082 / 2.692 / 4.495 kW and QR,Fe 0.386 / 0.959 / 1.602 kW at 2550 / 4950 /
    # 7500 rpm on the envelope: (149) with BPM(TPM)
    w = np.array([2550.0, 4950.0, 7500.0]) * RPM_TO_RAD_S
    op = t4.operating_point(t4.max_torque_Nm_at(w), w)
    assert op.stator_iron_loss_W / op.stator_iron_loss_W[0] == pytest.approx(
        np.array([1.082, 2.692, 4.495]) / 1.082, rel=0.10
    )
    assert op.rotor_iron_loss_W / op.rotor_iron_loss_W[0] == pytest.approx(
        np.array([0.386, 0.959, 1.602]) / 0.386, rel=0.10
    )
    assert op.stator_iron_loss_W == pytest.approx(np.array([1.082, 2.692, 4.495]) * 1e3, rel=0.30)
    assert op.rotor_iron_loss_W == pytest.approx(np.array([0.386, 0.959, 1.602]) * 1e3, rel=0.30)


def test_t6_magnet_temperature_profile(t4):
    # T6: TPM 79.6 / 126.4 / 168.3 °C, the rotor and shaft just below the magnets
    w = np.array([2550.0, 4950.0, 7500.0]) * RPM_TO_RAD_S
    op = t4.operating_point(t4.max_torque_Nm_at(w), w)
    assert np.all(np.diff(op.magnet_C) > 0.0)
    assert op.magnet_C == pytest.approx(np.array([79.6, 126.4, 168.3]), rel=0.25)
    assert np.all(op.rotor_C <= op.magnet_C) and np.all(op.shaft_C <= op.rotor_C)


# --------------------------------------------------------------------------- the bus (VSI, (57))
# The thesis's one-coil winding needs 2.2 kV RMS per phase at the rated point (m̂ = 3.67 on
# 600 V); linear modulation (§10.1) allows m̂ ≤ √3/(2√2), 367 V. The same copper wound as fewer
# turns of a larger section gives the same machine at a lower voltage, so the T4 targets above
# stand and the bus limit fixes only the turn count (docs/deviations/etm.md).


def test_t4_thesis_winding_exceeds_the_bus(t4):
    assert t4.rated_modulation_index == pytest.approx(2201.0 / 600.0, rel=0.05)
    assert t4.voltage_limit_V > t4.bus_phase_voltage_limit_V
    assert t4.bus_phase_voltage_limit_V == pytest.approx(600.0 * PowerElectronicsDesign().max_modulation)


def test_t4_rewound_for_the_bus_is_the_same_machine(t4):
    n = t4.bus_turns_per_coil
    assert n == 3  # 2201 V × 3/23 = 287 V ≤ 367 V < 2201 V × 4/23 = 383 V
    bus = t4.design.rewound(n).build(max_shaft_speed_rad_s=7500 * RPM_TO_RAD_S, bus_voltage_V=600.0)
    assert bus.turns_per_coil == n
    assert bus.design.wire_section_mm2 == pytest.approx(23 * 12.0 / n)
    assert bus.voltage_limit_V <= bus.bus_phase_voltage_limit_V
    assert bus.voltage_limit_V == pytest.approx(t4.voltage_limit_V * n / 23, rel=1e-9)
    # every T4 target, and the maps, unchanged to solver precision
    for key in ("max_torque_Nm", "max_power_W", "rated_bus_power_W", "rated_bus_current_A", "mass_kg"):
        assert getattr(bus, key) == pytest.approx(getattr(t4, key), rel=1e-9), key
    w = np.linspace(0.05, 1.0, 12) * t4.max_speed_rad_s
    for frac in (-1.0, 0.3, 1.0):
        tq = frac * t4.max_torque_Nm_at(w)
        assert bus.losses_W(tq, w) == pytest.approx(t4.losses_W(tq, w), rel=1e-6)
        assert bus.temperatures_C(tq, w)[0] == pytest.approx(t4.temperatures_C(tq, w)[0], rel=1e-6)
        op = bus.operating_point(tq, w)
        assert np.all(op.modulation_index <= bus.bus_phase_voltage_limit_V / 600.0 * (1 + 1e-9))


def test_rewound_keeps_the_copper():
    d = ETMDesign()
    with pytest.raises(ValueError, match="turns_per_coil"):
        d.rewound(24)
    for n in (1, 5, 11, 23):
        r = d.rewound(n)
        assert r.turns_per_coil == n
        assert r.copper_volume_m3 == pytest.approx(d.copper_volume_m3, rel=1e-12)
