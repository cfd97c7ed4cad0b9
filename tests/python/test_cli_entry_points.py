"""One use-case layer (pathopt.usecases) under every entry point: the command line, the Python API and a
task of ``pathopt run`` resolve the same robot and tool for one program, and get the same numbers."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import pathopt
from pathopt.cli import main
from pathopt.experiment import load_experiment
from pathopt.tasks import compute_task

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "programs"
#: A small deterministic search (under maxeval the result does not depend on the clock or the threads).
SEARCH = {"method": "nlopt:LD_LBFGS", "maxeval": 40, "nodes": 2, "density": 6, "global_starts": 2, "screen_evals": 10}
FLAGS = ["--method", "nlopt:LD_LBFGS", "--maxeval", "40", "--nodes", "2", "--density", "6", "--global-starts", "2",
         "--screen-evals", "10", "--quiet"]
#: What must agree bit for bit: the TCP, the path's figures and the program's own motion.
KEYS = ("tool", "tool_name", "tool_source", "length_m", "J", "cycle_time_s", "evaluations", "program_time_s",
        "program_length_m", "linear", "cubic", "straight_line_bound_m")


@pytest.fixture()
def program(tmp_path):
    """abb_pick.mod: Cartesian moves with the tooldata tGripper (150 mm) and a work object."""
    shutil.copy(EXAMPLES / "abb_pick.mod", tmp_path / "abb_pick.mod")
    return tmp_path / "abb_pick.mod"


def _cli(tmp_path, program, *extra):
    out = tmp_path / ("cli" + "".join(e.strip("-") for e in extra if e.startswith("--")))
    assert main(["optimize", str(program), "--out", str(out), *FLAGS, *extra]) == 0
    return json.loads((out / "summary.json").read_text())


def test_cli_python_api_and_a_run_task_give_one_robot_tool_and_result(tmp_path, program, capsys):
    cli = _cli(tmp_path, program)
    assert cli["tool_name"] == "tGripper" and cli["tool"]["xyz_mm"] == [0.0, 0.0, 150.0]
    api = pathopt.optimize_program(program, "irb140", **SEARCH).summary()
    exp = tmp_path / "exp.yaml"
    exp.write_text("robot: irb140\ntargets: [abb_pick.mod]\nmethods:\n  - {name: m, "
                   + ", ".join(f"{k}: {v}" for k, v in SEARCH.items()) + "}\nseeds: [1]\noutput: out\n")
    [task] = load_experiment(exp).tasks
    r = compute_task(task)
    assert r["status"] == "done"
    for key in KEYS:
        assert api[key] == cli[key], key
        assert r["summary"][key] == cli[key], key
    # the folder the task writes holds the same summary as the command line's
    task_summary = json.loads(r["files"]["summary.json"])
    assert task_summary["length_m"] == cli["length_m"] and task_summary["tool"] == cli["tool"]


def test_a_tool_given_replaces_the_programs_the_same_way_everywhere(tmp_path, program, capsys):
    cli = _cli(tmp_path, program, "--tool", "0,0,100")
    assert cli["tool"]["xyz_mm"] == [0.0, 0.0, 100.0] and cli["tool_name"] == "tool"
    run = pathopt.optimize_program(program, "irb140", tool=(0.0, 0.0, 0.1), out=tmp_path / "api", **SEARCH)
    api = json.loads((tmp_path / "api" / "summary.json").read_text())
    for key in KEYS:
        assert api[key] == cli[key], key
    np.testing.assert_array_equal(run.robot.tool_offset, [0.0, 0.0, 0.1])
    # the Python API's two steps (read_program with the tool, then optimize_path) are the same use case
    arm = pathopt.robot("irb140")
    targets = pathopt.read_program(program, arm, tool=(0.0, 0.0, 0.1))
    two_steps = pathopt.optimize_path(arm, targets, **SEARCH).summary()
    for key in KEYS:
        assert two_steps[key] == cli[key], key
    # the provenance of the source is recorded as by the command line (export rewrites the source from it)
    assert api["source"] == cli["source"] and api["robot_spec"] == cli["robot_spec"] == "irb140"
