"""``hev-gym report DIR``: one self-contained interactive HTML page of the runs in DIR.

What it reads (what the commands write):

* ``*.lap.json`` (``hev-gym lap --plots DIR``) and ``*.cycle.json`` (``hev-gym cycle
  --plots DIR``): one run — its SPEC §6 row, its per-step trace, the track's edges or the
  drive cycle, and the vehicle's engine BSFC and motor efficiency maps;
* ``*.compare.json`` (``hev-gym compare --plots DIR``): every policy's row and trace on one
  track or cycle, with the same track and maps;
* ``history.json`` (``hev-gym optimize --out DIR``): every candidate (its parameters, FO,
  lap time, energy and its lap's path and speed) and the generation summaries.

What it shows: per track or cycle, the speed, SOC and the track map of every policy
overlaid, and the engine and motor operating points on their maps; the comparison table;
for a design run, the convergence of FO and a lap-time vs energy scatter of every candidate
whose hover shows its parameters and whose click draws its lap. plotly.js is inlined, so
the page needs no network when it is viewed.
"""

from __future__ import annotations

import argparse
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hev_gym.core.constants import RAD_S_TO_RPM

RUN_SUFFIXES = (".lap.json", ".cycle.json", ".compare.json")
"""The file endings of the run records that :func:`build_report` reads (and history.json)."""
REPORT_NAME = "report.html"
TRACE_SERIES = ("t_s", "distance_m", "speed_kmh", "soc", "gear", "fuel_g", "x_m", "y_m",
                "ice_torque_Nm", "ice_rpm", "etm_torque_Nm", "etm_rpm", "split", "target_speed_kmh")
"""The trace arrays a run record keeps (those the run has)."""
CANDIDATE_LAP_STEP_S = 1.0
"""Sampling of a design candidate's lap path kept in history.json [s]."""


# --------------------------------------------------------------------------- the records


def _finite(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(float(v)) else None for v in np.asarray(values, dtype=float).ravel()]


def _trace_record(trace: dict[str, np.ndarray]) -> dict[str, list]:
    return {k: _finite(trace[k]) for k in TRACE_SERIES if k in trace}


def vehicle_maps(vehicle: Any) -> dict[str, Any]:
    """Return the engine BSFC map (with its full-load curve) and the motor efficiency map
    (with its motoring and generating envelopes) as JSON-ready grids."""
    m = vehicle.ice.maps
    rpm = np.asarray(m.speed_rad_s) * RAD_S_TO_RPM
    tq = np.asarray(m.torque_Nm)
    bsfc = np.where(np.isfinite(m.bsfc_g_kWh) & (tq > 0), m.bsfc_g_kWh, np.nan)
    # on a regular torque grid, for a contour plot: BSFC at the throttle giving each torque
    t_grid = np.linspace(0.0, float(np.nanmax(tq[-1])), 40)
    grid = np.full((len(t_grid), len(rpm)), np.nan)
    for j in range(len(rpm)):
        col_t, col_b = tq[:, j], bsfc[:, j]
        ok = np.isfinite(col_b) & np.isfinite(col_t)
        if ok.sum() >= 2:
            order = np.argsort(col_t[ok])
            xs, ys = col_t[ok][order], col_b[ok][order]
            inside = (t_grid >= xs[0]) & (t_grid <= xs[-1])
            grid[inside, j] = np.interp(t_grid[inside], xs, ys)
    lo = float(np.nanmin(grid)) if np.isfinite(grid).any() else 200.0
    grid = np.where(grid > 2.2 * lo, np.nan, grid)
    motor = vehicle.etm
    w = np.linspace(0.02, 1.0, 60) * motor.max_speed_rad_s
    tmax = motor.max_torque_Nm_at(w)
    tgen = motor.max_generating_torque_Nm_at(w)
    mt = np.linspace(-1.0, 1.0, 61)[:, None] * motor.max_torque_Nm
    W = np.broadcast_to(w, mt.shape[:1] + w.shape)
    T = np.broadcast_to(mt, W.shape)
    eff = np.asarray(motor.efficiency(T, W), dtype=float) * 100.0
    inside = (T <= np.broadcast_to(tmax, W.shape) + 1e-9) & (T >= -np.broadcast_to(tgen, W.shape) - 1e-9)
    eff = np.where(inside & (np.abs(T) > 1e-6), eff, np.nan)
    return {
        "engine": {"rpm": _finite(rpm), "torque_Nm": _finite(t_grid),
                   "bsfc_g_kWh": [_finite(r) for r in grid], "full_load_Nm": _finite(tq[-1])},
        "motor": {"rpm": _finite(w * RAD_S_TO_RPM), "torque_Nm": _finite(mt[:, 0]),
                  "efficiency_pct": [_finite(r) for r in eff],
                  "max_Nm": _finite(tmax), "min_Nm": _finite(-np.asarray(tgen))},
    }


def _where(env: Any) -> dict[str, Any]:
    u = env.unwrapped
    track = getattr(u, "track", None)
    if track is not None:
        left, right = track.edges_m(spacing_m=4.0)
        return {"track": {"name": track.name, "length_m": float(track.length_m),
                          "left": [_finite(p) for p in left], "right": [_finite(p) for p in right]}}
    cycle = u.cycle
    return {"cycle": {"name": cycle.name, "time_s": _finite(cycle.time_s),
                      "speed_kmh": _finite(3.6 * np.asarray(cycle.speed_m_s, dtype=float))}}


def _slug(text: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in str(text))
    return keep.strip("._") or "run"


def write_run_record(env: Any, row: dict[str, Any], trace: dict[str, np.ndarray], out: str | Path,
                     prefix: str) -> Path:
    """Write one lap or cycle run (row, trace, track or cycle, maps) as
    ``{prefix}_{policy}.lap.json`` / ``.cycle.json`` in ``out``; return the path."""
    kind = "lap" if env.unwrapped.env_id == "HEVLap-v0" else "cycle"
    record = {"kind": kind, "vehicle": env.unwrapped.design.name, "row": row,
              "trace": _trace_record(trace), **_where(env), "maps": vehicle_maps(env.unwrapped.vehicle)}
    policy = Path(row["policy"]).stem if str(row["policy"]).endswith(".zip") else str(row["policy"])
    return _write(Path(out) / f"{_slug(prefix)}_{_slug(policy)}.{kind}.json", record)


def write_compare_record(env: Any, rows: list[dict[str, Any]], traces: dict[str, dict[str, np.ndarray]],
                         out: str | Path, prefix: str) -> Path:
    """Write a comparison (every row, every policy's trace, track or cycle, maps) as
    ``{prefix}.compare.json`` in ``out``; return the path."""
    record = {"kind": "compare", "vehicle": env.unwrapped.design.name, "rows": rows,
              "traces": {name: _trace_record(tr) for name, tr in traces.items()},
              **_where(env), "maps": vehicle_maps(env.unwrapped.vehicle)}
    return _write(Path(out) / f"{_slug(prefix)}.compare.json", record)


def candidate_lap(trace: dict[str, np.ndarray], decision_dt_s: float) -> dict[str, list]:
    """Return a design candidate's lap as kept in history.json: time, distance, position and
    speed every :data:`CANDIDATE_LAP_STEP_S`."""
    step = max(1, int(round(CANDIDATE_LAP_STEP_S / decision_dt_s)))
    idx = np.r_[np.arange(0, len(trace["t_s"]), step), len(trace["t_s"]) - 1]
    idx = np.unique(idx)
    return {k: [round(v, 2) if v is not None else None for v in _finite(np.asarray(trace[k])[idx])]
            for k in ("t_s", "distance_m", "x_m", "y_m", "speed_kmh")}


def _write(path: Path, record: dict[str, Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, allow_nan=False, separators=(",", ":")), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- the page


def _load(directory: Path) -> dict[str, list]:
    found: dict[str, list] = {"lap": [], "cycle": [], "compare": [], "design": []}
    for path in sorted(directory.iterdir()):
        name = path.name
        try:
            if name.endswith(RUN_SUFFIXES):
                rec = json.loads(path.read_text(encoding="utf-8"))
                rec["file"] = name
                found[rec["kind"]].append(rec)
            elif name == "history.json":
                rec = json.loads(path.read_text(encoding="utf-8"))
                rec["file"] = name
                if "candidates" in rec and "generations" in rec:
                    found["design"].append(rec)
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise ValueError(f"{path} is not a run record of hev-gym ({type(e).__name__}: {e})") from None
    return found


def _groups(found: dict[str, list]) -> list[dict[str, Any]]:
    """Group the runs by where they ran (a track or a cycle): one section each, every
    policy overlaid."""
    groups: dict[tuple[str, str], dict[str, Any]] = {}

    def group(rec: dict[str, Any]) -> dict[str, Any]:
        where = "track" if "track" in rec else "cycle"
        key = (where, rec[where]["name"], rec.get("vehicle", ""))
        g = groups.setdefault(key, {"where": where, "place": rec[where], "vehicle": rec.get("vehicle", ""),
                                    "maps": rec["maps"], "runs": [], "rows": [], "files": []})
        g["files"].append(rec["file"])
        return g

    for rec in found["lap"] + found["cycle"]:
        g = group(rec)
        g["runs"].append((str(rec["row"]["policy"]), rec["trace"]))
        g["rows"].append(rec["row"])
    for rec in found["compare"]:
        g = group(rec)
        for row in rec["rows"]:
            name = str(row["policy"])
            if name in rec["traces"]:
                label = name if not any(n == name for n, _ in g["runs"]) else f"{name} ({rec['file']})"
                g["runs"].append((label, rec["traces"][name]))
            g["rows"].append(row)
    return list(groups.values())


PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf")


def _figure_html(fig: Any, div_id: str) -> str:
    fig.update_layout(legend={"orientation": "h", "yanchor": "top", "y": -0.16, "x": 0.0})
    return fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id,
                       config={"displaylogo": False, "responsive": True})


def _group_html(g: dict[str, Any], k: int) -> str:
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    lap = g["where"] == "track"
    x_key, x_label = ("distance_m", "distance [m]") if lap else ("t_s", "time [s]")
    parts = []
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.07,
                        subplot_titles=("speed [km/h]", "SOC [-]"))
    if not lap:
        c = g["place"]
        fig.add_trace(go.Scatter(x=c["time_s"], y=c["speed_kmh"], name="cycle", mode="lines",
                                 line={"color": "black", "dash": "dash", "width": 1}), row=1, col=1)
    for i, (name, tr) in enumerate(g["runs"]):
        colour = PALETTE[i % len(PALETTE)]
        fig.add_trace(go.Scatter(x=tr[x_key], y=tr["speed_kmh"], name=name, mode="lines", legendgroup=name,
                                 line={"color": colour, "width": 1.4}), row=1, col=1)
        fig.add_trace(go.Scatter(x=tr[x_key], y=tr["soc"], name=name, mode="lines", legendgroup=name,
                                 showlegend=False, line={"color": colour, "width": 1.4}), row=2, col=1)
    fig.update_xaxes(title_text=x_label, row=2, col=1)
    fig.update_layout(height=520, margin={"t": 40, "l": 60, "r": 20, "b": 50}, template="plotly_white")
    parts.append(_figure_html(fig, f"traces-{k}"))
    if lap:
        t = g["place"]
        fig = go.Figure()
        for edge in (t["left"], t["right"]):
            e = np.asarray([p if p[0] is not None else (np.nan, np.nan) for p in edge], dtype=float)
            fig.add_trace(go.Scatter(x=e[:, 0], y=e[:, 1], mode="lines", line={"color": "#999", "width": 1},
                                     showlegend=False, hoverinfo="skip"))
        for i, (name, tr) in enumerate(g["runs"]):
            fig.add_trace(go.Scatter(
                x=tr["x_m"], y=tr["y_m"], name=name, mode="markers", legendgroup=name,
                marker={"size": 4, "color": tr["speed_kmh"], "colorscale": "Plasma",
                        "showscale": i == 0, "colorbar": {"title": "km/h"}, "line": {"width": 0}},
                customdata=np.c_[tr["t_s"], tr["speed_kmh"]],
                hovertemplate=name + "<br>t %{customdata[0]:.1f} s<br>%{customdata[1]:.1f} km/h<extra></extra>"))
        fig.update_yaxes(scaleanchor="x", scaleratio=1)
        fig.update_layout(height=520, title=f"track {t['name']}: every policy's path coloured by speed",
                          template="plotly_white", margin={"t": 50, "l": 60, "r": 20, "b": 40})
        parts.append(_figure_html(fig, f"map-{k}"))
    maps = g["maps"]
    e = maps["engine"]
    fig = go.Figure(go.Contour(x=e["rpm"], y=e["torque_Nm"], z=e["bsfc_g_kWh"], colorscale="Viridis_r",
                               colorbar={"title": "g/kWh"}, contours={"coloring": "heatmap"},
                               name="BSFC", hovertemplate="%{x:.0f} rpm %{y:.0f} N·m: %{z:.0f} g/kWh<extra></extra>"))
    fig.add_trace(go.Scatter(x=e["rpm"], y=e["full_load_Nm"], mode="lines", name="full load",
                             line={"color": "black", "width": 2}))
    for i, (name, tr) in enumerate(g["runs"]):
        on = [j for j, v in enumerate(tr["ice_torque_Nm"]) if v is not None and v > 0]
        fig.add_trace(go.Scatter(x=[tr["ice_rpm"][j] for j in on], y=[tr["ice_torque_Nm"][j] for j in on],
                                 mode="markers", name=name, marker={"size": 4, "color": PALETTE[i % len(PALETTE)],
                                                                    "opacity": 0.6}))
    fig.update_layout(height=460, title="engine operating points on the BSFC map",
                      xaxis_title="engine speed [rpm]", yaxis_title="engine torque [N·m]", template="plotly_white")
    parts.append(_figure_html(fig, f"engine-{k}"))
    m = maps["motor"]
    fig = go.Figure(go.Contour(x=m["rpm"], y=m["torque_Nm"], z=m["efficiency_pct"], colorscale="Viridis",
                               zmin=70, zmax=100, colorbar={"title": "%"}, contours={"coloring": "heatmap"},
                               name="efficiency", hovertemplate="%{x:.0f} rpm %{y:.0f} N·m: %{z:.1f} %<extra></extra>"))
    for key in ("max_Nm", "min_Nm"):
        fig.add_trace(go.Scatter(x=m["rpm"], y=m[key], mode="lines", showlegend=key == "max_Nm",
                                 name="envelope", line={"color": "black", "width": 2}))
    for i, (name, tr) in enumerate(g["runs"]):
        fig.add_trace(go.Scatter(x=tr["etm_rpm"], y=tr["etm_torque_Nm"], mode="markers", name=name,
                                 marker={"size": 4, "color": PALETTE[i % len(PALETTE)], "opacity": 0.6}))
    fig.update_layout(height=460, title="motor operating points on the efficiency map",
                      xaxis_title="motor speed [rpm]", yaxis_title="motor torque [N·m]", template="plotly_white")
    parts.append(_figure_html(fig, f"motor-{k}"))
    title = f"{'track' if lap else 'cycle'} {html.escape(str(g['place']['name']))} — {html.escape(g['vehicle'])}"
    files = ", ".join(html.escape(f) for f in dict.fromkeys(g["files"]))
    return (f'<section class="run" id="group-{k}"><h2>{title}</h2><p class="files">from {files}</p>'
            + _table_html(g["rows"]) + "".join(parts) + "</section>")


TABLE_COLUMNS = (
    ("policy", "policy", "{}"), ("return", "return", "{:.2f}"), ("completed", "done", "{}"),
    ("failure", "failure", "{}"), ("lap_time_s", "lap s", "{:.2f}"), ("fuel_g", "fuel g", "{:.1f}"),
    ("fuel_L_per_100km", "L/100km", "{:.3f}"), ("soc_start", "SOC0", "{:.3f}"), ("soc_end", "SOC1", "{:.4f}"),
    ("soc_corrected_fuel_L_per_100km", "corr L/100km", "{:.3f}"), ("gap_to_dp_pct", "gap to DP %", "{:+.2f}"),
    ("energy_MJ", "E MJ", "{:.3f}"), ("FO", "FO", "{:.2f}"), ("speed_rmse_kmh", "RMSE km/h", "{:.2f}"),
)


def _table_html(rows: list[dict[str, Any]]) -> str:
    cols = [c for c in TABLE_COLUMNS if any(c[0] in r for r in rows)]
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in cols)
    body = []
    for r in rows:
        cells = []
        for key, _, fmt in cols:
            v = r.get(key)
            try:
                text = "-" if v is None else fmt.format(v)
            except (ValueError, TypeError):
                text = str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f'<table class="results"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


def _design_html(rec: dict[str, Any], k: int) -> str:
    import plotly.graph_objects as go

    gens = rec["generations"]
    cands = rec["candidates"]
    fig = go.Figure()
    g = [s["generation"] for s in gens]
    fig.add_trace(go.Scatter(x=g, y=[s["best_FO"] for s in gens], mode="lines+markers", name="best of generation"))
    fig.add_trace(go.Scatter(x=g, y=[s["median_FO"] for s in gens], mode="lines+markers", name="median of generation",
                             line={"dash": "dash"}))
    fig.add_trace(go.Scatter(x=g, y=[s["best_so_far_FO"] for s in gens], mode="lines", name="best so far",
                             line={"shape": "hv", "color": "black"}))
    if cands:
        fig.add_hline(y=cands[0]["FO"], line_dash="dot", line_color="gray", annotation_text="base vehicle")
    fig.update_layout(height=420, title="CMA-ES convergence", xaxis_title="generation", yaxis_title="FO (120) [s]",
                      template="plotly_white")
    parts = [_figure_html(fig, f"convergence-{k}")]
    done = [c for c in cands if c.get("lap_time_s") is not None and c.get("energy_MJ") is not None]
    names = list(cands[0]["params"]) if cands else []
    hover = []
    for c in done:
        lines = [f"generation {c['generation']}, candidate {c['index']}", f"FO {c['FO']:.3f}"]
        lines += [f"{n} = {c['params'][n]:.4g}" for n in names]
        hover.append("<br>".join(lines))
    fig = go.Figure(go.Scatter(
        x=[c["energy_MJ"] for c in done], y=[c["lap_time_s"] for c in done], mode="markers",
        marker={"size": 9, "color": [c["generation"] for c in done], "colorscale": "Viridis", "showscale": True,
                "colorbar": {"title": "generation"}, "line": {"width": 0.5, "color": "white"}},
        text=hover, hovertemplate="%{text}<extra></extra>", customdata=[cands.index(c) for c in done],
        name="candidates"))
    fig.update_layout(height=460, title="every completed candidate: lap time vs energy (click one to see its lap)",
                      xaxis_title="energy Et + Ee [MJ]", yaxis_title="lap time [s]", template="plotly_white")
    parts.append(_figure_html(fig, f"candidates-{k}"))
    laps = [c.get("lap") for c in cands]
    fig = go.Figure()
    fig.update_layout(height=460, title="the clicked candidate's lap (path coloured by speed)",
                      template="plotly_white", xaxis_title="x [m]", yaxis_title="y [m]")
    fig.update_yaxes(scaleanchor="x", scaleratio=1)
    first = next((i for i, lp in enumerate(laps) if lp), None)
    if first is not None:
        lp = laps[first]
        fig.add_trace(go.Scatter(x=lp["x_m"], y=lp["y_m"], mode="markers",
                                 marker={"color": lp["speed_kmh"], "colorscale": "Plasma", "size": 5,
                                         "showscale": True, "colorbar": {"title": "km/h"}},
                                 name=f"generation {cands[first]['generation']}, candidate {cands[first]['index']}"))
    parts.append(_figure_html(fig, f"candidate-lap-{k}"))
    labels = [f"generation {c['generation']}, candidate {c['index']}: FO {c['FO']:.3f}" for c in cands]
    script = (
        "<script>(function(){"
        f"var laps={json.dumps(laps, allow_nan=False)};var labels={json.dumps(labels)};"
        f"var plot=document.getElementById('candidates-{k}');"
        "plot.on('plotly_click',function(ev){var i=ev.points[0].customdata;var lp=laps[i];"
        f"var out=document.getElementById('candidate-lap-{k}');"
        f"document.getElementById('candidate-label-{k}').textContent=labels[i]+(lp?'':' (no lap recorded)');"
        "if(!lp){return;}"
        "Plotly.react(out,[{x:lp.x_m,y:lp.y_m,mode:'markers',type:'scatter',name:labels[i],"
        "marker:{color:lp.speed_kmh,colorscale:'Plasma',size:5,showscale:true,colorbar:{title:'km/h'}}}],"
        "out.layout);});})();</script>"
    )
    best = min(cands, key=lambda c: c["FO"]) if cands else None
    summary = (f"<p>{len(cands)} candidates in {len(gens)} generations; stop: "
               f"{html.escape(str(rec.get('stop_reason')))}; best FO {best['FO']:.4f} "
               f"(generation {best['generation']}).</p>") if best else ""
    return (f'<section class="design" id="design-{k}"><h2>design run ({html.escape(rec["file"])})</h2>{summary}'
            + "".join(parts)
            + f'<p id="candidate-label-{k}" class="files">click a candidate above</p>' + script + "</section>")


CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:24px auto;max-width:1100px;color:#222}
h1{font-size:1.6em}h2{border-bottom:1px solid #ddd;padding-bottom:4px;margin-top:2em}
table.results{border-collapse:collapse;font-size:13px;margin:8px 0 16px}
table.results th,table.results td{border:1px solid #ddd;padding:3px 8px;text-align:right}
table.results th{background:#f4f4f4}.files{color:#777;font-size:12px}
"""
ERROR_HOOK = (
    "<script>window.__reportErrors=[];"
    "window.addEventListener('error',function(e){window.__reportErrors.push(String(e.message));"
    "var p=document.getElementById('report-errors');if(p){p.textContent=window.__reportErrors.join('\\n');}});"
    "</script>"
)
"""Records uncaught errors in ``#report-errors`` (the browser test reads it from the DOM)."""


def build_report(directory: str | Path, out: str | Path | None = None, title: str | None = None) -> Path:
    """Write the interactive report of the run records in ``directory``; return its path.

    Args:
        directory: where ``lap``/``cycle``/``compare --plots`` and ``optimize --out`` wrote.
        out: the HTML file (default ``directory/report.html``).
        title: the page title.

    Raises:
        ValueError: ``directory`` holds no run record, or a record that cannot be read.
    """
    from plotly.offline import get_plotlyjs

    directory = Path(directory)
    if not directory.is_dir():
        raise ValueError(f"report: {directory} is not a directory")
    found = _load(directory)
    groups = _groups(found)
    if not groups and not found["design"]:
        raise ValueError(
            f"report: {directory} holds no run records (*.lap.json, *.cycle.json, *.compare.json from "
            "--plots, or history.json from optimize)"
        )
    sections = [_design_html(rec, k) for k, rec in enumerate(found["design"])]
    sections += [_group_html(g, k) for k, g in enumerate(groups)]
    title = title or f"hev-gym report: {directory.resolve().name}"
    page = (
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{html.escape(title)}</title><style>{CSS}</style>{ERROR_HOOK}"
        f"<script type=\"text/javascript\">{get_plotlyjs()}</script></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        "<p>Every policy's run overlaid per track or cycle; hover for values, drag to zoom, "
        "click the legend to hide a policy.</p>"
        + "".join(sections)
        + '<pre id="report-errors"></pre></body></html>'
    )
    path = Path(out) if out is not None else directory / REPORT_NAME
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``report`` sub-command to ``subparsers`` and return its parser."""
    p = subparsers.add_parser("report", help="write one interactive HTML page of the runs in DIR")
    p.add_argument("directory", metavar="DIR",
                   help="where lap/cycle/compare --plots or optimize --out wrote their records")
    p.add_argument("--out", default=None, metavar="FILE.html", help="the page (default DIR/report.html)")
    p.set_defaults(func=cmd_report)
    return p


def cmd_report(args: argparse.Namespace) -> int:
    """Run ``hev-gym report``; print the page's path; return the exit code."""
    path = build_report(args.directory, args.out)
    print(f"wrote {path}")
    return 0
