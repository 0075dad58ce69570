"""Sweeps of the skate skier's push OCP (docs/MODELLING.md) over the initial glide speed:
warm-started continuation on one built NLP, the stroke's numbers in the summary, the figures,
resume, and the physics of the v0 dependence.

Without air drag the push problem is Galilean invariant along the ski line (the ski's
orientation is fixed, every rotation is prescribed in time, Coulomb friction does not depend
on the speed and the incline's potential is linear in the glide), so the optimal push must not
depend on v0 at all and the distance must grow by exactly delta_v0 cos(yaw) (T + T_glide);
air drag is what breaks the invariance."""

from __future__ import annotations

import csv
import math
import shutil

import numpy as np
import pytest

from ski_ocp.app.sweep.plan import plan_sweep
from ski_ocp.app.sweep.points import points_dir
from ski_ocp.app.sweep.run import run_sweep
from ski_ocp.results.tables import read_csv
from ski_ocp.skier.sweep import SKIER_POINT_FIELDS

V0 = "stroke.v0=4.5:5.5:0.5"
T, T_GLIDE, YAW_DEG = 0.8, 0.5, 15.0     # skate-push-max-distance's stroke


def _sweep(coarse, out, vary=V0, extra=(), **kw):
    plan = plan_sweep("skate-push-max-distance", vary=[vary],
                      overrides=coarse("skier") + list(extra),
                      out=out)
    # (the best-branch check, one more cold solve per chain, has its own tests:
    # tests/app/test_sweep_chain.py, and tests/app/test_sweep.py on the jumper)
    kw.setdefault("branch_check", False)
    return run_sweep(plan, sensitivity=False, **kw)


@pytest.fixture(scope="module")
def warm(tmp_path_factory, coarse):
    return _sweep(coarse, tmp_path_factory.mktemp("warm"), figures=True)


@pytest.fixture(scope="module")
def cold(tmp_path_factory, coarse):
    return _sweep(coarse, tmp_path_factory.mktemp("cold"), figures=False, continuation=False)


def _profiles(res):
    return [read_csv(points_dir(res.plan.out) / f"{r['key']}.csv") for r in res.rows]


def test_v0_points_reuse_one_nlp_warm_from_their_neighbour(warm):
    rows = warm.rows
    assert [r["stroke.v0"] for r in rows] == [4.5, 5.0, 5.5]
    assert all(r["success"] for r in rows)
    assert [r["start"] for r in rows] == ["cold", "warm", "warm"]
    assert [r["nlp_reused"] for r in rows] == [False, True, True]


def test_warm_points_reach_the_cold_optimum_in_fewer_iterations(warm, cold):
    assert all(r["start"] == "cold" for r in cold.rows)
    for w, c in zip(warm.rows[1:], cold.rows[1:]):
        assert w["key"] == c["key"]
        assert w["iterations"] <= c["iterations"], (w["key"], w["iterations"], c["iterations"])
        assert w["distance_with_glide_m"] == pytest.approx(c["distance_with_glide_m"], abs=1e-6)
        assert w["peak_F_leg_N"] == pytest.approx(c["peak_F_leg_N"], rel=1e-5)


def test_summary_carries_the_stroke_numbers_and_they_obey_the_bounds(warm):
    with open(warm.plan.out / "summary.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 3
    for name in SKIER_POINT_FIELDS + ("distance_m", "iterations", "start"):
        assert name in table[0]
    for row, r in zip(table, warm.rows):
        assert float(row["distance_with_glide_m"]) == pytest.approx(r["distance_with_glide_m"])
        # the push pays: more than the no-push stroke, within the force and work bounds
        assert float(row["distance_with_glide_gain_m"]) > 0
        assert float(row["distance_gain_m"]) > 0
        assert float(row["peak_F_leg_body_weights"]) <= 1.5 + 1e-6
        assert float(row["push_work_J"]) <= 200.0 + 1e-3
        assert 0.0 <= float(row["t_peak_F_leg_s"]) <= T
        assert float(row["max_drift_at_nodes"]) <= 1e-8
        # push + drivers - losses - potential change = kinetic change (collocation error)
        assert abs(float(row["energy_balance_residual_J"])) < 0.05
    d = [r["distance_with_glide_m"] for r in warm.rows]
    assert d[0] < d[1] < d[2]


def test_air_drag_alone_makes_the_optimal_push_depend_on_v0(warm, tmp_path, coarse):
    nodrag = _sweep(coarse, tmp_path, vary="stroke.v0=4.5,5.5", extra=["air.drag=false"],
                    figures=False)
    a, b = nodrag.rows
    assert a["success"] and b["success"]
    dv = b["stroke.v0"] - a["stroke.v0"]
    shift = dv * math.cos(math.radians(YAW_DEG))
    # Galilean invariance: the same push, the same gain, the distance shifted by the boost
    assert b["distance_with_glide_gain_m"] == pytest.approx(a["distance_with_glide_gain_m"],
                                                            abs=1e-6)
    assert b["distance_with_glide_m"] - a["distance_with_glide_m"] == pytest.approx(
        shift * (T + T_GLIDE), abs=1e-6)
    assert b["distance_m"] - a["distance_m"] == pytest.approx(shift * T, abs=1e-6)
    pa, pb = _profiles(nodrag)
    nodrag_dF = float(np.max(np.abs(pa["F_leg"] - pb["F_leg"])))
    assert nodrag_dF < 0.05                                  # N, of a ~1100 N peak
    # with drag the faster skier loses more of the push's sideways shift to drag: the gain
    # falls with v0 by far more than the solver tolerance, and the profiles move apart
    gains = [r["distance_with_glide_gain_m"] for r in warm.rows]
    assert gains[0] > gains[1] > gains[2]
    assert gains[0] - gains[2] > 1e-5
    p = _profiles(warm)
    drag_dF = float(np.max(np.abs(p[0]["F_leg"] - p[2]["F_leg"])))
    assert drag_dF > 5 * nodrag_dF


def test_skier_sweep_figures(warm):
    names = {p.name for p in warm.figures}
    assert {"push-profiles-vs-v0.png", "gain-vs-v0.png", "peak-force-vs-v0.png",
            "distance-vs-v0.png"} <= names
    assert all(p.stat().st_size > 10000 for p in warm.figures)
    readme = (warm.plan.out / "README.md").read_text()
    assert "peak F_leg" in readme and "stroke.v0=5" in readme


def test_a_lost_point_resumes_warm_from_its_saved_neighbour(warm, tmp_path, coarse):
    out = tmp_path / "resumed"
    shutil.copytree(warm.plan.out, out)
    lost = warm.rows[-1]["key"]
    (points_dir(out) / f"{lost}.json").unlink()
    plan = plan_sweep("skate-push-max-distance", vary=[V0], overrides=coarse("skier"), out=out)
    res = run_sweep(plan, resume=True, figures=False, sensitivity=False)
    assert res.skipped == 2
    row = res.rows[-1]
    assert row["key"] == lost and row["success"]
    assert row["start"] == "warm (saved neighbour)"
    assert row["distance_with_glide_m"] == pytest.approx(warm.rows[-1]["distance_with_glide_m"],
                                                         abs=1e-6)


def test_a_yaw_sweep_rebuilds_the_nlp_and_a_larger_yaw_gains_more(tmp_path, coarse):
    # the yaw is not an NLP constant: every point is rebuilt, still warm from its neighbour;
    # the push moves the CoM's X only through the sideways shift times sin(yaw) (docs/MODELLING.md)
    res = _sweep(coarse, tmp_path, vary="stroke.ski_yaw_deg=10,15", figures=False)
    a, b = res.rows
    assert a["success"] and b["success"]
    assert [a["nlp_reused"], b["nlp_reused"]] == [False, False]
    assert b["start"] == "warm"
    assert b["distance_with_glide_gain_m"] > a["distance_with_glide_gain_m"] > 0


def test_a_sweep_point_is_the_optimum_a_single_solve_finds(warm, coarse):
    # ski-ocp solve's path (ski_ocp.app.run.run, cold, own NLP) against the warm-started point
    from ski_ocp import problems
    from ski_ocp.app.run import run
    problem, _ = problems.load("skate-push-max-distance", coarse("skier") + ["stroke.v0=5.0"])
    summary = run(problem).summary
    point = warm.rows[1]
    assert point["stroke.v0"] == 5.0 and summary["success"]
    for name in ("distance_m", "distance_with_glide_m", "no_push_distance_with_glide_m",
                 "distance_with_glide_gain_m", "final_speed_mps"):
        assert point[name] == pytest.approx(summary[name], abs=1e-6), name
    assert point["push_impulse_Ns"] == pytest.approx(summary["push_impulse_Ns"], rel=1e-5)
    assert point["push_work_J"] == pytest.approx(summary["energy_budget_J"]["push_work_J"],
                                                 abs=1e-4)
