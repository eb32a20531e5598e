"""Parameter sweeps on the dynamics core's fast path (no rclpy).

    from oedipus_ros.sweep import load_sweep, prepare, run_sweep
    plan = prepare(load_sweep("config/sweeps/example_tether.yaml"))  # every case validated up front
    result = run_sweep(plan, engine="process", workers=2)            # or engine="dask", scheduler=ADDRESS

:mod:`.spec` is the sweep-file schema (declared with the field types of
:mod:`.fields`), :mod:`.cases` the deterministic case list with stable ids,
:mod:`.run` the engines and :mod:`.table` the interrupt-safe results table
(CSV or Parquet, locked while a sweep writes it). The command is
``oedipus-sweep`` (:mod:`oedipus_ros.cli.sweep`).
"""

from .cases import build_cases, Case, case_id
from .run import CaseTask, columns, ENGINES, execute, History, Plan, prepare, run_sweep, SweepResult
from .spec import load_sweep, loads_sweep, SweepSpec
from .table import read_table

__all__ = [
    "ENGINES", "Case", "CaseTask", "History", "Plan", "SweepResult", "SweepSpec", "build_cases", "case_id",
    "columns", "execute", "load_sweep", "loads_sweep", "prepare", "read_table", "run_sweep"
]
