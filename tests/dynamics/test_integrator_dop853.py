"""The compiled DOP853C integrator (``stepping/dop853.py``) on the payload, and the method choice.

Verification against independent results: the axisymmetric torque-free rigid
body (analytic, Hughes sec. 3.3) for the order of convergence and for the
step-size control; scipy's DOP853 and LSODA (independent implementations) on
the flexible payload with a tether; :func:`equations.rhs_python` (the
equations in matrix form, numpy) for the compiled payload kernel.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.dynamics import IntegratorOptions, Payload, Stepper, build_model, initial_state, oedipus_aft, simulate, three_orthogonal_pairs
from oedipus_ros.errors import IntegrationError, ParameterError
from oedipus_ros.dynamics import kernel
from oedipus_ros.dynamics.equations import rhs_python
from oedipus_ros.dynamics.integrate import STIFF_FREQUENCY, method_advice, resolve_method
from oedipus_ros.scenario import build, load_scenario, loads_scenario
from oedipus_ros.errors import ScenarioError
from oedipus_ros.tether.profile import TetherProfile

A, C, SPIN = 36.59, 5.88, 2 * np.pi * 0.71


def _axisymmetric():
    model = build_model(Payload(name="rigid", hub_inertia=((A, 0, 0), (0, A, 0), (0, 0, C))))
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(3.5))
    return model, s0


def _axisymmetric_error(tr, s0) -> float:
    lam = (C - A) / A * SPIN
    wt = s0.omega[0]
    exact = np.stack([wt * np.cos(lam * tr.t), wt * np.sin(lam * tr.t), np.full_like(tr.t, SPIN)], axis=1)
    return float(np.abs(tr.omega - exact).max() / np.linalg.norm(s0.omega))


def test_eighth_order_convergence_with_fixed_steps_on_the_analytic_rigid_body():
    model, s0 = _axisymmetric()
    errs = []
    hs = (0.5, 0.25, 0.125)
    for h in hs:  # loose tolerances: every step is max_step long
        opts = IntegratorOptions(method="DOP853C", rtol=1e-2, atol=1e-2, max_step=h)
        errs.append(_axisymmetric_error(simulate(model, s0, t_end=40.0, sample_dt=1.0, options=opts), s0))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 7.3) & (orders < 8.7)), (errs, orders)


def test_step_size_control_meets_the_tolerance_and_error_falls_with_it():
    model, s0 = _axisymmetric()
    errs, evals = [], []
    for rtol in (1e-5, 1e-7, 1e-9, 1e-11):
        tr = simulate(model, s0, t_end=100.0, sample_dt=0.5, options=IntegratorOptions(method="DOP853C", rtol=rtol, atol=rtol * 1e-2))
        errs.append(_axisymmetric_error(tr, s0))
        evals.append(tr.n_rhs)
        # global error over 100 s (~ 60 radians of body-frame precession) within 100x the local tolerance
        assert errs[-1] < 100 * rtol, (rtol, errs[-1])
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    assert all(b > a for a, b in zip(evals, evals[1:])), evals  # tighter -> more steps: the control acts


def test_agrees_with_scipy_dop853_and_lsoda_on_the_flexible_tethered_payload():
    sim = build(load_scenario("aft_tether", overrides={"flight.end": "200"}))

    def run(method: str):
        return simulate(sim.model, sim.state0, t_end=sim.t_end, sample_dt=0.5, tether=sim.tether,
                        options=IntegratorOptions(method=method, rtol=1e-11, atol=1e-13), field=sim.field)

    ours, scipy_dop, lsoda = run("DOP853C"), run("DOP853"), run("LSODA")
    assert ours.n == 12 and np.degrees(np.abs(ours.deviation - ours.deviation[0]).max()) > 1.0  # non-trivial
    for other in (scipy_dop, lsoda):
        np.testing.assert_array_equal(ours.t, other.t)
        assert np.degrees(np.abs(ours.deviation - other.deviation).max()) < 1e-6
        assert np.degrees(np.abs(ours.coning - other.coning).max()) < 1e-6
        assert np.abs(ours.q - other.q).max() < 1e-7 * np.abs(ours.q).max()


@pytest.mark.parametrize("payload", [oedipus_aft(n_modes=3), three_orthogonal_pairs(n_modes=2)], ids=["aft", "3pairs"])
def test_sparse_compiled_rhs_matches_the_uncompiled_equations(payload):
    """The payload kernel under the Eq. 11 tether (sparse assembly, Schur complement) against the
    equations in matrix form (one dense (3 + n) solve, numpy), with a garbage-filled work array."""
    model = build_model(payload, tether_attachment=0.4)
    c = model.coefficients
    work = np.full(kernel.work_size(c.n), np.nan)  # garbage-filled scratch
    rng = np.random.default_rng(3)
    for _ in range(5):
        y = np.concatenate([rng.normal(size=4), rng.normal(size=3) * 3, rng.normal(size=2 * c.n) * 0.05])
        tether = np.array([2.0, 0.3, 0.7, 0.05])
        ref = rhs_python(1.7, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, tether, model.tether_attachment)
        out = np.empty_like(y)
        p = np.concatenate([tether, model.tether_attachment, model.rhs_buffer])
        kernel.tethered_payload(1.7, y, p, work, out)
        np.testing.assert_allclose(out, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_stepper_over_lock_step_intervals_matches_the_whole_run():
    sim = build(load_scenario("aft_free", overrides={"flight.end": "161"}))
    opts = IntegratorOptions(method="DOP853C", rtol=1e-10, atol=1e-12)
    whole = simulate(sim.model, sim.state0, t_end=sim.t_end, sample_dt=0.5, options=opts, field=sim.field)
    st = Stepper(sim.model, sim.state0, options=opts)
    ys = [st.step(0.5, (0.0, 0.0, 0.0), n_samples=1).y[-1] for _ in range(int(round(sim.t_end / 0.5)))]
    np.testing.assert_allclose(np.array(ys), whole.y[1:], rtol=0, atol=1e-8)
    assert st.n_rhs > 0


def test_progress_callback_reports_increasing_times_and_leaves_the_result_unchanged():
    sim = build(load_scenario("aft_tether", overrides={"flight.end": "181"}))
    seen: list[float] = []
    kw = dict(t_end=sim.t_end, sample_dt=0.1, tether=sim.tether, options=IntegratorOptions(method="DOP853C"), field=sim.field)
    plain = simulate(sim.model, sim.state0, **kw)
    chunked = simulate(sim.model, sim.state0, progress=seen.append, progress_interval=7.0, **kw)
    assert seen == sorted(seen) and seen[-1] == pytest.approx(sim.t_end) and len(seen) >= 60 / 7
    np.testing.assert_allclose(chunked.y, plain.y, rtol=0, atol=1e-12)


def test_failure_is_an_integration_error_naming_the_time():
    model, s0 = _axisymmetric()
    bad = type(s0)(0.0, s0.quat, s0.omega * np.nan, s0.q, s0.qdot)
    with pytest.raises(IntegrationError, match="non-finite state at t = 0 s"):
        simulate(model, bad, t_end=1.0, options=IntegratorOptions(method="DOP853C"))
    # A positive-feedback 'stiffness' makes the booms run away: reported as divergence with its time.
    model = build_model(oedipus_aft(n_modes=1))
    object.__setattr__(model.coefficients, "K", -50.0 * model.coefficients.K)
    model.__dict__.pop("rhs_buffer", None)
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=0.05, booms="rest")
    with pytest.raises(IntegrationError) as ei:
        simulate(model, s0, t_end=60.0, options=IntegratorOptions(method="DOP853C"))
    assert 0.0 < ei.value.time < 60.0 and ei.value.reason in ("divergence", "non-finite state", "solver failure")


def test_rigid_payload_runs_with_no_modal_coordinates():
    model, s0 = _axisymmetric()
    tr = simulate(model, s0, t_end=10.0, options=IntegratorOptions(method="DOP853C", rtol=1e-12, atol=1e-14))
    assert tr.n == 0 and _axisymmetric_error(tr, s0) < 1e-10


def test_auto_picks_dop853c_for_the_aft_booms_and_radau_for_stiff_ones():
    default = build(load_scenario("aft_tether"))
    assert default.options.method == "auto"
    assert resolve_method(default.model, "auto") == "DOP853C"
    assert default.model.max_modal_frequency < STIFF_FREQUENCY
    assert method_advice(default.model, default.options, duration=679.0) is None
    for over in ({"booms.EI": "1e7"}, {"booms.n_modes": "20"}):
        sim = build(load_scenario("aft_tether", overrides=over))
        assert sim.model.max_modal_frequency > STIFF_FREQUENCY
        assert resolve_method(sim.model, "auto") == "Radau"
        assert method_advice(sim.model, sim.options) is None  # auto copes
        for m in ("LSODA", "DOP853C", "DOP853"):
            opts = IntegratorOptions(method=m)  # type: ignore[arg-type]
            msg = method_advice(sim.model, opts, duration=679.0)
            assert msg is not None and f"integrator.method={m} will be slow" in msg and "rad/s" in msg
    # and the Radau choice really runs the stiff case quickly: 5 s of EI=1e7 flight
    sim = build(load_scenario("aft_tether", overrides={"booms.EI": "1e7", "flight.end": "126"}))
    tr = sim.run()
    assert tr.n_rhs < 100_000 and np.all(np.isfinite(tr.y))


@pytest.mark.parametrize("text, key, words", [
    ("integrator: {atol: 1e-300}", "integrator.atol", "[1e-16, 0.01]"),
    ("integrator: {rtol: 1e-15}", "integrator.rtol", "[1e-13, 0.01]"),
    ("integrator: {max_step: 1e-6}", "integrator.max_step", "0 (no limit) or [0.001, 1000] s"),
])
def test_schema_accepts_only_tolerances_the_integrators_honour(text, key, words):
    with pytest.raises(ScenarioError) as ei:
        loads_scenario(text)
    assert key in str(ei.value) and words in str(ei.value)


def test_core_options_use_the_same_ranges():
    for kw in ({"atol": 1e-300}, {"rtol": 1e-14}, {"max_step": 1e-6}):
        with pytest.raises(ParameterError, match=next(iter(kw))):
            IntegratorOptions(**kw)  # type: ignore[arg-type]
    # the bounds themselves are honoured: the tightest accepted setting integrates the rigid body
    model, s0 = _axisymmetric()
    tr = simulate(model, s0, t_end=5.0, options=IntegratorOptions(method="DOP853C", rtol=1e-13, atol=1e-16))
    assert _axisymmetric_error(tr, s0) < 1e-11
    tr = simulate(model, s0, t_end=5.0, options=IntegratorOptions(method="DOP853C", max_step=1e-3))
    assert tr.n_rhs >= 12 * 5000


def test_held_tether_torque_follows_attitude():
    """Regression guard on the tether path of the sparse RHS: a torque about body x or y tips H."""
    model = build_model(oedipus_aft(n_modes=1), tether_attachment=0.5)
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=0.01)
    teth = TetherProfile(tension=1.0, theta=0.5, phi0=0.0, phi_rate=0.0, separation_duration=1.0, residual_tension=1.0)
    a = simulate(model, s0, t_end=20.0, tether=teth, options=IntegratorOptions(method="DOP853C", rtol=1e-11, atol=1e-13))
    b = simulate(model, s0, t_end=20.0, tether=teth, options=IntegratorOptions(method="DOP853", rtol=1e-11, atol=1e-13))
    assert np.abs(a.h_inertial[-1] - a.h_inertial[0]).max() > 1e-3  # the torque acts
    np.testing.assert_allclose(a.h_inertial, b.h_inertial, rtol=0, atol=1e-8)


def test_a_stale_cache_is_dropped_when_a_source_it_calls_into_changes(tmp_path):
    """numba keys a cache on the function's own file; purge_stale_cache drops a module's cache files
    when its source or a dependency's differs from the stamp, and only those files."""
    from oedipus_ros.stepping.jit import purge_stale_cache

    mod, dep = tmp_path / "coupled_line.py", tmp_path / "kernel.py"
    mod.write_text("x = 1\n")
    dep.write_text("y = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    own = [cache / "coupled_line.rhs-10.py311.nbi", cache / "coupled_line.rhs-10.py311.1.nbc"]
    other = cache / "kernel.payload_rhs-20.py311.nbi"
    for p in (*own, other):
        p.write_bytes(b"")
    purge_stale_cache(str(mod), (str(dep),))  # no stamp yet: dropped, stamp written
    assert not any(p.exists() for p in own) and other.exists()
    for p in own:
        p.write_bytes(b"")
    purge_stale_cache(str(mod), (str(dep),))  # unchanged sources: kept
    assert all(p.exists() for p in own)
    dep.write_text("y = 2\n")
    purge_stale_cache(str(mod), (str(dep),))  # the dependency changed: dropped
    assert not any(p.exists() for p in own) and other.exists()
