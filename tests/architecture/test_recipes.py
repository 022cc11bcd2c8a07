"""The recipes of docs/architecture.md, followed on a copy of the package.

"Add a component parameter": one file (the component's design dataclass: the field, its
docstring, its range check) and the regenerated docs; the dotted name, TOML, overrides,
the error naming a bad value and the docs table come from the dataclass. (The recipes
"add an observation" and "add a baseline policy" are followed in tests/envs and
tests/agents.)
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

FIELD = '''    wing_endplate_factor: float = 1.0
    """kep [-]: recipe example, a factor on the add-on wing's lift."""
'''
CHECK = '''        require_range("aero.wing_endplate_factor", self.wing_endplate_factor, 0.5, 2.0)
'''

PROBE = r'''
import json, sys, tomllib
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, sys.argv[1] + "/docs")
from hev_gym.components.vehicle import VehicleDesign, design_from_toml, load_vehicle
import make_component_docs as gen
out = {"in_names": "aero.wing_endplate_factor" in VehicleDesign.parameter_names(),
       "override": load_vehicle("thesis_neutral", **{"aero.wing_endplate_factor": 1.2}).aero.wing_endplate_factor}
path = sys.argv[2]
out["toml"] = design_from_toml(path).aero.wing_endplate_factor
try:
    load_vehicle("thesis_neutral", **{"aero.wing_endplate_factor": 7.0})
except ValueError as e:
    out["error"] = str(e)
out["row"] = [r for r in gen.design_table(("hev_gym.components.aero:AeroDesign", "aero", "TOML table `[aero]`"))
              if "wing_endplate_factor" in r]
print(json.dumps(out))
'''


def test_adding_a_component_parameter_touches_one_file(tmp_path):
    copy = tmp_path / "repo"
    shutil.copytree(REPO / "hev_gym", copy / "hev_gym", ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "docs").mkdir()
    shutil.copy(REPO / "docs" / "make_component_docs.py", copy / "docs")
    aero = copy / "hev_gym" / "components" / "aero.py"
    src = aero.read_text()
    anchor = "    def __post_init__(self) -> None:\n"
    assert src.count(anchor) == 1
    head, tail = src.split(anchor)
    aero.write_text(head + FIELD + "\n" + anchor + CHECK + tail)  # the recipe: one file
    toml = tmp_path / "car.toml"
    toml.write_text((REPO / "hev_gym" / "vehicles" / "thesis_neutral.toml").read_text()
                    .replace("[aero]", "[aero]\nwing_endplate_factor = 1.1", 1))
    assert "wing_endplate_factor = 1.1" in toml.read_text()
    run = subprocess.run([sys.executable, "-c", PROBE, str(copy), str(toml)], capture_output=True,
                         text=True, cwd=tmp_path, timeout=300)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["in_names"] and out["override"] == 1.2 and out["toml"] == 1.1  # exact: values stored as written
    assert "aero.wing_endplate_factor" in out["error"] and "7" in out["error"]
    assert len(out["row"]) == 1 and "[0.5, 2]" in out["row"][0].replace("2.0", "2") and "recipe example" in out["row"][0]
