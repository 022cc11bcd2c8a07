"""Benchmark: the cost of one powertrain call on the compiled kernel, by the way it is called.

The states are a random mix like the env meets (gears 1-6, wheel speeds 0-120 rad/s,
traction and braking, splits -1..1, SOC across the window, dt 0.01-0.1 s). Timed, per
state, on the same states:

- one step (``hev_gym.kernels.powertrain.solve``): inside a compiled loop over the states
  (``solve_many``, what the env step loops and the DP pay), called from Python through
  numba's type dispatch, called from Python through ``jit.compiled`` (no dispatch), and
  through the numpy front end ``hev_gym.sim.powertrain.solve`` with scalars;
- one A-ECMS decision over the vehicle's split grid (``aecms_split``, a third of the
  states at zero throttle as on a lap), from Python;
- the gear schedule (``schedule_gear``) and the motor temperature read
  (``motor_temperatures_C``) beside the numpy component methods they replaced at run
  time (``Gearbox.select_gear``, ``ETM.temperatures_C``), which must agree.

Not SPEC §10 keys. Run: ``.venv/bin/python benchmarks/powertrain.py [--json]
[--vehicle NAME] [--states N]``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from hev_gym.components.vehicle import load_vehicle
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.jit import compiled
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.powertrain import solve


def states(vehicle, n: int, seed: int = 0) -> list[tuple]:
    """Return n random (gear, ω_w, k, kb, u, SOC, dt) states."""
    rng = np.random.default_rng(seed)
    lo, hi = vehicle.battery.soc_min, vehicle.battery.soc_max
    braking = rng.random(n) < 0.3
    return [
        (
            int(rng.integers(1, 7)),
            float(rng.uniform(0.0, 120.0)),
            0.0 if b else float(rng.uniform(0.0, 1.0)),
            float(rng.uniform(0.0, 1.0)) if b else 0.0,
            float(rng.uniform(-1.0, 1.0)),
            float(rng.uniform(lo, hi)),
            float(rng.uniform(0.01, 0.1)),
        )
        for b in braking
    ]


def _per_call_s(fn, items, min_total_s: float = 0.5) -> float:
    """Return the best mean wall time per call of ``fn(*item)`` over repeated passes."""
    best = float("inf")
    spent = 0.0
    passes = 0
    while spent < min_total_s or passes < 3:
        t0 = time.perf_counter()
        for item in items:
            fn(*item)
        dt = time.perf_counter() - t0
        best = min(best, dt / len(items))
        spent += dt
        passes += 1
    return best


def measure(vehicle_name: str = "thesis_neutral", n_states: int = 2000) -> dict[str, float]:
    """Return µs per call of each way of calling the kernels, and the agreement counts."""
    vehicle = load_vehicle(vehicle_name).build()
    tb = powertrain_tables(vehicle)
    xs = states(vehicle, n_states)
    row = np.empty(pk.N_FLOWS)

    # one step: inside a compiled loop (one call for all states, dt of the first state)
    cols = [np.array(c) for c in zip(*xs, strict=True)]
    g, w, k, kb, u, soc = (cols[0].astype(np.int64), *cols[1:6])
    out = np.empty((n_states, pk.N_FLOWS))
    dt0 = xs[0][6]
    pk.solve_many(tb, g, w, k, kb, u, soc, dt0, out)
    loop_s = _per_call_s(lambda: pk.solve_many(tb, g, w, k, kb, u, soc, dt0, out), [()] * 5)
    loop_s /= n_states

    def dispatched(gear, ws, kk, kbb, uu, s, dt):
        pk.solve(tb, gear, ws, kk, kbb, uu, s, dt, row)

    direct_solve = compiled(pk.solve, tb, 1, 1.0, 0.5, 0.0, 0.0, 0.6, 0.1, row)

    def direct(gear, ws, kk, kbb, uu, s, dt):
        direct_solve(tb, gear, ws, kk, kbb, uu, s, dt, row)

    def front_end(gear, ws, kk, kbb, uu, s, dt):
        solve(vehicle, gear=gear, wheel_speed_rad_s=ws, throttle_pedal=kk, brake_pedal=kbb,
              split=uu, soc=s, dt_s=dt)

    # one A-ECMS decision: (gear, ω_w, k, SOC, s, dt), a third of them coasting (k = 0)
    costs = np.empty(tb.split_grid.size)
    decisions = [
        (gi, wi, 0.0 if i % 3 == 0 else (ki if kbi == 0.0 else kbi), si, 1.0 + 3.0 * abs(ui), 0.1)
        for i, (gi, wi, ki, kbi, ui, si, _) in enumerate(xs[: max(n_states // 4, 50)])
    ]
    aecms = compiled(pk.aecms_split, tb, 1, 1.0, 0.5, 0.6, 2.5, 0.1, costs)

    def kernel_aecms(gear, ws, kk, s, eq, dt):
        return aecms(tb, gear, ws, kk, s, eq, dt, costs)

    gb = vehicle.gearbox
    ratio = vehicle.design.differential.ratio
    gears = [(gi, ratio * wi, ki, kbi) for gi, wi, ki, kbi, *_ in xs]
    schedule = compiled(pk.schedule_gear, tb, 1, 1.0, 0.5, 0.0)
    gear_mismatches = sum(int(gb.select_gear(*a)) != schedule(tb, *a) for a in gears)

    motor = vehicle.etm
    rng = np.random.default_rng(1)
    temps = list(zip(rng.uniform(-1, 1, n_states) * motor.max_torque_Nm,
                     rng.uniform(0, motor.max_speed_rad_s, n_states), strict=True))
    temps = [(float(a), float(b)) for a, b in temps]
    temperatures = compiled(pk.motor_temperatures_C, tb, 1.0, 1.0)
    temp_dev = max(
        max(abs(float(x) - y) for x, y in zip(motor.temperatures_C(*a), temperatures(tb, *a),
                                              strict=True))
        for a in temps
    )
    return {
        "vehicle": vehicle_name,
        "states": n_states,
        "step_in_compiled_loop_us": loop_s * 1e6,
        "step_from_python_us": _per_call_s(dispatched, xs) * 1e6,
        "step_from_python_compiled_us": _per_call_s(direct, xs) * 1e6,
        "step_numpy_front_end_us": _per_call_s(front_end, xs) * 1e6,
        "aecms_from_python_compiled_us": _per_call_s(kernel_aecms, decisions) * 1e6,
        "aecms_decisions": len(decisions),
        "schedule_gear_kernel_us": _per_call_s(lambda *a: schedule(tb, *a), gears) * 1e6,
        "select_gear_numpy_us": _per_call_s(gb.select_gear, gears) * 1e6,
        "select_gear_mismatches": gear_mismatches,
        "motor_temperatures_kernel_us": _per_call_s(lambda *a: temperatures(tb, *a), temps) * 1e6,
        "motor_temperatures_numpy_us": _per_call_s(motor.temperatures_C, temps) * 1e6,
        "motor_temperatures_max_abs_deviation_C": temp_dev,
    }


if __name__ == "__main__":
    args = sys.argv[1:]
    name = args[args.index("--vehicle") + 1] if "--vehicle" in args else "thesis_neutral"
    n = int(args[args.index("--states") + 1]) if "--states" in args else 2000
    r = measure(name, n)
    if "--json" in args:
        print(json.dumps(r))
    else:
        print(f"vehicle {r['vehicle']}, {r['states']} random states")
        print(f"powertrain step   in a compiled loop {r['step_in_compiled_loop_us']:7.2f} µs")
        print(f"                  from Python         {r['step_from_python_us']:7.2f} µs "
              f"(numba dispatch), {r['step_from_python_compiled_us']:.2f} µs (jit.compiled)")
        print(f"                  numpy front end     {r['step_numpy_front_end_us']:7.2f} µs "
              "(hev_gym.sim.powertrain.solve, scalars)")
        print(f"A-ECMS decision   from Python         {r['aecms_from_python_compiled_us']:7.2f} µs")
        print(f"gear schedule     kernel {r['schedule_gear_kernel_us']:6.2f} µs, numpy "
              f"{r['select_gear_numpy_us']:6.1f} µs (differs on {r['select_gear_mismatches']} "
              f"of {r['states']})")
        print(f"motor temperature kernel {r['motor_temperatures_kernel_us']:6.2f} µs, numpy "
              f"{r['motor_temperatures_numpy_us']:6.1f} µs (max |diff| "
              f"{r['motor_temperatures_max_abs_deviation_C']:.2g} °C)")
