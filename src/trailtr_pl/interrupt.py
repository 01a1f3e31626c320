"""Stopping on SIGTERM / SIGINT at a safe point, with a checkpoint to resume from.

``stop_on_signals()`` turns the first SIGTERM or SIGINT (Ctrl+C) into a request that the work polls
(``stop_requested``); a second one of the same signal acts as it normally would (SIGINT raises
KeyboardInterrupt, SIGTERM ends the process), so an impatient user can still stop at once.

``InterruptCheckpoint`` is the training side: at the end of the training step during which a stop was
requested it writes ``last.ckpt`` and raises ``RunInterrupted`` (exit code 128 + the signal number at
the command line, see ``trailtr_pl.cli``). It also writes ``last.ckpt`` every ``every_n_steps`` steps,
independent of validation, so even a hard kill (SIGKILL, power loss) loses at most that many steps.
Checkpoints are written to a sibling file first and renamed into place, so ``last.ckpt`` is always whole.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import lightning as L

from trailtr_pl.errors import RunInterrupted

_requested: list[int] = []  # signal numbers received inside ``stop_on_signals``, first one first


def stop_requested() -> int | None:
    """The signal number of a pending stop request, or None."""
    return _requested[0] if _requested else None


def signal_name(signum: int) -> str:
    return signal.Signals(signum).name


@contextmanager
def _handled_by(handler: Callable[[int, Any], None], signals: Sequence[int], *,
                reset: Callable[[], None] | None = None) -> Iterator[None]:
    """Inside: ``handler`` for each of ``signals``; the previous handlers are restored after. Only the
    main thread may set handlers: elsewhere this does nothing. ``reset`` is called (on the main thread)
    before the handlers are set and after they are restored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.getsignal(signum) for signum in signals}
    if reset is not None:
        reset()
    for signum in signals:
        signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old if old is not None else signal.SIG_DFL)
        if reset is not None:
            reset()


@contextmanager
def stop_on_signals(signals: Sequence[int] = (signal.SIGTERM, signal.SIGINT), *,
                    what: str = "run") -> Iterator[None]:
    """Inside: the first of ``signals`` is recorded (``stop_requested``) instead of acting; restored after."""

    def request(signum: int, frame: Any) -> None:
        if not _requested:
            os.write(2, f"\n[{what}] {signal_name(signum)} received: stopping at the next safe point "
                        f"(send it again to stop at once)\n".encode())
        _requested.append(signum)
        signal.signal(signum, signal.SIG_DFL if signum != signal.SIGINT else signal.default_int_handler)

    with _handled_by(request, signals, reset=_requested.clear):
        yield


@contextmanager
def raise_on_signals(signals: Sequence[int] = (signal.SIGTERM,)) -> Iterator[None]:
    """Inside: ``signals`` raise RunInterrupted where the program is, so ``finally`` blocks and context
    managers (temporary and staging folders) clean up as they do for Ctrl+C; restored after."""

    def interrupt(signum: int, frame: Any) -> None:
        signal.signal(signum, signal.SIG_DFL)  # a second one ends the process at once
        raise RunInterrupted(signum=signum, hint="its temporary folders were removed; run the command again")

    with _handled_by(interrupt, signals):
        yield


def save_checkpoint_atomically(trainer: L.Trainer, path: Path) -> Path:
    """``trainer.save_checkpoint`` to ``path`` via a sibling file renamed into place (every rank calls it)."""
    partial = path.with_name(f".{path.name}.part")
    trainer.save_checkpoint(partial)
    if trainer.is_global_zero:
        os.replace(partial, path)
    trainer.strategy.barrier("InterruptCheckpoint.save")
    return path


class InterruptCheckpoint(L.Callback):
    """``last.ckpt`` every ``every_n_steps`` training steps, and on a stop request (then RunInterrupted).

    Args:
        dirpath: the checkpoint folder (the one ModelCheckpoint writes ``last.ckpt`` to).
        every_n_steps: period of the unconditional ``last.ckpt``; 0 or None: only on a stop request.
    """

    def __init__(self, *, dirpath: str | Path, every_n_steps: int | None = 200) -> None:
        if every_n_steps is not None and int(every_n_steps) < 0:
            raise ValueError(f"every_n_steps must be >= 0 or null, got {every_n_steps}")
        self.dirpath = Path(dirpath)
        self.every_n_steps = int(every_n_steps or 0)
        self.saved_step: int | None = None

    @property
    def last_path(self) -> Path:
        return self.dirpath / "last.ckpt"

    def _save(self, trainer: L.Trainer) -> None:
        if trainer.fast_dev_run or self.saved_step == trainer.global_step:
            return
        save_checkpoint_atomically(trainer, self.last_path)
        self.saved_step = trainer.global_step

    def on_train_batch_end(self, trainer: L.Trainer, *args: Any, **kwargs: Any) -> None:
        # One decision for all ranks: they must save (a collective) and stop at the same step.
        stop = trainer.strategy.reduce_boolean_decision(stop_requested() is not None, all=False)
        if stop:
            self._save(trainer)
            raise RunInterrupted(signum=stop_requested() or signal.SIGTERM, step=trainer.global_step,
                                 checkpoint=self.last_path if not trainer.fast_dev_run else None)
        if self.every_n_steps and trainer.global_step % self.every_n_steps == 0:
            self._save(trainer)

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        """A stop that Lightning acted on first (its SIGTERM check in validation): checkpoint here."""
        if stop_requested() is not None and not isinstance(exception, RunInterrupted) and trainer.global_step > 0:
            self._save(trainer)
