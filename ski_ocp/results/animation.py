"""Writing animations of a figure without pyplot: a GIF always (Pillow, which comes with
matplotlib), an MP4 when an ``ffmpeg`` executable is on the PATH. Each file is written under a
temporary name and renamed into place, so an interrupted run leaves no half-written file."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from matplotlib.animation import FFMpegWriter, PillowWriter

# browsers show GIF frames shorter than 20 ms at 100 ms, so faster clips play in slow motion
MAX_GIF_FPS = 25.0


def playback_fps(duration: float, frames: int) -> tuple[float, float]:
    """(frames per second, slow-motion factor) for ``frames`` spread over ``duration`` [s]:
    real time where a GIF can show it, else the fastest rate it can and the factor > 1."""
    real = (frames - 1) / duration if duration > 0 else MAX_GIF_FPS
    fps = min(real, MAX_GIF_FPS)
    return fps, real / fps


def ffmpeg_available() -> bool:
    """True if an ``ffmpeg`` executable is on the PATH (needed for MP4 only)."""
    return shutil.which("ffmpeg") is not None


def _write(writer, fig, update, frames: int, path: Path, dpi: int) -> Path:
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        with writer.saving(fig, str(tmp), dpi):
            for i in range(frames):
                update(i)
                writer.grab_frame()
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_animation(fig, update, frames: int, path, *, fps: float, dpi: int = 80,
                    mp4: bool = True) -> list[Path]:
    """Render ``frames`` frames (``update(i)`` redraws frame i) into ``path`` (a .gif) and,
    if ``mp4`` and ffmpeg is present, into the same name with .mp4; returns the files.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    update : callable
        ``update(i)`` sets the artists for frame ``i``, 0 <= i < frames.
    frames : int
    path : path-like
        The GIF file.
    fps : float
        Playback rate [frames per second].
    dpi : int
        Resolution [dots per inch]; the pixel size is the figure size times dpi.
    mp4 : bool
        Also write an MP4 (skipped, without error, when ffmpeg is absent).
    """
    path = Path(path)
    written = [_write(PillowWriter(fps=fps), fig, update, frames, path, dpi)]
    if mp4 and ffmpeg_available():
        written.append(_write(FFMpegWriter(fps=fps, codec="libx264",
                                           extra_args=["-pix_fmt", "yuv420p"]),
                              fig, update, frames, path.with_suffix(".mp4"), dpi))
    return written
