"""Helpers shared by the test files (import them with ``from helpers import ...``).

Sweep tests: tiny sweep files, reading a store back in a canonical order, comparing two
stores. The probe stage the sweep tests register is in ``probe_stage.py``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import duckdb
import pandas as pd

from uamsim.sweep.store import ResultsStore

#: columns that legitimately differ between two executions of the same run
VOLATILE = {"worker", "started_at", "finished_at", "wall_time", "timings", "summary", "run_dir"}

TINY_SCENARIO = """\
name = "tiny"
seed = 3
[airspace]
width = "8 km"
[traffic.level]
n_agents = 5
ramp_time = "100 s"
[traffic.stop]
valid_flights = {valid_flights}
"""


def write_sweep(folder: Path, body: str, *, valid_flights: int = 5) -> Path:
    """A tiny base scenario and a sweep file ``sweep.toml`` using it, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tiny.toml").write_text(TINY_SCENARIO.format(valid_flights=valid_flights))
    path = folder / "sweep.toml"
    path.write_text('base = "tiny.toml"\n' + body)
    return path


@contextmanager
def connect(db: Path, wait: float = 30.0) -> Iterator[duckdb.DuckDBPyConnection]:
    """A read-only connection, asking a running coordinator to let go of the file."""
    with ResultsStore(Path(db)).reading(wait=wait) as con:
        yield con


ORDER = {"runs": ["run_hash"], "traffic_metrics": ["run_hash"], "run_metrics": ["run_hash"],
         "flights_summary": ["run_hash", "flight_id"],
         "mission_results": ["run_hash", "mission_id"],
         "segment_results": ["run_hash", "mission_id", "seq"], "sweep_axes": ["path"]}


def tables_of(sweep_dir: Path) -> dict[str, pd.DataFrame]:
    """Every table of a sweep's store, volatile columns dropped, rows in a canonical order."""
    with connect(Path(sweep_dir) / "results.duckdb") as con:
        names = [r[0] for r in con.execute("SHOW TABLES").fetchall()]
        out = {}
        for name in names:
            df = con.execute(f'SELECT * FROM "{name}"').df()
            df = df.drop(columns=[c for c in df.columns if c in VOLATILE])
            df = df[sorted(df.columns)]
            out[name] = df.sort_values(ORDER.get(name, list(df.columns))).reset_index(drop=True)
        return out


def assert_same_tables(a: dict[str, pd.DataFrame], b: dict[str, pd.DataFrame]) -> None:
    assert sorted(a) == sorted(b)
    for name in a:
        pd.testing.assert_frame_equal(a[name], b[name], check_like=False, obj=name)


def table_digest(df: pd.DataFrame) -> str:
    """SHA-256 of a table's column names, dtypes and values, column by column: two tables with
    the same digest hold the same bits (strings compared as text)."""
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for c in df.columns:
        h.update(c.encode())
        h.update(b"\0")
        a = df[c].to_numpy()
        if a.dtype == object or str(df[c].dtype) in ("category", "string"):
            h.update("\0".join(map(str, df[c].astype(str).tolist())).encode())
        else:
            h.update(str(a.dtype).encode())
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def table_fingerprint(df: pd.DataFrame) -> dict[str, object]:
    """A table's content, robust to the last bits of floating-point results that depend on the
    CPU (NumPy's SIMD sin/cos/exp differ by an ulp between AVX2 and AVX-512): the row count,
    each non-float column's SHA-256 (exact), and each float column's sum, sum of |x|, minimum,
    maximum and NaN count (compare with :func:`same_fingerprint`)."""
    import hashlib

    import numpy as np

    out: dict[str, object] = {"rows": len(df)}
    for c in df.columns:
        a = df[c].to_numpy()
        if a.dtype.kind == "f":
            x = a.astype(float)
            ok = x[np.isfinite(x)]
            out[c] = [float(ok.sum()), float(np.abs(ok).sum()),
                      float(ok.min()) if ok.size else 0.0, float(ok.max()) if ok.size else 0.0,
                      int((~np.isfinite(x)).sum())]
        else:
            text = "\0".join(map(str, df[c].astype(str).tolist()))
            out[c] = hashlib.sha256(text.encode()).hexdigest()
    return out


def same_fingerprint(got: dict[str, object], want: dict[str, object], rel: float = 1e-9) -> None:
    """Assert two :func:`table_fingerprint` s agree: exact columns exactly, float statistics
    within ``rel`` (relative; 1e-9 of the column's sum of |x| as the absolute floor)."""
    import pytest

    assert got.keys() == want.keys()
    for c, w in want.items():
        g = got[c]
        if isinstance(w, list):
            assert isinstance(g, list) and g[4] == w[4], c
            scale = max(abs(w[1]), 1.0)
            assert g[:4] == pytest.approx(w[:4], rel=rel, abs=rel * scale), c
        else:
            assert g == w, c


def invoke(*args: str):  # noqa: ANN201
    """Run the CLI in-process (typer's CliRunner; stderr apart from stdout)."""
    from typer.testing import CliRunner

    from uamsim.cli import app

    return CliRunner().invoke(app, list(args))


def assert_one_line_error(res, *words: str) -> None:
    """A user's mistake: exit code 2, one line on stderr holding every one of ``words``."""
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    for word in words:
        assert word in lines[0], lines[0]
    assert res.exception is None or isinstance(res.exception, SystemExit)


def assert_bad_scenario_file(tmp_path: Path, text: str, *words: str, command: str = "run",
                             name: str = "bad.toml") -> None:
    """``text`` as a scenario file through ``uamsim COMMAND FILE -o RUN``: one line on stderr
    naming the file and holding ``words``, exit 2, and no run directory written."""
    path = tmp_path / name
    path.write_text(text)
    out = tmp_path / "run"
    assert_one_line_error(invoke(command, str(path), "-o", str(out)), str(path), *words)
    assert not out.exists()


def browser_or_skip():
    """Playwright's sync API, or skip the calling test module (call it at module level) where
    Chromium or Playwright is missing; ``.ci/browser-setup`` installs both."""
    import pytest

    if not CHROMIUM.exists():
        pytest.skip("Chromium is not installed at /usr/bin/chromium (apt-get install chromium; "
                    ".ci/browser-setup does this)", allow_module_level=True)
    return pytest.importorskip(
        "playwright.sync_api", reason="Playwright for Python is not installed (pip install "
        "playwright; .ci/browser-setup does this)")


#: where the browser tests find Chromium
CHROMIUM = Path("/usr/bin/chromium")
