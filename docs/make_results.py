"""Write the README's Results tables from the stored ``hev-gym compare --json`` outputs.

    .venv/bin/python docs/make_results.py            # rewrite the block in README.md
    .venv/bin/python docs/make_results.py --check    # exit 1 if README.md is stale

The JSON files in ``docs/results/`` are exactly what ``hev-gym compare ... --json`` printed
(the command of each is in ``docs/results/commands.txt``); ``tests/test_docs.py`` checks
that the README's tables are the ones this script renders from them, so the README shows
what ``hev-gym compare`` measured, not hand-copied numbers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
ORDER = ("WLTC", "UDDS", "HWFET", "NEDC")
TRACKS = ("reference", "random_1001", "random_1002", "random_1003")
"""The stored track comparisons (HEVLap-v0's default task), rendered after the cycles."""


def _name(policy: str) -> str:
    parts = policy.split("+")
    if len(parts) > 1:  # one model per training seed, one row of their mean
        stems = [Path(p).stem for p in parts]
        return f"`{stems[0].rsplit('_s', 1)[0]}` (learned, {len(parts)} training seeds, mean ± std)"
    return f"`{Path(policy).stem}` (learned)" if policy.endswith(".zip") else f"`{policy}`"


def _corrected(r: dict) -> str:
    """The SOC-corrected fuel, with its std over training seeds where the row has several."""
    text = f"{r['soc_corrected_fuel_L_per_100km']:.3f}"
    if r.get("n_training_seeds"):
        text += f" ± {r['soc_corrected_fuel_L_per_100km_std']:.3f}"
    return text


def _return(r: dict) -> str:
    """The env's return, with its std over training seeds where the row has several."""
    text = f"{r['return']:.1f}"
    if r.get("n_training_seeds"):
        text += f" ± {r['return_std']:.1f}"
    return text


def _fmt(x, spec: str) -> str:
    return "–" if x is None else format(x, spec)


def _track(rows: list[dict]) -> list[str]:
    """Return the markdown of one stored track comparison (ranked by the env's return)."""
    r0 = rows[0]
    laps = r0.get("laps")
    parts = [
        f"**{r0['vehicle']} on track `{r0['track']}`** (HEVLap-v0, `{r0.get('objective')}` task, "
        f"{laps} laps, MuJoCo), ranked by the env's return; SOC corrected at "
        f"η = {r0['soc_correction_efficiency']:.3f} ({r0['soc_correction_source']})",
        "",
        "| rank | policy | return | fuel g | ΔSOC | SOC-corrected L/100 km | gap to DP % | time s | status |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for i, r in enumerate(rows, start=1):
        status = "completed" if r["completed"] else r["failure"]
        parts.append(
            f"| {i} | {_name(r['policy'])} | {_return(r)} | {r['fuel_g']:.1f} | "
            f"{r['soc_end'] - r['soc_start']:+.4f} | {_corrected(r)} | "
            f"{_fmt(r['gap_to_dp_pct'], '+.2f')} | {r['sim_s']:.1f} | {status} |"
        )
    parts.append("")
    return parts


def _cycle(rows: list[dict]) -> list[str]:
    """Return the markdown of one stored cycle comparison (ranked by the env's return)."""
    r0 = rows[0]
    parts = [
        f"**{r0['vehicle']} on cycle {r0['cycle']}** (HEVCycle-v0, `{r0.get('objective', 'charge_sustaining')}` "
        f"reward), ranked by the env's return; SOC corrected at "
        f"η = {r0['soc_correction_efficiency']:.3f} ({r0['soc_correction_source']})",
        "",
        "| rank | policy | return | fuel g | SOC end | SOC-corrected L/100 km | gap to DP % | vs DP at the same final SOC % |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    ranked = sorted(rows, key=lambda r: -r["return"])
    for i, r in enumerate(ranked, start=1):
        parts.append(
            f"| {i} | {_name(r['policy'])} | {_return(r)} | {r['fuel_g']:.1f} | "
            f"{r['soc_end']:.4f} | {_corrected(r)} | {_fmt(r['gap_to_dp_pct'], '+.2f')} | "
            f"{_fmt(r.get('gap_to_dp_bound_pct'), '+.2f')} |"
        )
    parts.append("")
    return parts


def _driver() -> list[str]:
    """Return the markdown of the racing driver's study (``docs/make_driver.py``)."""
    path = RESULTS / "driver.json"
    if not path.exists():
        return []
    d = json.loads(path.read_text())
    out = [
        "**The racing driver** (`docs/make_driver.py`): one lap of the thesis task, A-ECMS, "
        "reference track, MuJoCo. Lap time against kv (15), thesis_neutral "
        "(![kv sweep](docs/gallery/kv_sweep.png)):",
        "",
        "| kv 1/s | " + " | ".join(f"{r['kv_per_s']:g}" for r in d["kv_sweep"]) + " |",
        "|---|" + "---:|" * len(d["kv_sweep"]),
        "| lap s | " + " | ".join(_fmt(r["lap_time_s"], ".2f") for r in d["kv_sweep"]) + " |",
        "",
        "The three Part III vehicles beside the thesis's T18/T22/T26 (the thesis drove its own, "
        "unpublished track, so only the ordering compares):",
        "",
        "| vehicle | kv 1/s | lap s | thesis lap s | energy MJ | thesis energy MJ | braking % | pedal reversals |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in d["vehicles"]:
        out.append(
            f"| `{r['vehicle']}` | {r['kv_per_s']:g} | {_fmt(r['lap_time_s'], '.2f')} | "
            f"{r['thesis_lap_time_s']:.1f} | {r['energy_MJ']:.2f} | {r['thesis_energy_MJ']:.2f} | "
            f"{100 * r['braking_time_fraction']:.0f} | {r['pedal_reversals']} |"
        )
    out.append("")
    return out


def render() -> str:
    """Return the markdown of every stored comparison: the cycles in :data:`ORDER`, then the
    tracks of :data:`TRACKS`."""
    parts = []
    for stem in TRACKS:
        path = RESULTS / f"{stem}.json"
        if path.exists():
            parts += _track(json.loads(path.read_text()))
    for stem in ORDER:
        path = RESULTS / f"{stem}.json"
        if path.exists():
            parts += _cycle(json.loads(path.read_text()))
    parts += _driver()
    parts += _agents()
    return "\n".join(parts).rstrip() + "\n"


def _agents() -> list[str]:
    """Return the markdown of the learned cycle agents (``docs/make_rl.py`` → rl_cycle.json)."""
    path = RESULTS / "rl_cycle.json"
    if not path.exists():
        return []
    r = json.loads(path.read_text())
    cycles = r["cycles"]
    out = [
        "**Learned split agents** on HEVCycle-v0 ([docs/rl.md](docs/rl.md), `docs/make_rl.py`): "
        "trained on WLTC only, SOC-corrected L/100 km at each cycle's η above, mean ± std over "
        "training seeds; **bold** beats A-ECMS.",
        "",
        "| agent | seeds | " + " | ".join(f"{c}{' (trained)' if c == 'WLTC' else ' (unseen)'}"
                                         for c in cycles) + " |",
        "|---|---:|" + "---:|" * len(cycles),
        "| A-ECMS | – | " + " | ".join(
            f"{r['aecms'][c]['soc_corrected_fuel_L_per_100km']:.3f}" for c in cycles) + " |",
    ]
    for g in r["groups"].values():
        cells = []
        for c in cycles:
            text = f"{g['mean'][c]:.3f} ± {g['std'][c]:.3f}"
            cells.append(f"**{text}**" if g["beats_aecms"][c] else text)
        out.append(f"| {g['label']} | {len(g['runs'])} | " + " | ".join(cells) + " |")
    out.append("")
    return out


def updated_readme(text: str) -> str:
    """Return the README text with its results block re-rendered."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"README.md has no {BEGIN} ... {END} block")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{render()}{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    readme = ROOT / "README.md"
    text = readme.read_text()
    new = updated_readme(text)
    if "--check" in argv:
        if new != text:
            print("README.md results are stale: run python docs/make_results.py", file=sys.stderr)
            return 1
        return 0
    readme.write_text(new)
    print(f"wrote the results block of {readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
