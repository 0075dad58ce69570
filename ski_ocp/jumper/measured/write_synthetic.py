"""``python -m ski_ocp.jumper.measured.write_synthetic PATH [--noise-free] [--knee]``: write the
shipped synthetic film data (see ``docs/MEASURED_FLIGHTS.md``), byte for byte the same on every
run: a CSV, or with a PATH ending in ``.c3d`` the same film as a C3D file of markers (needs
ezc3d); ``--knee``: the five-link jumper's film (th1..th5, a knee marker)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ski_ocp.errors import InputError
from ski_ocp.jumper.measured.measurement import write_synthetic, write_synthetic_c3d


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m ski_ocp.jumper.measured.write_synthetic",
                                     description="Write the synthetic film data (a CSV, or "
                                     "a C3D file of markers for a PATH ending in .c3d).")
    parser.add_argument("path", metavar="PATH")
    parser.add_argument("--noise-free", action="store_true", help="without the noise")
    parser.add_argument("--knee", action="store_true",
                        help="the five-link jumper's film (with knees: th1..th5)")
    args = parser.parse_args(argv)
    write = write_synthetic_c3d if Path(args.path).suffix.lower() == ".c3d" else write_synthetic
    try:
        print(write(args.path, noise=not args.noise_free, knee=args.knee))
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
