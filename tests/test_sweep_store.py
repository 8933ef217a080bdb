"""The DuckDB results store: one transaction per batch, replace-not-duplicate, missing tables."""

from __future__ import annotations

import duckdb
import pyarrow as pa
import pytest

from uamsim.sweep import store as store_mod
from uamsim.sweep.store import ResultsStore, arrow_type


def _result(h: str, status: str = "done", *, metrics: dict | None = None,
            flights: int = 0, missions: bool = False) -> dict:
    tables = {}
    if flights:
        tables["flights_summary"] = pa.table({"flight_id": pa.array(range(flights), pa.int64()),
                                              "valid": pa.array([True] * flights)})
    if missions:
        tables["mission_results"] = pa.table({"mission_id": pa.array([0, 1], pa.int64()),
                                              "feasible": pa.array([True, False])})
    return {"run_hash": h, "status": status, "error": "" if status == "done" else "boom",
            "worker": "w:1", "started_at": 1.0e9, "finished_at": 1.0e9 + 2, "wall_time": 2.0,
            "timings": {"traffic": 1.5}, "summary": {"traffic": metrics or {}},
            "traffic_metrics": metrics, "tables": tables}


def _row(result: dict, n: int) -> dict:
    return {"result": result, "sweep": "s", "seq": 0, "seed": 1, "params": {"n_agents": n},
            "stages": ["traffic"], "run_dir": "/x"}


def _count(db, sql):
    with duckdb.connect(str(db), read_only=True) as con:
        return con.execute(sql).fetchall()


def test_record_then_rerecord_replaces(tmp_path):
    db = tmp_path / "results.duckdb"
    st = ResultsStore(db)
    types = {"n_agents": pa.int64()}
    st.record([_row(_result("a", metrics={"los_count": 1}, flights=3), 5),
               _row(_result("b", "failed"), 6)], types)
    assert st.statuses() == {"a": "done", "b": "failed"}
    st.release()
    # b re-run successfully, a recorded again: still one row each, a's old flights replaced
    st2 = ResultsStore(db)
    st2.record([_row(_result("a", metrics={"los_count": 2}, flights=2), 5),
                _row(_result("b", metrics={"los_count": 0}, flights=1), 6)], types)
    st2.release()
    assert _count(db, "SELECT run_hash, status FROM runs ORDER BY 1") == [("a", "done"),
                                                                         ("b", "done")]
    assert _count(db, "SELECT run_hash, count(*) FROM flights_summary GROUP BY 1 ORDER BY 1") \
        == [("a", 2), ("b", 1)]
    assert _count(db, "SELECT run_hash, los_count FROM traffic_metrics ORDER BY 1") == \
        [("a", 2), ("b", 0)]
    assert _count(db, "SELECT error FROM runs WHERE run_hash = 'b'") == [("",)]


def test_missing_tables_are_tolerated_and_columns_grow(tmp_path):
    db = tmp_path / "results.duckdb"
    st = ResultsStore(db)
    st.record([_row(_result("a", metrics={"los_count": 1}), 5)], {"n_agents": pa.int64()})
    st.release()
    tables = {r[0] for r in _count(db, "SHOW TABLES")}
    assert tables == {"runs", "traffic_metrics"}  # no flights, no evaluation: no such tables
    # a later run brings a new metric, a float where ints were, and mission results
    st.record([_row(_result("b", metrics={"los_count": 2.5, "nmac_count": 1}, missions=True),
                    6)], {"n_agents": pa.int64()})
    st.release()
    assert _count(db, "SELECT run_hash, los_count, nmac_count FROM traffic_metrics ORDER BY 1") \
        == [("a", 1.0, None), ("b", 2.5, 1)]
    assert _count(db, "SELECT avg(feasible::INT) FROM mission_results") == [(0.5,)]


def test_a_failing_batch_leaves_nothing(tmp_path, monkeypatch):
    """All tables of a batch are written in one transaction: an error midway rolls back."""
    db = tmp_path / "results.duckdb"
    st = ResultsStore(db)
    st.record([_row(_result("a", flights=2), 5)], {"n_agents": pa.int64()})
    real = store_mod._insert

    def broken(con, name, table, cache):
        if name == "flights_summary":
            raise RuntimeError("disk on fire")
        return real(con, name, table, cache)

    monkeypatch.setattr(store_mod, "_insert", broken)
    with pytest.raises(RuntimeError):
        st.record([_row(_result("a", flights=5), 5), _row(_result("c", flights=4), 7)],
                  {"n_agents": pa.int64()})
    st.release()
    # the old record of "a" is intact (its delete was rolled back), "c" is absent
    assert _count(db, "SELECT run_hash FROM runs") == [("a",)]
    assert _count(db, "SELECT count(*) FROM flights_summary") == [(2,)]
    monkeypatch.setattr(store_mod, "_insert", real)
    st.record([_row(_result("c", flights=4), 7)], {"n_agents": pa.int64()})
    st.release()
    assert _count(db, "SELECT count(*) FROM flights_summary") == [(6,)]


def test_arrow_type():
    assert arrow_type([True, None, False]) == pa.bool_()
    assert arrow_type([1, 2, None]) == pa.int64()
    assert arrow_type([1, 2.5]) == pa.float64()
    assert arrow_type(["mvp", 1]) == pa.string()
    assert arrow_type([None]) == pa.float64()


def test_statuses_of_missing_store(tmp_path):
    assert ResultsStore(tmp_path / "none.duckdb").statuses() == {}
    assert not (tmp_path / "none.duckdb").exists()


def test_widening_after_a_delete_in_the_same_transaction(tmp_path):
    """Re-recording a run whose new metrics widen a column: delete + ALTER + insert at once."""
    db = tmp_path / "results.duckdb"
    st = ResultsStore(db)
    st.record([_row(_result("a", metrics={"los_count": 1}), 5)], {"n_agents": pa.int64()})
    st.record([_row(_result("a", metrics={"los_count": 1.5, "new": True}), 5)],
              {"n_agents": pa.int64()})
    st.release()
    assert _count(db, "SELECT run_hash, los_count, new FROM traffic_metrics") == \
        [("a", 1.5, True)]


def test_a_reader_gets_the_file_from_a_holding_writer(tmp_path):
    db = tmp_path / "results.duckdb"
    st = ResultsStore(db)
    st.record([_row(_result("a"), 5)], {"n_agents": pa.int64()})
    assert st._con is not None and not st.readers_waiting()
    req = db.with_name(db.name + store_mod.READ_REQUEST + "123")
    req.touch()
    assert st.readers_waiting()
    st.release()
    req.unlink()
    assert not st.readers_waiting()
