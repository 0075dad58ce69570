"""The skier in sweeps: solving push points on one built NLP while only OCP constants vary
(v0, mu, CdA, work budget, glide time), rebuilding it otherwise."""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ski_ocp.ocp.nlp import CollocationNLP
from ski_ocp.results.tables import csv_text, read_csv
from ski_ocp.skier import build, cycle, v2
from ski_ocp.skier.model import SkaterParameters, Skier
from ski_ocp.skier.push import (
    build_push_ocp,
    constants_for,
    point_numbers,
    reference_stroke,
    settings,
    solve_push,
)

# skier push sweeps add the stroke's numbers (names of skier.push.point_numbers)
SKIER_POINT_FIELDS = ("distance_with_glide_m", "final_speed_mps", "no_push_distance_m",
                      "no_push_distance_with_glide_m", "distance_gain_m",
                      "distance_with_glide_gain_m", "distance_with_glide_gain_percent",
                      "mean_speed_gain_mps", "peak_F_leg_N", "peak_F_leg_body_weights",
                      "t_peak_F_leg_s", "t_F_leg_at_bound_s", "F_leg_at_bound_duration_s",
                      "push_impulse_Ns", "push_work_J",
                      "push_work_centroid_s", "mean_F_leg_body_weights", "max_extension_m",
                      "driver_work_J", "friction_loss_J", "drag_loss_J",
                      "energy_balance_residual_J", "objective", "max_constraint_drift",
                      "max_velocity_drift", "max_drift_at_nodes", "nlp_reused",
                      "final_mesh_iterations", "total_iterations")


# problem fields that enter the skier push NLP only as constants (skier.push.constants_for):
# a chain that varies only these re-solves one built NLP
PUSH_CONSTANT_FIELDS = (("stroke", "v0"), ("snow", "mu"), ("air", "cda"),
                        ("control", "max_work"), ("control", "glide_time"))


SKIER_PUSH_TASKS = ("max-distance", "min-effort")


def _push_signature(data: dict) -> str:
    """What the skier push NLP depends on: everything but its constants (v0, mu, CdA, work
    budget, glide time), the name and the sweep block."""
    rest = copy.deepcopy({k: v for k, v in data.items()
                          if k not in ("name", "description", "sweep")})
    for section, key in PUSH_CONSTANT_FIELDS:
        if isinstance(rest.get(section), dict):
            rest[section].pop(key, None)
    return json.dumps(rest, sort_keys=True)


def _push_guess_from_csv(path: Path, labels):
    """A primal warm start from a saved neighbour's push trajectory (after a resume): the
    coordinates, their rates, F_leg and the work state; multipliers start from their init."""
    try:
        cols = read_csv(path)
        g = {"t": cols["t"], "final_time": float(cols["t"][-1]),
             "q": np.column_stack([cols[n] for n in labels]),
             "v": np.column_stack([cols[n + "_d"] for n in labels]),
             "F_leg": cols["F_leg"], "W_push": cols["W_push"]}
    except (OSError, ValueError, IndexError, KeyError):
        return None
    return g


def attempt_record(label: str, sol, stages: list, reused: bool, t0: float) -> dict:
    """A skier chain's attempt: its start, outcome and every Ipopt iteration of its stages
    (a cold start's coarse stage too), timed from ``t0`` (``time.perf_counter``)."""
    return {"start": label, "status": sol.status, "success": bool(sol.success),
            "iterations": int(sum(x["iterations"] for x in stages)),
            "final_mesh_iterations": int(sol.iterations), "stages": stages,
            "nlp_reused": bool(reused), "solve_time_s": time.perf_counter() - t0}

@dataclass
class PushPoint:
    """A push point prepared on the chain's NLP: its settings, the NLP constants and the
    no-push reference stroke at them, and whether the chain's NLP was reused."""
    settings: object
    constants: dict
    reference: object
    reused: bool


class SkierChain:
    """Solves skier push points (skate-push-max-distance / -min-effort), reusing one built NLP
    while only OCP constants vary (``PUSH_CONSTANT_FIELDS``: a v0 sweep), rebuilding it when
    anything else changes (e.g. the ski yaw). Warm: the neighbour's Solution (primal values
    and, on the same NLP, multipliers). Cold: ``skier.push.solve_push`` from the point's own
    no-push stroke (via the coarse mesh), as ``ski-ocp solve`` does — without the Baumgarte
    comparison solve, which a sweep point does not need (the drift-free numbers are the
    result)."""

    def __init__(self):
        self.po, self.nlp, self.signature = None, None, None
        self.current = None      # the PushPoint of the point

    def prepare(self, setup, data) -> PushPoint:
        """The point of a setup on the chain's NLP (built again if it cannot serve it)."""
        st = settings(setup)
        sig = _push_signature(data)
        reused = sig == self.signature and self.po is not None
        if reused:
            c, ref = constants_for(self.po, v0=st.v0, mu=st.mu, CdA=st.CdA,
                                   max_work=st.max_work, glide_time=st.glide_time)
            # the objective's X_cm(0) is a number of the build: reuse only at the same start
            # position (v0 moves the initial velocity, not the position)
            reused = np.allclose(c["q_init"], self.po.constants["q_init"], atol=1e-12)
        if not reused:
            ref = reference_stroke(st)
            self.po = build_push_ocp(st, ref)
            self.nlp = CollocationNLP(self.po.ocp, st.transcription, st.intervals)
            self.signature = sig
            c = dict(self.po.constants)
        self.current = PushPoint(st, c, ref, reused)
        return self.current

    def attempt(self, problem, data, guess, label):
        t0 = time.perf_counter()
        point = self.prepare(build.build_setup(problem), data)
        st, c, ref, reused = point.settings, point.constants, point.reference, point.reused
        po, nlp = self.po, self.nlp
        n_before = len(po.stages)
        if guess is None:
            sol = solve_push(st, ref, po=po, nlp=nlp, constants=c).solution
            label = "cold"
        else:
            sol = nlp.solve(guess=guess, solver_options=st.ipopt, constants=c,
                            jit=st.jit)
            po.stages.append({"intervals": nlp.sizes["N"], "status": sol.status,
                              "iterations": sol.iterations, "solve_s": sol.timings["solve_s"]})
        stages = po.stages[n_before:]
        self.last_attempt = rec = attempt_record(label, sol, stages, reused, t0)
        nums = None
        if sol.success:
            nums = point_numbers(po, sol, c, ref)
        else:
            rec["reason"] = (f"solver did not converge: {sol.status} after {sol.iterations} "
                             f"iterations, worst constraint violation "
                             f"{sol.constraint_violation:.2e}")
        return sol, rec, nums

    def finish(self, problem, sol, nums):
        numbers, ps = nums
        out = {k: v for k, v in numbers.items()
               if k not in ("status", "success", "iterations")}
        # the DAE's quality is its constraint drift (in the record); the interval
        # re-integration of the index-1 DAE (~8 s a point at 40 intervals) is left to
        # ``ski-ocp solve``
        out["max_interval_defect"] = None
        out["nlp_reused"] = self.current.reused
        out["final_mesh_iterations"] = self.last_attempt["final_mesh_iterations"]
        return out, csv_text(ps.columns)

    def guess_from_csv(self, path: Path):
        # the coordinate labels are those of the model, whatever its parameters
        labels = (self.po.skier if self.po is not None
                  else Skier(SkaterParameters())).system.coordinate_labels()
        return _push_guess_from_csv(path, labels)


# --------------------------------------------------------------------------------------------
# steady skating cycles

CYCLE_POINT_FIELDS = ("steady_speed_mps", "mean_speed_mps", "stroke_time_s", "ski_yaw_deg",
                      "track_slope_deg", "power_w", "push_work_J", "driver_work_net_J",
                      "driver_work_positive_J", "driver_work_negative_J", "friction_work_J",
                      "drag_work_J", "potential_change_J", "transfer_loss_J",
                      "transfer_gain_mps", "energy_balance_residual_J",
                      "periodicity_residual_mps", "peak_force_N", "final_extension_m",
                      "active_bounds", "objective", "max_constraint_drift", "nlp_reused",
                      "final_mesh_iterations", "total_iterations",
                      # V2 cycles (skier/v2.py); empty without poles
                      "pole_work_J", "posture_reset_work_J", "pole_share", "poling_time_s",
                      "pole_pushing_time_s", "pole_peak_force_body_weights",
                      "pole_length_at_release_m")

# problem fields that enter the cycle's NLP only as OCP constants (skier/cycle.py)
CYCLE_CONSTANT_FIELDS = (("cycle", "power_w"), ("stroke", "track_slope_deg"), ("snow", "mu"),
                         ("air", "cda"))


def _cycle_signature(data: dict, yaw_free: bool) -> str:
    rest = copy.deepcopy({k: v for k, v in data.items()
                          if k not in ("name", "description", "sweep")})
    fields = CYCLE_CONSTANT_FIELDS + ((("stroke", "ski_yaw_deg"),) if not yaw_free else ())
    for section, key in fields:
        if isinstance(rest.get(section), dict):
            rest[section].pop(key, None)
    return json.dumps(rest, sort_keys=True)


def _time_scaled_guess(stroke, T_new: float, parameters: dict) -> dict:
    """A neighbour's stroke (another stroke time) as samples on [0, T_new] at the same
    fractions of the stroke."""
    scale = T_new / stroke.final_time
    g = {"t": stroke.t * scale, "final_time": T_new}
    for group in (stroke.states, stroke.controls, stroke.algebraics):
        for name, values in group.items():
            g[name] = np.asarray(values)
    g.update(parameters)
    return g


@dataclass
class CyclePoint:
    """A cycle point prepared on the chain's NLP: its settings, the NLP constants and whether
    the chain's NLP was reused."""
    settings: object
    constants: dict
    reused: bool


class CycleChain:
    """Solves steady skating points, reusing one built NLP while only its constants vary
    (power, slope, mu, CdA, a fixed yaw): warm from the neighbour's solution (primal and
    multipliers); a point of another stroke time builds its own NLP and starts from the
    neighbour's stroke stretched onto its duration; cold points as ``ski-ocp solve``."""

    def __init__(self):
        self.co, self.nlp, self.signature = None, None, None
        self.current = None

    def prepare(self, setup, data) -> CyclePoint:
        """The point of a setup on the chain's NLP (built again if it cannot serve it)."""
        st = cycle.settings(setup)
        sig = _cycle_signature(data, st.yaw_free)
        reused = sig == self.signature and self.co is not None
        if not reused:
            if st.poles is not None:
                self.co = v2.build_v2_ocp(st)
                self.nlp = v2.make_nlp(self.co)
            else:
                self.co = cycle.build_cycle_ocp(st)
                self.nlp = cycle.make_nlp(self.co)
            self.signature = sig
        c = {"power_w": st.power, "track_slope": st.slope, "mu": st.mu, "CdA": st.CdA}
        if not st.yaw_free:
            c["ski_yaw"] = st.yaw
        self.current = CyclePoint(st, c, reused)
        return self.current

    def attempt(self, problem, data, guess, label):
        t0 = time.perf_counter()
        point = self.prepare(build.build_setup(problem), data)
        st, c, reused = point.settings, point.constants, point.reused
        co, nlp = self.co, self.nlp
        n_before = len(co.stages)
        poled = st.poles is not None
        if guess is None:
            cs = (v2.solve_v2(st, vo=co, nlp=nlp, constants=c) if poled
                  else cycle.solve_cycle(st, co=co, nlp=nlp, constants=c))
            label = "cold"
        elif poled:
            # a neighbour's two phases, sampled by the engine when of another NLP
            sol = nlp.solve(guess=guess, solver_options=st.ipopt, constants=c, jit=st.jit)
            co.stages.append({"intervals": st.intervals + st.pole_intervals,
                              "status": sol.status, "iterations": sol.iterations,
                              "solve_s": sol.timings["solve_s"]})
            cs = v2.V2Solve(co, nlp, sol, dict(sol.parameters))
        else:
            # a neighbour solved on this very NLP warm-starts it as it is (multipliers too)
            same = getattr(guess, "nlp", None) is nlp
            g = guess
            if not same:
                stroke = guess.phase(cycle.PHASE) if hasattr(guess, "phase") else guess
                g = {cycle.PHASE: _time_scaled_guess(stroke, st.duration,
                                                     dict(getattr(guess, "parameters", {})))}
            sol = nlp.solve(guess=g, solver_options=st.ipopt, constants=c,
                            jit=st.jit)
            co.stages.append({"intervals": st.intervals, "status": sol.status,
                              "iterations": sol.iterations, "solve_s": sol.timings["solve_s"]})
            cs = cycle.CycleSolve(co, nlp, sol, cycle._stroke_of(co, sol), dict(sol.parameters))
        sol = cs.solution
        stages = co.stages[n_before:]
        self.last_attempt = rec = attempt_record(label, sol, stages, reused, t0)
        nums = None
        if sol.success:
            nums = (v2.evaluate if poled else cycle.evaluate)(cs, c)
        else:
            rec["reason"] = f"solver did not converge: {sol.status} after {sol.iterations} " \
                            "iterations"
        return sol, rec, nums

    def finish(self, problem, sol, nums):
        numbers, cols = nums
        out = {k: v for k, v in numbers.items()
               if k not in ("status", "success", "iterations", "driver_work_J",
                            "periodicity_residual", "potential_change_split_J")}
        poles = numbers.get("poles")
        if poles is not None:
            out.update(pole_share=poles["pole_share"], poling_time_s=poles["poling_time_s"],
                       pole_pushing_time_s=poles["pushing_time_s"],
                       pole_peak_force_body_weights=poles["peak_force_body_weights"],
                       pole_length_at_release_m=poles["length_at_release_m"])
        d = numbers["driver_work_J"]
        out.update(driver_work_net_J=d["net"], driver_work_positive_J=d["positive"],
                   driver_work_negative_J=d["negative"],
                   periodicity_residual_mps=numbers["periodicity_residual"]["speed_mps"],
                   active_bounds=";".join(numbers["active_bounds"]),
                   distance_m=numbers["distance_m"], max_interval_defect=None,
                   nlp_reused=self.current.reused,
                   final_mesh_iterations=self.last_attempt["final_mesh_iterations"])
        return out, csv_text(cols)

    def guess_from_csv(self, path: Path):
        return None
