"""The reduced model: exact discretisation, CoP, capture point, schedule, variable count."""

import math

import numpy as np
import pytest

from steprot.mpc.model import capture_point, cop, discretise, integrate, prediction
from steprot.mpc.schedule import step_of_sample
from steprot.mpc.settings import MPCSettings


def test_discretisation_matches_closed_form():
    rng = np.random.default_rng(0)
    tau = 0.1
    x = rng.normal(size=(2, 3))
    jerks = rng.normal(size=(5, 2))
    t = 0.0
    c0, v0, a0 = x[:, 0].copy(), x[:, 1].copy(), x[:, 2].copy()
    for j in jerks:
        x = integrate(x, j, tau)
        # Constant jerk over [t, t + tau] from the state at t, in closed form.
        c0, v0, a0 = (
            c0 + v0 * tau + a0 * tau**2 / 2 + j * tau**3 / 6,
            v0 + a0 * tau + j * tau**2 / 2,
            a0 + j * tau,
        )
        t += tau
        np.testing.assert_allclose(x[:, 0], c0, atol=1e-12)
        np.testing.assert_allclose(x[:, 1], v0, atol=1e-12)
        np.testing.assert_allclose(x[:, 2], a0, atol=1e-12)


def test_prediction_matches_integration():
    rng = np.random.default_rng(1)
    tau, n, h, g = 0.1, 18, 0.8, 9.81
    p = prediction(tau, n, h, g)
    x0 = rng.normal(size=3)
    u = rng.normal(size=n)
    a, b = discretise(tau)
    x = x0.copy()
    for i in range(n):
        x = a @ x + b * u[i]
        assert p.pos_state[i] @ x0 + p.pos_jerk[i] @ u == pytest.approx(x[0], abs=1e-12)
        assert p.cop_state[i] @ x0 + p.cop_jerk[i] @ u == pytest.approx(
            x[0] - h / g * x[2], abs=1e-12
        )
    xi = x[0] + math.sqrt(h / g) * x[1]
    assert p.capture_state @ x0 + p.capture_jerk @ u == pytest.approx(xi, abs=1e-12)


def test_cop_and_capture_point_formulas():
    state = np.array([[1.0, 0.5, 2.0], [0.0, -0.2, -1.0]])
    h, g = 0.8, 9.81
    np.testing.assert_allclose(cop(state, h, g), [1.0 - h / g * 2.0, h / g * 1.0])
    np.testing.assert_allclose(
        capture_point(state, h, g), [1.0 + 0.5 * math.sqrt(h / g), -0.2 * math.sqrt(h / g)]
    )


def test_cop_on_the_capture_point_stops_the_robot():
    """LIPM c̈ = ω²(c - p) with p held at ξ(0): the CoM comes to rest at ξ(0); held anywhere
    else, it runs away (the capture point is the only such CoP)."""
    h, g = 0.8, 9.81
    omega = math.sqrt(g / h)
    c0, v0 = 0.0, 0.4
    xi = float(capture_point(np.array([[c0, v0, 0.0]]), h, g)[0])
    t = 4.0

    def lipm(p: float) -> tuple[float, float]:  # closed-form solution from (c0, v0)
        ch, sh = math.cosh(omega * t), math.sinh(omega * t)
        return p + (c0 - p) * ch + v0 / omega * sh, (c0 - p) * omega * sh + v0 * ch

    c, v = lipm(xi)
    assert c == pytest.approx(xi, abs=1e-3) and abs(v) < 1e-2
    c, v = lipm(xi + 0.01)
    assert abs(c - xi) > 1.0


def test_schedule_new_foot_owns_the_switching_sample():
    # Just after a switch (phase 0), samples 1..7 are on the support, 8..15 on step 1.
    s = step_of_sample(0, 18, 8, 2)
    assert list(s[:7]) == [0] * 7 and list(s[7:15]) == [1] * 8 and list(s[15:]) == [2] * 3
    # At phase 7 the very next sample is the switching one: it belongs to step 1.
    s = step_of_sample(7, 18, 8, 2)
    assert s[0] == 1 and s[-1] == 2


def test_paper_variable_count():
    assert MPCSettings().n_variables == 42
