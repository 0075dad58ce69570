"""``python -m ski_ocp.app.bench_sweep``: time one sweep serial with continuation, with 2
workers, and serial with every point cold (``results/sweeps/BENCH_SWEEP.md``). A module of its
own so that running it does not import the sweep module twice."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ski_ocp.app.sweep.run import bench_sweep


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m ski_ocp.app.bench_sweep",
                                 description="sweep benchmark (see bench_sweep)")
    ap.add_argument("--problem", default="hubbard1989-optimal")
    ap.add_argument("--vary", default="takeoff.vx=22:26:0.25")
    ap.add_argument("--set", action="append", default=None)
    ap.add_argument("--out", default="results/sweeps/bench")
    ap.add_argument("--report", default="results/sweeps/BENCH_SWEEP.md")
    a = ap.parse_args(argv)
    nums = bench_sweep(a.problem, a.vary, a.set, a.out, a.report)
    print(Path(a.report).read_text())
    return 0 if not any(nums["failed"].values()) else 1



if __name__ == "__main__":
    sys.exit(main())
