"""``oedipus-sim run`` around the integrator, as real processes: progress bar, start-up advice for
stiff booms, and the one-line errors for tolerances the integrators cannot honour."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

ENV = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _sim(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "oedipus_ros.cli.sim", "run", *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV)


def test_progress_bar_counts_simulated_seconds_to_the_end():
    r = _sim("aft_tether", "--set", "flight.end=151", "--progress", "on")
    assert r.returncode == 0, r.stderr
    frames = r.stderr.replace("\r", "\n").splitlines()
    assert any("aft_tether T+151 s 100%|" in f and "30/30 sim s" in f for f in frames), r.stderr[-500:]
    assert sum("sim s [" in f for f in frames) >= 3  # it moved: start, intermediate, end
    assert "scenario aft_tether" in r.stdout


def test_no_progress_bar_off_a_terminal_by_default_and_with_off():
    for extra in ((), ("--progress", "off")):
        r = _sim("aft_tether", "--set", "flight.end=131", *extra)
        assert r.returncode == 0 and "sim s [" not in r.stderr, r.stderr


def test_warns_at_start_up_when_the_chosen_method_will_be_slow_on_stiff_booms():
    r = _sim("aft_tether", "--set", "flight.end=121.2", "--set", "booms.EI=1e7", "--set", "integrator.method=LSODA")
    assert r.returncode == 0, r.stderr
    first = r.stderr.splitlines()[0]
    assert first.startswith("oedipus-sim: warning: integrator.method=LSODA will be slow") and "rad/s" in first
    r = _sim("aft_tether", "--set", "flight.end=122", "--set", "booms.EI=1e7")  # auto: Radau, no warning
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    assert "auto (Radau)" in r.stdout


@pytest.mark.parametrize("key, value, words", [
    ("integrator.atol", "1e-300", "[1e-16, 0.01]"),
    ("integrator.max_step", "1e-6", "0 (no limit) or [0.001, 1000] s"),
])
def test_tolerances_the_integrator_cannot_honour_are_refused_in_one_line(key, value, words):
    r = _sim("aft_tether", "--set", f"{key}={value}", timeout=60)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and words in lines[0] and "Traceback" not in r.stderr
