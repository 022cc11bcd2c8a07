"""A directory of real run records (two laps, a comparison, a small design run) and the
report built from it, shared by the report's tests."""

from __future__ import annotations

import pytest

from hev_gym.apps.cli import main

LAP_POLICIES = ("aecms", "const:1")
COMPARE_POLICIES = ("rule", "const:0")


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """Return the directory where lap, compare and optimize wrote (report.html included)."""
    out = tmp_path_factory.mktemp("runs")
    for policy in LAP_POLICIES:
        assert main(["lap", "--chassis", "point", "--policy", policy, "--plots", str(out)]) == 0
    assert main(["compare", "--track", "reference", "--chassis", "point", "--objective", "thesis",
                 "--policies", ",".join(COMPARE_POLICIES), "--plots", str(out), "--no-progress"]) == 0
    assert main(["optimize", "--alpha", "1", "--generations", "1", "--popsize", "2", "--workers", "1",
                 "--out", str(out), "--quiet"]) == 0
    return out
