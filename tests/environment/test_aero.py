"""Aerodynamics: the hubbard1989 surrogate (Hubbard et al. 1989; docs/MODELLING.md), the table kind,
and the force directions of the jumper's aerodynamic state."""

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ski_ocp.environment.aero import Hubbard1989Aero, TableAero, write_table
from ski_ocp.errors import InputError
from ski_ocp.jumper.model import Jumper
from ski_ocp.jumper.takeoffs import TAKEOFFS, initial_state

REPO = Path(__file__).resolve().parents[2]
r = np.radians


def test_surrogate_matches_spec_formula_at_a_hand_computed_point():
    """alpha = 30 deg, reference posture: a_s = 30 - 3 ln(1 + e^-5) = 29.979854,
    L/q = 1.2 (0.067 + 0.0123 a_s) = 0.522903, D/q = 0.85 (0.133 + 0.1071 + 0.1575) = 0.33796,
    PM/q = 0.15 sin 5 deg = 0.0130734."""
    L, D, PM = Hubbard1989Aero().areas(r(30), r(20), r(20), r(165))
    assert L == pytest.approx(0.522903, abs=1e-6)
    assert D == pytest.approx(0.33796, abs=1e-6)
    assert PM == pytest.approx(0.0130734, abs=1e-7)


def test_surrogate_posture_terms_at_an_off_reference_point():
    """alpha = 40, theta = 50, sigma = 0, phi = 200 deg, written out term by term."""
    a, dT, dS, dP = 40.0, r(30), r(-20), r(35)
    a_s = a - 3 * math.log1p(math.exp((a - 45) / 3))
    fL = 1 - 0.7 * math.sin(dT) ** 2 - 0.3 * math.sin(dS) ** 2
    fD = 1 + 2.0 * math.sin(dT) ** 2 + 0.8 * math.sin(dS) ** 2 + 0.3 * math.sin(dP) ** 2
    L, D, PM = Hubbard1989Aero().areas(r(40), r(50), r(0), r(200))
    assert L == pytest.approx(1.2 * (0.067 + 0.0123 * a_s) * fL, rel=1e-12)
    assert D == pytest.approx(0.85 * (0.133 + 0.00357 * a + 0.000175 * a * a) * fD, rel=1e-12)
    assert PM == pytest.approx(0.15 * math.sin(r(-5)) + 0.05 * math.sin(r(-35)), rel=1e-12)


def test_posture_factors_equal_one_at_the_reference_posture():
    aero = Hubbard1989Aero(lift_scale=1.0, drag_scale=1.0)
    for a in (0.0, 15.0, 30.0):   # below the plateau a_s = a up to softplus(-5..-15)
        L, D, _ = aero.areas(r(a), r(20), r(20), r(165))
        a_s = a - 3 * math.log1p(math.exp((a - 45) / 3))
        assert L == pytest.approx(0.067 + 0.0123 * a_s, rel=1e-13)
        assert D == pytest.approx(0.133 + 0.00357 * a + 0.000175 * a * a, rel=1e-13)
    # and away from it the lift falls and the drag rises
    L1, D1, _ = aero.areas(r(30), r(20), r(20), r(165))
    for posture in [(50, 20, 165), (20, 60, 165), (20, 20, 220)]:
        L2, D2, _ = aero.areas(r(30), *r(posture))
        assert L2 <= L1 and D2 > D1


def test_lift_saturates_above_the_plateau_and_max_lift_to_drag_is_near_21_deg():
    aero = Hubbard1989Aero()
    a = np.linspace(0, 70, 7001)
    L, D, _ = aero.areas(r(a), r(20), r(20), r(165))
    dL = np.gradient(L, a)
    assert dL[a == 60.0] < 0.01 * dL[a == 20.0]
    ratio = L / D * (0.85 / 1.2)       # unscaled, as Chikazumi's fit
    assert a[np.argmax(ratio)] == pytest.approx(21.0, abs=1.5)
    assert ratio.max() == pytest.approx(1.14, abs=0.02)


def test_every_coefficient_is_overridable():
    base = Hubbard1989Aero()
    doubled = Hubbard1989Aero(lift_scale=2 * base.lift_scale, pm_alpha=0.0)
    L0, D0, _ = base.areas(r(30), r(20), r(20), r(165))
    L1, D1, PM1 = doubled.areas(r(30), r(20), r(20), r(165))
    assert L1 == pytest.approx(2 * L0) and D1 == pytest.approx(D0) and PM1 == pytest.approx(0)
    L, D, PM = base.loads(r(30), r(20), r(20), r(165), dynamic_pressure=300.0)
    assert (L, D, PM) == pytest.approx(tuple(300.0 * c for c in base.areas(r(30), r(20), r(20),
                                                                             r(165))))


def test_surrogate_is_smooth_and_symbolic():
    aero = Hubbard1989Aero()
    x = ca.SX.sym("x", 4)
    out = ca.vertcat(*aero.areas(x[0], x[1], x[2], x[3]))
    f = ca.Function("f", [x], [out, ca.jacobian(out, x)])
    p = r(np.array([45.0, 25.0, 15.0, 170.0]))     # right at the plateau knee
    val, jac = f(p)
    np.testing.assert_allclose(np.array(val.full()).ravel(), aero.areas(*p), rtol=1e-13)
    h = 1e-6
    fd = np.column_stack([(np.array(aero.areas(*(p + h * e))) - np.array(aero.areas(*(p - h * e))))
                          / (2 * h) for e in np.eye(4)])
    np.testing.assert_allclose(np.array(jac.full()), fd, rtol=1e-6, atol=1e-9)


# -- forces on the jumper -------------------------------------------------------------------------
@pytest.mark.parametrize("wind", [(0.0, 0.0), (-3.0, 2.0)])
def test_lift_is_perpendicular_and_drag_antiparallel_to_the_relative_wind(wind):
    jumper = Jumper(wind=wind)
    q, qd = initial_state(jumper, TAKEOFFS["hubbard1989"])
    qd = qd + np.array([0.0, -4.0, 0, 0, 0, 0])
    s = jumper.aero_state(q, qd)
    u = jumper.chain.com_velocity(q, qd) - np.array(wind)
    np.testing.assert_allclose(s["u"], u, rtol=1e-14)
    F = np.array([s["Fx"], s["Fy"]])
    e = u / np.linalg.norm(u)
    lift_dir = np.array([-e[1], e[0]])              # u rotated +90 deg
    assert F @ lift_dir == pytest.approx(s["L"], rel=1e-12)
    assert F @ e == pytest.approx(-s["D"], rel=1e-12)
    assert s["L"] > 0 and s["D"] > 0
    assert s["th0"] == pytest.approx(-math.atan2(u[1], u[0]))
    assert s["alpha"] == pytest.approx(q[2] + s["th0"])
    qdyn = 0.5 * jumper.aero.rho * (u @ u)
    L, D, PM = jumper.aero.loads(s["alpha"], s["theta"], s["sigma"], s["phi"], qdyn)
    assert (s["L"], s["D"], s["PM"]) == pytest.approx((L, D, PM), rel=1e-12)
    d = jumper.chain.com(q) - q[:2]
    assert s["MB"] == pytest.approx(PM + d[0] * F[1] - d[1] * F[0], rel=1e-12)


# -- tables --------------------------------------------------------------------------------------
GRID = {"alpha_deg": [0, 10, 20, 30, 40, 50], "theta_deg": [0, 20, 40, 60],
        "sigma_deg": [0, 20, 40], "phi_deg": [120, 165, 210, 240]}


def test_table_reproduces_the_surrogate_at_grid_points(tmp_path):
    aero = Hubbard1989Aero()
    table = TableAero.from_csv(write_table(aero, tmp_path / "t.csv", GRID))
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = [rng.choice(GRID[k]) for k in ("alpha_deg", "theta_deg", "sigma_deg", "phi_deg")]
        np.testing.assert_allclose(table.areas(*r(p)), aero.areas(*r(p)), rtol=1e-8, atol=1e-12)


def test_shipped_example_table_reproduces_the_surrogate_at_its_grid_points():
    table = TableAero.from_csv(REPO / "problems" / "data" / "hubbard1989_table.csv")
    aero = Hubbard1989Aero()
    assert list(table.axes) == ["alpha_deg", "theta_deg", "sigma_deg", "phi_deg"]
    pts = np.array(np.meshgrid(*table.axes.values(), indexing="ij")).reshape(4, -1)
    np.testing.assert_allclose(np.array(table.areas(*r(pts))), np.array(aero.areas(*r(pts))),
                               rtol=1e-8, atol=1e-10)


def test_table_with_a_subset_of_axes_ignores_the_others_and_is_symbolic(tmp_path):
    aero = Hubbard1989Aero()
    path = write_table(aero, tmp_path / "alpha.csv", {"alpha_deg": np.arange(0, 61, 2.5)})
    table = TableAero.from_csv(path)
    a = r(31.25)       # between grid points: cubic B-spline error only
    got = table.areas(a, r(70), r(-10), r(90))
    np.testing.assert_allclose(got, aero.areas(a, r(20), r(20), r(165)), rtol=2e-4)
    x = ca.SX.sym("x", 4)
    out = ca.vertcat(*table.areas(x[0], x[1], x[2], x[3]))
    f = ca.Function("f", [x], [out, ca.jacobian(out, x)])
    val, jac = f([a, 0, 0, 0])
    np.testing.assert_allclose(np.array(val.full()).ravel(), got, rtol=1e-12)
    assert np.all(np.array(jac.full())[:, 1:] == 0)
    scaled = TableAero.from_csv(path, lift_scale=2.0, drag_scale=0.5)
    Ls, Ds, PMs = scaled.areas(a, 0, 0, 0)
    assert (Ls, Ds, PMs) == pytest.approx((2 * got[0], 0.5 * got[1], got[2]))


def _write(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


HEAD = "alpha_deg,theta_deg,lift_area_m2,drag_area_m2,pitch_moment_m3\n"
GOOD_ROWS = [f"{a},{t},0.5,0.3,0.01\n" for a in (0, 10, 20) for t in (0, 20)]


def test_good_small_table_loads(tmp_path):
    table = TableAero.from_csv(_write(tmp_path, HEAD + "".join(GOOD_ROWS)))
    assert table.areas(r(5), r(10), 0, 0) == pytest.approx((0.5, 0.3, 0.01))


@pytest.mark.parametrize("text, field, fragment", [
    (HEAD.replace("theta_deg", "beta_deg") + "".join(GOOD_ROWS), "beta_deg", "unknown column"),
    (HEAD.replace(",pitch_moment_m3", "") + "0,0,1,1\n", "pitch_moment_m3", "missing"),
    (HEAD + "".join(GOOD_ROWS[:-1]), "alpha_deg,theta_deg", "ragged"),
    (HEAD + "".join(GOOD_ROWS) + GOOD_ROWS[2], "alpha_deg,theta_deg", "duplicate"),
    (HEAD + "".join(GOOD_ROWS[:3]) + "20,0,nan,0.3,0.01\n" + "".join(GOOD_ROWS[4:]),
     "lift_area_m2", "non-finite"),
    (HEAD + "".join(GOOD_ROWS[:3]) + "20,0,0.5,abc,0.01\n" + "".join(GOOD_ROWS[4:]),
     "drag_area_m2", "not a number"),
    (HEAD + "".join(f"{a},0,0.5,0.3,0.01\n" for a in (0, 10, 20)), "theta_deg", "at least 2"),
])
def test_malformed_tables_are_rejected_naming_the_column(tmp_path, text, field, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        TableAero.from_csv(path)
    assert err.value.field == field
    assert fragment in err.value.message
    assert str(path) in str(err.value)


def test_bad_cell_error_names_the_line(tmp_path):
    rows = list(GOOD_ROWS)
    rows[3] = "20,0,0.5,,0.01\n"
    with pytest.raises(InputError) as err:
        TableAero.from_csv(_write(tmp_path, HEAD + "".join(rows)))
    assert err.value.line == 5 and err.value.field == "drag_area_m2"
