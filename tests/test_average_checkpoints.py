"""Weight averaging of train checkpoints: the mean agrees with a per-element reference, the result loads
like any checkpoint, and mismatched inputs are refused with the file and key named."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from test_evaluate import checkpoint  # noqa: F401  (the tiny trained checkpoint fixture)
from trailtr_pl.average_checkpoints import average_checkpoints, average_state_dicts
from trailtr_pl.checkpoint import load_checkpoint, load_trained
from trailtr_pl.errors import CheckpointError


@pytest.fixture()
def trained(checkpoint) -> Path:  # noqa: F811  (test_evaluate's tiny trained checkpoint)
    return checkpoint


def _shifted_copy(path: Path, out: Path, shift: float) -> Path:
    """``path`` with every floating weight plus ``shift`` (and another step counter)."""
    saved = load_checkpoint(path)
    saved["state_dict"] = {k: (v + shift if v.is_floating_point() else v + 7)
                                for k, v in saved["state_dict"].items()}
    torch.save(saved, out)
    return out


def _reference_mean(states):
    """Element by element, in Python floats: the obviously correct mean."""
    out = {}
    for key, first in states[0].items():
        if not first.is_floating_point():
            out[key] = states[-1][key]
            continue
        flat = [s[key].flatten().tolist() for s in states]
        mean = [sum(values) / len(values) for values in zip(*flat, strict=True)]
        out[key] = torch.tensor(mean, dtype=first.dtype).reshape(first.shape)
    return out


def test_the_mean_agrees_with_the_reference():
    generator = torch.Generator().manual_seed(0)
    states = [{"w": torch.randn(3, 4, generator=generator), "h": torch.randn(5, generator=generator).half(),
               "count": torch.tensor(10 * i, dtype=torch.long)} for i in range(1, 4)]
    fast, slow = average_state_dicts(states), _reference_mean(states)
    assert fast.keys() == slow.keys()
    for key in fast:
        assert fast[key].dtype == states[0][key].dtype
        torch.testing.assert_close(fast[key], slow[key], rtol=1e-3 if key == "h" else 1e-6, atol=1e-6)
    assert int(fast["count"]) == 30  # integer state from the last input


@pytest.mark.parametrize(("change", "message"), [
    (lambda s: s.pop("b"), r"second: other state keys than first \(missing \['b'\]"),
    (lambda s: s.update(b=torch.zeros(3)), r"second: state_dict\['b'\] is torch.float32 \(3,\), first has"),
    (lambda s: s.update(b=torch.zeros(2, dtype=torch.float64)), r"second: state_dict\['b'\] is torch.float64"),
])
def test_mismatched_states_name_the_input_and_key(change, message):
    first = {"a": torch.ones(2), "b": torch.ones(2)}
    second = dict(first)
    change(second)
    with pytest.raises(CheckpointError, match=message):
        average_state_dicts([first, second], ["first", "second"])


def test_the_averaged_checkpoint_loads_and_runs_the_mean_network(trained, tmp_path):
    other = _shifted_copy(trained, tmp_path / "shifted.ckpt", 2.0)
    out = average_checkpoints([trained, other], tmp_path / "avg" / "mean.ckpt")
    saved = load_checkpoint(out)
    assert saved["trailtr_averaged_from"] == [str(trained), str(other)]
    assert "optimizer_states" not in saved and "lr_schedulers" not in saved
    assert saved["trailtr_config"] == load_checkpoint(trained)["trailtr_config"]
    base = load_checkpoint(trained)["state_dict"]
    for key, value in saved["state_dict"].items():
        if value.is_floating_point():
            torch.testing.assert_close(value, base[key] + 1.0)
        else:
            assert torch.equal(value, base[key] + 7)  # the last input's counter

    net, grid, _ = load_trained(out)
    reference, _, _ = load_trained(trained)
    with torch.no_grad():
        for parameter in reference.parameters():
            parameter.add_(1.0)
        for buffer in reference.buffers():
            if buffer.is_floating_point():
                buffer.add_(1.0)
        x = torch.rand(1, grid.channels, *grid.shape)
        torch.testing.assert_close(net(x)["pred_points"], reference(x)["pred_points"])


def test_checkpoints_of_another_network_are_refused(trained, tmp_path):
    saved = load_checkpoint(trained)
    saved["trailtr_config"]["model"]["net"]["num_layers"] = 2
    other = tmp_path / "two_layers.ckpt"
    torch.save(saved, other)
    with pytest.raises(CheckpointError, match=rf"{other}: model\.net\.num_layers=2, .* has 1"):
        average_checkpoints([trained, other], tmp_path / "mean.ckpt")
    assert not (tmp_path / "mean.ckpt").exists()


def test_one_input_or_writing_over_an_input_is_refused(trained, tmp_path):
    with pytest.raises(CheckpointError, match="at least two checkpoints, got 1"):
        average_checkpoints([trained], tmp_path / "mean.ckpt")
    other = _shifted_copy(trained, tmp_path / "shifted.ckpt", 1.0)
    with pytest.raises(CheckpointError, match="is one of the inputs"):
        average_checkpoints([trained, other], other)


def test_a_failed_write_keeps_the_previous_file(trained, tmp_path, monkeypatch):
    folder = tmp_path / "average"
    folder.mkdir()
    other = _shifted_copy(trained, folder / "shifted.ckpt", 1.0)
    out = folder / "mean.ckpt"
    out.write_bytes(b"previous")

    def failing_save(obj, path, *args, **kwargs):
        Path(path).write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", failing_save)
    with pytest.raises(OSError, match="disk full"):
        average_checkpoints([trained, other], out)
    assert out.read_bytes() == b"previous"
    assert sorted(p.name for p in folder.iterdir()) == ["mean.ckpt", "shifted.ckpt"]  # no staging file left


def test_the_command_line_names_a_missing_file(tmp_path):
    missing = tmp_path / "nope.ckpt"
    result = subprocess.run([sys.executable, "-m", "trailtr_pl.average_checkpoints", str(missing), str(missing),
                             "--out", str(tmp_path / "mean.ckpt")], capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert f"error: checkpoint {missing} does not exist" in result.stderr and "Traceback" not in result.stderr
