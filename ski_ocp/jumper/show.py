"""What ``ski-ocp show`` writes out for a jumper problem besides its defaults: the links, the
effective aerodynamic scales, the wind as it acts and the take-off a preset stands for."""

from __future__ import annotations

import numpy as np

from ski_ocp.jumper import build
from ski_ocp.jumper.build import JumperSetup
from ski_ocp.jumper.schema import ICR1992_FIELDS, JumperProblem, landing_phase_on


def resolved(problem: JumperProblem, data: dict) -> dict:
    """``data`` (the problem dumped as JSON-able data) with the jumper's derived values
    written in: the links, the effective lift and drag scales, the wind (FIS measuring
    positions), the hill size and the take-off (``vx``, ``vy`` [m/s], angles [deg],
    ``omega`` [rad/s])."""
    setup = build.build_setup(problem)
    data["jumper"]["links"] = {k: v for k, v in setup.links.items() if k != "g"}
    if problem.aerodynamics.kind != "table":
        data["aerodynamics"]["lift_scale"] = setup.aero.lift_scale
        data["aerodynamics"]["drag_scale"] = setup.aero.drag_scale
    else:
        data["aerodynamics"]["lift_scale"] = problem.aerodynamics.lift_scale or 1.0
        data["aerodynamics"]["drag_scale"] = problem.aerodynamics.drag_scale or 1.0
    data["wind"] = _wind_shown(setup, data["wind"])
    data["hill"]["hill_size"] = setup.hill_size
    if problem.hill.kind == "icr2008":
        # the generator's fields a certified hill does not read are left out
        for key in ICR1992_FIELDS + ("profile",):
            data["hill"].pop(key, None)
        data["hill"]["derived"] = certified_points(setup.hill)
        origin = getattr(problem, "_takeoff_origin", None)
        if origin:
            # which of the table's and the in-run's values the hill gave, which the problem
            data["hill"]["derived"]["takeoff"] = {
                "from_the_hill": dict(origin["from_hill"]),
                "given_by_the_problem": dict(origin["given"])}
    else:
        for key in ("file", "certificate"):
            data["hill"].pop(key, None)
    if problem.task == "jump":
        data["landing"]["phase"] = landing_phase_on(problem)
    t = setup.takeoff
    data["takeoff"].update(vx=t.vx, vy=t.vy, angles_deg=list(t.th_deg),
                           omega=t.omega if np.ndim(t.omega) == 0 else list(t.omega))
    return data


def certified_points(hill) -> dict:
    """A certified hill's derived points (docs/HILLS.md) as ``ski-ocp show`` writes them: F,
    P, K, L and U with x, y [m], the slope angle [deg, positive downhill] and the arc length
    from F [m]; K's arc beside the certificate's w, HS (arc F to L) beside w + l2."""
    summary = hill.profile.summary()
    points = {p["name"]: p for p in summary["points"]}
    return {
        "points": {name: {k: points[name][k] for k in ("x_m", "y_m", "slope_deg",
                                                        "arc_from_F_m")}
                   for name in ("F", "P", "K", "L", "U")},
        **{k: summary[k] for k in ("k_arc_from_F_m", "w_m", "hs_m", "w_plus_l2_m")},
    }


def _wind_shown(setup: JumperSetup, wind: dict) -> dict:
    """The wind as it acts: a station field without the unused constant x, y; the FIS
    measuring positions written out."""
    if setup.problem.wind.stations is not None:
        wind = {k: v for k, v in wind.items() if k not in ("x", "y")}
    wind["measure_at"] = list(setup.measuring_positions)
    return wind
