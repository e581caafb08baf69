"""SB3 callbacks that read the info contract (docs/design.md §5)."""

from sb3_pushgrasp.callbacks.grasp_metrics import CSV_COLUMNS, GraspMetricsCallback

__all__ = ["CSV_COLUMNS", "GraspMetricsCallback"]
