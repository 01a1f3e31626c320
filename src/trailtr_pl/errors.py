"""The user-facing error types of the entry points (printed as one ``error:`` line, exit code 2).

They live in this leaf module, which imports nothing of the package, so that every module raising them
and ``trailtr_pl.cli`` (which turns them into messages) see the same classes, also when a module runs as
``python -m trailtr_pl.<module>`` (its ``__main__`` copy would otherwise define a second, unrelated class).
"""

from __future__ import annotations


class DatasetConfigError(ValueError):
    """A dataset preset that cannot be prepared as configured."""


class ConfigError(ValueError):
    """A setting outside its allowed values; the message names the key, the value and what is allowed."""


class OutputTargetError(ValueError):
    """An output location that must not be written: it holds unrelated data, or an input of the run."""
