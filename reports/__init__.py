"""Reports people look at: ``qpbench report`` writes a self-contained HTML page and the same in Markdown."""

from .build import ReportOptions, build_report

__all__ = ["ReportOptions", "build_report"]
