"""The policies: the baselines, the SB3 helpers and the registry that builds them by name.

``make_policy(name, env)`` (:mod:`hev_gym.agents.registry`) is how every command builds a
policy; the classes are exported too. Each name is imported on first use, so that importing
one baseline loads neither stable-baselines3 nor torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "make_policy": "registry",
    "policy_names": "registry",
    "register_policy": "registry",
    "check_policy_name": "registry",
    "AECMSPolicy": "aecms",
    "ECMSPolicy": "ecms",
    "RuleBasedPolicy": "rule_based",
    "ConstantSplitPolicy": "constant",
    "DPPolicy": "dp",
    "NormalizedPolicy": "sb3",
    "load_model": "sb3",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
