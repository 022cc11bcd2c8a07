"""Benchmark: wall time of the design loop (SPEC §5), SPEC §10 goal ≤ 30 s:

    hev-gym optimize --alpha 1 --params thesis125 --popsize 12 --generations 10 --chassis point --workers 2

run through the command's own entry point (``cmd_optimize``) into a temporary directory.
Also reported: the laps run, the mean wall time of one lap inside the workers, and the
loop's overhead (total wall time over the ideal ``laps × lap / workers``).
Run: ``.venv/bin/python benchmarks/optimize.py [--json] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

from hev_gym.design.cli import add_optimize_parser, cmd_optimize

GOAL_S = 30.0
ARGV = ["optimize", "--alpha", "1", "--params", "thesis125", "--popsize", "12", "--generations", "10",
        "--chassis", "point", "--workers", "2", "--quiet", "--json"]


def measure(out: Path) -> dict[str, float]:
    """Return the benchmark figures of one optimisation run written to ``out``."""
    parser = argparse.ArgumentParser(prog="hev-gym")
    add_optimize_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args([*ARGV, "--out", str(out)])
    t0 = time.perf_counter()
    cmd_optimize(args)
    wall = time.perf_counter() - t0
    data = json.loads((out / "history.json").read_text())
    cands = data["candidates"]
    lap_s = sum(r["wall_s"] for r in cands) / len(cands)
    return {
        "optimize_wall_s": wall,
        "optimize_goal_s": GOAL_S,
        "laps": len(cands),
        "generations_run": len(data["generations"]),
        "stop_reason": data["stop_reason"],
        "mean_lap_wall_s": lap_s,
        "overhead_ratio": wall / (len(cands) * lap_s / 2.0),
        "base_FO": cands[0]["FO"],
        "best_FO": min(r["FO"] for r in cands),
    }


def main() -> None:
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(keep) if keep else Path(tmp) / "optimize"
        with contextlib.redirect_stdout(io.StringIO()):  # the command's own JSON summary
            r = measure(out)
    if "--json" in sys.argv:
        print(json.dumps(r))
        return
    ok = "ok" if r["optimize_wall_s"] <= GOAL_S else "over the goal"
    print(f"optimize_wall_s   {r['optimize_wall_s']:8.1f} s  (goal <= {GOAL_S:.0f} s: {ok})")
    print(f"  laps            {r['laps']:8d}    in {r['generations_run']} generations, stop: {r['stop_reason']}")
    print(f"  mean lap        {r['mean_lap_wall_s']:8.2f} s  (inside a worker)")
    print(f"  overhead        {r['overhead_ratio']:8.2f}x  (wall / (laps x lap / 2 workers))")
    print(f"  FO              {r['base_FO']:8.3f} -> {r['best_FO']:.3f}  (base vehicle -> best)")


if __name__ == "__main__":
    main()
