"""hev-gym: Gymnasium environments for learned energy management of a parallel HEV.

Public surface: :func:`load_vehicle`, :func:`make_track`, :func:`load_track`, and the
env ids (``HEVLap-v0``, ``HEVCycle-v0`` with its batched vector env), registered with
Gymnasium as soon as both this package and gymnasium are imported, in either order.

Importing the package, or any part of it, loads nothing heavy: the layers below the envs
(``core``, ``kernels``, ``components``, ``sim``) never import gymnasium, and the public
names above are loaded on first use. ``docs/architecture.md`` draws the layers.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import os as _os
import sys as _sys
from typing import Any

# Offscreen rendering without a display: MuJoCo reads MUJOCO_GL once, when it is imported,
# and a GLFW context with no display is a fatal C error; EGL (Mesa's works on the CPU)
# unless the user chose a backend.
if "MUJOCO_GL" not in _os.environ and not (
    _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")
):
    _os.environ["MUJOCO_GL"] = "egl"

__version__ = "0.1.0"
__all__ = ["load_vehicle", "load_track", "make_track", "register_envs"]

_LAZY = {
    "load_vehicle": "hev_gym.components.vehicle",
    "load_track": "hev_gym.sim.tracks",
    "make_track": "hev_gym.sim.tracks",
}


def __getattr__(name: str) -> Any:
    """Load a public name of :data:`__all__` on first use (PEP 562)."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hev_gym' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def register_envs() -> None:
    """Register the env ids with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if "HEVLap-v0" not in registry:
        register(id="HEVLap-v0", entry_point="hev_gym.envs.lap:HEVLapEnv")
    if "HEVCycle-v0" not in registry:
        register(
            id="HEVCycle-v0",
            entry_point="hev_gym.envs.cycle:HEVCycleEnv",
            vector_entry_point="hev_gym.envs.vector:HEVCycleVectorEnv",
        )


class _RegisterWhenGymnasiumLoads(importlib.abc.MetaPathFinder):
    """Register the env ids right after gymnasium is first imported.

    It finds gymnasium's own module spec and wraps that spec's ``exec_module`` so that
    :func:`register_envs` runs once gymnasium has been executed; then it removes itself.
    So ``import hev_gym.components.battery`` loads no gymnasium, and ``import hev_gym``
    followed by ``gymnasium.make("HEVLap-v0")`` works as a plain registration would.
    """

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "gymnasium":
            return None
        _sys.meta_path.remove(self)
        spec = importlib.util.find_spec("gymnasium")
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module: Any) -> None:
            run(module)
            register_envs()

        loader.exec_module = exec_module
        return spec


if _sys.modules.get("gymnasium") is not None:
    register_envs()
elif "gymnasium" not in _sys.modules and not any(
    isinstance(f, _RegisterWhenGymnasiumLoads) for f in _sys.meta_path
):
    _sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())
