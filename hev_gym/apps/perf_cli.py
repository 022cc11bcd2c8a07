"""``hev-gym perf VEHICLE [--json]`` (SPEC §6): the pure-performance tests of Part II §2.

Wired into :mod:`hev_gym.apps.cli` by :func:`add_perf_parser`. ``--json`` prints exactly the
eight keys of :func:`hev_gym.analysis.performance.run_performance` (a value that is not finite,
e.g. a car that never reaches 120 km/h, is printed as ``null``); the table adds what sets
vmax and the gradeability, the time and distance to vmax, and for the thesis vehicles the
thesis's numbers (T17/T21/T25) with the gap. Bad input raises ``ValueError``, which the
``hev-gym`` main turns into exit code 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from hev_gym.analysis.performance import GEAR_MODES, PerformanceResult, thesis_results

THESIS_TABLES = {"thesis_eco": "T17", "thesis_neutral": "T21", "thesis_sport": "T25"}
"""Thesis table of each bundled thesis vehicle's pure performances (Part III)."""


def add_perf_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Return the ``perf`` sub-parser, added to ``subparsers`` (from ``add_subparsers``)."""
    p = subparsers.add_parser(
        "perf",
        help="pure performances: vmax, 0-100, 40-120, 100-0 km/h and gradeability (Part II §2)",
    )
    p.add_argument(
        "vehicle",
        help="bundled name (thesis_example, table12, thesis_eco, thesis_neutral, thesis_sport) or TOML path",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a design parameter by its dotted name",
    )
    p.add_argument(
        "--gears",
        choices=GEAR_MODES,
        default="schedule",
        help="the vehicle's shift schedule (default) or the gear with the largest acceleration",
    )
    p.add_argument(
        "--json", action="store_true", help="print the JSON object of the eight result keys"
    )
    p.set_defaults(func=cmd_perf)
    return p


def cmd_perf(args: argparse.Namespace) -> int:
    """Run the performance tests on ``args.vehicle`` and print the table or JSON; return 0."""
    from hev_gym.analysis.performance import run_performance_detailed
    from hev_gym.apps.cli import (
        _vehicle,  # the shared --set parsing; imported late (cli imports us)
    )

    design = _vehicle(args.vehicle, getattr(args, "set", None))
    result = run_performance_detailed(design, gears=getattr(args, "gears", "schedule"))
    if args.json:
        print(json.dumps(json_object(result), indent=2))
    else:
        print(format_performance(result))
    return 0


def json_object(result: PerformanceResult) -> dict[str, float | None]:
    """Return the ``--json`` object: the eight keys, non-finite values as None (null)."""
    return {k: (v if math.isfinite(v) else None) for k, v in result.as_dict().items()}


def _gap(model: float, thesis: float | None) -> str:
    if thesis is None or not math.isfinite(model):
        return ""
    return f"{100.0 * (model - thesis) / thesis:+.0f} %"


def format_performance(result: PerformanceResult) -> str:
    """Return the results as a text table, with the thesis's values for thesis vehicles."""
    r = result.as_dict()
    ref = thesis_results(result.vehicle)
    table = THESIS_TABLES.get(result.vehicle, "")
    lines = [f"vehicle: {result.vehicle}   (gears: {result.gears}; flat road, SOC from the design)"]
    head = f"  {'test':<12}{'time s':>9}{'dist m':>9}"
    if ref:
        head += f"   thesis {table}: {'time s':>7}{'dist m':>9}{'gap t':>8}{'gap d':>8}"
    lines.append(head)
    rows = (("0-100 km/h", "0_100"), ("40-120 km/h", "40_120"), ("100-0 km/h", "100_0"))
    for label, key in rows:
        t, d = r[f"t_{key}_s"], r[f"d_{key}_m"]
        line = f"  {label:<12}{t:>9.2f}{d:>9.1f}"
        if ref:
            tt, dd = ref[f"t_{key}_s"], ref[f"d_{key}_m"]
            ts = f"{tt:>7.2f}" if tt is not None else f"{'-':>7}"
            ds = f"{dd:>9.1f}" if dd is not None else f"{'-':>9}"
            line += f"   {'':<{len(table) + 9}}{ts}{ds}{_gap(t, tt):>8}{_gap(d, dd):>8}"
        lines.append(line)
    vmax = f"  vmax        {r['vmax_kmh']:>9.1f} km/h   ({result.vmax_limit}; "
    vmax += f"reached to 1 km/h in {result.t_vmax_s:.1f} s, {result.d_vmax_m:.0f} m)"
    if ref and ref["vmax_kmh"] is not None:
        vmax += f"   thesis {ref['vmax_kmh']:.1f} km/h {_gap(r['vmax_kmh'], ref['vmax_kmh'])}"
    lines.append(vmax)
    lines.append(
        f"  max grade   {r['max_grade_pct']:>9.1f} %      ({result.grade_limit}; powertrain (107) "
        f"{result.grade_powertrain_pct:.1f} %, tyres (110) {result.grade_tyre_pct:.1f} %)"
    )
    lines.append(
        f"  0-100: {result.traction_limited_s:.2f} s at the tyres' limit; 100-0: "
        f"{result.regen_100_0_J / 1e3:.0f} of {result.braking_energy_100_0_J / 1e3:.0f} kJ regenerated"
    )
    return "\n".join(line.rstrip() for line in lines)
