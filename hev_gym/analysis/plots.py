"""The figures of SPEC §8 (matplotlib, PNG).

Map figures accept optional operating points so the lap and cycle runs can draw
their trajectories on them (Fig. 76/89 for the engine, Fig. 77/90 for the motor).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from hev_gym.core.constants import RAD_S_TO_RPM  # noqa: E402

if TYPE_CHECKING:
    import gymnasium as gym

    from hev_gym.components.etm import ETM
    from hev_gym.components.ice import ICE


def engine_bsfc_map(
    engine: ICE,
    path: str | Path,
    points_rpm: ArrayLike | None = None,
    points_Nm: ArrayLike | None = None,
    title: str | None = None,
) -> Path:
    """Write the engine BSFC map with its full-load curve (Fig. 52/76) and return the path.

    Args:
        engine: a built ``hev_gym.components.ice.ICE``.
        path: PNG file to write.
        points_rpm, points_Nm: optional operating points (engine speed, torque) to overlay.
        title: figure title.
    """
    m = engine.maps
    rpm = m.speed_rad_s * RAD_S_TO_RPM
    K, W = np.meshgrid(m.throttle, rpm, indexing="ij")
    tq = m.torque_Nm
    bsfc = np.where(np.isfinite(m.bsfc_g_kWh) & (tq > 0), m.bsfc_g_kWh, np.nan)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    finite = bsfc[np.isfinite(bsfc)]
    if finite.size:
        lo = float(np.nanmin(finite))
        levels = np.linspace(lo, min(lo * 2.2, float(np.nanmax(finite))), 15)
        cs = ax.contourf(W, tq, bsfc, levels=levels, cmap="viridis_r", extend="max")
        fig.colorbar(cs, ax=ax, label="BSFC [g/kWh]")
    ax.plot(rpm, m.torque_Nm[-1], "k-", lw=2, label="full load")
    if points_rpm is not None and points_Nm is not None:
        ax.plot(np.asarray(points_rpm), np.asarray(points_Nm), "r.", ms=3, alpha=0.6, label="operating points")
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("engine torque [N·m]")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "Engine BSFC map (thesis Fig. 52)")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def motor_efficiency_map(
    motor: ETM,
    path: str | Path,
    points_rpm: ArrayLike | None = None,
    points_Nm: ArrayLike | None = None,
    title: str | None = None,
) -> Path:
    """Write the motor efficiency map over its envelope, motoring and generating (Fig. 29/77)."""
    w = np.linspace(0.02, 1.0, 80) * motor.max_speed_rad_s
    tmax = motor.max_torque_Nm_at(w)
    tq = np.linspace(-1.0, 1.0, 81)[:, None] * motor.max_torque_Nm
    W = np.broadcast_to(w, tq.shape[:1] + w.shape)
    T = np.broadcast_to(tq, W.shape)
    eff = np.asarray(motor.efficiency(T, W), dtype=float)
    inside = np.abs(T) <= np.broadcast_to(tmax, W.shape) + 1e-9
    eff = np.where(inside & (np.abs(T) > 1e-6), eff, np.nan)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cs = ax.contourf(W * RAD_S_TO_RPM, T, eff * 100, levels=np.linspace(70, 100, 16), cmap="viridis", extend="min")
    fig.colorbar(cs, ax=ax, label="efficiency [%]")
    ax.plot(w * RAD_S_TO_RPM, tmax, "k-", lw=2, label="envelope")
    ax.plot(w * RAD_S_TO_RPM, -motor.max_generating_torque_Nm_at(w), "k--", lw=1.5)
    if points_rpm is not None and points_Nm is not None:
        ax.plot(np.asarray(points_rpm), np.asarray(points_Nm), "r.", ms=3, alpha=0.6, label="operating points")
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N·m]")
    ax.set_title(title or "ETM efficiency map (thesis Fig. 29)")
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def mass_split(budget: dict[str, float], path: str | Path, title: str | None = None) -> Path:
    """Write the powertrain mass split pie (Fig. 84/91/98) from a mass-budget dict."""
    parts = {k: v for k, v in budget.items() if k not in ("total", "chassis") and v > 0}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.pie(list(parts.values()), labels=[f"{k}: {v:.1f} kg" for k, v in parts.items()],
           autopct="%1.0f%%", startangle=90, textprops={"fontsize": 8})
    ax.set_title(title or f"Powertrain mass split (total vehicle {budget.get('total', 0):.0f} kg)")
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(p, dpi=110, bbox_inches="tight")  # pie labels reach past the axes
    plt.close(fig)
    return p


def lap_figures(env: gym.Env, trace: dict, out: str | Path, prefix: str = "lap") -> list[Path]:
    """Write the per-run figures of SPEC §8 for a finished HEVLap-v0 episode; return paths.

    ``trace`` is the per-step trace of :func:`hev_gym.envs.evaluate.run_episode`.
    """
    out = Path(out)
    u = env.unwrapped
    t = trace["t_s"]
    paths = []

    # speed and gear vs time (Fig. 74/85)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, trace["speed_kmh"], "b-", lw=1.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [km/h]", color="b")
    ax2 = ax.twinx()
    ax2.step(t, trace["gear"], "r-", where="post", lw=1)
    ax2.set_ylabel("gear", color="r")
    ax2.set_ylim(0, 7)
    ax.set_title(f"{u.design.name} on {u.track.name}: speed and gear (thesis Fig. 74/85)")
    paths.append(_save(fig, out / f"{prefix}_speed_gear.png"))

    # the driver's pedal over the lap: throttle up, brake down (§4.3)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.fill_between(t, 0.0, trace["throttle_pedal"], step="post", color="tab:green", alpha=0.6,
                    lw=0, label="throttle k")
    ax.fill_between(t, 0.0, -trace["brake_pedal"], step="post", color="tab:red", alpha=0.6,
                    lw=0, label="brake kb")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pedal: k (+), kb (−)")
    ax.legend(loc="upper right", fontsize=8)
    braking = float(np.mean(trace["brake_pedal"] > 0)) * 100.0
    ax.set_title(f"Driver's pedal (11)–(16): braking {braking:.0f} % of the time")
    paths.append(_save(fig, out / f"{prefix}_pedal.png"))

    # acceleration and fuel rate (Fig. 75/86)
    dt = np.diff(t, prepend=t[0])
    fuel_rate = np.diff(trace["fuel_g"], prepend=trace["fuel_g"][0]) / np.where(dt > 0, dt, 1.0)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, trace["accel_m_s2"], "b-", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("acceleration [m/s²]", color="b")
    ax2 = ax.twinx()
    ax2.plot(t, fuel_rate, "r-", lw=1)
    ax2.set_ylabel("fuel rate [g/s]", color="r")
    ax.set_title("Acceleration and instantaneous fuel consumption (thesis Fig. 75/86)")
    paths.append(_save(fig, out / f"{prefix}_accel_fuel.png"))

    # track map coloured by speed with braking points (Fig. 87)
    fig, ax = plt.subplots(figsize=(7, 6))
    left, right = u.track.edges_m(spacing_m=2.0)
    for e in (np.asarray(left), np.asarray(right)):
        ax.plot(e[:, 0], e[:, 1], color="0.6", lw=0.8)
    sc = ax.scatter(trace["x_m"], trace["y_m"], c=trace["speed_kmh"], s=6, cmap="plasma")
    fig.colorbar(sc, ax=ax, label="speed [km/h]", shrink=0.7)
    braking = trace["brake_pedal"] > 0
    ax.scatter(trace["x_m"][braking], trace["y_m"][braking], s=14, facecolors="none", edgecolors="k",
               lw=0.6, label="braking")
    esp = trace["esp_active"] > 0
    ax.scatter(trace["x_m"][esp], trace["y_m"][esp], s=10, marker="x", color="g", lw=0.6, label="ESP")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Track map: speed, braking points and ESP (thesis Fig. 87)")
    paths.append(_save(fig, out / f"{prefix}_track_map.png"))

    on = trace["ice_torque_Nm"] > 0
    paths.append(engine_bsfc_map(u.vehicle.ice, out / f"{prefix}_bsfc_points.png",
                                 trace["ice_rpm"][on], trace["ice_torque_Nm"][on],
                                 title="Engine BSFC map and operating points (thesis Fig. 76/89)"))
    paths.append(motor_efficiency_map(u.vehicle.etm, out / f"{prefix}_etm_points.png",
                                      trace["etm_rpm"], trace["etm_torque_Nm"],
                                      title="ETM efficiency map and operating points (thesis Fig. 77/90)"))

    # energy split (Fig. 88)
    e = u.powertrain.state.energy_J
    parts = {"thermal use": e["fuel"] / 1e6, "net electrical use": max(e["electrochemical"], 0.0) / 1e6,
             "regenerated": e["regen"] / 1e6}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.pie(list(parts.values()), labels=[f"{k}: {v:.2f} MJ" for k, v in parts.items()],
           autopct="%1.0f%%", startangle=90, colors=["tab:red", "tab:blue", "tab:green"])
    ax.set_title("Energy split of the lap (thesis Fig. 88)")
    paths.append(_save(fig, out / f"{prefix}_energy_split.png"))
    paths.append(mass_split(u.vehicle.mass_budget.as_dict(), out / f"{prefix}_mass_split.png",
                            title="Powertrain mass split (thesis Fig. 84)"))
    return paths


def cycle_figures(env: gym.Env, trace: dict, out: str | Path, prefix: str = "cycle") -> list[Path]:
    """Write the per-run figures of a HEVCycle-v0 episode: speed trace, SOC, operating points."""
    out = Path(out)
    u = env.unwrapped
    t = trace["t_s"]
    paths = []
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    if "target_speed_kmh" in trace:
        ax.plot(t, trace["target_speed_kmh"], "k--", lw=1, label="cycle")
    ax.plot(t, trace["speed_kmh"], "b-", lw=1.2, label="vehicle")
    ax.set_ylabel("speed [km/h]")
    ax.legend(loc="upper right", fontsize=8)
    ax2.plot(t, trace["soc"], "g-")
    ax2.set_ylabel("SOC [-]")
    ax2.set_xlabel("time [s]")
    ax.set_title(f"{prefix}: speed and SOC")
    paths.append(_save(fig, out / f"{prefix}_speed_soc.png"))
    on = trace["ice_torque_Nm"] > 0
    paths.append(engine_bsfc_map(u.vehicle.ice, out / f"{prefix}_bsfc_points.png",
                                 trace["ice_rpm"][on], trace["ice_torque_Nm"][on],
                                 title="Engine BSFC map and operating points"))
    paths.append(motor_efficiency_map(u.vehicle.etm, out / f"{prefix}_etm_points.png",
                                      trace["etm_rpm"], trace["etm_torque_Nm"],
                                      title="ETM efficiency map and operating points"))
    return paths
