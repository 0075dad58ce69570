"""What ``ski-ocp solve`` prints about a jumper result beside the common numbers (named by
its registration in ``app/sports.py``): its starts and the FIS view of its wind."""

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


def result_lines(s) -> list[str]:
    """The starts line, then the wind's lines."""
    return starts_line(s) + wind_lines(s)
