"""The front door stays true: README commands exist, links resolve, generated docs are current."""

from __future__ import annotations

import argparse
import importlib.util
import re
import sys
from pathlib import Path

import pytest

from hev_gym.apps.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOC_FILES = sorted([README, ROOT / "benchmarks" / "README.md", *(ROOT / "docs").rglob("*.md")])


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


GEN = _load(ROOT / "docs" / "make_component_docs.py", "hev_gym_docs_generator")
CHECK = _load(ROOT / "tests" / "readme_check.py", "hev_gym_readme_check")


def _strip_code(text: str) -> str:
    """Return the text without fenced code blocks (links there are not links)."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def _code_parts(text: str) -> list[str]:
    """Return the fenced blocks and inline code spans of a markdown text."""
    blocks = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.S | re.M)
    spans = re.findall(r"`([^`\n]+)`", _strip_code(text))
    return blocks + spans


def _subcommands() -> set[str]:
    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return set(action.choices)
    raise AssertionError("hev-gym has no subcommands")


def test_readme_subcommands_exist_in_the_cli():
    named = set()
    for part in _code_parts(README.read_text()):
        named |= set(re.findall(r"\bhev-gym ([a-z][a-z-]*)", part))
    assert {"lap", "cycle", "info"} <= named  # the regex reads the README at all
    missing = named - _subcommands()
    assert not missing, f"README names hev-gym subcommands the CLI lacks: {sorted(missing)}"


def _links(path: Path) -> list[str]:
    return re.findall(r"!?\[[^\]]*\]\(([^)\s]+)\)", _strip_code(path.read_text()))


def _anchors(path: Path) -> set[str]:
    return {a for _, a in GEN.markdown_headings(path.read_text())}


@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path: Path):
    bad = []
    for link in _links(path):
        if re.match(r"^[a-z]+:", link):  # http:, https:, mailto:
            continue
        target, _, anchor = link.partition("#")
        dest = (path.parent / target).resolve() if target else path
        if not dest.exists():
            bad.append(f"{link} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(f"{link} (no heading with that anchor)")
    assert not bad, f"{path.relative_to(ROOT)}: broken links: {bad}"


def test_link_checker_sees_a_broken_link(tmp_path: Path):
    page = tmp_path / "page.md"
    page.write_text("# Title\n\n[ok](#title) [gone](missing.md) [bad](#nope)\n```\n[code](x.md)\n```\n")
    assert _links(page) == ["#title", "missing.md", "#nope"]
    assert _anchors(page) == {"title"}


def test_github_anchors_of_the_deviation_headings():
    seen: dict[str, int] = {}
    assert GEN.github_anchor("## Battery (§9)", seen) == "battery-9"
    assert GEN.github_anchor("## Engine (`hev_gym/components/ice.py`) — §11, App. B", seen) == (
        "engine-hev_gymcomponentsicepy--11-app-b"
    )
    assert GEN.github_anchor("## Battery (§9)", seen) == "battery-9-1"


PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_generated_docs_are_up_to_date(tmp_path: Path):
    # only the markdown is compared: the PNGs' bytes may differ between matplotlib builds
    assert GEN.main(["--out", str(tmp_path)]) == 0
    generated = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.md"))
    assert len(generated) >= 13
    assert not list(tmp_path.rglob("*.png")), "without --figures the generator must draw nothing"
    stale = [str(rel) for rel in generated
             if not (ROOT / "docs" / rel).exists() or (ROOT / "docs" / rel).read_text() != (tmp_path / rel).read_text()]
    assert not stale, f"out of date, run `.venv/bin/python docs/make_component_docs.py`: {stale}"
    # the figures the pages embed are committed, PNG, small; none is left over
    pages = {str(rel): (tmp_path / rel).read_text() for rel in generated}
    figures = GEN.referenced_figures(pages)
    assert len(figures) >= 10
    missing = [f for f in figures if not (ROOT / "docs" / f).is_file()]
    assert not missing, f"run `.venv/bin/python docs/make_component_docs.py --figures`: missing {missing}"
    total = 0
    for f in figures:
        data = (ROOT / "docs" / f).read_bytes()
        assert data[:8] == PNG_MAGIC, f
        assert len(data) < GEN.FIGURE_MAX_BYTES == 150_000, f"{f}: {len(data)} bytes"
        total += len(data)
    assert total <= GEN.FIGURES_MAX_TOTAL_BYTES == 2_000_000
    on_disk = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs" / GEN.FIGURE_DIR).glob("*.png")}
    assert on_disk == set(figures), f"figures no page embeds: {sorted(on_disk - set(figures))}"


def test_every_validation_figure_has_a_thesis_caption():
    for slug in GEN.FIGURES:
        figs = GEN.figures_of(slug)
        assert figs, slug
        for f in figs:
            assert f.file.startswith(slug + "_") and f.file.endswith(".png"), f.file
            assert "\n" not in f.caption and "checks" in f.caption, f.caption
            assert re.search(r"\bFig\. \d+|\bT\d+\b|\(\d+\)|§\d+", f.caption), f"{f.file}: names no thesis figure/table"
    # the pages the brief lists all carry figures
    assert {"ice", "etm", "battery", "tire", "gearbox", "aero", "brakes", "power_electronics",
            "differential"} <= set(GEN.FIGURES)
    assert "30.200 kg" in GEN.FIGURE_NOTES["fuel_tank"]()


def test_validation_figures_draw_small_pngs(tmp_path: Path):
    # the two that draw on the package's own maps (hev_gym.analysis.plots), at the docs' size
    sizes = GEN.write_figures(tmp_path, ["ice", "etm"])
    expected = {f.file for slug in ("ice", "etm") for f in GEN.figures_of(slug)}
    assert set(sizes) == expected
    for name, size in sizes.items():
        data = (tmp_path / GEN.FIGURE_DIR / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) == size < GEN.FIGURE_MAX_BYTES, name


def test_referenced_figures_reads_image_links():
    pages = {"components/x.md": "![a](figures/x_a.png)\n[not an image](figures/y.png)\n![b](figures/x_b.png)"}
    assert GEN.referenced_figures(pages) == ["components/figures/x_a.png", "components/figures/x_b.png"]


def test_every_component_module_has_a_page():
    slugs = {p.slug for p in GEN.PAGES}
    covered = {m.rsplit(".", 1)[1] for p in GEN.PAGES for m in p.modules
               if m.startswith("hev_gym.components.")}
    covered |= {path.split(":")[0].rsplit(".", 1)[1] for p in GEN.PAGES for path, _, _ in p.designs}
    modules = {p.stem for p in (ROOT / "hev_gym" / "components").glob("*.py")
               if p.stem not in ("__init__", "maps")}  # maps: the grid helper of ice and etm
    assert modules <= covered, f"components without a docs page: {sorted(modules - covered)}"
    assert {"powertrain", "chassis"} <= slugs


def test_every_design_field_is_in_its_table():
    for page in GEN.PAGES:
        text = (ROOT / "docs" / "components" / f"{page.slug}.md").read_text()
        for path, prefix, _ in page.designs:
            mod, cls = path.split(":")
            fields = importlib.import_module(mod).__dict__[cls].__dataclass_fields__
            for name in fields:
                assert f"| `{prefix}.{name}` |" in text, f"{page.slug}.md lacks {prefix}.{name}"


def test_envs_page_lists_every_observation_name():
    import gymnasium as gym

    import hev_gym  # noqa: F401

    text = (ROOT / "docs" / "envs.md").read_text()
    env = gym.make("HEVLap-v0", chassis="point")
    for name in env.unwrapped.obs_names:
        assert f"| `{name}` |" in text


def test_readme_quick_start_is_two_commands_and_has_the_results_block():
    text = README.read_text()
    quick = re.search(r"^## Quick start\n+```bash\n(.*?)^```", text, flags=re.S | re.M)
    assert quick, "README has no Quick start bash block"
    cmds = CHECK.readme_commands("```bash\n" + quick.group(1) + "```\n")
    assert [c.split("#")[0].strip() for c in cmds] == ["make demo", "make test"]
    assert "## Results" in text
    assert "<!-- results:begin -->" in text and "<!-- results:end -->" in text


def test_gallery_figures_are_small_pngs_and_gifs():
    figs = re.findall(r"\]\((docs/gallery/[^)]+\.(?:png|gif))\)", README.read_text())
    assert 3 <= len(figs) <= 13  # a gallery, not an album
    assert any(f.endswith(".gif") for f in figs)
    for f in figs:
        data = (ROOT / f).read_bytes()
        if f.endswith(".gif"):
            assert data[:6] in (b"GIF87a", b"GIF89a") and len(data) < 1_000_000, f
        else:
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) < 300_000, f


def test_readme_check_plans():
    cmds = CHECK.readme_commands(
        "```bash\nmake test    # all\n# a comment\nhev-gym optimize --generations 30 \\\n  --out x\n```\n"
        "```python\nprint(1)\n```\n```bash\npython train.py --timesteps 100000\n.venv/bin/hev-gym bench --json\n```\n"
    )
    assert cmds == ["make test    # all", "hev-gym optimize --generations 30 --out x",
                    "python train.py --timesteps 100000", ".venv/bin/hev-gym bench --json"]
    assert CHECK.plan(cmds[0], full=False)[0] is None
    assert CHECK.plan(cmds[1], full=False)[0] == "hev-gym optimize --generations 1 --out x"
    assert CHECK.plan(cmds[2], full=False)[0] == "python train.py --timesteps 64"
    assert CHECK.plan(cmds[3], full=False)[0] is None
    assert CHECK.plan(cmds[2], full=True)[0] == cmds[2]
