"""``ski-ocp study``: the studies that are a sweep of a generated problem — ``hill-safety HILL``:
the whole jump with the landing on a hill (a shipped hill's name or a hill file) over in-run
speeds (the hill's v0 - 1.5 ... + 1.5 m/s by 0.5) and uniform winds (-2, 0, +2 m/s), each the
optimal jump, continued along its chains; the sweep's folder gets the hill-safety table and
figure (``ski_ocp.jumper.hill_safety``)."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml

from ski_ocp.app.sweep.run import run_sweep_cli
from ski_ocp.errors import InputError
from ski_ocp.jumper.hill_safety import study_problem
from ski_ocp.jumper.hills import load_profile
from ski_ocp.problems.hills import read_hill_file

STUDIES = ("hill-safety",)


def cmd_study(args) -> int:
    """``ski-ocp study hill-safety HILL``: 0 every point solved, 1 some failed, 2 bad input."""
    if args.study not in STUDIES:
        raise InputError(f"unknown study {args.study!r}; studies: {', '.join(STUDIES)}",
                         field="study")
    hill_file = read_hill_file(args.hill)        # a bad file: one line naming it, exit 2
    load_profile(args.hill)                      # and a bad certificate field
    v0 = hill_file.fields.get("v0")
    data = study_problem(args.hill, v0 if isinstance(v0, (int, float)) else None)
    with tempfile.TemporaryDirectory(prefix="ski-ocp-study-") as tmp:
        path = Path(tmp) / f"{data['name']}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        sweep_args = argparse.Namespace(
            problem=str(path), vary=None, set=args.set, out=args.out, workers=args.workers,
            scheduler=None, resume=args.resume, no_figures=args.no_figures,
            format=args.format, predictor="auto", quiet=args.quiet,
            json=getattr(args, "json", False))
        if sweep_args.out is None:
            sweep_args.out = str(Path("runs") / "sweeps" / data["name"])
        return run_sweep_cli(sweep_args)
