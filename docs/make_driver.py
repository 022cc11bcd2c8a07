"""The racing driver's study: lap time against kv, and the three Part III vehicles beside the
thesis's tables (T18/T22/T26), one lap of the thesis task each.

    .venv/bin/python docs/make_driver.py        # writes docs/results/driver.json and
                                                # docs/gallery/kv_sweep.png, docs/gallery/pedal.png

``docs/make_results.py`` renders the JSON into the README. Every lap: HEVLap-v0,
``objective="thesis"``, A-ECMS, the reference track, MuJoCo chassis.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT_JSON = ROOT / "docs" / "results" / "driver.json"
GALLERY = ROOT / "docs" / "gallery"
KV = (0.5, 0.75, 1.0, 1.3, 1.5, 2.0, 3.0, 5.0)
VEHICLES = ("thesis_eco", "thesis_neutral", "thesis_sport")
THESIS = {  # Part III, its own track: lap time [s] and total energy [MJ] (T18/T22/T26)
    "thesis_eco": (65.8, 5.81),
    "thesis_neutral": (49.8, 10.89),
    "thesis_sport": (43.9, 12.23),
}


def lap(vehicle, chassis: str = "mujoco"):
    import gymnasium as gym
    from hev_gym.agents.registry import make_policy

    import hev_gym  # noqa: F401 - registers the env ids
    from hev_gym.envs.evaluate import run_episode

    env = gym.make("HEVLap-v0", vehicle=vehicle, chassis=chassis, objective="thesis")
    row, trace = run_episode(env, make_policy("aecms", env), seed=0)
    return row, trace, env


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hev_gym.components.vehicle import load_vehicle

    sweep = []
    for kv in KV:
        row, _, _ = lap(load_vehicle("thesis_neutral", **{"driver.kv_per_s": kv}))
        sweep.append({"kv_per_s": kv, "lap_time_s": row["lap_time_s"], "completed": row["completed"],
                      "braking_time_fraction": row["braking_time_fraction"],
                      "pedal_reversals": row["pedal_reversals"], "energy_MJ": row["energy_MJ"]})
        print(f"kv {kv}: {row['lap_time_s']} s", flush=True)
    vehicles = []
    for name in VEHICLES:
        row, trace, env = lap(name)
        t, e = THESIS[name]
        vehicles.append({"vehicle": name, "lap_time_s": row["lap_time_s"], "energy_MJ": row["energy_MJ"],
                         "fuel_g": row["fuel_g"], "braking_time_fraction": row["braking_time_fraction"],
                         "pedal_reversals": row["pedal_reversals"], "thesis_lap_time_s": t,
                         "thesis_energy_MJ": e, "kv_per_s": env.unwrapped.design.driver.kv_per_s})
        if name == "thesis_neutral":
            from hev_gym.analysis import plots

            tmp = GALLERY / "_pedal"
            paths = plots.lap_figures(env, trace, tmp, prefix="lap")
            (tmp / "lap_pedal.png").replace(GALLERY / "pedal.png")
            for p in paths:
                Path(p).unlink(missing_ok=True)
            tmp.rmdir()
    OUT_JSON.write_text(json.dumps({"kv_sweep": sweep, "vehicles": vehicles}, indent=2) + "\n")

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r["kv_per_s"] for r in sweep], [r["lap_time_s"] for r in sweep], "o-")
    ax.set_xscale("log")
    ax.set_xticks(KV, [f"{k:g}" for k in KV])
    ax.set_xlabel("kv [1/s] (15)")
    ax.set_ylabel("lap time [s]")
    ax.set_title("thesis_neutral, reference track, A-ECMS (MuJoCo)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(GALLERY / "kv_sweep.png", dpi=90)
    print(f"wrote {OUT_JSON.relative_to(ROOT)}, docs/gallery/kv_sweep.png, docs/gallery/pedal.png")
    return 0 if all(np.isfinite(r["lap_time_s"] or np.nan) for r in sweep) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
