"""Algorithms chosen by name in the scenario, looked up here.

Adding an algorithm is one function and one ``register`` call in its own module; the module
is listed in ``_MODULES`` so its entries exist as soon as the registry is asked.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

_REGISTRY: dict[str, dict[str, Any]] = {"access": {}, "avoidance": {}, "structure": {},
                                         "planner": {}}
_MODULES = ("uamsim.traffic.access", "uamsim.traffic.avoidance", "uamsim.traffic.airspace",
            "uamsim.traffic.orca", "uamsim.traffic.planning.strategic",
            "uamsim.traffic.planning.decoupled", "uamsim.traffic.planning.sipp",
            "uamsim.traffic.planning.local",
)
_loaded = False


def register(kind: str, name: str) -> Callable[[Any], Any]:
    """Decorator: register ``obj`` as algorithm ``name`` of ``kind``."""

    def deco(obj: Any) -> Any:
        _REGISTRY[kind][name] = obj
        return obj

    return deco


def _load() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for mod in _MODULES:
            importlib.import_module(mod)


def names(kind: str) -> list[str]:
    """Registered names of one kind of algorithm."""
    _load()
    return sorted(_REGISTRY[kind])


def get(kind: str, name: str) -> Any:
    """The algorithm registered as ``name`` of ``kind``."""
    _load()
    return _REGISTRY[kind][name]
