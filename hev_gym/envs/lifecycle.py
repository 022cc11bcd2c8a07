"""What every env of the package shares about its episode's life: one error for stepping an
env that has no episode, and copies (``copy.deepcopy``, ``pickle``, ``cloudpickle``) that
carry the whole episode state.

A copy made in mid-episode continues exactly as the original would, bit for bit: the
physics state, the accounting, the episode flags and ``np_random`` all travel. Rendering
resources (MuJoCo's offscreen renderer and viewer, a display window) are left behind and
opened again, lazily, when the copy renders.
"""

from __future__ import annotations

from typing import Any

from gymnasium.error import ResetNeeded as GymnasiumResetNeeded

STEP_BEFORE_RESET = "step() called before reset(); call reset() before step()"
STEP_AFTER_END = "step() called after the episode ended; call reset() before step()"

RENDER_RESOURCES = ("_renderer", "_camera", "_viewer", "_window", "_top_down")
"""Attributes holding rendering resources: never copied, reopened when the copy renders."""
RENDER_PROBES = ("_gl_failed",)
"""Attributes recording whether offscreen OpenGL works here: probed again by a copy."""


class ResetNeeded(GymnasiumResetNeeded, RuntimeError):
    """``step()`` was called on an env without a running episode: before its first
    ``reset()``, or after its episode ended.

    A subclass of Gymnasium's ``ResetNeeded`` (what ``gymnasium.make``'s order check raises
    for the same mistake) and of ``RuntimeError``.
    """


def copyable_state(env: Any) -> dict[str, Any]:
    """Return the env's ``__dict__`` for ``__getstate__``: everything but its rendering
    resources (set to None) and the record of its OpenGL probe (dropped)."""
    state = dict(env.__dict__)
    for name in RENDER_RESOURCES:
        if name in state:
            state[name] = None
    for name in RENDER_PROBES:
        state.pop(name, None)
    return state
