"""Shipped RL agents vs A-ECMS and DP (issue #5 targets; reported, not in CI).

* ``lap_split_dagger`` on the endurance stint (HEVLap-v0's default task) on the reference track
  and on procedural tracks it never saw (``random:1001`` .. ``random:1003``; training used
  ``reference`` and ``random:1`` .. ``random:15`` on the point chassis);
* ``cycle_split_ppo`` (trained on WLTC) on WLTC, UDDS, HWFET and NEDC.

Every row comes from :func:`hev_gym.analysis.compare.compare` (the one evaluation loop; the dp row
on a track is DP's schedule for the A-ECMS lap's speed trace, replayed in the lap env), so
the gaps are those of ``hev-gym compare``. Targets: lap agent better than A-ECMS on the env's
return and within 5 % of DP on the reference track; cycle agent within 5 % of DP on WLTC,
8 % elsewhere. The training wall times come from the agents' cards.

    .venv/bin/python benchmarks/rl.py [--json] [--quick]

``--quick``: the reference track and WLTC only.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

PRETRAINED = Path(__file__).resolve().parents[1] / "agents" / "pretrained"
LAP_AGENT = "lap_split_dagger"
CYCLE_AGENT = "cycle_split_ppo"
LAP_TRACKS = ("reference", "random:1001", "random:1002", "random:1003")
CYCLES = ("WLTC", "UDDS", "HWFET", "NEDC")
TARGET_PCT = {"lap_vs_dp": 5.0, "WLTC": 5.0, "other_cycles": 8.0}
KEEP = ("policy", "completed", "failure", "return", "fuel_g", "soc_end",
        "soc_corrected_fuel_L_per_100km",
        "gap_to_dp_pct", "gap_to_dp_bound_pct", "lap_time_s", "FO", "wall_s")


def _card(name: str) -> dict[str, Any]:
    return json.loads((PRETRAINED / f"{name}.json").read_text())


def _summary(rows: list[dict[str, Any]], agent_zip: str) -> dict[str, Any]:
    by = {("agent" if r["policy"] == agent_zip else r["policy"]): r for r in rows}
    out: dict[str, Any] = {k: {f: v.get(f) for f in KEEP} for k, v in by.items()}
    a, e = by["agent"], by["aecms"]
    out["agent_vs_aecms_pct"] = 100.0 * (
        a["soc_corrected_fuel_L_per_100km"] / e["soc_corrected_fuel_L_per_100km"] - 1.0
    )
    out["agent_minus_aecms_return"] = a["return"] - e["return"]  # > 0: the agent is better
    out["agent_vs_dp_pct"] = a.get("gap_to_dp_pct")
    out["aecms_vs_dp_pct"] = e.get("gap_to_dp_pct")
    return out


def run(
    lap_tracks: tuple[str, ...] = LAP_TRACKS,
    cycles: tuple[str, ...] = CYCLES,
    *,
    vehicle: str = "thesis_neutral",
    chassis: str = "mujoco",
    dp: bool = True,
) -> dict[str, Any]:
    """Return the agents' rows vs A-ECMS (and DP) per track and cycle, the gaps and the cards'
    training wall times."""
    from hev_gym.analysis.compare import compare

    out: dict[str, Any] = {"vehicle": vehicle, "chassis": chassis, "laps": {}, "cycles": {}}
    base = ["aecms"] + (["dp"] if dp else [])
    lap_zip = str(PRETRAINED / f"{LAP_AGENT}.zip")
    cyc_zip = str(PRETRAINED / f"{CYCLE_AGENT}.zip")
    t0 = time.perf_counter()
    for track in lap_tracks:
        rows = compare(vehicle, track=track, policies=[*base, lap_zip], chassis=chassis)
        out["laps"][track] = _summary(rows, lap_zip)
    for cycle in cycles:
        rows = compare(vehicle, cycle=cycle, policies=[*base, cyc_zip])
        out["cycles"][cycle] = _summary(rows, cyc_zip)
    out["wall_s"] = time.perf_counter() - t0
    out["training_wall_time_s"] = {
        n: _card(n)["training_wall_time_s"] for n in (LAP_AGENT, CYCLE_AGENT)
    }
    out["training_timesteps"] = {n: _card(n)["timesteps"] for n in (LAP_AGENT, CYCLE_AGENT)}
    ref = out["laps"].get("reference")
    targets: dict[str, Any] = {}
    if ref is not None:
        targets["lap_beats_aecms"] = ref["agent_minus_aecms_return"] > 0.0  # the env's return
        if ref["agent_vs_dp_pct"] is not None:
            targets["lap_within_5pct_of_dp"] = ref["agent_vs_dp_pct"] <= TARGET_PCT["lap_vs_dp"]
    for cycle, s in out["cycles"].items():
        if s["agent_vs_dp_pct"] is not None:
            lim = TARGET_PCT["WLTC"] if cycle == "WLTC" else TARGET_PCT["other_cycles"]
            targets[f"{cycle}_within_{lim:g}pct_of_dp"] = s["agent_vs_dp_pct"] <= lim
    out["targets_met"] = targets
    return out


def markdown(result: dict[str, Any]) -> str:
    """Return the result as a markdown table (corrected fuel in L/100 km, gaps in %)."""
    lines = ["| where | agent | A-ECMS | DP | agent vs A-ECMS % | agent vs DP % | A-ECMS vs DP % |",
             "|---|---|---|---|---|---|---|"]

    def f(x, fmt="{:.3f}"):
        return "-" if x is None else fmt.format(x)

    for group in ("laps", "cycles"):
        for where, s in result[group].items():
            dp = s.get("dp", {}).get("soc_corrected_fuel_L_per_100km")
            lines.append(
                f"| {where} | {f(s['agent']['soc_corrected_fuel_L_per_100km'])} | "
                f"{f(s['aecms']['soc_corrected_fuel_L_per_100km'])} | {f(dp)} | "
                f"{f(s['agent_vs_aecms_pct'], '{:+.2f}')} | {f(s['agent_vs_dp_pct'], '{:+.2f}')} | "
                f"{f(s['aecms_vs_dp_pct'], '{:+.2f}')} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    kw: dict[str, Any] = {}
    if "--quick" in argv:
        kw = {"lap_tracks": ("reference",), "cycles": ("WLTC",)}
    r = run(**kw)
    print(json.dumps(r, indent=2) if "--json" in argv else markdown(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
