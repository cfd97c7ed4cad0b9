"""Robot programs in: KUKA KRL, FANUC TP and URScript readers (pathopt.programs), the one model, bad input."""
import json

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error
from pathopt import programs
from program_texts import line_of, write

# ---- KUKA KRL: teach-pendant FOLDs with the .dat, an inline PTP, a non-motion line -----------
KRL_SRC = """\
&ACCESS RVP
&REL 1
DEF WELD( )
;FOLD INI;%{PE}
BAS (#INITMOV,0 )
;ENDFOLD
;FOLD PTP P1 Vel=100 % PDAT1 Tool[2] Base[0];%{PE}
$BWDSTART=FALSE
PDAT_ACT=PPDAT1
FDAT_ACT=FP1
BAS(#PTP_PARAMS,100)
PTP XP1
;ENDFOLD
;FOLD PTP P2 CONT Vel=50 % PDAT2 Tool[2] Base[0];%{PE}
$BWDSTART=FALSE
PDAT_ACT=PPDAT2
FDAT_ACT=FP2
BAS(#PTP_PARAMS,50)
PTP XP2 C_PTP
;ENDFOLD
$OUT[1]=TRUE
PTP {A1 10, A2 -20.5, A3 10, A4 0, A5 30, A6 0}   ; inline
END
"""
KRL_DAT = """\
&ACCESS RVP
&REL 1
DEFDAT WELD
DECL E6AXIS XP1={A1 0.0,A2 -30.0,A3 30.0,A4 0.0,A5 90.0,A6 0.0,E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}
DECL FDAT FP1={TOOL_NO 2,BASE_NO 0,IPO_FRAME #BASE,POINT2[] " "}
DECL PDAT PPDAT1={VEL 100,ACC 100,APO_DIST 100}
DECL E6AXIS XP2={A1 30.0,A2 10.0,A3 -20.0,A4 10.0,A5 20.0,A6 5.0,E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}
DECL FDAT FP2={TOOL_NO 2,BASE_NO 0,IPO_FRAME #BASE,POINT2[] " "}
DECL PDAT PPDAT2={VEL 50,ACC 100,APO_DIST 100}
DECL E6POS XCART={X 500,Y 0,Z 600,A 0,B 90,C 0,S 2,T 2,E1 0,E2 0,E3 0,E4 0,E5 0,E6 0}
ENDDAT
"""
KRL_DEG = [[0, -30, 30, 0, 90, 0], [30, 10, -20, 10, 20, 5], [10, -20.5, 10, 0, 30, 0]]

# ---- FANUC TP: /MN with FINE and CNT, a non-motion line, a point used twice -------------------
LS = """\
/PROG  DEMO
/ATTR
OWNER\t\t= MNEDITOR;
COMMENT\t\t= "";
DEFAULT_GROUP\t= 1,*,*,*,*;
/MN
   1:  UTOOL_NUM=1 ;
   2:J P[1] 100% FINE    ;
   3:J P[2:above part] 50% CNT50    ;
   4:  DO[1]=ON ;
   5:J P[1] 100% FINE    ;
/POS
P[1]{
   GP1:
\tUF : 0, UT : 1,
\tJ1=     0.000 deg,\tJ2=   -30.000 deg,\tJ3=    30.000 deg,
\tJ4=     0.000 deg,\tJ5=    90.000 deg,\tJ6=     0.000 deg
};
P[2:"above part"]{
   GP1:
\tUF : 0, UT : 1,
\tJ1=    20.000 deg,\tJ2=   -10.000 deg,\tJ3=    20.000 deg,
\tJ4=     5.000 deg,\tJ5=    60.000 deg,\tJ6=    10.000 deg
};
/END
"""
LS_DEG = [[0, -30, 30, 0, 90, 0], [20, -10, 20, 5, 60, 10], [0, -30, 30, 0, 90, 0]]

# ---- URScript: a variable, an inline list, blend, a non-motion line ---------------------------
SCRIPT = """\
def pick():
  home = [0.0, -0.5, 0.5, 0.0, 1.5, 0.0]   # radians
  movej(home, a=1.4, v=1.05)
  movej([0.1, -0.2, 0.3, -0.1, 1.0, 0.2], a=1.2, v=0.8, r=0.02)
  set_digital_out(0, True)
  movej(home, 1.4, 1.05)
end
"""
SCRIPT_RAD = [[0.0, -0.5, 0.5, 0.0, 1.5, 0.0], [0.1, -0.2, 0.3, -0.1, 1.0, 0.2], [0.0, -0.5, 0.5, 0.0, 1.5, 0.0]]


def test_krl_reads_the_dat_points_the_inline_point_speeds_zones_and_tools(tmp_path):
    src = write(tmp_path, "WELD.src", KRL_SRC)
    write(tmp_path, "weld.DAT", KRL_DAT)  # the .dat is found whatever the case of its ending
    prog = programs.read(src)
    assert prog.maker == "krl" and prog.name == "WELD"
    np.testing.assert_allclose(prog.targets.degrees, KRL_DEG, atol=1e-12)
    assert [m.name for m in prog.moves] == ["XP1", "XP2", None]
    assert [m.speed for m in prog.moves] == ["100%", "50%", "50%"]
    assert [m.fine for m in prog.moves] == [True, False, True]
    assert prog.moves[1].zone == "C_PTP"
    assert prog.moves[0].tool == "TOOL_DATA[2]"
    assert prog.targets.lines == (line_of(KRL_SRC, "PTP XP1"), line_of(KRL_SRC, "PTP XP2"),
                                  line_of(KRL_SRC, "PTP {A1"))
    np.testing.assert_allclose(pathopt.read_program(src).q, np.radians(KRL_DEG), atol=1e-12)


def test_fanuc_reads_joint_points_speeds_fine_cnt_and_the_j23_option(tmp_path):
    f = write(tmp_path, "demo.ls", LS)
    prog = programs.read(f)
    assert prog.maker == "fanuc" and prog.name == "DEMO"
    np.testing.assert_allclose(prog.targets.degrees, LS_DEG, atol=1e-12)
    assert [m.speed for m in prog.moves] == ["100%", "50%", "100%"]
    assert [m.zone for m in prog.moves] == ["FINE", "CNT50", "FINE"]
    assert [m.fine for m in prog.moves] == [True, False, True]
    assert prog.moves[0].tool == "UT 1"
    assert prog.targets.lines[1] == line_of(LS, "J1=    20.000")
    # The pendant's J3 against the horizon: the model's J3 = J3 + J2.
    coupled = pathopt.read_program(f, j23=1.0)
    np.testing.assert_allclose(coupled.degrees[:, 2], [0.0, 10.0, 0.0], atol=1e-12)


def test_urscript_reads_radians_variables_positional_speeds_and_blends(tmp_path):
    f = write(tmp_path, "pick.script", SCRIPT)
    prog = programs.read(f)
    assert prog.maker == "urscript" and prog.name == "pick"
    np.testing.assert_allclose(prog.targets.q, SCRIPT_RAD, atol=1e-12)
    assert [m.name for m in prog.moves] == ["home", None, "home"]
    assert [m.speed for m in prog.moves] == ["a=1.4, v=1.05", "a=1.2, v=0.8", "a=1.4, v=1.05"]
    assert [m.zone for m in prog.moves] == [None, "r=0.02", None]
    assert prog.targets.lines == (2, 4, 2)


def test_rapid_program_keeps_speed_zone_and_tool(tmp_path):
    f = write(tmp_path, "cell.mod", """MODULE Cell
  CONST jointtarget jt10:=[[0,0,0,0,30,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget jt20:=[[10,-20,30,0,40,90],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  PERS tooldata tGun:=[TRUE,[[0,0,200],[1,0,0,0]],[2,[0,0,80],[1,0,0,0],0,0,0]];
  PROC rWeld()
    MoveAbsJ jt10\\NoEOffs, v500\\T:=2, fine, tGun;
    SetDO do1, 1;
    MoveAbsJ jt20, v1000, z50, tGun\\WObj:=wobj0;
  ENDPROC
ENDMODULE
""")
    prog = programs.read(f)
    assert (prog.maker, prog.name, prog.routine) == ("rapid", "Cell", "rWeld")
    assert [(m.name, m.speed, m.zone, m.fine, m.tool) for m in prog.moves] == [
        ("jt10", "v500\\T:=2", "fine", True, "tGun"), ("jt20", "v1000", "z50", False, "tGun")]
    assert prog.tool.name == "tGun" and prog.tool.xyz_m == (0.0, 0.0, 0.2)
    assert [m.optimisable for m in prog.moves] == [True, False]  # SetDO between them is fine


@pytest.mark.parametrize("name,text,expected", [
    ("c.src", KRL_SRC.replace("PTP XP2 C_PTP", "LIN_REL {X 10} C_DIS"), "c.src:19: LIN_REL: LIN_REL is a relative move"),
    ("c.src", KRL_SRC.replace("PTP XP2 C_PTP", "SPLINE"), "c.src:19: SPLINE: SPLINE: spline blocks are not read"),
    ("c.src", KRL_SRC.replace("PTP XP2 C_PTP", "CIRC XP1, XP2, CA 90"), "c.src:19: CIRC: CIRC with CA"),
    ("c.src", KRL_SRC.replace("PTP XP2 C_PTP", "LIN $POS_ACT"), "c.src:19: LIN: '$POS_ACT' is a system variable"),
    ("c.src", KRL_SRC.replace("PTP XP2 C_PTP", "PTP XP9"), "c.src:19: PTP: unknown point 'XP9'"),
    ("c.src", KRL_SRC.replace("A3 10, A4 0,", "A3 10,"), "c.src:22: inline point: malformed point: A4 missing"),
    ("c.src", KRL_SRC.replace("A2 -20.5", "A2 -2x"), "c.src:22: inline point: A2: not a number: '-2x'"),
    ("c.src", KRL_SRC.replace("PTP {A1 10, A2", "PTP {X 10, Y"), "c.src:22: inline point: unknown component X"),
    ("c.src", KRL_SRC.replace("PTP {A1 10, A2 -20.5, A3 10, A4 0, A5 30, A6 0}", "PTP {X 10, Y 0, Z 5}"),
     "c.src:22: inline point: malformed point: A, B, C missing"),
    ("c.ls", LS.replace("50% CNT50", "50% CNT50 Offset,PR[1]"), "c.ls:9: J: J P[2] with Offset"),
    ("c.ls", LS.replace("J P[2:above part] 50% CNT50", "C P[2:above part] 50% CNT50"), "c.ls:9: C: malformed move: C P[2] without the target"),
    ("c.ls", LS.replace("J P[2:above part]", "J P[7]"), "c.ls:9: J: unknown point P[7] (/POS has: P[1], P[2])"),
    ("c.ls", LS.replace("J P[2:above part]", "J PR[2]"), "c.ls:9: J: J PR[2]: a position register"),
    ("c.ls", LS.replace("J3=    20.000 deg", "J3=    20.000 mm"), "c.ls:22: P[2]: J3 in 'mm', the robot axes are in deg"),
    ("c.ls", LS.replace("J5=    60.000 deg,", ""), "c.ls:19: P[2]: malformed point P[2]: J5 missing"),
    ("c.ls", LS.replace("J2=   -10.000 deg", "J2=   -1O.000 deg"), "c.ls:22: P[2]: J2: not a number: '-1O.000'"),
    ("c.ls", LS.replace("\tUF : 0, UT : 1,\n\tJ1=    20", "\tUF : 0, UT : 1,\t\tCONFIG : 'N U T, 0, 0, 0',\n\tJ1=    20"),
     "c.ls:19: P[2]: malformed point P[2]: X, Y, Z, W, P, R missing"),
    ("c.script", SCRIPT.replace("movej([0.1", "servoj([0.1"), "c.script:4: servoj: servoj streams set-points"),
    ("c.script", SCRIPT.replace("movej([0.1, -0.2, 0.3, -0.1, 1.0, 0.2]", "movej(p[0.4, 0.1, 0.3, 0, 3.14]"),
     "c.script:4: movej: malformed pose: 5 values, expected 6"),
    ("c.script", SCRIPT.replace("movej(home, 1.4", "movej(away, 1.4"), "c.script:6: movej: unknown variable 'away'"),
    ("c.script", SCRIPT.replace("movej(home, 1.4", "movel(get_actual_tcp_pose(), 1.4"),
     "c.script:6: movel: 'get_actual_tcp_pose()' is not evaluated by pathopt"),
    ("c.script", SCRIPT.replace("0.3, -0.1, 1.0", "30, -10, 100"), "c.script:4: movej: joint 3 is 30, beyond ±2π"),
    ("c.script", SCRIPT.replace("[0.1, -0.2, 0.3, -0.1, 1.0, 0.2]", "[0.1, -0.2, 0.3]"),
     "c.script:4: movej: malformed joint position: 3 values, expected 6"),
])
def test_bad_programs_are_located_one_line_errors(tmp_path, run_cli, name, text, expected):
    f = write(tmp_path, name, text)
    if name.endswith(".src"):
        write(tmp_path, "c.dat", KRL_DAT)
    with pytest.raises(pathopt.Error) as e:
        programs.read(f)
    assert str(e.value).startswith(f"{tmp_path}/{expected}"), str(e.value)
    r = run_cli("length", f.name, "--json")
    assert_one_line_error(r, expected)
    assert r.stdout == ""


def test_krl_without_its_dat_and_moving_external_axes(tmp_path):
    src = write(tmp_path, "alone.src", KRL_SRC)
    with pytest.raises(pathopt.Error, match=r"alone.src:12: PTP: 'XP1' is declared in the .dat beside the program, "
                                            r"and there is none \(expected alone.dat"):
        programs.read(src)
    # Inline points alone need no .dat.
    inline = write(tmp_path, "inline.src", "DEF inline( )\nPTP {A1 0,A2 0,A3 0,A4 0,A5 0,A6 0}\n"
                                           "PTP {A1 10,A2 0,A3 0,A4 0,A5 0,A6 0} C_DIS\nEND\n")
    assert [m.zone for m in programs.read(inline).moves] == [None, "C_DIS"]
    src = write(tmp_path, "track.src", KRL_SRC)
    write(tmp_path, "track.dat", KRL_DAT.replace("A6 5.0,E1 0.0", "A6 5.0,E1 250.0"))
    with pytest.raises(pathopt.Error, match=r"track.src:19: XP2: external axis E 1 moves \(250 here, 0 at XP1\)"):
        programs.read(src)


def test_fanuc_external_group_that_moves(tmp_path):
    text = LS.replace("\tJ4=     5.000 deg,\tJ5=    60.000 deg,\tJ6=    10.000 deg\n",
                      "\tJ4=     5.000 deg,\tJ5=    60.000 deg,\tJ6=    10.000 deg\n   GP2:\n\tUF : 0, UT : 1,\n"
                      "\tJ1=   500.000 mm\n")
    text = text.replace("\tJ4=     0.000 deg,\tJ5=    90.000 deg,\tJ6=     0.000 deg\n",
                        "\tJ4=     0.000 deg,\tJ5=    90.000 deg,\tJ6=     0.000 deg\n   GP2:\n\tUF : 0, UT : 1,\n"
                        "\tJ1=     0.000 mm\n")
    f = write(tmp_path, "rail.ls", text)
    with pytest.raises(pathopt.Error, match=r"rail.ls:\d+: P\[2\]: external axis \(GP2\) 1 moves \(500 here"):
        programs.read(f)
    # The same rail standing still is read.
    still = write(tmp_path, "still.ls", text.replace("500.000 mm", "0.000 mm"))
    np.testing.assert_allclose(programs.read(still).targets.degrees, LS_DEG, atol=1e-12)


def test_cli_length_reads_every_maker_by_its_ending(tmp_path, run_cli):
    write(tmp_path, "WELD.src", KRL_SRC)
    write(tmp_path, "WELD.dat", KRL_DAT)
    write(tmp_path, "demo.ls", LS)
    write(tmp_path, "pick.script", SCRIPT)
    arm = pathopt.robot("irb140")
    for name, q in (("WELD.src", np.radians(KRL_DEG)), ("demo.ls", np.radians(LS_DEG)), ("pick.script", SCRIPT_RAD)):
        r = run_cli("length", name, "--interp", "linear", "--json")
        assert r.returncode == 0, r.stderr
        out = json.loads(r.stdout)
        expected = pathopt.tool_path_length(arm, np.asarray(q), "linear", 320).total
        assert out["total"] == pytest.approx(expected, rel=1e-12)
        assert out["targets"] == name


def test_a_robot_without_six_joints_is_refused(tmp_path):
    f = write(tmp_path, "pick.script", SCRIPT)
    planar = pathopt.Robot("planar", pathopt.DhConvention.Standard, [pathopt.DhJoint(0.5, 0.0, 0.0, 0.0)] * 2,
                           np.full(2, -np.pi), np.full(2, np.pi))
    with pytest.raises(pathopt.Error, match=r"pick.script: a URScript joint position holds 6 robot axes, robot "
                                            r"'planar' has 2 joints"):
        pathopt.read_program(f, planar)


def test_pathopt_run_takes_program_files_as_target_sets(tmp_path, run_cli):
    from pathopt.experiment import load_experiment, read_target_sets
    write(tmp_path, "WELD.src", KRL_SRC)
    write(tmp_path, "WELD.dat", KRL_DAT)
    write(tmp_path, "demo.ls", LS)
    write(tmp_path, "pick.script", SCRIPT)
    write(tmp_path, "cell.mod", "MODULE Cell\n  PROC main()\n"
                                "    MoveAbsJ [[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, fine, tool0;\n"
                                "    MoveAbsJ [[20,10,-10,5,40,10],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, z10, tool0;\n"
                                "    MoveAbsJ [[30,0,-20,0,50,0],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, fine, tool0;\n"
                                "  ENDPROC\nENDMODULE\n")
    [s] = read_target_sets(tmp_path / "demo.ls")
    assert s.id == "demo"
    np.testing.assert_allclose(s.targets.degrees, LS_DEG, atol=1e-12)
    exp = write(tmp_path, "exp.yaml", "robot: irb140\ntargets: [cell.mod, WELD.src, demo.ls, pick.script]\n"
                                      "methods:\n  - {name: sa, method: anneal, nodes: 2, density: 4, iterations: 3}\n"
                                      "seeds: [1]\noutput: out\n")
    e = load_experiment(exp)
    assert [s.id for s in e.sets] == ["cell", "WELD", "demo", "pick"]
    np.testing.assert_allclose(e.sets[3].targets.q, SCRIPT_RAD, atol=1e-12)
    r = run_cli("run", exp, "--workers", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    for sid in ("cell", "WELD", "demo", "pick"):
        assert (tmp_path / "out" / "results" / sid / "sa" / "summary.json").is_file(), sid


def test_pathopt_run_names_the_program_line_of_a_bad_set(tmp_path, run_cli):
    write(tmp_path, "bad.ls", LS.replace("J P[2:above part]", "J P[7]"))
    exp = write(tmp_path, "exp.yaml", "robot: irb140\ntargets: bad.ls\n"
                                      "methods:\n  - {name: sa, method: anneal, nodes: 2, density: 4, iterations: 3}\n")
    assert_one_line_error(run_cli("run", exp), "bad.ls:9: J: unknown point P[7] (/POS has: P[1], P[2])")


def test_a_degrees_file_that_looks_like_radians_is_warned_about(tmp_path, run_cli):
    from pathopt.targets import RadiansWarning
    rad = write(tmp_path, "rad.csv", "q1,q2,q3,q4,q5,q6\n0.1,-0.5,0.5,0,1.5,0\n0.3,-0.2,0.3,0.1,1.0,0.2\n")
    with pytest.warns(RadiansWarning, match=r"rad.csv: every joint value lies within ±2π \(largest \|value\| 1.5\): "
                                            r"this looks like radians"):
        pathopt.read_program(rad)
    r = run_cli("length", "rad.csv", "--json")
    assert r.returncode == 0
    assert r.stderr.splitlines() == [
        "pathopt: warning: rad.csv: every joint value lies within ±2π (largest |value| 1.5): this looks like radians, "
        "but the file is read as degrees (write degrees, or JSON targets with \"unit\": \"rad\")"]
    # The same in a RAPID module; not in URScript (radians by definition), nor JSON in "rad", nor degrees.
    write(tmp_path, "rad.mod", "MODULE M\n  PROC main()\n"
                               "    MoveAbsJ [[0.1,-0.5,0.5,0,1.5,0],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, fine, tool0;\n"
                               "    MoveAbsJ [[0.3,-0.2,0.3,0.1,1,0.2],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, fine, tool0;\n"
                               "  ENDPROC\nENDMODULE\n")
    assert "looks like radians" in run_cli("length", "rad.mod", "--json").stderr
    write(tmp_path, "pick.script", SCRIPT)
    write(tmp_path, "small.json", json.dumps({"unit": "rad", "targets": [[0.01] * 6, [0.02] * 6]}))
    write(tmp_path, "deg.csv", "q1,q2,q3,q4,q5,q6\n10,-30,30,0,90,0\n0.3,-0.2,0.3,0.1,1.0,0.2\n")
    for name in ("pick.script", "small.json", "deg.csv"):
        r = run_cli("length", name, "--json")
        assert r.returncode == 0 and r.stderr == "", (name, r.stderr)


def test_fanuc_j23_on_the_command_line_and_in_the_provenance(tmp_path, run_cli):
    f = write(tmp_path, "demo.ls", LS)
    plain = json.loads(run_cli("length", f, "--interp", "linear", "--json").stdout)
    proc = run_cli("length", f, "--interp", "linear", "--json", "--fanuc-j23", "1")
    assert proc.returncode == 0, proc.stderr
    coupled = json.loads(proc.stdout)
    assert coupled["total"] != plain["total"]  # J3 moved with J2: another path
    expected = pathopt.tool_path_length("irb140", pathopt.read_program(f, j23=1.0).q, "linear", 320)
    assert coupled["total"] == pytest.approx(expected.total, rel=1e-12)
    proc = run_cli("optimize", f, "--fanuc-j23", "1", "--maxeval", "100", "--nodes", "2", "--density", "6",
                   "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    source = json.loads((tmp_path / "o" / "summary.json").read_text())["source"]
    assert source["format"] == "fanuc" and source["options"] == {"j23": 1.0}
    csv = tmp_path / "t.csv"
    csv.write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n10,10,10,10,10,10\n")
    assert_one_line_error(run_cli("length", csv, "--fanuc-j23", "1"),
                          "t.csv: --fanuc-j23: only for FANUC TP programs (.ls)")
