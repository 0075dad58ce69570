"""What ``ski-ocp solve`` prints about a jumper result beside the common numbers (named by
its registration in ``app/sports.py``): its starts, the FIS view of its wind and the torque
generators' strength sensitivities."""

from __future__ import annotations


def wind_lines(s) -> list[str]:
    """The FIS view of a jumper result's wind: TWG, hill size, compensation."""
    if "wind_measurements" not in s:
        return []
    twg, hs, dw = (s.get(k) for k in ("wind_tangential_mean_mps", "hill_size_m",
                                      "fis_wind_compensation_m"))
    passed = sum(1 for m in s["wind_measurements"] if m.get("passed"))
    return ["wind TWG     " + ("—" if twg is None else f"{twg:+.3f} m/s")
            + f" (tangential, mean of {passed}/{len(s['wind_measurements'])} positions passed)",
            "hill size    " + ("— (none for this profile)" if hs is None else f"{hs:.2f} m"),
            "FIS wind     " + ("—" if dw is None else f"{dw:+.3f} m (compensation added "
                                                       "to the distance)")]


def starts_line(s) -> list[str]:
    """Every start of a multi-start (more than one): its distance, or its status if it did
    not converge, the kept one marked."""
    starts = s.get("starts") or []
    if len(starts) < 2:
        return []
    kept = s.get("guess_used")
    parts = []
    for st in starts:
        d = st.get("distance_m")
        text = f"{d:.3f} m" if d is not None else f"failed ({st.get('status')})"
        parts.append(text + (" (kept)" if st.get("guess") == kept else ""))
    return [f"starts       {len(starts)}: " + ", ".join(parts)]


def sensitivity_lines(sens: dict | None) -> list[str]:
    """The strength sensitivities of a result (``strength.sensitivity_m_per_10pct``, from
    :func:`ski_ocp.jumper.activation.strength_sensitivity`): the joints ranked, each with its
    two generators [m per +10 % of T0]."""
    if not sens:
        return []
    what = {"distance_m": "distance", "jump_height_m": "jump height"}.get(
        sens.get("quantity"), sens.get("quantity"))
    lines = [f"strength     m of {what} per +10 % of a generator's T0 (first order, at this "
             "optimum):"]
    gens = sens["generators"]
    for joint in sens["joints_ranked"]:
        parts = ", ".join(f"{d} {gens[f'{joint}_{d}']:+.4f}" for d in ("ext", "flex")
                          if f"{joint}_{d}" in gens)
        lines.append(f"  {joint:<9s}  {sens['joints'][joint]:+.4f} m ({parts})")
    return lines


def calibrated_jump_lines(s) -> list[str]:
    """``calibrate-strength``: the calibrated athlete's whole jump (``whole_jump``)."""
    wj = s.get("whole_jump")
    if not isinstance(wj, dict):
        return []
    if not wj.get("success"):
        return [f"whole jump   {wj.get('problem')} at scale {wj.get('strength_scale'):.4f}: "
                f"the solver stopped ({wj.get('status')})"]
    return [f"whole jump   {wj['problem']} at scale {wj['strength_scale']:.4f}: "
            f"{wj['distance_m']:.3f} m, v⊥ {wj['takeoff_v_normal_mps']:.2f} m/s, table "
            f"{wj['table_time_s']:.3f} s, peak N {wj['peak_normal_force_bw']:.2f} BW, "
            f"limited by {wj['limits_takeoff']}"]


def result_lines(s) -> list[str]:
    """The starts line, the wind's lines, the strength sensitivities, then a calibration's
    whole jump."""
    strength = s.get("strength") if isinstance(s.get("strength"), dict) else {}
    return (starts_line(s) + wind_lines(s)
            + sensitivity_lines(strength.get("sensitivity_m_per_10pct"))
            + calibrated_jump_lines(s))
