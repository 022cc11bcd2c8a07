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
ORDER = ("WLTC", "UDDS", "HWFET", "NEDC", "reference")


def _name(policy: str) -> str:
    return f"`{Path(policy).stem}` (learned)" if policy.endswith(".zip") else f"`{policy}`"


def _fmt(x, spec: str) -> str:
    return "–" if x is None else format(x, spec)


def render() -> str:
    """Return the markdown of every stored comparison, in :data:`ORDER`."""
    parts = []
    for stem in ORDER:
        path = RESULTS / f"{stem}.json"
        if not path.exists():
            continue
        rows = json.loads(path.read_text())
        lap = "track" in rows[0]
        where = f"track `{stem}` (HEVLap-v0, MuJoCo)" if lap else f"cycle {stem} (HEVCycle-v0)"
        eta = rows[0].get("soc_correction_efficiency")
        src = rows[0].get("soc_correction_source")
        parts.append(f"**{rows[0]['vehicle']} on {where}**, SOC corrected at η = {eta:.3f} ({src})")
        parts.append("")
        head = "| policy | fuel g | SOC end | SOC-corrected L/100 km | gap to DP % |"
        sep = "|---|---:|---:|---:|---:|"
        if lap:
            head += " lap time s | FO |"
            sep += "---:|---:|"
        else:
            head += " vs DP at the same final SOC % |"
            sep += "---:|"
        parts += [head, sep]
        for r in rows:
            line = (
                f"| {_name(r['policy'])} | {r['fuel_g']:.1f} | {r['soc_end']:.4f} | "
                f"{r['soc_corrected_fuel_L_per_100km']:.3f} | {_fmt(r['gap_to_dp_pct'], '+.2f')} |"
            )
            if lap:
                line += f" {_fmt(r.get('lap_time_s'), '.2f')} | {r['FO']:.2f} |"
            else:
                line += f" {_fmt(r.get('gap_to_dp_bound_pct'), '+.2f')} |"
            parts.append(line)
        parts.append("")
    parts += _agents()
    return "\n".join(parts).rstrip() + "\n"


def _agents() -> list[str]:
    """Return the markdown of the shipped agents' evaluation (``benchmarks/rl.py --json``)."""
    path = RESULTS / "rl.json"
    if not path.exists():
        return []
    r = json.loads(path.read_text())
    wall = r["training_wall_time_s"]
    steps = r["training_timesteps"]
    out = [
        "**Shipped agents** (`agents/pretrained/`, PPO; `benchmarks/rl.py`): SOC-corrected "
        "L/100 km of the agent, A-ECMS and DP on the same model; the lap agent was trained on "
        "`reference` only, the cycle agent on WLTC only",
        "",
        "| agent | where | agent | A-ECMS | DP | agent vs A-ECMS % | agent vs DP % | training |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for kind, name in (("laps", "lap_split_ppo"), ("cycles", "cycle_split_ppo")):
        for where, v in r[kind].items():
            seen = "trained" if where in ("reference", "WLTC") else "unseen"
            out.append(
                f"| `{name}` | {where} ({seen}) | "
                f"{v['agent']['soc_corrected_fuel_L_per_100km']:.3f} | "
                f"{v['aecms']['soc_corrected_fuel_L_per_100km']:.3f} | "
                f"{v['dp']['soc_corrected_fuel_L_per_100km']:.3f} | "
                f"{v['agent_vs_aecms_pct']:+.2f} | {v['agent_vs_dp_pct']:+.2f} | "
                f"{steps[name] / 1e3:.0f}k steps, {wall[name] / 60:.0f} min |"
            )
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
