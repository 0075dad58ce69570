"""``ski-ocp plot`` and ``ski-ocp animate`` on a damaged result folder: one line naming the
file (and the line where there is one) and what is wrong, exit 2, no traceback, no figure."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ski_ocp.app import cli

ROOT = Path(__file__).resolve().parents[2]
JUMPER = ROOT / "results" / "hubbard1989-optimal"
SKIER = ROOT / "results" / "skate-push-max-distance"


def _replace_column(path: Path, column: str, value: str, row: int = 3):
    lines = path.read_text().splitlines()
    k = lines[0].split(",").index(column)
    cells = lines[row].split(",")
    cells[k] = value
    lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def _all_nan(d):
    """A failed iterate: every column but the time NaN."""
    lines = (d / "trajectory.csv").read_text().splitlines()
    body = [",".join([row.split(",")[0]] + ["nan"] * (row.count(","))) for row in lines[1:]]
    (d / "trajectory.csv").write_text("\n".join([lines[0]] + body) + "\n")


# ``plot`` draws NaN as gaps (a failed iterate's figures are kept): a figure that cannot be
# drawn at all is named, the others are written; ``animate`` needs finite positions
PLOT_DRAWS = {"trajectory.csv NaN column": None,
              "trajectory.csv all NaN": ("", "figures not drawn: skipped trajectory.png")}


def _ragged(d):
    with open(d / "trajectory.csv", "a") as fh:
        fh.write("1,2\n")


# name: (damage(folder), the file named, what the message says)
DAMAGE = {
    "solution.json not JSON": (lambda d: (d / "solution.json").write_text("{oops\n"),
                               "solution.json:1", "not JSON"),
    "solution.json empty": (lambda d: (d / "solution.json").write_text(""),
                            "solution.json", "empty"),
    "solution.json binary": (lambda d: (d / "solution.json").write_bytes(b"\xff\xfe\x00\x01"),
                             "solution.json", "not UTF-8"),
    "solution.json a list": (lambda d: (d / "solution.json").write_text("[1, 2]\n"),
                             "solution.json", "not an object"),
    "solution.json a 5000-digit number": (
        lambda d: (d / "solution.json").write_text('{"n": ' + "9" * 5000 + "}"),
        "solution.json", "not a readable result record"),
    "solution.json nested 100000 deep": (
        lambda d: (d / "solution.json").write_text("[" * 100000 + "]" * 100000),
        "solution.json", "not a readable result record"),
    "solution.json a FIFO": (lambda d: ((d / "solution.json").unlink(),
                                        os.mkfifo(d / "solution.json")),
                             "solution.json", "not a regular file"),
    "solution.json a folder": (lambda d: ((d / "solution.json").unlink(),
                                          (d / "solution.json").mkdir()),
                               "solution.json", "a folder"),
    "solution.json values of the wrong kind": (
        lambda d: (d / "solution.json").write_text(
            (d / "solution.json").read_text().replace('"distance_m": ', '"distance_m": "far", '
                                                      '"x_": ', 1)),
        "", "figures not drawn"),
    "trajectory.csv text": (lambda d: _replace_column(d / "trajectory.csv", "x_cm", "abc"),
                            "trajectory.csv:4", "not a number: 'abc'"),
    "trajectory.csv missing": (lambda d: (d / "trajectory.csv").unlink(),
                               "", "no trajectory.csv"),
    "trajectory.csv empty": (lambda d: (d / "trajectory.csv").write_text(""),
                             "trajectory.csv", "empty"),
    "trajectory.csv binary": (lambda d: (d / "trajectory.csv").write_bytes(b"t,x\n\x00\xff\n"),
                              "trajectory.csv", "not UTF-8"),
    "trajectory.csv NaN column": (lambda d: _replace_column(d / "trajectory.csv", "x_cm", "nan"),
                                  "trajectory.csv:4", "x_cm: not finite"),
    "trajectory.csv all NaN": (_all_nan, "trajectory.csv:2", "not finite"),
    "trajectory.csv ragged row": (_ragged, "trajectory.csv", "2 fields, expected"),
    "trajectory.csv without a needed column": (
        lambda d: (d / "trajectory.csv").write_text("t,y\n0,1\n1,2\n"),
        "trajectory.csv", "no column x_cm"),
    "trajectory.csv one row": (
        lambda d: (d / "trajectory.csv").write_text(
            "\n".join((d / "trajectory.csv").read_text().splitlines()[:2]) + "\n"),
        "trajectory.csv", "at least 2"),
    "trajectory.csv a FIFO": (lambda d: ((d / "trajectory.csv").unlink(),
                                         os.mkfifo(d / "trajectory.csv")),
                              "trajectory.csv", "not a regular file"),
}


@pytest.mark.parametrize("command", ["plot", "animate"])
@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_result_folder_is_one_line_naming_the_file_and_exit_2(tmp_path, capsys,
                                                                        damage, command):
    folder = tmp_path / "run"
    shutil.copytree(JUMPER, folder, ignore=shutil.ignore_patterns("*.png", "*.gif"))
    spoil, where, what = DAMAGE[damage]
    spoil(folder)
    if command == "plot" and damage in PLOT_DRAWS:
        if PLOT_DRAWS[damage] is None:
            assert cli.main(["plot", str(folder)]) == 0   # a gap in the curves
            assert (folder / "trajectory.png").is_file()
            return
        where, what = PLOT_DRAWS[damage]
    before = sorted(p.name for p in folder.iterdir())
    extra = ["--frames", "2", "--no-mp4"] if command == "animate" else []
    code = cli.main([command, str(folder), *extra])
    err = capsys.readouterr().err.strip()
    if damage == "solution.json values of the wrong kind" and command == "animate":
        assert code == 0   # the animation needs none of the broken values
        return
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert f"{folder}/{where}" in err if where else str(folder) in err, err
    assert what in err, err
    if "values of the wrong kind" not in damage and damage not in PLOT_DRAWS:   # none drawn
        assert sorted(p.name for p in folder.iterdir()) == before


@pytest.mark.parametrize("command", ["plot", "animate"])
@pytest.mark.parametrize("target", ["missing", "file", "fifo"])
def test_a_result_folder_that_is_not_a_folder_is_one_line(tmp_path, capsys, command, target):
    path = tmp_path / "run"
    if target == "file":
        path.write_text("x")
    elif target == "fifo":
        os.mkfifo(path)
    extra = ["--frames", "2", "--no-mp4"] if command == "animate" else []
    assert cli.main([command, str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "not a result folder" in err


@pytest.mark.parametrize("table,text,what", [
    ("hill.csv", "x,y\n", "at least 2"), ("hill.csv", "x,y\n0,nan\n1,2\n", "y: not finite"),
    ("hill.csv", "\x00\x01", "not UTF-8"),
])
def test_a_damaged_table_beside_the_trajectory_is_named_by_animate(tmp_path, capsys, table,
                                                                   text, what):
    folder = tmp_path / "run"
    shutil.copytree(JUMPER, folder, ignore=shutil.ignore_patterns("*.png", "*.gif"))
    (folder / table).write_bytes(text.encode("latin-1") if "\x00" not in text
                                 else b"x,y\n\xff\x00\n")
    assert cli.main(["animate", str(folder), "--frames", "2", "--no-mp4"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(folder / table) in err and what in err, err
    assert not (folder / "flight.gif").exists()


def test_a_damaged_skier_reference_stroke_is_named(tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(SKIER, folder, ignore=shutil.ignore_patterns("*.png", "*.gif"))
    assert (folder / "reference_no_push.csv").is_file()
    _replace_column(folder / "reference_no_push.csv", "Rx1", "--")
    assert cli.main(["animate", str(folder), "--frames", "2", "--no-mp4"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{folder}/reference_no_push.csv:4: Rx1: not a number" in err, err


def test_report_from_a_damaged_result_is_one_line_naming_the_file(tmp_path, capsys):
    results = tmp_path / "results"
    results.mkdir()
    shutil.copytree(JUMPER, results / "hubbard1989-optimal",
                    ignore=shutil.ignore_patterns("*.png", "*.gif"))
    (results / "hubbard1989-optimal" / "solution.json").write_text("{oops\n")
    code = cli.main(["report", "--no-solve", "--no-animations", "--results", str(results)])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert f"{results}/hubbard1989-optimal/solution.json:1: not JSON" in err, err
    assert not (results / "REPORT.md").exists()


@pytest.mark.parametrize("damage", ["fifo", "deep", "binary", "not an object"])
def test_a_damaged_sweep_point_record_counts_as_unfinished_and_is_never_waited_on(tmp_path,
                                                                                damage):
    import threading

    from ski_ocp.app.sweep.points import points_dir, read_point
    pdir = points_dir(tmp_path)
    pdir.mkdir()
    path = pdir / "takeoff.vx=23.json"
    if damage == "fifo":
        os.mkfifo(path)
    else:
        path.write_bytes({"deep": b"[" * 100000 + b"]" * 100000, "binary": b"\xff\x00",
                          "not an object": b"[1]"}[damage])
    (pdir / "takeoff.vx=23.csv").write_text("t,x\n0,1\n")
    got = []
    reader = threading.Thread(target=lambda: got.append(read_point(tmp_path, "takeoff.vx=23")),
                              daemon=True)
    reader.start()
    reader.join(timeout=20)
    assert got == [None]      # recomputed by --resume, not half-read, not hanging
