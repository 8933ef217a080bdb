"""Atomic writes: whole file or nothing, usual permissions, no temporary files left."""

from __future__ import annotations

import os
import stat

import pandas as pd
import pytest

from uamsim.errors import InputError
from uamsim.io import read_table, read_toml, write_table, write_text


def test_table_round_trip_and_mode(tmp_path):
    df = pd.DataFrame({"a": [1, 2], "b": [0.5, 1.5]})
    write_table(df, tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(read_table(tmp_path / "t.parquet"), df)
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE((tmp_path / "t.parquet").stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["t.parquet"]


def test_failed_write_keeps_old_file(tmp_path):
    path = tmp_path / "x.txt"
    write_text("old", path)

    class Boom(Exception):
        pass

    def bad(_tmp):
        raise Boom

    from uamsim import io

    with pytest.raises(Boom):
        io._atomic(path, bad)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]


def test_missing_and_bad_files(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_table(tmp_path / "none.parquet")
    (tmp_path / "bad.toml").write_text("a = [")
    with pytest.raises(InputError, match="not valid TOML"):
        read_toml(tmp_path / "bad.toml")


def test_unreadable_table_is_an_input_error(tmp_path):
    write_table(pd.DataFrame({"a": [1.0, 2.0]}), tmp_path / "t.parquet")
    data = (tmp_path / "t.parquet").read_bytes()
    (tmp_path / "t.parquet").write_bytes(data[: len(data) // 2])  # a killed copy
    with pytest.raises(InputError, match="t.parquet: not a readable Parquet table"):
        read_table(tmp_path / "t.parquet")


def test_json_has_no_infinity_or_nan(tmp_path):
    import json

    import numpy as np

    from uamsim.io import write_json

    write_json({"t0": float("inf"), "x": np.float64("nan"), "y": [-np.inf, 1.5]},
               tmp_path / "s.json")
    text = (tmp_path / "s.json").read_text()
    # strict JSON (what a browser or DuckDB reads): no Infinity / NaN literals
    strict = json.loads(text, parse_constant=lambda c: pytest.fail(f"literal {c}"))
    assert strict == {"t0": None, "x": None, "y": [None, 1.5]}
