"""``pathopt export RESULT_DIR``: a result folder as a robot program, CSV samples or JSON."""
from __future__ import annotations

import contextlib
import sys

from pathopt.export import FORMATS, export, peek_summary, source_maker



def add_parser(sub) -> None:
    """Register ``pathopt export`` on the argparse subparsers ``sub``."""
    e = sub.add_parser("export", help="a result folder as a robot program (RAPID, KRL, FANUC TP, URScript), "
                                      "CSV samples or JSON",
                       description="Write the optimised path of a result folder (pathopt optimize --out) as a "
                                   "robot program in its controller's own form (one joint point per station, "
                                   "joint moves through them: the program's own names, speed, zone and tool at "
                                   "its targets when summary.json names the unchanged source program, the "
                                   "nodes flying by), the sampled joint path as CSV, or a JSON description "
                                   "(stations, spline, metrics). Degrees (URScript: radians). A result no "
                                   "shorter than the program's own motion, or slower than it (cycle_time_vs_program "
                                   "above 100.0 %), is refused without --force.")
    e.add_argument("result", metavar="RESULT_DIR", help="folder with stations.csv, samples.csv, summary.json")
    e.add_argument("--format", default=None, choices=list(FORMATS),
                   help="default: the source program's own format, written as the source rewritten (every line "
                        "kept, the optimised segments' nodes added); another maker's format is a motion-only "
                        "conversion; rapid when the result has no source program; csv or json")
    e.add_argument("--out", default=None,
                   help="output file (default: in RESULT_DIR, named after the program; path_samples.csv, path.json)")
    e.add_argument("--motion-only", action="store_true",
                   help="a new program of the joint path only (the stations as joint moves), also in the source's "
                        "own format: no I/O, logic or Cartesian moves of the source")
    e.add_argument("--force", action="store_true",
                   help="export even a result no shorter or slower than the program's own motion")
    e.add_argument("--prefix", default=None,
                   help="station names: PREFIX + target number, nodes PREFIX<n>_<k> (default: the program's "
                        "names, else po)")
    e.add_argument("--name", default=None, help="KRL/FANUC/URScript program name (default: the source's + _opt)")
    e.add_argument("--pace", default="speed", choices=("speed", "time"),
                   help="speed: the program's speeds (default); time: each move's duration from the time law "
                        "(RAPID \\T, URScript t=, a KRL comment)")
    e.add_argument("--speed", default=None, help="RAPID speeddata where the program gives none (default v1000)")
    e.add_argument("--zone", default=None, help="RAPID zonedata at the nodes where the path gives none (default z10; "
                   "with the robot known each node's zone is derived from the path: within 1 mm of it, at most half "
                   "of each neighbouring move)")
    e.add_argument("--tool", default=None, help="RAPID tooldata where the program gives none (default tool0)")
    e.add_argument("--module", default=None, help="RAPID module name (default: the program's + Opt, or PathoptPath)")
    e.add_argument("--proc", default=None, help="RAPID PROC name (default: the program's)")
    e.add_argument("--no-manifest", action="store_true",
                   help="read a folder without manifest.json (written by hand or an old pathopt), with every "
                        "content check (default: refused)")
    e.set_defaults(func=run)


def run(args) -> int:
    from pathopt.result_folder import folder_lock, writes_into
    options = {k: getattr(args, k) for k in ("speed", "zone", "tool", "module", "proc")
               if getattr(args, k) is not None}
    with folder_lock(args.result, "pathopt export") if writes_into(args.result, args.out) else contextlib.nullcontext():
        target = export(args.result, args.format, args.out, force=args.force, prefix=args.prefix, name=args.name,
                        pace=args.pace == "time", motion_only=args.motion_only,
                        warn=lambda m: print(f"pathopt: warning: {m}", file=sys.stderr), **options)
    how = args.format
    maker = source_maker(peek_summary(args.result))
    if maker is not None and not args.motion_only and args.format in (None, maker):
        how = "the source rewritten: every line as written, the optimised segments' nodes added"
    print(f"wrote {target} ({how})")
    from pathopt.programs import summary_tool_line
    line = summary_tool_line(peek_summary(args.result))
    if line:
        print(line)
    return 0
