"""What HEVLap-v0 and HEVCycle-v0 share below the env: constants and kwarg validation.

The simulator's constants are written here once (the motor's failure limits, the control
modes and their action sizes) and so is the validation of the kwargs both envs take:
``control``, ``objective``, ``alpha``, ``soc_init``, the step length ``dt``, ``inner_dt`` and
``render_mode`` (:func:`validate_common`). HEVLap-v0 still accepts its old step-length
name ``decision_dt`` for one release (:func:`resolve_dt`). Gym-free: imports no gymnasium.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from hev_gym.core.checks import unknown_name_error

WINDING_LIMIT_C = 500.0
"""Part II §3.5: the lap fails (``etm_overtemp``) above this winding temperature Tw [°C]; the
observation's ``winding_frac`` is Tw over it."""
MAGNET_LIMIT_C = 200.0
"""Part II §3.5: the same for the permanent magnets' temperature TPM [°C] (``magnet_frac``)."""

CONTROL_MODES = ("split", "driver", "full")
"""What the agent commands: the torque split u (23), the driver's pedal, or both."""
LAP_CONTROL_MODES = CONTROL_MODES + ("equivalence",)
"""HEVLap-v0's control modes: :data:`CONTROL_MODES` and ``equivalence``, where the agent sets
the equivalence factor s of (22) and the ECMS minimisation splits (a learned (24))."""
ACTION_SIZES = {"split": 1, "driver": 1, "full": 2, "equivalence": 1}
"""The action's length per control mode: [u], [pedal], [pedal, u], [a]."""
EQUIVALENCE_S_CENTRE = 2.5
"""The s of ``equivalence`` control's action a = 0: the price the lap's rewards put on
electrochemical energy (``hev_gym.sim.rewards.CHARGE_SUSTAINING_S``)."""
EQUIVALENCE_S_RATIO = 4.0
"""``equivalence`` control spans s from :data:`EQUIVALENCE_S_CENTRE` / this ratio (a = −1)
to × it (a = +1): [0.625, 10], wider than the s that end any stint of the task (≈ 2.5–4)."""


def equivalence_factor_from_action(a: float) -> float:
    """Return the equivalence factor s of (22) that ``equivalence`` control's action
    a ∈ [−1, 1] sets: s = 2.5·4^a, geometric because s is a price ratio (fuel energy per
    joule of electrochemical energy), so equal steps of a scale s alike at any level."""
    return EQUIVALENCE_S_CENTRE * EQUIVALENCE_S_RATIO ** float(a)

def resolve_dt(dt: float | None, decision_dt: float | None, default: float) -> float:
    """Return the env step length [s] from ``dt`` and the deprecated ``decision_dt``.

    ``decision_dt`` alone warns (``DeprecationWarning`` naming ``dt``) and is used as ``dt``;
    neither gives ``default``; both raise ``ValueError``.
    """
    if decision_dt is None:
        return default if dt is None else dt
    if dt is not None:
        raise ValueError(
            f"dt={dt!r} and decision_dt={decision_dt!r} both given; pass only dt "
            "(decision_dt is its deprecated name)"
        )
    warnings.warn(
        "decision_dt is deprecated and will be removed in the next release; pass dt "
        "(the env step length in seconds) instead",
        DeprecationWarning,
        stacklevel=3,
    )
    return decision_dt


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name}={value!r} must be a number")
    if not math.isfinite(float(value)):
        raise ValueError(f"{name}={value!r} must be finite")
    return float(value)


def validate_common(
    *,
    control: str,
    objective: str,
    objectives: Sequence[str],
    alpha: float,
    soc_init: float,
    dt: float,
    inner_dt: float,
    max_dt_s: float,
    max_inner_dt_s: float,
    render_mode: str | None,
    render_modes: Sequence[str],
    control_modes: Sequence[str] = CONTROL_MODES,
) -> int:
    """Return the number of inner steps per env step, ``dt / inner_dt``; raise ``ValueError``
    naming a bad kwarg and what is allowed.

    ``objectives``, ``render_modes`` and ``control_modes`` are the env's allowed names; ``dt`` must lie in
    [0.001, ``max_dt_s``] s and be a whole multiple of ``inner_dt`` ∈ [0.001,
    ``max_inner_dt_s``] s; ``alpha`` ≥ 0 and ``soc_init`` ∈ [0, 1].
    """
    if control not in control_modes:
        raise unknown_name_error("control mode", control, tuple(control_modes))
    if objective not in objectives:
        raise unknown_name_error("objective", objective, tuple(objectives))
    if render_mode is not None and render_mode not in render_modes:
        raise unknown_name_error("render_mode", str(render_mode), tuple(render_modes))
    for name, value in (("alpha", alpha), ("soc_init", soc_init), ("dt", dt),
                        ("inner_dt", inner_dt)):
        _number(name, value)
    if alpha < 0:
        raise ValueError(f"alpha={alpha!r} is out of range; allowed [0, inf)")
    if not 0.0 <= soc_init <= 1.0:
        raise ValueError(f"soc_init={soc_init!r} is out of range; allowed [0, 1]")
    if not 0.001 <= inner_dt <= max_inner_dt_s:
        raise ValueError(
            f"inner_dt={inner_dt!r} is out of range; allowed [0.001, {max_inner_dt_s:g}] s"
        )
    n_inner = dt / inner_dt
    if not (0.001 <= dt <= max_dt_s) or abs(n_inner - round(n_inner)) > 1e-9 * max(n_inner, 1.0):
        raise ValueError(
            f"dt={dt!r} must be in [0.001, {max_dt_s:g}] s and a whole multiple of "
            f"inner_dt={inner_dt!r}"
        )
    return int(round(n_inner))
