"""Settings are checked before any work: one error line naming key, value and what is allowed (issue 13, item 12)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hydra_overrides import SMALL_TILE
from trailtr_pl.errors import ConfigError
from trailtr_pl.evaluate import evaluate
from trailtr_pl.train import train


def _train_cfg(compose_cfg, tiny_town, *extra):
    return compose_cfg(["model=trailtr_small", "dataset=folder", f"dataset.path={tiny_town}", "logger=none",
                        "trainer.accelerator=cpu", "++trainer.fast_dev_run=true", *SMALL_TILE, *extra])


@pytest.mark.parametrize(("override", "message"), [
    ("sigma=-1", r"sigma=-1: expected a finite number >= 0.0"),
    ("bins=0", r"bins=0: expected an integer >= 1"),
    ("bins=abc", r"bins='abc': expected an integer >= 1"),
    ("speed_channel=maybe", r"speed_channel='maybe': expected true or false"),
    ("data.resolution_m=0", r"data.resolution_m=0: expected a finite number > 0.0"),
    ("data.normalise=log", r"data.normalise='log': expected one of none, log1p"),
    ("data.batch_size=0", r"data.batch_size=0: expected an integer >= 1"),
])
def test_train_refuses_bad_settings_before_building(compose_cfg, tiny_town, override, message, tmp_path):
    with pytest.raises(ConfigError, match=message):
        train(_train_cfg(compose_cfg, tiny_town, override))
    assert not (tmp_path / "run").exists()  # nothing was started: not even the run folder


@pytest.mark.parametrize(("overrides", "message"), [
    (["split=vall"], r"split='vall': expected one of val, test"),
    (["split=test", "dataset.splits.test=null"], r"split=test: dataset 'folder' has no test split \(it defines train, "
                                                 r"val\)"),
])
def test_evaluate_refuses_a_split_it_cannot_use(compose_cfg, tiny_town, overrides, message):
    cfg = compose_cfg(["model=rule_based", "dataset=folder", f"dataset.path={tiny_town}", *SMALL_TILE, *overrides],
                      config_name="evaluate")
    with pytest.raises(ConfigError, match=message):
        evaluate(cfg)


def test_bins_abc_is_one_line_on_the_command_line(tmp_path, tiny_town):
    """Before: a 73-line traceback from the in_channels resolver that never said ``bins``."""
    result = subprocess.run([sys.executable, "-m", "trailtr_pl.train", "bins=abc", "dataset=folder",
                             f"dataset.path={tiny_town}", f"hydra.run.dir={tmp_path / 'run'}", "logger=none"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    assert "error: bins='abc': expected an integer >= 1" in result.stderr


@pytest.mark.parametrize(("override", "message"), [("region=abc", "region=abc"), ("region=2/2", "region=2/2"),
                                                    ("stride_fraction=0", "stride_fraction=0"),
                                                    ("split=nope", "split='nope'"),
                                                    ("min_support_fraction=1.5",
                                                     "min_support_fraction=1.5: expected a share between 0 and 1")])
def test_predict_refuses_bad_settings(compose_cfg, tiny_town, tmp_path, override, message):
    from trailtr_pl import predict

    cfg = compose_cfg(["model=rule_based", "dataset=folder", f"dataset.path={tiny_town}", f"out={tmp_path / 'map'}",
                       override], config_name="predict")
    with pytest.raises(ConfigError, match=message):
        predict.run(cfg)
