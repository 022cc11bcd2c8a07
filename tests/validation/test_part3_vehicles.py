"""The Part III vehicles against T15–T24 and Fig. 84/91/98, at the tolerances of docs/validation.md.

The page and its JSON are written by docs/make_validation.py. Here the model values are
recomputed (built vehicles, their TOMLs, the performance tests; the lap rows come from the
stored docs/results/driver.json and are not targets), every target row is compared with
the thesis's value at the page's tolerance, the misses must be exactly the listed ones
(each with a reason on the page), and both files must be what the generator writes now.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _generator():
    spec = importlib.util.spec_from_file_location("make_validation", ROOT / "docs" / "make_validation.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass resolves its module by name
    spec.loader.exec_module(mod)
    return mod


GEN = _generator()


@pytest.fixture(scope="module")
def rows():
    return GEN.rows()


def _within(row) -> bool:
    kind, _, x = row.tolerance.partition(":")
    if kind == "rel":
        return row.model == pytest.approx(row.thesis, rel=float(x), abs=1e-12)
    assert kind == "abs", row
    return row.model == pytest.approx(row.thesis, abs=float(x))


def test_every_thesis_value_has_a_row():
    expected = {(v, k) for v, groups in GEN.THESIS.items() for values in groups.values() for k in values}
    got = {(r.vehicle, r.key) for r in GEN.rows()}
    assert expected <= got
    # T15-T24 and the masses of Fig. 84/91/98 for each of the three vehicles
    for v in GEN.VEHICLES:
        assert set(GEN.THESIS[v]) == {"split", "params", "perf", "lap", "mass"}
        assert set(GEN.THESIS[v]["mass"]) == {"differential", "gearbox", "ice", "fuel", "battery", "etm", "total"}


def test_targets_meet_their_tolerance_except_the_listed_misses(rows):
    targets = [r for r in rows if r.tolerance != "none"]
    assert len(targets) >= 120
    missed = set()
    for r in targets:
        assert r.model is not None, r
        if not _within(r):
            missed.add((r.vehicle, r.key))
    assert missed == set(GEN.MISSES), "a new miss needs a reason in MISSES, a fixed one must leave it"
    assert all(len(reason) > 20 for reason in GEN.MISSES.values())


def test_transcribed_parameters_are_exact(rows):
    # T16/T20/T24: the TOMLs are the thesis's tables
    for r in rows:
        if r.group == "params" and not r.key.startswith("battery.pack"):
            assert r.model == pytest.approx(r.thesis, rel=1e-9), r


def test_closed_form_masses_to_rounding(rows):
    for r in rows:
        if r.group == "mass" and r.key in ("differential", "ice", "fuel", "battery"):
            assert r.model == pytest.approx(r.thesis, rel=1e-3), r


def test_a_wrong_value_fails_its_row():
    r = next(r for r in GEN.rows() if r.key == "etm_torque_Nm" and r.vehicle == "thesis_sport")
    assert _within(r)
    bad = GEN.Row(r.vehicle, r.group, r.key, r.thesis, r.thesis * 1.11, r.tolerance)
    assert not _within(bad) and bad.within is False


def test_page_and_json_are_up_to_date(rows):
    assert (ROOT / "docs" / "validation.md").read_text() == GEN.render(rows), "run: python docs/make_validation.py"
    assert (ROOT / "docs" / "validation.json").read_text() == GEN.as_json(rows)
    data = json.loads((ROOT / "docs" / "validation.json").read_text())
    assert all(d["reason"] for d in data if d["within"] is False)
