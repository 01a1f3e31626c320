"""docs/reliability.md names only tests that exist, and every test of the reliability files (no drift)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reliability.md"


def _tests_in(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {node.name for node in tree.body if isinstance(node, ast.FunctionDef) and node.name.startswith("test_")}


def _table_rows(text: str) -> list[list[str]]:
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| class")]
    return [[cell.strip() for cell in row.strip("|").split(" | ")] for row in rows]


def test_every_row_names_an_existing_test():
    rows = _table_rows(DOC.read_text())
    assert len(rows) >= 30
    for row in rows:
        assert len(row) == 4 and all(row), row
        [reference] = re.findall(r"`(tests/[\w/]+\.py)::(\w+)`", row[3]) or [None]
        assert reference is not None, f"row without a test: {row}"
        file, name = reference
        assert name in _tests_in(ROOT / file), f"{file}::{name} named in {DOC.name} does not exist"


def test_every_test_of_the_listed_files_is_in_the_table():
    text = DOC.read_text()
    listed = re.findall(r"`(tests/test_\w+\.py)`", text.split("Files whose every test must appear above:")[1])
    assert len(listed) >= 9
    for file in listed:
        for name in _tests_in(ROOT / file):
            assert f"`{file}::{name}`" in text, f"{file}::{name} is missing from {DOC.name}"
