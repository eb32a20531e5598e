"""Analysis of runs (ROS-free): bags -> arrays (:mod:`.bagdata`), the paper's metrics
(:mod:`.metrics`, :mod:`.summary`) and the paper-style figure (:mod:`.plots`)."""

from .bagdata import RunData, TopicArrays, load_run
from .metrics import ConingMetrics, coning_metrics, value_at
from .summary import RunSummary, summarize

__all__ = ["ConingMetrics", "RunData", "RunSummary", "TopicArrays", "coning_metrics", "load_run", "summarize",
           "value_at"]
