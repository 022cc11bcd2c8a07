"""A constant power split, ``const:U``: the floor every controller must beat (SPEC §4)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

PREFIX = "const:"
"""Policy names ``const:U`` (U in [-1, 1]) select :class:`ConstantSplitPolicy`."""
SWEEP = (-1.0, -0.5, 0.0, 0.5, 1.0)
"""The constant splits ``compare`` runs by default."""


def parse_constant(name: str) -> float | None:
    """Return U of a ``const:U`` policy name, None for any other name.

    Raises:
        ValueError: a ``const:`` name whose U is not a number in [-1, 1].
    """
    if not isinstance(name, str) or not name.startswith(PREFIX):
        return None
    text = name[len(PREFIX):]
    try:
        u = float(text)
    except ValueError:
        raise ValueError(f"policy {name!r}: U={text!r} is not a number; use const:U with U in [-1, 1]") from None
    if not (math.isfinite(u) and -1.0 <= u <= 1.0):
        raise ValueError(f"policy {name!r}: U={u!r} is out of range; allowed [-1, 1]")
    return u


class ConstantSplitPolicy:
    """Split u = U on every step (``control="split"``; SB3 ``predict`` signature), single
    env or vector env (one row per sub-env: the action has the env's action-space shape)."""

    def __init__(self, env: Any, u: float) -> None:
        inner = env.unwrapped
        if inner.control != "split":
            raise ValueError(f"ConstantSplitPolicy needs control='split'; env control={inner.control!r}")
        parse_constant(f"{PREFIX}{u}")
        self.u = float(u)
        self._shape = tuple(inner.action_space.shape)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Return (action, state): U for every env."""
        return np.full(self._shape, self.u, dtype=np.float32), state


def constant_policy(env: Any, name: str) -> ConstantSplitPolicy:
    """Return the :class:`ConstantSplitPolicy` of a ``const:U`` policy name.

    Raises:
        ValueError: a name that is not ``const:U`` with U a number in [-1, 1].
    """
    u = parse_constant(name)
    if u is None:
        raise ValueError(f"policy {name!r} is not a constant split; use const:U with U in [-1, 1]")
    return ConstantSplitPolicy(env, u)
