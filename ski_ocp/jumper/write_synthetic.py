"""``python -m ski_ocp.jumper.write_synthetic PATH [--noise-free]``: write the shipped synthetic
film data (see ``docs/MEASURED_FLIGHTS.md``), byte for byte the same on every run."""

from __future__ import annotations

import argparse

from ski_ocp.jumper.measurement import write_synthetic


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m ski_ocp.jumper.write_synthetic",
                                     description="Write the synthetic film data.")
    parser.add_argument("path", metavar="PATH")
    parser.add_argument("--noise-free", action="store_true", help="without the noise")
    args = parser.parse_args(argv)
    print(write_synthetic(args.path, noise=not args.noise_free))


if __name__ == "__main__":
    main()
