"""The whole pipeline on the packaged paper scenario: `uamsim run`, wall time per stage and total.

    python benchmarks/pipeline.py [--repeat 3]

Runs `uamsim run -o TMP` in a fresh process each time (so imports count), reads the stage
timings from summary.json, and prints them beside the paper's 2 h 28.21 min on 88 cores.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe  # benchmarks/machine.py (scripts run from this folder)

PAPER_SECONDS = 2 * 3600 + 28.21 * 60


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(describe())
    rows = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "uamsim.cli", "run", "-o", tmp], check=True,
                           capture_output=True)
            wall = time.perf_counter() - t0
            summary = json.loads((Path(tmp) / "summary.json").read_text())
        rows.append((wall, summary["timings"], summary["evaluation"]))
    best = min(rows, key=lambda r: r[0])
    wall, timings, evaluation = best
    print(f"missions: {evaluation.get('missions', 'n/a')}")
    for name, secs in timings.items():
        print(f"  {name:<11} {secs:6.2f} s")
    print(f"  {'stages':<11} {sum(timings.values()):6.2f} s")
    print(f"  {'process':<11} {wall:6.2f} s (best of {args.repeat}; median "
          f"{sorted(r[0] for r in rows)[len(rows) // 2]:.2f} s; includes imports)")
    print(f"paper (SUAVE, 88 cores): {PAPER_SECONDS:,.0f} s -> {PAPER_SECONDS / wall:,.0f}x "
          "less wall time")


if __name__ == "__main__":
    main()
