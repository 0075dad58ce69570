"""A state guessed from the others (``OCP.guess_state_from``): an energy accumulator starts
as the energy of the guessed motion, wherever a guess does not give it, and a guess that
gives it keeps its own values."""

import casadi as ca
import numpy as np
import pytest

from ski_ocp.errors import InputError
from ski_ocp.ocp import OCP, solve

G = 9.81


def falling_ball_with_work(guessed: bool = True):
    """A ball thrown up under gravity and a linear drag, with the work of the drag
    accumulated in ``w`` from the energy at t = 0 (so that energy - w stays constant)."""
    ocp = OCP()
    y = ocp.state("y", kind="position")
    v = ocp.state("v", kind="velocity", init=1.0)
    ocp.set_der(y, v)
    ocp.set_der(v, -G - 0.3 * v)
    energy = 0.5 * v ** 2 + G * y
    w = ocp.state("w", init=-7.0)
    ocp.set_der(w, -0.3 * v * v)
    if guessed:
        ocp.guess_state_from(w, energy)
    ocp.fixed_time(1.0)
    ocp.initial_state(y, 0.0)
    ocp.initial_state(v, 5.0)
    ocp.subject_to_initial(w - energy, 0.0, 0.0)
    ocp.subject_to_path(energy - w, -1e-3, 1e-3)
    ocp.minimize_mayer(-y, name="height")
    return ocp


def test_a_derived_guess_is_the_expression_of_the_guessed_states():
    ocp = falling_ball_with_work()
    t = np.linspace(0.0, 1.0, 11)
    guess = {"t": t, "y": 5 * t - 0.5 * G * t ** 2, "v": 5 - G * t}
    # read the guess back through a zero-iteration solve from it
    first = solve(ocp, intervals=10, guess=guess, solver_options={"max_iter": 0})
    ts = np.linspace(0.0, 1.0, 7)
    y, v, w = (np.ravel(first.sample(n, ts)) for n in ("y", "v", "w"))
    # the guessed motion is a free fall (sampled, interpolated linearly): its energy is about
    # 12.5 J/kg throughout, far from w's init -7
    np.testing.assert_allclose(w, 0.5 * v ** 2 + G * y, atol=1e-9)
    np.testing.assert_allclose(w, 12.5, atol=0.2)


def test_a_guess_that_gives_the_state_keeps_it_and_without_the_derivation_init_is_used():
    t = np.linspace(0.0, 1.0, 11)
    guess = {"t": t, "y": 5 * t - 0.5 * G * t ** 2, "v": 5 - G * t, "w": np.full(t.size, 3.0)}
    first = solve(falling_ball_with_work(), intervals=10, guess=guess,
                  solver_options={"max_iter": 0})
    np.testing.assert_allclose(np.ravel(first.sample("w", np.linspace(0, 1, 5))), 3.0)
    plain = solve(falling_ball_with_work(guessed=False), intervals=10,
                  guess={k: v for k, v in guess.items() if k != "w"},
                  solver_options={"max_iter": 0})
    np.testing.assert_allclose(np.ravel(plain.sample("w", np.linspace(0, 1, 5))), -7.0)


def test_the_guarded_accumulator_solves_and_holds_the_energy_balance():
    sol = solve(falling_ball_with_work(), intervals=10)
    assert sol.success, sol.status
    ts = np.linspace(0.0, 1.0, 21)
    y, v, w = (np.ravel(sol.sample(n, ts)) for n in ("y", "v", "w"))
    assert np.max(np.abs(0.5 * v ** 2 + G * y - w)) < 2e-3


def test_a_derived_guess_of_the_wrong_size_is_refused():
    ocp = OCP()
    x = ocp.state("x", size=2)
    with pytest.raises(InputError, match="rows"):
        ocp.guess_state_from(x, ca.SX(1.0))
