"""What the random-set benchmarks (``bench-bend-random.py``, ``bench-cycle-random.py``) share: their
command line (sets, budget, seed) and the seeded random sets of six targets inside the joint limits
(10 % to 90 % of each range) on both presets."""
import argparse
from typing import Dict, Iterator, Tuple

import numpy as np

import pathopt

#: The presets every set is drawn for, in this order (one random stream across both).
PRESETS = ("irb140", "irb140-paper")


def parser(doc: str, maxtime: float, seed: int) -> argparse.ArgumentParser:
    """The command line of a random-set benchmark: --sets, --maxtime [s] (default ``maxtime``),
    --maxeval, --seed (default ``seed``)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--sets", type=int, default=4, help="random sets per preset (default 4)")
    ap.add_argument("--maxtime", type=float, default=maxtime, help=f"budget per run [s] (default {maxtime:g})")
    ap.add_argument("--maxeval", type=int, default=0, help="evaluation budget per run instead (default 0: off)")
    ap.add_argument("--seed", type=int, default=seed, help=f"seed of the target sets (default {seed})")
    return ap


def budget(args: argparse.Namespace) -> Dict[str, object]:
    """``maxeval`` when one is given, else ``maxtime``: the budget of every run."""
    return dict(maxeval=args.maxeval) if args.maxeval > 0 else dict(maxtime=args.maxtime)


def random_sets(sets: int, seed: int) -> Iterator[Tuple[str, pathopt.Robot, int, np.ndarray]]:
    """(preset, robot, set number, 6 x dof targets [rad]) for ``sets`` sets per preset, seeded."""
    rng = np.random.default_rng(seed)
    for preset in PRESETS:
        arm = pathopt.robot(preset)
        lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
        for k in range(sets):
            yield preset, arm, k, lo + (hi - lo) * (0.1 + 0.8 * rng.random((6, arm.dof)))
