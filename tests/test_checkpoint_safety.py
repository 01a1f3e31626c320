"""A crafted checkpoint is refused with a clear error and runs nothing (issue 13, item 14)."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from trailtr_pl.checkpoint import CheckpointError, load_checkpoint, load_net


class _Payload:
    """Unpickling this calls ``os.system`` (only an unsafe loader would)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def _crafted(tmp_path: Path) -> tuple[Path, Path]:
    marker = tmp_path / "code-ran"
    path = tmp_path / "evil.ckpt"
    torch.save({"trailtr_config": {"model": {"net": {}}}, "state_dict": {}, "payload": _Payload(marker)}, path)
    return path, marker


def test_crafted_checkpoint_is_refused_and_runs_nothing(tmp_path):
    path, marker = _crafted(tmp_path)
    with pytest.raises(CheckpointError, match="refusing to unpickle") as info:
        load_net(path)
    assert str(path) in str(info.value) and "system" in str(info.value)
    assert not marker.exists()


def test_plain_pickle_is_refused(tmp_path):
    marker = tmp_path / "code-ran"
    path = tmp_path / "evil.pkl"
    path.write_bytes(pickle.dumps({"a": _Payload(marker)}))
    with pytest.raises(CheckpointError, match="refusing to unpickle"):
        load_checkpoint(path)
    assert not marker.exists()


def test_evaluate_refuses_it_on_the_command_line(tmp_path):
    path, marker = _crafted(tmp_path)
    result = subprocess.run([sys.executable, "-m", "trailtr_pl.evaluate", f"ckpt={path}", "dataset=folder",
                             f"dataset.path={tmp_path}", f"hydra.run.dir={tmp_path / 'run'}", "logger=none"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert "error: checkpoint" in result.stderr and "Traceback" not in result.stderr
    assert not marker.exists()


def test_train_resume_refuses_it(compose_cfg, tmp_path):
    from trailtr_pl.train import train

    path, marker = _crafted(tmp_path)
    cfg = compose_cfg(["model=trailtr_small", "dataset=folder", f"dataset.path={tmp_path}", f"ckpt_path={path}",
                       "logger=none", "trainer.accelerator=cpu"])
    with pytest.raises(CheckpointError, match="refusing to unpickle"):
        train(cfg)
    assert not marker.exists()
