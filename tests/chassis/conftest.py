"""Shared fixtures of the chassis tests: the bundled neutral vehicle and its chassis."""

from __future__ import annotations

import pytest

from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.chassis import ChassisOptions, ChassisSetup, make_chassis

KINDS = ("point", "mujoco")


@pytest.fixture(scope="session")
def vehicle():
    """Return the built ``thesis_neutral`` vehicle (maps built once per session)."""
    return load_vehicle("thesis_neutral").build()


@pytest.fixture(scope="session")
def setup(vehicle):
    """Return the chassis setup of the neutral vehicle."""
    return ChassisSetup.from_vehicle(vehicle, ChassisOptions())


@pytest.fixture(params=KINDS)
def chassis(request, vehicle):
    """Return a fresh chassis of each kind."""
    return make_chassis(request.param, vehicle)
