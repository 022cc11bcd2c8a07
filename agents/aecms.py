"""The thesis's A-ECMS (§6.4, (22)–(24)) as a policy with the SB3 ``predict`` signature."""

from __future__ import annotations

from typing import Any

import numpy as np


class AECMSPolicy:
    """Adaptive ECMS power split for HEVLap-v0 and HEVCycle-v0 (``control="split"`` or
    ``"full"``), single or vector env.

    Model-based: it reads the vehicle's maps and state through the env it was built
    with (``env.aecms_split()``). Each call minimises the equivalent fuel rate (22) over
    the split grid with the equivalence factor s adapted every Δt by (24) (``psd.*``
    design parameters). In ``full`` control it also returns the built-in driver's pedal:
    the thesis driver's on a lap, the cycle follower's (``env.driver_pedal()``) on a
    cycle. With a vector env (``HEVCycleVectorEnv``) it returns one action per sub-env,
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
        driver_pedal = getattr(env, "driver_pedal", None)
        if driver_pedal is not None:  # HEVCycle-v0, single (floats) or vector (arrays)
            if env.control == "split":
                u = np.asarray(env.aecms_split(), dtype=np.float32)
                return u[..., None], state
            pedal = np.asarray(driver_pedal(), dtype=float)
            u = np.asarray(env.aecms_split(np.maximum(pedal, 0.0)), dtype=float)
            return np.stack([pedal, u], axis=-1).astype(np.float32), state
        if env.control == "split":
            return np.array([env.aecms_split()], dtype=np.float32), state
        st = env.state
        k, kb = env.pedal.pedals(max(st.vx_m_s, 0.0), env.geo["roadside_m"], env.geo["turn_radius_m"], env.decision_dt)
        pedal = k if kb <= 0 else -kb
        return np.array([pedal, env.aecms_split(k)], dtype=np.float32), state
