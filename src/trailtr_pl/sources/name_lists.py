"""Lists of recording names (scenes, logs): shipped in ``sources/splits/`` or given as text files.

One name per line; ``#`` starts a comment; blank lines are skipped.
"""

from __future__ import annotations

from importlib import resources


def parse_names(text: str) -> list[str]:
    names = (line.split("#", 1)[0].strip() for line in text.splitlines())
    return [name for name in names if name]


def shipped_names(file_name: str) -> list[str]:
    """The names in ``sources/splits/<file_name>`` (package data)."""
    return parse_names(resources.files("trailtr_pl.sources").joinpath(f"splits/{file_name}").read_text())
