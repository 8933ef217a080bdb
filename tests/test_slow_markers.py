"""The conftest's lists of slow tests name modules and tests that exist (a renamed test would
silently drop out of the list and slow down the fast subset)."""

from __future__ import annotations

import re
from pathlib import Path

from conftest import SLOW_MODULES, SLOW_TESTS

TESTS = Path(__file__).parent


def test_every_listed_slow_module_and_test_exists():
    for module in SLOW_MODULES:
        assert (TESTS / f"{module}.py").is_file(), module
    for name in SLOW_TESTS:
        file, _, func = name.partition("::")
        text = (TESTS / file).read_text(encoding="utf-8")
        assert re.search(rf"^def {re.escape(func)}\(", text, re.M), name
