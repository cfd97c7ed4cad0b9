"""URScript whole programs (issue 19): every move with its span and block, poses solved near qnear or
the previous joints with the script's set_tcp, pose_trans/pose_add, control flow, the rewrite that
inserts movej lines and changes nothing else."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error
from pathopt import programs
from pathopt.programs import Station, urscript
from program_diff import inserted_lines
from program_texts import line_of

DATA = Path(__file__).resolve().parents[1] / "data" / "programs" / "urscript"
SCRIPT = (DATA / "tending.script").read_text()


def _pose(v):
    """p[x, y, z, rx, ry, rz] -> 4x4 (Rodrigues, written here, not pathopt's)."""
    v = np.asarray(v, dtype=float)
    angle = np.linalg.norm(v[3:])
    k = v[3:] / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx
    out[:3, 3] = v[:3]
    return out


def _literal(name):
    return _pose([float(x) for x in re.search(rf"{name} = p\[([^\]]*)\]", SCRIPT).group(1).split(",")])


def test_moves_blocks_and_poses_reproduced_with_the_scripts_tcp():
    arm = pathopt.robot("ur5e")
    prog = programs.read(DATA / "tending.script", arm)
    assert [m.instruction for m in prog.moves] == ["movej", "movej", "movej", "movel", "movel", "movej", "movej",
                                                   "movel", "movel", "movec", "movej"]
    assert [m.name for m in prog.moves] == ["home", "q_above", "p_pick_above", "p_pick", None, None, "q_place_above",
                                            "p_place", None, "p_end", "home"]
    assert [k for k, m in enumerate(prog.moves) if m.optimisable] == [1, 5]
    why = [m.why_not for m in prog.moves]
    assert why[0] == f"while at line {line_of(SCRIPT, 'while True')} before the next move"
    assert why[2] == "the next move is movel" and why[4] == "this move is movel"
    assert why[6] == f"if at line {line_of(SCRIPT, 'if get_standard')} before the next move"
    assert why[7] == f"else at line {line_of(SCRIPT, 'else:')} before the next move"
    assert prog.tool.source == f"set_tcp, line {line_of(SCRIPT, 'set_tcp')}"
    # A call spread over two lines is one span.
    assert prog.text[slice(*prog.moves[5].span)].count("\n") == 2
    tcp = programs.robot_with_tool(arm, prog.tool)
    fk = [np.asarray(tcp.tcp_frame(np.radians(m.q_deg))) for m in prog.moves]
    for k, name in ((2, "p_pick_above"), (3, "p_pick"), (7, "p_place"), (9, "p_end")):
        np.testing.assert_allclose(fk[k], _literal(name), atol=1e-6)
    np.testing.assert_allclose(np.asarray(tcp.tcp_frame(np.radians(prog.moves[9].via_q_deg))), _literal("p_via"),
                               atol=1e-6)
    pick = _literal("p_pick")
    np.testing.assert_allclose(fk[4][:3, 3], pick[:3, 3] - 0.1 * pick[:3, 2], atol=1e-6)   # pose_trans
    np.testing.assert_allclose(fk[4][:3, :3], pick[:3, :3], atol=1e-6)
    place = _literal("p_place")
    np.testing.assert_allclose(fk[8][:3, 3], place[:3, 3] + [0, 0.05, 0], atol=1e-6)      # pose_add
    # qnear decides the branch: the solution is the one nearest q_above, and the joints are continuous.
    np.testing.assert_allclose(prog.moves[2].q_deg, prog.moves[1].q_deg, atol=1e-3)   # p[] written to 1e-6 m
    assert np.max(np.abs(np.diff(prog.targets.q, axis=0))) < math.radians(60)


def test_rewrite_inserts_movej_lines_with_the_next_moves_indentation(tmp_path):
    arm = pathopt.robot("ur5e")
    prog = programs.read(DATA / "tending.script", arm)
    nodes = {1: [Station("n", (15.0, -87.0, 92.0, -93.0, -90.0, 15.0), "node", 1, zone_mm=20.0)],
             5: [Station("a", (-20.0, -83.0, 88.0, -97.0, -90.0, -20.0), "node", 5),
                 Station("b", (-28.0, -83.0, 88.0, -97.0, -90.0, -28.0), "node", 5, speed="a=1.0, v=0.5")]}
    out = urscript.rewrite(prog, nodes)[str(DATA / "tending.script")]
    added = inserted_lines(SCRIPT, out)
    assert [(at + 1, len(lines)) for at, lines in added] == [(line_of(SCRIPT, "get_inverse_kin"), 1),
                                                              (line_of(SCRIPT, "movej(q_place_above"), 2)]
    assert added[0][1][0] == "    movej([0.26179939, -1.51843645, 1.60570291, -1.6231562, -1.57079633, " \
                             "0.26179939], a=1.2, v=0.8, r=0.02)\n"
    assert added[1][1][1].startswith("    movej([-0.48869219, ") and added[1][1][1].endswith(", a=1.0, v=0.5, r=0.005)\n")
    f = tmp_path / "tending.script"
    f.write_text(out)
    again = programs.read(f, arm)
    assert len(again.moves) == 14 and again.moves[2].q_deg == pytest.approx(nodes[1][0].q_deg, abs=1e-6)
    assert urscript.rewrite(prog, {}) == {str(DATA / "tending.script"): SCRIPT}


@pytest.mark.parametrize("mutate,expected", [
    (lambda s: s.replace("  movej(home, a=1.4, v=1.05)\n  while", "  set_tcp(p[0, 0, 0.2, 0, 0, 0])\n"
                         "  movej(home, a=1.4, v=1.05)\n  while"),
     "tending.script:18: set_tcp: a second TCP (the first set_tcp is at line 3)"),
    (lambda s: s.replace("  p_pick = p[", "  p_pick = get_actual_tcp_pose()\n  p_old = p["),
     "tending.script:23: movel: 'p_pick' is get_actual_tcp_pose() (line 10), which pathopt does not evaluate"),
    (lambda s: s.replace("  movej(home, a=1.4, v=1.05)\n  while", "  movel(p_pick, a=0.5, v=0.1)\n  while"),
     "tending.script:18: movel: p_pick: a pose as the first move"),
    (lambda s: s.replace("p_pick = p[-0.396909,", "p_pick = p[-1.396909,"), "tending.script:22: movel: p_pick: "
                                                                             "unreachable pose"),
    (lambda s: s.replace("movel(p_pick, a", "movel(p_pick_up, a"), "tending.script:22: movel: unknown variable "
                                                                    "'p_pick_up'"),
    (lambda s: s.replace("movec(p_via, p_end, a", "movec(p_via, a"), "tending.script:35: movec: movec without a circle point and a target"),
])
def test_bad_scripts(tmp_path, run_cli, mutate, expected):
    f = tmp_path / "tending.script"
    f.write_text(mutate(SCRIPT))
    with pytest.raises(pathopt.Error) as e:
        programs.read(f, pathopt.robot("ur5e"))
    assert str(e.value).startswith(f"{tmp_path}/{expected}"), str(e.value)
    assert_one_line_error(run_cli("length", f.name, "--robot", "ur5e", "--json"), expected)


def test_the_same_set_tcp_twice_and_a_pose_before_any_set_tcp(tmp_path):
    f = tmp_path / "t.script"
    f.write_text(SCRIPT.replace("  movej(home, a=1.4, v=1.05)\n  while",
                                "  set_tcp(p[0.0, 0.0, 0.15, 0.0, 0.0, 0.0])\n  movej(home, a=1.4, v=1.05)\n  while"))
    assert programs.read(f, pathopt.robot("ur5e")).tool.xyz_m == (0.0, 0.0, 0.15)
    f.write_text(SCRIPT.replace("  set_tcp(p[0.0, 0.0, 0.15, 0.0, 0.0, 0.0])\n", ""))
    prog = programs.read(f, pathopt.robot("ur5e"))
    assert prog.tool is None and prog.warnings[0].startswith("no set_tcp before line ")


@pytest.mark.parametrize("between,breaks", [
    ("set_standard_digital_out(0, True)", None), ("sleep(0.5)", None), ("set_payload(1.0)", None),
    ("# a comment", None), ("n = n + 1", None), ("textmsg(\"x\")", None), ("sync()", None),
    ("if n > 1:\n  x = 1\nend", "if"), ("while n < 3:\n  n = n + 1\nend", "while"), ("grip()", "call grip"),
    ("x = measure(1)", "call measure"), ("return", "return"), ("halt", "halt"), ("elif n:", "elif"),
    ("else:", "else"), ("end", "end"), ("thread t():\n  sync()\nend", "thread"),
])
def test_control_flow_breaks_the_chain_and_nothing_else_does(between, breaks):
    text = ("def grip():\n  set_standard_digital_out(1, True)\nend\ndef measure(k):\n  return k\nend\n"
            "def main():\n  n = 0\n  movej([0, -1.5, 1.5, 0, 1, 0], a=1, v=1)\n"
            + "".join(f"  {x}\n" for x in between.split("\n")) + "  movej([0.2, -1.4, 1.4, 0, 1, 0], a=1, v=1)\nend\n")
    prog = urscript.parse(text, "t.script")
    assert prog.moves[0].optimisable is (breaks is None), prog.moves[0].why_not
    if breaks is not None:
        assert prog.moves[0].why_not == f"{breaks} at line 10 before the next move"
