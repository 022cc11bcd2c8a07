"""Tests of the aerodynamics (thesis §15, (96)-(99))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components.aero import AeroDesign
from hev_gym.core.constants import AIR_DENSITY_KG_M3

D = AeroDesign()
AE = D.build()
RHO = AIR_DENSITY_KG_M3

BAD_VALUES = [
    ("drag_coefficient", 0.0),
    ("drag_coefficient", -0.3),
    ("drag_coefficient", float("nan")),
    ("frontal_area_m2", 0.0),
    ("frontal_area_m2", 50.0),
    ("side_coefficient", -1.0),
    ("side_area_m2", -1.0),
    ("lift_coefficient", 5.0),
    ("plan_area_m2", -8.0),
    ("addon_lift_coefficient", -5.0),
    ("addon_lift_coefficient", float("inf")),
    ("addon_span_m", 0.0),
    ("addon_chord_m", 0.0),
    ("addon_height_m", -0.1),
    ("oswald_efficiency", 0.0),
    ("oswald_efficiency", 1.2),
    ("drag_compressibility", -0.1),
    ("lift_point_m", 5.0),
    ("air_density_kg_m3", 0.0),
    ("air_density_kg_m3", 3.0),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"aero.{field}"):
        AeroDesign(**{field: value})


def test_addon_geometry_and_induced_drag_99():
    assert D.addon_frontal_area_m2 == pytest.approx(1.40 * 0.15)
    assert D.addon_plan_area_m2 == pytest.approx(1.40 * 0.50)
    assert D.aspect_ratio == pytest.approx(2.8)
    assert D.induced_drag_coefficient == pytest.approx(2.0**2 / (math.pi * 0.8 * 2.8))
    with_cdrag = AeroDesign(drag_compressibility=0.01)
    assert with_cdrag.induced_drag_coefficient == pytest.approx(
        (0.01 + 1 / (math.pi * 0.8 * 2.8)) * 4.0
    )


def test_drag_96_plus_induced():
    v = 30.0
    expected = 0.5 * RHO * (0.30 * 2.16 + D.induced_drag_coefficient * 0.70) * v**2
    drag, side, lift, pitch = AE.forces(v, 0.0)
    assert drag == pytest.approx(expected)
    assert side == 0.0
    assert AE.drag_N(v) == pytest.approx(expected)
    assert AE.drag_N(2 * v) == pytest.approx(4 * expected)
    assert AE.drag_N(-v) == pytest.approx(-expected)  # resists reverse motion too


def test_lift_98_and_pitch_moment():
    v = 40.0
    body = 0.5 * RHO * 0.08 * 8.0 * v**2
    wing = 0.5 * RHO * -2.0 * 0.70 * v**2
    _, _, lift, pitch = AE.forces(v, 0.0)
    assert lift == pytest.approx(body + wing)
    assert lift < 0.0  # the T14 wing makes net downforce
    x_lift = -0.05
    assert pitch == pytest.approx(-x_lift * wing)  # -xL·Ladd about +y
    assert pitch < 0.0  # downforce behind the CM: nose up


def test_side_force_97_resists_lateral_motion():
    drag, side, _, _ = AE.forces(0.0, np.array([-5.0, 0.0, 5.0]))
    expected = 0.5 * RHO * 1.0 * 5.3 * 25.0
    np.testing.assert_allclose(side, [-expected, 0.0, expected])
    np.testing.assert_allclose(drag, 0.0)
    assert D.side_coefficient > 3 * D.drag_coefficient  # Cy >> Cx (§15.2)


def test_no_wing_no_induced_drag_no_pitch():
    flat = AeroDesign(addon_lift_coefficient=0.0).build()
    drag, _, lift, pitch = flat.forces(30.0, 0.0)
    assert drag == pytest.approx(0.5 * RHO * 0.30 * 2.16 * 900.0)
    assert lift == pytest.approx(0.5 * RHO * 0.08 * 8.0 * 900.0)
    assert pitch == 0.0


def test_power_is_dissipated():
    vx = np.linspace(-50.0, 50.0, 101)
    vy = np.linspace(-5.0, 5.0, 101)
    assert np.all(AE.drag_power_W(vx) >= 0.0)
    assert np.all(AE.power_W(vx, vy) >= 0.0)
    assert AE.drag_power_W(30.0) == pytest.approx(AE.drag_N(30.0) * 30.0)


def test_vectorised_shapes():
    out = AE.forces(np.ones((4, 3)), np.zeros(3))
    assert all(np.shape(x) == (4, 3) for x in out)
