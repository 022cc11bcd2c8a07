"""One vocabulary per part (code, TOML, info keys) and the unit-suffix convention of
docs/architecture.md."""

from __future__ import annotations

import dataclasses
import tomllib
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.components.vehicle import (
    BUNDLED_VEHICLES,
    RENAMED_PARAMETERS,
    bundled_vehicle_path,
    load_vehicle,
)
from tests.architecture.naming import problem, problems_in_tree

REPO = Path(__file__).resolve().parents[2]
PARTS = [f.name for f in dataclasses.fields(load_vehicle("thesis_neutral")) if f.name != "name"]


def test_no_name_breaks_the_unit_suffix_convention():
    bad = problems_in_tree(REPO / "hev_gym", REPO / "agents")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(("name", "ok"), [
    ("rim_tire_inertia_kgm2", True),
    ("rim_tire_inertia_kg_m2", False),  # kg/m² is not an inertia
    ("suspension_stiffness_front_N_m", True),  # N/m
    ("max_torque_N_m", False),  # N/m is not a torque
    ("max_torque_Nm", True),
    ("radial_damping_N_s_m", False),
    ("radial_damping_Ns_m", True),
    ("max_torque_rpm", True),  # the speed of the maximum torque
    ("loss_torque_split_J", True),  # an energy: "split" is the last word
    ("air_density_kg_m3", True),
])
def test_the_suffix_checker_tells_products_from_quotients(name, ok):
    assert (problem(name) is None) is ok


def test_each_part_has_one_name_in_design_vehicle_and_classes():
    design = load_vehicle("thesis_neutral")
    vehicle = design.build()
    built = [p for p in PARTS if hasattr(vehicle, p)]
    assert {"ice", "etm", "battery", "gearbox", "brakes"} <= set(built)
    for part in built:
        runtime, spec = type(getattr(vehicle, part)), type(getattr(design, part))
        assert spec.__name__ == runtime.__name__ + "Design", part
        assert runtime.__module__ == spec.__module__ == f"hev_gym.components.{part}"


def test_bundled_toml_and_info_use_the_part_names():
    for name in BUNDLED_VEHICLES:
        sections = {k for k, v in tomllib.loads(bundled_vehicle_path(name).read_text()).items()
                    if isinstance(v, dict)}
        assert sections <= set(PARTS), name
    from hev_gym.components.vehicle import VehicleDesign

    assert [n for n in VehicleDesign.parameter_names() if "engine" in n or "motor" in n] == []
    info = load_vehicle("thesis_neutral").build().info()
    assert {k for k, v in info.items() if isinstance(v, dict) and k != "mass_kg"} <= set(PARTS)
    assert set(info["mass_kg"]) - {"total", "chassis", "fuel"} <= set(PARTS)


def _part_words(keys):
    return sorted(k for k in keys if k.split("_")[0] in ("engine", "motor"))


@pytest.mark.parametrize(("env_id", "kwargs"), [
    ("HEVLap-v0", {"chassis": "point"}), ("HEVCycle-v0", {}),
])
def test_info_keys_and_observations_name_the_parts_as_the_toml_does(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert _part_words(info) == []
    assert _part_words(env.unwrapped.obs_names) == []
    assert {"ice_torque_Nm", "etm_torque_Nm"} <= set(info)


def test_old_spellings_still_work_with_a_warning():
    vehicle = load_vehicle("thesis_neutral").build()
    with pytest.warns(DeprecationWarning, match="Vehicle.ice"):
        assert vehicle.engine is vehicle.ice
    with pytest.warns(DeprecationWarning, match="Vehicle.etm"):
        assert vehicle.motor is vehicle.etm
    from hev_gym.components import brakes, etm, ice

    for module, old, new in ((ice, "Engine", "ICE"), (ice, "EngineDesign", "ICEDesign"),
                             (etm, "Motor", "ETM"), (etm, "MotorDesign", "ETMDesign"),
                             (brakes, "BrakeDesign", "BrakesDesign")):
        with pytest.warns(DeprecationWarning, match=new):
            assert getattr(module, old) is getattr(module, new)
    for old, new in RENAMED_PARAMETERS.items():
        with pytest.warns(DeprecationWarning, match=new.split(".")[1]):
            d = load_vehicle("thesis_neutral", **{old: 1.5 * load_vehicle("thesis_neutral").get(new)})
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert d.get(new) == pytest.approx(1.5 * load_vehicle("thesis_neutral").get(new))


def test_an_old_spelling_in_a_toml_file_still_loads(tmp_path):
    text = bundled_vehicle_path("thesis_neutral").read_text() + "\n[tire]\nradial_damping_N_s_m = 1234.0\n"
    path = tmp_path / "old.toml"
    path.write_text(text)
    with pytest.warns(DeprecationWarning, match="radial_damping_Ns_m"):
        assert load_vehicle(path).tire.radial_damping_Ns_m == 1234.0  # exact: stored as written
