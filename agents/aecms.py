"""The thesis's A-ECMS (§6.4, (22)–(24)) as a policy with the SB3 ``predict`` signature."""

from __future__ import annotations

from typing import Any

import numpy as np


class AECMSPolicy:
    """Adaptive ECMS power split for HEVLap-v0 and HEVCycle-v0 (``control="split"`` or
    ``"full"``), single or vector env.

    Model-based, through the env's public interface only: the split is the env's own
    ``aecms_split()``, which minimises the equivalent fuel rate (22) over the split grid
    with the equivalence factor s adapted every Δt by (24) (``psd.*`` design parameters).
    In ``full`` control it also returns the env's driver's pedal (``driver_pedal()``: the
    thesis driver's on a lap, the cycle follower's on a cycle) and splits at that pedal's
    throttle. With a vector env (``HEVCycleVectorEnv``) it returns one action per sub-env,
    shape (N, n_act).
    """

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped
        if self.env.control not in ("split", "full"):
            raise ValueError(
                f"AECMSPolicy drives the split; env control={self.env.control!r} has no split "
                "action (in 'driver' control A-ECMS already splits inside the env)"
            )

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state) for the env's current step; ``obs`` is not needed."""
        env = self.env
        if env.control == "split":
            u = np.asarray(env.aecms_split(), dtype=np.float32)
            return u[..., None], state
        # the driver's throttle k: 0 while it brakes (the pedal is then -kb < 0), so the
        # split of a braking step is the one at k = 0, as the env's driver would ask
        pedal = np.asarray(env.driver_pedal(), dtype=float)
        u = np.asarray(env.aecms_split(np.maximum(pedal, 0.0)), dtype=float)
        return np.stack([pedal, u], axis=-1).astype(np.float32), state
