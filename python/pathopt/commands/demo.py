"""``pathopt demo``: the paper's set-1 baselines on both IRB140 presets, beside its Table 4."""
from __future__ import annotations

import argparse

from pathopt._core import Robot
from pathopt._data import paper_tables
from pathopt.targets import check_limits, default_targets
from pathopt.tool_path import tool_path_length


def add_parser(sub) -> None:
    """Register the command on the subparsers ``sub`` of the pathopt command line."""
    d = sub.add_parser("demo", help="the paper's set-1 baselines on both presets, beside its Table 4",
                       description="Linear, cubic and quintic joint interpolation of the paper's set-1 "
                                   "targets at densities 320 and 640 and the straight-line bound, on "
                                   "irb140 and irb140-paper, with the paper's Table 4 figures.")
    d.set_defaults(func=run)


_DEMO_PATHS = ("linear", "cubic", "quintic")
_DEMO_DENSITIES = (320, 640)


def run(args: argparse.Namespace) -> int:
    paper = paper_tables()["table4_convergence"]
    # The paper's "optimized" trajectory is linear joint interpolation (CONVENTIONS.md), but its
    # density counts samples per station interval (21 per segment), not per segment.
    paper_row = {"linear": "optimized", "cubic": "cubic", "quintic": "quintic"}
    targets = default_targets()
    print(f"Set 1 of the paper (Table 3, {len(targets)} targets, {targets.path}); "
          f"lengths of the TCP path in metres, density = samples per segment.")
    for name in ("irb140", "irb140-paper"):  # the IRB140 presets: set 1 is an IRB140 program
        arm = Robot.preset(name)
        check_limits(arm, targets)
        with_paper = name == "irb140-paper"
        what = ("the paper's Table 2 read as standard DH: the kinematics of its figures" if with_paper
                else "the real ABB IRB140: Table 2 read as modified DH")
        print()
        print(f"robot {name} ({what})")
        head = f"  {'path':<20} {'density':>7}  {'length [m]':>12}"
        if with_paper:
            head += f"  {'paper [m]':>13}  {'diff [m]':>9}"
        print(head + f"  {'limit viol. [deg]':>17}")
        bound = None
        for interp in _DEMO_PATHS:
            for density in _DEMO_DENSITIES:
                r = tool_path_length(arm, targets, interp, density)
                bound = r.straight_line_bound
                line = f"  {interp:<20} {density:>7}  {r.total:12.8f}"
                if with_paper:
                    figure = paper[paper_row[interp]][str(density)]
                    mark = "*" if interp == "linear" else " "
                    line += f"  {figure:12.8f}{mark}  {r.total - figure:+9.1e}"
                print(line + f"  {r.max_limit_violation_deg:17.2f}")
        line = f"  {'straight-line bound':<20} {'':>7}  {bound:12.8f}"
        print(line)
    print()
    print("* the paper's \"optimized\" row of Table 4: its best path is linear joint interpolation,")
    print("  which the paper samples per station interval (20 nodes, 21 intervals per segment).")
    print("Limit violation: how far the sampled path leaves the IRB140's joint limits between the targets")
    print("(the targets themselves are inside).")
    return 0


