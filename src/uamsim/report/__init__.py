"""The report stage: the paper's figures, a self-contained HTML report and a traffic replay."""

from uamsim.report.stage import build_report

__all__ = ["build_report"]
