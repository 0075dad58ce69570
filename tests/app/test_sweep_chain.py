"""The order in which a sweep chain tries its points (``app/sweep/chain.py``), with a scripted
chain standing in for the jumper's solves: a point starts from its converged neighbour, is
retried cold, then from its other neighbour once that one has converged; a failure never stops
the chain; a resumed chain starts from its saved neighbour; without continuation every point is
solved cold once. The scripted chain decides success from the point's take-off speed and the
kind of start it gets, so every expectation below follows from that rule, not from a recorded
run (no NLP is built or solved here)."""

from __future__ import annotations

import pytest

from ski_ocp.app.sweep import chain as sweep_chain
from ski_ocp.app.sweep.plan import plan_sweep
from ski_ocp.app.sweep.points import points_dir, read_point
from ski_ocp.app.sweep.run import _tasks
from ski_ocp.jumper import sweep as jumper_sweep


class ScriptedChain:
    """JumperChain's interface; the 'solution' of a point is its take-off speed vx, and the
    starts listed in ``fails[vx]`` ('warm', 'cold', 'other') fail."""

    def __init__(self, fails):
        self.fails = fails
        self.calls = []          # (vx, start label, guess) in call order

    def attempt(self, problem, data, guess, label):
        vx = problem.takeoff.vx
        self.calls.append((vx, label, guess))
        kind = "cold" if label == "cold" else ("other" if "other" in label else "warm")
        ok = kind not in self.fails.get(vx, ())
        att = {"start": label, "status": "Solve_Succeeded" if ok else "Infeasible_Problem",
               "success": ok, "iterations": 3, "solve_time_s": 0.01}
        if not ok:
            att["reason"] = f"scripted failure at vx={vx:g}"
        return ({"vx": vx} if ok else None), att, ({"distance_m": 80.0 + vx} if ok else None)

    def finish(self, problem, sol, nums):
        return dict(nums), f"t,vx\n0,{sol['vx']}\n"

    def guess_from_csv(self, path):
        return {"vx": float(path.read_text().splitlines()[1].split(",")[1]), "from": path.name}


@pytest.fixture
def chain_of(tmp_path, monkeypatch):
    """``chain_of(fails, continuation=True, skip=())``: run one chain over vx = 22..25 with
    the scripted chain; returns (records in emission order, the scripted chain, plan)."""
    plan = plan_sweep("hubbard1989-optimal", vary=["takeoff.vx=22:25:1"], out=tmp_path / "s")
    points_dir(plan.out).mkdir(parents=True)

    def run(fails, continuation=True, skip=(), branch_check=False, scripted=None):
        scripted = scripted or ScriptedChain(fails)
        # the registry (app/sports.py) builds the jumper's chain from this name
        monkeypatch.setattr(jumper_sweep, "JumperChain",
                            lambda predictor="auto", corrector="newton": scripted)
        keys = {p.key for p in plan.points}
        task = _tasks(plan, [plan.points], {k for k in keys
                                            if any(k.endswith(f"={v:g}") for v in skip)})[0]
        task["continuation"] = continuation
        task["branch_check"] = branch_check     # (its own tests below)
        records = [r["record"] for r in sweep_chain.run_chain(task)]
        return records, scripted, plan
    return run


def _vx(rec):
    return rec["values"]["takeoff.vx"]


def test_a_point_failing_warm_and_cold_is_retried_from_its_other_neighbour(chain_of):
    records, scripted, plan = chain_of({23.0: {"warm", "cold"}})
    # 24 starts from 22 (the last converged point), then 23 from 24's solution
    assert [(vx, label) for vx, label, _ in scripted.calls] == [
        (22.0, "cold"), (23.0, "warm"), (23.0, "cold"), (24.0, "warm"),
        (23.0, "warm (other neighbour)"), (25.0, "warm")]
    assert scripted.calls[3][2] == {"vx": 22.0}
    assert scripted.calls[4][2] == {"vx": 24.0}
    assert [_vx(r) for r in records] == [22.0, 24.0, 23.0, 25.0]   # 23 once 24 converged
    r23 = records[2]
    assert r23["success"] and r23["start"] == "warm (other neighbour)"
    assert [a["start"] for a in r23["attempts"]] == ["warm", "cold", "warm (other neighbour)"]
    assert r23["total_iterations"] == 9 and r23["distance_m"] == pytest.approx(103.0)
    for p in plan.points:   # every point written, as a finished record of its own problem
        assert read_point(plan.out, p.key, plan.point_hash[p.key])["success"]


def test_a_point_failing_from_every_start_is_recorded_failed_with_each_reason(chain_of):
    records, scripted, plan = chain_of({23.0: {"warm", "cold", "other"}})
    assert [_vx(r) for r in records] == [22.0, 24.0, 23.0, 25.0]
    r23 = records[2]
    assert not r23["success"] and r23["status"] == "Infeasible_Problem"
    assert r23["reason"] == "; ".join(f"{s}: scripted failure at vx=23" for s in (
        "warm", "cold", "warm (other neighbour)"))
    assert all(r["success"] for r in records if _vx(r) != 23.0)
    key23 = next(p.key for p in plan.points if p.value("takeoff.vx") == 23.0)
    saved = read_point(plan.out, key23, plan.point_hash[key23])
    assert saved is not None and not saved["success"]


def test_two_failed_neighbours_in_a_row_the_first_is_given_up_without_a_retry(chain_of):
    records, scripted, _ = chain_of({23.0: {"warm", "cold", "other"}, 24.0: {"warm", "cold"}})
    assert [_vx(r) for r in records] == [22.0, 23.0, 25.0, 24.0]
    r23, r24 = records[1], records[3]
    assert [a["start"] for a in r23["attempts"]] == ["warm", "cold"]   # its other neighbour
    assert not r23["success"]                                         # never converged
    assert r24["success"] and r24["start"] == "warm (other neighbour)"
    assert scripted.calls[-1] == (24.0, "warm (other neighbour)", {"vx": 25.0})
    assert (25.0, "warm", {"vx": 22.0}) in scripted.calls


def test_without_continuation_every_point_is_solved_cold_once(chain_of):
    records, scripted, _ = chain_of({23.0: {"cold"}}, continuation=False)
    assert [(vx, label, g) for vx, label, g in scripted.calls] == [
        (v, "cold", None) for v in (22.0, 23.0, 24.0, 25.0)]
    assert [_vx(r) for r in records] == [22.0, 23.0, 24.0, 25.0]
    assert [r["success"] for r in records] == [True, False, True, True]


def test_a_resumed_chain_starts_from_its_saved_neighbour(chain_of):
    chain_of({})                                         # every point solved and saved
    records, scripted, _ = chain_of({}, skip=(22.0, 23.0))
    assert [_vx(r) for r in records] == [24.0, 25.0]      # the saved points are not redone
    vx, label, guess = scripted.calls[0]
    assert (vx, label) == (24.0, "warm (saved neighbour)")
    assert guess == {"vx": 23.0, "from": "takeoff.vx=23.csv"}   # the neighbour's trajectory
    assert scripted.calls[1][:2] == (25.0, "warm")


def test_an_exception_in_a_solve_fails_that_start_only_with_a_one_line_reason(chain_of,
                                                                               monkeypatch):
    attempt = ScriptedChain.attempt

    def raising(self, problem, data, guess, label):
        if problem.takeoff.vx == 23.0 and label == "warm":
            raise RuntimeError("the NLP broke\nwith a traceback below")
        return attempt(self, problem, data, guess, label)
    monkeypatch.setattr(ScriptedChain, "attempt", raising)
    records, scripted, _ = chain_of({})
    r23 = next(r for r in records if _vx(r) == 23.0)
    assert r23["success"] and r23["start"] == "cold"          # the cold retry converged
    assert r23["attempts"][0] == {"start": "warm", "status": "exception", "success": False,
                                  "reason": "RuntimeError: the NLP broke"}
    assert [_vx(r) for r in records] == [22.0, 23.0, 24.0, 25.0]


class _Result:
    """What ``app.run.run`` returns, as far as a generic point reads it."""

    def __init__(self, vx):
        self.success = vx != 23.0
        self.summary = {"status": "ok" if self.success else "touchdown not found",
                        "iterations": None, "distance_m": 80.0 + vx, "flight_time_s": 4.0,
                        "max_interval_defect": {"position": 1e-6, "angle": 3e-6}}
        self.columns = {"t": [0.0, 1.0], "x": [0.0, vx]}


def test_other_problems_run_each_point_cold_once_and_a_failure_keeps_its_reason(tmp_path,
                                                                                 monkeypatch):
    calls = []

    def fake_run(problem):
        calls.append(problem.takeoff.vx)
        if problem.takeoff.vx == 24.0:
            raise ValueError("no flight")
        return _Result(problem.takeoff.vx)
    monkeypatch.setattr(sweep_chain, "run", fake_run)
    plan = plan_sweep("hubbard1989-rigid", vary=["takeoff.vx=22:25:1"], out=tmp_path / "g")
    task = _tasks(plan, [plan.points], set())[0]
    records = [r["record"] for r in sweep_chain.run_chain(task)]
    assert calls == [22.0, 23.0, 24.0, 25.0]                 # one run per point, in order
    assert [(_vx(r), r["success"]) for r in records] == [
        (22.0, True), (23.0, False), (24.0, False), (25.0, True)]
    assert records[1]["reason"] == "touchdown not found"
    assert records[2]["reason"] == "ValueError: no flight"
    assert records[0]["max_interval_defect"] == 3e-6           # the largest of the defects
    assert all(r["start"] == "cold" and len(r["attempts"]) == 1 for r in records)


class TwoBranches(ScriptedChain):
    """Two branches of optima: A with objective 1 everywhere, B with 24 - vx (better than A
    above vx = 23). A cold start finds the better of the two; a warm start stays on its
    guess's branch. Started cold at vx = 22 (A is best there) the chain follows A to the end,
    where B is better."""

    def __init__(self):
        super().__init__({})

    @staticmethod
    def objective(branch, vx):
        return 1.0 if branch == "A" else 24.0 - vx

    def attempt(self, problem, data, guess, label):
        vx = problem.takeoff.vx
        self.calls.append((vx, label, guess))
        if guess is None:
            branch = min("AB", key=lambda b: self.objective(b, vx))
        else:
            branch = guess["branch"]
        obj = self.objective(branch, vx)
        att = {"start": label, "status": "Solve_Succeeded", "success": True, "iterations": 3,
               "solve_time_s": 0.01}
        return {"vx": vx, "branch": branch}, att, {"objective": obj, "distance_m": -obj}


def test_a_chain_that_followed_a_worse_branch_is_restarted_from_a_cold_end(chain_of):
    records, scripted, plan = chain_of({}, branch_check=True, scripted=TwoBranches())
    # the forward chain on A, then a cold solve at its end (vx = 25), which finds B, better
    assert [(vx, label) for vx, label, _ in scripted.calls[:5]] == [
        (22.0, "cold"), (23.0, "warm"), (24.0, "warm"), (25.0, "warm"),
        (25.0, "cold (branch check)")]
    # B followed back while it is better: 24 improves (0 < 1), 23 does not (1 = 1)
    assert [(vx, label) for vx, label, _ in scripted.calls[5:]] == [
        (24.0, "warm (restarted branch)"), (23.0, "warm (restarted branch)")]
    saved = {p.value("takeoff.vx"): read_point(plan.out, p.key, plan.point_hash[p.key])
             for p in plan.points}
    assert [saved[v]["objective"] for v in (22.0, 23.0, 24.0, 25.0)] == [1.0, 1.0, 0.0, -1.0]
    assert not saved[22.0].get("restarted") and not saved[23.0].get("restarted")
    assert saved[24.0]["restarted"] and saved[25.0]["restarted"]
    check = saved[25.0]["branch_check"]
    assert check["restarted"] and check["continued_objective"] == 1.0
    assert check["cold_objective"] == -1.0
    # one record per point, the restarted ones replacing their first
    assert sorted(_vx(r) for r in records) == [22.0, 23.0, 24.0, 25.0]
    assert {_vx(r): r["objective"] for r in records} == {22.0: 1.0, 23.0: 1.0, 24.0: 0.0,
                                                         25.0: -1.0}


def test_a_chain_on_the_best_branch_keeps_its_points_and_records_the_check(chain_of):
    """A chain whose end agrees with its cold solve (one branch): the end's record gives the
    comparison and nothing is solved again or replaced."""
    class OneBranch(TwoBranches):
        @staticmethod
        def objective(branch, vx):
            return 1.0
    records, scripted, plan = chain_of({}, branch_check=True, scripted=OneBranch())
    assert [label for _, label, _ in scripted.calls] == [
        "cold", "warm", "warm", "warm", "cold (branch check)"]
    last = max(records, key=_vx)
    assert last["branch_check"] == {"continued_objective": 1.0, "cold_objective": 1.0,
                                    "cold_status": "Solve_Succeeded", "restarted": False}
    assert not any(r.get("restarted") for r in records)

