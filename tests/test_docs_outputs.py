"""docs/outputs.md documents every table of a run directory, every column of each, and nothing
else: its column tables are checked against the schemas the catalog declares
(uamsim.catalog.TABLES, uamsim.schemas), with the optional columns some runs add."""

from __future__ import annotations

import re
from pathlib import Path

import pyarrow as pa
import pytest

from uamsim import catalog, schemas

PAGE = Path(__file__).resolve().parents[1] / "docs" / "outputs.md"

#: the optional columns a feature adds to a catalog table (written after the schema's own)
EXTRAS: dict[str, tuple[pa.Schema, ...]] = {
    "flights": (schemas.VERTIPORT_FLIGHT_EXTRAS, schemas.TRACKS_FLIGHT_EXTRAS),
    "trajectories": (schemas.TRACKS_TRAJECTORY_EXTRAS,),
    "segments": (schemas.SEGMENT_EXTRAS, schemas.SEGMENT_AIR),
    "waypoints3d": (schemas.SEGMENT_EXTRAS,),
    "timeseries": (schemas.TIMESERIES_EXTRAS,),
}
#: the unit column's words (the page's "Columns" section says what each means)
UNITS = {"m", "s", "m/s", "rad", "rad/s", "W", "J", "V", "A", "1/h", "1", "count", "id",
         "text", "bool", "SI", "—"}
OPTIONAL = "*only "


def documented(page: str) -> dict[str, list[tuple[list[str], str, str]]]:
    """Per ``## `<name>.parquet``` section: its column table's rows as (column names, unit,
    meaning)."""
    out: dict[str, list[tuple[list[str], str, str]]] = {}
    for section in re.split(r"^## ", page, flags=re.M)[1:]:
        head, _, body = section.partition("\n")
        m = re.fullmatch(r"`(\w+)\.parquet`", head.strip())
        if not m:
            continue
        rows = []
        for line in body.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not line.startswith("|") or cells[0] in ("column", "---"):
                continue
            assert len(cells) == 3, f"{m.group(1)}: not 'column | unit | meaning': {line}"
            rows.append((re.findall(r"`(\w+)`", cells[0]), cells[1], cells[2]))
        out[m.group(1)] = rows
    return out


@pytest.fixture(scope="module")
def page() -> str:
    return PAGE.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def sections(page: str) -> dict[str, list[tuple[list[str], str, str]]]:
    return documented(page)


def test_every_schema_is_a_table_or_a_tables_extra() -> None:
    """A schema added to uamsim.schemas without a catalog table or a place in EXTRAS (so
    without documentation checked here) fails."""
    declared = {id(t.schema) for t in catalog.TABLES}
    declared |= {id(s) for extras in EXTRAS.values() for s in extras}
    loose = [name for name, value in vars(schemas).items()
             if isinstance(value, pa.Schema) and id(value) not in declared]
    assert loose == []
    assert set(EXTRAS) <= {t.name for t in catalog.TABLES}


def test_every_table_has_a_section_and_a_row_in_the_file_list(page, sections) -> None:
    names = {t.name for t in catalog.TABLES}
    assert set(sections) == names
    file_list = page[: page.index("\n## ")]
    listed = set(re.findall(r"^\| `(\w+)\.parquet` \|", file_list, flags=re.M))
    assert listed == names


@pytest.mark.parametrize("table", catalog.TABLES, ids=lambda t: t.name)
def test_documented_columns_are_the_schemas(table: catalog.TableSpec, sections) -> None:
    """Every column of the table (its schema's and its optional ones) is documented once, the
    schema's own in the order written, and nothing else is; optional columns say so."""
    rows = sections[table.name]
    names = [n for cols, _, _ in rows for n in cols]
    own = list(table.schema.names)
    extra = [n for s in EXTRAS.get(table.name, ()) for n in s.names if n not in own]
    assert len(names) == len(set(names)), f"documented twice: {names}"
    assert sorted(set(own) - set(names)) == [], "columns of the schema not documented"
    assert sorted(set(extra) - set(names)) == [], "optional columns not documented"
    assert sorted(set(names) - set(own) - set(extra)) == [], "documented but in no schema"
    assert [n for n in names if n in own] == own, "not in the schema's order"
    for cols, _, meaning in rows:
        optional = {c in extra for c in cols}
        assert len(optional) == 1, f"{cols}: own and optional columns in one row"
        assert optional.pop() == meaning.startswith(OPTIONAL), (
            f"{cols}: an optional column's meaning starts {OPTIONAL!r}, and only theirs")


@pytest.mark.parametrize("table", catalog.TABLES, ids=lambda t: t.name)
def test_units_fit_the_columns_types(table: catalog.TableSpec, sections) -> None:
    """Each row has a unit from the page's vocabulary, and it fits the Arrow type: strings are
    text, booleans bool, integers an id, count or a plain number; floats are no text, bool
    or id (a row with no unit says where its columns are described)."""
    fields = {f.name: f.type for s in (table.schema, *EXTRAS.get(table.name, ())) for f in s}
    for cols, unit, meaning in sections[table.name]:
        assert unit in UNITS, f"{cols}: unit {unit!r}"
        assert meaning, f"{cols}: no meaning"
        types = {fields[c] for c in cols if c in fields}  # unknown names: the test above
        if unit == "—":
            assert meaning.startswith("as in"), f"{cols}: no unit and no reference"
            continue
        for kind in types:  # (a mean and a maximum of a count: float and int, both count)
            if pa.types.is_string(kind):
                assert unit == "text", cols
            elif pa.types.is_boolean(kind):
                assert unit == "bool", cols
            elif pa.types.is_integer(kind):
                assert unit in ("id", "count", "1"), cols
            else:
                assert unit not in ("text", "bool", "id"), cols


def test_the_margin_columns_are_every_limits() -> None:
    """segment_results has a margin_<limit> column for every limit the evaluation checks, and
    the page names each (the rows above check the page against the schema)."""
    from uamsim.performance.feasibility import LIMITS

    assert schemas.MARGIN_LIMITS == LIMITS
    names = schemas.SEGMENT_RESULTS.names
    assert [n for n in names if n.startswith("margin_")] == [f"margin_{k}" for k in LIMITS]


def test_the_parser_sees_a_missing_and_an_unknown_column(page) -> None:
    """The checks above can fail: a page missing a column, or naming one no schema has,
    differs from the schema."""
    dropped = page.replace("| `pitch` | rad |", "| `pitches` | rad |")
    rows = documented(dropped)["timeseries"]
    names = {n for cols, _, _ in rows for n in cols}
    assert "pitch" not in names and "pitches" in names
    assert "pitch" in {n for cols, _, _ in documented(page)["timeseries"] for n in cols}
