"""The T4 motor's winding temperature against the thesis's T6 (with T5's losses).

T5/T6 (Cetm, ωsh → QCu [kW]; Tw, Tstator [°C]): 583.3 N·m, 2550 rpm → 0.757; 151.8, 38.7;
300.5 N·m, 4950 rpm → 0.401; 104.3, 50.5; 198.3 N·m, 7500 rpm → 0.272; 93.6, 64.7.

The winding node (143) balances QCu against the winding-to-stator path Zws (159) and the
end-winding path Zwa (160). The thesis's T6 follows from it, at all three speeds, only with
the thesis's own number for Zws: the printed (159) taken as K/W per slot and summed over the
S slots in series (0.242 K/W for T4). The product reads (159) as the equivalent insulation
layer with the slots in parallel (9.3e-4 K/W), because the thesis's number is an insulation
layer four times thicker than the slot is deep; its winding then runs within a few kelvin of
the stator (see docs/deviations/etm.md). Both readings are checked here, each at its own
tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.etm import (
    ETMDesign,
    _constants,  # the resistances the runtime network uses
    network_temperatures_C,
    winding_to_stator_resistance_K_W,
)
from hev_gym.core.constants import AMBIENT_C, RPM_TO_RAD_S
from hev_gym.sim.config import WINDING_LIMIT_C

T6_RPM = np.array([2550.0, 4950.0, 7500.0])
T6_TORQUE_NM = np.array([583.3, 300.5, 198.3])
T5_COPPER_W = np.array([757.0, 401.0, 272.0])
T5_STATOR_IRON_W = np.array([1082.0, 2692.0, 4495.0])
T5_ROTOR_IRON_W = np.array([386.0, 959.0, 1602.0])
T6_WINDING_C = np.array([151.8, 104.3, 93.6])
T6_STATOR_C = np.array([38.7, 50.5, 64.7])

WINDING_NODE_REL = 0.02
"""(143) with T5's QCu and T6's Tstator: 152.6 / 104.7 / 93.7 °C against T6's Tw (+0.5 %,
+0.4 %, +0.1 %); ±2 % is about ±2.5 K of a 125 K rise, beyond T6's rounding (0.05 K)."""

FULL_MODEL_REL = 0.10
"""SPEC §7's ±10 %: the whole solve (losses (148)-(152), (130), network) at 2550 rpm."""


@pytest.fixture(scope="module")
def design():
    return ETMDesign()  # the T4 motor


def _winding_node_C(design, slot_reading: str) -> np.ndarray:
    """Return Tw of (143) at T5's copper loss and T6's stator temperature."""
    c = _constants(design, slot_reading)
    return (T5_COPPER_W + c.g_ws * T6_STATOR_C + c.g_wa * AMBIENT_C) / (c.g_ws + c.g_wa)


def test_t6_zws_implied_by_the_thesis_is_its_printed_number_over_slots_in_series(design):
    # (143) solved for Zws with T5's QCu and T6's Tw, Tstator: 0.239 / 0.239 / 0.240 K/W
    c = _constants(design)
    through_zws = T5_COPPER_W - c.g_wa * (T6_WINDING_C - AMBIENT_C)
    implied = (T6_WINDING_C - T6_STATOR_C) / through_zws
    thesis = winding_to_stator_resistance_K_W(design, "thesis")
    assert implied == pytest.approx(np.full(3, thesis), rel=0.02)
    # the product's reading is 259x smaller
    assert winding_to_stator_resistance_K_W(design) == pytest.approx(thesis / 259.0, rel=0.01)


def test_t6_winding_temperature_from_the_winding_node_thesis_reading(design):
    tw = _winding_node_C(design, "thesis")
    assert tw == pytest.approx(T6_WINDING_C, rel=WINDING_NODE_REL)


def test_t6_winding_temperature_from_the_winding_node_model_reading(design):
    # the product's Zws puts the winding within 1 K of T6's stator (T6: 113 / 54 / 29 K above)
    tw = _winding_node_C(design, "model")
    assert np.all(tw - T6_STATOR_C < 1.0)
    assert np.all(tw > T6_STATOR_C)


def test_t6_winding_temperature_full_model_thesis_reading(design):
    # the whole solve with the thesis's Zws at T6's 2550 rpm point: 141.6 °C (T6 151.8, -6.7 %),
    # QCu 0.64 kW (T5 0.757: Is 59 A at 5 A/mm², the thesis's Is is about 63.5 A).
    # At 4950 rpm the model's flux weakening needs a third of T5's copper loss (0.13 against
    # 0.401 kW), so Tw is 79 °C there (T6 104.3); 7500 rpm gives 96 °C (T6 93.6).
    motor = design.build(max_shaft_speed_rad_s=7500 * RPM_TO_RAD_S, bus_voltage_V=600.0, slot_reading="thesis")
    w = T6_RPM[0] * RPM_TO_RAD_S
    op = motor.operating_point(T6_TORQUE_NM[0], w)
    assert float(op.winding_C) == pytest.approx(T6_WINDING_C[0], rel=FULL_MODEL_REL)


def test_t6_winding_temperature_product_model(design):
    # the product's motor at T6's points: the winding follows the stator (51 / 76 / 109 °C),
    # its copper loss rises with Tw by (130), and no point of the envelope nears the winding
    # limit of the etm_overtemp failure
    motor = design.build(max_shaft_speed_rad_s=7500 * RPM_TO_RAD_S, bus_voltage_V=600.0)
    w = T6_RPM * RPM_TO_RAD_S
    op = motor.operating_point(np.minimum(T6_TORQUE_NM, motor.max_torque_Nm_at(w)), w)
    tw, ts = np.asarray(op.winding_C), np.asarray(op.stator_C)
    assert np.all(np.abs(tw - ts) < 2.0)
    # the winding node with these losses: Tw - Tstator = Zws·(QCu - (Tw - Tc)/Zwa), to 0.1 K
    c = _constants(design)
    rise = (np.asarray(op.copper_loss_W) - c.g_wa * (tw - AMBIENT_C)) / c.g_ws
    assert tw - ts == pytest.approx(rise, abs=0.1)
    # with T5's losses imposed, the product's network also keeps the winding by the stator
    imposed = network_temperatures_C(design, T5_COPPER_W, T5_STATOR_IRON_W, T5_ROTOR_IRON_W, w)
    assert np.all(np.abs(imposed[0] - imposed[1]) < 2.0)
    grid = np.linspace(0.0, motor.max_speed_rad_s, 40)
    winding, _ = motor.temperatures_C(motor.max_torque_Nm_at(grid), grid)
    assert np.max(winding) < 0.5 * WINDING_LIMIT_C


def test_slot_reading_is_checked(design):
    with pytest.raises(ValueError, match="slot_reading"):
        design.build(slot_reading="series")
    with pytest.raises(ValueError, match="slot_reading"):
        winding_to_stator_resistance_K_W(design, "parallel")
