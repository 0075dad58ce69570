"""Sweeps: definition, continuation, workers, Dask, resume after kills, failures, sensitivity.

Coarse meshes (20 intervals) keep the file fast; the physics checks are the monotone distance
in vx, solver-independent numbers (1 vs 2 workers, pool vs Dask, interrupted vs not) and the
parametric sensitivity against finite differences of re-solves.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ski_ocp.app import cli
from ski_ocp.app.sweep.folder import collect, read_summary
from ski_ocp.app.sweep.plan import Axis, continuation_order, parse_values, plan_sweep, split_chains
from ski_ocp.app.sweep.points import points_dir
from ski_ocp.app.sweep.run import run_sweep
from ski_ocp.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
VX = "takeoff.vx=22.5,23.5,24.5,25.5"


def _distances(rows):
    return {r["key"]: float(r["distance_m"]) for r in rows}


@pytest.fixture(scope="module")
def reference(tmp_path_factory, coarse):
    """An uninterrupted serial sweep: the numbers every other way of running must reproduce."""
    out = tmp_path_factory.mktemp("ref")
    plan = plan_sweep("hubbard1989-optimal", vary=[VX], overrides=coarse("jumper"), out=out)
    return run_sweep(plan, workers=1, figures=False, sensitivity=False)


# --------------------------------------------------------------------------- definition
def test_ranges_are_inclusive_and_free_of_float_drift():
    assert parse_values("22:26:0.5", "v") == tuple(22 + 0.5 * k for k in range(9))
    assert parse_values("0:0.3:0.1", "v") == (0.0, 0.1, 0.2, 0.3)   # 0.1*3 != 0.3 in floats
    assert parse_values("26:22:-2", "v") == (26.0, 24.0, 22.0)
    assert parse_values("22:23:0.4", "v") == (22.0, 22.4, 22.8)       # stop not on a step
    assert parse_values("22, 23.5", "v") == (22.0, 23.5)
    assert parse_values([1, 2], "v") == (1.0, 2.0)


@pytest.mark.parametrize("bad", ["22:26", "a:b:c", "26:22:0.5", "22:26:0", "1,x", "1,1", "",
                                 "inf:2:1"])
def test_bad_value_specs_are_input_errors(bad):
    with pytest.raises(InputError):
        parse_values(bad, "takeoff.vx")


def test_grid_line_steps_to_a_neighbour_and_chains_cover_it_once():
    axes = [Axis("takeoff.vx", (22.0, 23.0, 24.0)), Axis("takeoff.vy", (-1.0, 0.0))]
    line = continuation_order(axes)
    assert len({p.key for p in line}) == 6
    for a, b in zip(line, line[1:]):
        moved = [(pa, va, vb) for (pa, va), (_, vb) in zip(a.values, b.values) if va != vb]
        assert len(moved) == 1                       # one field changes ...
        path, va, vb = moved[0]
        vals = dict((ax.path, ax.values) for ax in axes)[path]
        assert abs(vals.index(va) - vals.index(vb)) == 1   # ... by one grid step
    for n in (1, 2, 4, 7):
        chains = split_chains(line, n)
        assert [p for ch in chains for p in ch] == line
        assert max(map(len, chains)) - min(map(len, chains)) <= 1


def test_yaml_sweep_block_gives_the_axes():
    plan = plan_sweep("sweep-takeoff-vx")
    assert [a.path for a in plan.axes] == ["takeoff.vx"]
    assert plan.axes[0].values == tuple(22 + 0.5 * k for k in range(9))
    assert plan.point_data["takeoff.vx=22.5"]["takeoff"]["vx"] == 22.5


@pytest.mark.parametrize("vary", ["takeoff.vx", "takeoff.vx=a:b:c", "takeoff.vx=26:22:0.5",
                                  "takeoff.vx=22:26:0", "takeoff.nope=1,2", "takeoff.vx=-1,22",
                                  "=1,2"])
def test_cli_rejects_bad_vary_with_exit_2_and_one_line(vary, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = cli.main(["sweep", "hubbard1989-optimal", "--vary", vary, "--out", str(out), "-q"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("ski-ocp: error:")
    assert not out.exists()                          # nothing written


def test_a_bad_corrector_is_refused_with_exit_2_and_one_line_naming_the_field(tmp_path,
                                                                               capsys):
    src = tmp_path / "bad-corrector.yaml"
    src.write_text("extends: hubbard1989-optimal\nsweep:\n  corrector: nweton\n  vary:\n"
                   "    takeoff.vx: '22:23:0.5'\n")
    out = tmp_path / "sweep"
    code = cli.main(["sweep", str(src), "--out", str(out), "-q"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("ski-ocp: error:")
    assert str(src) in err and "sweep.corrector" in err and "'newton' or 'ipopt'" in err
    assert not out.exists()


# --------------------------------------------------------------------------- solving
def test_small_sweep_distance_rises_with_vx_and_warm_starts(reference):
    rows = reference.rows
    assert [r["key"] for r in rows] == [f"takeoff.vx={v}" for v in ("22.5", "23.5", "24.5",
                                                                    "25.5")]
    assert all(r["success"] for r in rows)
    d = [r["distance_m"] for r in rows]
    assert all(b > a + 1.0 for a, b in zip(d, d[1:]))      # faster take-off, farther jump
    t = [r["flight_time_s"] for r in rows]
    assert all(b > a for a, b in zip(t, t[1:]))
    assert rows[0]["start"] == "cold" and all(r["start"] == "warm" for r in rows[1:])
    assert all(r["max_interval_defect"] < 0.05 for r in rows)
    # the summary is rebuilt from the point files: same rows
    disk = read_summary(reference.plan.out / "summary.csv")
    assert [r["key"] for r in disk] == [r["key"] for r in rows]
    assert np.allclose([float(r["distance_m"]) for r in disk], d, rtol=1e-9)


def test_continued_points_say_which_corrector_found_them(reference):
    # the default corrector: Newton's method first (its iterations counted), Ipopt where its
    # point is not taken
    warm = [r for r in reference.rows if r["start"] == "warm"]
    assert warm
    for r in warm:
        assert r["newton_iterations"] is not None and r["newton_iterations"] >= 1
        assert r["method"] in ("newton", "ipopt-warm")
        if r["method"] == "newton":
            assert r["iterations"] == r["newton_iterations"]
        else:
            assert r["iterations"] > r["newton_iterations"]


def test_the_sweeps_corrector_field_chooses_ipopt(tmp_path, coarse):
    src = tmp_path / "ipopt-corrector.yaml"
    src.write_text("extends: hubbard1989-optimal\nsweep:\n  corrector: ipopt\n  vary:\n"
                   "    takeoff.vx: '23.5,24'\n")
    plan = plan_sweep(src, overrides=coarse("jumper"), out=tmp_path / "sweep")
    rows = run_sweep(plan, workers=1, figures=False, sensitivity=False,
                     branch_check=False).rows
    warm = [r for r in rows if r["start"] == "warm"]
    assert len(warm) == 1 and warm[0]["success"]
    assert warm[0]["newton_iterations"] is None and warm[0]["method"] == "ipopt-warm"


def test_two_workers_give_the_same_numbers_as_one(reference, tmp_path, coarse):
    plan = plan_sweep("hubbard1989-optimal", vary=[VX], overrides=coarse("jumper"), out=tmp_path)
    res = run_sweep(plan, workers=2, figures=False, sensitivity=False)
    assert res.chains == 2 and res.executor.startswith("process pool")
    assert [r["start"] for r in res.rows] == ["cold", "warm", "cold", "warm"]
    ref, got = _distances(reference.rows), _distances(res.rows)
    assert ref.keys() == got.keys()
    for k in ref:
        assert got[k] == pytest.approx(ref[k], abs=1e-4)
    pids = {json.loads((points_dir(tmp_path) / f"{k}.json").read_text())["worker_pid"]
            for k in ref}
    assert len(pids) == 2 and os.getpid() not in pids


def test_dask_local_cluster_gives_the_pool_numbers(reference, tmp_path, monkeypatch, coarse):
    distributed = pytest.importorskip("dask.distributed")
    monkeypatch.setenv("PYTHONPATH", str(ROOT))      # the workers import ski_ocp
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        plan = plan_sweep("hubbard1989-optimal", vary=[VX], overrides=coarse("jumper"),
                          out=tmp_path)
        res = run_sweep(plan, scheduler=cluster.scheduler_address, figures=False,
                        sensitivity=False)
    assert res.chains == 2 and res.executor.startswith("dask")
    ref, got = _distances(reference.rows), _distances(res.rows)
    for k in ref:
        assert got[k] == pytest.approx(ref[k], abs=1e-4)
    assert [r["status"] for r in res.rows] == [r["status"] for r in reference.rows]


def test_unreachable_scheduler_is_an_input_error(tmp_path, coarse):
    pytest.importorskip("dask.distributed")
    plan = plan_sweep("hubbard1989-optimal", vary=["takeoff.vx=23"], overrides=coarse("jumper"),
                      out=tmp_path)
    with pytest.raises(InputError, match="scheduler"):
        run_sweep(plan, scheduler="tcp://127.0.0.1:9", figures=False, sensitivity=False,
                  connect_timeout=2)


# ``ski-ocp sweep`` with a pause after every point written, so that the signals land part-way
# whatever the machine's speed (the pause wraps the point writer here, not in the package)
_SLOW_SWEEP = """
import sys, time
import ski_ocp.app.sweep.chain as sweep
write = sweep.write_point
def slow_write(*args, **kwargs):
    write(*args, **kwargs)
    time.sleep(1.5)
sweep.write_point = slow_write
from ski_ocp.app.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _sweep_process(coarse, out, *extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-c", _SLOW_SWEEP, "sweep", "hubbard1989-optimal", "--vary", VX,
           "--set", coarse("jumper")[0], "--out", str(out), "--no-figures", "-q", *extra]
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def _finished(out):
    return sorted(p.stem for p in points_dir(out).glob("*.json")) if points_dir(out).exists() \
        else []


def _wait_for(proc, out, n, timeout=90):
    t0 = time.time()
    while time.time() - t0 < timeout and proc.poll() is None:
        if len(_finished(out)) >= n:
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("predictor", ["none", "auto"])
def test_killed_sweeps_resume_to_every_point_once_with_the_same_numbers(reference, tmp_path,
                                                                         predictor, coarse):
    out = tmp_path / "sweep"
    p = _sweep_process(coarse, out, "--predictor", predictor)
    assert _wait_for(p, out, 1), "no point finished"
    p.send_signal(signal.SIGTERM)
    p.wait(timeout=30)
    after_term = _finished(out)
    assert 1 <= len(after_term) < 4
    p = _sweep_process(coarse, out, "--resume", "--predictor", predictor)
    assert _wait_for(p, out, len(after_term) + 1), "the resumed sweep finished no point"
    p.kill()                                         # SIGKILL: no clean-up at all
    p.wait(timeout=30)
    after_kill = _finished(out)
    assert set(after_term) <= set(after_kill)
    # a damaged record is never half-read: the point is recomputed
    damaged = after_kill[0]
    (points_dir(out) / f"{damaged}.json").write_text('{"key": "' + damaged + '", "succ')
    plan = plan_sweep("hubbard1989-optimal", vary=[VX], overrides=coarse("jumper"), out=out)
    res = run_sweep(plan, resume=True, figures=False, sensitivity=False, predictor=predictor)
    assert res.skipped == len(after_kill) - 1
    keys = [r["key"] for r in res.rows]
    assert len(keys) == len(set(keys)) == 4
    assert sorted(_finished(out)) == sorted(keys)    # one file per point, no strays counted
    ref = _distances(reference.rows)
    for k, v in _distances(res.rows).items():
        assert v == pytest.approx(ref[k], abs=1e-6)
    assert [r["key"] for r in collect(plan)] == [r["key"] for r in reference.rows]


@pytest.mark.parametrize("first", ["takeoff.vx=23", "takeoff.vx=22"],
                         ids=["restarted-cold", "restarted-from-the-saved-neighbour"])
def test_a_resumed_sweep_gives_the_uninterrupted_sweeps_numbers_to_1e_6(tmp_path, coarse,
                                                                        first):
    """Ipopt stops anywhere within its tolerance, and where depends on the start: at tol 1e-6
    a cold solve of vx 23 lands 2e-5 m from the continued one. Part of the sweep first (the
    kill), then --resume: vx 23 is then solved cold, or vx 22.5 from the saved vx 22 file.
    Every point is polished to the same tolerance, so the numbers agree to 1e-6 whatever the
    start."""
    sets = [f"--set={o}" for o in coarse("jumper") + ["solver.tol=1e-6"]]
    full = "takeoff.vx=22:23:0.5"
    clean, resumed = tmp_path / "clean", tmp_path / "resumed"
    assert cli.main(["sweep", "hubbard1989-optimal", "--vary", full, *sets, "--out",
                     str(clean), "--no-figures", "-q"]) == 0
    assert cli.main(["sweep", "hubbard1989-optimal", "--vary", first, *sets, "--out",
                     str(resumed), "--no-figures", "-q"]) == 0
    assert cli.main(["sweep", "hubbard1989-optimal", "--vary", full, *sets, "--out",
                     str(resumed), "--no-figures", "-q", "--resume"]) == 0
    a = {r["key"]: r for r in read_summary(clean / "summary.csv")}
    b = {r["key"]: r for r in read_summary(resumed / "summary.csv")}
    assert sorted(a) == sorted(b) and len(a) == 3
    starts = {k: json.loads((points_dir(resumed) / f"{k}.json").read_text())["start"] for k in b}
    assert starts[first] == "cold"                  # the part run before the "kill"
    assert any(v != "cold" for v in starts.values())
    for k in a:
        assert a[k]["success"] == b[k]["success"] == "True"
        assert float(b[k]["distance_m"]) == pytest.approx(float(a[k]["distance_m"]), abs=1e-6)
        assert float(b[k]["flight_time_s"]) == pytest.approx(float(a[k]["flight_time_s"]),
                                                             abs=1e-6)


def test_an_infeasible_point_fails_with_its_reason_and_the_rest_complete(tmp_path, coarse):
    # theta must open from 20 deg to >= 45 deg for the landing: at 0.01 rad/s that takes 44 s
    plan = plan_sweep("hubbard1989-optimal", vary=["joint_limits.rate_limit=10,0.01"],
                      overrides=coarse("jumper") + ["solver.max_iter=60"], out=tmp_path)
    res = run_sweep(plan, figures=False, sensitivity=False)
    by = {r["key"]: r for r in res.rows}
    ok, bad = by["joint_limits.rate_limit=10"], by["joint_limits.rate_limit=0.01"]
    assert ok["success"] and ok["distance_m"] > 50
    assert not bad["success"] and bad["status"] != "Solve_Succeeded"
    assert "warm" in bad["reason"] and "cold" in bad["reason"]   # both retries were made
    assert bad["attempts"] == 2
    rec = json.loads((points_dir(tmp_path) / "joint_limits.rate_limit=0.01.json").read_text())
    assert rec["success"] is False and rec["reason"]
    assert [r["key"] for r in res.failed] == ["joint_limits.rate_limit=0.01"]


# --------------------------------------------------------------------------- sensitivity
def test_parametric_sensitivity_matches_finite_differences_and_the_envelope(coarse):
    from ski_ocp import problems
    from ski_ocp.jumper import build
    from ski_ocp.jumper.optimal_flight import OptimalFlight
    from ski_ocp.ocp.sensitivity import parametric_sensitivity
    problem, _ = problems.load("hubbard1989-optimal", coarse("jumper"))
    flight = OptimalFlight(problem)
    sol, _ = flight.solve()
    assert sol.success
    ps = parametric_sensitivity(sol)
    i_dist = ps["terms"].index("distance")
    # the objective's derivative: IFT and envelope theorem are independent computations
    assert np.allclose(ps["dJ_dc"], ps["envelope_dJ_dc"], rtol=1e-3, atol=1e-3)
    nominal, h = build.takeoff(problem), 0.01
    for var, comp in (("vx", 0), ("vy", 1)):
        d = []
        for s in (1, -1):
            to = replace(nominal, **{var: getattr(nominal, var) + s * h})
            other, _ = flight.solve(takeoff=to, guess=sol, multistart=1)
            assert other.success
            d.append(-other.objective_terms["distance"])
        fd = (d[0] - d[1]) / (2 * h)
        col = 6 + comp   # qd0 follows q0 among the constants; d xd0/d vx = d yd0/d vy = 1
        ift = -ps["dterms_dc"][i_dist, col]
        assert ift == pytest.approx(fd, rel=0.02), var
        assert ift > 0                                # more take-off speed, farther


def test_sweep_sensitivity_file_and_figures(reference, tmp_path):
    from ski_ocp.jumper.sweep import sweep_sensitivity
    plan = reference.plan
    sens = sweep_sensitivity(plan, reference.rows)
    dvx = sens["d_distance_d_vx"]
    assert dvx["parametric_ift"] == pytest.approx(dvx["finite_difference_resolves"]["value"],
                                                  rel=0.05)
    sweep_fd = dvx["finite_difference_sweep"]["value"]
    assert sweep_fd == pytest.approx(dvx["parametric_ift"], rel=0.25)   # 1 m/s steps: coarse
    assert "not swept" in sens["d_distance_d_vy"]["finite_difference_sweep"]["note"]
    assert sens["vy_plus_1_1"]["published_m"] == 7.0 and sens["vy_plus_1_1"]["resolved_m"] > 0
    from ski_ocp.app.sweep.plots import plot_sweep
    plan = replace(plan, out=tmp_path)
    paths = plot_sweep(plan, reference.rows, sens)
    assert {p.name for p in paths} == {"distance-vs-vx.png", "flight-time-vs-vx.png"}
    assert all(p.stat().st_size > 10000 for p in paths)


@pytest.mark.slow
def test_a_skier_problem_sweeps_too_the_second_point_warm(tmp_path):
    # skier push points continue on one NLP (v0 is an NLP constant): tests/test_sweep_skier.py
    plan = plan_sweep("skate-push-max-distance", vary=["stroke.v0=4.5,5.5"],
                      overrides=["transcription.intervals=15"], out=tmp_path)
    res = run_sweep(plan, figures=True, sensitivity=False)
    assert all(r["success"] for r in res.rows)
    assert [r["start"] for r in res.rows] == ["cold", "warm"]
    d = [r["distance_m"] for r in res.rows]
    T = 0.8
    # over one stroke the CoM covers about v0*T (friction, drag and the 2° incline take a bit)
    for v0, dist in zip((4.5, 5.5), d):
        assert 0.8 * v0 * T < dist < 1.1 * v0 * T
    assert d[1] > d[0]
    assert (tmp_path / "distance-vs-v0.png").exists()
