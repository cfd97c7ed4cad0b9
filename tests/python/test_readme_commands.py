"""Every `pathopt ...` command of the README's quick start runs from the repository's root as written.

The commands run in a copy of `examples/` (a result folder is written beside it), one after the
other as a newcomer types them. Only the search budgets are made small and deterministic
(:func:`small_budget`): what a budget reaches is the benchmarks' business, not a test's; that each
command parses, reads its files and exits 0 (an export: that the result it exports is shorter and no
slower than the program, as the README says) is this test's.
"""
from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def readme_commands() -> list:
    """The `pathopt` commands of the README's sh blocks, `a && b` split, comments dropped."""
    text = (ROOT / "README.md").read_text()
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("pathopt "):
                    commands.append(shlex.split(part))
    return commands


def small_budget(argv: list) -> list:
    """``--maxtime S`` becomes ``--maxeval 500``, ``--maxeval N`` at most 1000, and an optimize or pareto
    without a budget gets ``--maxeval 500`` (its 5 s default is wall-clock bound)."""
    out, i, budget = [], 0, False
    while i < len(argv):
        arg = argv[i]
        if arg in ("--maxtime", "--maxeval"):
            n = 500 if arg == "--maxtime" else min(int(argv[i + 1]), 1000)
            out += ["--maxeval", str(n)]
            budget, i = True, i + 2
            continue
        out.append(arg)
        i += 1
    if argv and argv[0] in ("optimize", "pareto") and not budget:
        out += ["--maxeval", "500"]
    return out


def test_small_budget_only_changes_the_budget():
    assert small_budget(["optimize", "a.csv", "--maxtime", "5", "--out", "r"]) == ["optimize", "a.csv", "--maxeval", "500",
                                                                                   "--out", "r"]
    assert small_budget(["optimize", "a.mod", "--maxeval", "3000"]) == ["optimize", "a.mod", "--maxeval", "1000"]
    assert small_budget(["optimize", "a.csv", "--out", "c"]) == ["optimize", "a.csv", "--out", "c", "--maxeval", "500"]
    assert small_budget(["export", "r", "--format", "rapid"]) == ["export", "r", "--format", "rapid"]


def test_the_readme_names_a_command_of_each_kind():
    names = {argv[1] for argv in readme_commands() if len(argv) > 1}
    assert {"--version", "length", "optimize", "export", "view"} <= names


def test_every_readme_command_runs_from_the_repository_root(tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    failed = []
    for argv in readme_commands():
        run = subprocess.run([sys.executable, "-m", "pathopt", *small_budget(argv[1:])], cwd=tmp_path,
                             capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            failed.append(f"{' '.join(argv)}: exit {run.returncode}: {run.stderr.strip()[-300:]}")
    assert not failed, "\n".join(failed)
