"""The wind in problem files: stations validated with one line naming the station, list
items addressed by number (from 0) in --set, the FIS numbers in every jumper result."""

from __future__ import annotations

import json
import textwrap

import pytest

from ski_ocp import problems
from ski_ocp.app.cli import main
from ski_ocp.errors import InputError
from ski_ocp.jumper import build


def _file(tmp_path, stations: str):
    p = tmp_path / "windy.yaml"
    p.write_text(textwrap.dedent("""\
        extends: hubbard1989-rigid
        wind:
          stations:
        """) + textwrap.indent(textwrap.dedent(stations), "    "))
    return p


@pytest.mark.parametrize("stations, field, words", [
    ("- {x: 10, wx: 0, wy: 0}\n- {x: 40, wx: -3, wy: 0}\n- {x: 30, wx: 1, wy: 0}\n",
     "wind.stations.2.x", "increase strictly"),
    ("- {x: 10, wx: 0, wy: 0}\n- {x: 10, wx: -3, wy: 0}\n", "wind.stations.1.x",
     "increase strictly"),
    ("- {x: 10, wx: .nan, wy: 0}\n", "wind.stations.0.wx", "finite"),
    ("- {x: 10, wx: 0, wy: 0}\n- {x: 20, wy: 0}\n", "wind.stations.1.wx", "missing"),
])
def test_bad_stations_are_rejected_in_one_line_naming_the_station(tmp_path, stations, field,
                                                                  words):
    path = _file(tmp_path, stations)
    with pytest.raises(InputError) as err:
        problems.load(path)
    msg = str(err.value)
    assert "\n" not in msg and f"{field}:" in msg and words in msg and str(path) in msg


def test_no_stations_or_both_forms_are_rejected(tmp_path):
    with pytest.raises(InputError, match=r"wind\.stations: a wind field needs at least one"):
        problems.load(_file(tmp_path, "[]\n"))
    with pytest.raises(InputError, match="either x, y"):
        problems.load("hubbard1989-rigid", ["wind.x=2", "wind.stations=[{x: 1, wx: 0, wy: 0}]"])


def test_set_addresses_a_station_by_its_number_from_zero(tmp_path):
    path = _file(tmp_path, "- {x: 10, wx: 0, wy: 0}\n- {x: 40, wx: -3, wy: 0}\n")
    problem, _ = problems.load(path, ["wind.stations.1.wx=-1.5"])
    assert build.wind(problem).wx == (0.0, -1.5)
    with pytest.raises(InputError, match=r"wind\.stations\.2\.wx: .*numbered 0 to 1: no item 2"):
        problems.load(path, ["wind.stations.2.wx=1"])
    with pytest.raises(InputError, match=r"'wind\.stations' is not given in this problem"):
        problems.load("hubbard1989-rigid", ["wind.stations.0.wx=1"])


def test_cli_exits_2_with_one_line_for_a_bad_station(tmp_path, capsys):
    path = _file(tmp_path, "- {x: 10, wx: 0, wy: 0}\n- {x: 5, wx: 1, wy: 0}\n")
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "wind.stations.1.x" in err
    assert not out.exists()


def test_every_jumper_result_reports_the_fis_wind_numbers(tmp_path, capsys):
    out = tmp_path / "rigid"
    assert main(["simulate", "hubbard1989-rigid", "--set", "wind.x=-2", "--out", str(out),
                 "--no-figures", "--json"]) == 0
    brief = json.loads(capsys.readouterr().out)
    saved = json.loads((out / "solution.json").read_text())
    for d in (brief, saved):
        twg, hs = d["wind_tangential_mean_mps"], d["hill_size_m"]
        assert twg < 0     # a headwind
        assert abs(d["fis_wind_compensation_m"] - twg * (hs - 36) / 20) < 1e-12
        assert len(d["wind_measurements"]) == 5
    assert main(["simulate", "hubbard1989-rigid", "--out", str(tmp_path / "r2"),
                 "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "wind TWG" in text and "hill size" in text and "FIS wind" in text


def test_measure_at_overrides_the_positions_and_a_profile_hill_gives_hs_from_the_problem():
    problem, _ = problems.load("hubbard1989-rigid", ["wind.measure_at=[20, 50]",
                                                     "hill.hill_size=98.5"])
    assert build.measuring_positions(problem) == (20.0, 50.0)
    assert build.hill_size(problem) == 98.5
