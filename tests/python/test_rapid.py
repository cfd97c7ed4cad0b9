"""Robot programs in: ABB RAPID modules and JSON targets through pathopt.read_program."""
import json

import numpy as np
import pytest

import pathopt
import program_texts
from pathopt.programs.rapid import parse as parse_rapid
from program_texts import line_of

EXT = "[9E9,9E9,9E9,9E9,9E9,9E9]"

# Comments, %%% header, PERS/CONST/VAR, 9E9 spellings, a declaration over three lines, lower-case
# keywords, an inline target, a switch before the target, IF blocks, data after the PROC.
MAIN = """\
%%%
  VERSION:1
  LANGUAGE:ENGLISH
%%%
MODULE Cell1 (SYSMODULE)
  ! A hand-written program: three named targets and one inline
  CONST jointtarget home := [[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]]; ! home
  PERS jointtarget p20 := [[10, -20.5, 30, 0, -1.5E-3, 90],
                           [9E+09, 9E+09, 9e9,
                            9e+9, 9000000000, 9.0E9]];
  const robtarget pick := [[500,0,600],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  VAR num count := 0;
  TASK PERS tooldata gripper := [TRUE,[[0,0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];

  PROC main()
    ! MoveAbsJ commented, p99, v100, fine, tool0;
    MoveAbsJ home\\NoEOffs, v1000, fine, tool0;
    IF count > 0 THEN
      moveabsj P20, v1000, z10, gripper;   ! names are case-insensitive
    ENDIF
    MoveAbsJ \\Conc, [[5,5,5,5,5,5],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, z10, tool0\\WObj:=wobj0;
    MoveAbsJ later, v1000, fine, tool0;
    count := count + 1;
  ENDPROC

  PROC other()
    MoveAbsJ p20, v1000, fine, tool0;
    MoveAbsJ home, v1000, fine, tool0;
  ENDPROC

  local VAR jointtarget later := [[-1,-2,-3,-4,-5,-6],[9E9,9E9,9E9,9E9,9E9,9E9]];
ENDMODULE
"""

DEG = {"home": [0, 0, 0, 0, 30, 0], "p20": [10, -20.5, 30, 0, -1.5e-3, 90], "inline": [5] * 6,
       "later": [-1, -2, -3, -4, -5, -6]}


def write(tmp_path, text, name="prog.mod"):
    return program_texts.write(tmp_path, name, text)


def test_moveabsj_in_program_order_with_degrees_lines_and_names(tmp_path):
    f = write(tmp_path, MAIN)
    t = pathopt.read_program(f, pathopt.robot("irb140"))
    assert isinstance(t, pathopt.Targets)
    assert t.joints == ("q1", "q2", "q3", "q4", "q5", "q6")
    assert t.names == ("home", "P20", "t3", "later")  # the targets' names as the moves write them; t3 is inline
    assert t.path == str(f)
    expected = np.array([DEG["home"], DEG["p20"], DEG["inline"], DEG["later"]], dtype=float)
    np.testing.assert_allclose(t.degrees, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(t.q, np.radians(expected), rtol=0, atol=1e-15)
    # each target's line is where its numbers are written: the declaration, or the inline MoveAbsJ
    assert t.lines == (line_of(MAIN, "jointtarget home"), line_of(MAIN, "jointtarget p20"),
                       line_of(MAIN, "MoveAbsJ \\Conc"), line_of(MAIN, "jointtarget later"))
    p = parse_rapid(MAIN, "prog.mod")
    assert p.name == "Cell1" and p.routine == "main"
    assert tuple(m.name for m in p.moves) == ("home", "P20", None, "later")
    assert tuple(m.move_line for m in p.moves) == (line_of(MAIN, "home\\NoEOffs"), line_of(MAIN, "moveabsj P20"),
                            line_of(MAIN, "MoveAbsJ \\Conc"), line_of(MAIN, "MoveAbsJ later"))


def test_a_named_proc(tmp_path):
    t = pathopt.read_program(write(tmp_path, MAIN), proc="OTHER")
    np.testing.assert_allclose(t.degrees, [DEG["p20"], DEG["home"]], atol=1e-12)
    with pytest.raises(pathopt.InputError, match=r"proc: no PROC named 'nope' \(the module has: main, other\)"):
        pathopt.read_program(write(tmp_path, MAIN), proc="nope")


def test_without_moveabsj_the_declarations_in_order(tmp_path):
    text = f"""MODULE Decl
  PERS jointtarget b := [[1,2,3,4,5,6],{EXT}];
  CONST jointtarget a := [[7,8,9,10,11,12],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget row{{2}} := [[[1,1,1,1,1,1],{EXT}],
                                 [[2,2,2,2,2,2],{EXT}]];
  PROC main()
    WaitTime 1;
  ENDPROC
ENDMODULE
"""
    f = write(tmp_path, text, "decl.prg")
    t = pathopt.read_program(f)
    np.testing.assert_allclose(t.degrees, [[1, 2, 3, 4, 5, 6], [7, 8, 9, 10, 11, 12], [1] * 6, [2] * 6],
                               atol=1e-12)
    assert t.lines == (2, 3, 4, 5)
    p = parse_rapid(text)
    assert p.routine is None and tuple(m.name for m in p.moves) == ("b", "a", "row{1}", "row{2}")


def test_array_elements_and_modx(tmp_path):
    text = f"""module Arr
  CONST jointtarget path{{3}} := [[[1,0,0,0,0,0],{EXT}],[[2,0,0,0,0,0],{EXT}],[[3,0,0,0,0,0],{EXT}]];
  proc main()
    MoveAbsJ path{{3}}, v100, fine, tool0;
    MoveAbsJ path{{1}}\\NoEOffs, v100, fine, tool0;
  endproc
endmodule
"""
    t = pathopt.read_program(write(tmp_path, text, "arr.modx"))
    np.testing.assert_allclose(t.degrees[:, 0], [3, 1], atol=1e-12)


def test_crlf_and_latin1_comments(tmp_path):
    text = MAIN.replace("A hand-written", "Réglage du robot").replace("\n", "\r\n")
    f = tmp_path / "win.mod"
    f.write_bytes(text.encode("latin-1"))
    t = pathopt.read_program(f)
    assert len(t) == 4 and t.lines[0] == line_of(MAIN, "jointtarget home")


def errors(tmp_path, text, name="bad.mod", **kw):
    f = write(tmp_path, text, name)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.read_program(f, **kw)
    return str(info.value), str(f)


def module(body, data=""):
    return f"MODULE M\n{data}  PROC main()\n{body}  ENDPROC\nENDMODULE\n"


HOME = f"  CONST jointtarget home := [[0,0,0,0,30,0],{EXT}];\n"


def test_unknown_target_name_names_its_line(tmp_path):
    text = module("    MoveAbsJ home, v100, fine, tool0;\n    MoveAbsJ hom, v100, fine, tool0;\n", HOME)
    msg, f = errors(tmp_path, text)
    assert msg.startswith(f"{f}:5: MoveAbsJ: unknown jointtarget 'hom'"), msg
    assert "home" in msg  # the declared ones are listed


def test_cartesian_robtargets_need_the_robot(tmp_path):
    # Cartesian moves are read now (issue 19): without a robot there is no inverse kinematics, which the
    # error says at the robtarget's numbers
    data = "  CONST robtarget p10 := [[500,0,600],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n"
    msg, f = errors(tmp_path, module("    MoveJ p10, v1000, z50, tool0;\n    MoveL p10, v100, fine, tool0;\n",
                                     data))
    assert msg.startswith(f"{f}:2: p10: a robtarget needs the robot"), msg
    # a motion instruction whose stop point is not written is refused at its line
    msg, f = errors(tmp_path, module("    MoveAbsJ home, v100, fine, tool0;\n    SearchL di1, sp, p10, v100, tool0;\n",
                                     HOME + data))
    assert msg.startswith(f"{f}:6: SearchL: ") and "stop point" in msg, msg


@pytest.mark.parametrize("decl, where", [
    ("[[0,0,0,0,30],[9E9,9E9,9E9,9E9,9E9,9E9]]", "5 robot axes, expected 6"),
    ("[[0,0,0,0,30,0],[9E9,9E9,9E9]]", "3 external axes, expected 6"),
    ("[[0,0,0,0,30,0]]", "malformed jointtarget"),
    ("[[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]", "malformed"),
    ("[[0,0,0,0,30 0],[9E9,9E9,9E9,9E9,9E9,9E9]]", "non-numeric value near '0'"),
])
def test_malformed_declarations(tmp_path, decl, where):
    text = f"MODULE M\n  ! c\n  CONST jointtarget j1 :=\n    {decl};\nENDMODULE\n"
    msg, f = errors(tmp_path, text)
    assert msg.startswith(f"{f}:") and "j1: " in msg and where in msg, msg
    line = int(msg[len(f) + 1:].split(":")[0])
    assert line in (3, 4)


def test_non_numeric_value_names_its_line(tmp_path):
    text = f"MODULE M\n  CONST jointtarget j1 := [[0,0,0,0,30,0],\n    {EXT}];\n" \
           f"  CONST jointtarget j2 := [[0,0,\n    ninety,0,30,0],{EXT}];\nENDMODULE\n"
    msg, f = errors(tmp_path, text)
    assert msg == f"{f}:5: j2: non-numeric value 'ninety' (expected a joint angle in degrees)", msg


def test_external_axes_other_than_9e9_are_an_error_or_ignored(tmp_path):
    text = module("    MoveAbsJ home, v100, fine, tool0;\n    MoveAbsJ track, v100, fine, tool0;\n",
                  HOME + "  CONST jointtarget track := [[1,2,3,4,5,6],[1250,9E9,9E9,9E9,9E9,9E9]];\n")
    msg, f = errors(tmp_path, text)
    assert msg.startswith(f"{f}:3: track: external axis e1 is 1250, not 9E9"), msg
    t = pathopt.read_program(write(tmp_path, text, "ok.mod"), external_axes="ignore")
    np.testing.assert_allclose(t.degrees, [DEG["home"], [1, 2, 3, 4, 5, 6]], atol=1e-12)


@pytest.mark.parametrize("text, needle", [
    ("", "empty module"),
    ("! only a comment\n", "empty module"),
    ("MODULE Empty\nENDMODULE\n", "no targets"),
    (module("    WaitTime 1;\n"), "no targets"),
])
def test_empty_modules(tmp_path, text, needle):
    msg, f = errors(tmp_path, text)
    assert msg.startswith(f"{f}") and needle in msg, msg


def test_one_target_and_robot_checks(tmp_path):
    msg, f = errors(tmp_path, module("    MoveAbsJ home, v100, fine, tool0;\n", HOME))
    assert msg.startswith(f"{f}:2: targets: 1 target, a path needs at least two"), msg
    text = module("    MoveAbsJ home, v100, fine, tool0;\n    MoveAbsJ home, v100, fine, tool0;\n", HOME)
    planar = pathopt.Robot("planar", pathopt.DhConvention.Standard, [pathopt.DhJoint(0.5, 0.0, 0.0, 0.0)] * 2,
                           np.full(2, -np.pi), np.full(2, np.pi))
    msg, f = errors(tmp_path, text, robot=planar)
    assert msg == f"{f}: a RAPID jointtarget holds 6 robot axes, robot 'planar' has 2 joints", msg


def test_check_limits_names_the_rapid_line(tmp_path):
    text = module("    MoveAbsJ home, v100, fine, tool0;\n    MoveAbsJ far, v100, fine, tool0;\n",
                  HOME + f"  CONST jointtarget far := [[0,0,0,0,-116.5,0],{EXT}];\n")
    f = write(tmp_path, text)
    arm = pathopt.robot("irb140")
    t = pathopt.read_program(f, arm)
    with pytest.raises(pathopt.InputError, match=rf"^{f}:3: q5: -116.5 deg is outside the joint limits"):
        pathopt.check_limits(arm, t)


def test_moveabsj_needs_a_name_or_a_literal(tmp_path):
    msg, f = errors(tmp_path, module("    MoveAbsJ CalcJointT(p10, tool0), v100, fine, tool0;\n"))
    assert msg.startswith(f"{f}:3: MoveAbsJ: expected a jointtarget name or [[j1,...,j6],[e1,...,e6]]"), msg


# --------------------------------------------------------------------------------------------
# JSON targets

def test_json_targets_in_degrees_and_radians(tmp_path):
    text = '{\n  "joints": ["q1", "q2", "q3"],\n  "unit": "deg",\n  "targets": [\n' \
           '    [10, -20.5, 30],\n\n    [1e1, 0, 359.5]\n  ]\n}\n'
    f = write(tmp_path, text, "t.json")
    t = pathopt.read_program(f)
    np.testing.assert_allclose(t.degrees, [[10, -20.5, 30], [10, 0, 359.5]], atol=1e-12)
    assert t.joints == ("q1", "q2", "q3") and t.path == str(f)
    assert t.lines == (5, 7)   # the line where each target's list starts
    f2 = write(tmp_path, '{"unit": "rad",\n "targets": [[0.5, 1],\n  [1.5, 2]]}', "r.json")
    t2 = pathopt.read_program(f2)
    np.testing.assert_allclose(t2.q, [[0.5, 1], [1.5, 2]], rtol=0, atol=0)
    assert t2.joints == ("q1", "q2") and t2.lines == (2, 3)


@pytest.mark.parametrize("text, expected", [
    ('{"unit": "deg", "targets": [[1,2],\n [3, "x"]]}', ":2: targets[1][1]: not a number: \"x\""),
    ('{"unit": "deg", "targets": [[1,2],\n [3]]}', ":2: targets[1]: 1 joint angles, targets[0] has 2"),
    ('{"unit": "deg", "targets": [[1,2]]}', ":1: targets: 1 target, a path needs at least two"),
    ('{"targets": [[1,2],[3,4]]}', ":1: unit: missing key \"unit\""),
    ('{"unit": "degrees", "targets": [[1,2],[3,4]]}', ":1: unit: expected \"deg\" or \"rad\""),
    ('{"unit": "deg"}', ":1: targets: missing key \"targets\""),
    ('[1, 2]', ":1: expected a JSON object"),
    ('{"unit": "deg",\n "targets": [[1,2],[3,4]\n', ":3: invalid JSON"),
    ('{"unit": "deg", "targets": [[1,true],[3,4]]}', ":1: targets[0][1]: not a number: true"),
    ('{"unit": "deg", "targets": [[1,NaN],[3,4]]}', ":1: targets[0][1]: not a finite number"),
    ('{"unit": "deg", "joints": ["q1","q3"], "targets": [[1,2],[3,4]]}', ":1: joints[1]: \"q3\", expected \"q2\""),
    ('{"unit": "deg", "joints": ["a","b","c"], "targets": [[1,2],[3,4]]}', ":1: targets[0]: 2 joint angles, "
                                                                            "\"joints\" has 3"),
])
def test_json_errors_name_file_line_and_json_path(tmp_path, text, expected):
    f = write(tmp_path, text, "bad.json")
    with pytest.raises(pathopt.InputError) as info:
        pathopt.read_program(f)
    assert str(info.value).startswith(f"{f}{expected}"), str(info.value)


def test_json_joint_count_against_the_robot(tmp_path):
    f = write(tmp_path, '{"unit": "deg", "targets": [[1,2],[3,4]]}', "two.json")
    with pytest.raises(pathopt.InputError, match=r"targets: 2 joints, robot 'irb140' has 6"):
        pathopt.read_program(f, pathopt.robot("irb140"))


def test_read_program_dispatch_and_csv_unchanged(tmp_path):
    csv_text = "q1,q2\n1,2\n3,4\n"
    for name in ("t.csv", "t.txt"):
        t = pathopt.read_program(write(tmp_path, csv_text, name))
        np.testing.assert_allclose(t.degrees, [[1, 2], [3, 4]])
        assert t.lines == (2, 3)
    with pytest.raises(pathopt.InputError, match="absent.mod: cannot read program"):
        pathopt.read_program(tmp_path / "absent.mod")
    with pytest.raises(pathopt.InputError, match="apply to robot programs only"):
        pathopt.read_program(write(tmp_path, csv_text, "u.csv"), proc="main")


def test_cli_length_and_optimize_read_rapid_and_json(run_cli, tmp_path):
    f = write(tmp_path, MAIN)
    proc = run_cli("length", f, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["segments"]) == 3 and data["targets"] == str(f)
    j = write(tmp_path, json.dumps({"unit": "deg", "targets": [DEG["home"], DEG["p20"], DEG["later"]]}), "t.json")
    proc = run_cli("optimize", j, "--method", "anneal", "--iterations", "1", "--nodes", "2", "--density", "4",
                   "--out", tmp_path / "res", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "res" / "stations.csv").is_file()
    bad = write(tmp_path, module("    MoveL p1, v100, fine, tool0;\n"), "cart.mod")
    proc = run_cli("length", bad)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.splitlines() == [proc.stderr.strip()]
    assert proc.stderr.startswith(f"pathopt: error: {bad}:3: MoveL: unknown robtarget 'p1'"), proc.stderr


def test_trap_and_func_bodies_are_not_the_program(tmp_path):
    text = f"""MODULE M
  CONST jointtarget a := [[1,0,0,0,0,0],{EXT}];
  CONST jointtarget b := [[2,0,0,0,0,0],{EXT}];
  TRAP on_stop
    MoveAbsJ b, v100, fine, tool0;
  ENDTRAP
  FUNC num twice(num x)
    RETURN 2 * x;
  ENDFUNC
  PROC main()
    TPWrite "go! now";
    MoveAbsJ a, v100, fine, tool0;
    MoveAbsJ b, v100, fine, tool0;
    MoveAbsJ a, v100, fine, tool0;
  ENDPROC
ENDMODULE
"""
    p = parse_rapid(text)
    assert p.routine == "main" and tuple(m.name for m in p.moves) == ("a", "b", "a")
    np.testing.assert_allclose(p.targets.degrees[:, 0], [1, 2, 1], atol=1e-12)


TOOL_MODULE = """MODULE Weld
  PERS tooldata tGripper:=[TRUE,[[10,-20,150],[0.7071068,0,0,0.7071068]],[1,[0,0,50],[1,0,0,0],0,0,0]];
  PERS tooldata tFixed:=[FALSE,[[0,0,100],[1,0,0,0]],[1,[0,0,50],[1,0,0,0],0,0,0]];
  CONST jointtarget a:=[[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST jointtarget b:=[[40,10,-20,30,-40,50],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST jointtarget c:=[[-30,20,10,-60,20,-90],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC weld()
    MoveAbsJ a\\NoEOffs, v1000, fine, TOOL;
    MoveAbsJ b\\NoEOffs, v1000, z10, TOOL;
    MoveAbsJ c\\NoEOffs, v1000, fine, TOOL;
  ENDPROC
ENDMODULE
"""


def test_the_modules_tooldata_is_the_tcp(tmp_path, run_cli):
    import json
    mod = tmp_path / "weld.mod"
    mod.write_text(TOOL_MODULE.replace("TOOL", "tGripper"))
    tool = parse_rapid(mod.read_text(), str(mod)).tool
    assert tool.name == "tGripper" and tool.xyz_m == pytest.approx((0.010, -0.020, 0.150), abs=1e-15)
    assert tool.source == "tooldata tGripper, line 2"
    np.testing.assert_allclose(tool.tool(), [0.01, -0.02, 0.15, 0.0, 0.0, np.pi / 2], atol=1e-6)  # 90 deg about z
    csv = tmp_path / "weld.csv"
    csv.write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,30,0\n40,10,-20,30,-40,50\n-30,20,10,-60,20,-90\n")
    from_module = json.loads(run_cli("length", mod, "--json", "--interp", "cubic").stdout)
    from_flag = json.loads(run_cli("length", csv, "--json", "--tool", "10,-20,150,0,0,90", "--interp", "cubic").stdout)
    flange = json.loads(run_cli("length", csv, "--json", "--interp", "cubic").stdout)
    assert from_module["tool_name"] == "tGripper"
    assert from_module["total"] == pytest.approx(from_flag["total"], rel=1e-9) != flange["total"]
    # --tool wins over the module's tool; tool0 or an undeclared tool leave the flange
    assert json.loads(run_cli("length", mod, "--json", "--tool", "0,0,0", "--interp", "cubic").stdout)["total"] == \
        pytest.approx(flange["total"], rel=1e-12)
    mod.write_text(TOOL_MODULE.replace("TOOL", "tool0"))
    assert json.loads(run_cli("length", mod, "--json", "--interp", "cubic").stdout)["total"] == \
        pytest.approx(flange["total"], rel=1e-12)


def test_a_stationary_tool_or_two_tools_are_refused(tmp_path, run_cli):
    from cli_checks import assert_one_line_error
    mod = tmp_path / "weld.mod"
    mod.write_text(TOOL_MODULE.replace("TOOL", "tFixed"))
    assert_one_line_error(run_cli("length", mod), "weld.mod:3: tFixed: tooldata tFixed is a stationary tool")
    mod.write_text(TOOL_MODULE.replace("TOOL", "tGripper").replace("fine, tGripper;\n  ENDPROC",
                                                                   "fine, tFixed;\n  ENDPROC"))
    assert_one_line_error(run_cli("length", mod), "the moves use two tools, tGripper and tFixed")
    mod.write_text(TOOL_MODULE.replace("TOOL", "tGripper").replace("[[10,-20,150],", "[[10,-20],"))
    assert_one_line_error(run_cli("length", mod), "weld.mod:2: tGripper: malformed tooldata")
