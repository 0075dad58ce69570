"""The jumper in sweeps: solving optimal-flight points on one built NLP while only the take-off
varies (warm-started from the neighbour), and the take-off sensitivity of the distance."""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.build import JumperSetup
from ski_ocp.jumper.optimal_flight import OptimalFlight
from ski_ocp.jumper.statements import (
    Q_NAMES,
    QD_NAMES,
    U_NAMES,
    ipopt_options,
    takeoff_constants,
    wind_constants,
)
from ski_ocp.jumper.tables import solution_columns, solution_numbers, wind_summary
from ski_ocp.ocp.accuracy import interval_defects
from ski_ocp.ocp.continuation import Continuation
from ski_ocp.ocp.sensitivity import constant_offset, parametric_sensitivity
from ski_ocp.ocp.solution import Solution
from ski_ocp.results.tables import csv_text, read_csv

# Hubbard et al. 1989: "1.1 m/s larger vertical takeoff velocity ... increases jump distance in
# the neighborhood of 7 m". Shown beside our numbers, never used as a result.
PUBLISHED_SENSITIVITY = {"delta_vy_mps": 1.1, "delta_distance_m": 7.0,
                         "source": "Hubbard et al. 1989, discussion of Table 2"}


# Problem sections whose values enter the optimal-flight NLP only as constants (see
# ``point_constants``): points differing only there share one built NLP and are continued
# along the path of its constants (the wind's station positions stay part of the NLP).
NLP_CONSTANT_SECTIONS = ("takeoff", "wind")


# the extra summary.csv columns of an optimal-flight sweep: the Newton corrector's iterations
# (of the point's ``iterations``; empty where it was not tried) and the point's CPU time
POINT_FIELDS = ("newton_iterations", "solve_cpu_s")


def point_constants(flight: OptimalFlight, setup: JumperSetup) -> dict:
    """The NLP constants of a point ({name: value}): the take-off's initial state q0, qd0 and
    the wind's station values."""
    jumper = flight.jumper.with_wind(setup.wind)
    return {**takeoff_constants(jumper, setup.takeoff), **wind_constants(jumper)}


def _nlp_signature(data: dict) -> str:
    """What the jumper NLP depends on: everything but its constants' sections (the take-off,
    the wind's values); the wind's station positions and count are part of the NLP."""
    rest = {k: v for k, v in data.items()
            if k not in NLP_CONSTANT_SECTIONS + ("name", "description", "sweep")}
    stations = (data.get("wind") or {}).get("stations")
    rest["wind_stations_x"] = None if stations is None else [s["x"] for s in stations]
    return json.dumps(rest, sort_keys=True)


def _guess_from_csv(path: Path):
    """A primal warm start from a saved neighbour's trajectory (after a resume)."""
    try:
        cols = read_csv(path)
    except (OSError, ValueError, IndexError):
        return None
    g = {"t": cols["t"], "final_time": float(cols["t"][-1])}
    for n in Q_NAMES + QD_NAMES + U_NAMES:
        if n in cols:
            g[n] = cols[n]
    return g


class JumperChain:
    """Solves jumper optimal points, reusing one OptimalFlight while only the take-off varies."""

    def __init__(self, predictor: str = "auto", corrector: str = "newton"):
        self.flight, self.signature = None, None
        self._point = (None, None)      # (problem, setup) of the last point attempted
        self.predictor = predictor      # 'none': Ipopt from the neighbour (no path-following)
        self.corrector = corrector      # 'newton' (Ipopt where it is not accepted) or 'ipopt'
        self.continuation = None

    def guess_from_csv(self, path: Path):
        return _guess_from_csv(path)

    def setup_of(self, problem) -> JumperSetup:
        """The point's setup, built once for its attempts and its finish."""
        if self._point[0] is not problem:
            self._point = (problem, build.build_setup(problem))
        return self._point[1]

    def flight_for(self, setup: JumperSetup, data):
        """The OptimalFlight of a point: the chain's, unless the point's NLP differs."""
        problem = setup.problem
        sig = _nlp_signature(data)
        if sig != self.signature:
            self.flight, self.signature = OptimalFlight(setup), sig
            path = Continuation(self.flight.nlp, ipopt_options(problem), jit=problem.solver.jit,
                                predictor="tangent" if self.predictor == "none"
                                else self.predictor, corrector=self.corrector)
            self.continuation = None if self.predictor == "none" else path
            self.polisher = path
        return self.flight

    def attempt(self, problem, data, guess, label):
        """One solve; returns (Solution | None, attempt record, numbers)."""
        t0, c0 = time.perf_counter(), time.process_time()
        setup = self.setup_of(problem)
        flight = self.flight_for(setup, data)
        takeoff, wind = setup.takeoff, setup.wind
        jumper = flight.jumper.with_wind(wind)
        step = None
        if guess is None:
            sol, info = flight.solve(takeoff=takeoff, wind=wind)
            label = "cold"
        elif (self.continuation is not None and isinstance(guess, Solution)
              and guess.nlp is flight.nlp and guess.success):
            cont = self.continuation
            sol, step = cont.step(guess, cont.constants_vector(point_constants(flight, setup)))
            info = {"guess_used": f"{step.predictor} prediction from the neighbouring solution"}
            if sol is None:   # the chain's cold attempt follows
                sol = guess
        else:
            sol, info = flight.solve(takeoff=takeoff, guess=guess, multistart=1, wind=wind)
        iterations, polish_iterations = int(sol.iterations), None
        if sol.success and (step is None or step.method not in ("failed", "newton")):
            # every point to the same tolerance whatever its start (cold, continued, a saved
            # neighbour after --resume): a resumed sweep is the uninterrupted one. Newton's
            # point is a KKT point of its active set, to the polish's tolerance where rounding
            # allows (ocp/continuation.py, Continuation.newton): not polished again.
            sol, polish_iterations = self.polisher.polish(sol)
        nums = solution_numbers(jumper, flight.hill, sol)
        rec = {"start": label, "status": sol.status, "success": bool(sol.success),
               "iterations": iterations, "solve_time_s": time.perf_counter() - t0,
               "solve_cpu_s": time.process_time() - c0,
               "guess_used": info.get("guess_used"), "polish_iterations": polish_iterations}
        if step is None:
            rec["method"] = "ipopt-cold" if label == "cold" else "ipopt-warm (neighbour)"
        elif step.record_into(rec):
            return None, rec, None
        if not sol.success:
            rec["reason"] = sol.failure_message()
        return sol, rec, nums

    def finish(self, problem, sol, nums):
        flight = self.flight
        out = {"distance_m": nums["distance_m"], "flight_time_s": nums["flight_time_s"],
               "objective": nums["objective"], "objective_terms": nums["objective_terms"],
               "ski_angle_to_slope_deg": nums["ski_angle_to_slope_deg"],
               "constraint_violation": nums["constraint_violation"]}
        try:
            d = interval_defects(sol)
            out["interval_defect_by_kind"] = d.max_by_kind
            out["max_interval_defect"] = float(d.max)
        except Exception as exc:  # informative only; a point is not lost over it
            out["max_interval_defect"] = None
            out["interval_defect_note"] = f"not available: {exc}"
        setup = self.setup_of(problem)
        cols = solution_columns(flight.jumper.with_wind(setup.wind), sol)
        out.update(wind_summary(setup, cols))
        return out, csv_text(cols)


def _sweep_fd(rows, path, nominal_value, other_nominal):
    """d(distance)/d(field) at the nominal value from the sweep's own points: the derivative
    at the nominal value of the quadratic through the three converged points nearest to it
    (along ``path``, the other axes at their nominal values)."""
    pts = []
    for r in rows:
        if not r.get("success") or r.get("distance_m") is None:
            continue
        if any(abs(float(r[p]) - v) > 1e-9 for p, v in other_nominal.items()):
            continue
        pts.append((float(r[path]), float(r["distance_m"])))
    if len(pts) < 2:
        return {"value": None, "note": "fewer than two converged points on this line"}
    lo, hi = min(p[0] for p in pts), max(p[0] for p in pts)
    pts.sort(key=lambda p: abs(p[0] - nominal_value))
    use = sorted(pts[:3])
    x, y = np.array([p[0] for p in use]), np.array([p[1] for p in use])
    deg = min(2, len(use) - 1)
    coef = np.polyfit(x - nominal_value, y, deg)
    out = {"value": float(coef[-2]), "points": [list(p) for p in use],
           "method": f"derivative at the nominal value of the degree-{deg} polynomial through "
                     "the converged sweep points nearest to it"}
    if not lo <= nominal_value <= hi:
        out["note"] = f"nominal value outside the swept range [{lo:g}, {hi:g}]: extrapolated"
    return out


def sweep_sensitivity(plan, rows, h: float = 0.01) -> dict:
    """d(distance)/d(vx), d(distance)/d(vy) at the nominal take-off, three ways (see module)."""
    problem = plan.problem
    setup = build.build_setup(problem)
    flight = OptimalFlight(setup)
    nominal = setup.takeoff
    t0 = time.perf_counter()
    sol, info = flight.solve(takeoff=nominal)
    res = {"nominal": {"vx": nominal.vx, "vy": nominal.vy, "omega": nominal.omega,
                       "status": sol.status}}
    if not sol.success:
        res["note"] = "the nominal point did not converge: no sensitivity"
        return res
    nums = solution_numbers(flight.jumper, flight.hill, sol)
    terms = dict(sol.objective_terms)
    res["nominal"].update(distance_m=nums["distance_m"], flight_time_s=nums["flight_time_s"],
                          objective=sol.objective, regulariser=terms.get("regulariser", 0.0),
                          guess_used=info.get("guess_used"))

    def distance_at(vx, vy):
        to = replace(nominal, vx=vx, vy=vy)
        s, _ = flight.solve(takeoff=to, guess=sol, multistart=1)
        if not s.success:
            s, _ = flight.solve(takeoff=to)
        return solution_numbers(flight.jumper, flight.hill, s)["distance_m"] if s.success \
            else None

    ps = parametric_sensitivity(sol)
    nlp = flight.nlp
    base = takeoff_constants(flight.jumper, nominal)

    def direction(var):
        """dc/dv: the constants are linear in the take-off velocity (qd0 = CM velocity minus
        the rotational part, so d xd0/d vx = d yd0/d vy = 1 and q0 does not move)."""
        moved = takeoff_constants(flight.jumper,
                                  replace(nominal, **{var: getattr(nominal, var) + 1.0}))
        dc = np.zeros(ps["dterms_dc"].shape[1])
        for name, value in moved.items():
            k = constant_offset(nlp, name)
            diff = np.ravel(value) - np.ravel(base[name])
            dc[k:k + diff.size] = diff
        return dc

    names = ps["terms"]
    i_dist = names.index("distance")
    i_reg = names.index("regulariser") if "regulariser" in names else None
    for var in ("vx", "vy"):
        dc = direction(var)
        ift = -float(ps["dterms_dc"][i_dist] @ dc)
        d_reg = float(ps["dterms_dc"][i_reg] @ dc) if i_reg is not None else 0.0
        env_J = float(ps["envelope_dJ_dc"] @ dc)
        plus = distance_at(nominal.vx + (h if var == "vx" else 0.0),
                           nominal.vy + (h if var == "vy" else 0.0))
        minus = distance_at(nominal.vx - (h if var == "vx" else 0.0),
                            nominal.vy - (h if var == "vy" else 0.0))
        fd = (plus - minus) / (2 * h) if plus is not None and minus is not None else None
        # one-sided differences too: they differ where the active set changes nearby (a kink)
        fwd = (plus - nums["distance_m"]) / h if plus is not None else None
        bwd = (nums["distance_m"] - minus) / h if minus is not None else None
        entry = {
            "parametric_ift": ift,
            "envelope": {"dJ_dc": env_J, "ift_dJ_dc": float(ps["dJ_dc"] @ dc),
                         "d_regulariser": d_reg, "distance_estimate": -env_J + d_reg},
            "finite_difference_resolves": {"value": fd, "h": h, "forward": fwd,
                                           "backward": bwd},
        }
        path = f"takeoff.{var}"
        if any(a.path == path for a in plan.axes):
            others = {a.path: _nominal_of(setup, a.path) for a in plan.axes if a.path != path}
            if all(v is not None for v in others.values()):
                entry["finite_difference_sweep"] = _sweep_fd(rows, path,
                                                             getattr(nominal, var), others)
        else:
            entry["finite_difference_sweep"] = {"value": None, "note": f"{path} is not swept"}
        res[f"d_distance_d_{var}"] = entry
    step = PUBLISHED_SENSITIVITY["delta_vy_mps"]
    big = distance_at(nominal.vx, nominal.vy + step)
    res["vy_plus_1_1"] = {
        "linear_m": res["d_distance_d_vy"]["parametric_ift"] * step,
        "resolved_m": (big - nums["distance_m"]) if big is not None else None,
        "published_m": PUBLISHED_SENSITIVITY["delta_distance_m"],
        "published_source": PUBLISHED_SENSITIVITY["source"]}
    res["method"] = (
        "parametric_ift: implicit-function theorem on the KKT system of the converged NLP "
        "(active set from the multipliers, exact Hessian and Jacobian), d(distance)/dp = "
        "-d(Mayer term)/dp; chosen because the distance is not the optimal value (the objective "
        "adds the torque regulariser), so the envelope theorem alone gives d(objective)/dp, not "
        "d(distance)/dp. envelope: dL/dp at the solution = d(objective*)/dp, an independent "
        "check of the IFT's d(objective)/dp; its distance estimate adds the IFT's "
        "d(regulariser)/dp (distance = -(objective - regulariser)). finite_difference_resolves: "
        f"central (and one-sided) differences of warm-started re-solves at ±{h} m/s. "
        "finite_difference_sweep: "
        "the sweep's own points (coarse: the step of the sweep).")
    res["active_set"] = {"active_inequalities": ps["active_inequalities"],
                         "active_bounds": ps["active_bounds"], "tol": ps["active_tol"]}
    res["time_s"] = time.perf_counter() - t0
    res["published_reference"] = PUBLISHED_SENSITIVITY
    res["mesh"] = {"intervals": problem.transcription.intervals,
                   "transcription": sol.transcription.describe()}
    return res


def _nominal_of(setup: JumperSetup, path):
    node = setup.problem
    for part in path.split("."):
        node = getattr(node, part, None)
        if node is None:
            if path in ("takeoff.vx", "takeoff.vy"):
                return getattr(setup.takeoff, path.split(".")[1])
            return None
    return node if isinstance(node, (int, float)) else None
