"""Write ``powertrain_reference.npz``: frozen powertrain steps of the bundled vehicles.

The file pins the powertrain step, A-ECMS and the shift schedule to the values of the
vectorised numpy implementation of ``hev_gym.sim.powertrain`` (``solve``, ``aecms_split`` and
``Gearbox.select_gear`` as of hev-gym commit dec32df, before the runtime moved to the
compiled kernel), on random states of each bundled vehicle: ``tests/test_kernel_reference.py``
checks the kernel against it. Run it again only to re-pin after a deliberate physics change,
with the reason in the commit message.

    .venv/bin/python tests/data/make_powertrain_reference.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.powertrain import LOSS_NAMES, aecms_split, solve

VEHICLES = ("thesis_neutral", "thesis_sport", "thesis_example")
N_STATES = 300
FIELDS = (
    "shaft_speed_rad_s", "engine_speed_rad_s", "engine_on", "throttle", "motor_load",
    "engine_torque_Nm", "motor_torque_Nm", "axle_torque_Nm", "demand_Nm", "thermal_max_Nm",
    "electric_max_Nm", "electric_min_Nm", "front_brake_per_wheel_Nm", "rear_brake_per_wheel_Nm",
    "regen_axle_Nm", "fuel_rate_kg_s", "bus_power_W", "battery_power_W", "battery_current_A",
    "electrochemical_power_W", "soc_next",
)


def states(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Return n random powertrain inputs (every gear, launch to top speed, both pedals)."""
    braking = rng.random(n) < 0.3
    return {
        "gear": rng.integers(1, 7, n),
        "wheel_speed_rad_s": rng.uniform(0.0, 200.0, n),
        "throttle_pedal": np.where(braking, 0.0, rng.uniform(0.0, 1.0, n)),
        "brake_pedal": np.where(braking, rng.uniform(0.01, 1.0, n), 0.0),
        "split": rng.uniform(-1.0, 1.0, n),
        "soc": rng.uniform(0.22, 0.88, n),
        "s": rng.uniform(1.5, 4.0, n),
    }


def main() -> None:
    out: dict[str, np.ndarray] = {"fields": np.array(FIELDS), "losses": np.array(LOSS_NAMES)}
    rng = np.random.default_rng(20261216)
    for name in VEHICLES:
        v = load_vehicle(name).build()
        st = states(rng, N_STATES)
        f = solve(v, gear=st["gear"], wheel_speed_rad_s=st["wheel_speed_rad_s"],
                  throttle_pedal=st["throttle_pedal"], brake_pedal=st["brake_pedal"],
                  split=st["split"], soc=st["soc"], dt_s=0.1)
        flows = np.column_stack([np.asarray(getattr(f, k), dtype=float) for k in FIELDS])
        losses = np.column_stack([np.asarray(f.losses_W[k], dtype=float) for k in LOSS_NAMES])
        u = [aecms_split(v, gear=int(g), wheel_speed_rad_s=float(w), throttle_pedal=float(k),
                         soc=float(s), s=float(e), dt_s=0.1)
             for g, w, k, s, e in zip(st["gear"], st["wheel_speed_rad_s"], st["throttle_pedal"],
                                      st["soc"], st["s"], strict=True)]
        gears = v.gearbox.select_gear(st["gear"], v.design.differential.ratio * st["wheel_speed_rad_s"],
                                      st["throttle_pedal"], st["brake_pedal"])
        for k, x in st.items():
            out[f"{name}/{k}"] = x
        out[f"{name}/flows"] = flows
        out[f"{name}/losses_W"] = losses
        out[f"{name}/aecms_split"] = np.array(u)
        out[f"{name}/scheduled_gear"] = np.asarray(gears)
    path = Path(__file__).with_name("powertrain_reference.npz")
    np.savez_compressed(path, **out)
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
