"""The poles on the skier (skier/poles.py): settings, the plant geometry, the force and its power,
the pole share of propulsion, and the push stroke with poles on a coarse mesh."""

import casadi as ca
import numpy as np
import pytest

from ski_ocp import problems
from ski_ocp.errors import InputError
from ski_ocp.ocp import CollocationNLP
from ski_ocp.skier import push
from ski_ocp.skier.build import build_setup
from ski_ocp.skier.model import SkaterParameters, Skier
from ski_ocp.skier.poles import (
    SHOULDER,
    Poles,
    PoleSettings,
    pole_share,
    poled_push_guess,
    poled_push_ocp,
    snow_reaction_across,
    track_normal,
)
from ski_ocp.skier.transfer import ski_direction

YAW_DEG = 15.0


def _skier(slope_deg=0.0, yaw_deg=YAW_DEG):
    p = SkaterParameters(law="cosine", track="incline", track_slope_deg=slope_deg,
                         ski_yaw_deg=yaw_deg, duration=0.8, drive_extension=False)
    return Skier(p)


def _plant(slope_deg=0.0, settings=None, v0=5.0):
    """The poles, the start posture gliding at v0 and the tip planted from it."""
    sk = _skier(slope_deg)
    poles = Poles(sk, settings)
    q, qd = sk.consistent_actuated_state(v0, 0.5)
    tip, l0, h = (np.array(x).ravel() for x in poles.plant_function()(q))
    return sk, poles, q, qd, tip, float(l0[0]), float(h[0])


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    _, _, q, _, _, _, _ = _plant()
    for _ in range(n):
        yield q + 0.3 * rng.standard_normal(18), 3.0 * rng.standard_normal(18)


def _evaluate(poles, q, qd, F, tip):
    return {k: np.array(v).ravel() for k, v in poles.function()(q=q, qd=qd, F=F, tip=tip).items()}


# --------------------------------------------------------------------------------------------
# settings

@pytest.mark.parametrize("field, value", [
    ("length", 0.0), ("length", -1.2), ("reach", -0.01), ("plant_angle_deg", 0.0),
    ("plant_angle_deg", 90.0), ("plant_angle_deg", -10.0), ("plant_angle_deg", 120.0),
    ("max_force_body_weights", -0.1), ("max_work_share", -0.2), ("max_work_share", 1.5),
    ("min_duration", 0.0), ("length", float("nan")), ("reach", float("inf")),
    ("max_force_body_weights", float("nan")), ("max_duration", 0.05), ("reach", "far"),
])
def test_bad_pole_settings_are_refused_in_one_line_naming_the_field(field, value):
    with pytest.raises(InputError) as err:
        PoleSettings(**{field: value})
    assert err.value.field == f"poles.{field}"
    assert str(err.value).startswith(f"poles.{field}: ") and "\n" not in str(err.value)


def test_default_pole_settings_are_valid_and_bound_force_work_and_poling_time():
    st = PoleSettings()
    assert st.max_force(75 * 9.81) == pytest.approx(0.6 * 75 * 9.81)
    assert st.max_work(200.0) == pytest.approx(100.0)
    assert st.duration_bounds(0.8) == (0.1, 0.8)
    with pytest.raises(InputError, match="poles.min_duration"):
        st.duration_bounds(0.05)


# --------------------------------------------------------------------------------------------
# geometry: the plant

@pytest.mark.parametrize("slope_deg", [0.0, 3.0])
def test_planted_tip_is_on_the_track_plane_behind_the_shoulder_at_the_plant_angle(slope_deg):
    sk, poles, q, qd, tip, l0, h = _plant(slope_deg)
    psi, slope = np.radians(YAW_DEG), np.radians(slope_deg)
    # the track plane from the two ski lines directly: normal e_B x e_A, through the ski origin
    e_A = np.array(ski_direction(psi, slope, 1)).ravel()
    e_B = np.array(ski_direction(psi, slope, -1)).ravel()
    n = np.cross(e_B, e_A)
    n /= np.linalg.norm(n)
    assert n[2] > 0
    R1 = q[0:3]
    R_S = _evaluate(poles, q, qd, 0.0, tip)["shoulder"]
    h_S = float(np.dot(n, R_S - R1))
    assert h == pytest.approx(h_S, rel=1e-12)
    assert np.dot(n, tip - R1) == pytest.approx(0.0, abs=1e-12)           # on the plane
    assert tip[1] == pytest.approx(R_S[1], abs=1e-12)                     # vertical X-plane
    assert tip[0] < R_S[0]                                                # behind
    line = R_S - tip
    l_at_plant = np.linalg.norm(line)
    beta = np.radians(75.0)
    assert l0 == pytest.approx(h_S / np.sin(beta), rel=1e-12)
    assert l_at_plant == pytest.approx(l0, rel=1e-12)
    assert np.degrees(np.arcsin(np.dot(n, line) / l_at_plant)) == pytest.approx(75.0, abs=1e-9)
    assert _evaluate(poles, q, qd, 0.0, tip)["length"][0] == pytest.approx(l0, rel=1e-12)


def test_track_plane_rises_along_x_on_a_slope_and_is_horizontal_on_the_flat():
    psi = np.radians(YAW_DEG)
    flat = np.array(track_normal(psi, 0.0)).ravel()
    assert np.allclose(flat, [0, 0, 1], atol=1e-15)
    n = np.array(track_normal(psi, np.radians(3.0))).ravel()
    assert n[1] == 0 and n[0] < 0 < n[2]
    # every ski line of either ski lies in it
    for side in (1, -1):
        assert np.dot(n, np.array(ski_direction(psi, np.radians(3.0), side)).ravel()) == \
            pytest.approx(0.0, abs=1e-15)


def test_plant_angle_sets_the_plant_length():
    *_, l_75, h = _plant(0.0)
    *_, l_60, h_60 = _plant(0.0, PoleSettings(plant_angle_deg=60.0))
    assert h_60 == pytest.approx(h, rel=1e-14)
    assert l_60 / l_75 == pytest.approx(np.sin(np.radians(75)) / np.sin(np.radians(60)))


# --------------------------------------------------------------------------------------------
# the force

def test_pole_force_line_passes_through_the_fixed_tip_at_random_states():
    sk, poles, _, _, tip, _, _ = _plant(3.0)
    s = sk.system
    # a force on a rigid body has the same generalised force at every body point on its line of
    # action: apply the pole force at the point of body 3 that coincides with the tip
    r_local = ca.SX.sym("r", 3)
    J = ca.Function("J", [s.q, r_local],
                    [ca.jacobian(s.body(sk.upper).R + ca.mtimes(s.body(sk.upper).A, r_local),
                                 s.q)])
    f_A = ca.Function("A", [s.q], [s.body(sk.upper).A])
    for q, qd in _random_states(6, seed=4):
        out = _evaluate(poles, q, qd, 300.0, tip)
        R3, A3 = q[12:15], np.array(f_A(q))
        at_tip = A3.T @ (tip - R3)
        Q_tip = np.array(J(q, at_tip)).T @ out["force"]
        assert np.allclose(out["generalised_force"], Q_tip, rtol=1e-10, atol=1e-9)
        # and the force points from the tip to the shoulder, of size F_p
        assert np.linalg.norm(out["force"]) == pytest.approx(300.0, rel=1e-12)
        assert np.dot(out["force"], out["shoulder"] - tip) > 0


def test_generalised_pole_force_has_the_power_F_times_the_rate_of_the_pole_line():
    sk, poles, _, _, tip, _, _ = _plant(3.0)
    for q, qd in _random_states(6, seed=5):
        F = 412.0
        out = _evaluate(poles, q, qd, F, tip)
        power = float(np.dot(out["generalised_force"], qd))
        assert power == pytest.approx(F * out["rate"][0], rel=1e-10, abs=1e-9)
        assert out["power"][0] == pytest.approx(power, rel=1e-10, abs=1e-9)
        # l' is the shoulder's velocity along the line, by finite differences of l
        h = 1e-7
        lp = _evaluate(poles, q + h * qd, qd, F, tip)["length"][0]
        lm = _evaluate(poles, q - h * qd, qd, F, tip)["length"][0]
        assert out["rate"][0] == pytest.approx((lp - lm) / (2 * h), rel=1e-6, abs=1e-7)


@pytest.mark.parametrize("slope_deg", [0.0, 3.0])
def test_pole_force_pushes_the_body_forward_and_up_at_the_plant(slope_deg):
    _, poles, q, qd, tip, _, _ = _plant(slope_deg)
    out = _evaluate(poles, q, qd, 400.0, tip)
    assert out["force"][0] > 0 and out["force"][2] > 0
    # on body 3's translation, the generalised force is the force itself
    assert np.allclose(out["generalised_force"][12:15], out["force"], rtol=1e-12)
    assert out["generalised_force"][12] > 0 and out["generalised_force"][14] > 0
    # and nothing acts on the ski or the lower leg directly
    assert np.all(out["generalised_force"][:12] == 0)


def test_zero_pole_force_gives_zero_generalised_force():
    _, poles, _, _, tip, _, _ = _plant(3.0)
    for q, qd in _random_states(3, seed=6):
        out = _evaluate(poles, q, qd, 0.0, tip)
        assert np.all(out["generalised_force"] == 0) and out["power"][0] == 0


def test_shoulder_point_is_fixed_in_body_3():
    sk, poles, q, qd, _, _, _ = _plant(0.0)
    s = sk.system
    f = ca.Function("S", [s.q], [poles.shoulder, s.body(sk.upper).R, s.body(sk.upper).A])
    for q, _ in _random_states(3, seed=7):
        R_S, R3, A3 = (np.array(x) for x in f(q))
        assert np.allclose(A3.T @ (R_S.ravel() - R3.ravel()), SHOULDER, atol=1e-14)


# --------------------------------------------------------------------------------------------
# the pole share

def test_pole_share_counts_the_pole_forward_impulse_and_the_positive_forward_snow_reaction():
    t = np.linspace(0.0, 0.8, 801)
    beta = np.radians(75.0)
    F = np.where(t <= 0.2, 450.0 * np.sin(np.pi * t / 0.2) ** 2, 0.0)   # then released
    pole = F[:, None] * np.array([np.cos(beta), 0.0, np.sin(beta)])       # forward and up
    pole_x = np.cos(beta) * 450.0 * 0.1
    reaction = np.zeros((3, t.size))
    reaction[0] = 300.0 * np.sin(2 * np.pi * t / 0.8)  # forward half the stroke, backward after
    reaction[1] = 50.0
    res = pole_share(t, pole, reaction)
    assert res.pole_impulse == pytest.approx(pole_x, rel=1e-6)
    leg = 300.0 * 0.8 / np.pi                     # the positive half-wave only
    assert res.leg_impulse == pytest.approx(leg, rel=1e-4)
    assert res.share == pytest.approx(pole_x / (pole_x + leg), rel=1e-4)
    # no poles: share zero; no leg propulsion: share one
    assert pole_share(t, 0 * pole, reaction).share == 0.0
    assert pole_share(t, pole, -np.abs(reaction)).share == 1.0


def test_pole_share_takes_quadrature_weights():
    t = np.array([0.0, 0.1, 0.3])
    pole = np.array([[10.0, 0, 0], [20.0, 0, 0], [0.0, 0, 0]])
    reaction = np.array([[5.0, 0, 0], [-5.0, 0, 0], [10.0, 0, 0]])
    w = np.array([0.05, 0.15, 0.1])
    res = pole_share(t, pole, reaction, weights=w)
    assert res.pole_impulse == pytest.approx(0.5 + 3.0)
    assert res.leg_impulse == pytest.approx(0.25 + 1.0)


def test_snow_reaction_across_the_ski_is_horizontal_and_perpendicular_to_its_line():
    sk = _skier(3.0)
    s = sk.system
    lam = ca.SX.sym("lam", s.m)
    f = ca.Function("r", [s.q, lam], [snow_reaction_across(sk, lam)])
    _, _, q, _, _, _, _ = _plant(3.0)
    rng = np.random.default_rng(8)
    lam_v = rng.standard_normal(s.m)
    r = np.array(f(q, lam_v)).ravel()
    e_A = np.array(ski_direction(np.radians(YAW_DEG), np.radians(3.0), 1)).ravel()
    assert r[2] == 0 and np.dot(r, e_A) == pytest.approx(0.0, abs=1e-12)
    k = s.constraint_names.index("ski_snow.no_lateral_slip")
    assert np.linalg.norm(r) == pytest.approx(abs(lam_v[k]), rel=1e-12)
    # it is that constraint's part of the reaction on the ski, -Cq^T lam on R1
    only = np.zeros(s.m)
    only[k] = lam_v[k]
    Cq = np.array(ca.Function("Cq", [s.q], [s.Cq()])(q))
    assert np.allclose(r, -(Cq.T @ only)[0:3], atol=1e-14)


# --------------------------------------------------------------------------------------------
# the poling phase in a statement: the push stroke with poles (coarse mesh)

N_COARSE = 10


def _push_settings(*sets):
    pr, _ = problems.load("skate-push-max-distance",
                          [f"transcription.intervals={N_COARSE}", *sets])
    return push.settings(build_setup(pr))


def _solve_poled(st, settings, ref):
    pp = poled_push_ocp(st, settings)
    nlp = CollocationNLP(pp.ocp, st.transcription, N_COARSE)
    sol = nlp.solve(guess=poled_push_guess(pp, ref), solver_options=st.ipopt)
    assert sol.success, sol.status
    return pp, sol


def test_poled_push_with_the_pole_force_bounded_to_zero_is_the_push_optimum():
    st = _push_settings()
    ref = push.reference_stroke(st)
    base = push.solve_push(st, ref, intervals=N_COARSE).solution
    assert base.success, base.status
    # a reach the glide cannot use up: only the force bound may tell the two apart
    _, sol = _solve_poled(st, PoleSettings(max_force_body_weights=0.0, reach=10.0), ref)
    assert sol.objective == pytest.approx(base.objective, abs=1e-6)
    for name in ("q", "v", "W_push"):
        assert np.allclose(np.asarray(sol.states[name]), np.asarray(base.states[name]),
                           atol=1e-6, rtol=0)
    assert np.allclose(sol.controls["F_leg"], base.controls["F_leg"], atol=1e-6 * 735.0)
    assert np.max(np.abs(sol.states["W_pole"])) < 1e-9


def test_poled_push_solves_with_the_tips_planted_the_reach_and_the_budgets_held():
    # from a slow glide (1 m/s) the arms' reach lasts the whole 0.8 s stroke
    st = _push_settings("stroke.v0=1.0")
    ref = push.reference_stroke(st)
    poles = PoleSettings()
    pp, sol = _solve_poled(st, poles, ref)
    pm = pp.forces.poles
    s = pp.skier.system
    q = np.atleast_2d(sol.states["q"])
    tip = np.ravel(sol.parameters["pole_tip"])
    l0 = float(np.ravel(sol.parameters["pole_plant_length"])[0])
    plant_tip, plant_length, _ = (np.array(x).ravel() for x in pm.plant_function()(q[0]))
    assert np.allclose(tip, plant_tip, atol=1e-8) and l0 == pytest.approx(plant_length[0],
                                                                          abs=1e-8)
    length = ca.Function("l", [s.q, pm.tip], [pm.length]).map(q.shape[0])
    ell = np.array(length(q.T, tip)).ravel()
    assert np.all(ell >= l0 - 1e-7) and np.all(ell <= l0 + poles.reach + 1e-7)
    F = np.asarray(sol.controls["F_pole"])
    bw = st.params.body_weight
    tol = 1e-7 * bw                                      # Ipopt's relaxed bounds, scaled
    assert np.all(F >= -tol) and np.all(F <= poles.max_force(bw) + tol)
    W_pole, W_push = (float(np.asarray(sol.states[n])[-1]) for n in ("W_pole", "W_push"))
    assert W_pole > 1.0                                  # the poles push
    assert W_pole <= poles.max_work(st.max_work) + 1e-5
    assert W_push + W_pole <= st.max_work + 1e-5
    # at the same budget the poles never make the stroke shorter than the leg alone
    base = push.solve_push(st, ref, intervals=N_COARSE).solution
    assert base.success, base.status
    assert -sol.objective >= -base.objective - 1e-6
