"""``ski-ocp study NAME SUBJECT``: a study that is a sweep of a problem its sport makes for the
subject (``Sport.studies``; e.g. ``hill-safety HILL``: the whole jump with the landing on a
hill over in-run speeds and uniform winds), run as ``ski-ocp sweep`` runs a problem file, its
studies written into the sweep's folder."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml

from ski_ocp.app.sports import study_of
from ski_ocp.app.sweep.run import run_sweep_cli


def cmd_study(args) -> int:
    """``ski-ocp study``: 0 every point solved, 1 some failed, 2 bad input (a bad subject:
    one line naming its file and field)."""
    data = study_of(args.study)(args.subject)
    with tempfile.TemporaryDirectory(prefix="ski-ocp-study-") as tmp:
        path = Path(tmp) / f"{data['name']}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        sweep_args = argparse.Namespace(
            problem=str(path), vary=None, set=args.set,
            out=args.out or str(Path("runs") / "sweeps" / data["name"]),
            workers=args.workers, scheduler=None, resume=args.resume,
            no_figures=args.no_figures, format=args.format, predictor="auto",
            quiet=args.quiet, json=getattr(args, "json", False))
        return run_sweep_cli(sweep_args)
