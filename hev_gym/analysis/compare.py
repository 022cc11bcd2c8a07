"""``hev-gym compare``: every policy through the one evaluation loop on the same env (SPEC §6).

Each row is the ``lap --json`` / ``cycle --json`` row of SPEC §6 for one policy, plus:

* ``gap_to_dp_pct``: the policy's SOC-corrected fuel over the DP optimum's, minus one, in
  percent (None when dp is not compared);
* ``soc_correction_efficiency`` and ``soc_correction_source``: how the SOC-corrected fuel
  was computed. Without dp, at the default equivalent efficiency of
  :func:`hev_gym.kernels.objective.soc_corrected_fuel_kg` (0.30). With dp, at the vehicle's own
  marginal cost of charge on this speed profile: λ = ∂(least fuel)/∂SOC_end from DP's
  optimum at SOC_init ± 0.002 (SAE J1711's regression of fuel against the net energy
  change, taken on the optimum), η = E_pack/(λ·LHV). A fixed 0.30 credits a depleting
  policy with fuel it could not have saved (thesis_neutral on WLTC: λ gives η ≈ 0.26, so
  0.30 credits a rule strategy ending 0.037 SOC low with 4 % fuel). On a track, and
  wherever DP cannot end charge-sustaining, the default is kept: a flat-out lap has no
  torque left to charge with, and λ at that boundary prices the last bit of charge, not
  the energy. On HEVLap-v0's endurance and charge-sustaining tasks, at the task's own price
  of electrochemical energy (1/``CHARGE_SUSTAINING_S``, source ``task``);
* ``dp_bound_g`` and ``gap_to_dp_bound_pct`` (cycles): the exact lower bound on the same
  speed profile, DP's least fuel ending at this policy's own final SOC — no correction.

ECMS runs with its equivalence factor tuned for charge sustaining (|ΔSOC| < 0.01) unless
``ecms_s`` is given; on HEVLap-v0's endurance task it is tuned to end just above the SOC
floor, where the task's optimum ends. On a track (HEVLap-v0), the dp row is DP's optimum
of the task's own cost on the driver's speed trace (:func:`hev_gym.agents.dp.solve_lap_dp`: the
driver, not the split, sets the speed), replayed closed-loop in the lap env, so every row
is measured on the same model; ``const:U`` rows split U on every step. Every row carries
the env's undiscounted ``return``; a track's rows are ranked by it (best first).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hev_gym.kernels.objective import fuel_L_per_100km, soc_corrected_fuel_kg

BASELINES = ("aecms", "ecms", "rule", "dp")
"""The default policies of a cycle's comparison. :func:`compare` runs any name of the policy
registry (:mod:`hev_gym.agents.registry`: these, ``const:U`` and any registered since) or
saved SB3 models (.zip)."""
TRACK_BASELINES = ("aecms", "ecms", "rule", "const:-1", "const:-0.5", "const:0", "const:0.5",
                   "const:1", "dp")
"""The default policies of a track's comparison: every baseline and the constant splits."""

MARGINAL_SOC_STEP = 0.002
"""Half step [-] of the central difference of DP's least fuel in SOC_end (λ): small, since
the least fuel is convex in SOC_end (on a 160 s cycle λ rises by 50 % over ±0.004); on
WLTC it spans ~60 g of fuel, far above the DP's grid accuracy."""


def _make_env(vehicle: Any, cycle: Any, track: Any, chassis: str, objective: str | None = None):
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids

    kw = {} if objective is None else {"objective": objective}
    if cycle is not None:
        return gym.make("HEVCycle-v0", vehicle=vehicle, cycle=cycle, control="split", **kw)
    return gym.make("HEVLap-v0", vehicle=vehicle, track=track, chassis=chassis, control="split", **kw)


def compare(
    vehicle: Any = "thesis_neutral",
    cycle: Any = None,
    track: Any = None,
    policies: Sequence[str] | None = None,
    *,
    chassis: str = "mujoco",
    objective: str | None = None,
    ecms_s: float | None = None,
    dp_options: dict[str, Any] | None = None,
    traces: dict[str, dict[str, np.ndarray]] | None = None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Return one SPEC §6 result row per policy (plus the gap and correction keys), in order.

    Args:
        vehicle: bundled name, TOML path or VehicleDesign.
        cycle: a drive cycle (HEVCycle-v0) — exactly one of ``cycle`` and ``track``.
        track: a track (HEVLap-v0, ``chassis``).
        policies: names of the policy registry (:func:`hev_gym.agents.registry.make_policy`:
            :data:`BASELINES`, ``const:U``, ...) or paths to saved SB3 models; None:
            :data:`BASELINES` on a cycle, :data:`TRACK_BASELINES` on a track.
        objective: the env's objective (None: its default; HEVLap-v0: the endurance stint,
            HEVCycle-v0: charge_sustaining).
        ecms_s: fixed ECMS equivalence factor; None: tuned for charge sustaining.
        dp_options: extra keyword arguments of :func:`hev_gym.agents.dp.solve_dp`.
        traces: if given, filled with each policy's per-step trace arrays (for plots).
        progress: report on stderr a line as each policy starts and one as it finishes,
            and the DP's own progress (``hev_gym.agents.dp.DPProgress``; unless ``dp_options``
            sets ``progress``).

    Raises:
        ValueError: one-line message on a bad combination or an unknown policy.
    """
    from hev_gym.agents.registry import check_policy_name, find_policy, make_policy, policy_names
    from hev_gym.envs.evaluate import run_episode

    if (cycle is None) == (track is None):
        raise ValueError("compare needs exactly one of a cycle (--cycle) or a track (--track)")
    if policies is None:
        policies = BASELINES if track is None else TRACK_BASELINES
    names = [str(p) for p in policies]
    if not names:
        raise ValueError(f"no policies to compare; allowed: {', '.join(BASELINES)}, const:U or a .zip")
    for p in names:
        if find_policy(p) is not None:
            check_policy_name(p)  # const:U with U out of range
        elif not p.endswith(".zip"):
            raise ValueError(
                f"unknown policy {p!r}; allowed: {', '.join(n for n in policy_names() if ':' not in n)}, "
                "const:U (U in [-1, 1]) or saved SB3 models (.zip, several training seeds joined by +)"
            )
        for part in learned_members(p):
            if not part.endswith(".zip"):
                raise ValueError(f"policy {p!r}: {part!r} is not a saved SB3 model (.zip)")
            if not Path(part).exists():
                raise ValueError(f"policy {p!r}: file {part!r} not found")
    dp_options = dict(dp_options or {})
    dp_options.setdefault("progress", None if progress else False)

    def say(message: str) -> None:
        if progress:
            print(f"compare: {message}", file=sys.stderr, flush=True)

    rows: dict[str, dict[str, Any]] = {}
    runs: dict[str, dict[str, np.ndarray]] = {} if traces is None else traces
    dp_result = None
    order = names

    def make() -> Any:
        return _make_env(vehicle, cycle, track, chassis, objective)

    for i, name in enumerate(order, start=1):
        tag = f"[{i}/{len(order)}] {name}"
        say(f"{tag} ...")
        t_policy = time.perf_counter()
        env = make()
        if name == "ecms":
            from hev_gym.agents.ecms import task_soc_change, tune_ecms_for_task

            s = ecms_s
            if s is None:
                target, tol = task_soc_change(env)
                say(f"{tag}: tuning the equivalence factor for ΔSOC {target:+.3f} ...")
                s, dsoc = tune_ecms_for_task(make)
                if abs(dsoc - target) >= tol:
                    warnings.warn(
                        f"ECMS cannot end at ΔSOC {target:+.3f} here; s={s:g} comes closest "
                        f"(ΔSOC {dsoc:+.4f})", stacklevel=2)
            policy = make_policy("ecms", env, s=s)
        elif name == "dp":
            if track is None:
                policy = make_policy("dp", env, **dp_options)
            else:  # the lap DP reports no progress
                policy = make_policy("dp", env, **{k: v for k, v in dp_options.items() if k != "progress"})
            dp_result = policy.result
        elif find_policy(name) is not None:
            policy = make_policy(name, env)
        elif len(learned_members(name)) > 1:  # one model per training seed: a mean row
            members = []
            for j, part in enumerate(learned_members(name)):
                member_env = env if j == 0 else make()
                member, trace = run_episode(member_env, make_policy(part, member_env), seed=0)
                member["policy"] = part
                members.append(member)
                if j == 0:
                    runs[name] = trace
            row = _mean_row(members)
            row["policy"] = name
            rows[name] = row
            say(f"{tag}: done in {time.perf_counter() - t_policy:.1f} s ({len(members)} training "
                f"seeds, mean fuel {row['fuel_g']:.1f} g)")
            continue
        else:
            from hev_gym.envs.evaluate import evaluate_policy_seeds

            policy = make_policy(name, env)
            say(f"{tag}: evaluating over seeds 0, 1, 2 ...")
            spread = evaluate_policy_seeds(make, policy, (0, 1, 2))
        row, runs[name] = run_episode(env, policy, seed=0)
        row["policy"] = name
        if name.endswith(".zip"):  # learned rows carry ± std over evaluation seeds, n_seeds
            row.update({k: v for k, v in spread.items() if k.endswith("_std") or k == "n_seeds"})
        rows[name] = row
        say(f"{tag}: done in {time.perf_counter() - t_policy:.1f} s (fuel {row['fuel_g']:.1f} g, "
            f"SOC {row['soc_start']:.3f} -> {row['soc_end']:.3f})")
    out = [rows[n] for n in names]
    pack_J = float(env.unwrapped.design.battery.energy_J)  # the vehicle every row ran
    eta, source = 0.30, "default"
    if track is not None and env.unwrapped.objective != "thesis":  # the task's own price
        from hev_gym.envs.lap import CHARGE_SUSTAINING_S

        eta, source = 1.0 / CHARGE_SUSTAINING_S, "task"
    sustaining = dp_result is not None and abs(dp_result.soc_final - dp_result.soc_init) < 1e-3
    if sustaining and track is None:
        from hev_gym.core.constants import GASOLINE_LHV_J_KG

        try:
            lam = marginal_fuel_kg_per_soc(dp_result)
            eta, source = pack_J / (lam * GASOLINE_LHV_J_KG), "dp_marginal"
        except ValueError as e:  # e.g. a cycle on which the DP burns no fuel
            warnings.warn(f"SOC correction at the default efficiency 0.30: {e}", stacklevel=2)
    for r in out:
        r["delta_soc"] = float(r["soc_end"]) - float(r["soc_start"])
        fuel_kg = r["fuel_g"] / 1000.0
        corrected = soc_corrected_fuel_kg(fuel_kg, r["soc_start"], r["soc_end"], pack_J, eta)
        r["soc_corrected_fuel_L_per_100km"] = fuel_L_per_100km(corrected, r["distance_m"])
        if "training_seeds" in r:  # each seed's corrected fuel at this η; the row is their mean
            per = [fuel_L_per_100km(soc_corrected_fuel_kg(m["fuel_g"] / 1000.0, m["soc_start"],
                                                          m["soc_end"], pack_J, eta), m["distance_m"])
                   for m in r["training_seeds"]]
            for m, v in zip(r["training_seeds"], per, strict=True):
                m["soc_corrected_fuel_L_per_100km"] = v
            r["soc_corrected_fuel_L_per_100km"] = float(np.mean(per))
            r["soc_corrected_fuel_L_per_100km_std"] = float(np.std(per))
        r["soc_correction_efficiency"] = eta
        r["soc_correction_source"] = source
        r["dp_bound_g"] = r["gap_to_dp_bound_pct"] = None
        if dp_result is not None and track is None:
            try:  # None where the DP's window or the profile cannot reach that SOC
                bound = dp_result.fuel_at(float(r["soc_end"]))
            except ValueError:
                continue
            r["dp_bound_g"] = 1000.0 * bound
            r["gap_to_dp_bound_pct"] = 100.0 * (fuel_kg / bound - 1.0)
    ref = rows["dp"]["soc_corrected_fuel_L_per_100km"] if "dp" in rows else None
    for r in out:
        r["gap_to_dp_pct"] = (
            100.0 * (r["soc_corrected_fuel_L_per_100km"] / ref - 1.0) if ref else None
        )
        for m in r.get("training_seeds", ()):
            m["gap_to_dp_pct"] = 100.0 * (m["soc_corrected_fuel_L_per_100km"] / ref - 1.0) if ref else None
    if track is not None:  # ranked by the env's own return, best first
        out.sort(key=lambda r: -r["return"])
    return out


def learned_members(name: str) -> list[str]:
    """Return the saved models of a policy name: ``a.zip+b.zip+c.zip`` (one per training seed,
    compared as one row) gives the three paths, ``a.zip`` itself, anything else nothing."""
    parts = [p.strip() for p in str(name).split("+")]
    return parts if len(parts) > 1 or name.endswith(".zip") else []


MEMBER_KEYS = ("policy", "completed", "failure", "return", "fuel_g", "soc_start", "soc_end",
               "distance_m", "lap_time_s", "energy_MJ", "FO")
"""What a mean row keeps of each training seed's own row (``training_seeds``)."""


def _mean_row(members: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the row of several training seeds: numeric entries averaged, ``return_std``
    and ``fuel_g_std`` (population std over the seeds), ``completed`` only if every seed
    completed, ``failure`` the failures seen, ``n_training_seeds`` and ``training_seeds``
    (each seed's own values, :data:`MEMBER_KEYS`). The SOC-corrected fuel is averaged over
    the seeds after the correction (:func:`compare`), with its std."""
    row = dict(members[0])
    for k, v in members[0].items():
        vals = [m.get(k) for m in members]
        if isinstance(v, (int, float)) and not isinstance(v, bool) and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in vals):
            row[k] = float(np.mean(vals))
    row["completed"] = all(bool(m["completed"]) for m in members)
    failures = sorted({str(m["failure"]) for m in members if m["failure"] is not None})
    row["failure"] = ", ".join(failures) if failures else None
    if not all(m.get("lap_time_s") is not None for m in members):
        row["lap_time_s"] = None
    for k in ("return", "fuel_g"):
        row[f"{k}_std"] = float(np.std([m[k] for m in members]))
    row["n_training_seeds"] = len(members)
    row["training_seeds"] = [{k: m.get(k) for k in MEMBER_KEYS} for m in members]
    return row


def marginal_fuel_kg_per_soc(result: Any) -> float:
    """Return λ = ∂(least fuel)/∂SOC_end [kg per unit SOC] of a DP optimum.

    Central difference of :meth:`hev_gym.agents.dp.DPResult.fuel_at` at SOC_init ±
    :data:`MARGINAL_SOC_STEP`; where the profile cannot end charge-sustaining (a flat-out
    lap: the engine has no torque left to charge with), at the highest final SOC the DP
    reaches, one-sided, and with a step a quarter as long if the profile reaches too little.

    Raises:
        ValueError: if no positive λ can be measured (no fuel burnt near SOC_init).
    """
    s_c = result.soc_init if abs(result.soc_final - result.soc_init) < 1e-3 else result.soc_final
    lam = float("nan")
    for h in (MARGINAL_SOC_STEP, MARGINAL_SOC_STEP / 4.0):  # a short lap reaches little
        for lo, hi in ((s_c - h, s_c + h), (s_c - 2.0 * h, s_c)):
            try:
                lam = (result.fuel_at(hi) - result.fuel_at(lo)) / (hi - lo)
                break
            except ValueError:
                continue
        if np.isfinite(lam):
            break
    if not (np.isfinite(lam) and lam > 0.0):
        raise ValueError(f"no positive marginal fuel cost of charge near SOC {s_c:.3f} (λ={lam})")
    return float(lam)


def compare_figures(
    traces: dict[str, dict[str, np.ndarray]], env: Any, out: str | Path, prefix: str = "compare"
) -> list[Path]:
    """Write the comparison figures: speed trace, every policy's SOC, engine and motor
    operating points of every policy on the maps; return the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hev_gym.analysis.plots import _save, engine_bsfc_map, motor_efficiency_map

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    u = env.unwrapped
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    first = next(iter(traces.values()))
    if "target_speed_kmh" in first:
        ax.plot(first["t_s"], first["target_speed_kmh"], "k--", lw=1, label="target")
    for name, tr in traces.items():
        label = Path(name).stem if name.endswith(".zip") else name
        ax.plot(tr["t_s"], tr["speed_kmh"], lw=1.0, label=label)
        ax2.plot(tr["t_s"], tr["soc"], lw=1.2, label=label)
    ax.set_ylabel("speed [km/h]")
    ax.legend(loc="upper right", fontsize=8)
    ax2.set_ylabel("SOC [-]")
    ax2.set_xlabel("time [s]")
    ax2.legend(loc="best", fontsize=8)
    ax.set_title(f"{prefix}: speed and SOC per policy")
    paths = [_save(fig, out / f"{prefix}_speed_soc.png")]
    for name, tr in traces.items():
        stem = Path(name).stem if name.endswith(".zip") else name
        on = tr["ice_torque_Nm"] > 0
        paths.append(engine_bsfc_map(u.vehicle.ice, out / f"{prefix}_{stem}_bsfc_points.png",
                                     tr["ice_rpm"][on], tr["ice_torque_Nm"][on],
                                     title=f"{stem}: engine operating points"))
        paths.append(motor_efficiency_map(u.vehicle.etm, out / f"{prefix}_{stem}_etm_points.png",
                                          tr["etm_rpm"], tr["etm_torque_Nm"],
                                          title=f"{stem}: ETM operating points"))
    return paths


COLUMNS = (
    ("policy", "policy", "{}"),
    ("return", "return", "{:.2f}"),
    ("completed", "done", "{}"),
    ("fuel_g", "fuel g", "{:.1f}"),
    ("fuel_L_per_100km", "L/100km", "{:.3f}"),
    ("soc_start", "SOC0", "{:.3f}"),
    ("soc_end", "SOC1", "{:.4f}"),
    ("delta_soc", "ΔSOC", "{:+.4f}"),
    ("soc_corrected_fuel_L_per_100km", "corr L/100km", "{:.3f}"),
    ("gap_to_dp_pct", "gap to DP %", "{:+.2f}"),
    ("gap_to_dp_bound_pct", "vs DP same SOC %", "{:+.2f}"),
    ("energy_MJ", "E MJ", "{:.2f}"),
    ("FO", "FO", "{:.2f}"),
    ("wall_s", "wall s", "{:.1f}"),
)


def format_compare_table(rows: list[dict[str, Any]]) -> str:
    """Return the rows as an aligned text table."""
    cells = [[h for _, h, _ in COLUMNS]]
    for r in rows:
        cells.append(
            ["-" if r.get(k) is None else f.format(r[k]) for k, _, f in COLUMNS]
        )
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    return "\n".join("  ".join(c[i].rjust(widths[i]) for i in range(len(c))) for c in cells)


def add_compare_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Return the ``compare`` sub-parser added to ``subparsers`` (``func`` = cmd_compare)."""
    p = subparsers.add_parser("compare", help="compare policies on one cycle or track")
    p.add_argument("--vehicle", default="thesis_neutral", help="bundled name or TOML path")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--track", help="bundled track, track file or random:SEED (HEVLap-v0)")
    where.add_argument("--cycle", help="WLTC, NEDC, UDDS, HWFET, FTP75 or a CSV (HEVCycle-v0)")
    p.add_argument(
        "--policies",
        default=None,
        help="comma-separated: aecms, ecms, rule, dp, const:U or saved SB3 models (.zip; "
             "A.zip+B.zip+C.zip: one model per training seed, one row of their mean ± std); "
             f"default {','.join(BASELINES)} on a cycle, {','.join(TRACK_BASELINES)} on a track",
    )
    p.add_argument("--objective", default=None,
                   choices=["endurance", "thesis", "charge_sustaining", "soc_corrected"],
                   help="the env's objective (default: the env's own; laps: endurance, thesis, "
                        "charge_sustaining; cycles: charge_sustaining, soc_corrected, thesis)")
    p.add_argument("--chassis", default="mujoco", choices=["mujoco", "point"], help="laps only")
    p.add_argument("--ecms-s", type=float, default=None, help="fixed ECMS s (default: tuned)")
    p.add_argument("--json", action="store_true", help="print the JSON list of SPEC §6 rows")
    p.add_argument("--plots", metavar="DIR", default=None,
                   help="write speed/SOC and operating-point figures of every policy, the comparison's "
                        "record (*.compare.json) and report.html to DIR")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="print no progress on stderr (by default: a line per policy and the DP's bar)")
    p.set_defaults(func=cmd_compare)
    return p


def cmd_compare(args: argparse.Namespace) -> int:
    """Run ``hev-gym compare``; print the table (or ``--json`` list); return the exit code."""
    names = None if args.policies is None else [
        p.strip() for p in str(args.policies).split(",") if p.strip()]
    traces: dict[str, dict[str, np.ndarray]] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rows = compare(
            args.vehicle,
            cycle=args.cycle,
            track=args.track,
            policies=names,
            chassis=getattr(args, "chassis", "mujoco"),
            objective=getattr(args, "objective", None),
            ecms_s=getattr(args, "ecms_s", None),
            traces=traces,
            progress=getattr(args, "progress", True),
        )
    for w in caught:
        print(f"hev-gym compare: note: {w.message}", file=sys.stderr)
    if getattr(args, "plots", None):
        env = _make_env(args.vehicle, args.cycle, args.track, getattr(args, "chassis", "mujoco"),
                        getattr(args, "objective", None))
        shown = {r["policy"]: traces[r["policy"]] for r in rows if r["policy"] in traces}
        from hev_gym.analysis.report import build_report, write_compare_record

        prefix = str(args.cycle or args.track)
        paths = compare_figures(shown, env, args.plots, prefix=Path(prefix).stem)
        write_compare_record(env, rows, shown, args.plots, Path(prefix).stem)
        report = build_report(args.plots)
        print(f"hev-gym compare: wrote {len(paths)} figures, the comparison's record and {report.name} "
              f"to {args.plots}", file=sys.stderr)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(format_compare_table(rows))
    return 0
