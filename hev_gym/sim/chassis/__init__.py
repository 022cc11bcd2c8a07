"""Chassis models: the MuJoCo multibody car and the fast planar point chassis.

Both take a :class:`WheelCommand` per step and return a :class:`ChassisState`; build
them with :func:`make_chassis` ("mujoco" or "point") from a built ``Vehicle``. This is
the only package of hev-gym that imports mujoco; it is imported lazily, when a MuJoCo
chassis is asked for.
"""

from __future__ import annotations

from typing import Any

from hev_gym.sim.chassis.base import (
    CHASSIS_KINDS,
    WHEEL_ORDER,
    Chassis,
    ChassisOptions,
    ChassisSetup,
    ChassisState,
    WheelCommand,
    ackermann_angles_rad,
    driveline_inertia_from_90,
    make_chassis,
)
from hev_gym.sim.chassis.point import PointChassis

__all__ = [
    "CHASSIS_KINDS",
    "WHEEL_ORDER",
    "Chassis",
    "ChassisOptions",
    "ChassisSetup",
    "ChassisState",
    "MujocoChassis",
    "PointChassis",
    "WheelCommand",
    "ackermann_angles_rad",
    "driveline_inertia_from_90",
    "make_chassis",
]


def __getattr__(name: str) -> Any:
    if name == "MujocoChassis":
        from hev_gym.sim.chassis.mujoco_chassis import MujocoChassis

        return MujocoChassis
    raise AttributeError(f"module 'hev_gym.sim.chassis' has no attribute {name!r}")
