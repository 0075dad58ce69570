"""Cost of a multi-phase NLP against its phases alone (the ``phases`` section of
results/BENCH.md; see docs/PHASES.md).

    python -m ski_ocp.app.bench_phases                      # print the table
    python -m ski_ocp.app.bench_phases --out results/BENCH.md

The problem is two flights of a ball with quadratic drag joined by a bounce (an impact map),
its range at the second landing maximised over the launch angle. For each mesh it reports the
median time of one evaluation of the constraint Jacobian and of the Lagrangian Hessian, and
Ipopt's time per iteration, for the two-phase NLP and for each phase solved alone (the second
flight from the bounce state of the two-phase solution): the target is that the two-phase
costs are the sums of the phases'.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import casadi as ca
import numpy as np

from ski_ocp.ocp import LGR, OCP
from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.ocp.phases import MultiPhaseNLP, MultiPhaseOCP
from ski_ocp.results.sections import update_sections

G, V0, DRAG, RESTITUTION = 9.80665, 10.0, 0.02, 0.6
OPTIONS = {"tol": 1e-10}


def flight(first: bool, start=None) -> OCP:
    """One flight from the ground to the ground; ``start``: the initial state of a second
    flight solved alone."""
    ocp = OCP()
    x, y = ocp.state("x"), ocp.state("y")
    vx, vy = ocp.state("vx"), ocp.state("vy")
    speed = ca.sqrt(vx ** 2 + vy ** 2)
    ocp.set_der(x, vx)
    ocp.set_der(y, vy)
    ocp.set_der(vx, -DRAG * speed * vx)
    ocp.set_der(vy, -G - DRAG * speed * vy)
    ocp.free_time(0.2, 5.0, init=1.4 if first else 0.8)
    ocp.subject_to_final(y, 0.0, 0.0)
    ocp.subject_to_path(y, 0.0, np.inf, at_final=False)
    if first:
        th = ocp.parameter("theta", lb=0.1, ub=1.5, init=0.7)
        for s, value in ((x, 0.0), (y, 0.0), (vx, V0 * ca.cos(th)), (vy, V0 * ca.sin(th))):
            ocp.initial_state(s, value)
        ocp.minimize_mayer(-x, name="range")
    else:
        if start is not None:
            for s, value in zip((x, y, vx, vy), start):
                ocp.initial_state(s, float(value))
        ocp.minimize_mayer(-x, name="range")
    return ocp


def _guess(first: bool):
    vx, vy = V0 * np.cos(0.7), V0 * np.sin(0.7)
    if first:
        return lambda t: {"x": vx * t, "y": vy * t - 0.5 * G * t ** 2, "vx": vx,
                          "vy": vy - G * t, "final_time": 2 * vy / G}
    e = RESTITUTION
    return lambda t: {"x": vx * (2 * vy / G + t), "y": e * vy * t - 0.5 * G * t ** 2,
                      "vx": vx, "vy": e * vy - G * t, "final_time": 2 * e * vy / G}


def _interleaved_medians(calls: dict, repeat: int) -> dict:
    """Median time of each call [s], the calls taken in turn so that the machine's load
    weighs on all of them alike."""
    times = {k: [] for k in calls}
    for _ in range(repeat):
        for k, (fun, args) in calls.items():
            t0 = time.perf_counter()
            fun(*args)
            times[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


def measure(intervals: int, repeat: int = 50) -> dict:
    """Two-phase and phase-alone costs at ``intervals`` per phase (LGR(3))."""
    mp = MultiPhaseOCP()
    mp.add_phase("flight1", flight(True), LGR(3), intervals)
    mp.add_phase("flight2", flight(False), LGR(3), intervals)
    mp.link("flight1", "flight2", map=lambda xa, p: {**xa, "vy": -RESTITUTION * xa["vy"]})
    mnlp = MultiPhaseNLP(mp)
    guess = {"flight1": _guess(True), "flight2": _guess(False)}
    sol = mnlp.solve(guess=guess, solver_options=OPTIONS)
    x_bounce = sol.phase("flight2").states
    start = [x_bounce[n][0] for n in ("x", "y", "vx", "vy")]
    nlps = {"two_phase": (mnlp, sol.scaled_unknowns, sol.constant_values,
                          sol.multipliers["lam_g"], guess)}
    for name, ocp in (("flight1", flight(True)), ("flight2", flight(False, start))):
        nlp = CollocationNLP(ocp, LGR(3), intervals)
        wk, _ = nlp.initial_guess(sol.phase(name))
        nlps[name] = (nlp, wk, np.zeros(0), np.zeros(nlp.ng), _guess(name == "flight1"))
    calls = {}
    for key, (nlp, w, c, lam, _) in nlps.items():
        d = nlp.derivative_functions
        calls[(key, "jac_s")] = (d["jac_g"], (w, c))
        calls[(key, "hess_s")] = (d["hess_lag"], (w, c, 1.0, lam))
    medians = _interleaved_medians(calls, repeat)
    # per iteration: a solve's time less that of the same solve stopped before its first
    # iteration (Ipopt's set-up and first evaluations), over its iterations
    solves = {key: [] for key in nlps}
    iterations = {}
    for _ in range(max(3, repeat // 20)):
        for key, (nlp, _, _, _, g) in nlps.items():
            s = nlp.solve(guess=g, solver_options=OPTIONS)
            s0 = nlp.solve(guess=g, solver_options={**OPTIONS, "max_iter": 0})
            solves[key].append((s.timings["solve_s"] - s0.timings["solve_s"])
                               / max(s.iterations, 1))
            iterations[key] = s.iterations
    rows = {key: {"jac_s": medians[(key, "jac_s")], "hess_s": medians[(key, "hess_s")],
                  "per_iteration_s": statistics.median(solves[key]),
                  "iterations": iterations[key]} for key in nlps}
    alone = {k: rows[k] for k in ("flight1", "flight2")}
    return {"intervals": intervals, "two_phase": rows["two_phase"], "alone": alone,
            "sum_alone": {k: sum(a[k] for a in alone.values())
                          for k in ("jac_s", "hess_s", "per_iteration_s")}}


def markdown(rows) -> str:
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    lines = [f"`python -m ski_ocp.app.bench_phases` — {os.cpu_count()} CPU(s), Python "
             f"{platform.python_version()}, load average (1, 5, 15 min) {load}; a bouncing "
             "ball with drag, two flights of LGR(3) joined by an impact map. Medians of "
             "single evaluations, taken in turn [ms]; per iteration: Ipopt's solve time less that "
             "of the same solve stopped at iteration 0, over its iterations (median of repeated "
             "solves).",
             "",
             "| intervals per phase | Jacobian: two-phase / sum of phases | Hessian: two-phase "
             "/ sum | per Ipopt iteration: two-phase / sum | iterations (two-phase; alone) |",
             "|---|---|---|---|---|"]
    for r in rows:
        t, s = r["two_phase"], r["sum_alone"]
        its = "; ".join(str(a["iterations"]) for a in r["alone"].values())
        lines.append(f"| {r['intervals']} | {1e3 * t['jac_s']:.3f} / {1e3 * s['jac_s']:.3f} | "
                     f"{1e3 * t['hess_s']:.3f} / {1e3 * s['hess_s']:.3f} | "
                     f"{1e3 * t['per_iteration_s']:.2f} / {1e3 * s['per_iteration_s']:.2f} | "
                     f"{t['iterations']}; {its} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ski_ocp.app.bench_phases",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--intervals", type=int, nargs="+", default=[30, 60, 120],
                    help="intervals per phase (default 30 60 120)")
    ap.add_argument("--repeat", type=int, default=50, help="evaluations per median")
    ap.add_argument("--out", help="BENCH.md to write the 'phases' section into")
    args = ap.parse_args(argv)
    text = markdown([measure(n, args.repeat) for n in args.intervals])
    print(text)
    if args.out:
        update_sections(args.out, {"phases": text}, "ski_ocp benchmarks")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
