"""DP on WLTC (1 s steps): wall time and peak memory (SPEC §10).

Prints one JSON object: ``dp_wltc_wall_s`` (transitions + backward + forward of the final
pass, the SPEC's number), its parts, the reference-rollout time (an env episode, not part of
the DP), the DP fuel, the peak RSS of this process (``peak_rss_MiB``) and the fuel of the
schedule replayed in HEVCycle-v0. SPEC §10 goals: 401 SOC × 41 splits (the default) ≤ 0.5 s;
1601 × 81 ≤ 5 s and ≤ 1.5 GiB peak RSS (``hev-gym bench`` runs that one in a subprocess of
its own, so the peak is the DP's).

    .venv/bin/python benchmarks/dp.py [--no-replay] [--soc-points 401] [--split-points 41]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from hev_gym.agents.dp import record_exogenous, solve_dp
from hev_gym.agents.registry import make_policy

from hev_gym.analysis.bench import peak_rss_MiB
from hev_gym.envs.cycle import HEVCycleEnv
from hev_gym.envs.evaluate import run_episode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-replay", action="store_true", help="skip the replay in HEVCycle-v0")
    ap.add_argument("--soc-points", type=int, default=401)
    ap.add_argument("--split-points", type=int, default=41)
    ap.add_argument("--no-progress", dest="progress", action="store_false",
                    help="print nothing on stderr")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    kw = {"vehicle": "thesis_neutral", "cycle": "WLTC"}
    before = peak_rss_MiB()  # the interpreter with numpy, gymnasium, numba and hev_gym
    t0 = time.perf_counter()
    record_exogenous(kw)  # the A-ECMS reference rollout (cached for solve_dp)
    ref_s = time.perf_counter() - t0
    r = solve_dp(kw, soc_points=args.soc_points, split_points=args.split_points,
                 progress=None if args.progress else False)
    out = {
        "soc_points": args.soc_points,
        "split_points": args.split_points,
        "dp_wltc_wall_s": r.wall_s,
        "dp_wltc_parts_s": {k: v for k, v in r.timings_s.items() if k != "reference"},
        "reference_rollout_s": ref_s,
        "refine_rollout_s": r.timings_s["reference"],
        "dp_fuel_g": r.fuel_kg * 1e3,
        "dp_soc_final": r.soc_final,
        "touches_window": r.touches_window,
        "peak_rss_MiB": peak_rss_MiB(),
        "peak_rss_before_dp_MiB": before,
    }
    if not args.no_replay:
        env = HEVCycleEnv(**kw, control="split")
        row, _ = run_episode(env, make_policy("dp", env, result=r))
        out["replay_fuel_g"] = row["fuel_g"]
        out["replay_soc_end"] = row["soc_end"]
        out["replay_vs_dp_pct"] = 100.0 * (row["fuel_g"] / (r.fuel_kg * 1e3) - 1.0)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
