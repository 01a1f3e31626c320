"""Callbacks that interrupt a training run at a chosen step, for the interruption tests."""

from __future__ import annotations

import os
import signal
from typing import Any

import lightning as L


class SignalAtStep(L.Callback):
    """Send ``signum`` to this very process once ``global_step`` reaches ``step``."""

    def __init__(self, step: int, signum: int = int(signal.SIGTERM)) -> None:
        self.step, self.signum, self.sent = int(step), int(signum), False

    def on_train_batch_end(self, trainer: L.Trainer, *args: Any, **kwargs: Any) -> None:
        if trainer.global_step >= self.step and not self.sent:
            self.sent = True
            os.kill(os.getpid(), self.signum)


class CrashAtStep(L.Callback):
    """Raise (a stand-in for a hard kill: nothing gets to write a checkpoint) at ``global_step == step``."""

    def __init__(self, step: int) -> None:
        self.step = int(step)

    def on_train_batch_end(self, trainer: L.Trainer, *args: Any, **kwargs: Any) -> None:
        if trainer.global_step >= self.step:
            raise RuntimeError(f"crash at step {trainer.global_step}")
