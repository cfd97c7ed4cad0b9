"""FANUC TP whole programs (issue 19): every motion statement with its span and block, Cartesian points
in frames given as options, control flow, the rewrite that renumbers P[] and lines consistently and
changes nothing else."""
import re
from pathlib import Path

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error
from pathopt import programs
from pathopt.programs import Station, fanuc
from program_diff import inserted_lines
from program_texts import line_of

DATA = Path(__file__).resolve().parents[1] / "data" / "programs" / "fanuc"

# tend.ls, joint points only (no robot needed): a loop by label, a branch, a call, I/O and waits between moves,
# a two-line circular move, comments.
LS = (DATA / "tend.ls").read_text()


def tend(tmp_path, text=LS):
    f = tmp_path / "tend.ls"
    f.write_text(text)
    return f


def test_every_motion_statement_its_span_kind_and_block(tmp_path):
    prog = programs.read(tend(tmp_path))
    assert [m.name for m in prog.moves] == ["P[1]", "P[2]", "P[3]", "P[4]", "P[6]", "P[2]"]
    assert [m.kind for m in prog.moves] == ["joint"] * 4 + ["circular", "joint"]
    assert [m.instruction for m in prog.moves] == ["J", "J", "J", "J", "C", "J"]
    np.testing.assert_allclose(prog.moves[4].via_q_deg, [45, 18, -18, 0, -72, 0])
    assert prog.moves[4].speed == "200mm/sec" and prog.moves[4].zone == "FINE"
    # The two-line circular statement is one span; a move's span is its numbered line.
    assert prog.text[slice(*prog.moves[4].span)] == "  13:C P[5]    \n    :  P[6] 200mm/sec FINE    ;\n"
    assert prog.text[slice(*prog.moves[1].span)] == "   5:J P[2] 80% CNT50    ;\n"
    assert [m.optimisable for m in prog.moves] == [True, True, False, False, False, False]
    why = [m.why_not for m in prog.moves]
    assert why[2] == f"IF at line {line_of(LS, 'IF DI[2]')} before the next move"
    assert why[3] == "the next move is C"
    assert why[4] == f"LBL at line {line_of(LS, '14:  LBL[2]')} before the next move"
    assert why[5] == "last move of the program"
    assert prog.moves[0].line == line_of(LS, "J1=     0.000")


def test_rewrite_renumbers_points_and_lines_and_changes_nothing_else(tmp_path):
    prog = programs.read(tend(tmp_path))
    nodes = {0: [Station("HOME_P2_node_1_long_name", (10, 5, -5, 0, -85, 2), "node", 0)],
             1: [Station("n2", (25, 15, -12, 2, -75, 7), "node", 1), Station("n3", (28, 18, -14, 4, -72, 9), "node", 1)]}
    out = fanuc.rewrite(prog, nodes)[str(tmp_path / "tend.ls")]
    new_mn = out[out.index("/MN"):out.index("/POS")].splitlines()
    # /MN: the nodes before their segment's next move, every line renumbered, P[] in order of first use.
    assert [re.match(r"\s*(\d+):", x).group(1) for x in new_mn[1:] if re.match(r"\s*\d+:", x)] == \
        [str(k) for k in range(1, 21)]
    moves = [re.search(r"^\s*\d+:(J|C) P\[(\d+)(:[^\]]*)?\]", x) for x in new_mn]
    assert [(m.group(1), m.group(2)) for m in moves if m] == [
        ("J", "1"), ("J", "2"), ("J", "3"), ("J", "4"), ("J", "5"), ("J", "6"), ("J", "7"), ("C", "8"), ("J", "3")]
    assert "  : P[9] 200mm/sec FINE" not in out and "    :  P[9] 200mm/sec FINE    ;" in out
    assert '   5:J P[2:HOME_P2_node_1_l] 80% CNT100    ;' in new_mn
    assert "LINE_COUNT\t= 20;" in out and "PROG_SIZE\t= 1234;" in out
    # With the numbers (lines, P[]) and the blanks before them blanked, the only change is the inserted node lines and points.
    blank = [re.sub(r"\s*\d+", "#", x) for x in LS.splitlines(keepends=True)]
    blank_new = [re.sub(r"\s*\d+", "#", x) for x in out.splitlines(keepends=True)]
    added = inserted_lines("".join(blank), "".join(blank_new))
    assert [len(lines) for _, lines in added] == [1, 2, 6, 12]
    assert all(re.fullmatch(r"#:J P\[#:[\w#]+\]#% CNT# {4};\n", x) for _, lines in added[:2] for x in lines)
    # Comments kept (the points' own and the nodes' of at most 16 characters); read back.
    assert 'P[1:"HOME"]{' in out and 'P[6:"pick"]{' in out and 'P[2:"HOME_P2_node_1_l"]{' in out
    f = tmp_path / "again.ls"
    f.write_text(out)
    again = programs.read(f)
    np.testing.assert_allclose(again.targets.degrees, np.vstack([
        prog.targets.degrees[:1], [[10, 5, -5, 0, -85, 2]], prog.targets.degrees[1:2],
        [[25, 15, -12, 2, -75, 7], [28, 18, -14, 4, -72, 9]], prog.targets.degrees[2:]]), atol=1e-9)
    assert [m.speed for m in again.moves[:5]] == ["100%", "80%", "80%", "50%", "50%"]
    assert [m.zone for m in again.moves[:5]] == ["FINE", "CNT100", "CNT50", "CNT100", "CNT100"]


def test_rewrite_without_nodes_is_the_program_and_j23_is_written_back(tmp_path):
    prog = programs.read(tend(tmp_path))
    assert fanuc.rewrite(prog, {}) == {str(tmp_path / "tend.ls"): LS}
    coupled = programs.read(tend(tmp_path), j23=1.0)
    out = fanuc.rewrite(coupled, {0: [Station("n", (10, 5, 0, 0, -85, 2), "node", 0)]})[str(tmp_path / "tend.ls")]
    assert "J2=     5.000 deg,\tJ3=    -5.000 deg," in out   # the pendant's J3 = J3 - J2
    with pytest.raises(ValueError, match=r"segment 2 may not be reshaped \(IF at line"):
        fanuc.rewrite(prog, {2: [Station("n", (0,) * 6, "node", 2)]})


CART = """\
P[7:"above"]{
   GP1:
\tUF : 1, UT : 2,\t\tCONFIG : 'N U T, 0, 0, 0',
\tX =   400.000  mm,\tY =   100.000  mm,\tZ =   300.000  mm,
\tW =   180.000 deg,\tP =     0.000 deg,\tR =     0.000 deg
};
"""


@pytest.mark.parametrize("mutate,options,expected", [
    (lambda t: t.replace("J P[4] 100%", "L P[7] 500mm/sec"), [],
     "tend.ls:{X}: P[7]: P[7] is a position in UFRAME[1], which lives in the controller: give it with --uframe"),
    (lambda t: t.replace("J P[4] 100%", "L P[7] 500mm/sec"), ["--uframe", "0,0,0,0,0,0"],
     "tend.ls:{X}: P[7]: P[7] is a position of the TCP of UTOOL[2], which lives in the controller: give it with "
     "--utool"),
    (lambda t: t.replace("J P[4] 100%", "J P[8] 100%"), [], "tend.ls:21: J: unknown point P[8]"),
    (lambda t: t.replace("J P[4] 100%", "J PR[4] 100%"), [], "tend.ls:21: J: J PR[4]: a position register"),
    (lambda t: t.replace("\tW =", "\tQ ="), [], "tend.ls:{H}: P[7]: malformed point P[7]: W missing"),
])
def test_bad_programs(tmp_path, run_cli, mutate, options, expected):
    text = mutate(LS.replace("/END", CART + "/END"))
    f = tend(tmp_path, text)
    expected = expected.replace("{X}", str(line_of(text, "X =   400"))).replace("{H}", str(line_of(text, "P[7:")))
    opts = {"uframe": [0.0] * 6} if options else {}
    with pytest.raises(pathopt.Error) as e:
        programs.read(f, pathopt.robot("irb140"), **opts)
    assert str(e.value).startswith(f"{tmp_path}/{expected}"), str(e.value)
    if "--uframe" not in " ".join(options):
        assert_one_line_error(run_cli("length", "tend.ls", "--json"), expected)


# ---- the hand-written press-tending program (tests/data/programs/fanuc): Cartesian points ------------
UFRAME = [600.0, 0.0, 200.0, 0.0, 0.0, 90.0]
UTOOL = [0.0, 0.0, 150.0, 0.0, 0.0, 0.0]


def _wpr(x, y, z, w, p, r):
    """FANUC X, Y, Z [mm], W, P, R [deg] about the fixed X, Y, Z (written here, not pathopt's)."""
    w, p, r = np.radians([w, p, r])
    rx = np.array([[1, 0, 0], [0, np.cos(w), -np.sin(w)], [0, np.sin(w), np.cos(w)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    out = np.eye(4)
    out[:3, :3] = rz @ ry @ rx
    out[:3, 3] = np.array([x, y, z]) / 1000.0
    return out


def _written(text, index):
    block = re.search(rf"P\[{index}(:[^\]]*)?\]\{{(.*?)\}};", text, re.S).group(2)
    v = [float(dict(re.findall(r"\b([XYZWPR]) =\s*([-\d.]+)", block))[k]) for k in "XYZWPR"]
    return _wpr(*v), re.search(r"CONFIG : '([^']*)'", block).group(1)


def test_cartesian_points_reproduce_their_pose_in_the_programs_configuration():
    from pathopt.poses import fanuc_config
    arm = pathopt.robot("irb140")
    prog = programs.read(DATA / "tending.ls", arm, uframe=UFRAME, utool=UTOOL)
    text = (DATA / "tending.ls").read_text()
    assert [m.name for m in prog.moves] == ["P[1]", "P[2]", "P[3]", "P[4]", "P[3]", "P[5]", "P[6]", "P[7]", "P[9]",
                                            "P[1]"]
    assert [m.kind for m in prog.moves] == ["joint"] * 3 + ["linear"] * 2 + ["joint"] * 2 + ["linear", "circular",
                                                                                             "joint"]
    assert [k for k, m in enumerate(prog.moves) if m.optimisable] == [0, 1, 5]
    assert prog.tool.name == "UTOOL[1]" and prog.tool.xyz_m == (0.0, 0.0, 0.15)
    tcp = programs.robot_with_tool(arm, prog.tool)
    uf = _wpr(*UFRAME)
    for m in prog.moves:
        if not m.cartesian:
            continue
        want, config = _written(text, int(m.name[2:-1]))
        got = np.asarray(tcp.tcp_frame(np.radians(m.q_deg)))
        np.testing.assert_allclose(got, uf @ want, atol=1e-6)
        if m.kind == "joint":
            assert fanuc_config(np.radians(m.q_deg), arm) == config
    via = np.asarray(tcp.tcp_frame(np.radians(prog.moves[8].via_q_deg)))
    np.testing.assert_allclose(via, uf @ _written(text, 8)[0], atol=1e-6)
    # The same point twice (P[3] by J and by L) is the same joint position.
    np.testing.assert_allclose(prog.moves[2].q_deg, prog.moves[4].q_deg, atol=1e-9)


def test_the_press_tending_program_rewritten(tmp_path):
    arm = pathopt.robot("irb140")
    prog = programs.read(DATA / "tending.ls", arm, uframe=UFRAME, utool=UTOOL)
    nodes = {k: [Station(f"via {k}", tuple(0.5 * (np.asarray(prog.moves[k].q_deg) + prog.moves[k + 1].q_deg)),
                         "node", k)] for k in (0, 1, 5)}
    text = (DATA / "tending.ls").read_text()
    out = fanuc.rewrite(prog, nodes)[str(DATA / "tending.ls")]
    blank = "".join(re.sub(r"\s*\d+", "#", x) for x in text.splitlines(keepends=True))
    blank_new = "".join(re.sub(r"\s*\d+", "#", x) for x in out.splitlines(keepends=True))
    added = inserted_lines(blank, blank_new)
    assert [len(lines) for _, lines in added] == [1, 1, 1, 6, 6, 6]
    assert "LINE_COUNT\t= 27;" in out
    f = tmp_path / "tending.ls"
    f.write_text(out)
    again = programs.read(f, arm, uframe=UFRAME, utool=UTOOL)
    kept = [m for m in again.moves if not any(m.name == f"P[{n}]" for n in (2, 4, 8))]
    assert [m.name for m in again.moves] == ["P[1]", "P[2]", "P[3]", "P[4]", "P[5]", "P[6]", "P[5]", "P[7]", "P[8]",
                                             "P[9]", "P[10]", "P[12]", "P[1]"]
    np.testing.assert_allclose([m.q_deg for m in kept], [m.q_deg for m in prog.moves], atol=1e-6)
    assert 'P[5:"above pick"]{' in out and "CONFIG : 'F U T, 0, 0, 0'" in out
    assert "  21:C P[11]    \n    :  P[12] 200mm/sec FINE    ;\n" in out


def test_uframe_and_utool_on_the_command_line(tmp_path, run_cli):
    import json
    import shutil
    shutil.copy(DATA / "tending.ls", tmp_path / "tending.ls")
    line = line_of((DATA / "tending.ls").read_text(), "X =   102.474")
    assert_one_line_error(run_cli("length", "tending.ls", "--json"),
                          f"tending.ls:{line}: P[3]: P[3] is a position in UFRAME[1], which lives in the controller: "
                          f"give it with --uframe")
    r = run_cli("length", "tending.ls", "--json", "--uframe", "600,0,200,0,0,90", "--utool", "0,0,150,0,0,0")
    assert r.returncode == 0, r.stderr
    moves = json.loads(r.stdout)["moves"]
    assert [m["kind"] for m in moves] == ["joint"] * 3 + ["linear"] * 2 + ["joint"] * 2 + ["linear", "circular",
                                                                                           "joint"]
    assert [m["optimisable"] for m in moves] == [True, True, False, False, False, True, False, False, False, False]
    prog = programs.read(tmp_path / "tending.ls", pathopt.robot("irb140"), uframe=UFRAME, utool=UTOOL)
    np.testing.assert_allclose([m["joints_deg"] for m in moves], prog.targets.degrees, atol=1e-9)
    assert_one_line_error(run_cli("length", "tending.ls", "--uframe", "600,0,200"),
                          "--uframe: expected 6 finite numbers X,Y,Z,W,P,R (mm, deg), got '600,0,200'")
    (tmp_path / "t.csv").write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n10,10,10,10,10,10\n")
    assert_one_line_error(run_cli("length", "t.csv", "--utool", "0,0,150,0,0,0"),
                          "t.csv: --utool: only for FANUC TP programs (.ls)")


@pytest.mark.parametrize("between,breaks", [
    ("DO[101]=ON", None), ("WAIT   0.50(sec)", None), ("WAIT DI[1]=ON", None), ("!a comment", None),
    ("R[1]=R[1]+1", None), ("UTOOL_NUM=1", None), ("PAYLOAD[1]", None), ("OVERRIDE=50%", None),
    ("LBL[1]", "LBL"), ("JMP LBL[1]", "JMP"), ("IF DI[1]=ON,JMP LBL[2]", "IF"), ("CALL GRIP", "CALL"),
    ("SELECT R[1]=1,JMP LBL[1]", "SELECT"), ("FOR R[1]=1 TO 3", "FOR"), ("ENDFOR", "ENDFOR"),
    ("IF (DI[1]) THEN", "IF"), ("ELSE", "ELSE"), ("ENDIF", "ENDIF"), ("END", "END"),
    ("WAIT DI[1]=ON TIMEOUT,LBL[9]", "LBL"), ("RUN CONVEYOR", "RUN"),
])
def test_control_flow_breaks_the_chain_and_nothing_else_does(between, breaks):
    text = LS.replace("   6:  !open the gripper ;", f"   6:  {between} ;").replace(
        "J P[3:pick] 50% CNT100    ;", "J P[3:pick] 50% CNT100    ;")
    prog = fanuc.parse(text, "t.ls")
    assert prog.moves[1].optimisable is (breaks is None), prog.moves[1].why_not
    if breaks is not None:
        assert prog.moves[1].why_not == f"{breaks} at line {line_of(LS, '6:  !open')} before the next move"


def test_a_move_with_skip_breaks_the_chain_after_it():
    prog = fanuc.parse(LS.replace("   5:J P[2] 80% CNT50    ;", "   5:J P[2] 80% CNT50 Skip,LBL[2]    ;"), "t.ls")
    assert prog.moves[0].optimisable and not prog.moves[1].optimisable
    assert prog.moves[1].why_not.startswith("Skip,LBL at line ")
