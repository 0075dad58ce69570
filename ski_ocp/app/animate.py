"""``ski-ocp animate RESULT_DIR``: an animation of a saved result, drawn by the sport that
wrote it — the jumper's flight (``flight.gif``) or the skier's stroke (``stroke.gif``), and
an MP4 beside it when ffmpeg is installed. Reads the folder only; nothing is solved."""

from __future__ import annotations

import os
from pathlib import Path

from ski_ocp.errors import InputError
from ski_ocp.jumper.animation import animate_flight
from ski_ocp.results import store
from ski_ocp.skier.animation import animate_stroke

MAX_FRAMES = 400


def animation_name(summary) -> str:
    """The animation's file name in a result folder of this kind."""
    return "stroke.gif" if summary.get("kind") == "skier" else "flight.gif"


def trajectory_columns(summary) -> tuple[str, ...]:
    """The columns every figure and animation of a result of this kind draws from."""
    return ("t", "Rx1", "Rx3") if summary.get("kind") == "skier" else ("t", "x_cm", "x_ankle")


def _read(result_dir: Path):
    return store.load(result_dir, need=trajectory_columns)


def animate_result_dir(result_dir, *, frames: int = 80, dpi: int = 80,
                       mp4: bool = True) -> list[Path]:
    """Write the animation of a result folder into it; returns the files written.

    Parameters
    ----------
    result_dir : path-like
        A folder written by ``ski-ocp solve`` / ``simulate`` (``solution.json``,
        ``trajectory.csv``).
    frames : int
        Number of frames, evenly spaced in time (2 to 400; 60-100 keep a GIF near 1 MB).
    dpi : int
        Resolution [dots per inch] (40 to 200).
    mp4 : bool
        Also write an MP4 if ffmpeg is on the PATH.
    """
    result_dir = Path(result_dir)
    if not 2 <= int(frames) <= MAX_FRAMES:
        raise InputError(f"must be between 2 and {MAX_FRAMES}, got {frames}", field="--frames")
    if not 40 <= int(dpi) <= 200:
        raise InputError(f"must be between 40 and 200, got {dpi}", field="--dpi")
    summary, tr = _read(result_dir)
    path = result_dir / animation_name(summary)
    if summary.get("kind") == "skier":
        ref_file = result_dir / "reference_no_push.csv"
        ref = (store.read_columns(ref_file, ("t", "Rx1", "Rx3"),
                                  what="reference stroke")
               if os.path.lexists(ref_file) else None)
        return animate_stroke(summary, tr, ref, path, frames=frames, dpi=dpi, mp4=mp4)
    hill_file = result_dir / "hill.csv"
    hill = (store.read_columns(hill_file, ("x", "y"), what="hill profile")
            if os.path.lexists(hill_file) else None)
    return animate_flight(summary, tr, hill, path, frames=frames, dpi=dpi, mp4=mp4)
