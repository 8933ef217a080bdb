"""Imported once by the local pool's fork server, so forked workers start with the pipeline
and its stages already imported (a stage that fails to import fails in its run instead)."""

import contextlib
import importlib

from uamsim import pipeline, scenario  # noqa: F401
from uamsim.sweep import worker  # noqa: F401

for _module in list(pipeline.STAGE_MODULES.values()):
    with contextlib.suppress(Exception):
        importlib.import_module(_module)
