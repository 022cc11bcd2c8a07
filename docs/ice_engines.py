"""Compare T8's engine with the Part III engines (T15, T19, T23) under one set of constants.

    python docs/ice_engines.py            # writes docs/results/ice_engines.json, prints a table

docs/deviations/ice.md quotes this script's output. For each engine it gives the full-load
peaks on the model's map nodes (`ICE.summary()`), the curve at the thesis's own speeds
and the shape number Pmax/Cmax [kW/(N·m)]: Pmax/Cmax = ωP·C(ωP)/Cmax is the speed of the
power peak weighted by how far the torque has fallen there. It does not depend on either
speed grid, and hardly on the bore, because the whole curve moves with it.

Then it changes one global constant of the model at a time: the valve discharge
coefficient cd, the combustion time tb, and the valve count per kind. For each it shows
whether T8 and the Part III engines move together (one constant for all engines) or apart.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hev_gym.components import ice  # noqa: E402
from hev_gym.core.constants import RPM_TO_RAD_S  # noqa: E402

OUT = ROOT / "docs" / "results" / "ice_engines.json"

ENGINES = {
    # name: (ICEDesign overrides, thesis Pmax [kW] @ rpm, Cmax [N·m] @ rpm)
    "T8": (dict(cylinders=4), (99.92, 4400.0), (261.1, 2600.0)),
    "T15": (dict(displacement_cc=500.0), (22.44, 5158.0), (52.16, 2842.0)),
    "T19": (dict(displacement_cc=1598.0, ignition_deg=-11.0), (71.91, 5158.0), (167.5, 2842.0)),
    "T23": (dict(displacement_cc=2862.0), (129.4, 5158.0), (298.0, 2842.0)),
}

VARIANTS = {
    # name: (discharge coefficient, valves per kind, combustion time [s])
    "model": (ice.DISCHARGE_COEFF, ice.VALVES_PER_KIND, 0.002),
    "cd = 0.45": (0.45, ice.VALVES_PER_KIND, 0.002),
    "tb = 2.5 ms": (ice.DISCHARGE_COEFF, ice.VALVES_PER_KIND, 0.0025),
    "one valve per kind": (ice.DISCHARGE_COEFF, 1, 0.002),
}


def _evaluate(overrides: dict, combustion_time_s: float) -> dict[str, float]:
    design = ice.ICEDesign(**overrides, combustion_time_s=combustion_time_s)
    engine = design.build()
    s = engine.summary()
    at = {rpm: float(engine.max_torque_Nm(rpm * RPM_TO_RAD_S)) for rpm in (2600.0, 2842.0, 4400.0, 5000.0, 5158.0)}
    return {
        "bore_cm": 100.0 * design.bore_m,
        "n_cyl": int(s["n_cyl"]),
        "ignition_deg": design.ignition_deg,
        "max_power_kW": s["max_power_kW"],
        "max_power_rpm": s["max_power_rpm"],
        "max_torque_Nm": s["max_torque_Nm"],
        "max_torque_rpm": s["max_torque_rpm"],
        "power_over_torque": s["max_power_kW"] / s["max_torque_Nm"],
        "torque_at_rpm_Nm": at,
        "power_at_rpm_kW": {rpm: c * rpm * RPM_TO_RAD_S / 1e3 for rpm, c in at.items()},
    }


def compute() -> dict:
    """Return every variant's engines against the thesis (the content of the JSON)."""
    saved = ice.DISCHARGE_COEFF, ice.VALVES_PER_KIND
    out: dict = {"thesis": {}, "variants": {}}
    for name, (_, p, c) in ENGINES.items():
        out["thesis"][name] = {"max_power_kW": p[0], "max_power_rpm": p[1], "max_torque_Nm": c[0],
                               "max_torque_rpm": c[1], "power_over_torque": p[0] / c[0]}
    try:
        for vname, (cd, valves, tb) in VARIANTS.items():
            ice.DISCHARGE_COEFF, ice.VALVES_PER_KIND = cd, valves
            ice._cycle_grid.cache_clear()  # the valve areas are baked into the cached grids
            ice._build_engine.cache_clear()
            rows = {}
            for name, (overrides, p, c) in ENGINES.items():
                r = _evaluate(overrides, tb)
                r["power_error_pct"] = 100.0 * (r["max_power_kW"] / p[0] - 1.0)
                r["torque_error_pct"] = 100.0 * (r["max_torque_Nm"] / c[0] - 1.0)
                r["ratio_error_pct"] = 100.0 * (r["power_over_torque"] / (p[0] / c[0]) - 1.0)
                if name == "T8":  # the T8 test's statements
                    r["power_4400_error_pct"] = 100.0 * (r["power_at_rpm_kW"][4400.0] / p[0] - 1.0)
                    r["torque_2600_error_pct"] = 100.0 * (r["torque_at_rpm_Nm"][2600.0] / c[0] - 1.0)
                    r["power_5000_over_4400"] = r["power_at_rpm_kW"][5000.0] / r["power_at_rpm_kW"][4400.0]
                rows[name] = r
            out["variants"][vname] = {"discharge_coeff": cd, "valves_per_kind": valves,
                                      "combustion_time_ms": 1e3 * tb, "engines": rows}
    finally:
        ice.DISCHARGE_COEFF, ice.VALVES_PER_KIND = saved
        ice._cycle_grid.cache_clear()
        ice._build_engine.cache_clear()
    return out


def table(data: dict) -> str:
    """Return the markdown table of every variant (errors against the thesis)."""
    lines = ["| constants | engine | B [cm] | Pmax [kW] @ rpm | Cmax [N·m] @ rpm | Pmax/Cmax | vs thesis: P, C, P/C |",
             "|---|---|---|---|---|---|---|"]
    for vname, v in data["variants"].items():
        for name, r in v["engines"].items():
            lines.append(
                f"| {vname} | {name} | {r['bore_cm']:.2f} | {r['max_power_kW']:.1f} @ {r['max_power_rpm']:.0f} | "
                f"{r['max_torque_Nm']:.1f} @ {r['max_torque_rpm']:.0f} | {r['power_over_torque']:.3f} | "
                f"{r['power_error_pct']:+.1f} / {r['torque_error_pct']:+.1f} / {r['ratio_error_pct']:+.1f} % |")
    for name, t in data["thesis"].items():
        lines.append(f"| thesis | {name} | | {t['max_power_kW']} @ {t['max_power_rpm']:.0f} | "
                     f"{t['max_torque_Nm']} @ {t['max_torque_rpm']:.0f} | {t['power_over_torque']:.3f} | |")
    return "\n".join(lines)


def main() -> None:
    data = compute()

    def plain(x):
        if isinstance(x, dict):
            return {(f"{k:g}" if isinstance(k, float) else k): plain(v) for k, v in x.items()}
        if isinstance(x, float):
            return round(x, 4) if math.isfinite(x) else None
        if isinstance(x, np.integer):
            return int(x)
        return x

    OUT.write_text(json.dumps(plain(data), indent=1) + "\n")
    print(table(data))
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
