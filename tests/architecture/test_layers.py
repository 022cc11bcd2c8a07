"""The layers of docs/architecture.md: imports only go downward, the lower layers load
nothing heavy, the package root shows the layers, and nothing installs as a generic
top-level package."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.architecture.layering import LAYERS, check_module, check_tree, layer_of, package_sources

REPO = Path(__file__).resolve().parents[2]


def test_imports_only_go_downward():
    bad = check_tree(REPO)
    assert not bad, "\n".join(map(str, bad))


def test_every_module_is_in_a_layer():
    outside = [m for m in package_sources(REPO) if m != "hev_gym" and layer_of(m) is None]
    assert not outside


def test_the_checker_flags_an_upward_import_even_inside_a_function():
    src = textwrap.dedent("""
        from typing import TYPE_CHECKING
        from hev_gym.kernels import powertrain
        if TYPE_CHECKING:
            from hev_gym.envs.lap import HEVLapEnv

        def plot():
            from hev_gym.analysis import plots
            return plots
    """)
    bad = check_module(src, "hev_gym.components.fake")
    assert [(v.line, v.imported) for v in bad] == [(8, "hev_gym.analysis")]
    assert "components may not import the higher layer analysis" in str(bad[0])


def test_the_checker_flags_a_heavy_import_at_module_level_only():
    src = "import scipy.interpolate\n\ndef f():\n    import mujoco\n"
    bad = check_module(src, "hev_gym.components.fake")
    assert [(v.line, v.imported) for v in bad] == [(1, "scipy.interpolate")]
    assert check_module(src, "hev_gym.sim.fake") == []


def test_relative_imports_are_resolved():
    bad = check_module("from ..envs import lap\n", "hev_gym.sim.fake")
    assert [v.imported for v in bad] == ["hev_gym.envs"]  # one violation per line and rule


def test_the_package_root_holds_the_layer_folders_only():
    root = REPO / "hev_gym"
    layer_dirs = {p.split(".")[1] for _, pkgs in LAYERS for p in pkgs
                  if p.count(".") == 1 and (root / p.split(".")[1]).is_dir()}
    entries = {p.name for p in root.iterdir() if p.name != "__pycache__"}
    assert entries == layer_dirs | {"__init__.py", "py.typed", "vehicles"}


def _loaded(code: str, cwd: Path) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


_LOADED = "import json, sys; print(json.dumps(sorted(m for m in sys.modules)))"


@pytest.mark.parametrize("module", [
    "hev_gym", "hev_gym.components.battery", "hev_gym.components.ice", "hev_gym.components.etm",
    "hev_gym.components.vehicle", "hev_gym.kernels.cycle",
])
def test_importing_a_lower_layer_loads_no_gymnasium_mujoco_or_scipy(module, tmp_path):
    loaded = set(_loaded(f"import {module}; {_LOADED}", tmp_path))
    assert not {m for m in loaded if m.split(".")[0] in ("gymnasium", "mujoco", "matplotlib", "torch")}
    # numba's own import checks the version of scipy's bare package (scipy/__init__ and its
    # version metadata); no scipy subpackage is loaded beyond what `import numba` loads
    numba_only = set(_loaded(f"import numba; {_LOADED}", tmp_path))
    assert {m for m in loaded if m.startswith("scipy")} <= numba_only


def test_gym_make_works_whichever_is_imported_first(tmp_path):
    for code in ("import hev_gym, gymnasium as gym", "import gymnasium as gym, hev_gym",
                 "import hev_gym.components.battery, gymnasium as gym; import hev_gym"):
        ids = _loaded(f"{code}; import json; print(json.dumps(sorted(k for k in gym.registry if k.startswith('HEV'))))",
                      tmp_path)
        assert ids == ["HEVCycle-v0", "HEVLap-v0"], code


def test_no_generic_top_level_agents_or_tracks_package(tmp_path):
    # outside the repository, only the hev_gym namespace is importable
    found = _loaded(
        "import importlib.util, json; print(json.dumps([n for n in ('agents', 'tracks', "
        "'hev_gym.agents', 'hev_gym.tracks') if importlib.util.find_spec(n) is not None]))",
        tmp_path)
    assert found == ["hev_gym.agents", "hev_gym.tracks"]
