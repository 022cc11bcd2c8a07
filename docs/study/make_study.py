"""Reproduce the Part III study: write docs/study/results.json and the figures (docs/study.md quotes them).

Usage (after the `hev-gym optimize` runs on the point chassis, one directory per parameter set):
    for a in 0.01 1 100; do
      hev-gym optimize --alpha $a --params thesis125_battery_driver --generations 60 --chassis point \
          --workers 2 --seed 1 --out OUT/thesis125_battery_driver/a$a
      hev-gym optimize --alpha $a --params thesis125 --generations 60 --chassis point \
          --workers 2 --seed 1 --out OUT/thesis125/a$a
    done
    python docs/study/make_study.py OUT
Each winner (best.toml) is re-evaluated on the MuJoCo chassis with A-ECMS, its embedded powers
and masses come from `hev-gym info`, its performance from `hev-gym perf`. The rows of the first
study (thesis125, 12 generations, 2026-12-12) are kept in results.json under "thesis125_g12".
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from hev_gym.agents.registry import make_policy  # noqa: E402

import hev_gym  # noqa: E402, F401
from hev_gym.analysis.performance import run_performance  # noqa: E402
from hev_gym.components.vehicle import load_vehicle  # noqa: E402
from hev_gym.design.evaluate import make_lap_env  # noqa: E402
from hev_gym.envs.evaluate import run_episode  # noqa: E402

ALPHAS = (0.01, 1.0, 100.0)
THESIS = {  # Part III: T15/T19/T23 powers, lap times, energies, Fig. 84/91/98 masses (powertrain)
    0.01: {"name": "sport (T24)", "lap_time_s": 43.936, "energy_MJ": 12.231, "ice_kW": 129.4, "etm_kW": 108.86},
    1.0: {"name": "neutral (T20)", "lap_time_s": 49.795, "energy_MJ": 10.893, "ice_kW": 71.91, "etm_kW": 168.18},
    100.0: {"name": "eco (T16)", "lap_time_s": 65.795, "energy_MJ": 5.81, "ice_kW": 22.44, "etm_kW": 224.41},
}


SETS = ("thesis125_battery_driver", "thesis125")
"""The parameter sets of the runs, the first one the study's main run."""


def evaluate(run_dir: Path, a: float) -> dict:
    """Return the row of one winner: its MuJoCo lap, embedded powers, masses and performance."""
    design = load_vehicle(run_dir / "best.toml")
    v = design.build()
    info = v.info()
    env = make_lap_env(design, a, "mujoco", "reference")  # the design loop's own scoring env
    lap, _ = run_episode(env, make_policy("aecms", env), seed=0)
    point = json.loads((run_dir / "best.json").read_text())
    perf = {k: (float(x) if math.isfinite(x) else None) for k, x in run_performance(v).items()}
    names = list(point["best"]["params"])
    return {
        "alpha": a,
        "lap_time_s": lap["lap_time_s"],
        "energy_MJ": lap["energy_MJ"],
        "FO_mujoco": lap["FO"],
        "completed_mujoco": lap["completed"],
        "point_chassis": {k: point["best"].get(k) for k in ("FO", "lap_time_s", "energy_MJ", "completed")},
        "base_FO_point": point.get("base_FO"),
        "stop_reason": point.get("stop_reason"),
        "generations_run": point.get("generations_run"),
        "ice_max_power_kW": info["ice"]["max_power_kW"],
        "etm_max_power_kW": info["etm"]["max_power_kW"],
        "mass_kg": info["mass_kg"]["total"],
        "mass_split_kg": info["mass_kg"],
        "parameters": {p: design.get(p) for p in names},
        "performance": perf,
        "thesis": THESIS[a],
    }


def main(out_root: str) -> None:
    root = Path(out_root)
    here = Path(__file__).parent
    old = json.loads((here / "results.json").read_text())
    first = old["runs"]["thesis125_g12"] if isinstance(old, dict) else old
    runs = {name: [evaluate(root / name / f"a{a:g}", a) for a in ALPHAS] for name in SETS}
    runs["thesis125_g12"] = first
    # the thesis's own optima (T16/T20/T24 as bundled) scored by the same loop at their α
    own = {}
    for a, name in zip(ALPHAS, ("thesis_sport", "thesis_neutral", "thesis_eco"), strict=True):
        design = load_vehicle(name)
        own[name] = {"alpha": a}
        for chassis in ("point", "mujoco"):
            env = make_lap_env(design, a, chassis, "reference")
            lap, _ = run_episode(env, make_policy("aecms", env), seed=0)
            own[name][chassis] = {k: lap[k] for k in ("FO", "lap_time_s", "energy_MJ", "completed")}
        info = design.build().info()
        own[name] |= {"ice_max_power_kW": info["ice"]["max_power_kW"], "etm_max_power_kW": info["etm"]["max_power_kW"],
                      "mass_kg": info["mass_kg"]["total"]}
    rows = runs[SETS[0]]
    results = {"runs": runs, "thesis_vehicles": own, "note": "thesis125_battery_driver and thesis125: 60 generations, seed 1, point "
               "chassis, A-ECMS, reference track; thesis125_g12: the first study (12 generations, 2026-12-12)"}
    (here / "results.json").write_text(json.dumps(results, indent=2, default=float))

    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    markers = {"thesis125_battery_driver": "o", "thesis125": "^", "thesis125_g12": "v"}
    colors = {0.01: "tab:red", 1.0: "tab:green", 100.0: "tab:blue"}
    for name, set_rows in runs.items():
        for r in set_rows:
            ax.plot(r["energy_MJ"], r["lap_time_s"], markers[name], color=colors[r["alpha"]], ms=8,
                    mfc=colors[r["alpha"]] if name == SETS[0] else "none", label=f"{name} α={r['alpha']:g}")
    for a, t in THESIS.items():
        ax.plot(t["energy_MJ"], t["lap_time_s"], "s", color=colors[a], mfc="none", ms=10, mew=2,
                label=f"thesis {t['name']}")
    for name, r in own.items():
        ax.plot(r["mujoco"]["energy_MJ"], r["mujoco"]["lap_time_s"], "D", color=colors[r["alpha"]], ms=8,
                mfc="none", mew=2, label=f"{name} on our model")
    ax.set_xlabel("lap energy Et + Ee [MJ]")
    ax.set_ylabel("lap time [s]")
    ax.legend(fontsize=6, ncol=2)
    ax.set_title("Lap time vs energy of the optimised vehicles (MuJoCo re-evaluation)")
    fig.tight_layout()
    fig.savefig(here / "lap_time_vs_energy.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    short = {"thesis125_battery_driver": "+bat/drv", "thesis125": "(125) G60", "thesis125_g12": "(125) G12"}
    groups = []  # per α: the thesis's vehicle, then each run's winner
    for a in ALPHAS:
        t = THESIS[a]
        groups.append((f"thesis {t['name'].split()[0]}", t["ice_kW"], t["etm_kW"]))
        for name in (SETS[0], SETS[1], "thesis125_g12"):
            r = next(r for r in runs[name] if r["alpha"] == a)
            groups.append((f"{short[name]} α={a:g}", r["ice_max_power_kW"], r["etm_max_power_kW"]))
    x = range(len(groups))
    ax.bar([i - 0.2 for i in x], [g[1] for g in groups], 0.4, label="ICE")
    ax.bar([i + 0.2 for i in x], [g[2] for g in groups], 0.4, label="ETM")
    ax.set_xticks(list(x), [g[0] for g in groups], rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("max power [kW]")
    ax.legend()
    ax.set_title("Embedded powers: thesis (T15/T19/T23) and the optimised vehicles")
    fig.tight_layout()
    fig.savefig(here / "embedded_powers.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    keys = ["ice", "gearbox", "etm", "battery", "fuel", "differential", "brakes"]
    bottom = [0.0] * len(rows)
    for k in keys:
        vals = [r["mass_split_kg"][k] for r in rows]
        ax.bar([f"α={r['alpha']:g}" for r in rows], vals, bottom=bottom, label=k)
        bottom = [b + v for b, v in zip(bottom, vals, strict=False)]
    ax.set_ylabel("powertrain mass [kg]")
    ax.legend(fontsize=7)
    ax.set_title(f"Powertrain mass split of the optimised vehicles ({SETS[0]})")
    fig.tight_layout()
    fig.savefig(here / "mass_split.png", dpi=110)
    plt.close(fig)
    print(json.dumps({name: [{k: r[k] for k in ("alpha", "lap_time_s", "energy_MJ", "ice_max_power_kW",
                                                 "etm_max_power_kW", "mass_kg", "parameters")} for r in set_rows]
                      for name, set_rows in runs.items()}, indent=1, default=float))


if __name__ == "__main__":
    main(sys.argv[1])
