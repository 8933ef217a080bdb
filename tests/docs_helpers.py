"""Helpers of the tests that pin the documentation's generated blocks (docs/doc_blocks.py):
load a generator script of docs/, compare a page's block with a regenerated one, read the
cells of a block's Markdown rows."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

DOCS = Path(__file__).resolve().parent.parent / "docs"


def load_doc_script(name: str) -> ModuleType:
    """docs/<name>.py as a module (it puts docs/ on sys.path for doc_blocks)."""
    spec = importlib.util.spec_from_file_location(f"{name}_doc", DOCS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def check_block(script: ModuleType, name: str, text: str) -> None:
    """The page's block ``name`` is ``text`` (else: regenerate with the script's --write)."""
    import doc_blocks  # on sys.path: the script put docs/ there

    assert doc_blocks.current_block(name, script.SCRIPT, script.PAGE) == \
        doc_blocks.block(name, script.SCRIPT, text), (
        f"{script.PAGE.name}: the {name} figures changed; run python docs/{script.SCRIPT} "
        "--write")


def md_rows(text: str, first: str = "") -> list[list[str]]:
    """The cells of the Markdown rows of ``text`` whose first cell starts with ``first``."""
    return [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in text.splitlines()
            if ln.startswith(f"| {first}")]
