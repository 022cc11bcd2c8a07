"""The newcomer check: run every shell command of README.md's ```bash blocks, in order.

    .venv/bin/python tests/readme_check.py [--list] [--full] [--readme PATH]
    make check-readme

Each command runs as written, from the repository root, with ``bash -c`` (so the README's
``.venv/bin/...`` paths and ``# comments`` work as a newcomer would paste them), except:

* long runs are shrunk by the ``SHRINK`` table (a regex replacement on the command line,
  e.g. ``--timesteps N`` -> ``--timesteps 64``); the command actually run is printed;
* ``SKIP`` commands are not run, with the reason printed: ``make test`` (the whole suite),
  ``hev-gym bench`` / ``make bench`` (a timing run of minutes), and ``make demo`` when it
  would first (re)create ``.venv`` from the package registries.

Output folders a command names with ``--out out/...`` (the git-ignored scratch folder) are
removed before it runs, so that a second check starts like a fresh clone (``hev-gym
optimize`` rightly refuses to overwrite an earlier run's checkpoint).

``--full`` (or ``CHECK_README_FULL=1``) runs everything as written, without shrinking or
skipping. The check stops at the first command that exits non-zero and exits with its code.
This is not a pytest module (it runs for minutes); ``tests/test_docs.py`` is the fast check.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SHRINK: list[tuple[str, str, str]] = [
    (r"--timesteps[ =]\d[\d_e]*", "--timesteps 64", "training: 64 steps is a smoke test (SB3 style)"),
    (r"--generations[ =]\d+", "--generations 1", "design loop: one generation"),
    (r"(-m rl_zoo3\.train\b.*)$", r"\1 -n 256 --eval-freq -1 --log-folder out/zoo",
     "the RL Zoo: 256 steps into out/"),
]
"""(pattern, replacement, why): applied to every command unless --full."""


def _stamp_up_to_date() -> bool:
    """Return True when `make` would not (re)install .venv (its stamp is newer than pyproject)."""
    r = subprocess.run(["make", "-q", ".venv/.installed"], cwd=ROOT, capture_output=True)
    return r.returncode == 0


SKIP: list[tuple[str, object, str]] = [
    (r"^make test\b", True, "the whole test suite; run it yourself (`make test`)"),
    (r"\bhev-gym bench\b|^make bench\b", True, "a timing run of minutes (benchmarks/README.md)"),
    (
        r"^make demo\b",
        lambda: not _stamp_up_to_date(),
        "it would first create .venv from the package registries; run it yourself",
    ),
]
"""(pattern, condition, why): a matching command is skipped when the condition holds."""


def readme_commands(text: str) -> list[str]:
    """Return the shell commands of the ```bash blocks, in order (continuations joined)."""
    commands: list[str] = []
    for block in re.findall(r"^```bash\n(.*?)^```", text, flags=re.S | re.M):
        pending = ""
        for line in block.splitlines():
            line = pending + line.lstrip() if pending else line
            if line.rstrip().endswith("\\"):
                pending = line.rstrip()[:-1].rstrip() + " "
                continue
            pending = ""
            if line.strip() and not line.lstrip().startswith("#"):
                commands.append(line.strip())
    return commands


def plan(command: str, full: bool) -> tuple[str | None, list[str]]:
    """Return (the command to run or None to skip, the notes explaining any change)."""
    if full:
        return command, []
    for pattern, cond, why in SKIP:
        if re.search(pattern, command) and (cond() if callable(cond) else cond):
            return None, [f"skipped: {why}"]
    notes = []
    for pattern, repl, why in SHRINK:
        new = re.sub(pattern, repl, command)
        if new != command:
            notes.append(f"shrunk ({why})")
            command = new
    return command, notes


def fresh_outputs(command: str) -> list[Path]:
    """Return (and remove) the ``--out`` folders of ``command`` that lie under ROOT/out."""
    scratch = (ROOT / "out").resolve()
    removed = []
    for m in re.finditer(r"--out[ =](\S+)", command):
        path = (ROOT / m.group(1)).resolve()
        if path.is_relative_to(scratch) and path.exists():
            shutil.rmtree(path) if path.is_dir() else path.unlink()
            removed.append(path)
    return removed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    ap.add_argument("--list", action="store_true", help="print the plan, run nothing")
    ap.add_argument("--full", action="store_true", help="run every command as written")
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per command")
    args = ap.parse_args(argv)
    full = args.full or os.environ.get("CHECK_README_FULL") == "1"
    commands = readme_commands(args.readme.read_text())
    env = dict(os.environ, MPLBACKEND="Agg")
    t_all = time.perf_counter()
    for i, cmd in enumerate(commands, start=1):
        run, notes = plan(cmd, full)
        head = f"[{i}/{len(commands)}] {cmd}"
        if run is None:
            print(f"{head}\n    {notes[0]}", flush=True)
            continue
        if run != cmd:
            head += f"\n    runs: {run}  ({'; '.join(notes)})"
        print(head, flush=True)
        if args.list:
            continue
        for path in fresh_outputs(run):
            print(f"    removed {path.relative_to(ROOT)} (an earlier check's output)", flush=True)
        t0 = time.perf_counter()
        try:
            r = subprocess.run(["bash", "-c", run], cwd=ROOT, env=env, capture_output=True, text=True,
                               timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"    FAILED: no exit after {args.timeout:.0f} s", flush=True)
            return 124
        dt = time.perf_counter() - t0
        if r.returncode != 0:
            print(f"    FAILED with exit code {r.returncode} after {dt:.1f} s", flush=True)
            tail = (r.stdout + r.stderr).strip().splitlines()[-30:]
            print("\n".join("    | " + line for line in tail), flush=True)
            return r.returncode
        print(f"    ok ({dt:.1f} s)", flush=True)
    if not args.list:
        print(f"every README command ran ({time.perf_counter() - t_all:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
