"""The kernels' on-disk cache is stamped with a hash of every kernel source (kernels/jit.py):
numba alone checks only the defining file, so an edited callee in another file would leave
a stale compiled caller."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from hev_gym.kernels import jit
from hev_gym.kernels import lap as kernel_lap

PACKAGE = Path(jit.__file__).resolve().parent.parent


def test_every_module_that_defines_a_kernel_is_in_the_stamp():
    defining = set()
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text()
        if re.search(r"^@(parallel_)?jit\b", text, flags=re.M):
            defining.add(path.relative_to(PACKAGE).as_posix())
    assert defining, "no kernels found"
    assert defining <= set(jit.KERNEL_SOURCES), sorted(defining - set(jit.KERNEL_SOURCES))


def test_editing_any_kernel_source_changes_the_stamp(tmp_path):
    root = tmp_path / "hev_gym"
    for name in jit.KERNEL_SOURCES:
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / name, root / name)
    base = jit.kernel_sources_hash(root)
    assert base == jit.kernel_sources_hash(PACKAGE)
    target = root / "kernels" / "driver.py"
    target.write_text(target.read_text() + "\n# an edit\n")
    assert jit.kernel_sources_hash(root) != base


def test_a_kernel_cache_uses_the_stamp():
    dispatcher = kernel_lap.point_steps
    locator = dispatcher._cache._impl.locator
    assert locator.get_source_stamp() == jit.kernel_sources_hash()
