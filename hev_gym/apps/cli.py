"""The ``hev-gym`` command (SPEC §6).

Errors in the user's input become exit code 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hev_gym.agents.registry import policy_names

if TYPE_CHECKING:
    import gymnasium as gym
    import numpy as np

    from hev_gym.components.vehicle import Vehicle
    from hev_gym.envs.evaluate import Policy


class UserError(Exception):
    """An error in the command's input: printed as one line, exit code 2."""


def _parse_set(items: list[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--set {item!r}: expected KEY=VALUE, e.g. battery.soc_init=0.7")
        k, v = item.split("=", 1)
        out[k.strip()] = _parse_value(v.strip())
    return out


def _parse_value(v: str) -> Any:
    if v.lower() in ("true", "false"):
        return v.lower() == "true"
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        pass
    if v.startswith("[") and v.endswith("]"):
        return [float(x) for x in v[1:-1].split(",") if x.strip()]
    return v


def _vehicle(name: str, sets: list[str] | None = None):
    from hev_gym.components.vehicle import load_vehicle

    return load_vehicle(name, **_parse_set(sets))


def cmd_info(args: argparse.Namespace) -> int:
    """Print the vehicle summary (``--json``: the SPEC §6 keys) and write map figures."""
    design = _vehicle(args.vehicle, args.set)
    vehicle = design.build()
    info = vehicle.info()
    if args.plots:
        write_vehicle_plots(vehicle, Path(args.plots))
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(format_info(info))
    return 0


def write_vehicle_plots(vehicle: Vehicle, out: Path) -> list[Path]:
    """Write the BSFC map, the ETM efficiency map and the mass split of a vehicle."""
    from hev_gym.analysis import plots

    n = vehicle.name
    return [
        plots.engine_bsfc_map(vehicle.ice, out / f"{n}_bsfc_map.png", title=f"{n}: engine BSFC map"),
        plots.motor_efficiency_map(vehicle.etm, out / f"{n}_etm_efficiency_map.png", title=f"{n}: ETM efficiency map"),
        plots.mass_split(vehicle.mass_budget.as_dict(), out / f"{n}_mass_split.png", title=f"{n}: mass split"),
    ]


def format_info(info: dict[str, Any]) -> str:
    """Return the info dict as an aligned text table."""
    lines = [f"vehicle: {info['vehicle']}"]
    for group in ("ice", "etm", "battery", "mass_kg"):
        lines.append(f"  [{group}]")
        for k, v in info[group].items():
            if isinstance(v, list):  # the full-load curve: its span (the whole list with --json)
                v = f"{len(v)} speeds, {v[0]['rpm']:.0f}–{v[-1]['rpm']:.0f} rpm (--json lists them)"
            vs = f"{v:.4g}" if isinstance(v, float) else str(v)
            lines.append(f"    {k:<26} {vs}")
    return "\n".join(lines)


LAP_POLICIES = policy_names()
"""Policies `hev-gym lap` runs: every registered name (dp: the task's optimum on the
driver's speed trace; const:U: a constant split)."""
CYCLE_POLICIES = tuple(n for n in LAP_POLICIES if ":" not in n)
"""Policies `hev-gym cycle` runs: the registered names less the families such as const:U
(ECMS at its default s; `compare` tunes it)."""


def make_policy(name: str, env: Any) -> Policy:
    """Return the policy object for a ``--policy`` value (a registered name, ``const:U`` or an
    SB3 model path), built by :func:`hev_gym.agents.registry.make_policy`; a bad value is a
    :class:`UserError`."""
    from hev_gym.agents.registry import check_policy_name, find_policy
    from hev_gym.agents.registry import make_policy as build

    if find_policy(name) is None:
        if not (name.endswith(".zip") or Path(name).exists()):
            raise UserError(
                f"--policy {name!r} is not available for laps; allowed: {', '.join(LAP_POLICIES)} or a saved SB3 model (.zip)"
            )
        if not Path(name).exists():
            raise UserError(f"--policy {name!r}: file not found")
    try:
        check_policy_name(name)  # const:U with U out of range
    except ValueError as e:
        raise UserError(str(e)) from None
    return build(name, env)


def run_lap(vehicle: str, track: str, policy: str, chassis: str, alpha: float, sets: list[str] | None,
            plots: str | None = None, objective: str = "thesis",
            laps: int | None = None) -> tuple[dict[str, Any], gym.Env, dict[str, np.ndarray]]:
    """Run an episode of HEVLap-v0 (default: one lap of the thesis task) and return
    (result row, env, trace); writes the figures if ``plots``."""
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids
    from hev_gym.analysis import plots as figures
    from hev_gym.envs.evaluate import run_episode

    design = _vehicle(vehicle, sets)
    env = gym.make("HEVLap-v0", vehicle=design, track=track, chassis=chassis, alpha=alpha,
                   control="split", objective=objective, laps=laps)
    pol = make_policy(policy, env)
    row, trace = run_episode(env, pol, seed=0)
    row["policy"] = policy
    if plots:
        from hev_gym.analysis.report import build_report, write_run_record

        prefix = f"{design.name}_{env.unwrapped.track.name}"
        figures.lap_figures(env, trace, Path(plots), prefix=prefix)
        write_run_record(env, row, trace, plots, prefix)
        build_report(plots)
    return row, env, trace


def cmd_lap(args: argparse.Namespace) -> int:
    """Run a lap of HEVLap-v0 and print its result (``--json``: the SPEC §6 row)."""
    row, _, _ = run_lap(args.vehicle, args.track, args.policy, args.chassis, args.alpha, args.set,
                        args.plots, args.objective, args.laps)
    if args.json:
        print(json.dumps(row, indent=2))
    else:
        print(format_lap_table([row]))
    return 0


CYCLE_POLICIES = ("aecms", "ecms", "rule", "dp")
"""Policies `hev-gym cycle` runs (ECMS at its default s; `compare` tunes it)."""


def cmd_cycle(args: argparse.Namespace) -> int:
    """Run a drive cycle of HEVCycle-v0 and print its result (``--json``: the SPEC §6 row)."""
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids
    from hev_gym.analysis import plots as figures
    from hev_gym.envs.evaluate import run_episode

    if args.policy not in CYCLE_POLICIES and not args.policy.endswith(".zip"):
        raise UserError(f"--policy {args.policy!r} is not available for cycles; allowed: {', '.join(CYCLE_POLICIES)} or a saved SB3 model (.zip)")
    design = _vehicle(args.vehicle, args.set)
    env = gym.make("HEVCycle-v0", vehicle=design, cycle=args.cycle, control="split")
    pol = make_policy(args.policy, env)
    row, trace = run_episode(env, pol, seed=0)
    row["policy"] = args.policy
    if args.plots:
        from hev_gym.analysis.report import build_report, write_run_record

        prefix = f"{design.name}_{row['cycle']}"
        figures.cycle_figures(env, trace, Path(args.plots), prefix=prefix)
        write_run_record(env, row, trace, args.plots, prefix)
        build_report(args.plots)
    if args.json:
        print(json.dumps(row, indent=2))
    else:
        for k, v in row.items():
            print(f"{k:<32} {v:.4g}" if isinstance(v, float) else f"{k:<32} {v}")
    return 0


def format_lap_table(rows: list[dict[str, Any]]) -> str:
    """Return a thesis-style table (T18/T22/T26 and Fig. 88) of lap results."""
    head = (
        f"{'vehicle':<15}{'policy':<8}{'lap s':>7}{'fuel g':>8}{'thermal MJ':>11}{'net el. MJ':>11}"
        f"{'regen MJ':>9}{'total MJ':>9}{'L/100km':>8}{'kWh/km':>7}{'SOC end':>8}{'FO':>7}  status"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        km = r["distance_m"] / 1000.0
        kwh_km = r["Ee_MJ"] / 3.6 / km if km > 0 else float("nan")
        lap = f"{r['lap_time_s']:.1f}" if r["lap_time_s"] is not None else "-"
        lines.append(
            f"{r['vehicle']:<15}{r['policy']:<8}{lap:>7}{r['fuel_g']:>8.1f}{r['Et_MJ']:>11.2f}{r['Ee_MJ']:>11.2f}"
            f"{r['regen_MJ']:>9.2f}{r['energy_MJ']:>9.2f}{r['fuel_L_per_100km']:>8.2f}{kwh_km:>7.3f}"
            f"{r['soc_end']:>8.3f}{r['FO']:>7.1f}  {'completed' if r['completed'] else r['failure']}"
        )
    return "\n".join(lines)


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job: a lap of HEVLap-v0 with A-ECMS (MuJoCo), its table and its figures."""
    out = Path(args.plots)
    rows = []
    for name in args.vehicles.split(","):
        row, env, _ = run_lap(name, args.track, "aecms", args.chassis, 1.0, None,
                              plots=str(out) if name == args.vehicles.split(",")[0] else None)
        rows.append(row)
        print(f"lap done: {name} ({row['sim_s']:.1f} s simulated in {row['wall_s']:.1f} s)", flush=True)
    print()
    print(f"HEVLap-v0, track {args.track!r}, chassis {args.chassis!r}, A-ECMS power split")
    print(format_lap_table(rows))
    print()
    print("thesis (its own track, Part III): eco 65.8 s / 5.81 MJ, neutral 49.8 s / 10.89 MJ, sport 43.9 s / 12.23 MJ")
    print(f"figures in {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``hev-gym``."""
    p = argparse.ArgumentParser(prog="hev-gym", description="Hybrid-vehicle energy-management gym (thesis model).")
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="summarise a vehicle (engine, motor, battery, masses)")
    info.add_argument("vehicle", help="bundled name (thesis_example, table12, thesis_eco, thesis_neutral, thesis_sport) or TOML path")
    info.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a design parameter by its dotted name")
    info.add_argument("--json", action="store_true", help="print the SPEC §6 JSON object")
    info.add_argument("--plots", metavar="DIR", help="write the BSFC and ETM efficiency maps here")
    info.set_defaults(func=cmd_info)
    lap = sub.add_parser("lap", help="run a lap of HEVLap-v0")
    lap.add_argument("--vehicle", default="thesis_neutral", help="bundled name or TOML path")
    lap.add_argument("--track", default="reference", help="bundled name, JSON path or random:SEED")
    lap.add_argument("--policy", default="aecms", help=f"{', '.join(LAP_POLICIES)} or a saved SB3 model (.zip)")
    lap.add_argument("--objective", default="thesis", choices=["thesis", "endurance", "charge_sustaining"],
                     help="the task (default: one lap with the thesis's FO (120))")
    lap.add_argument("--laps", type=int, default=None, help="laps (default: the task's: 1, endurance 10)")
    lap.add_argument("--chassis", default="mujoco", choices=["mujoco", "point"])
    lap.add_argument("--alpha", type=float, default=1.0, help="αFO of (120)")
    lap.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a design parameter")
    lap.add_argument("--json", action="store_true", help="print the SPEC §6 JSON row")
    lap.add_argument("--plots", metavar="DIR",
                     help="write the lap figures of SPEC §8, the run's record (*.lap.json) and report.html here")
    lap.set_defaults(func=cmd_lap)
    cyc = sub.add_parser("cycle", help="run a drive cycle of HEVCycle-v0")
    cyc.add_argument("--vehicle", default="thesis_neutral", help="bundled name or TOML path")
    cyc.add_argument("--cycle", default="WLTC", help="WLTC, WLTC3a, NEDC, UDDS, HWFET, FTP75 or a CSV (time_s, speed_kmh)")
    cyc.add_argument("--policy", default="aecms", help=f"{', '.join(CYCLE_POLICIES)} or a saved SB3 model (.zip)")
    cyc.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a design parameter")
    cyc.add_argument("--json", action="store_true", help="print the SPEC §6 JSON row")
    cyc.add_argument("--plots", metavar="DIR",
                     help="write the speed/SOC trace and operating-point maps, the run's record (*.cycle.json) and report.html here")
    cyc.set_defaults(func=cmd_cycle)
    from hev_gym.analysis.bench import add_bench_parser
    from hev_gym.analysis.compare import add_compare_parser
    from hev_gym.analysis.report import add_report_parser
    from hev_gym.apps.perf_cli import add_perf_parser
    from hev_gym.apps.video import add_video_parser
    from hev_gym.design.cli import add_optimize_parser

    add_perf_parser(sub)
    add_optimize_parser(sub)
    add_compare_parser(sub)
    add_bench_parser(sub)
    add_video_parser(sub)
    add_report_parser(sub)
    demo = sub.add_parser("demo", help="the `make demo` job: A-ECMS laps, table and figures")
    demo.add_argument("--plots", metavar="DIR", default="figures")
    demo.add_argument("--track", default="reference")
    demo.add_argument("--chassis", default="mujoco", choices=["mujoco", "point"])
    demo.add_argument("--vehicles", default="thesis_neutral,thesis_eco,thesis_sport",
                      help="comma-separated vehicles; the first one gets the figures")
    demo.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (UserError, ValueError, ImportError) as e:
        print(f"hev-gym {args.command}: error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"hev-gym {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
