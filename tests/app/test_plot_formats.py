"""``ski-ocp plot`` redraws saved folders (results and sweeps) without solving, in the formats
asked for with ``--format``."""

from __future__ import annotations

import shutil

import pytest

from ski_ocp.app.cli import main


@pytest.fixture
def copy_result(result_folder, tmp_path):
    """``copy_result(name)``: a copy, in tmp_path, of the tests' own run of a named problem."""
    def copy(name):
        dst = tmp_path / name
        shutil.copytree(result_folder(name), dst,
                        ignore=shutil.ignore_patterns("*.png", "*.svg", "*.gif"))
        return dst
    return copy


def test_plot_format_svg_writes_every_figure_as_svg_and_no_png(copy_result):
    d = copy_result("hubbard1989-rigid")
    assert main(["plot", str(d), "--format", "svg", "-q"]) == 0
    svgs = sorted(p.name for p in d.glob("*.svg"))
    assert svgs == ["aerodynamics.svg", "angles.svg", "torques.svg", "trajectory.svg"]
    assert not list(d.glob("*.png"))
    assert all("<svg" in (d / s).read_text()[:3000] for s in svgs)


def test_plot_format_png_and_svg_writes_both(copy_result):
    d = copy_result("skate-stroke-replay")
    assert main(["plot", str(d), "--format", "png,svg", "-q"]) == 0
    assert {p.stem for p in d.glob("*.png")} == {p.stem for p in d.glob("*.svg")} != set()


def test_unknown_format_is_exit_2(copy_result, capsys):
    d = copy_result("hubbard1989-rigid")
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(d), "--format", "jpeg"])
    assert exc.value.code == 2
    assert "--format" in capsys.readouterr().err


def test_plot_redraws_a_sweep_folder_from_its_point_files(tmp_path, coarse):
    problem = tmp_path / "sweep-small.yaml"
    problem.write_text("extends: skate-push-max-distance\n"
                       "sweep:\n  vary:\n    stroke.v0: '4.5:5.0:0.5'\n")
    d = tmp_path / "sweep-small"
    overrides = [a for o in coarse("skier") for a in ("--set", o)]
    assert main(["sweep", str(problem), *overrides, "--out", str(d), "--no-figures",
                 "-q"]) == 0
    assert not list(d.glob("*.png"))
    assert main(["plot", str(d), "--problem", str(problem), "-q"]) == 0
    assert {"gain-vs-v0.png", "distance-vs-v0.png", "peak-force-vs-v0.png",
            "push-profiles-vs-v0.png"} <= {p.name for p in d.glob("*.png")}


def test_plot_redraws_a_vary_sweep_from_what_its_folder_records(tmp_path):
    # a --vary sweep of a named problem, in a folder named otherwise: its sweep.json records
    # the problem and the axes, so no --problem is needed (before, the folder's name was
    # taken for the problem: "unknown problem")
    d = tmp_path / "my-vx-study"
    assert main(["sweep", "hubbard1989-rigid", "--vary", "takeoff.vx=23,24", "--out", str(d),
                 "--no-figures", "-q"]) == 0
    assert not list(d.glob("*.png"))
    assert main(["plot", str(d), "-q"]) == 0
    assert list(d.glob("*.png"))
