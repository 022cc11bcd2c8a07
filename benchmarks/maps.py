"""Benchmark: wall time to build the engine and motor maps of one new design.

Goal (SPEC §10): ≤ 0.5 s. Each repetition perturbs the design so no cache is hit.
Run: `.venv/bin/python benchmarks/maps.py`.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

from hev_gym.components.etm import ETMDesign
from hev_gym.components.ice import ICEDesign
from hev_gym.core.constants import RPM_TO_RAD_S


def measure(repeats: int = 5) -> dict[str, float]:
    """Return median wall times [s] of the engine build, the motor build and their sum."""
    ice_t, etm_t = [], []
    for i in range(repeats):
        e = ICEDesign(displacement_cc=1500.0 + 37.0 * i)
        m = ETMDesign(outer_stator_radius_m=0.16 + 0.001 * i)
        t0 = time.perf_counter()
        e.build()
        t1 = time.perf_counter()
        m.build(max_shaft_speed_rad_s=7500 * RPM_TO_RAD_S, bus_voltage_V=600.0)
        t2 = time.perf_counter()
        ice_t.append(t1 - t0)
        etm_t.append(t2 - t1)
    ice, etm = statistics.median(ice_t), statistics.median(etm_t)
    return {"ice_build_wall_s": ice, "etm_build_wall_s": etm, "maps_build_wall_s": ice + etm}


if __name__ == "__main__":
    r = measure()
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        print(f"engine maps  {r['ice_build_wall_s']:.3f} s")
        print(f"motor maps   {r['etm_build_wall_s']:.3f} s")
        print(f"maps_build_wall_s {r['maps_build_wall_s']:.3f} s  (goal <= 0.5 s)")
