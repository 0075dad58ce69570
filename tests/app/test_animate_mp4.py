"""``ski-ocp animate`` writes an MP4 through imageio-ffmpeg's binary (the ``video`` extra, in
the ``test`` extra so that CI runs this path): a valid H.264 video with the asked frames, the
GIF's pictures and the GIF's playback rate; without any ffmpeg, the GIF alone."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ski_ocp.app.cli import main
from ski_ocp.results import animation

RESULTS = Path(__file__).resolve().parents[2] / "results"


def _copy(name, tmp_path):
    src = RESULTS / name
    if not (src / "solution.json").exists():
        pytest.skip(f"no committed results/{name}")
    dst = tmp_path / name
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.gif", "*.mp4"))
    return dst


def _gif_frames(path):
    out = []
    with Image.open(path) as im:
        for i in range(im.n_frames):
            im.seek(i)
            out.append(np.asarray(im.convert("RGB"), dtype=float))
            duration = im.info["duration"]
    return out, duration


def test_mp4_through_imageio_ffmpeg_is_a_video_of_the_gifs_frames(tmp_path, monkeypatch):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    monkeypatch.setenv("PATH", str(tmp_path / "no-ffmpeg-here"))    # imageio-ffmpeg's binary
    assert animation.ffmpeg_executable() == imageio_ffmpeg.get_ffmpeg_exe()
    d = _copy("hubbard1989-rigid", tmp_path)
    assert main(["animate", str(d), "--frames", "12", "-q"]) == 0
    mp4 = d / "flight.mp4"
    assert mp4.read_bytes()[4:8] == b"ftyp"                  # an ISO media (MP4) file
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    gif, duration_ms = _gif_frames(d / "flight.gif")
    assert frames == 12 == len(gif)
    # the same playback rate: 12 frames of the GIF's frame duration
    assert abs(seconds - 12 * duration_ms / 1000.0) < 1.5 * duration_ms / 1000.0
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert "h264" in meta["codec"]
    width, height = meta["size"]
    video = [np.frombuffer(f, dtype=np.uint8).reshape(height, width, 3).astype(float)
             for f in reader]
    assert len(video) == 12
    assert (height, width) == gif[0].shape[:2]
    # each video frame shows its GIF frame (compression and the GIF's palette aside) and
    # not another: the flight moves between the first and the last frame
    for k in (0, 11):
        assert np.mean(np.abs(video[k] - gif[k])) < 2.0, k   # measured 0.4-0.5 of 255
    assert np.mean(np.abs(video[0] - gif[11])) > 2 * np.mean(np.abs(video[0] - gif[0]))


def test_without_any_ffmpeg_the_gif_alone_is_written(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    monkeypatch.setenv("PATH", str(tmp_path / "no-ffmpeg-here"))
    assert animation.ffmpeg_executable() is None
    d = _copy("hubbard1989-rigid", tmp_path)
    assert main(["animate", str(d), "--frames", "4", "-q"]) == 0
    assert (d / "flight.gif").is_file() and not (d / "flight.mp4").exists()
    assert not list(d.glob(".*partial*"))
