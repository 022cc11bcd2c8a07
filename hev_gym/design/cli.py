"""``hev-gym optimize``: the design loop of Part II ch. 3 on the command line (SPEC §6).

``hev_gym.apps.cli`` wires it in with ``add_optimize_parser(subparsers)``; errors
are ValueError / ImportError with a one-line message, which ``main`` turns into exit 2.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hev_gym.design.space import RATIO_GROUP

if TYPE_CHECKING:
    from hev_gym.design.optimize import OptimizeResult


def add_optimize_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``optimize`` sub-command to ``subparsers`` and return its parser."""
    p = subparsers.add_parser(
        "optimize",
        help="CMA-ES over vehicle design parameters, each candidate scored by a HEVLap-v0 lap",
        description=(
            "Optimise vehicle design parameters for FO = t_lap + αFO·sFO·√(Et + Ee) (thesis (120)) "
            "with CMA-ES (Part II ch. 3). Writes best.toml, history.csv/json, convergence.png, "
            "the best lap's figures, report.html and a checkpoint every generation to --out."
        ),
    )
    p.add_argument("--alpha", type=float, default=None,
                   help="αFO of (120), required (thesis T13: 100 economical, 1 neutral, 0.01 sportive)")
    p.add_argument("--params", default="thesis125", metavar="NAMES",
                   help="comma-separated dotted names, presets (thesis125, thesis125_battery_driver, all) or the group "
                        f"{RATIO_GROUP}; NAME=LOW:HIGH sets a range (default thesis125, the six of (125))")
    p.add_argument("--generations", type=int, default=30, metavar="G",
                   help="generation budget; the §3.2 stopping rules may end earlier (default 30)")
    p.add_argument("--popsize", type=int, default=None, metavar="N",
                   help="candidates per generation (default 2·d + 1, > 2·d as §3.2 advises)")
    p.add_argument("--workers", type=int, default=2, metavar="W",
                   help="local worker processes (default 2; 1 runs in this process)")
    p.add_argument("--ray", default=None, metavar="ADDR",
                   help="run candidates as Ray tasks: 'auto', 'local' or a cluster address "
                        '(needs pip install "hev-gym[ray]")')
    p.add_argument("--out", default="optimize", metavar="DIR", help="output directory (default ./optimize)")
    p.add_argument("--chassis", default="point", choices=["point", "mujoco"],
                   help="chassis of the laps (default point, the fast one)")
    p.add_argument("--seed", type=int, default=0, help="seed of CMA-ES and of the episodes (default 0)")
    p.add_argument("--resume", action="store_true", help="continue the run checkpointed in --out")
    p.add_argument("--vehicle", default="thesis_neutral",
                   help="base vehicle whose other parameters the candidates keep (name or TOML path)")
    p.add_argument("--policy", default="aecms", help="power split: aecms, rule or a saved SB3 model (.zip)")
    p.add_argument("--track", default="reference", help="bundled track, track file or random:SEED")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result summary as JSON")
    p.add_argument("--list-params", action="store_true",
                   help="print the optimisation parameters, their ranges and sources, and exit")
    p.set_defaults(func=cmd_optimize)
    return p


def cmd_optimize(args: argparse.Namespace) -> int:
    """Run ``hev-gym optimize``; print the best design and the files written; return 0."""
    from hev_gym.design.optimize import CHECKPOINT_NAME, optimize
    from hev_gym.design.space import parameter_table

    if getattr(args, "list_params", False):
        print(parameter_table())
        return 0
    if args.alpha is None:
        raise ValueError("--alpha is required: αFO of (120), e.g. --alpha 1 (T13: 100, 1, 0.01)")
    # a SIGINT can land in a C extension's import or in a worker pool, which then fail with
    # their own errors: once one arrived, any failure counts as the interruption
    interrupted = []

    def on_sigint(signum: int, frame: Any) -> None:
        interrupted.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        result = optimize(
            alpha=args.alpha, params=args.params, generations=args.generations, popsize=args.popsize,
            seed=args.seed, workers=args.workers, ray=args.ray, chassis=args.chassis, out=args.out,
            resume=args.resume, base_vehicle=args.vehicle, policy=args.policy, track=args.track,
            progress=not args.quiet,
        )
    except Exception:
        if not interrupted:
            raise
        result = None
    except KeyboardInterrupt:
        result = None
    finally:
        signal.signal(signal.SIGINT, previous)
    if result is None:
        ckpt = Path(args.out) / CHECKPOINT_NAME
        where = (f"{ckpt} holds the last complete generation; run the same command with --resume to continue"
                 if ckpt.exists() else "no generation was complete, nothing to resume")
        print(f"hev-gym optimize: interrupted; {where}", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(result.summary(), indent=2))
    else:
        print(format_result(result))
    return 0


def format_result(result: OptimizeResult) -> str:
    """Return the optimisation result as a short text report."""
    row = result.best_row
    status = "completed" if row["completed"] else row["failure"]
    lap = f"{row['lap_time_s']:.2f} s" if row["lap_time_s"] is not None else "-"
    energy = f"{row['energy_MJ']:.3f} MJ" if row["energy_MJ"] is not None else "-"
    lines = [
        f"stopped: {result.stop_reason} after {len(result.generations)} generations, "
        f"{len(result.history)} laps, {result.wall_s:.1f} s",
        f"base FO {result.base_FO:.4f}  ->  best FO {result.best_FO:.4f} "
        f"(generation {row['generation']}, lap {lap}, energy {energy}, {status})",
    ]
    base = result.history[0]["params"]
    for name, value in result.best_params.items():
        lines.append(f"  {name:<34} {base[name]:>12.6g} -> {value:<12.6g}")
    names = [v.name for k, v in result.files.items() if k != "lap_figures"]
    if "lap_figures" in result.files:
        names.append(f"{len(result.files['lap_figures'])} lap figures best_*.png")
    lines.append(f"files in {result.out}/: " + ", ".join(names))
    return "\n".join(lines)
