"""The coupled report's arithmetic against direct integration, and its section splicing."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from oedipus_ros.analysis.coupled_facts import deployment_arithmetic
from oedipus_ros.cli.reproduce import COUPLED_BEGIN, COUPLED_END, _splice_coupled


def _deploy(mu: float, tension, v0: float, t_end: float) -> tuple[float, float]:
    """Integrate mu x'' = -T(t) from x = 0, x' = v0: (x, x') at t_end."""
    sol = solve_ivp(lambda t, y: [y[1], -tension(t) / mu], (0.0, t_end), [0.0, v0], rtol=1e-12, atol=1e-12)
    return float(sol.y[0, -1]), float(sol.y[1, -1])


def test_deployment_arithmetic_matches_direct_integration():
    mu, ell, t = 131.0 * 84.0 / 215.0, 958.0, 327.0
    a = deployment_arithmetic(mu, ell, t)
    x, v = _deploy(mu, lambda s: a["mean_tension_N"], a["initial_speed_m_s"], t)
    assert abs(x - ell) < 1e-6 * ell and abs(v) < 1e-9
    # linear 1 -> 2 N: the start speed that ends at rest, then the length it covers
    ramp = lambda s: 1.0 + s / t  # noqa: E731
    v0 = 1.5 * t / mu
    x, v = _deploy(mu, ramp, v0, t)
    assert abs(v) < 1e-9
    assert abs(x - a["length_if_1_to_2_N_m"]) < 1e-6 * x
    assert 0.9 < a["mean_tension_N"] < 1.0 and 1700 < x < 1780  # the "0.9-1.0 N" and "~1740 m"


def test_coupled_section_is_replaced_in_place_or_appended():
    sec = f"{COUPLED_BEGIN}\nnew\n{COUPLED_END}\n"
    doc = f"# R\n\nbefore\n\n{COUPLED_BEGIN}\nold\n{COUPLED_END}\n\nafter\n"
    out = _splice_coupled(doc, sec)
    assert "new" in out and "old" not in out and out.index("before") < out.index("new") < out.index("after")
    assert _splice_coupled("# R\n", sec).endswith(sec)
