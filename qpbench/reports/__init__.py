"""Reports people look at: ``qpbench report`` writes a self-contained HTML page and the same in Markdown."""

from .build import build_report, read_artefacts

__all__ = ["build_report", "read_artefacts"]
