"""hev-gym: Gymnasium environments for learned energy management of a parallel HEV.

Public surface: :func:`load_vehicle`, :func:`make_track`, :func:`load_track`, and the
env ids registered on import (``HEVLap-v0``, ``HEVCycle-v0`` with its batched vector env).
Where gymnasium cannot be imported no id is registered, and the gym-free layers (``core``,
``kernels``, ``components``, ``sim``: the simulators the envs wrap) still work.
"""

import os as _os

# Offscreen rendering without a display: MuJoCo reads MUJOCO_GL once, when it is imported,
# and a GLFW context with no display is a fatal C error; EGL (Mesa's works on the CPU)
# unless the user chose a backend.
if "MUJOCO_GL" not in _os.environ and not (
    _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")
):
    _os.environ["MUJOCO_GL"] = "egl"

from hev_gym.components.vehicle import load_vehicle  # noqa: E402
from hev_gym.sim.tracks import load_track, make_track  # noqa: E402

__version__ = "0.1.0"
__all__ = ["load_vehicle", "load_track", "make_track", "register_envs"]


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


try:
    register_envs()
except ImportError:  # no gymnasium: the simulators (hev_gym.sim) work without it
    pass
