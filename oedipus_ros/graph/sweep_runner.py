"""Sweep runner through the full ROS 2 node graph, one MCAP bag per case (``runner: graph``).

Each case runs every node in one executor in the worker process (``run_mission``
with the recorder), on a ROS domain of its own, locked for the case
(:mod:`oedipus_ros.ros.domain`; whatever ``ROS_DOMAIN_ID`` says, since parallel
workers inherit one environment), so parallel workers and other runs never hear
each other, and the history comes back from the bag
(``<ns>/coning/true``). Bags go to ``record.path`` if the sweep sets it to a
directory (ending in ``/``), else ``bags/sweep/``; the file is
``<scenario>_<case_id>.mcap``. Much slower than the core runner (the graph runs
~60x real time against ~400x), so use it when the bags themselves are wanted.

A SIGTERM to a worker (the sweep stopped) ends the case like a mission (nodes torn down, bag
closed) and then the worker itself, so no queued case starts after it.

It sits above the nodes it composes (the sweep package is rclpy-free) and registers
itself as runner ``graph`` when imported (``oedipus-sweep`` imports it).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from pathlib import Path

import numpy as np

from ..analysis.bagdata import load_run
from ..ros.stop import Terminated
from ..scenario import Scenario
from ..sweep.run import CaseTask, History, register_runner


def case_bag_path(scenario: Scenario, case_id: str) -> Path:
    base = scenario.record.path
    directory = Path(base) if base.endswith("/") else Path("bags") / "sweep"
    return directory / f"{scenario.name}_{case_id}.mcap"


def run_graph(task: CaseTask) -> History:
    from .mission import run_mission  # start-up: registering the runner (every oedipus-sweep) loads no rclpy
    sc = Scenario.from_flat(task.flat, source=task.source)
    bag = case_bag_path(sc, task.case_id)
    bag.parent.mkdir(parents=True, exist_ok=True)
    bag.unlink(missing_ok=True)  # a rerun of a failed case starts over
    sc = sc.replace(**{"record.path": str(bag), "record.layout": "file"})
    start = time.perf_counter()
    try:
        res = run_mission(sc, record=True, domain_id=-1)  # a free domain, locked for the case
    except Terminated as exc:  # the case's nodes are torn down and its bag is closed
        _end_worker(exc)
        raise
    if not res.ok:
        raise RuntimeError(f"graph run of case {task.case_id} failed: {res.failure or 'incomplete'} (bag {bag})")
    ct = load_run(bag, topics=["coning_true"]).coning_true
    return History(np.asarray(ct.t), np.asarray(ct.deviation), np.asarray(ct.coning), np.asarray(ct.momentum_offset),
                   time.perf_counter() - start, None)


def _end_worker(exc: Terminated) -> None:
    """In a worker process (the sweep engines' pool), die of the signal that stopped the case.

    A pool worker catches whatever the case raised, sends it back and takes the next queued case:
    after a SIGTERM (the sweep being stopped) it would start that case and leave a second bag. So
    once the case is torn down, the worker re-raises the signal with its default action.
    """
    if multiprocessing.parent_process() is not None:
        signal.signal(exc.signum, signal.SIG_DFL)
        os.kill(os.getpid(), exc.signum)


register_runner("graph", f"{__name__}:run_graph")
