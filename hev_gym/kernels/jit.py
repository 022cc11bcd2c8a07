"""The decorator every kernel uses: ``numba.njit`` with an on-disk cache.

``cache=True`` writes the compiled machine code next to the module (``__pycache__``), so
only the first call on a machine pays the compile; ``error_model="numpy"`` makes a float
division by zero give inf/NaN as numpy does instead of raising (the physics guards every
division it relies on). Set ``NUMBA_DISABLE_JIT=1`` to run every kernel as plain Python.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

__all__ = ["FixedTypes", "compiled", "jit", "parallel_jit", "prange"]

jit = numba.njit(cache=True, error_model="numpy")
"""``@jit`` compiles a scalar kernel."""

parallel_jit = numba.njit(cache=True, error_model="numpy", parallel=True)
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
