"""The decorator every kernel uses: ``numba.njit`` with an on-disk cache.

The compiled machine code is cached on disk next to the module (``__pycache__``, or
``NUMBA_CACHE_DIR``), so only the first call on a machine pays the compile. numba's own
cache checks only the defining file's timestamp, so a kernel whose callee in another file
changed would load stale machine code; here every kernel's cache is stamped with a hash of
all kernel sources (:data:`KERNEL_SOURCES`), so editing any kernel recompiles every kernel
that may inline it. ``error_model="numpy"`` makes a float
division by zero give inf/NaN as numpy does instead of raising (the physics guards every
division it relies on). Set ``NUMBA_DISABLE_JIT=1`` to run every kernel as plain Python.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba.core import caching

__all__ = ["FixedTypes", "compiled", "jit", "parallel_jit", "prange"]

_PACKAGE = Path(__file__).resolve().parent.parent
KERNEL_SOURCES = tuple(sorted(p.relative_to(_PACKAGE).as_posix()
                             for p in (_PACKAGE / "kernels").glob("*.py")))
"""The package's files (relative to ``hev_gym/``) that define compiled kernels; a test keeps
it complete."""


def kernel_sources_hash(root: Path = _PACKAGE) -> str:
    """Return the SHA-256 of every file of :data:`KERNEL_SOURCES` under ``root``."""
    h = hashlib.sha256()
    for name in KERNEL_SOURCES:
        h.update(name.encode())
        h.update((root / name).read_bytes())
    return h.hexdigest()


_STAMP = kernel_sources_hash()


class _TreeStamped:
    """A cache locator whose source stamp is the hash of all kernel sources."""

    def get_source_stamp(self) -> str:
        return _STAMP


def _stamped(locator: type) -> type:
    return type(f"Stamped{locator.__name__}", (_TreeStamped, locator), {})


class _CacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_stamped(c) for c in caching.CompileResultCacheImpl._locator_classes]


class _FunctionCache(caching.FunctionCache):
    _impl_class = _CacheImpl


def _njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    def decorate(fn: Callable[..., Any]) -> Any:
        dispatcher = numba.njit(error_model="numpy", **options)(fn)
        if isinstance(dispatcher, numba.core.registry.CPUDispatcher):  # not under DISABLE_JIT
            dispatcher._cache = _FunctionCache(fn)  # what ``cache=True`` does, stamped
        return dispatcher

    return decorate


jit = _njit()
"""``@jit`` compiles a scalar kernel (cached on disk)."""

parallel_jit = _njit(parallel=True)
"""``@parallel_jit`` compiles a batched kernel whose outer loop is ``prange`` over cars."""

prange = numba.prange


def compiled(kernel: Callable[..., Any], *example_args: Any) -> Callable[..., Any]:
    """Return ``kernel``'s machine code for the types of ``example_args``, as a callable.

    Calling it skips numba's per-call type dispatch, which costs microseconds for a
    NamedTuple of tables (each call re-derives the tuple's type in Python); every later
    call must pass arguments of exactly these types. Under ``NUMBA_DISABLE_JIT=1`` it is
    ``kernel`` itself. The result cannot be pickled: keep it out of pickled state.
    """
    if not isinstance(kernel, numba.core.registry.CPUDispatcher):
        return kernel
    return kernel.compile(tuple(numba.typeof(a) for a in example_args))


class FixedTypes:
    """Call ``kernel`` through :func:`compiled` for the argument types of the first call.

    For a wrapper that calls a kernel many times with the same argument types (a chassis
    step: tables, state arrays, floats); keep it at module level, it cannot be pickled.
    """

    def __init__(self, kernel: Callable[..., Any]) -> None:
        self.kernel = kernel
        self._fn: Callable[..., Any] | None = None

    def __call__(self, *args: Any) -> Any:
        fn = self._fn
        if fn is None:
            fn = self._fn = compiled(self.kernel, *args)
        return fn(*args)
