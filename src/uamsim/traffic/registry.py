"""The traffic layer's view of the algorithm registry: look an algorithm up and build it.

Names and classes come from :mod:`uamsim.algorithms` (entry points; no hand-kept list). An
algorithm's options are the scenario's ``[traffic.NAME]`` table, validated by its own
``Options`` model: uamsim's own algorithms have typed sections in the scenario
(``traffic.mvp``, ``traffic.orca``, ``traffic.strategic``, ``traffic.sipp``,
``traffic.local``), an installed one's table is kept as written and validated here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pydantic import BaseModel, ValidationError

from uamsim import algorithms
from uamsim.errors import InputError
from uamsim.scenario import ALGORITHM_SECTIONS, Scenario, validation_error
from uamsim.traffic.interfaces import (
    AccessControl,
    AirspaceStructure,
    Avoidance,
    PlannedAccess,
    Planner,
    TrafficContext,
)

#: the Protocols an instance of each kind must satisfy (one of them)
PROTOCOLS: dict[str, tuple[type, ...]] = {
    "access": (AccessControl, PlannedAccess), "avoidance": (Avoidance,),
    "structure": (AirspaceStructure,), "planner": (Planner,),
}


def names(kind: str) -> list[str]:
    """Installed names of one kind of algorithm."""
    return algorithms.names(kind)


def get(kind: str, name: str) -> Any:
    """The class registered as ``name`` of ``kind`` (InputError when it does not load)."""
    try:
        return algorithms.load(kind, name)
    except algorithms.AlgorithmError as exc:
        raise InputError(f"{algorithms.group(kind)} entry point {name!r}", None,
                         str(exc)) from None


def register(kind: str, name: str) -> Callable[[Any], Any]:
    """Decorator: register a class as algorithm ``name`` of ``kind`` in this process (an
    installed package declares an entry point instead: see uamsim.algorithms)."""

    def deco(obj: Any) -> Any:
        algorithms.register(kind, name, obj)
        return obj

    return deco


def options(kind: str, name: str, sc: Scenario) -> BaseModel:
    """The validated options of algorithm ``name`` (InputError naming the scenario field)."""
    cls = get(kind, name)
    model: type[BaseModel] = getattr(cls, "Options", None) or _missing(kind, name)
    if name in ALGORITHM_SECTIONS:
        value = getattr(sc.traffic, name)
        if isinstance(value, model):
            return value
        raw = value.model_dump() if isinstance(value, BaseModel) else value
    else:
        raw = sc.traffic.algorithm_options.get(name, {})
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        err = validation_error(sc.source or "scenario", exc)
        field = f"traffic.{name}" + ("" if err.field == "(top level)" else f".{err.field}")
        raise InputError(err.file, field, err.problem) from None


def _missing(kind: str, name: str) -> type[BaseModel]:
    raise InputError(f"{kind} {name!r}", None, "has no Options model (uamsim.traffic."
                     "interfaces: every algorithm class declares one)")


def build(kind: str, name: str, sc: Scenario, context: TrafficContext) -> Any:
    """Algorithm ``name`` of ``kind`` built for one simulation, checked against its Protocol."""
    obj = get(kind, name)(options(kind, name, sc), context)
    if not isinstance(obj, PROTOCOLS[kind]):
        wanted = " or ".join(p.__name__ for p in PROTOCOLS[kind])
        raise InputError(f"{kind} {name!r}", None, f"{type(obj).__name__} does not provide "
                         f"the {wanted} interface (uamsim.traffic.interfaces)")
    return obj
