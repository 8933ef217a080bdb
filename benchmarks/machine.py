"""What machine a benchmark ran on: one line, shared by every script in benchmarks/."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def cpu_model() -> str:
    """The CPU model from /proc/cpuinfo (or what platform knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def describe() -> str:
    """Host, cores, CPU, Python and NumPy versions, and the load average at the time."""
    import numpy

    return (f"{platform.node()}: nproc = {os.cpu_count()}, {cpu_model()}, "
            f"Python {platform.python_version()}, NumPy {numpy.__version__}, "
            f"load average {os.getloadavg()[0]:.1f}")
