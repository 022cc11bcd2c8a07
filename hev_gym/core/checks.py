"""Input checks shared by every design dataclass.

Each check raises ``ValueError`` naming the parameter, its bad value and what is
allowed, so that a user reading one line knows what to fix (SPEC §9).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable


def require_range(
    name: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` as a float if it is finite and inside the interval, else raise.

    Args:
        name: dotted or field name shown in the error (e.g. ``"etm.pole_pairs"``).
        value: the value to check.
        low, high: bounds; ``None`` means unbounded on that side.
        low_open, high_open: exclude the bound itself.
        unit: unit shown after the bounds in the message.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number") from None
    lo_br = "(" if (low_open or low is None) else "["
    hi_br = ")" if (high_open or high is None) else "]"
    lo_s = "-inf" if low is None else f"{low:g}"
    hi_s = "inf" if high is None else f"{high:g}"
    allowed = f"{lo_br}{lo_s}, {hi_s}{hi_br}" + (f" {unit}" if unit else "")
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r} is not finite; allowed range is {allowed}")
    bad = (
        (low is not None and (v < low or (low_open and v == low)))
        or (high is not None and (v > high or (high_open and v == high)))
    )
    if bad:
        raise ValueError(f"{name}={value!r} is out of range; allowed range is {allowed}")
    return v


def require_int(name: str, value: int, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` if it is an integer inside ``[low, high]``, else raise ``ValueError``."""
    if isinstance(value, bool) or not float(value).is_integer():
        raise ValueError(f"{name}={value!r} must be a whole number")
    require_range(name, value, low, high)
    return int(value)


def nearest_name(name: str, candidates: Iterable[str]) -> str:
    """Return a ``" (did you mean 'x'?)"`` suffix for an unknown name, or ``""``."""
    matches = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f" (did you mean {matches[0]!r}?)" if matches else ""


def unknown_name_error(kind: str, name: str, candidates: Iterable[str]) -> ValueError:
    """Build the error for an unknown parameter / key / kwarg, suggesting the nearest name."""
    cands = sorted(candidates)
    return ValueError(
        f"unknown {kind} {name!r}{nearest_name(name, cands)}; valid names: {', '.join(cands)}"
    )
