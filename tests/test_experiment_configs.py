"""Every experiment composes with the learned model and with the rule-based baseline in its place.

`python -m trailtr_pl.evaluate model=rule_based experiment=quickstart` is the README's baseline command.
It once crashed: experiment=quickstart set `model.net.half_turn_ensemble`, a key only the learned network
has, and `model=rule_based` kept that key for RuleBasedExtractor.
"""

from __future__ import annotations

import pytest

from trailtr_pl.config import CONF_DIR, grid_from_config, instantiate_with_grid
from trailtr_pl.model.rule_based import RuleBasedExtractor
from trailtr_pl.model.trailtr import TrailTR

EXPERIMENTS = sorted(path.stem for path in (CONF_DIR / "experiment").glob("*.yaml"))


def test_the_experiments_are_found():
    assert {"quickstart", "table1_generalisation", "table5_augmentation"} <= set(EXPERIMENTS)


@pytest.mark.parametrize("experiment", EXPERIMENTS)
@pytest.mark.parametrize("app", ["train", "evaluate", "predict"])
def test_the_rule_based_baseline_replaces_the_experiments_model(compose_cfg, experiment, app):
    cfg = compose_cfg([f"experiment={experiment}", "model=rule_based"], config_name=app)
    net = instantiate_with_grid(cfg.model.net, grid_from_config(cfg))
    assert isinstance(net, RuleBasedExtractor)


@pytest.mark.parametrize("experiment", ["quickstart", "quickstart_long", "quickstart_dr"])
def test_the_quickstart_network_carries_its_inference_switches(compose_cfg, experiment):
    cfg = compose_cfg([f"experiment={experiment}"])
    net = instantiate_with_grid(cfg.model.net, grid_from_config(cfg))
    assert isinstance(net, TrailTR) and net.half_turn_ensemble
    assert net.decoder_points == 10 and net.grid.num_points == 20
    assert net.ridge_search_m == 1.25 and net.ridge_nearest_ratio == 0.3 and net.ridge_fill_gaps
    profile_cfg = compose_cfg(["profile=quick"])
    profile_net = instantiate_with_grid(profile_cfg.model.net, grid_from_config(profile_cfg))
    assert not profile_net.half_turn_ensemble and profile_net.decoder_points == profile_net.grid.num_points
    assert profile_net.ridge_search_m == 2.0 and profile_net.ridge_nearest_ratio is None
    assert not profile_net.ridge_fill_gaps


def test_the_quickstart_trains_on_the_small_and_the_wide_towns_and_validates_on_the_small_ones(compose_cfg):
    quick = compose_cfg(["experiment=quickstart"])
    small = compose_cfg(["experiment=quickstart", "dataset=sim_organic"])
    assert quick.dataset.name == "sim_organic_plus_wide" and small.dataset.name == "sim_organic"
    assert set(quick.dataset.splits.train.sources) == {"town", "wide"}
    assert quick.dataset.splits.train.sources.town == small.dataset.splits.train
    # Validation and test towns are sim_organic's, so organic_5 figures compare across training towns.
    assert quick.dataset.splits.val.towns == small.dataset.splits.val.towns
    assert quick.dataset.splits.test.towns == small.dataset.splits.test.towns
    assert quick.model == small.model and quick.trainer == small.trainer
