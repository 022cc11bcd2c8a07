"""``hev-gym report DIR``: one self-contained page of the lap, compare and optimize outputs."""

from __future__ import annotations

import json
import re

import pytest
from conftest import COMPARE_POLICIES, LAP_POLICIES

from hev_gym.analysis.report import build_report
from hev_gym.apps.cli import main


def test_the_commands_write_their_records_and_the_report_beside_their_figures(runs):
    names = {p.name for p in runs.iterdir()}
    for policy in ("aecms", "const_1"):
        assert f"thesis_neutral_reference_{policy}.lap.json" in names
    assert "reference.compare.json" in names and "history.json" in names and "report.html" in names
    assert any(n.endswith("_speed_gear.png") for n in names)  # beside the PNGs
    lap = json.loads((runs / "thesis_neutral_reference_aecms.lap.json").read_text())
    assert lap["kind"] == "lap" and lap["row"]["policy"] == "aecms"
    n = len(lap["trace"]["t_s"])
    assert n > 100 and all(len(lap["trace"][k]) == n for k in ("speed_kmh", "soc", "x_m", "ice_rpm", "etm_torque_Nm"))
    assert len(lap["maps"]["engine"]["bsfc_g_kWh"]) == len(lap["maps"]["engine"]["torque_Nm"])
    history = json.loads((runs / "history.json").read_text())
    done = [c for c in history["candidates"] if c["completed"]]
    assert done and all(len(c["lap"]["x_m"]) == len(c["lap"]["speed_kmh"]) > 20 for c in done)


def _plot_data(page: str, div_id: str) -> str:
    """Return the Plotly.newPlot call of one figure's div."""
    m = re.search(r'Plotly\.newPlot\(\s*"' + re.escape(div_id) + r'",(.*?)\)\s*};?', page, re.S)
    assert m, f"no plot for #{div_id}"
    return m.group(1)


def test_the_page_has_a_plot_per_figure_and_every_policys_data(runs):
    page = (runs / "report.html").read_text()
    for div in ("convergence-0", "candidates-0", "candidate-lap-0"):
        assert f'id="{div}"' in page
    # one section per track and vehicle: the base vehicle's has every policy on each plot
    # (the design run's best vehicle has its own)
    sections = re.findall(r'<section class="run" id="group-(\d+)"><h2>track reference — ([\w]+)</h2>', page)
    assert sorted(v for _, v in sections) == ["thesis_neutral", "thesis_neutral_optimized"]
    k = next(k for k, v in sections if v == "thesis_neutral")
    for div in (f"traces-{k}", f"map-{k}", f"engine-{k}", f"motor-{k}"):
        data = _plot_data(page, div)
        for policy in LAP_POLICIES + COMPARE_POLICIES:
            assert f'"name":"{policy}"' in data, (div, policy)
    # the compare table has every compared policy's row
    section = page.split(f'<section class="run" id="group-{k}">', 1)[1]
    table = section.split('<table class="results">', 1)[1].split("</table>", 1)[0]
    for policy in LAP_POLICIES + COMPARE_POLICIES:
        assert f"<td>{policy}</td>" in table
    # the design scatter: a hover text with the parameters for every completed candidate
    history = json.loads((runs / "history.json").read_text())
    scatter = _plot_data(page, "candidates-0")
    for c in history["candidates"]:
        if c["completed"]:
            assert f"generation {c['generation']}, candidate {c['index']}" in scatter
    assert "etm.wire_section_mm2 =" in scatter
    assert "plotly_click" in page


def test_the_page_needs_no_network(runs):
    page = (runs / "report.html").read_text()
    assert "plotly.js v" in page or "plotly.js" in page  # the library itself, inlined
    assert not re.search(r'<script[^>]+src=', page)
    assert not re.search(r'<link[^>]+href="https?:', page)
    assert len(page) > 3_000_000  # plotly.js is ~3.5 MB


def test_report_cli_writes_elsewhere_and_errors_on_an_empty_directory(runs, tmp_path, capsys):
    out = tmp_path / "page.html"
    assert main(["report", str(runs), "--out", str(out)]) == 0
    assert out.exists() and "wrote" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert "holds no run records" in err and len(err.strip().splitlines()) == 1
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "is not a directory" in capsys.readouterr().err


def test_a_broken_record_is_named_in_the_error(tmp_path):
    (tmp_path / "x.lap.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"x\.lap\.json is not a run record"):
        build_report(tmp_path)


def test_cycle_runs_and_a_cycle_comparison_share_a_section_with_the_cycle_trace(tmp_path):
    import numpy as np

    t = np.arange(0.0, 61.0)
    v = np.interp(t, [0, 10, 40, 60], [0, 50, 50, 0])
    csv = tmp_path / "short.csv"
    csv.write_text("time_s,speed_kmh\n" + "\n".join(f"{a:g},{b:g}" for a, b in zip(t, v, strict=True)))
    out = tmp_path / "runs"
    assert main(["cycle", "--cycle", str(csv), "--policy", "rule", "--plots", str(out)]) == 0
    assert main(["compare", "--cycle", str(csv), "--policies", "aecms,ecms", "--ecms-s", "2.5",
                 "--plots", str(out), "--no-progress"]) == 0
    assert (out / "short.compare.json").exists()
    assert any(p.name.endswith(".cycle.json") for p in out.iterdir())
    page = (out / "report.html").read_text()
    assert page.count('<section class="run"') == 1  # one cycle, one vehicle
    data = _plot_data(page, "traces-0")
    for name in ("cycle", "rule", "aecms", "ecms"):
        assert f'"name":"{name}"' in data
    assert "RMSE km/h" in page
