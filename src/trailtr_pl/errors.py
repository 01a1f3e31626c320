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


class CheckpointError(ValueError):
    """A checkpoint that cannot be turned back into a network."""


class RunInterrupted(Exception):
    """A run stopped early by a signal (SIGTERM, SIGINT); the command exits with 128 + the signal number."""

    def __init__(self, *, signum: int, step: int | None = None, checkpoint: object | None = None,
                 hint: str = "") -> None:
        import signal

        self.signum, self.step, self.checkpoint, self.hint = int(signum), step, checkpoint, hint
        self.exit_code = 128 + self.signum
        at = f" at step {step}" if step is not None else ""
        saved = ""
        if step is not None:
            saved = f"; checkpoint written to {checkpoint}" if checkpoint is not None else "; no checkpoint written"
        super().__init__(f"interrupted by {signal.Signals(self.signum).name}{at}{saved}{'; ' + hint if hint else ''}")
