"""The unit-suffix convention of docs/architecture.md, as a checker.

A quantity's name ends in its unit: the factors of a product are written together (``Nm``
= N·m, ``Ns`` = N·s, ``kgm2`` = kg·m², ``kWh``), and each underscore divides by what
follows (``m_s`` = m/s, ``m_s2`` = m/s², ``N_m`` = N/m, ``Nm_rad`` = N·m/rad, ``Ns_m`` =
N·s/m, ``kg_m3`` = kg/m³, ``K_W`` = K/W, ``g_kWh`` = g/kWh). A name whose last quantity
word is one of :data:`EXPECTED` must end in one of that quantity's spellings.
"""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

UNIT_TOKEN = re.compile(
    r"^(?:(?:k|M|m|c)?(?:kmh|rpm|rad|ohm|Wb|Ah|Wh|cc|Pa|Hz|kg|N|J|W|V|A|K|C|m|s|g|h|L)\d?)+$"
)
"""One ``_``-separated token of a unit: unit symbols (with SI prefixes and exponents)
written together, a product."""

EXPECTED: dict[str, tuple[str, ...]] = {
    "inertia": ("kgm2",),
    "torque": ("Nm", "kNm"),
    "stiffness": ("N_m", "Nm_rad"),
    "damping": ("Ns_m", "Nms_rad"),
    "density": ("kg_m3",),
    "acceleration": ("m_s2",),
    "accel": ("m_s2",),
    "force": ("N", "kN"),
    "power": ("W", "kW"),
    "voltage": ("V",),
    "mass": ("kg", "g"),
}
"""Quantity word: the suffixes its names may end in."""

QUALIFIERS = frozenset({
    "front", "rear", "left", "right", "max", "min", "peak", "rated", "total", "mean", "init",
    "initial", "nominal", "axle", "wheel", "per", "each", "limit", "ref", "base", "fl", "fr",
    "rl", "rr", "sh", "t", "e", "dc", "ac", "bus", "drive", "brake", "gross", "net",
})
"""Words that may sit between a quantity word and its unit (``stiffness_front_N_m``)."""


def unit_suffix(name: str) -> tuple[list[str], str]:
    """Return (the words before the unit, the unit suffix) of ``name`` ('' when none)."""
    words = name.split("_")
    i = len(words)
    while i > 1 and UNIT_TOKEN.match(words[i - 1]):
        i -= 1
    return words[:i], "_".join(words[i:])


def problem(name: str) -> str | None:
    """Return why ``name`` breaks the convention, or None."""
    words, suffix = unit_suffix(name)
    if not suffix:
        return None
    if suffix in ("rpm", "rad_s") and words[-1] in ("torque", "power") and "max" in words:
        return None  # max_torque_rpm: the speed at which the maximum torque is reached
    for w in reversed(words):
        w = w.lower()
        if w in EXPECTED:
            allowed = EXPECTED[w]
            if suffix in allowed:
                return None
            article = "an" if w[0] in "aeiou" else "a"
            return (f"{name}: {article} {w} ends in {' or '.join('_' + a for a in allowed)}, "
                    f"not _{suffix}")
        if w not in QUALIFIERS:
            return None
    return None


def names_in_source(path: Path) -> set[str]:
    """Return the identifiers and the identifier-like string literals of a Python file
    (lines marked ``# old spelling``, the deprecated aliases of renamed names, skipped)."""
    out: set[str] = set()
    text = path.read_text(encoding="utf-8")
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if "# old spelling" in tok.line:
            continue
        if tok.type == tokenize.NAME:
            out.add(tok.string)
        elif tok.type == tokenize.STRING:
            out.update(re.findall(r"[A-Za-z][A-Za-z0-9_]*_[A-Za-z0-9_]+", tok.string))
    return out


def problems_in_tree(*folders: Path) -> list[str]:
    """Return the convention's problems of every Python file under ``folders``."""
    found = set()
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            for name in names_in_source(path):
                why = problem(name)
                if why:
                    found.add(f"{path.relative_to(folder.parent)}: {why}")
    return sorted(found)
