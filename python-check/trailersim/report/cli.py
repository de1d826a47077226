"""Arguments of ``python -m trailersim report`` (no heavy imports: the main CLI builds its
parser from this without loading matplotlib)."""

from __future__ import annotations

import argparse

GROUPS = ["straight", "simple_turn", "zigzag", "straight_highway", "simple_turn_highway",
          "zigzag_highway", "cruise", "unloaded", "grade", "noisy", "accel_0_60", "accel_full", "wet"]
QUICK_GROUPS = ["simple_turn", "cruise", "accel_0_60"]


def add_arguments(p: argparse.ArgumentParser):
    p.add_argument("--out", default="out/report", help="output directory (default out/report)")
    p.add_argument("--quick", action="store_true",
                   help=f"a reduced set: {', '.join(QUICK_GROUPS)}, modes 0 and 4, coarse P_max search")
    p.add_argument("--scenarios", default=None,
                   help=f"comma-separated scenario groups (default all: {','.join(GROUPS)})")
    p.add_argument("--csv-interval", type=float, default=0.01,
                   help="CSV row interval [s] (default 0.01; 0 = every 1 ms step)")
    p.add_argument("--no-search", action="store_true", help="skip the P_max bisection")
