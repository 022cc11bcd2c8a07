"""Write docs/validation.md and docs/validation.json: the Part III vehicles against the thesis.

    python docs/make_validation.py            # writes both files
    python docs/make_validation.py --check    # exits 1 if either differs from what the code gives

For thesis_eco, thesis_neutral and thesis_sport (hev_gym/vehicles/*.toml) every value of
the thesis's T15-T24 and every mass of its Fig. 84/91/98 is put beside the model's:

* T15/T19/T23 (power split): computed from the built vehicle (`Vehicle.info()`);
* T16/T20/T24 (parametrisation): the vehicle's design as loaded from its TOML, which must
  transcribe the table exactly, and the battery pack that the cell rounding builds from it;
* T17/T21 (and T25, sport) pure performance: `hev_gym.analysis.performance.run_performance`;
* T18/T22 and the lap times and energies of the text: one lap of the thesis task on the
  MuJoCo chassis, as stored in docs/results/driver.json (`python docs/make_driver.py`);
* Fig. 84/91/98 and the total masses of the text: `Vehicle.mass_budget`.

Every row states its tolerance. A row outside it is a miss, and each miss is listed with its
reason in MISSES; tests/validation/test_part3_vehicles.py recomputes the model values,
checks every row against its tolerance and the misses against that list, and checks that
both files are up to date.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PAGE = ROOT / "docs" / "validation.md"
DATA = ROOT / "docs" / "validation.json"
DRIVER_RESULTS = ROOT / "docs" / "results" / "driver.json"

VEHICLES = ("thesis_eco", "thesis_neutral", "thesis_sport")

REL = 0.10
"""SPEC §7: values within ±10 %."""
RPM = 500.0
"""SPEC §7: speeds within ±500 rpm."""
EXACT = 1e-9
"""A TOML transcription of a thesis value: equal up to float rounding."""
CLOSED_FORM = 1e-3
"""A closed-form mass ((84), (68), (85)/(86), §14.3) from the same inputs: rounding only."""

CELL_VOLTAGE_V = 3.512
"""Uc,0 of T7: n_series = ceil(Ubat,0/Uc,0) puts the pack within one cell above Ubat,0."""

TRACK_LENGTH_M = 900.0
"""The thesis's reference track: its T18 (1.244 kWh/km for 4.031 MJ) implies 0.900 km, and
our `reference` track is 900 m long too (a different layout)."""

# The thesis's numbers, per vehicle: (source, key, label, unit, value, tolerance kind)
_COMMON_POWER_SPLIT = ("ice_power_kW", "ice_power_rpm", "ice_torque_Nm", "ice_torque_rpm", "etm_power_kW",
                       "etm_torque_Nm")
THESIS: dict[str, dict[str, dict[str, float]]] = {
    "thesis_eco": {
        "split": dict(zip(_COMMON_POWER_SPLIT, (22.44, 5158.0, 52.16, 2842.0, 224.41, 857.2), strict=True)),
        "params": {"driver.ka_per_s": 0.5, "driver.kmax": 0.7, "driver.ksecu": 1.0, "driver.kturn_m": 15.0,
                   "driver.kv_per_s": 0.75, "etm.inner_rotor_radius_mm": 73.0, "etm.outer_stator_radius_mm": 183.0,
                   "etm.wire_section_mm2": 7.45, "battery.open_circuit_voltage_V": 390.0,
                   "battery.total_cell_capacity_kAh": 15.120, "ice.displacement_cc": 500.0,
                   "ice.ignition_deg": -15.0, "differential.ratio": 3.2, "differential.lsd_transfer_pct": 29.0,
                   "gearbox.min_shift_rpm": 1812.0, "gearbox.max_shift_rpm": 3005.0,
                   "gearbox.ratio_1": 3.5, "gearbox.ratio_2": 2.2, "gearbox.ratio_3": 1.7, "gearbox.ratio_4": 1.3,
                   "gearbox.ratio_5": 1.05, "gearbox.ratio_6": 0.95},
        "perf": {"vmax_kmh": 194.940, "t_0_100_s": 9.1027, "d_0_100_m": 116.721, "t_40_120_s": 8.563,
                 "d_40_120_m": 185.168, "t_100_0_s": 2.845, "d_100_0_m": 39.517},
        "lap": {"lap_time_s": 65.795, "energy_MJ": 5.81, "fuel_L_per_100km": 3.89, "electric_kWh_per_km": 1.244},
        "mass": {"differential": 35.000, "gearbox": 29.109, "ice": 94.650, "fuel": 30.200, "battery": 557.760,
                 "etm": 304.409, "total": 2268.0},
    },
    "thesis_neutral": {
        "split": dict(zip(_COMMON_POWER_SPLIT, (71.91, 5158.0, 167.5, 2842.0, 168.18, 642.4), strict=True)),
        "params": {"driver.ka_per_s": 2.0, "driver.kmax": 1.0, "driver.ksecu": 0.59, "driver.kturn_m": 8.0,
                   "driver.kv_per_s": 1.0, "etm.inner_rotor_radius_mm": 60.0, "etm.outer_stator_radius_mm": 160.0,
                   "etm.wire_section_mm2": 12.0, "battery.open_circuit_voltage_V": 380.0,
                   "battery.total_cell_capacity_kAh": 12.753, "ice.displacement_cc": 1598.0,
                   "ice.ignition_deg": -11.0, "differential.ratio": 4.5, "differential.lsd_transfer_pct": 6.0,
                   "gearbox.min_shift_rpm": 2289.0, "gearbox.max_shift_rpm": 3704.0,
                   "gearbox.ratio_1": 3.5, "gearbox.ratio_2": 2.2, "gearbox.ratio_3": 1.7, "gearbox.ratio_4": 1.3,
                   "gearbox.ratio_5": 1.0, "gearbox.ratio_6": 0.8},
        "perf": {"vmax_kmh": 241.003, "t_0_100_s": 5.853, "d_0_100_m": 87.688, "t_40_120_s": 10.225,
                 "d_40_120_m": 293.004, "t_100_0_s": 2.627, "d_100_0_m": 36.484},
        "lap": {"lap_time_s": 49.795, "energy_MJ": 10.893, "fuel_L_per_100km": 14.11, "electric_kWh_per_km": 1.858},
        "mass": {"differential": 35.000, "gearbox": 34.871, "ice": 126.163, "fuel": 30.200, "battery": 470.444,
                 "etm": 254.200, "total": 2094.0},
    },
    "thesis_sport": {
        "split": dict(zip(_COMMON_POWER_SPLIT, (129.4, 5158.0, 298.0, 2842.0, 108.86, 416.2), strict=True)),
        "params": {"driver.ka_per_s": 5.0, "driver.kmax": 1.0, "driver.ksecu": 0.18, "driver.kturn_m": 5.0,
                   "driver.kv_per_s": 1.3, "etm.inner_rotor_radius_mm": 34.0, "etm.outer_stator_radius_mm": 151.0,
                   "etm.wire_section_mm2": 16.7, "battery.open_circuit_voltage_V": 240.0,
                   "battery.total_cell_capacity_kAh": 8.694, "ice.displacement_cc": 2862.0,
                   "ice.ignition_deg": -15.0, "differential.ratio": 4.5, "differential.lsd_transfer_pct": 10.0,
                   "gearbox.min_shift_rpm": 2145.0, "gearbox.max_shift_rpm": 4185.0,
                   "gearbox.ratio_1": 3.5, "gearbox.ratio_2": 2.2, "gearbox.ratio_3": 1.7, "gearbox.ratio_4": 1.3,
                   "gearbox.ratio_5": 1.0, "gearbox.ratio_6": 0.8},
        "perf": {"vmax_kmh": 227.615, "t_0_100_s": 6.129, "d_0_100_m": 92.109, "t_40_120_s": 6.116,
                 "d_40_120_m": 145.95},
        "lap": {"lap_time_s": 43.936, "energy_MJ": 12.231},
        "mass": {"differential": 35.000, "gearbox": 40.899, "ice": 162.430, "fuel": 30.200, "battery": 320.712,
                 "etm": 225.335, "total": 1969.0},
    },
}

SOURCES = {
    "thesis_eco": {"split": "T15", "params": "T16", "perf": "T17", "lap": "T18, §4.2", "mass": "Fig. 84, §4.1"},
    "thesis_neutral": {"split": "T19", "params": "T20", "perf": "T21", "lap": "T22, §5.2", "mass": "Fig. 91, §5.1"},
    "thesis_sport": {"split": "T23", "params": "T24", "perf": "T25", "lap": "§6.2", "mass": "Fig. 98, §6.1"},
}

LABELS = {
    "ice_power_kW": ("Pice,max", "kW"), "ice_power_rpm": ("… at", "rpm"), "ice_torque_Nm": ("Cice,max", "N·m"),
    "ice_torque_rpm": ("… at", "rpm"), "etm_power_kW": ("Petm,max", "kW"), "etm_torque_Nm": ("Cetm,max", "N·m"),
    "driver.ka_per_s": ("ka", "1/s"), "driver.kmax": ("kmax", ""), "driver.ksecu": ("ksecu", ""),
    "driver.kturn_m": ("kturn", "m"), "driver.kv_per_s": ("kv", "1/s"), "etm.inner_rotor_radius_mm": ("Rir", "mm"),
    "etm.outer_stator_radius_mm": ("Ros", "mm"), "etm.wire_section_mm2": ("SCu", "mm²"),
    "battery.open_circuit_voltage_V": ("Ubat,0 (TOML)", "V"),
    "battery.total_cell_capacity_kAh": ("Qbat,0 (TOML)", "kAh"),
    "battery.pack_voltage_V": ("Ubat,0 of the built pack", "V"),
    "battery.pack_capacity_kAh": ("Qbat,0 of the built pack", "kAh"),
    "ice.displacement_cc": ("Vcc,tot", "cc"), "ice.ignition_deg": ("θs", "°"), "differential.ratio": ("idiff", ""),
    "differential.lsd_transfer_pct": ("tdiff", "%"), "gearbox.min_shift_rpm": ("ωt,min", "rpm"),
    "gearbox.max_shift_rpm": ("ωt,max", "rpm"), **{f"gearbox.ratio_{i}": (f"ig,{i}", "") for i in range(1, 7)},
    "vmax_kmh": ("vmax", "km/h"), "t_0_100_s": ("0–100 km/h", "s"), "d_0_100_m": ("0–100 km/h", "m"),
    "t_40_120_s": ("40–120 km/h", "s"), "d_40_120_m": ("40–120 km/h", "m"), "t_100_0_s": ("100–0 km/h", "s"),
    "d_100_0_m": ("100–0 km/h", "m"), "lap_time_s": ("lap time", "s"), "energy_MJ": ("lap energy Et + Ee", "MJ"),
    "fuel_L_per_100km": ("fuel consumption", "l/100 km"), "electric_kWh_per_km": ("electrical discharge", "kWh/km"),
    "differential": ("differential", "kg"), "gearbox": ("gearbox", "kg"), "ice": ("ICE", "kg"),
    "fuel": ("fuel tank", "kg"), "battery": ("battery", "kg"), "etm": ("ETM", "kg"), "total": ("vehicle", "kg"),
}

_PERF_REASON_0_100 = (
    "our cars are weaker and heavier than the thesis's (motor envelope and masses, rows above), and (90) "
    "charges the low gears with 1.66·m of effective mass; with me = m the sport car would be within 4 % "
    "(docs/deviations/performance.md)")
MISSES: dict[tuple[str, str], str] = {
    ("thesis_eco", "etm_power_kW"): (
        "(50) with T16's ig,6 = 0.95 puts the base speed at 6000/0.95/3 = 2105 rpm; the thesis's 224.41 kW / "
        "857.2 N·m is 2500 rpm, its ig,6 = 0.8 value for the other two cars. At 2500 rpm our 839.9 N·m would "
        "be 219.9 kW (−2.0 %)"),
    ("thesis_neutral", "etm_power_kW"): (
        "the T20 motor is the T4 geometry, for which the thesis's own T4 gives 156 kW / 595 N·m; we are "
        "within 4.5 % of T4 and the thesis's two numbers for one motor differ by 8 %"),
    ("thesis_neutral", "etm_torque_Nm"): "as Petm,max: T19's 642.4 N·m against T4's 595 N·m for the same motor",
    ("thesis_eco", "vmax_kmh"): (
        "the thesis's 194.9 km/h needs about 4.1 kN of road load at 54 m/s for its 224 kW motor, twice our "
        "drag; its neutral car's 241 km/h is consistent with our drag (docs/deviations/performance.md)"),
    ("thesis_neutral", "vmax_kmh"): (
        "241 km/h is 6790 rpm in 6th gear; we hold the engine's 6000 rpm (50), which caps the car at 213 km/h"),
    ("thesis_eco", "d_0_100_m"): _PERF_REASON_0_100,
    ("thesis_neutral", "t_0_100_s"): _PERF_REASON_0_100,
    ("thesis_neutral", "d_0_100_m"): _PERF_REASON_0_100,
    ("thesis_sport", "t_0_100_s"): _PERF_REASON_0_100,
    ("thesis_sport", "d_0_100_m"): _PERF_REASON_0_100,
    ("thesis_neutral", "t_40_120_s"): (
        "the thesis's 10.2 s is slower than its own 0–100 (5.85 s); ours has the motor's constant power and "
        "the engine's full load from 40 km/h in 2nd"),
    ("thesis_neutral", "d_40_120_m"): "the distance of the same run: the thesis's 40–120 is slower than its 0–100",
    ("thesis_sport", "t_40_120_s"): _PERF_REASON_0_100,
    ("thesis_sport", "d_40_120_m"): _PERF_REASON_0_100,
}
"""Rows outside their tolerance, with the reason the page gives."""


@dataclass(frozen=True)
class Row:
    vehicle: str
    group: str
    key: str
    thesis: float
    model: float | None
    tolerance: str
    """``rel:x`` (relative), ``abs:x`` (absolute), or ``none`` (shown, not a target)."""

    @property
    def within(self) -> bool | None:
        """Return whether the model is within the tolerance, None for an information row."""
        kind, _, x = self.tolerance.partition(":")
        if kind == "none" or self.model is None:
            return None
        if kind == "rel":
            return abs(self.model - self.thesis) <= float(x) * abs(self.thesis) + 1e-12
        return abs(self.model - self.thesis) <= float(x) + 1e-12


def _tolerance(group: str, key: str) -> str:
    if key == "battery.pack_voltage_V":
        return f"abs:{CELL_VOLTAGE_V:g}"
    if key == "battery.pack_capacity_kAh":
        return f"rel:{REL:g}"
    if group == "params":
        return f"rel:{EXACT:g}"
    if group == "split" and key.endswith("_rpm"):
        return f"abs:{RPM:g}"
    if group == "lap":
        return "none"
    if group == "mass" and key in ("differential", "ice", "fuel", "battery"):
        return f"rel:{CLOSED_FORM:g}"
    return f"rel:{REL:g}"


def model_values(name: str) -> dict[str, dict[str, float | None]]:
    """Return the model's values of one vehicle, keyed like THESIS[name]."""
    from hev_gym.analysis.performance import run_performance
    from hev_gym.components.vehicle import load_vehicle

    design = load_vehicle(name)
    vehicle = design.build()
    info = vehicle.info()
    ice, etm, bat = info["ice"], info["etm"], info["battery"]
    split = {"ice_power_kW": ice["max_power_kW"], "ice_power_rpm": ice["max_power_rpm"],
             "ice_torque_Nm": ice["max_torque_Nm"], "ice_torque_rpm": ice["max_torque_rpm"],
             "etm_power_kW": etm["max_power_kW"], "etm_torque_Nm": etm["max_torque_Nm"]}
    d = design
    params = {"driver.ka_per_s": d.driver.ka_per_s, "driver.kmax": d.driver.kmax, "driver.ksecu": d.driver.ksecu,
              "driver.kturn_m": d.driver.kturn_m, "driver.kv_per_s": d.driver.kv_per_s,
              "etm.inner_rotor_radius_mm": 1e3 * d.etm.inner_rotor_radius_m,
              "etm.outer_stator_radius_mm": 1e3 * d.etm.outer_stator_radius_m,
              "etm.wire_section_mm2": d.etm.wire_section_mm2,
              "battery.open_circuit_voltage_V": d.battery.open_circuit_voltage_V,
              "battery.total_cell_capacity_kAh": d.battery.total_cell_capacity_Ah / 1e3,
              "battery.pack_voltage_V": bat["voltage_V"],
              "battery.pack_capacity_kAh": bat["n_cells"] * d.battery.cell.capacity_Ah / 1e3,
              "ice.displacement_cc": d.ice.displacement_cc, "ice.ignition_deg": d.ice.ignition_deg,
              "differential.ratio": d.differential.ratio, "differential.lsd_transfer_pct": 100 * d.differential.lsd_transfer,
              "gearbox.min_shift_rpm": d.gearbox.min_shift_rpm, "gearbox.max_shift_rpm": d.gearbox.max_shift_rpm,
              **{f"gearbox.ratio_{i + 1}": r for i, r in enumerate(d.gearbox.ratios)}}
    perf = run_performance(vehicle)
    lap = _stored_lap(name)
    mass = {k: v for k, v in info["mass_kg"].items()}
    return {"split": split, "params": params, "perf": perf, "lap": lap, "mass": mass}


def _stored_lap(name: str) -> dict[str, float]:
    """Return the lap values of docs/results/driver.json (MuJoCo chassis, thesis task)."""
    from hev_gym.core.constants import GASOLINE_DENSITY_KG_L, GASOLINE_LHV_J_KG

    row = next(r for r in json.loads(DRIVER_RESULTS.read_text())["vehicles"] if r["vehicle"] == name)
    fuel_kg = row["fuel_g"] / 1e3
    km = TRACK_LENGTH_M / 1e3
    electric_kWh = (row["energy_MJ"] * 1e6 - GASOLINE_LHV_J_KG * fuel_kg) / 3.6e6
    return {"lap_time_s": row["lap_time_s"], "energy_MJ": row["energy_MJ"],
            "fuel_L_per_100km": fuel_kg / GASOLINE_DENSITY_KG_L / km * 100.0,
            "electric_kWh_per_km": electric_kWh / km}


def rows(models: dict[str, dict] | None = None) -> list[Row]:
    """Return every row of the page (models: precomputed model_values per vehicle)."""
    out = []
    for name in VEHICLES:
        model = (models or {}).get(name) or model_values(name)
        for group, values in THESIS[name].items():
            keys = list(values)
            if group == "params":  # the built pack beside the TOML's battery values
                keys[keys.index("battery.total_cell_capacity_kAh") + 1:1] = ["battery.pack_voltage_V",
                                                                             "battery.pack_capacity_kAh"]
            for key in keys:
                thesis = values.get(key)
                if thesis is None:  # the pack rows compare with the TOML's thesis values
                    thesis = values["battery.open_circuit_voltage_V" if "voltage" in key
                                    else "battery.total_cell_capacity_kAh"]
                out.append(Row(name, group, key, float(thesis), _num(model[group].get(key)), _tolerance(group, key)))
    return out


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _fmt(x: float | None) -> str:
    if x is None:
        return "—"
    a = abs(x)
    return f"{x:.0f}" if a >= 1000 else f"{x:.1f}" if a >= 100 else f"{x:.2f}" if a >= 10 else f"{x:.3f}"


def _tol_text(t: str) -> str:
    kind, _, x = t.partition(":")
    if kind == "none":
        return "not a target"
    if kind == "abs":
        return f"±{float(x):g} {'V' if float(x) < 10 else 'rpm'}"
    v = float(x)
    return "exact" if v <= EXACT else f"±{100 * v:g} %"


def render(all_rows: list[Row]) -> str:
    """Return the markdown page."""
    lines = [
        "# The Part III vehicles against the thesis",
        "",
        "<!-- Generated by `python docs/make_validation.py` from the code and docs/results/driver.json; "
        "do not edit by hand. -->",
        "",
        "Every value of the thesis's T15–T24 and every mass of its Fig. 84/91/98 beside the model's, for the "
        "three vehicles it optimised (`hev_gym/vehicles/thesis_eco.toml`, `thesis_neutral.toml`, "
        "`thesis_sport.toml`). Sources of the model values: the built vehicle (`hev-gym info`), its TOML "
        "(the parametrisation tables, which must be transcribed exactly), `hev-gym perf` (pure performance) "
        "and one lap of the thesis task on the MuJoCo chassis (docs/results/driver.json, written by "
        "`python docs/make_driver.py`). `tests/validation/test_part3_vehicles.py` recomputes the model values "
        "and checks every row at the tolerance stated here.",
        "",
        "Tolerances (SPEC §7): values ±10 %, peak speeds ±500 rpm; TOML transcriptions exact; closed-form "
        "masses ((84) ICE, (68) battery, (85)/(86) fuel, §14.3 differential) ±0.1 %; the built pack's voltage "
        "within one cell (3.512 V) of Ubat,0, its capacity ±10 %. The lap rows are not targets: our "
        "`reference` track is 900 m long like the "
        "thesis's, but it is not its layout (the thesis's track is not in its text), so lap time and energy "
        "are shown for scale only.",
        "",
    ]
    n_target = sum(r.within is not None for r in all_rows)
    n_miss = sum(r.within is False for r in all_rows)
    lines += [f"{n_target} rows are targets, {n_target - n_miss} are met, {n_miss} are missed (reasons below "
              "each table).", ""]
    titles = {"thesis_eco": "Economical use (αFO = 1e2)", "thesis_neutral": "Neutral driving (αFO = 1)",
              "thesis_sport": "Sportive use (αFO = 1e-2)"}
    for name in VEHICLES:
        lines += [f"## `{name}` — {titles[name]}", "", "| source | quantity | unit | thesis | model | Δ | tolerance | |",
                  "|---|---|---|---|---|---|---|---|"]
        misses = []
        for r in (r for r in all_rows if r.vehicle == name):
            label, unit = LABELS[r.key]
            if r.model is None:
                delta = "—"
            elif r.tolerance.startswith("abs"):
                delta = f"{r.model - r.thesis:+.0f} {unit}" if unit == "rpm" else f"{r.model - r.thesis:+.2f} {unit}"
            elif r.thesis != 0:
                delta = f"{100 * (r.model / r.thesis - 1):+.1f} %"
            else:
                delta = f"{r.model - r.thesis:+.3g}"
            mark = {True: "✓", False: "✗", None: ""}[r.within]
            if r.within is False:
                misses.append((label, unit, r.key))
            lines.append(f"| {SOURCES[name][r.group]} | {label} | {unit} | {_fmt(r.thesis)} | {_fmt(r.model)} | "
                         f"{delta} | {_tol_text(r.tolerance)} | {mark} |")
        lines.append("")
        if misses:
            lines += ["Missed:", ""]
            for label, unit, key in misses:
                lines.append(f"- **{label}{' [' + unit + ']' if unit else ''}**: {MISSES.get((name, key), 'NO REASON GIVEN')}.")
            lines.append("")
    lines += [
        "## Notes common to the three vehicles",
        "",
        "- **Engine peak speeds.** The thesis's 5158 and 2842 rpm are nodes of its 2000–6000 rpm grid of 20 "
        "speeds; ours are the nodes of a 27-speed grid from 1000 to 6000 rpm (192 rpm apart). The values are "
        "4–7 % low for all four of the thesis's engines alike (docs/deviations/ice.md).",
        "- **Motors.** The thesis's amplitude factor √2 is followed (docs/deviations/etm.md); the sport and "
        "eco torques are within 2.5 %.",
        "- **Battery.** The pack has whole cells (§9.5): n_series = ceil(Ubat,0/3.512 V), n_parallel = "
        "round(Qbat,0/(n_series·Qc)). This gives the thesis's cell counts, hence its battery masses, exactly. "
        "The built pack's capacity is 2.2 % above Qbat,0 for all three cars: the thesis's Qbat,0 values are "
        "exactly n_cells × 9.0 Ah (15120/1680, 12753/1417, 8694/966), the cell's nominal rating, while its T7 "
        "gives Qc = 9.2 Ah, which we use.",
        "- **Masses.** The vehicle total is the chassis (1200 kg), the powertrain above and the brakes "
        "(30.6 kg); the thesis's totals are printed without their split. ETM and gearbox masses follow our "
        "motor geometry (58) and engine torque (89).",
        "",
    ]
    return "\n".join(lines)


def as_json(all_rows: list[Row]) -> str:
    """Return the JSON written beside the page."""
    data = [{"vehicle": r.vehicle, "source": SOURCES[r.vehicle][r.group], "key": r.key, "thesis": r.thesis,
             "model": None if r.model is None else round(r.model, 6), "tolerance": r.tolerance, "within": r.within,
             "reason": MISSES.get((r.vehicle, r.key)) if r.within is False else None} for r in all_rows]
    return json.dumps(data, indent=1, ensure_ascii=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a file is out of date")
    args = ap.parse_args(argv)
    all_rows = rows()
    page, data = render(all_rows), as_json(all_rows)
    if args.check:
        stale = [p.name for p, text in ((PAGE, page), (DATA, data)) if not p.exists() or p.read_text() != text]
        if stale:
            print("out of date (run `python docs/make_validation.py`): " + ", ".join(stale))
            return 1
        return 0
    PAGE.write_text(page)
    DATA.write_text(data)
    print(f"wrote {PAGE.relative_to(ROOT)} and {DATA.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
