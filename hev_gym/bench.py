"""`hev-gym bench`: every benchmark of benchmarks/ in one run, keyed as SPEC §10.

Each figure is measured in this run, beside its peer where one exists (bare ``mj_step`` of
the same MuJoCo model; FASTSim 3's 2016 Prius on the same UDDS). The measurements live in
the scripts of ``benchmarks/`` (one per concern); this module loads them from the source
checkout, so `hev-gym bench` needs a clone of the repository, not just the installed wheel.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parents[1] / "benchmarks"

GOALS = {
    "lap_mujoco_realtime_factor": ">= 50 (then 200)",
    "mujoco_floor_realtime_factor": "peer: bare mj_step",
    "lap_point_realtime_factor": ">= 1000",
    "cycle_udds_wall_s": "",
    "fastsim_udds_wall_s": "peer: FASTSim 3 2016 Prius",
    "cycle_vs_fastsim_ratio": "<= 1.0",
    "vector_steps_per_s": ">= 1e6 (N = 1024)",
    "dp_wltc_wall_s": "<= 2 s (401 SOC x 41 splits)",
    "maps_build_wall_s": "<= 0.5 s",
}


def _load(name: str):
    path = BENCH_DIR / f"{name}.py"
    if not path.exists():
        raise ImportError(f"{path} not found: `hev-gym bench` runs from a source checkout of hev-gym")
    spec = importlib.util.spec_from_file_location(f"hev_gym_bench_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BENCHMARKS = (
    "maps build (benchmarks/maps.py)",
    "HEVLap-v0 realtime factors, MuJoCo, bare mj_step and point chassis (benchmarks/lap.py)",
    "vector env steps/s, N = 1024 (benchmarks/vector.py)",
    "HEVCycle-v0 UDDS wall time (benchmarks/vector.py)",
    "FASTSim 3 UDDS wall time (benchmarks/vector.py)",
    "DP on WLTC, 401 SOC x 41 splits (agents/dp.py)",
)
"""What :func:`run_bench` measures, in order (its progress lines name them)."""


def run_bench(
    vehicle: str = "thesis_neutral", vector_steps: int = 20, progress: bool = False
) -> dict[str, Any]:
    """Return the SPEC §10 benchmark object, every figure measured now.

    ``progress``: print to stderr which benchmark runs (one line as each starts) and the
    total wall time at the end.
    """
    t_all = time.perf_counter()
    step = iter(enumerate(BENCHMARKS, start=1))

    def starting() -> None:
        i, what = next(step)
        if progress:
            print(f"bench: [{i}/{len(BENCHMARKS)}] {what} ...", file=sys.stderr, flush=True)

    out: dict[str, Any] = {}
    starting()
    out["maps_build_wall_s"] = _load("maps").measure()["maps_build_wall_s"]
    starting()
    lap = _load("lap").measure(vehicle)
    for k in ("lap_mujoco_realtime_factor", "mujoco_floor_realtime_factor", "lap_point_realtime_factor"):
        out[k] = lap[k]
    vec = _load("vector")
    starting()
    out["vector_steps_per_s"] = vec.vector_steps_per_s(1024, vector_steps, 0.1, policy=False)
    starting()
    wall, _ = vec.single_udds_wall_s()
    starting()
    fsim = vec.fastsim_udds_wall_s()
    out["cycle_udds_wall_s"] = wall
    out["fastsim_udds_wall_s"] = fsim
    out["cycle_vs_fastsim_ratio"] = wall / fsim if fsim else None
    from agents.dp import solve_dp

    starting()
    t0 = time.perf_counter()
    r = solve_dp({"vehicle": vehicle, "cycle": "WLTC"}, soc_points=401, split_points=41,
                 progress=None if progress else False)
    out["dp_wltc_wall_s"] = r.wall_s
    out["dp_wltc_total_with_rollouts_s"] = time.perf_counter() - t0
    if progress:
        print(f"bench: done in {time.perf_counter() - t_all:.1f} s", file=sys.stderr, flush=True)
    return out


def markdown_table(result: dict[str, Any]) -> str:
    """Return the benchmark object as a markdown table with the goals."""
    lines = ["| figure | measured | goal |", "|---|---|---|"]
    for k, v in result.items():
        vs = f"{v:.4g}" if isinstance(v, float) else str(v)
        lines.append(f"| `{k}` | {vs} | {GOALS.get(k, '')} |")
    return "\n".join(lines)


def add_bench_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hev-gym bench [--json]``."""
    p = subparsers.add_parser("bench", help="run every benchmark (SPEC §10) and print the figures")
    p.add_argument("--json", action="store_true", help="print the SPEC §10 JSON object")
    p.add_argument("--vehicle", default="thesis_neutral")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="print nothing on stderr (by default: which benchmark runs)")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the benchmarks (progress on stderr); print JSON or a markdown table on stdout."""
    r = run_bench(args.vehicle, progress=getattr(args, "progress", True))
    print(json.dumps(r, indent=2) if args.json else markdown_table(r))
    return 0
