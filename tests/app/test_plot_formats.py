"""``ski-ocp plot`` redraws saved folders (results and sweeps) without solving, in the formats
asked for with ``--format``."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ski_ocp.app.cli import main

RESULTS = Path(__file__).resolve().parents[2] / "results"


def _copy(rel, tmp_path):
    src = RESULTS / rel
    if not src.exists():
        pytest.skip(f"no committed results/{rel}")
    dst = tmp_path / Path(rel).name
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.png", "*.svg", "*.gif"))
    return dst


def test_plot_format_svg_writes_every_figure_as_svg_and_no_png(tmp_path):
    d = _copy("hubbard1989-rigid", tmp_path)
    assert main(["plot", str(d), "--format", "svg", "-q"]) == 0
    svgs = sorted(p.name for p in d.glob("*.svg"))
    assert svgs == ["aerodynamics.svg", "angles.svg", "torques.svg", "trajectory.svg"]
    assert not list(d.glob("*.png"))
    assert all("<svg" in (d / s).read_text()[:3000] for s in svgs)


def test_plot_format_png_and_svg_writes_both(tmp_path):
    d = _copy("skate-stroke-replay", tmp_path)
    assert main(["plot", str(d), "--format", "png,svg", "-q"]) == 0
    assert {p.stem for p in d.glob("*.png")} == {p.stem for p in d.glob("*.svg")} != set()


def test_unknown_format_is_exit_2(tmp_path, capsys):
    d = _copy("hubbard1989-rigid", tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(d), "--format", "jpeg"])
    assert exc.value.code == 2
    assert "--format" in capsys.readouterr().err


def test_plot_redraws_a_sweep_folder_from_its_point_files(tmp_path):
    d = _copy("sweeps/sweep-skate-v0", tmp_path)
    assert main(["plot", str(d), "-q"]) == 0
    assert {"gain-vs-v0.png", "distance-vs-v0.png", "peak-force-vs-v0.png",
            "push-profiles-vs-v0.png"} <= {p.name for p in d.glob("*.png")}
