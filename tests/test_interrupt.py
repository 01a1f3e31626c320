"""A killed training run says so (non-zero exit) and leaves a last.ckpt to resume from (issue 13, items 4-5)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from hydra_overrides import SMALL_TILE
from trailtr_pl.errors import RunInterrupted
from trailtr_pl.train import train

TESTS = Path(__file__).resolve().parent


def _run(tiny_town: Path, *extra: str) -> list[str]:
    """A run whose first validation comes long after the steps these tests take."""
    return ["model=trailtr_small", "model.net.num_layers=1", "dataset=folder", f"dataset.path={tiny_town}",
            "trainer.accelerator=cpu", "logger=none", *SMALL_TILE, "data.tiles_per_epoch=400",
            "trainer.check_val_every_n_epoch=50", "trainer.max_epochs=100", *extra]


def _step(ckpt: Path) -> int:
    return int(torch.load(ckpt, map_location="cpu", weights_only=True)["global_step"])


def test_sigterm_writes_last_ckpt_and_resume_continues(compose_cfg, tiny_town):
    cfg = compose_cfg(_run(tiny_town, "callbacks.interrupt_checkpoint.every_n_steps=null",
                           "+callbacks.kill._target_=fixtures_interrupt.SignalAtStep", "+callbacks.kill.step=3"))
    with pytest.raises(RunInterrupted) as info:
        train(cfg)
    run_dir = Path(cfg.paths.output_dir)
    last = run_dir / "checkpoints" / "last.ckpt"
    assert info.value.exit_code == 128 + signal.SIGTERM and "ckpt_path=last" in str(info.value)
    assert info.value.checkpoint == last and 3 <= _step(last) <= 4  # the step of the signal (or the next)
    assert not (run_dir / "metrics.json").exists()  # no record that looks like a finished run
    stopped = _step(last)
    resumed = compose_cfg(_run(tiny_town, "ckpt_path=last", f"++trainer.max_steps={stopped + 2}"))
    train(resumed)
    assert json.loads((run_dir / "metrics.json").read_text())["global_step"] == stopped + 2


def test_ctrl_c_writes_last_ckpt(compose_cfg, tiny_town):
    cfg = compose_cfg(_run(tiny_town, "callbacks.interrupt_checkpoint.every_n_steps=null",
                           "+callbacks.kill._target_=fixtures_interrupt.SignalAtStep", "+callbacks.kill.step=2",
                           f"+callbacks.kill.signum={int(signal.SIGINT)}"))
    # What SIGINT was before the run: Python's default handler normally, SIG_IGN when pytest itself was
    # started in the background by a non-interactive shell.
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(RunInterrupted) as info:
        train(cfg)
    assert info.value.exit_code == 130 and _step(info.value.checkpoint) >= 2
    assert signal.getsignal(signal.SIGINT) is before  # handlers are given back


def test_periodic_last_ckpt_survives_a_hard_crash(compose_cfg, tiny_town):
    """No validation has run, the process dies without any handler: last.ckpt of step 4 is there."""
    cfg = compose_cfg(_run(tiny_town, "callbacks.interrupt_checkpoint.every_n_steps=2",
                           "+callbacks.crash._target_=fixtures_interrupt.CrashAtStep", "+callbacks.crash.step=5"))
    with pytest.raises(RuntimeError, match="crash at step 5"):
        train(cfg)
    assert _step(Path(cfg.paths.output_dir) / "checkpoints" / "last.ckpt") == 4


def test_killed_by_pid_exits_nonzero_and_says_how_to_resume(tiny_town, tmp_path):
    """The real thing: a separate ``python -m trailtr_pl.train`` killed with SIGTERM by its PID, mid-epoch."""
    run_dir = tmp_path / "run"
    command = [sys.executable, "-m", "trailtr_pl.train", f"hydra.run.dir={run_dir}",
               f"paths.cache_dir={tmp_path / 'cache'}", "callbacks.interrupt_checkpoint.every_n_steps=1",
               *_run(tiny_town)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": os.pathsep.join(
        [str(TESTS.parent / "src"), os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    last = run_dir / "checkpoints" / "last.ckpt"
    deadline = time.monotonic() + 240
    while not last.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert last.exists(), "no periodic last.ckpt appeared"
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=240)
    assert process.returncode == 143, stderr[-3000:]
    [line] = [text for text in stderr.splitlines() if text.startswith("error: interrupted by SIGTERM")]
    assert f"hydra.run.dir={run_dir}" in line and "ckpt_path=last" in line
    assert not (run_dir / "metrics.json").exists() and _step(last) >= 1
