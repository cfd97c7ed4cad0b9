"""``pathopt view RESULT_DIR``: one offline HTML page of a result folder."""
from __future__ import annotations

import os

from pathopt.options import add_cell_options, add_command
from pathopt.view import view



def run(args) -> int:
    import contextlib
    from pathopt.result_folder import folder_lock, writes_into
    with folder_lock(args.result, "pathopt view") if writes_into(args.result, args.out) else contextlib.nullcontext():
        where = view(args.result, args.out, args.scene, tool_shape=args.tool_shape, package_paths=args.package_path)
    print(f"view: {where}")
    summary_file = os.path.join(args.result, "summary.json")
    if os.path.isfile(summary_file):  # the TCP the figures are of (one tool resolution, issue 19)
        import json
        from pathopt.programs import summary_tool_line
        try:
            line = summary_tool_line(json.load(open(summary_file, encoding="utf-8")))
        except ValueError:
            line = None
        if line:
            print(line)
    return 0


#: What ``pathopt view --help`` says the command does (argparse refills it).
DESCRIPTION = """\
Write one self-contained HTML page (works offline; plotly embedded) of a result folder of pathopt optimize:
the TCP paths in 3D (MoveJ, cubic, optimised) with the arm moved by a slider or played along the timed path,
joint angles, speeds and accelerations against their limits, per-segment lengths and cycle times, and a table
against MoveJ. Bad input: one line, exit 2."""


def add_parser(sub) -> None:
    """Register ``pathopt view`` on the subparsers ``sub`` of the pathopt command line."""
    v = add_command(sub, "view", help="one offline HTML page of a result folder: 3D paths, the arm, joints, segments",
                    description=DESCRIPTION)
    v.add_argument("result", metavar="RESULT_DIR", help="result folder (summary.json, stations.csv, samples.csv)")
    v.add_argument("--out", default=None, help="HTML file to write (default RESULT_DIR/view.html)")
    v.add_argument("--no-manifest", action="store_true",
                   help="read a folder without manifest.json, with every content check (default: refused)")
    add_cell_options(v, search=False)  # --scene (default: the run's own), --tool-shape, --package-path
    v.set_defaults(func=run)
