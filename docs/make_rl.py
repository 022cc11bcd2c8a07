"""Learned split agents on HEVCycle-v0: learning curves, the ablation and docs/rl.md.

    .venv/bin/python docs/make_rl.py RUNS        # evaluate RUNS/*.json cards, write the files below
    .venv/bin/python docs/make_rl.py --check     # exit 1 if docs/rl.md is stale

``RUNS`` holds the cards and models ``train.py`` wrote (the commands are in
``docs/results/commands.txt``), named ``GROUP_sSEED``: one group per algorithm or ablation
variant, one run per training seed. The script evaluates every model deterministically on
WLTC (trained) and on UDDS, HWFET and NEDC (never seen in training) with
:func:`hev_gym.envs.evaluate.run_episode`, corrects each run's SOC change at the η that
``hev-gym compare`` found for that cycle (the DP's marginal cost of charge, read from
``docs/results/CYCLE.json``, so the numbers sit beside the comparison tables), and writes

* ``docs/results/rl_cycle.json`` — every seed's result per cycle, the groups' mean ± std,
  A-ECMS on the same cycles, each run's training steps and wall time, the learning curves;
* ``docs/gallery/rl_learning_curves.png`` — WLTC's SOC-corrected fuel at each evaluation
  against env steps and against training wall time, mean ± std over seeds, per group;
* ``docs/rl.md`` — rendered from the JSON alone (``--check`` compares it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
OUT_JSON = RESULTS / "rl_cycle.json"
FIGURE = ROOT / "docs" / "gallery" / "rl_learning_curves.png"
PAGE = ROOT / "docs" / "rl.md"
CYCLES = ("WLTC", "UDDS", "HWFET", "NEDC")
LABELS = {
    "cycle_ppo_k2": "PPO, actions scaled ×2 (`--action-scale 2`, σ0 = e^−0.5)",
    "cycle_ppo": "PPO (soc_corrected reward, preview 10 s)",
    "cycle_sac": "SAC (soc_corrected reward, preview 10 s)",
    "cycle_ppo_charge_sustaining": "PPO, charge_sustaining reward (ablation)",
    "cycle_ppo_preview0": "PPO, no preview (ablation)",
    "cycle_ppo_k2_preview0": "PPO ×2, no preview (ablation)",
    "cycle_ppo_k2_preview30": "PPO ×2, preview 30 s (ablation)",
    "cycle_ppo_k2_charge_sustaining": "PPO ×2, charge_sustaining reward (ablation)",
}
"""The groups' names in the figure and the page, in the order shown (a group not listed is
shown by its name, after them)."""


def _ordered(groups: dict[str, Any]) -> dict[str, Any]:
    """Return the groups in :data:`LABELS`' order, the others after them by name."""
    rank = {name: i for i, name in enumerate(LABELS)}
    return {k: groups[k] for k in sorted(groups, key=lambda k: (rank.get(k, len(rank)), k))}


def _group(name: str) -> tuple[str, int]:
    stem, _, seed = name.rpartition("_s")
    return (stem, int(seed)) if seed.isdigit() else (name, 0)


def _eta(cycle: str) -> float:
    rows = json.loads((RESULTS / f"{cycle}.json").read_text())
    return float(rows[0]["soc_correction_efficiency"])


def _corrected(row: dict[str, Any], pack_J: float, eta: float) -> float:
    from hev_gym.kernels.objective import fuel_L_per_100km, soc_corrected_fuel_kg

    kg = soc_corrected_fuel_kg(row["fuel_g"] / 1000.0, row["soc_start"], row["soc_end"], pack_J, eta)
    return float(fuel_L_per_100km(kg, row["distance_m"]))


def _env(card: dict[str, Any], cycle: str) -> Any:
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids

    return gym.make("HEVCycle-v0", **{**card["env_kwargs"], "cycle": cycle})


def evaluate(runs: Path) -> dict[str, Any]:
    """Return the JSON of every run in ``runs`` on the four cycles (see the module doc)."""
    from hev_gym.agents.registry import make_policy
    from hev_gym.agents.sb3 import load_model

    from hev_gym.envs.evaluate import run_episode

    cards = sorted(runs.glob("*_s[0-9]*.json"))
    if not cards:
        raise SystemExit(f"make_rl.py: no GROUP_sSEED.json cards in {runs}")
    etas = {c: _eta(c) for c in CYCLES}
    out: dict[str, Any] = {"cycles": list(CYCLES), "soc_correction_efficiency": etas,
                           "aecms": {}, "groups": {}}
    for c in CYCLES:
        env = _env({"env_kwargs": {"preview_s": 10, "control": "split"}}, c)
        row, _ = run_episode(env, make_policy("aecms", env), seed=0)
        pack = float(env.unwrapped.design.battery.energy_J)
        out["aecms"][c] = {"soc_corrected_fuel_L_per_100km": _corrected(row, pack, etas[c]),
                           "delta_soc": row["soc_end"] - row["soc_start"]}
    for path in cards:
        card = json.loads(path.read_text())
        group, seed = _group(card["name"])
        g = out["groups"].setdefault(group, {"label": LABELS.get(group, group), "runs": []})
        run: dict[str, Any] = {
            "seed": seed, "name": card["name"], "algorithm": card["algorithm"],
            "env_kwargs": card["env_kwargs"], "hyperparameters": card["hyperparameters"],
            "timesteps": card["timesteps"], "training_wall_time_s": card["training_wall_time_s"],
            "saved_model": card["saved_model"], "cycles": {}, "curve": []}
        for c in CYCLES:
            env = _env(card, c)
            policy = load_model(path.with_suffix(".zip"), env)
            row, _ = run_episode(env, policy, seed=0)
            pack = float(env.unwrapped.design.battery.energy_J)
            run["cycles"][c] = {"completed": bool(row["completed"]),
                                "soc_corrected_fuel_L_per_100km": _corrected(row, pack, etas[c]),
                                "delta_soc": row["soc_end"] - row["soc_start"],
                                "speed_rmse_kmh": row.get("speed_rmse_kmh")}
            if c == "WLTC":
                dist = float(row["distance_m"])
                for h in card["evaluation"]["history"]:
                    full = {"fuel_g": h["fuel_g"], "soc_start": float(env.unwrapped.soc_init),
                            "soc_end": h["soc_end"], "distance_m": dist}
                    run["curve"].append({"timesteps": h["timesteps"], "wall_s": h.get("wall_s"),
                                         "soc_corrected_fuel_L_per_100km":
                                             _corrected(full, pack, etas[c])})
        g["runs"].append(run)
        print(f"make_rl.py: {card['name']}: " + ", ".join(
            f"{c} {run['cycles'][c]['soc_corrected_fuel_L_per_100km']:.3f}" for c in CYCLES),
            file=sys.stderr, flush=True)
    for g in out["groups"].values():
        g["runs"].sort(key=lambda r: r["seed"])
        g["mean"], g["std"], g["beats_aecms"] = {}, {}, {}
        for c in CYCLES:
            vals = [r["cycles"][c]["soc_corrected_fuel_L_per_100km"] for r in g["runs"]]
            g["mean"][c], g["std"][c] = float(np.mean(vals)), float(np.std(vals))
            g["beats_aecms"][c] = g["mean"][c] < out["aecms"][c]["soc_corrected_fuel_L_per_100km"]
    return out


def figure(data: dict[str, Any], path: Path = FIGURE) -> Path:
    """Draw WLTC's SOC-corrected fuel at each evaluation against env steps and wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for gi, g in enumerate(_ordered(data["groups"]).values()):
        color = f"C{gi}"
        curves = [r["curve"] for r in g["runs"] if r["curve"]]
        if not curves:
            continue
        for ax, key in zip(axes, ("timesteps", "wall_s"), strict=True):
            xs = [np.array([p[key] for p in cv], dtype=float) for cv in curves]
            ys = [np.array([p["soc_corrected_fuel_L_per_100km"] for p in cv]) for cv in curves]
            grid = np.linspace(min(x[0] for x in xs), max(x[-1] for x in xs), 80)
            stack = np.array([np.interp(grid, x, y, left=np.nan, right=np.nan)
                              for x, y in zip(xs, ys, strict=True)])
            seen = np.isfinite(stack).any(axis=0)  # each seed counts while it was running
            grid, stack = grid[seen], stack[:, seen]
            mean = np.nanmean(stack, axis=0)
            std = np.sqrt(np.nanmean((stack - mean) ** 2, axis=0))
            scale = 1e6 if key == "timesteps" else 60.0
            ax.plot(grid / scale, mean, color=color, label=f"{g['label']} (n={len(curves)})")
            ax.fill_between(grid / scale, mean - std, mean + std, color=color, alpha=0.2)
    ref = data["aecms"]["WLTC"]["soc_corrected_fuel_L_per_100km"]
    for ax in axes:
        ax.axhline(ref, color="k", ls="--", lw=1, label="A-ECMS")
        ax.grid(alpha=0.3)
    axes[0].set_xlabel("env steps [millions]")
    axes[1].set_xlabel("training wall time [min] (2-core machine)")
    axes[0].set_ylabel("WLTC SOC-corrected fuel [L/100 km]")
    axes[0].set_ylim(ref * 0.98, ref * 1.03)
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle("Learning curves on WLTC (deterministic evaluation; mean ± std over training seeds)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _cell(g: dict[str, Any], c: str) -> str:
    text = f"{g['mean'][c]:.3f} ± {g['std'][c]:.3f}"
    return f"**{text}**" if g["beats_aecms"][c] else text


def render(data: dict[str, Any]) -> str:
    """Return docs/rl.md from the JSON of :func:`evaluate`."""
    a = data["aecms"]
    lines = [
        "# Learned split agents on HEVCycle-v0",
        "",
        "<!-- generated by docs/make_rl.py from docs/results/rl_cycle.json: do not edit -->",
        "",
        "Every agent sets the power split u every second; the follower drives the pedal. All were",
        "trained on **WLTC only** and evaluated deterministically on WLTC and on UDDS, HWFET and",
        "NEDC, which no agent saw. Each figure is the SOC-corrected fuel [L/100 km] at the η",
        "`hev-gym compare` uses for that cycle (the DP's marginal cost of charge: "
        + ", ".join(f"{c} {data['soc_correction_efficiency'][c]:.3f}" for c in data["cycles"])
        + "), mean ± std over training seeds; **bold** beats A-ECMS.",
        "",
        "| agent | seeds | " + " | ".join(data["cycles"]) + " | steps | wall [min] |",
        "|---|---:|" + "---:|" * len(data["cycles"]) + "---:|---:|",
        "| A-ECMS | – | " + " | ".join(
            f"{a[c]['soc_corrected_fuel_L_per_100km']:.3f}" for c in data["cycles"]) + " | – | – |",
    ]
    for g in _ordered(data["groups"]).values():
        steps = np.mean([r["timesteps"] for r in g["runs"]])
        wall = np.mean([r["training_wall_time_s"] for r in g["runs"]]) / 60.0
        lines.append(f"| {g['label']} | {len(g['runs'])} | "
                     + " | ".join(_cell(g, c) for c in data["cycles"])
                     + f" | {steps / 1e6:.2f} M | {wall:.1f} |")
    lines += ["", "Each seed:", "",
              "| run | " + " | ".join(data["cycles"]) + " | steps | wall [min] | saved model |",
              "|---|" + "---:|" * len(data["cycles"]) + "---:|---:|---|"]
    for g in _ordered(data["groups"]).values():
        for r in g["runs"]:
            lines.append(f"| `{r['name']}` | " + " | ".join(
                f"{r['cycles'][c]['soc_corrected_fuel_L_per_100km']:.3f}" for c in data["cycles"])
                + f" | {r['timesteps'] / 1e6:.2f} M | {r['training_wall_time_s'] / 60:.1f} | "
                f"{r['saved_model']} |")
    lines += ["", "![learning curves](gallery/rl_learning_curves.png)", ""]
    return "\n".join(lines)


def page(data: dict[str, Any]) -> str:
    """Return docs/rl.md: the hand-written design notes (``docs/rl_notes.md``) and the tables."""
    notes = (ROOT / "docs" / "rl_notes.md").read_text() if (ROOT / "docs" / "rl_notes.md").exists() else ""
    return render(data) + ("\n" + notes if notes else "")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--check"]:
        data = json.loads(OUT_JSON.read_text())
        if PAGE.read_text() != page(data):
            print("make_rl.py: docs/rl.md is stale; run docs/make_rl.py --render", file=sys.stderr)
            return 1
        return 0
    if argv == ["--render"]:
        PAGE.write_text(page(json.loads(OUT_JSON.read_text())))
        return 0
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    data = evaluate(Path(argv[0]))
    OUT_JSON.write_text(json.dumps(data, indent=1) + "\n")
    figure(data)
    PAGE.write_text(page(data))
    print(f"make_rl.py: wrote {OUT_JSON.name}, {FIGURE.name}, {PAGE.name}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
