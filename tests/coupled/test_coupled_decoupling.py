"""Decoupling: each payload alone, driven by the coupled run's line force (and, forward, the spool's momentum
history), reproduces its coupled attitude: the payloads couple only through those."""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.coupled import (CoupledConfig, CoupledOptions, SeparationConfig, SpoolConfig, ThrustConfig,
                                 simulate_coupled)
from oedipus_ros.coupled.driven import drive_payload
from oedipus_ros.coupled.flight import oedipus_flight
from oedipus_ros.dynamics.equations import rotation_matrix


@pytest.fixture(scope="module")
def coupled_run():
    # Off-axis attachments (real torques), a strong brake so the spool stops, slips and sticks within 16 s;
    # gravity gradient on (the default ballistic arc).
    cfg = CoupledConfig(separation=SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6)),
                        spool=SpoolConfig(brake_torque=1.5), thrust=ThrustConfig(shutoff_rate=30.0))
    s = oedipus_flight(cfg)
    tr = simulate_coupled(s.model, s.y0, s.mode0, t_end=16.0, sample_dt=0.5,
                          options=CoupledOptions(rtol=1e-11, atol=1e-13), dense=True)
    kinds = {e.kind for e in tr.events}
    assert {"thrust_off", "spool_stop", "slack", "taut"} <= kinds, kinds
    return tr


def _angles(yd: np.ndarray, yc: np.ndarray) -> np.ndarray:
    # |R_d - R_c|_F / sqrt(2) = 2 sin(angle/2): accurate for small angles (arccos of the trace is not)
    return np.array([np.linalg.norm(rotation_matrix(a[:4]) - rotation_matrix(b[:4])) / np.sqrt(2) for a, b in zip(yd, yc)])


@pytest.mark.parametrize("which", ["aft", "forward"])
def test_single_payload_driven_by_coupled_force_history_reproduces_attitude(coupled_run, which):
    tr = coupled_run
    t, yd = drive_payload(tr, which)
    sl = tr.model.aft_slice if which == "aft" else tr.model.forward_slice
    yc = tr.y[:, sl]
    assert yd.shape == yc.shape
    assert _angles(yd, yc).max() <= 1e-6
    # and the attitude did move: the comparison is not between two constant states
    assert _angles(yc[:1].repeat(len(yc), 0), yc).max() > 1.0


def test_line_side_driven_by_the_payload_tracks_reproduces_the_coupled_run(coupled_run):
    """The tether node's part alone (translation, line, spool), advanced in 0.5 s steps with both payloads'
    states taken from the coupled run, reproduces its line state, events and forces: together with the test
    above, the two sides couple only through what they exchange."""
    from oedipus_ros.coupled.line_side import LineSide

    tr = coupled_run
    m = tr.model
    ls = LineSide(m, tr.y[0], tr.modes[0], options=CoupledOptions(rtol=1e-11, atol=1e-13))
    aft = lambda t: tr.dense(t)[0][m.aft_slice]  # noqa: E731
    fwd = lambda t: tr.dense(t)[0][m.forward_slice]  # noqa: E731
    out = [ls.advance_to(0.5 * k, aft, fwd) for k in range(1, 33)]
    assert [e.kind for e in ls.events] == [e.kind for e in tr.events]
    y = np.array([o.y[-1] for o in out])
    ref = tr.y[1:, :19]
    rel = np.abs((y - ref) / np.maximum(np.abs(ref).max(0), 1e-3))
    assert rel[:, :14].max() < 1e-8  # mass centres, deployed length, spool rate
    assert rel[:, 14:].max() < 1e-6  # energy integrals (boom dissipation uses the interpolated modal rates)
    f = np.array([o.force_aft[-1] for o in out])
    assert np.abs(f - tr.force_on("aft")[1:]).max() < 1e-6 * np.abs(tr.force_on("aft")).max()
