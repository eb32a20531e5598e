"""Analysis of runs: metrics over coning histories (ROS-free)."""

from .metrics import ConingMetrics, coning_metrics, value_at

__all__ = ["ConingMetrics", "coning_metrics", "value_at"]
