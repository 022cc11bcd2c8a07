"""The public API is annotated (issue #7, project hygiene; STYLE: type hints on public functions).

Walks every module of ``hev_gym`` (and its sub-packages) and ``agents`` with ``inspect`` and
lists each public callable (a name not starting with ``_``, defined in that module) whose
parameters or return lack an annotation. Checked: module functions, classes' methods
(plain, ``classmethod``, ``staticmethod``), ``__init__``/``__call__`` parameters, and
property getters' return (a dataclass's generated ``__init__`` is checked too: it carries the
fields' annotations). Not checked: ``self``/``cls``, ``*args``/``**kwargs``, the return of
``__init__`` (always None), other dunder methods, and members inherited from outside the
project.

Annotations are read as written (``from __future__ import annotations`` makes them strings),
so nothing is evaluated and names imported under ``TYPE_CHECKING`` are fine.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Iterator
from types import ModuleType
from typing import Any

PACKAGES = ("hev_gym", "hev_gym.agents")

EXCLUDED_MODULES: set[str] = set()

_WRAPPERS = (classmethod, staticmethod)


def _modules() -> list[str]:
    """Return the dotted names of every module of the checked packages."""
    names = []
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        names.append(pkg_name)
        for info in pkgutil.walk_packages(pkg.__path__, prefix=pkg_name + "."):
            names.append(info.name)
    return sorted(n for n in names if n not in EXCLUDED_MODULES)


def _unwrap(obj: Any) -> Any:
    """Return the plain function behind a classmethod/staticmethod/lru_cache/wraps."""
    if isinstance(obj, _WRAPPERS):
        obj = obj.__func__
    return inspect.unwrap(obj) if callable(obj) else obj


def _missing(fn: Any, *, skip_return: bool = False) -> list[str]:
    """Return the parameter names (and ``return``) of ``fn`` that have no annotation."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    out = []
    params = list(sig.parameters.values())
    for i, p in enumerate(params):
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        if i == 0 and p.name in ("self", "cls", "mcs"):
            continue
        if p.annotation is p.empty:
            out.append(p.name)
    if not skip_return and sig.return_annotation is sig.empty:
        out.append("return")
    return out


def _own(fn: Any, module: str) -> bool:
    return getattr(fn, "__module__", None) == module


def _class_members(cls: type, qual: str, module: str) -> Iterator[tuple[str, list[str]]]:
    for name, raw in vars(cls).items():
        if name.startswith("_") and name not in ("__init__", "__call__"):
            continue
        if isinstance(raw, property):
            if raw.fget is not None and _own(_unwrap(raw.fget), module):
                miss = _missing(_unwrap(raw.fget))
                yield f"{qual}.{name}", [m for m in miss if m == "return"]
            continue
        fn = _unwrap(raw)
        if not inspect.isfunction(fn) or not _own(fn, module):
            continue  # dataclass-generated, inherited, or a class attribute
        yield f"{qual}.{name}", _missing(fn, skip_return=name == "__init__")


def _public_problems(mod: ModuleType) -> Iterator[str]:
    """Yield ``module.qualname: missing ...`` for every under-annotated public callable."""
    name = mod.__name__
    for attr, obj in vars(mod).items():
        if attr.startswith("_"):
            continue
        qual = f"{name}.{attr}"
        if inspect.isclass(obj) and obj.__module__ == name:
            for member, miss in _class_members(obj, qual, name):
                if miss:
                    yield f"{member}: {', '.join(miss)}"
            continue
        fn = _unwrap(obj)
        if inspect.isfunction(fn) and _own(fn, name):
            miss = _missing(fn)
            if miss:
                yield f"{qual}: {', '.join(miss)}"


def _problems(modules: list[str]) -> list[str]:
    out: list[str] = []
    for m in modules:
        out.extend(_public_problems(importlib.import_module(m)))
    return out


def test_walk_finds_the_packages():
    mods = _modules()
    for expected in (
        "hev_gym.components.ice",
        "hev_gym.sim.chassis.point",
        "hev_gym.envs.lap",
        "hev_gym.design.optimize",
        "hev_gym.agents.aecms",
    ):
        assert expected in mods
    assert not EXCLUDED_MODULES & set(mods)


def test_checker_flags_missing_annotations():
    mod = ModuleType("fake_mod")
    src = '''
from __future__ import annotations
import functools

def good(x: float, *args, **kwargs) -> float:
    return x

def no_return(x: float):
    return x

def bare(x, y: int = 1) -> int:
    return y

@functools.lru_cache
def cached(x) -> int:
    return 1

def _private(x):
    return x

class Thing:
    def __init__(self, a, b: int) -> None:
        self.a = a

    def method(self, x: float):
        return x

    @classmethod
    def make(cls, v) -> Thing:
        return cls(v, 1)

    @staticmethod
    def helper(v: int) -> int:
        return v

    @property
    def size(self):
        return 1

    def _hidden(self, z):
        return z
'''
    exec(compile(src, "fake_mod", "exec"), mod.__dict__)
    found = sorted(_public_problems(mod))
    assert found == [
        "fake_mod.Thing.__init__: a",
        "fake_mod.Thing.make: v",
        "fake_mod.Thing.method: return",
        "fake_mod.Thing.size: return",
        "fake_mod.bare: x",
        "fake_mod.cached: x",
        "fake_mod.no_return: return",
    ]


def test_public_api_is_annotated():
    problems = _problems(_modules())
    assert not problems, (
        f"{len(problems)} public callables lack annotations:\n  " + "\n  ".join(problems)
    )
