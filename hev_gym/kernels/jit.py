"""The decorator every kernel uses: ``numba.njit`` with an on-disk cache.

``cache=True`` writes the compiled machine code next to the module (``__pycache__``), so
only the first call on a machine pays the compile; ``error_model="numpy"`` makes a float
division by zero give inf/NaN as numpy does instead of raising (the physics guards every
division it relies on). Set ``NUMBA_DISABLE_JIT=1`` to run every kernel as plain Python.
"""

from __future__ import annotations

import numba

__all__ = ["jit", "parallel_jit", "prange"]

jit = numba.njit(cache=True, error_model="numpy")
"""``@jit`` compiles a scalar kernel."""

parallel_jit = numba.njit(cache=True, error_model="numpy", parallel=True)
"""``@parallel_jit`` compiles a batched kernel whose outer loop is ``prange`` over cars."""

prange = numba.prange
