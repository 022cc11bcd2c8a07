"""Learned split agents on HEVCycle-v0 and HEVLap-v0: learning curves, the ablation and docs/rl.md.

    .venv/bin/python docs/make_rl.py RUNS        # evaluate RUNS/*.json cards, write the files below
    .venv/bin/python docs/make_rl.py --add RUNS  # evaluate RUNS's cycle groups into rl_cycle.json
    .venv/bin/python docs/make_rl.py --lap RUNS  # the lap agents (docs/results/rl_lap.json)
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

``--add RUNS`` evaluates only RUNS's cards and adds (or replaces) their groups in
``rl_cycle.json``. ``--lap RUNS`` reads the HEVLap-v0 cards of RUNS (their learning curves:
the training's own evaluations on ``reference``, point chassis) and each seed's results from
the track tables ``docs/results/{reference,random_1001,random_1002,random_1003}.json`` (the
``hev-gym compare`` rows of the seed group, on the default task and the MuJoCo chassis), and
writes ``docs/results/rl_lap.json`` and ``docs/gallery/rl_lap_learning_curves.png``.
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
LAP_JSON = RESULTS / "rl_lap.json"
LAP_FIGURE = ROOT / "docs" / "gallery" / "rl_lap_learning_curves.png"
LAP_TRACKS = ("reference", "random:1001", "random:1002", "random:1003")
LAP_BASELINES = ("dp", "aecms", "ecms", "rule", "const:0")
"""The baselines of the lap table (the best constant split, const:0, of the track tables)."""
LABELS = {
    "cycle_ppo_k2": "PPO, actions scaled ×2 (`--action-scale 2`, σ0 = e^−0.5)",
    "cycle_ppo": "PPO (soc_corrected reward, preview 10 s)",
    "cycle_sac": "SAC (soc_corrected reward, preview 10 s)",
    "cycle_ppo_charge_sustaining": "PPO, charge_sustaining reward (ablation)",
    "cycle_ppo_preview0": "PPO, no preview (ablation)",
    "cycle_ppo_k2_preview0": "PPO ×2, no preview (ablation)",
    "cycle_ppo_k2_preview30": "PPO ×2, preview 30 s (ablation)",
    "cycle_ppo_k2_charge_sustaining": "PPO ×2, charge_sustaining reward (ablation)",
    "cycle_ppo_k2_nopedal": "PPO ×2, without `follower_pedal` (ablation)",
    "lap_split_grid": "split, `lap_eq_ppo` distilled by DAgger (grid head)",
    "lap_ppo_plan": "PPO ×2, plan shaping (S = 3.5, K = 50), 16 tracks",
    "lap_ppo_k2": "PPO ×2, margin shaping at S = 3.5, 16 tracks",
    "lap_eq_ppo": "PPO, `equivalence` control (sets the ECMS's s; reported apart)",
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


def _track_file(track: str) -> Path:
    return RESULTS / f"{track.replace(':', '_')}.json"


def _gap_pct(ret: float, dp_ret: float) -> float:
    """Return how much worse [%] a return is than DP's (> 0: below DP; returns are < 0)."""
    return 100.0 * (dp_ret - ret) / abs(dp_ret)


def _curve(card: dict[str, Any]) -> list[dict[str, Any]]:
    """Return a card's evaluations (steps, wall time, return); a distilled student's count
    from the end of its teacher's training (its steps and wall time come on top)."""
    d = card.get("distillation") or {}
    steps0, wall0 = int(d.get("teacher_timesteps", 0)), float(d.get("teacher_training_wall_time_s", 0.0))
    return [{"timesteps": steps0 + h["timesteps"], "wall_s": wall0 + h["wall_s"],
             "return": h["return"], "completed": h["completed"]}
            for h in card["evaluation"]["history"]]


def evaluate_lap(runs: Path) -> dict[str, Any]:
    """Return the lap JSON of ``--lap`` (see the module doc) from ``runs``'s HEVLap-v0 cards
    and the track tables."""
    cards = [json.loads(p.read_text()) for p in sorted(runs.glob("*_s[0-9]*.json"))]
    cards = [c for c in cards if c.get("env_id") == "HEVLap-v0"]
    if not cards:
        raise SystemExit(f"make_rl.py: no HEVLap-v0 GROUP_sSEED.json cards in {runs}")
    tables = {t: json.loads(_track_file(t).read_text()) for t in LAP_TRACKS}
    members: dict[str, dict[str, dict[str, Any]]] = {}  # card name -> track -> row
    for t, rows in tables.items():
        for row in rows:
            for m in row.get("training_seeds", []):
                members.setdefault(Path(m["policy"]).stem, {})[t] = m
    keep = ("return", "completed", "failure", "fuel_g", "soc_end")
    out: dict[str, Any] = {
        "tracks": list(LAP_TRACKS),
        "baselines": {t: {r["policy"]: {k: r[k] for k in keep} for r in rows
                          if r["policy"] in LAP_BASELINES} for t, rows in tables.items()},
        "groups": {},
    }
    for card in cards:
        group, seed = _group(card["name"])
        seen = members.get(card["name"], {})
        missing = [t for t in LAP_TRACKS if t not in seen]
        if missing:
            raise SystemExit(f"make_rl.py: {card['name']} has no row in the track tables of "
                             f"{missing}; run the compare commands of docs/results/commands.txt")
        g = out["groups"].setdefault(group, {"label": LABELS.get(group, group), "runs": []})
        g["runs"].append({
            "seed": seed, "name": card["name"], "env_kwargs": card["env_kwargs"],
            "training_tracks": card.get("training_tracks"),
            "reward": card["reward"], "hyperparameters": card["hyperparameters"],
            "action_scale": card["action_scale"]["k"], "timesteps": card["timesteps"],
            "training_wall_time_s": card["training_wall_time_s"],
            "saved_model": card["saved_model"],
            "tracks": {t: {k: seen[t][k] for k in keep} for t in LAP_TRACKS},
            "curve_aecms_return": card["evaluation"]["aecms"]["return"],
            "curve": _curve(card),
        })
    for g in out["groups"].values():
        g["runs"].sort(key=lambda r: r["seed"])
        g["mean"], g["std"], g["beats_aecms"], g["gap_to_dp_pct"] = {}, {}, {}, {}
        for t in LAP_TRACKS:
            vals = [r["tracks"][t]["return"] for r in g["runs"]]
            g["mean"][t], g["std"][t] = float(np.mean(vals)), float(np.std(vals))
            base = out["baselines"][t]
            g["beats_aecms"][t] = g["mean"][t] > base["aecms"]["return"]
            g["gap_to_dp_pct"][t] = _gap_pct(g["mean"][t], base["dp"]["return"])
    return out


def lap_figure(data: dict[str, Any], path: Path = LAP_FIGURE) -> Path:
    """Draw the lap agents' return on ``reference`` (point chassis) at each evaluation
    against env steps and wall time, with A-ECMS's on the same env."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    refs = []
    for gi, g in enumerate(_ordered(data["groups"]).values()):
        _bands(axes, g, "return", f"C{gi}")
        refs += [r["curve_aecms_return"] for r in g["runs"]]
    ref = float(np.mean(refs))
    return _finish(fig, axes, ref, "return on reference (point chassis) [g]",
                   (ref * 1.12, ref * 0.96), "lower right",
                   "Learning curves on the endurance stint (deterministic evaluation; mean ± std "
                   "over training seeds)", path)


def render_lap(data: dict[str, Any]) -> str:
    """Return the HEVLap-v0 part of docs/rl.md from the JSON of :func:`evaluate_lap`."""
    tracks = data["tracks"]
    lines = [
        "# Learned split agents on HEVLap-v0",
        "",
        "<!-- generated by docs/make_rl.py from docs/results/rl_lap.json: do not edit -->",
        "",
        "The endurance stint (the default task: 20 km at a 50 km/h pace cap, failing below",
        "SOC_init − 0.05), scored by the env's own return [g] (higher is better), one",
        "deterministic episode on the MuJoCo chassis, from the `hev-gym compare` track tables.",
        "The split agents set the split every 0.1 s; the `equivalence` agents set the",
        "ECMS's s every 0.1 s and the ECMS (22) splits (a learned A-ECMS, reported apart: it",
        "does not stand in for a split agent). All were trained on the point chassis on",
        "`reference` and `random:1`–`15`; `random:1001`–`1003` are unseen. Mean ± std over",
        "training seeds; **bold** beats A-ECMS; the last columns give how far below DP's return",
        "each is [%] (negative: above it; DP's grid stops 0.005 above the floor).",
        "",
        "| policy | " + " | ".join(tracks) + " | " + " | ".join(f"gap to DP, {t}" for t in tracks)
        + " |",
        "|---|" + "---:|" * (2 * len(tracks)),
    ]
    names = {"dp": "DP", "aecms": "A-ECMS", "ecms": "ECMS (tuned to end 0.01 above the floor)",
             "rule": "rule-based", "const:0": "const:0 (the best constant)"}
    for p in LAP_BASELINES:
        base = [data["baselines"][t][p] for t in tracks]
        dp = [data["baselines"][t]["dp"]["return"] for t in tracks]
        lines.append(f"| {names[p]} | " + " | ".join(
            f"{b['return']:.1f}" + ("" if b["completed"] else f" ({b['failure']})") for b in base)
            + " | " + " | ".join(f"{_gap_pct(b['return'], d):+.2f} %"
                                 for d, b in zip(dp, base, strict=True)) + " |")
    for g in _ordered(data["groups"]).values():
        cells = []
        for t in tracks:
            text = f"{g['mean'][t]:.1f} ± {g['std'][t]:.1f}"
            cells.append(f"**{text}**" if g["beats_aecms"][t] else text)
        lines.append(f"| {g['label']} ({len(g['runs'])} seeds) | " + " | ".join(cells) + " | "
                     + " | ".join(f"{g['gap_to_dp_pct'][t]:+.2f} %" for t in tracks) + " |")
    lines += ["", "Each seed (return [g]; a failed stint names its failure):", "",
              "| run | " + " | ".join(tracks) + " | steps | wall [min] | saved model |",
              "|---|" + "---:|" * len(tracks) + "---:|---:|---|"]
    for g in _ordered(data["groups"]).values():
        for r in g["runs"]:
            cells = [f"{r['tracks'][t]['return']:.1f}" + (
                "" if r["tracks"][t]["completed"] else f" ({r['tracks'][t]['failure']})")
                for t in tracks]
            lines.append(f"| `{r['name']}` | " + " | ".join(cells)
                         + f" | {r['timesteps'] / 1e6:.2f} M | {r['training_wall_time_s'] / 60:.1f} | "
                         f"{r['saved_model']} |")
    lines += ["", "![lap learning curves](gallery/rl_lap_learning_curves.png)", ""]
    return "\n".join(lines)


def figure(data: dict[str, Any], path: Path = FIGURE) -> Path:
    """Draw WLTC's SOC-corrected fuel at each evaluation against env steps and wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for gi, g in enumerate(_ordered(data["groups"]).values()):
        _bands(axes, g, "soc_corrected_fuel_L_per_100km", f"C{gi}")
    ref = data["aecms"]["WLTC"]["soc_corrected_fuel_L_per_100km"]
    return _finish(fig, axes, ref, "WLTC SOC-corrected fuel [L/100 km]", (ref * 0.98, ref * 1.03),
                   "upper right",
                   "Learning curves on WLTC (deterministic evaluation; mean ± std over training seeds)",
                   path)


def _finish(fig: Any, axes: Any, ref: float, ylabel: str, ylim: tuple[float, float],
            legend: str, title: str, path: Path) -> Path:
    """Draw A-ECMS's line ``ref`` on both learning-curve panels, label them and save to
    ``path``."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.axhline(ref, color="k", ls="--", lw=1, label="A-ECMS")
        ax.grid(alpha=0.3)
    axes[0].set_xlabel("env steps [millions]")
    axes[1].set_xlabel("training wall time [min] (2-core machine)")
    axes[0].set_ylabel(ylabel)
    axes[0].set_ylim(*ylim)
    axes[1].legend(fontsize=7, loc=legend)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _bands(axes: Any, g: dict[str, Any], value: str, color: str) -> None:
    """Plot group ``g``'s learning curves (``value`` at each evaluation) against env steps
    (``axes[0]``) and training wall time (``axes[1]``): mean ± std over its seeds, each seed
    counting while it ran."""
    curves = [r["curve"] for r in g["runs"] if r["curve"]]
    if not curves:
        return
    for ax, key in zip(axes, ("timesteps", "wall_s"), strict=True):
        xs = [np.array([p[key] for p in cv], dtype=float) for cv in curves]
        ys = [np.array([p[value] for p in cv], dtype=float) for cv in curves]
        grid = np.linspace(min(x[0] for x in xs), max(x[-1] for x in xs), 80)
        stack = np.array([np.interp(grid, x, y, left=np.nan, right=np.nan)
                          for x, y in zip(xs, ys, strict=True)])
        seen = np.isfinite(stack).any(axis=0)
        grid, stack = grid[seen], stack[:, seen]
        mean = np.nanmean(stack, axis=0)
        std = np.sqrt(np.nanmean((stack - mean) ** 2, axis=0))
        scale = 1e6 if key == "timesteps" else 60.0
        ax.plot(grid / scale, mean, color=color, label=f"{g['label']} (n={len(curves)})")
        ax.fill_between(grid / scale, mean - std, mean + std, color=color, alpha=0.2)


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
    """Return docs/rl.md: the cycle's tables, the lap's (``rl_lap.json``, when there is one)
    and the hand-written design notes (``docs/rl_notes.md``)."""
    notes = (ROOT / "docs" / "rl_notes.md").read_text() if (ROOT / "docs" / "rl_notes.md").exists() else ""
    lap = render_lap(json.loads(LAP_JSON.read_text())) if LAP_JSON.exists() else ""
    return render(data) + ("\n" + lap if lap else "") + ("\n" + notes if notes else "")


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
    if len(argv) == 2 and argv[0] == "--lap":
        lap = evaluate_lap(Path(argv[1]))
        LAP_JSON.write_text(json.dumps(lap, indent=1) + "\n")
        lap_figure(lap)
        PAGE.write_text(page(json.loads(OUT_JSON.read_text())))
        print(f"make_rl.py: wrote {LAP_JSON.name}, {LAP_FIGURE.name}, {PAGE.name}", file=sys.stderr)
        return 0
    if len(argv) == 2 and argv[0] == "--add":
        data = json.loads(OUT_JSON.read_text())
        new = evaluate(Path(argv[1]))
        data["groups"].update(new["groups"])
        OUT_JSON.write_text(json.dumps(data, indent=1) + "\n")
        figure(data)
        PAGE.write_text(page(data))
        print(f"make_rl.py: added {', '.join(new['groups'])} to {OUT_JSON.name}", file=sys.stderr)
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
