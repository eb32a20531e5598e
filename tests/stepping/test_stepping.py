"""The one stepper interface (``oedipus_ros.stepping``) on small problems with known solutions.

Independent references: the method-of-lines heat equation (its discrete sine modes are exact
eigenvectors, so the solution is a sum of exponentials) for scipy's implicit methods with a sparse
Jacobian pattern and with a Jacobian callable, and for the IMEX method with the whole problem as its
stiff part; the bouncing ball (free fall between bounces, the times in closed form) for events, mode
switches in the parameters and a state that grows at each event, with the compiled loops and with
scipy's methods; y' = y^2 (blow-up at 1/y0) for the failure
report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.sparse import diags

from oedipus_ros.stepping import COMPILED, Model, Stepper
from oedipus_ros.stepping.jit import EVENTS, RHS, njit

N_HEAT = 40


@dataclass(frozen=True)
class Opts:
    method: str
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = np.inf


@njit(RHS, cache=True)
def _heat(t, y, p, work, dy) -> None:  # noqa: ANN001 - u_t = u_xx on (0, 1), u = 0 at both ends
    n = y.shape[0]
    c = p[0]
    for i in range(n):
        left = y[i - 1] if i > 0 else 0.0
        right = y[i + 1] if i < n - 1 else 0.0
        dy[i] = c * (left - 2.0 * y[i] + right)


class Heat(Model):
    rhs = staticmethod(_heat)

    def __init__(self, pattern: bool = False, callable_jac: bool = False) -> None:
        self.h = 1.0 / (N_HEAT + 1)
        self.p = np.array([1.0 / self.h**2])
        self.pattern, self.callable_jac = pattern, callable_jac
        self.A = diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(N_HEAT, N_HEAT), format="csc") / self.h**2

    def jac_sparsity(self, y):  # noqa: ANN001, ANN201
        return (self.A != 0).astype(np.int8) if self.pattern else None

    def jacobian(self):  # noqa: ANN201
        return (lambda t, y: self.A) if self.callable_jac else None


def _heat_exact(t: np.ndarray) -> np.ndarray:
    """u(x_j, t) for u0 = sin(pi x) + sin(30 pi x): each discrete mode decays at 4/h^2 sin^2(k pi h / 2)."""
    h = 1.0 / (N_HEAT + 1)
    x = h * np.arange(1, N_HEAT + 1)
    out = 0.0
    for k in (1, 30):
        lam = 4.0 / h**2 * math.sin(k * math.pi * h / 2) ** 2
        out = out + np.exp(-lam * np.asarray(t))[:, None] * np.sin(k * math.pi * x)[None, :]
    return out


@pytest.mark.parametrize("method", ["Radau", "BDF"])
def test_implicit_methods_with_a_sparse_jacobian_solve_a_stiff_problem(method):
    """Stiffness ratio ~ 6000 (modes 1 and 30 decay at 9.9 and 6.1e3 1/s): Radau and BDF through the stepper
    meet the tolerance against the exact solution, with scipy's finite-difference Jacobian on the pattern
    (3 evaluations per Jacobian instead of 40) and with the Jacobian callable (none)."""
    x = np.arange(1, N_HEAT + 1) / (N_HEAT + 1)
    y0 = np.sin(math.pi * x) + np.sin(30 * math.pi * x)
    times = np.linspace(0.01, 0.3, 30)
    counts = {}
    for label, model in (("dense", Heat()), ("pattern", Heat(pattern=True)), ("callable", Heat(callable_jac=True))):
        st = Stepper(model, y0, 0.0, Opts(method, rtol=1e-8, atol=1e-11))
        adv = st.advance_to(times[-1], times)
        np.testing.assert_array_equal(adv.t, times)
        err = np.abs(adv.y - _heat_exact(times)).max()
        assert err < 2e-6, (label, err)
        counts[label] = st.n_rhs
    assert counts["pattern"] < counts["dense"] and counts["callable"] < counts["pattern"], counts


def test_the_compiled_loop_on_the_stiff_problem_agrees_but_needs_many_more_steps():
    """Explicit: held by stability on the fastest mode (~1/(4/h^2)) long after it decayed; Radau is not."""
    x = np.arange(1, N_HEAT + 1) / (N_HEAT + 1)
    y0 = np.sin(math.pi * x) + np.sin(30 * math.pi * x)
    times = np.linspace(0.1, 3.0, 30)
    explicit = Stepper(Heat(), y0, 0.0, Opts(COMPILED))
    adv = explicit.advance_to(times[-1], times)
    assert np.abs(adv.y - _heat_exact(times)).max() < 2e-7
    implicit = Stepper(Heat(pattern=True), y0, 0.0, Opts("Radau"))
    implicit.advance_to(times[-1], times)
    assert explicit.n_rhs > 5 * implicit.n_rhs, (explicit.n_rhs, implicit.n_rhs)


@njit(RHS, cache=True)
def _heat_linearise(t, y, p, work, jac) -> None:  # noqa: ANN001 - the whole (linear) right-hand side is stiff
    pass


@njit(RHS, cache=True)
def _heat_solve(g, p, jac, r, x) -> None:  # noqa: ANN001 - (I - g A) x = r, A = c tridiag(1, -2, 1): Thomas
    g = abs(g)  # the same linear map for the stages and the error filter
    n = r.shape[0]
    a = -g * p[0]  # off-diagonals
    d = 1.0 + 2.0 * g * p[0]
    cp = jac[:n]
    cp[0] = a / d
    x[0] = r[0] / d
    for i in range(1, n):
        m = d - a * cp[i - 1]
        cp[i] = a / m
        x[i] = (r[i] - a * x[i - 1]) / m
    for i in range(n - 2, -1, -1):
        x[i] -= cp[i] * x[i + 1]


class HeatIMEX(Heat):
    """The heat equation with its whole right-hand side as the stiff part (IMEX is then its ESDIRK part)."""

    stiff_linearise = staticmethod(_heat_linearise)
    stiff_solve = staticmethod(_heat_solve)

    def stiff_work_for(self, y):  # noqa: ANN001, ANN201
        return np.zeros(y.size)


def test_imex_with_the_whole_problem_implicit_solves_the_stiff_heat_equation():
    """IMEX with f_I = the discrete Laplacian (a Thomas solve per stage): the exact solution's tolerance met at
    every sample, with a small fraction of the compiled explicit loop's evaluations (held by stability there)."""
    x = np.arange(1, N_HEAT + 1) / (N_HEAT + 1)
    y0 = np.sin(math.pi * x) + np.sin(30 * math.pi * x)
    times = np.linspace(0.1, 3.0, 30)
    st = Stepper(HeatIMEX(), y0, 0.0, Opts("IMEX"))
    adv = st.advance_to(times[-1], times)
    np.testing.assert_array_equal(adv.t, times)
    assert np.abs(adv.y - _heat_exact(times)).max() < 2e-7
    explicit = Stepper(Heat(), y0, 0.0, Opts(COMPILED))
    explicit.advance_to(times[-1], times)
    assert explicit.n_rhs > 5 * st.n_rhs, (explicit.n_rhs, st.n_rhs)


G, E = 9.81, 0.8  # gravity (m/s^2), restitution


@njit(RHS, cache=True)
def _ball(t, y, p, work, dy) -> None:  # noqa: ANN001 - y = [height, velocity, bounces recorded...]
    dy[0] = y[1]
    dy[1] = -p[0]
    for i in range(2, y.shape[0]):
        dy[i] = 0.0
    work[0] = y[0]


@njit(EVENTS, cache=True)
def _ground(t, y, p, work, g) -> None:  # noqa: ANN001
    g[0] = work[0]


@njit(RHS, cache=True)
def _no_stiff_part(t, y, p, work, jac) -> None:  # noqa: ANN001 - the IMEX split with f_I = 0
    pass


@njit(RHS, cache=True)
def _identity_solve(g, p, jac, r, x) -> None:  # noqa: ANN001 - x = r + g f_I(y + x) with f_I = 0
    x[:] = r


class Ball(Model):
    """A ball bouncing with restitution E: the event reverses the velocity and appends the bounce speed
    to the state (so the state grows by one at each event). Its stiff part is empty (IMEX is then the
    explicit ARK4(3)6L[2]SA-ERK): the events and the resizing through the IMEX loop."""

    rhs = staticmethod(_ball)
    events = staticmethod(_ground)
    stiff_linearise = staticmethod(_no_stiff_part)
    stiff_solve = staticmethod(_identity_solve)
    n_events = 1

    def __init__(self) -> None:
        self.p = np.array([G])
        self.sizes: list[int] = []

    def work_for(self, y):  # noqa: ANN001, ANN201
        self.sizes.append(y.size)
        return np.zeros(1)

    def watched(self, y):  # noqa: ANN001, ANN201
        return np.ones(1), -np.ones(1)

    def on_event(self, j, t, y):  # noqa: ANN001, ANN201
        return "bounce", np.concatenate([[0.0, -E * y[1]], y[2:], [abs(y[1])]])


@pytest.mark.parametrize("method", [COMPILED, "IMEX", "DOP853", "RK45"])
def test_events_switch_the_state_and_can_resize_it(method):
    h0 = 2.0
    ball = Ball()
    st = Stepper(ball, np.array([h0, 0.0]), 0.0, Opts(method, rtol=1e-10, atol=1e-12))
    adv = st.advance_to(3.0, np.linspace(0.1, 3.0, 30))
    v = math.sqrt(2 * G * h0)
    expected, t = [], v / G
    while t < 3.0:
        expected.append(t)
        v *= E
        t += 2 * v / G
    got = [e.t for e in adv.events]
    assert [e.kind for e in adv.events] == ["bounce"] * len(expected)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)
    assert st.y.size == 2 + len(expected) and ball.sizes == list(range(2, 3 + len(expected)))
    np.testing.assert_allclose(st.y[2:], [math.sqrt(2 * G * h0) * E**k for k in range(len(expected))], rtol=1e-8)


@pytest.mark.parametrize("method", [COMPILED, "IMEX"])
def test_stored_samples_do_not_hold_the_loops_output_buffers(method):
    """Each segment between events keeps only its own samples: the compiled loops return a buffer for every
    sample time left in the run, and a slice of it kept that whole buffer alive in every segment."""
    st = Stepper(Ball(), np.array([2.0, 0.0]), 0.0, Opts(method, rtol=1e-10, atol=1e-12))
    adv = st.advance_to(3.0, np.linspace(0.01, 3.0, 300))
    assert len(adv.segments) >= 4
    for seg in adv.segments:
        assert seg.y.base is None or seg.y.base.size == seg.y.size, (seg.y.shape, seg.y.base.shape)


class SoftBall(Ball):
    """The ball with a restitution so small that after its first bounce it rises for only 2 E v / G seconds,
    far less than the step the free fall before it grew to: the first step after the bounce ends below the
    ground, from an event function that starts the step at zero."""

    def __init__(self, restitution: float) -> None:
        super().__init__()
        self.restitution = restitution

    def on_event(self, j, t, y):  # noqa: ANN001, ANN201
        return "bounce", np.concatenate([[0.0, -self.restitution * y[1]], y[2:], [abs(y[1])]])


@pytest.mark.parametrize("method", [COMPILED, "IMEX"])
def test_an_event_that_starts_a_step_at_zero_is_found_where_it_crosses_again(method):
    """Dropped from 2 m with restitution 0.01: bounces at t1 = v1 / G and t2 = t1 + 2 E v1 / G (closed form).
    Taking the root at the step's start (the event function is 0 there) put the second bounce at t1 and sent
    the ball below the ground; the compiled loops look for the other side of zero first."""
    h0, e = 2.0, 0.01
    v1 = math.sqrt(2 * G * h0)
    t1 = v1 / G
    t2 = t1 + 2 * e * v1 / G
    t_end = t2 + e * e * v1 / G  # before the third bounce (at t2 + 2 e^2 v1 / G)
    st = Stepper(SoftBall(e), np.array([h0, 0.0]), 0.0, Opts(method, rtol=1e-10, atol=1e-12))
    adv = st.advance_to(t_end, np.array([t_end]))
    assert [ev.kind for ev in adv.events] == ["bounce", "bounce"], [(ev.t, ev.kind) for ev in adv.events]
    np.testing.assert_allclose([ev.t for ev in adv.events], [t1, t2], rtol=0, atol=1e-9)
    assert st.y[0] > 0.0 and st.y[2:] == pytest.approx([v1, e * v1], rel=1e-8)


@njit(RHS, cache=True)
def _blow_up(t, y, p, work, dy) -> None:  # noqa: ANN001
    dy[0] = y[0] * y[0]


class BlowUp(Model):
    rhs = staticmethod(_blow_up)
    label = "test"

    def __init__(self) -> None:
        self.p = np.zeros(1)

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        return ValueError(f"{reason}|{time}|{message}")


@pytest.mark.parametrize("method", [COMPILED, "DOP853"])
def test_a_failure_is_the_models_error_with_the_time(method):
    st = Stepper(BlowUp(), np.array([1.0]), 0.0, Opts(method))
    with pytest.raises(ValueError) as ei:
        st.advance_to(2.0)
    reason, time, message = str(ei.value).split("|", 2)
    assert reason in ("solver failure", "non-finite state") and abs(float(time) - 1.0) < 1e-3
    assert message.startswith(f"test ({method}) failed near t = ")


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method must be one of DOP853C, IMEX, DOP853, RK45, Radau, BDF, LSODA"):
        Stepper(BlowUp(), np.array([1.0]), 0.0, Opts("Euler"))
