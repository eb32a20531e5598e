"""Analysis of runs (ROS-free), returning data: bags -> arrays (:mod:`.bagdata`), the paper's metrics
(:mod:`.metrics`, :mod:`.summary`), the reproduction's statements and measured values
(:mod:`.reproduction`), the coupled flight's facts (:mod:`.coupled_facts`) and the energy study
(:mod:`.energy_study`). Their Markdown and figures are drawn by :mod:`oedipus_ros.reports`."""

from .metrics import ConingMetrics, coning_metrics, value_at

_LAZY = {"RunData": "bagdata", "TopicArrays": "bagdata", "load_run": "bagdata", "RunSummary": "summary",
         "summarize": "summary"}


def __getattr__(name: str):  # noqa: ANN202 - PEP 562: bag reading and scipy.signal/stats load on first use
    if name in _LAZY:
        import importlib  # start-up: see __getattr__ (bag reading, scipy.signal/stats on first use)

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ConingMetrics", "RunData", "RunSummary", "TopicArrays", "coning_metrics", "load_run", "summarize",
           "value_at"]
