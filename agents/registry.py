"""One registry of policies by name: :func:`make_policy` builds every policy for every caller.

The command line (``lap``, ``cycle``, ``video``), ``compare``, the design loop and the
benchmarks all build their policies here, so a name means the same policy everywhere
(SPEC §4, §11). Every baseline reads only the env's public interface (``env.unwrapped``:
``env_id``, ``control``, ``objective``, ``vehicle``, ``design``, ``dt``, ``soc_init``,
``soc_floor``, ``kwargs``, ``split_inputs()``, ``driver_pedal()``, ``aecms_split()``, and
``t_s`` for a replayed schedule) and answers SB3's ``predict``.

| name | policy | options of :func:`make_policy` |
|---|---|---|
| ``aecms`` | the thesis A-ECMS (22)-(24) | — |
| ``ecms`` | ECMS at a constant equivalence factor (22) | ``s`` (default 2.5) |
| ``rule`` | the charge-sustaining rule strategy | ``soc_low``, ``soc_high``, ``ev_power_W`` |
| ``dp`` | the DP optimum, replayed (HEVCycle-v0: ``solve_dp``, HEVLap-v0: ``solve_lap_dp``) | ``result`` (a solved ``DPResult``), ``closed_loop``, or the solver's keyword arguments |
| ``const:U`` | the constant split U in [-1, 1] | — |
| ``PATH.zip`` | a saved SB3 model (PPO or SAC) with its card | — |

Adding a baseline is one module and one line: write ``agents/mine.py`` with a class whose
constructor takes the env (and options) and whose ``predict`` has SB3's signature, then
register it below with the others::

    register_policy("mine", "hev_gym.agents.mine:MinePolicy", "what it does, in one line")

The factory may also be a callable ``factory(env, **options)``. A name ``PREFIX:ARG``
registers a family (``const:U``): its factory is called as ``factory(env, name, **options)``
with the whole name, and its ``check(name)`` validates a member's argument without an env.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hev_gym.core.checks import unknown_name_error

if TYPE_CHECKING:
    from hev_gym.envs.evaluate import Policy

MODEL_SUFFIX = ".zip"
"""A policy name ending so (or naming an existing file) is a saved SB3 model."""


@dataclass(frozen=True)
class PolicyEntry:
    """One registered policy name: how to build it and what it is."""

    name: str
    """The name (``aecms``) or, for a family, its pattern (``const:U``)."""
    factory: Callable[..., Policy] | str
    """``factory(env, **options)`` (a family's: ``factory(env, name, **options)``), or its
    ``"module:attribute"`` path, imported on first use."""
    doc: str
    """One line: what the policy is."""
    check: Callable[[str], Any] | str | None = None
    """A family's check of a member's name (raises ``ValueError``); None: any argument."""

    @property
    def prefix(self) -> str | None:
        """Return a family's prefix (``const:``), None for a plain name."""
        return self.name.split(":", 1)[0] + ":" if ":" in self.name else None

    def build(self, env: Any, name: str, options: dict[str, Any]) -> Policy:
        """Return the policy ``name`` (this entry's name or a member of its family) for ``env``."""
        factory = _resolve(self.factory)
        if self.prefix is None:
            return factory(env, **options)
        self.validate(name)
        return factory(env, name, **options)

    def validate(self, name: str) -> None:
        """Raise ``ValueError`` if ``name`` is a family member with a bad argument."""
        if self.check is not None:
            _resolve(self.check)(name)


_REGISTRY: dict[str, PolicyEntry] = {}


def _resolve(target: Callable[..., Any] | str) -> Callable[..., Any]:
    """Return the callable a ``"module:attribute"`` path names (or the callable itself)."""
    if callable(target):
        return target
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def register_policy(
    name: str,
    factory: Callable[..., Policy] | str,
    doc: str,
    *,
    check: Callable[[str], Any] | str | None = None,
) -> None:
    """Register a policy name for :func:`make_policy` (and so for every command).

    Args:
        name: a plain name (``aecms``) or a family's pattern ``PREFIX:ARG`` (``const:U``).
        factory: ``factory(env, **options) -> Policy`` (a family's gets the whole name
            after ``env``), or the ``"module:attribute"`` path of one, imported on first use.
        doc: one line saying what the policy is.
        check: a family's validation of a member's name (raises ``ValueError``), or its
            ``"module:attribute"`` path.

    Raises:
        ValueError: a name already registered, empty, with white space, ending in ``.zip``
            or with more than one ``:``.
    """
    if not isinstance(name, str) or not name or any(c.isspace() for c in name):
        raise ValueError(f"policy name {name!r} must be a non-empty string without white space")
    if name.endswith(MODEL_SUFFIX) or name.count(":") > 1 or name.startswith(":") or name.endswith(":"):
        raise ValueError(
            f"policy name {name!r}: use a plain name or PREFIX:ARG; names ending in "
            f"{MODEL_SUFFIX} are saved SB3 models"
        )
    if name in _REGISTRY:
        raise ValueError(f"policy {name!r} is already registered ({_REGISTRY[name].doc})")
    _REGISTRY[name] = PolicyEntry(name, factory, str(doc), check)


def policy_names() -> tuple[str, ...]:
    """Return the registered policy names, families as their pattern (``const:U``), in the
    order they were registered; a saved SB3 model (``PATH.zip``) is accepted besides."""
    return tuple(_REGISTRY)


def policy_doc(name: str) -> str:
    """Return the one-line description of a registered name or family member."""
    entry = find_policy(name)
    if entry is None:
        raise _unknown(name)
    return entry.doc


def find_policy(name: str) -> PolicyEntry | None:
    """Return the entry of a registered name or of the family a ``PREFIX:ARG`` name belongs
    to (its argument not yet checked), None for any other name."""
    if not isinstance(name, str):
        return None
    entry = _REGISTRY.get(name)
    if entry is not None and entry.prefix is None:
        return entry
    for e in _REGISTRY.values():
        if e.prefix is not None and name.startswith(e.prefix):
            return e
    return None


def is_model_path(name: str) -> bool:
    """Return True when ``name`` stands for a saved SB3 model: it ends in ``.zip`` or names an
    existing path (registered names take precedence; a missing file fails to load)."""
    return isinstance(name, str) and (name.endswith(MODEL_SUFFIX) or Path(name).exists())


def check_policy_name(name: str) -> str:
    """Return ``name`` if :func:`make_policy` knows it (a registered name, a family member
    with a valid argument, or a saved model's path), without building anything.

    Raises:
        ValueError: an unknown name (naming it, listing the allowed, with the nearest one),
            or a family member's bad argument (``const:2``).
    """
    entry = find_policy(name)
    if entry is not None:
        entry.validate(name)
        return name
    if is_model_path(name):
        return name
    raise _unknown(name)


def make_policy(name: str, env: Any, **options: Any) -> Policy:
    """Return the policy ``name`` for ``env`` (SB3's ``predict``; single or vector env where
    the policy supports it).

    Args:
        name: a name of :func:`policy_names`, a member of a family (``const:0.3``), or the
            path of a saved SB3 model (``.zip``, loaded with its card).
        env: the env the policy acts in (a wrapped or bare HEVLap-v0 or HEVCycle-v0).
        **options: the policy's own options (``s`` of ``ecms``; see the module's table).

    Raises:
        ValueError: an unknown name (naming it and listing the allowed, with the nearest
            one), a bad argument or option, or a model that cannot be loaded for ``env``.
    """
    entry = find_policy(name)
    if entry is not None:
        return entry.build(env, name, options)
    if is_model_path(name):
        if options:
            raise ValueError(f"policy {name!r}: a saved model takes no options, got {sorted(options)}")
        from hev_gym.agents.sb3 import load_model

        return load_model(name, env)
    raise _unknown(name)


def _unknown(name: Any) -> ValueError:
    """Return the error of an unknown policy name: the name, the nearest, the allowed."""
    err = unknown_name_error("policy", str(name), policy_names())
    return ValueError(f"{err}, or the path of a saved SB3 model ({MODEL_SUFFIX})")


# -- the baselines ------------------------------------------------------------------------
register_policy("aecms", "hev_gym.agents.aecms:AECMSPolicy",
                "the thesis A-ECMS (22)-(24): s adapted toward SOCref")
register_policy("ecms", "hev_gym.agents.ecms:ECMSPolicy",
                "ECMS (22) at a constant equivalence factor s (option s, default 2.5)")
register_policy("rule", "hev_gym.agents.rule_based:RuleBasedPolicy",
                "charge-sustaining rules: electric at low power, the engine on its best-BSFC line")
register_policy("dp", "hev_gym.agents.dp:make_dp_policy",
                "the DP optimum on the known speed profile, replayed (cycle or lap)")
register_policy("const:U", "hev_gym.agents.constant:constant_policy",
                "the constant split U in [-1, 1] on every step", check="hev_gym.agents.constant:parse_constant")
