"""Mass budgets of the three optimised vehicles against the thesis's mass splits.

Fig. 84 (eco, T16), Fig. 91 (neutral, T20), Fig. 98 (sport, T24). The ICE (84), battery
(68), fuel (85)/(86) and differential (§14.3) masses are closed-form and must match to
rounding; the ETM (58) and gearbox (89) masses come from our motor geometry and engine
torque and must match within ±10 % (SPEC §7).
"""

from __future__ import annotations

import pytest

from hev_gym.components.vehicle import load_vehicle

THESIS = {
    # name: (ice, battery, fuel, differential, gearbox, etm) [kg]
    "thesis_eco": (94.650, 557.760, 30.200, 35.0, 29.109, 304.409),
    "thesis_neutral": (126.163, 470.444, 30.200, 35.0, 34.871, 254.200),
    "thesis_sport": (162.430, 320.712, 30.200, 35.0, 40.899, 225.335),
}


@pytest.mark.parametrize("name", sorted(THESIS))
def test_closed_form_masses(name):
    m = load_vehicle(name).build().mass_budget
    ice, bat, fuel, diff, _, _ = THESIS[name]
    assert m.ice == pytest.approx(ice, abs=0.02)
    assert m.battery == pytest.approx(bat, abs=0.01)
    assert m.fuel == pytest.approx(fuel, abs=0.01)
    assert m.differential == diff


@pytest.mark.parametrize("name", sorted(THESIS))
def test_model_masses_within_ten_percent(name):
    m = load_vehicle(name).build().mass_budget
    *_, gearbox, etm = THESIS[name]
    assert m.gearbox == pytest.approx(gearbox, rel=0.10)
    assert m.etm == pytest.approx(etm, rel=0.10)


@pytest.mark.parametrize("name", sorted(THESIS))
def test_total_mass_is_sum_and_plausible(name):
    m = load_vehicle(name).build().mass_budget
    parts = m.as_dict()
    total = parts.pop("total")
    assert total == pytest.approx(sum(parts.values()))
    assert 1500.0 < total < 2600.0
