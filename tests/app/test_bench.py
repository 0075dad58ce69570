"""``ski-ocp bench``: what one measured run reports, and the files the command writes.

Speed itself is never asserted here (the benchmark measures it); these tests check that the
numbers are consistent with each other and land in results/bench.json and results/BENCH.md.
"""

import json
import os
import time

import pytest

from ski_ocp.app import cli
from ski_ocp.app.bench import command as bench
from ski_ocp.app.bench import startup as bench_startup
from ski_ocp.jumper.takeoffs import TAKEOFFS


@pytest.fixture(scope="module")
def stages(coarse):
    """One end-to-end solve in a fresh process, split into its stages (coarse mesh), with
    the wall time of the whole call measured here, apart from the stages' own clocks."""
    t0 = time.perf_counter()
    out = bench_startup.solve_stages("hubbard1989-optimal", coarse("jumper"))
    return {**out, "measured_here_s": time.perf_counter() - t0}


def _fake_startup(name="hubbard1989-optimal", repeat=1, sets=(), quiet=True):
    one = {"median": 0.05, "min": 0.04, "max": 0.07}
    return {"problem": name, "set": [], "repeat": repeat,
            "commands_s": {k: dict(one) for k in ("python", "import ski_ocp", "ski-ocp --help",
                                                  "ski-ocp list")},
            "solve_stages_s": {k: 0.1 for k, _ in bench_startup.STAGES},
            "solve_total_s": {"median": 0.9, "min": 0.9, "max": 0.9}, "all_succeeded": True}


@pytest.fixture(autouse=True)
def no_real_startup_runs(monkeypatch):
    """The command tests below fake the start-up measurements (tested on their own)."""
    monkeypatch.setattr(bench_startup, "startup_report", _fake_startup)


@pytest.fixture(scope="module")
def one_run(coarse):
    return bench._worker({"problem": "hubbard1989-optimal",
                          "set": coarse("jumper") + ["solver.jit=false"]})


def test_a_run_splits_the_solve_into_evaluations_and_ipopt(one_run):
    r = one_run
    assert r["success"] and r["iterations"] > 0
    assert 0 < r["nlp_eval_s"] <= r["solve_s"]
    # Ipopt's own linear algebra takes time too: the evaluations are a share below one
    assert 0 < r["eval_share"] < 1 and r["ipopt_rest_s"] > 0
    assert r["build_s"] > 0 and r["process_s"] > r["build_s"] + r["solve_s"]
    assert r["peak_rss_mb"] > 50                      # python + casadi at least
    assert r["n_variables"] > 0 and r["n_constraints"] > 0


def test_the_warm_started_neighbour_flies_farther_with_more_take_off_speed(one_run):
    r = one_run
    assert r["warm_success"]
    # +0.5 m/s of take-off speed is worth metres, far above the solver's tolerance: a warm
    # start that returned the old solution unchanged would fail this
    assert r["warm_distance_m"] > r["distance_m"] + 0.1


def test_forward_simulations_are_reported_for_every_take_off_and_the_stroke():
    sims = bench.forward_simulations()
    assert set(sims["rigid_flights"]) == set(TAKEOFFS)
    for f in sims["rigid_flights"].values():
        assert f["success"] and f["wall_s"] > 0 and f["flight_time_s"] > 1.0
    assert sims["skier_stroke"]["wall_s"] > 0 and sims["skier_stroke"]["max_drift"] < 1e-8
    md = bench.markdown({"machine": bench.machine(), "date": "today", "problems": [],
                         "simulations": sims})
    assert md.count("| rigid flight, ") == len(TAKEOFFS) and "| skier stroke" in md


def test_bench_command_writes_json_and_a_table_with_the_machine(tmp_path, monkeypatch,
                                                               one_run):
    monkeypatch.chdir(tmp_path)

    def fake_problem(name, repeat, quiet=False, sets=()):
        runs = [dict(one_run), dict(one_run, solve_s=one_run["solve_s"] * 2)]
        out = {"problem": name, "set": [], "repeat": repeat, "jit_compile_s": 0.0,
               "cold_cache_run_s": 9.0,
               "jit_messages": [], "runs": runs,
               "end_to_end": [{"wall_s": 2.0, "peak_rss_mb": 100.0, "exit_code": 0}],
               "end_to_end_s": bench._summary([2.0, 3.0, 4.0]),
               "end_to_end_peak_rss_mb": bench._summary([100.0]), "all_succeeded": True}
        for k in ("build_s", "solve_s", "nlp_eval_s", "ipopt_rest_s", "eval_share",
                  "iterations", "warm_s", "warm_solve_s", "warm_iterations",
                  "child_peak_rss_mb", "setup_s", "process_s", "distance_m"):
            out[k] = bench._summary([r.get(k) for r in runs])
        return out
    monkeypatch.setattr(bench, "bench_problem", fake_problem)
    code = cli.main(["bench", "hubbard1989-optimal", "--repeat", "2", "--json",
                     str(tmp_path / "copy.json"), "-q"])
    assert code == 0
    data = json.loads((tmp_path / "results" / "bench.json").read_text())
    assert data == json.loads((tmp_path / "copy.json").read_text())
    p = data["problems"][0]
    assert p["end_to_end_s"]["median"] == 3.0 and p["end_to_end_s"]["min"] == 2.0
    assert p["solve_s"]["max"] == pytest.approx(2 * p["solve_s"]["min"])
    assert data["machine"]["cores"] == os.cpu_count()
    md = (tmp_path / "results" / "BENCH.md").read_text()
    assert data["machine"]["cpu"] in md and f"{os.cpu_count()} cores" in md
    assert "| hubbard1989-optimal |" in md


def _fake_bench_problem(one_run):
    def fake(name, repeat, quiet=False, sets=()):
        out = {"problem": name, "set": [], "repeat": repeat, "jit_compile_s": 0.0,
               "cold_cache_run_s": 9.0, "jit_messages": [], "runs": [one_run],
               "end_to_end": [], "end_to_end_s": bench._summary([2.0]),
               "end_to_end_peak_rss_mb": bench._summary([100.0]), "all_succeeded": True}
        for k in ("build_s", "solve_s", "iterations", "eval_share", "warm_s", "distance_m"):
            out[k] = bench._summary([one_run.get(k)])
        return out
    return fake


def test_bench_rewrites_its_own_section_and_keeps_the_others(tmp_path, monkeypatch, one_run):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    other = "<!-- bench:sweep -->\n## Sweep benchmark\nwritten by another command\n" \
            "<!-- /bench:sweep -->"
    scaling = "<!-- bench:scaling -->\n## Scaling study\nan earlier study\n<!-- /bench:scaling -->"
    stale = "<!-- bench:problems -->\nold table\n<!-- /bench:problems -->"
    (tmp_path / "results" / "BENCH.md").write_text(
        f"# ski_ocp benchmark\n\n{stale}\n\n{scaling}\n\n{other}\n")
    monkeypatch.setattr(bench, "bench_problem", _fake_bench_problem(one_run))
    assert cli.main(["bench", "--repeat", "5", "-q"]) == 0      # no --scaling
    md = (tmp_path / "results" / "BENCH.md").read_text()
    assert other in md and scaling in md
    assert "old table" not in md and "| hubbard1989-optimal |" in md
    assert md.index("bench:problems") < md.index("bench:scaling") < md.index("bench:sweep")


@pytest.mark.parametrize("argv", [["bench", "no-such-problem"], ["bench", "--repeat", "0"],
                                  ["bench", "--repeat", "-1"],
                                  ["bench", "hubbard1989-optimal", "no-such-problem"]])
def test_bad_bench_arguments_are_exit_2_before_anything_runs(tmp_path, monkeypatch, capsys,
                                                             argv):
    monkeypatch.chdir(tmp_path)

    def must_not_run(*a, **k):
        raise AssertionError("a benchmark ran")
    monkeypatch.setattr(bench, "bench_problem", must_not_run)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ski-ocp: error:")
    assert not (tmp_path / "results").exists()


def test_the_stages_of_an_end_to_end_solve_add_up_to_its_wall_time(stages):
    assert stages["success"]
    parts = [stages[k] for k, _ in bench_startup.STAGES]
    assert all(p >= -1e-3 for p in parts), dict(zip(bench_startup.STAGES, parts))
    # the stages span the process as the caller's own clock sees it (launch to exit), less
    # only the caller's set-up around it (a temporary folder, reading the output)
    assert stages["measured_here_s"] - 0.5 < sum(parts) <= stages["measured_here_s"] + 0.01
    # the solver's own share is there, and the interpreter is not free
    assert stages["ipopt_s"] > 0 and stages["imports_s"] > 0 and stages["build_s"] > 0


def test_startup_only_rewrites_the_startup_section_and_keeps_the_others(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    problems = "<!-- bench:problems -->\nthe problem table\n<!-- /bench:problems -->"
    (tmp_path / "results" / "BENCH.md").write_text(f"# ski_ocp benchmark\n\n{problems}\n")

    def must_not_run(*a, **k):
        raise AssertionError("a problem benchmark ran")
    monkeypatch.setattr(bench, "bench_problem", must_not_run)
    assert cli.main(["bench", "--startup-only", "--repeat", "1", "-q"]) == 0
    md = (tmp_path / "results" / "BENCH.md").read_text()
    assert problems in md and "<!-- bench:startup -->" in md
    for label in ("`ski-ocp --help`", "`ski-ocp list`", "`import ski_ocp`", "JIT load", "Ipopt",
                  "load average"):
        assert label in md, label
    assert not (tmp_path / "results" / "bench.json").exists()


def test_the_split_of_an_end_to_end_solve_covers_its_stages_and_its_memory(stages):
    """The per-problem columns: import, load, build, solve, check and write add up to the
    stages (nothing lost or counted twice), and the process's peak memory is reported as
    both the parent sees it (wait4) and the solving process itself (getrusage)."""
    split = bench_startup.split(stages)
    assert list(split) == ["import", "load", "build", "solve", "check", "write"]
    assert sum(split.values()) == pytest.approx(
        sum(stages[k] for k, _ in bench_startup.STAGES), abs=1e-9)
    assert split["solve"] == stages["ipopt_s"] and split["load"] == stages["loading_s"]
    assert stages["solver_peak_rss_mib"] > 50            # python + casadi at least
    assert stages["peak_rss_mib"] >= stages["solver_peak_rss_mib"] - 1.0
    # CPU seconds: the stages' share of the process's own, never more than it used in all
    cpu = stages["cpu_s"]
    assert all(v >= 0 for v in cpu.values()) and cpu["task"] > 0
    assert sum(cpu.values()) <= stages["cpu_total_s"] + 0.05


def test_the_problem_table_prints_the_split_and_the_peak_memory(one_run):
    runs = [one_run]
    p = {"problem": "hubbard1989-optimal", "cold_cache_run_s": 9.0,
         "end_to_end_s": bench._summary([1.0]), "end_to_end_peak_rss_mb": bench._summary([120.0]),
         "end_to_end_cpu_s": bench._summary([0.75]),
         "end_to_end_split_s": {k: bench._summary([0.1 * (i + 1)])
                                for i, (k, _, _) in enumerate(bench_startup.SPLIT)}}
    for k in ("build_s", "solve_s", "iterations", "eval_share", "warm_s", "distance_m"):
        p[k] = bench._summary([r.get(k) for r in runs])
    p["child_peak_rss_mb"] = bench._summary([150.0])     # the bench's own runs
    heavy = dict(p, problem="heavy", end_to_end_peak_rss_mb=bench._summary([600.0]))
    md = bench.markdown({"machine": bench.machine(), "date": "today", "problems": [p, heavy]})
    assert "end to end: import / load / build / solve / check / write [s]" in md
    row = next(line for line in md.splitlines() if line.startswith("| hubbard1989-optimal |"))
    assert "| 0.10 / 0.20 / 0.30 / 0.40 / 0.50 / 0.60 |" in row
    assert "| 150 |" in row                                # the larger of the two peaks
    assert "| 0.75 (0.75–0.75) |" in row                   # CPU seconds
    heavy_row = next(line for line in md.splitlines() if line.startswith("| heavy |"))
    assert "600 (above 500)" in heavy_row


@pytest.fixture(scope="module")
def memory_rows():
    """Peak memory of two quick named problems, each solved once in a fresh process."""
    from ski_ocp.app.bench import memory
    return {name: memory.measure(name) for name in ("hubbard1989-rigid", "hubbard1989-optimal")}


def test_memory_measures_each_problem_in_its_own_process(memory_rows):
    rigid, optimal = memory_rows["hubbard1989-rigid"], memory_rows["hubbard1989-optimal"]
    assert rigid["exit_code"] == 0 and optimal["exit_code"] == 0
    assert len({rigid["pid"], optimal["pid"], os.getpid()}) == 3
    # a fresh interpreter with numpy and casadi at least, and far from the whole machine
    assert 50 < rigid["peak_rss_mib"] < 500 and 50 < optimal["peak_rss_mib"] < 500


def test_memory_mode_writes_its_section_and_flags_problems_above_the_limit(
        tmp_path, monkeypatch, memory_rows):
    from ski_ocp.app.bench import memory
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").mkdir()
    other = "<!-- bench:startup -->\n## Start-up\nkept\n<!-- /bench:startup -->"
    (tmp_path / "results" / "BENCH.md").write_text(f"# ski_ocp benchmark\n\n{other}\n")
    big = dict(memory_rows["hubbard1989-optimal"], peak_rss_mib=612.0)
    measured = {"hubbard1989-rigid": memory_rows["hubbard1989-rigid"], "squat-jump": big}
    monkeypatch.setattr(memory, "measure", lambda name, sets=(): dict(measured[name],
                                                                      problem=name))
    code = cli.main(["bench", "--memory", "hubbard1989-rigid", "squat-jump", "-q",
                     "--json", str(tmp_path / "memory.json")])
    assert code == 0
    md = (tmp_path / "results" / "BENCH.md").read_text()
    assert other in md and "<!-- bench:memory -->" in md
    rigid_peak = memory_rows["hubbard1989-rigid"]["peak_rss_mib"]
    assert "| hubbard1989-rigid | solved | " in md and f"| {rigid_peak:.0f} |" in md
    assert "| 612 (above 500) |" in md and "Above the limit: `squat-jump`." in md
    data = json.loads((tmp_path / "memory.json").read_text())
    assert data["memory"]["above_limit"] == ["squat-jump"]


def test_memory_mode_measures_every_named_problem_by_default(tmp_path, monkeypatch):
    from ski_ocp import problems
    from ski_ocp.app.bench import memory
    monkeypatch.chdir(tmp_path)
    asked = []
    monkeypatch.setattr(memory, "measure", lambda name, sets=(): asked.append(name) or {
        "problem": name, "set": [], "wall_s": 1.0, "exit_code": 0, "peak_rss_mib": 100.0})
    assert cli.main(["bench", "--memory", "-q"]) == 0
    assert asked == list(problems.named_problems())
