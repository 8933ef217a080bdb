"""Which traffic algorithms exist, by kind and name: entry points, found without importing them.

A foundation module (below the scenario and the stages). Every algorithm - uamsim's own and a
user's - is an entry point in one of the groups ``uamsim.access``, ``uamsim.avoidance``,
``uamsim.structure`` and ``uamsim.planner`` (uamsim's are declared in its pyproject.toml). A
package adds an avoidance method by declaring one in its own metadata::

    [project.entry-points."uamsim.avoidance"]
    potential = "mypkg.potential:PotentialField"

after which ``avoidance = "potential"`` is valid in a scenario (docs/traffic_alternatives.md
shows a whole example). :func:`names` reads the installed packages' metadata only, so the
scenario checks names without importing the traffic code; :func:`load` imports the one that
is asked for. What an algorithm of each kind must provide is in
:mod:`uamsim.traffic.interfaces`. :func:`register` adds one at run time (tests, notebooks).
"""

from __future__ import annotations

from functools import cache
from importlib import metadata
from typing import Any

KINDS = ("access", "avoidance", "structure", "planner")
_runtime: dict[str, dict[str, Any]] = {kind: {} for kind in KINDS}
_loaded: dict[tuple[str, str], Any] = {}


class AlgorithmError(ValueError, LookupError):
    """An algorithm that is not installed, or whose entry point does not load. A ValueError
    too, so a scenario's validators (pydantic) report it as the field's one-line error."""


def group(kind: str) -> str:
    """The entry-point group of a kind of algorithm."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind of algorithm {kind!r} (kinds: {', '.join(KINDS)})")
    return f"uamsim.{kind}"


@cache
def _entry_points(kind: str) -> dict[str, metadata.EntryPoint]:
    out: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=group(kind)):
        seen = out.get(ep.name)
        # the same package found twice on the path (an editable install and a build) is one
        if seen is not None and seen.value != ep.value:
            raise AlgorithmError(f"{kind} {ep.name!r} is declared twice: {seen.value} and "
                                 f"{ep.value}")
        out.setdefault(ep.name, ep)
    return out


def names(kind: str) -> list[str]:
    """The registered names of one kind (installed entry points and run-time ones), sorted."""
    found = set(_entry_points(kind)) | set(_runtime[kind])
    if not found:
        raise AlgorithmError(f"no {group(kind)} entry points are installed: uamsim's package "
                             "metadata is missing or stale (reinstall it: pip install -e .)")
    return sorted(found)


def load(kind: str, name: str) -> Any:
    """The algorithm ``name`` of ``kind`` (imported on first use)."""
    group(kind)  # a ValueError for an unknown kind
    if name in _runtime[kind]:
        return _runtime[kind][name]
    key = (kind, name)
    if key not in _loaded:
        ep = _entry_points(kind).get(name)
        if ep is None:
            raise AlgorithmError(f"unknown {kind} {name!r} (known: {', '.join(names(kind))})")
        try:
            _loaded[key] = ep.load()
        except Exception as exc:  # a broken plug-in names itself, whatever it raised
            raise AlgorithmError(f"{kind} {name!r} ({ep.value}) does not load: "
                                 f"{type(exc).__name__}: {exc}") from exc
    return _loaded[key]


def register(kind: str, name: str, obj: Any) -> None:
    """Add an algorithm at run time (in this process only)."""
    _runtime[kind][name] = obj


def unregister(kind: str, name: str) -> None:
    """Remove an algorithm added with :func:`register`."""
    _runtime[kind].pop(name, None)


def refresh() -> None:
    """Forget what was found: read the installed packages' metadata again (after a package
    was installed or put on ``sys.path`` in this process)."""
    _entry_points.cache_clear()
    _loaded.clear()
