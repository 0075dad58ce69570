"""Writing animations of a figure without pyplot: a GIF always (Pillow, which comes with
matplotlib), an MP4 when an ``ffmpeg`` executable is available: the one that ``imageio-ffmpeg``
ships (``pip install ski-ocp[video]``; it honours ``IMAGEIO_FFMPEG_EXE``), else one on the
PATH. Each file is written under a temporary name and renamed into place, so an interrupted
run leaves no half-written file."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import matplotlib
from matplotlib.animation import FFMpegWriter, PillowWriter

# browsers show GIF frames shorter than 20 ms at 100 ms, so faster clips play in slow motion
MAX_GIF_FPS = 25.0


def playback_fps(duration: float, frames: int) -> tuple[float, float]:
    """(frames per second, slow-motion factor) for ``frames`` spread over ``duration`` [s]:
    real time where a GIF can show it, else the fastest rate it can and the factor > 1."""
    real = (frames - 1) / duration if duration > 0 else MAX_GIF_FPS
    fps = min(real, MAX_GIF_FPS)
    return fps, real / fps


def ffmpeg_executable() -> str | None:
    """The ``ffmpeg`` executable for MP4: imageio-ffmpeg's binary if that package is
    installed (the ``video`` extra), else ``ffmpeg`` on the PATH, else None."""
    try:
        import imageio_ffmpeg
    except ImportError:
        imageio_ffmpeg = None
    if imageio_ffmpeg is not None:
        try:
            exe = imageio_ffmpeg.get_ffmpeg_exe()
        except (RuntimeError, OSError):
            exe = None
        if exe and os.access(exe, os.X_OK):
            return exe
    return shutil.which("ffmpeg")


def ffmpeg_available() -> bool:
    """True if an ``ffmpeg`` executable is available (needed for MP4 only)."""
    return ffmpeg_executable() is not None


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
    if ``mp4`` and ffmpeg is available (``ffmpeg_executable``), into the same name with .mp4
    (H.264, yuv420p); returns the files.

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
        Also write an MP4 (skipped, without error, when no ffmpeg is available).
    """
    path = Path(path)
    written = [_write(PillowWriter(fps=fps), fig, update, frames, path, dpi)]
    exe = ffmpeg_executable() if mp4 else None
    if exe is not None:
        with matplotlib.rc_context({"animation.ffmpeg_path": exe}):
            written.append(_write(FFMpegWriter(fps=fps, codec="libx264",
                                               extra_args=["-pix_fmt", "yuv420p"]),
                                  fig, update, frames, path.with_suffix(".mp4"), dpi))
    return written
