"""Property-based tests (hypothesis) over random valid and invalid vehicle designs (SPEC §9).

* A random point of the design space (every parameter of ``DesignSpace("all")`` inside its
  documented range) builds maps without NaN, drives a short cycle with finite
  observations, rewards and info, closes the energy audit within 0.2 % and books no
  negative loss.
* A value outside a parameter's validity domain (below or above its range, at an open
  bound, NaN, ±inf, a fraction for a whole number, a wrong type) raises ``ValueError``
  whose message names the parameter. The domain of each parameter is the one its own
  validation states (probed with NaN), so every numeric field of every component is
  covered, not a hand-kept list.

Examples are few where each builds engine and motor maps (~0.3 s) and runs a cycle, many
where only the design's validation runs. ``derandomize=True`` makes every run draw the
same examples, so CI is reproducible.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re

import numpy as np
import pytest
from hypothesis import given, reject, settings
from hypothesis import strategies as st

from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.design.space import PARAMETERS, DesignSpace
from hev_gym.envs.cycle import HEVCycleEnv
from hev_gym.sim.powertrain import LOSS_NAMES

BASE = load_vehicle("thesis_neutral")
SPACE = DesignSpace("all")
T_S = np.arange(0.0, 61.0)
V_M_S = np.interp(T_S, [0, 3, 15, 30, 42, 52, 60], [0, 0, 14, 14, 25, 0, 0])
"""A 60 s cycle: launch, 50 km/h, 90 km/h, a hard stop (regeneration and friction brakes)."""
AUDIT_TOLERANCE = 2e-3
"""SPEC §9: the episode's energy audit closes within 0.2 %."""
NON_NEGATIVE_LOSSES = (*(f"loss_{k}_J" for k in LOSS_NAMES), "loss_friction_brakes_J", "loss_rolling_J",
                       "loss_drag_J")
"""Every dissipation of the audit. ``loss_driveline_coupling_J`` is not one: it is the
kinetic energy the coupled driveline inertia gave back or took, of either sign."""
FEW = settings(max_examples=8, deadline=None, derandomize=True)
MANY = settings(max_examples=300, deadline=None, derandomize=True)


def finite_numbers(tree, where="info"):
    """Yield (path, value) for every number in a nested dict/array that is not finite."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from finite_numbers(v, f"{where}[{k!r}]")
    elif isinstance(tree, (bool, np.bool_, str)) or tree is None:
        return
    elif isinstance(tree, (int, float, np.number, np.ndarray)):
        a = np.asarray(tree)
        if a.dtype.kind in "fc" and not np.all(np.isfinite(a)):
            yield where, tree


# --------------------------------------------------------------------------- valid designs


@FEW
@given(x01=st.lists(st.floats(0.0, 1.0), min_size=SPACE.dimension, max_size=SPACE.dimension))
def test_random_valid_designs_build_drive_and_close_the_audit(x01):
    try:
        design = SPACE.to_design(BASE, x01)
    except ValueError as e:
        # the one documented unbuildable combination of in-range values: the ETM's radii
        # (Rir + ePM + eag ≥ Ros); anything else is a bug
        assert "etm." in str(e), str(e)
        reject()
    vehicle = design.build()

    maps = vehicle.ice.maps
    for f in dataclasses.fields(maps):
        a = np.asarray(getattr(maps, f.name), dtype=float)
        if f.name == "bsfc_g_kWh":  # (83) is undefined (NaN) where the brake power is not positive
            power = maps.torque_Nm * maps.speed_rad_s[None, :]
            assert np.all(np.isfinite(a[power > 0.0])) and np.all(a[power > 0.0] > 0.0)
        else:
            assert np.all(np.isfinite(a)), f"engine map {f.name} has NaN/inf"
    assert np.all(maps.fuel_rate_kg_s >= 0.0)
    for name, table in vehicle.etm.map_tables().items():
        assert np.all(np.isfinite(table)), f"motor table {name} has NaN/inf"
    assert np.all(vehicle.etm.map_tables()["total_loss_W"] >= 0.0)
    budget = dataclasses.asdict(vehicle.mass_budget)
    assert all(math.isfinite(float(m)) and float(m) >= 0.0 for m in budget.values()), budget
    assert math.isfinite(vehicle.mass_kg) and vehicle.mass_kg > design.chassis.mass_kg

    env = HEVCycleEnv(vehicle=design, cycle=(T_S, V_M_S), control="split", soc_init=design.battery.soc_init)
    obs, info = env.reset(seed=0)
    assert np.all(np.isfinite(obs)) and not list(finite_numbers(info))
    while True:
        obs, reward, terminated, truncated, info = env.step([env.aecms_split()])
        assert np.all(np.isfinite(obs)), dict(zip(env.obs_names, obs.tolist(), strict=True))
        assert math.isfinite(reward)
        bad = list(finite_numbers(info))
        assert not bad, bad
        if terminated or truncated:
            break
    assert info["failure"] is None
    audit = info["energy_audit"]
    assert abs(audit["relative_error"]) < AUDIT_TOLERANCE, audit
    for k in NON_NEGATIVE_LOSSES:
        assert audit[k] >= 0.0, (k, audit[k])
    assert audit["fuel_J"] >= 0.0 and info["fuel_g"] >= 0.0


def test_every_documented_range_lies_inside_its_validity_domain():
    # the optimiser's ranges (space.py) never ask a component for a value it refuses
    for p in PARAMETERS.values():
        if p.name not in VehicleDesign.parameter_names():
            continue  # gear ratio parts: composed into gearbox.ratios by the conditioner
        low, high, low_open, high_open = validity_domain(p.name)
        assert (low is None or p.low > low or (p.low == low and not low_open)), p
        assert (high is None or p.high < high or (p.high == high and not high_open)), p


# --------------------------------------------------------------------------- invalid designs

_ALLOWED = re.compile(r"allowed range is ([\[(])(\S+), (\S+?)([\])])")


def _numeric_fields(kind):
    return sorted(n for n in VehicleDesign.parameter_names()
                  if isinstance(BASE.get(n), kind) and not isinstance(BASE.get(n), bool))


FLOAT_FIELDS = _numeric_fields(float)
INT_FIELDS = _numeric_fields(int)


@functools.cache
def validity_domain(name: str) -> tuple[float | None, float | None, bool, bool]:
    """Return (low, high, low_open, high_open) of a parameter, from the error of a value far out.

    NaN for a float parameter, -10⁹ for a whole number: each error states the allowed range.
    """
    probe = -(10**9) if name in INT_FIELDS else math.nan
    with pytest.raises(ValueError) as e:
        load_vehicle(BASE, **{name: probe})
    m = _ALLOWED.search(str(e.value))
    assert m and name in str(e.value), f"{name}={probe}: {e.value}"
    lo, hi = float(m.group(2)), float(m.group(3))
    return (None if lo == -math.inf else lo, None if hi == math.inf else hi,
            m.group(1) == "(", m.group(4) == ")")


@st.composite
def out_of_domain(draw):
    """Return (name, value): a float parameter and a value outside its validity domain."""
    name = draw(st.sampled_from(FLOAT_FIELDS))
    low, high, low_open, high_open = validity_domain(name)
    options = [st.sampled_from([math.nan, math.inf, -math.inf])]
    if low is not None:
        options.append(st.floats(max_value=low, exclude_max=not low_open, allow_nan=False))
    if high is not None:
        options.append(st.floats(min_value=high, exclude_min=not high_open, allow_nan=False))
    return name, draw(st.one_of(options))


@MANY
@given(case=out_of_domain())
def test_a_value_outside_a_float_parameters_domain_raises_naming_it(case):
    name, value = case
    with pytest.raises(ValueError, match=re.escape(name)) as e:
        load_vehicle(BASE, **{name: value})
    assert "allowed range is" in str(e.value)


@st.composite
def bad_whole_number(draw):
    """Return (name, value): a whole-number parameter and a value it must refuse."""
    name = draw(st.sampled_from(INT_FIELDS))
    low, high, _, _ = validity_domain(name)
    value = draw(st.one_of(
        st.floats().filter(lambda v: not float(v).is_integer()),  # NaN, ±inf and fractions
        st.integers(max_value=int(low) - 1),
        st.integers(min_value=int(high) + 1),
        st.sampled_from(["4", None, [4], True]),
    ))
    return name, value


@MANY
@given(case=bad_whole_number())
def test_a_bad_whole_number_parameter_raises_naming_it(case):
    name, value = case
    with pytest.raises(ValueError, match=re.escape(name)):
        load_vehicle(BASE, **{name: value})


@MANY
@given(ratios=st.lists(st.floats(-10.0, 10.0), min_size=0, max_size=8))
def test_gear_ratios_that_do_not_strictly_decrease_or_are_not_six_raise_naming_them(ratios):
    if len(ratios) == 6 and min(ratios) > 0 and np.all(np.diff(ratios) < 0):
        reject()  # six positive decreasing ratios: perhaps a valid gearbox
    with pytest.raises(ValueError, match=re.escape("gearbox.ratios")):
        load_vehicle(BASE, **{"gearbox.ratios": ratios})


@MANY
@given(name=st.sampled_from(FLOAT_FIELDS),
       value=st.one_of(st.text(max_size=5), st.none(), st.booleans(), st.lists(st.floats(), max_size=2)))
def test_a_value_that_is_not_a_number_raises_naming_the_parameter(name, value):
    with pytest.raises(ValueError, match=re.escape(name)):
        load_vehicle(BASE, **{name: value})
