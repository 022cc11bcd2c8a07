"""The compiled physics kernel: each runtime equation written once (SPEC §11).

Every function here is a numba ``@njit(cache=True)`` function over flat per-design tables
(namedtuples of floats and numpy arrays built once per design from the components), so
the single envs, the vector env, the DP and the design loop all call the same code.
``NUMBA_DISABLE_JIT=1`` runs the same functions as plain Python (the debugger's view).

Modules (imports go downward only; none loads gymnasium, mujoco or scipy):

- ``jit``: the one decorator every kernel uses.
"""
