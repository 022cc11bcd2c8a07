"""The package's layers and the checker of the rule that imports only go downward
(``docs/architecture.md``; used by ``tests/architecture/test_layers.py``).

A module belongs to the layer of its package; a layer may import its own and lower layers
only, and the lower layers load no heavy third-party package when imported. The checker reads
the source (``ast``), so it sees imports inside functions too; imports under
``if TYPE_CHECKING:`` are annotations only and are skipped.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("core", ("hev_gym.core",)),
    ("kernels", ("hev_gym.kernels",)),
    ("components", ("hev_gym.components",)),
    ("sim", ("hev_gym.sim", "hev_gym.tracks")),
    ("envs", ("hev_gym.envs",)),
    ("control", ("hev_gym.agents",)),
    ("analysis", ("hev_gym.analysis", "hev_gym.design")),
    ("apps", ("hev_gym.apps",)),
)
"""Bottom to top: each layer's name and the packages in it."""

FORBIDDEN_AT_IMPORT: dict[str, tuple[str, ...]] = {
    "core": ("gymnasium", "mujoco", "scipy", "matplotlib", "torch", "stable_baselines3"),
    "kernels": ("gymnasium", "mujoco", "scipy", "matplotlib", "torch", "stable_baselines3"),
    "components": ("gymnasium", "mujoco", "scipy", "matplotlib", "torch", "stable_baselines3"),
    "sim": ("gymnasium", "matplotlib", "torch", "stable_baselines3"),
    "envs": ("torch", "stable_baselines3"),
}
"""Third-party packages a layer's modules must not import at module level (a function may,
when it is called: plots, the MuJoCo chassis, SB3 models)."""


def layer_of(module: str) -> int | None:
    """Return the rank (0 = bottom) of the layer ``module`` belongs to, None outside them."""
    for rank, (_, packages) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in packages):
            return rank
    return None


@dataclass(frozen=True)
class Violation:
    """One import that breaks the layering."""

    module: str
    line: int
    imported: str
    why: str

    def __str__(self) -> str:
        return f"{self.module}:{self.line} imports {self.imported}: {self.why}"


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports_of(source: str, module: str, is_package: bool = False) -> list[tuple[str, int, bool]]:
    """Return (imported module, line, at module level) for every import in ``source``,
    relative imports resolved, ``if TYPE_CHECKING:`` blocks skipped."""
    tree = ast.parse(source)
    base = module.split(".") if is_package else module.split(".")[:-1]
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for sub in child.orelse:
                    visit_one(sub, top)
                continue
            visit_one(child, top)

    def visit_one(child: ast.AST, top: bool) -> None:
        if isinstance(child, ast.Import):
            out.extend((a.name, child.lineno, top) for a in child.names)
        elif isinstance(child, ast.ImportFrom):
            if child.level:
                parent = base[: len(base) - child.level + 1]
                name = ".".join(parent + ([child.module] if child.module else []))
            else:
                name = child.module or ""
            out.append((name, child.lineno, top))
            # ``from package import submodule`` imports the submodule
            out.extend((f"{name}.{a.name}", child.lineno, top) for a in child.names)
        elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            visit(child, False)
        else:
            visit(child, top)

    visit(tree, True)
    return out


def check_module(source: str, module: str, is_package: bool = False) -> list[Violation]:
    """Return the layering violations of one module's source."""
    rank = layer_of(module)
    if rank is None:
        return []
    name = LAYERS[rank][0]
    bad: dict[tuple[int, str], Violation] = {}
    for imported, line, top in imports_of(source, module, is_package):
        other = layer_of(imported)
        if other is not None and other > rank:
            why = f"{name} may not import the higher layer {LAYERS[other][0]}"
            bad.setdefault((line, why), Violation(module, line, imported, why))
        root = imported.split(".")[0]
        if top and root in FORBIDDEN_AT_IMPORT.get(name, ()):
            why = f"{name} modules must not load {root} when imported"
            bad.setdefault((line, why), Violation(module, line, imported, why))
    return list(bad.values())


def package_sources(repo: Path) -> dict[str, tuple[Path, bool]]:
    """Return {module name: (source file, is a package)} for hev_gym and the repository
    folders it installs (``agents/`` as ``hev_gym.agents``, ``tracks/`` as ``hev_gym.tracks``)."""
    roots = {"hev_gym": repo / "hev_gym", "hev_gym.agents": repo / "agents",
             "hev_gym.tracks": repo / "tracks"}
    out: dict[str, tuple[Path, bool]] = {}
    for prefix, folder in roots.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts = parts[:-1]
            out[".".join([prefix, *parts])] = (path, is_package)
    return out


def check_tree(repo: Path) -> list[Violation]:
    """Return every layering violation of the repository at ``repo``."""
    bad: list[Violation] = []
    for module, (path, is_package) in package_sources(repo).items():
        bad.extend(check_module(path.read_text(encoding="utf-8"), module, is_package))
    return bad
