"""``pathopt reproduce [--out DIR]``: the paper's case study on set 1."""
from __future__ import annotations

import sys


def add_parser(sub) -> None:
    """Register the command on the subparsers ``sub`` of the pathopt command line."""
    rp = sub.add_parser("reproduce", help="the paper's case study on set 1: tables, figures, report.md",
                        description="Tables 4 and 6-12 and the figures of the paper's set-1 study on irb140-paper "
                                    "and irb140 (the paper's annealing and L-BFGS, 5 s), beside the paper's "
                                    "printed figures, into OUT/results, OUT/tables, OUT/figures and OUT/report.md.")
    rp.add_argument("--out", default="reproduction", help="output folder (default ./reproduction)")
    rp.set_defaults(func=run)


def run(args) -> int:
    """``pathopt reproduce [--out DIR]``."""
    from pathopt.reproduce import reproduce  # matplotlib and the report: loaded when the command runs
    try:
        report = reproduce(args.out, log=lambda m: print(f"  {m}", flush=True))
    except KeyboardInterrupt:
        print(f"pathopt: interrupted: the finished runs are in {args.out}/results/; the report was not (re)written",
              file=sys.stderr)
        return 130
    print(f"report: {report}")
    print(f"report: {report.with_suffix('.html')}")
    return 0

