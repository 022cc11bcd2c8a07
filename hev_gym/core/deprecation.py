"""Renamed public names keep their old spelling for one release, with a warning."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any


def warn_renamed(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn (``DeprecationWarning``) that ``old`` is now ``new``."""
    warnings.warn(f"{old} is renamed {new}; the old name goes in the next release",
                  DeprecationWarning, stacklevel=stacklevel)


def renamed_module_attributes(module: str, renames: dict[str, str], namespace: dict[str, Any]
                              ) -> Callable[[str], Any]:
    """Return a module ``__getattr__`` (PEP 562) that serves each old name of ``renames``
    ({old: new}) as the new object of ``namespace``, with a warning."""

    def __getattr__(name: str) -> Any:
        if name in renames:
            warn_renamed(f"{module}.{name}", f"{module}.{renames[name]}")
            return namespace[renames[name]]
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
