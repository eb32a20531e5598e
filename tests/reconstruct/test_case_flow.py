"""run_case's calibration loop with fakes in place of the expensive parts (the cheap calibration, the full model's
runs): which runs it flies (their t_end and configuration) and which attempt it flies to the end. The fakes stop
the case at its acceptance (:class:`Done`), before the facts are measured."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import pytest

import oedipus_ros.reconstruct.case as case
import oedipus_ros.scenario.coupled_build as coupled_build
from oedipus_ros.errors import IntegrationError
from oedipus_ros.reconstruct.calibration import CHECK_UNTIL_T_S

OFFSET = 121.0  # separation's flight time, s
WHOLE = 800.0 - OFFSET


class Done(Exception):
    """Raised where the fake case reaches its acceptance or its whole flight."""


@dataclasses.dataclass(frozen=True)
class FakeSim:
    t_end: float
    config: object = dataclasses.field(default_factory=lambda: SimpleNamespace(
        spool=SimpleNamespace(total_length=1000.0)))
    flight_time_offset: float = OFFSET
    factory: object = None


def _fake_case(monkeypatch, t_end: float, checks: dict):  # noqa: ANN001, ANN202
    """A case flying to ``t_end`` (s after separation) whose attempt i's deployment check ends as checks[i]: its
    settled stop (flight time s, length m) or an IntegrationError. Returns the list of the full model's runs, each
    (t_end, attempt)."""
    sim, runs, attempt = FakeSim(t_end=t_end), [], []

    def calibrate_cheap(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        attempt.append(len(attempt))
        return SimpleNamespace(evaluations=1, brake_torque=float(attempt[-1]), shutoff_rate=1.0, success=True,
                               stop_time=327.0, stop_length=958.0)

    def run_energy(s):  # noqa: ANN001, ANN202
        runs.append((s.t_end, s.config))
        if s.t_end > CHECK_UNTIL_T_S - OFFSET:
            raise Done  # the whole flight, longer than the check
        out = checks[s.config]
        if isinstance(out, IntegrationError):
            raise out
        return SimpleNamespace(wall_time=1.0, n_rhs=1, ends=out)

    def accepted(*args):  # noqa: ANN002, ANN202
        raise Done

    monkeypatch.setattr(coupled_build, "build_coupled_simulation", lambda scenario: sim)
    monkeypatch.setattr(coupled_build, "run_energy", run_energy)
    monkeypatch.setattr(case, "calibrate_cheap", calibrate_cheap)
    monkeypatch.setattr(case, "with_brake_and_shutoff", lambda config, brake, shutoff: int(brake))
    monkeypatch.setattr(case, "_ends", lambda run, offset: (None, *run.ends))
    monkeypatch.setattr(case, "accepted", accepted)
    return runs


def test_an_attempt_accepted_at_once_flies_its_check_then_the_whole_flight_with_the_same_configuration(monkeypatch):
    runs = _fake_case(monkeypatch, WHOLE, {0: (448.2, 958.3)})
    with pytest.raises(Done):
        case.run_case(None)
    assert runs == [(CHECK_UNTIL_T_S - OFFSET, 0), (WHOLE, 0)]


def test_a_flight_that_ends_before_the_check_does_is_flown_once(monkeypatch):
    runs = _fake_case(monkeypatch, 470.0 - OFFSET, {0: (448.2, 958.3)})
    with pytest.raises(Done):
        case.run_case(None)
    assert runs == [(470.0 - OFFSET, 0)]


def test_the_attempt_with_the_smallest_miss_is_flown_whole(monkeypatch):
    runs = _fake_case(monkeypatch, WHOLE, {0: (452.0, 970.0), 1: (449.5, 958.5), 2: (447.0, 950.0),
                                           3: (449.8, 959.9)})
    with pytest.raises(Done):
        case.run_case(None)
    assert [a for _, a in runs] == [0, 1, 2, 3, 1] and runs[-1][0] == WHOLE


def test_checks_that_all_run_out_of_wire_end_the_case_with_that_failure_without_a_whole_flight(monkeypatch):
    out = IntegrationError("the spool ran out of wire", time=380.0)
    runs = _fake_case(monkeypatch, WHOLE, dict.fromkeys(range(4), out))
    with pytest.raises(IntegrationError, match="ran out of wire"):  # the sweep's failed row, as the whole flight's
        case.run_case(None)
    assert [a for _, a in runs] == [0, 1, 2, 3]
