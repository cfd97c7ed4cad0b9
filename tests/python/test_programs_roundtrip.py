"""The hand-written KRL, FANUC and URScript programs end to end on the command line: optimised, exported
as the source rewritten; the export differs from the source only in the inserted nodes (and their
declarations), and reads back with the same moves plus the nodes on optimisable segments only."""
import re
import shutil
from pathlib import Path

import pytest

import pathopt
from pathopt import programs
from program_diff import inserted_lines

DATA = Path(__file__).resolve().parents[1] / "data" / "programs"
CASES = {
    "krl": ("krl", "PICK.src", ["--robot", "kr6-r900"], {}),
    "fanuc": ("fanuc", "tending.ls", ["--uframe", "600,0,200,0,0,90", "--utool", "0,0,150,0,0,0"],
              {"uframe": [600, 0, 200, 0, 0, 90], "utool": [0, 0, 150, 0, 0, 0]}),
    "urscript": ("urscript", "tending.script", ["--robot", "ur5e"], {}),
}


def _blank(text):
    """FANUC: line and P[] numbers (and the blanks before them) blanked: renumbering is not a change."""
    return "".join(re.sub(r"\s*\d+", "#", x) for x in text.splitlines(keepends=True))


@pytest.mark.parametrize("maker", sorted(CASES))
def test_optimise_and_export_changes_only_the_optimised_segments(tmp_path, run_cli, maker):
    folder, name, options, reader = CASES[maker]
    for f in (DATA / folder).iterdir():
        shutil.copy(f, tmp_path / f.name)
    # the pure length path (no time budget: every optimisable segment reshaped, slower than the program's
    # blended motion), exported with --force: the rewrite's own behaviour, whatever the hold would give back
    r = run_cli("optimize", name, *options, "--maxeval", "60", "--nodes", "1", "--density", "4", "--time-budget",
                "none", "--out", "o")
    assert r.returncode == 0, r.stderr
    r = run_cli("export", "o", "--force")
    assert r.returncode == 0, r.stderr
    robot = {"krl": "kr6-r900", "fanuc": "irb140", "urscript": "ur5e"}[maker]
    before = programs.read(tmp_path / name, pathopt.robot(robot), **reader)
    optimisable = [k for k, m in enumerate(before.moves) if m.optimisable]
    old, new = (tmp_path / name).read_text(), (tmp_path / "o" / name).read_text()
    if maker == "fanuc":
        old, new = _blank(old), _blank(new)
    (_, note), *rest = inserted_lines(old, new)
    assert "pathopt" in "".join(note)                       # the export's note, at the top
    per_node = {"krl": 7, "fanuc": 1, "urscript": 1}[maker]   # a FOLD; a /MN line; a movej line
    # a node the optimised path carries on its straight line adds no useful zone and is dropped (issue 20):
    # every segment gets at most its one node, and at least one segment keeps its node here
    n_nodes = len(rest) // 2 if maker == "fanuc" else len(rest)   # FANUC: a /MN line and a /POS point each
    assert 1 <= n_nodes <= len(optimisable), rest
    moves_added = rest[:n_nodes]
    assert [len(lines) for _, lines in moves_added] == [per_node] * n_nodes, rest
    if maker == "fanuc":   # and each node's point in /POS
        assert [len(lines) for _, lines in rest[n_nodes:]] == [6] * n_nodes, rest
    else:
        assert len(rest) == n_nodes
    if maker == "krl":
        [(_, decls)] = inserted_lines((tmp_path / "PICK.dat").read_text(), (tmp_path / "o" / "PICK.dat").read_text())
        assert len(decls) == 3 * n_nodes
    for f in (tmp_path / "o").iterdir():
        if f.suffix.lower() in (".dat", ".src", ".ls", ".script"):
            shutil.copy(f, tmp_path / f.name)
    after = programs.read(tmp_path / name, pathopt.robot(robot), **reader)
    assert len(after.moves) == len(before.moves) + n_nodes
    i = 0
    for k, m in enumerate(before.moves):
        got = after.moves[i]
        i += 1
        assert (got.instruction, got.speed, got.zone, got.kind) == (m.instruction, m.speed, m.zone, m.kind)
        assert got.q_deg == pytest.approx(m.q_deg, abs=1e-6)
        if k in optimisable and i < len(after.moves) and after.moves[i].q_deg != pytest.approx(
                before.moves[k + 1].q_deg, abs=1e-6):
            node = after.moves[i]   # the node inserted before the segment's end move
            i += 1
            assert node.kind == "joint" and node.optimisable
    assert i == len(after.moves)
