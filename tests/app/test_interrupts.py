"""Ctrl-C (SIGINT) and SIGTERM stop every command at once, as an interrupt (exit 130 / 143),
never as a failed solve: signals sent to a real ``ski-ocp`` process while Ipopt iterates.

The signal is sent when Ipopt's own log (``solver.print_level=5``) shows an iteration, so it
lands inside the solver whatever the machine's speed. The time bounds are generous properties
("stops within seconds, not after the solve"), not benchmarks.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

from ski_ocp.app.sweep.plan import plan_sweep
from ski_ocp.app.sweep.points import points_dir, read_point
from ski_ocp.app.sweep.run import run_sweep

VX = "takeoff.vx=22.5,23.5,24.5,25.5"
STOP_WITHIN_S = 20.0


def _exit_code(signum):
    return 128 + int(signum)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_jumper_solve_interrupted_in_ipopt_stops_with_128_plus_signal_and_writes_nothing(
        tmp_path, signum, ski_ocp_cli, coarse):
    out = tmp_path / "run"
    cli = ski_ocp_cli(["solve", "hubbard1989-optimal", "--set", *coarse("jumper"), "--set",
                "solver.print_level=5", "--out", str(out), "--no-figures"], tmp_path)
    assert cli.wait_until(lambda: cli.iterations_seen() >= 2), "".join(cli.err)
    code, took = cli.stop(signum)
    assert code == _exit_code(signum), "".join(cli.err)
    assert took < STOP_WITHIN_S
    assert not out.exists() and not Path(str(out) + ".failed").exists()
    assert not list(tmp_path.glob(".run*")), "a staging folder was left behind"
    assert "did not converge" not in "".join(cli.err)


def test_a_skier_solve_interrupted_in_ipopt_stops_before_the_baumgarte_comparison(
        tmp_path, ski_ocp_cli):
    out = tmp_path / "push"
    cli = ski_ocp_cli(["solve", "skate-push-max-distance", "--set",
                       "transcription.intervals=12",
                "--set", "solver.print_level=5", "--out", str(out), "--no-figures"], tmp_path)
    assert cli.wait_until(lambda: cli.iterations_seen() >= 2), "".join(cli.err)
    n_seen = cli.iterations_seen()
    code, took = cli.stop(signal.SIGINT)
    assert code == 130, "".join(cli.err)
    assert took < STOP_WITHIN_S
    assert not out.exists() and not Path(str(out) + ".failed").exists()
    # no second solve started after the interrupt (a new Ipopt run restarts at iteration 0)
    zeros = [ln for ln in cli.out if ln.split()[:1] == ["0"] and len(ln.split()) >= 9]
    assert len(zeros) <= 2, f"{len(zeros)} Ipopt runs started, {n_seen} iterations seen"


def test_a_tracking_sweep_interrupted_in_ipopt_stops_with_130_not_a_failed_point(tmp_path,
                                                                                ski_ocp_cli):
    # the least-squares fit called Ipopt itself: Ctrl-C came back as a failed fit, and the
    # sweep recorded the point as failed and went on to the next one (exit 1)
    out = tmp_path / "sweep"
    cli = ski_ocp_cli(["sweep", "track-synthetic-knee", "--vary",
                       "measurement.sigma_angle=0.005,0.01,0.02", "--set",
                       "solver.print_level=5", "--out", str(out), "--no-figures", "-q"],
                      tmp_path)
    assert cli.wait_until(lambda: len(_finished(out)) >= 1), "".join(cli.err)
    n0 = cli.iterations_seen()
    assert cli.wait_until(lambda: cli.iterations_seen() >= n0 + 2), "".join(cli.err)
    code, took = cli.stop(signal.SIGINT)
    assert code == 130, "".join(cli.err)
    assert took < STOP_WITHIN_S
    kept = _finished(out)
    assert 1 <= len(kept) < 3
    for key in kept:
        assert read_point(out, key)["success"], key
    assert "failed" not in "".join(cli.err)


def _sweep_cli(ski_ocp_cli, out, cwd, coarse, *extra, delay=None):
    env = {"SKI_OCP_TEST_POINT_DELAY": str(delay)} if delay else {}
    return ski_ocp_cli(["sweep", "hubbard1989-optimal", "--vary", VX, "--set", *coarse("jumper"),
                        "--out",
                 str(out), "--no-figures", "-q", *extra], cwd, env)


def _finished(out):
    return sorted(p.stem for p in points_dir(out).glob("*.json"))


def _resume_completes(out, kept, coarse, *overrides):
    plan = plan_sweep("hubbard1989-optimal", vary=[VX], overrides=[*coarse("jumper"), *overrides],
                      out=out)
    res = run_sweep(plan, resume=True, figures=False, sensitivity=False)
    assert res.skipped == len(kept)
    assert not res.failed
    assert sorted(_finished(out)) == sorted(r["key"] for r in res.rows)


def test_a_serial_sweep_interrupted_in_ipopt_stops_keeps_its_points_and_resumes(tmp_path,
                                                                                ski_ocp_cli,
                                                                                coarse):
    out = tmp_path / "sweep"
    cli = _sweep_cli(ski_ocp_cli, out, tmp_path, coarse, "--set", "solver.print_level=5")
    # inside the second point's solve: one point finished, Ipopt iterating again
    assert cli.wait_until(lambda: len(_finished(out)) >= 1), "".join(cli.err)
    n0 = cli.iterations_seen()
    assert cli.wait_until(lambda: cli.iterations_seen() >= n0 + 2), "".join(cli.err)
    kept_at_signal = _finished(out)
    code, took = cli.stop(signal.SIGINT)
    assert code == 130, "".join(cli.err)
    assert took < STOP_WITHIN_S
    kept = _finished(out)
    assert 1 <= len(kept) < 4
    assert len(kept) <= len(kept_at_signal) + 1
    # the interrupted point is not recorded as failed (nor retried cold and finished)
    for key in kept:
        assert read_point(out, key)["success"], key
    _resume_completes(out, kept, coarse, "solver.print_level=5")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_two_worker_sweep_stops_on_a_signal_and_its_workers_with_it(tmp_path, signum,
                                                                     ski_ocp_cli, coarse):
    out = tmp_path / "sweep"
    cli = _sweep_cli(ski_ocp_cli, out, tmp_path, coarse, "--workers", "2", delay=1.0)
    assert cli.wait_until(lambda: len(_finished(out)) >= 1), "".join(cli.err)
    code, took = cli.stop(signum)
    assert code == _exit_code(signum), "".join(cli.err)
    assert took < STOP_WITHIN_S
    kept = _finished(out)
    time.sleep(3.0)   # a surviving worker would go on writing points
    assert _finished(out) == kept
    assert 1 <= len(kept) < 4
    _resume_completes(out, kept, coarse)
