"""Hill profile (docs/MODELLING.md): the ICR-1992 generator, the B-spline profile, arc length,
CSV."""

import math

import casadi as ca
import numpy as np
import pytest

from ski_ocp.environment.hill import Hill
from ski_ocp.errors import InputError


@pytest.fixture(scope="module")
def k89():
    return Hill.k89()


def test_generator_pieces_meet_with_equal_height_and_slope(k89):
    pieces = k89.profile.pieces()
    for (_, _, b, h_left, s_left), (_, a, _, h_right, s_right) in zip(pieces, pieces[1:]):
        assert a == b
        assert h_left(a) == pytest.approx(h_right(a), abs=1e-12)
        assert s_left(a) == pytest.approx(s_right(a), abs=1e-12)
    knoll = pieces[0]
    assert knoll[3](0.0) == pytest.approx(-3.2)
    assert knoll[4](0.0) == pytest.approx(-math.tan(math.radians(37 / 6)))


def test_key_points_follow_the_hill_size_and_slope(k89):
    xK, yK = k89.K
    assert math.hypot(xK, yK) == pytest.approx(89.0)           # w along the chord from T
    assert -yK / xK == pytest.approx(0.54)
    for (xa, ya), (xb, yb), length in [(k89.P, k89.K, 12.0), (k89.K, k89.L, 15.0)]:
        assert math.hypot(xb - xa, yb - ya) == pytest.approx(length)
        assert (ya - yb) / (xb - xa) == pytest.approx(math.tan(math.radians(37)))
    assert k89.F == (0.0, -3.2) and k89.T == (0.0, 0.0)
    assert k89.slope(k89.U[0] + 5) == pytest.approx(0.0, abs=1e-6)


def test_profile_is_c1_at_the_knoll_slope_junction(k89):
    xP = k89.P[0]
    for eps in (1e-3, 1e-5):
        assert k89.height(xP - eps) == pytest.approx(k89.height(xP + eps), abs=2 * eps)
        assert k89.slope(xP - eps) == pytest.approx(k89.slope(xP + eps), abs=1e-3 * eps / 1e-3)
    # the spline keeps the analytic slope at the junction (the curvature step is smoothed)
    assert k89.slope(xP) == pytest.approx(-math.tan(math.radians(37)), abs=1e-3)
    x = np.linspace(0, 250, 20001)
    assert np.max(np.abs(k89.height(x) - k89.profile.height(x))) < 1e-4


def test_profile_spline_is_c2_everywhere(k89):
    """Second derivative continuous: jumps across any point shrink with the step."""
    x = ca.SX.sym("x")
    d2 = ca.Function("d2", [x], [ca.jacobian(k89.slope(x), x)])
    xs = np.array([k89.P[0], k89.L[0], k89.U[0], 40.0])
    for eps in (1e-4, 1e-6):
        jump = np.abs(np.array(d2(xs + eps).full()) - np.array(d2(xs - eps).full()))
        assert np.max(jump) < 1e-3 * eps / 1e-4


def test_k_lies_at_the_spec_arc_length_from_f(k89):
    # docs/MODELLING.md: "K lies at 88.66 m of arc from F"
    assert k89.arc_length(k89.K[0]) == pytest.approx(88.66, abs=0.01)
    assert k89.arc_length(0.0) == pytest.approx(0.0, abs=1e-12)


def test_arc_length_of_a_straight_slope_is_exact():
    beta = math.radians(35.0)
    x = np.linspace(0, 120, 97)
    hill = Hill.from_points(x, -2.0 - x * math.tan(beta), "straight")
    xs = np.array([0.0, 0.1, 33.3, 77.7, 119.9])
    np.testing.assert_allclose(hill.arc_length(xs), xs / math.cos(beta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(hill.jump_distance(xs), xs / math.cos(beta), atol=1e-9)
    np.testing.assert_allclose(hill.x_at_distance(xs / math.cos(beta)), xs, atol=1e-9)
    np.testing.assert_allclose(hill.slope(xs), -math.tan(beta), atol=1e-12)


def test_arc_length_of_a_circular_profile_is_radius_times_angle():
    R, a_max = 60.0, math.radians(50)
    a = np.linspace(0, a_max, 400)
    x = R * np.sin(a)
    y = -R * (1 - np.cos(a))           # a convex knoll falling away from the edge
    hill = Hill.from_points(x, y, "arc")
    xq = R * math.sin(math.radians(40))
    assert hill.arc_length(xq) == pytest.approx(R * math.radians(40), abs=1e-6)


def test_behind_the_edge_the_profile_continues_along_its_tangent(k89):
    s0 = -math.tan(math.radians(37 / 6))      # analytic knoll tangent at F
    x = np.linspace(-4.5, -0.5, 9)
    np.testing.assert_allclose(k89.slope(x), s0, atol=1e-3)
    np.testing.assert_allclose(k89.height(x), -3.2 + s0 * x, atol=1e-3)
    assert np.all(k89.arc_length(x) < 0)


def test_symbolic_height_and_slope_agree_with_numeric(k89):
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [k89.height(x), k89.slope(x), k89.arc_length(x),
                               ca.jacobian(k89.arc_length(x), x)])
    for xv in (5.0, 60.0, 100.0):
        h, s, arc, darc = (float(v) for v in f(xv))
        assert h == pytest.approx(k89.height(xv), rel=1e-14)
        assert s == pytest.approx((k89.height(xv + 1e-6) - k89.height(xv - 1e-6)) / 2e-6,
                                  rel=1e-6)
        assert arc == pytest.approx(k89.arc_length(xv), rel=1e-14)
        assert darc == pytest.approx(math.sqrt(1 + s * s), rel=1e-6)
    assert k89.clearance([60.0, k89.height(60.0) + 0.3]) == pytest.approx(0.3)
    p = ca.SX.sym("p", 2)
    assert float(ca.Function("c", [p], [k89.clearance(p)])([60.0, 0.0])) == \
        pytest.approx(-k89.height(60.0))


def test_csv_round_trip(k89, tmp_path):
    path = k89.to_csv(tmp_path / "k89.csv")
    back = Hill.from_csv(path)
    x = np.linspace(0, 250, 1001)
    np.testing.assert_allclose(back.height(x), k89.height(x), atol=2e-6)
    assert back.arc_length(k89.K[0]) == pytest.approx(k89.arc_length(k89.K[0]), abs=1e-5)
    assert back.name == "k89"


def test_shipped_k89_profile_matches_the_generator(k89):
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "problems" / "data" / "k89_profile.csv"
    shipped = Hill.from_csv(path)
    x = np.linspace(0, 250, 501)
    np.testing.assert_allclose(shipped.height(x), k89.height(x), atol=2e-6)


@pytest.mark.parametrize("text, fragment, line", [
    ("x,z\n0,0\n1,-1\n2,-2\n3,-3\n", "header", 1),
    ("x,y\n0,0\n1,-1\n1,-2\n3,-3\n", "increase", 4),
    ("x,y\n0,0\n2,-1\n1,-2\n3,-3\n", "increase", 4),
    ("x,y\n0,0\n1,nan\n2,-2\n3,-3\n", "non-finite", 3),
    ("x,y\n0,0\n1,abc\n2,-2\n3,-3\n", "not a number", 3),
    ("x,y\n0,0\n1,-1\n2,-2\n", "at least 4", None),
    ("x,y\n0,0\n1,-1,5\n2,-2\n3,-3\n", "fields", 3),
])
def test_bad_profile_csv_is_rejected(tmp_path, text, fragment, line):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        Hill.from_csv(path)
    assert fragment in err.value.message
    assert err.value.line == line
    assert str(path) in str(err.value)


def test_generator_rejects_inconsistent_parameters():
    with pytest.raises(InputError):
        Hill.icr1992(w=89, h_over_n=0.54, s=3.2, beta_p_deg=37, l1=12, l2=15, r2=95, x_end=120)
