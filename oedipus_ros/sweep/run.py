"""Run a sweep: every case on the dynamics core's fast path, in a process pool or on Dask.

    plan = prepare(load_sweep("config/sweeps/example_tether.yaml"))   # validates every case first
    result = run_sweep(plan, engine="process", workers=2)

A case is a :class:`CaseTask` (plain data: the case's full scenario as dotted
keys, the report times, the runner name), executed by :func:`execute` in a
worker: build the scenario, integrate, reduce the history to one row of
metrics (degrees). A case that fails (integration failure, a value the core
rejects) becomes a row with ``status = failed`` and the reason in ``error``;
it does not stop the sweep. Results are written to the table as each case
finishes (:mod:`.table`), so an interrupt loses nothing and a rerun skips
what is done.

Engines: ``process`` (:class:`concurrent.futures.ProcessPoolExecutor`,
forkserver start method, workers ignore SIGINT so Ctrl-C reaches only the
parent, which cancels the rest and stops the workers) and ``dask``
(``distributed.Client(address)``, or a ``LocalCluster`` of ``workers``
processes when no address is given; the workers must be able to import
``oedipus_ros``). No rclpy anywhere on this path.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
import importlib
import json
import math
import multiprocessing
import os
from pathlib import Path
import signal
import sys
import time
import traceback
from typing import Any
import uuid

import numpy as np
from tqdm import tqdm

from .. import __version__
from ..analysis.metrics import coning_metrics
from ..errors import IntegrationError, LocatedError, ParameterError, RunError
from ..fit.reference import load_reference, Reference, residual
from ..scenario import build, key_spec, Scenario, ScenarioError
from ..scenario.coupled_build import ENERGY_COLUMNS
from .cases import base_scenario, build_cases, Case
from .spec import fingerprint, RUNNERS, SweepSpec
from .table import Column, open_table


def register_runner(name: str, target: str) -> None:
    """Make ``runner: <name>`` available: ``target`` is ``"module:function"`` (CaseTask -> History),
    imported by name in each worker, so it works in every engine."""
    RUNNERS[name] = target

ENGINES = ("process", "dask")
#: how long --engine dask waits for the scheduler at --scheduler before giving up
DASK_CONNECT_TIMEOUT = "10s"
QUANTITIES = ("deviation", "coning", "momentum_offset")


@dataclass(frozen=True)
class ReferenceData:
    """What a worker needs of the reference: quantity, grid, flight times (s) and values (rad)."""

    quantity: str
    grid: str
    flight_time: tuple[float, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class CaseTask:
    """One case as plain, picklable data (what goes to a worker).

    runner: ``"module:function"`` taking the task and returning a :class:`History`
    (imported in the worker; see :data:`oedipus_ros.sweep.spec.RUNNERS`).
    """

    case_id: str
    index: int
    params: dict[str, Any]
    flat: dict[str, Any]
    source: str | None
    report_times: tuple[float, ...]
    runner: str = "oedipus_ros.sweep.run:run_core"


@dataclass
class History:
    """A runner's output: the three coning measures (rad) at flight times (s), plus bookkeeping."""

    flight_time: np.ndarray
    deviation: np.ndarray
    coning: np.ndarray
    momentum_offset: np.ndarray
    wall_time_s: float
    rhs_evaluations: int | None = None
    #: coupled runs: the forward payload's (deviation, coning, momentum_offset), rad, on ``flight_time``
    forward: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    #: coupled runs: extra scalar columns (the energy bookkeeping, J; see ENERGY_COLUMNS)
    extra: dict[str, float] | None = None


@dataclass(frozen=True, eq=False)
class Plan:
    """A validated sweep ready to run: the spec, every case, the reference and the table columns."""

    spec: SweepSpec
    cases: list[Case]
    reference: ReferenceData | None
    columns: list[Column]
    salt: str

    def tasks(self) -> list[CaseTask]:
        src = str(self.spec.scenario_source)
        target = RUNNERS[self.spec.runner]
        return [CaseTask(c.case_id, c.index, c.params, c.scenario.to_flat(), src, self.spec.report_times, target)
                for c in self.cases]


@dataclass
class SweepResult:
    """What a run did. ``skipped``: cases already in the table; ``ran``: finished in this run."""

    output: Path
    total: int
    skipped: int
    ran: int
    failed: int
    interrupted: bool
    wall_time_s: float
    engine: str
    workers: int
    failures: list[str] = field(default_factory=list)
    failed_total: int = 0  # rows with status 'failed' in the whole table (this run and earlier ones)

    @property
    def complete(self) -> bool:
        return not self.interrupted and self.skipped + self.ran == self.total

    @property
    def cases_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else float("nan")


# --------------------------------------------------------------------------- columns and metrics


def _tag(t: float) -> str:
    return f"T{t:g}".replace(".", "p").replace("-", "m")


def _payload_columns(report_times: tuple[float, ...], prefix: str = "") -> list[Column]:
    cols = [Column(f"{prefix}tipoff_coning_deg", "float")]
    cols += [Column(f"{prefix}{q}_{_tag(t)}_deg", "float") for t in report_times for q in QUANTITIES]
    for q in QUANTITIES:
        cols += [Column(f"{prefix}{q}_max_deg", "float"), Column(f"{prefix}{q}_max_time_s", "float")]
    cols += [Column(f"{prefix}{q}_end_deg", "float") for q in QUANTITIES]
    return cols


def metric_columns(report_times: tuple[float, ...], reference: ReferenceData | None, *,
                   coupled: bool = False) -> list[Column]:
    """The metric columns; the unprefixed ones are the (aft) payload's. ``coupled``: also the forward
    payload's (``forward_`` prefix) and the energy bookkeeping (:data:`ENERGY_COLUMNS`, J)."""
    cols = _payload_columns(report_times)
    if coupled:
        cols += _payload_columns(report_times, "forward_")
        cols += [Column("beads", "int"), Column("beads_from", "str")]
        cols += [Column(k, "float") for k in ENERGY_COLUMNS]
    if reference is not None:
        cols += [Column(f"rms_diff_{reference.quantity}_deg", "float"), Column("n_ref_points", "int")]
    cols += [Column("simulated_s", "float"), Column("wall_time_s", "float"), Column("rhs_evaluations", "int")]
    return cols


def columns(spec: SweepSpec, reference: ReferenceData | None, *, coupled: bool = False) -> list[Column]:
    """The table's columns, in order: id, index, one per swept key, status, metrics, error."""
    ctype = {"float": "float", "int": "int", "bool": "bool", "vec3": "json"}
    params = [Column(k, ctype.get(key_spec(k).kind, "str")) for k in spec.keys]
    metrics = [c for c in metric_columns(spec.report_times, reference, coupled=coupled)
               if c.name not in spec.keys]
    return [Column("case_id", "str"), Column("case_index", "int"), *params, Column("status", "str"),
            *metrics, Column("error", "str")]


def metrics_row(h: History, report_times: tuple[float, ...], reference: ReferenceData | None) -> dict[str, Any]:
    """Degrees: tip-off coning, the measures at each report time (NaN outside the run), maxima (and when),
    end values, RMS difference from the reference on the overlap (NaN if none)."""
    row: dict[str, Any] = {}
    series = {"deviation": h.deviation, "coning": h.coning, "momentum_offset": h.momentum_offset}
    payloads = [("", series)]
    if h.forward is not None:
        payloads.append(("forward_", dict(zip(QUANTITIES, h.forward))))
    for prefix, ser in payloads:
        m = coning_metrics(h.flight_time, ser["deviation"], ser["coning"], ser["momentum_offset"],
                           report_times=report_times)
        row[f"{prefix}tipoff_coning_deg"] = m.tipoff_coning_deg
        for t in report_times:
            at = m.at[f"T+{t:g}"]
            for q in QUANTITIES:
                row[f"{prefix}{q}_{_tag(t)}_deg"] = at[f"{q}_deg"]
        for q in QUANTITIES:
            row[f"{prefix}{q}_max_deg"] = m.max[f"{q}_deg"]["value"]
            row[f"{prefix}{q}_max_time_s"] = m.max[f"{q}_deg"]["flight_time_s"]
            row[f"{prefix}{q}_end_deg"] = float(np.degrees(ser[q][-1]))
    if h.extra:
        row.update(h.extra)
    if reference is not None:
        ref = Reference(reference.quantity, np.asarray(reference.flight_time), np.asarray(reference.values))
        _, r = residual(h.flight_time, series[reference.quantity], ref, reference.grid)
        row[f"rms_diff_{reference.quantity}_deg"] = float(np.degrees(np.sqrt(np.mean(r * r)))) if r.size else math.nan
        row["n_ref_points"] = int(r.size)
    row["simulated_s"] = float(h.flight_time[-1] - h.flight_time[0])
    row["wall_time_s"] = float(h.wall_time_s)
    row["rhs_evaluations"] = h.rhs_evaluations
    return row


# --------------------------------------------------------------------------- workers


def run_core(task: CaseTask) -> History:
    """The fast path: Scenario -> :func:`oedipus_ros.scenario.build` -> ``Simulation.run()``."""
    scenario = Scenario.from_flat(task.flat, source=task.source)
    if scenario.coupled.enabled:
        # coupled flight: both payloads and the energy bookkeeping, through the lumped-line
        # kernel (line.beads; 0 = the massless line, which this kernel integrates exactly, with the
        # attachment power integrals as states)
        from ..scenario.coupled_build import build_coupled_simulation, energy_columns, run_energy

        run = run_energy(build_coupled_simulation(scenario))
        ctr = run.history
        a, f = ctr.aft, ctr.forward
        extra: dict[str, Any] = {"beads": run.beads, "beads_from": run.protocol, **energy_columns(run)}
        return History(np.asarray(run.sim.flight_time(ctr.t)), np.asarray(a.deviation), np.asarray(a.coning),
                       np.asarray(a.momentum_offset), float(run.wall_time), int(run.n_rhs),
                       forward=(np.asarray(f.deviation), np.asarray(f.coning), np.asarray(f.momentum_offset)),
                       extra=extra)
    sim = build(scenario)
    tr = sim.run()
    return History(np.asarray(sim.flight_time(tr.t)), np.asarray(tr.deviation), np.asarray(tr.coning),
                   np.asarray(tr.momentum_offset), float(tr.wall_time), int(tr.n_rhs))


_RUNNER_CACHE: dict[str, Any] = {}
_WORKER_REFERENCE: ReferenceData | None = None


def _runner(target: str):
    fn = _RUNNER_CACHE.get(target)
    if fn is None:
        mod, _, attr = target.partition(":")
        fn = _RUNNER_CACHE[target] = getattr(importlib.import_module(mod), attr)
    return fn


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def execute(task: CaseTask, reference: ReferenceData | None = None) -> dict[str, Any]:
    """Run one case and return its table row. Never raises for a failing case: the row says ``failed``."""
    if reference is None:
        reference = _WORKER_REFERENCE
    row: dict[str, Any] = {"case_id": task.case_id, "case_index": task.index, **task.params}
    start = time.perf_counter()
    try:
        h = _runner(task.runner)(task)
        row.update(metrics_row(h, task.report_times, reference))
        row["status"] = "ok"
        row["error"] = ""
    except IntegrationError as exc:
        row.update(status="failed", error=_one_line(f"integration failed ({exc.reason}, t = {exc.time:g} s): {exc}"))
    except (ScenarioError, ParameterError) as exc:
        row.update(status="failed", error=_one_line(f"rejected by the core: {exc}"))
    except Exception as exc:  # a bug in one case must not take the sweep down; keep the evidence
        tb = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" at {Path(tb[0].filename).name}:{tb[0].lineno}" if tb else ""
        row.update(status="failed", error=_one_line(f"{type(exc).__name__}{where}: {exc}"))
    if row["status"] != "ok":
        row["wall_time_s"] = time.perf_counter() - start
    return row


def _init_process_worker(reference: ReferenceData | None) -> None:
    """Process-pool worker setup: Ctrl-C is the parent's business; keep the reference once per worker."""
    global _WORKER_REFERENCE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER_REFERENCE = reference


def _mp_context():
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        # The fork server imports the core once; each worker forks from it with numpy/scipy/numba loaded.
        ctx.set_forkserver_preload(["oedipus_ros.sweep.run", "oedipus_ros.scenario.build"])
        return ctx
    return multiprocessing.get_context("spawn")


# --------------------------------------------------------------------------- engines


class _ProcessEngine:
    name = "process"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = None
        self._children_before: set[Any] = set()

    def results(self, tasks: list[CaseTask], reference: ReferenceData | None) -> Iterator[dict[str, Any]]:
        # The pool's workers are the children started after this point (multiprocessing's public
        # active_children(); the executor starts them on submit): close(cancel=True) terminates them.
        self._children_before = set(multiprocessing.active_children())
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=_mp_context(),
                                        initializer=_init_process_worker, initargs=(reference,))

        # A bounded window of submitted cases: memory stays flat on big sweeps (a finished
        # future is dropped once its row is written) and an interrupt has little to cancel.
        window = 4 * self.workers
        queue = iter(tasks)
        pending: set[Any] = set()
        try:
            while True:
                for t in queue:
                    pending.add(self.pool.submit(execute, t))
                    if len(pending) >= window:
                        break
                if not pending:
                    return
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    yield f.result()
        except BrokenProcessPool as exc:
            raise RunError(f"a worker process died ({exc}); finished cases are kept, rerun to continue") from None

    def close(self, cancel: bool) -> None:
        if self.pool is None:
            return
        procs = [p for p in multiprocessing.active_children() if p not in self._children_before]
        self.pool.shutdown(wait=not cancel, cancel_futures=True)
        if cancel:
            for p in procs:
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(timeout=5)


class _DaskEngine:
    name = "dask"

    def __init__(self, workers: int, scheduler: str | None) -> None:
        self.workers = workers
        self.scheduler = scheduler
        self.client = None
        self.cluster = None
        self.futures: set[Any] = set()

    def results(self, tasks: list[CaseTask], reference: ReferenceData | None) -> Iterator[dict[str, Any]]:
        try:
            from distributed import Client, LocalCluster, as_completed  # optional extra: oedipus_ros[dask]
        except ImportError:
            raise LocatedError("--engine dask needs the 'distributed' package (pip install distributed)",
                             key="--engine") from None
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=DASK_CONNECT_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise LocatedError(f"cannot connect to the Dask scheduler {self.scheduler!r}: {exc}",
                                 key="--scheduler") from None
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)
        ref = self.client.scatter(reference, broadcast=True) if reference is not None else None
        token = uuid.uuid4().hex[:8]
        futures = self.client.map(execute, tasks, reference=ref, pure=False,
                                  key=[f"oedipus-case-{t.case_id}-{token}" for t in tasks])
        self.futures = set(futures)
        done = as_completed(futures)
        del futures
        try:
            for f in done:
                row = f.result()
                self.futures.discard(f)
                f.release()  # the row is in the table now; let the cluster forget it
                yield row
        except (KeyboardInterrupt, LocatedError):
            raise
        except Exception as exc:  # KilledWorker, CommClosedError, ...: infrastructure, not a case failure
            raise RunError(f"Dask: {type(exc).__name__}: {_one_line(exc)}; finished cases are kept, rerun to "
                                "continue") from None

    def close(self, cancel: bool) -> None:
        if self.client is not None:
            if cancel and self.futures:
                try:
                    self.client.cancel(list(self.futures))
                except Exception:  # best effort while shutting down
                    pass
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# --------------------------------------------------------------------------- driver


def prepare(spec: SweepSpec) -> Plan:
    """Validate everything before anything runs: the reference, then every case's Scenario."""
    reference = None
    salt_parts: dict[str, Any] = {"runner": spec.runner, "report_times": list(spec.report_times)}
    if spec.reference is not None:
        try:
            ref = load_reference(spec.reference.path, spec.reference.quantity)
        except LocatedError as exc:
            raise spec.error(str(exc), "reference") from None
        reference = ReferenceData(ref.quantity, spec.reference.grid, tuple(map(float, ref.flight_time)),
                                  tuple(map(float, ref.values)))
        salt_parts["reference"] = {
            "quantity": ref.quantity, "grid": spec.reference.grid,
            "data": fingerprint(np.ascontiguousarray(np.stack([ref.flight_time, ref.values])).tobytes()),
        }
    coupled = spec.runner == "core" and _is_coupled(spec)
    if coupled:
        salt_parts["coupled_rows"] = 2  # the row layout of coupled cases (both payloads, energy columns): a new table, not a mixed one
    salt = json.dumps(salt_parts, sort_keys=True)
    cases = build_cases(spec, salt)
    return Plan(spec, cases, reference, columns(spec, reference, coupled=coupled), salt)


def _is_coupled(spec: SweepSpec) -> bool:
    """Whether the sweep's base scenario (with its ``set:``) is a coupled one (the row layout is per sweep;
    a grid over ``coupled.enabled`` keeps the base's layout)."""
    return bool(base_scenario(spec).coupled.enabled)


def run_sweep(plan: Plan | SweepSpec, *, engine: str = "process", workers: int | None = None,
              scheduler: str | None = None, progress: bool = True, retry_failed: bool = False,
              stream=None) -> SweepResult:
    """Run every case not yet in the output table; append each result as it finishes.

    workers: process-pool size or LocalCluster size (default ``os.cpu_count()``,
    capped at the number of cases to run). scheduler: a Dask scheduler address
    (``tcp://host:8786``) for ``engine="dask"``. retry_failed: run again the
    cases whose row says ``failed`` (otherwise they count as done).
    KeyboardInterrupt (and SIGTERM, via the CLI) stops the run cleanly: finished
    rows are kept and ``interrupted`` is set.
    """
    if not isinstance(plan, Plan):
        plan = prepare(plan)
    if engine not in ENGINES:
        raise LocatedError(f"unknown engine {engine!r}; expected one of {', '.join(ENGINES)}", key="--engine")
    if scheduler and engine != "dask":
        raise LocatedError("--scheduler needs --engine dask", key="--scheduler")
    if workers is not None and workers < 1:
        raise LocatedError(f"must be >= 1, got {workers}", key="--workers")
    spec = plan.spec
    meta = {"oedipus_ros.sweep": json.dumps({
        "version": __version__, "sweep_file": str(spec.path) if spec.path else None,
        "scenario": str(spec.scenario_source), "set": spec.fixed, "mode": spec.mode,
        "report_times": list(spec.report_times), "salt": plan.salt})}
    table = open_table(spec.output, plan.columns, {c.case_id for c in plan.cases}, drop_failed=retry_failed,
                       metadata=meta)
    done = table.done
    todo = [t for t in plan.tasks() if t.case_id not in done]
    n_workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    eng: Any = _ProcessEngine(n_workers) if engine == "process" else _DaskEngine(n_workers, scheduler)
    result = SweepResult(spec.output, len(plan.cases), len(plan.cases) - len(todo), 0, 0, False, 0.0, engine,
                         n_workers)
    bar = None
    if progress:
        bar = tqdm(total=len(plan.cases), initial=result.skipped, unit="case", desc=spec.output.name,
                   file=stream or sys.stderr, dynamic_ncols=True, smoothing=0.1)
    start = time.perf_counter()
    cancel = False
    try:
        if todo:
            for row in eng.results(todo, plan.reference):
                table.append(row)
                result.ran += 1
                if row["status"] != "ok":
                    result.failed += 1
                    result.failures.append(f"case {row['case_index']} ({row['case_id']}): {row['error']}")
                if bar is not None:
                    bar.update(1)
                    if result.failed:
                        bar.set_postfix(failed=result.failed, refresh=False)
    except KeyboardInterrupt:
        result.interrupted = True
        cancel = True
    except BaseException:
        cancel = True
        raise
    finally:
        result.wall_time_s = time.perf_counter() - start
        if bar is not None:
            bar.close()
        try:
            eng.close(cancel)
        finally:
            table.close()
    result.failed_total = sum(1 for r in table.rows.values() if r.get("status") != "ok")
    return result
