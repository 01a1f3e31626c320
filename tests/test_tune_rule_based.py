"""The rule-based tuner: coordinate descent, and the entry point end to end on the tiny synthetic towns."""

from __future__ import annotations

import json
from pathlib import Path

from hydra_overrides import SMALL_TILE
from trailtr_pl.tune_rule_based import coordinate_descent, tune


def test_coordinate_descent_finds_the_best_of_a_separable_score() -> None:
    calls = []

    def score(settings: dict) -> float:
        calls.append(dict(settings))
        return -(settings["a"] - 3) ** 2 - (settings["b"] - 1) ** 2

    best, history = coordinate_descent(score, {"a": 0, "b": 0}, {"a": [1, 3, 5], "b": [0, 1, 2]}, rounds=3)
    assert best == {"a": 3, "b": 1}
    # Each configuration is scored once; the last round changes nothing, so the search stops there.
    assert len(calls) == len({tuple(sorted(c.items())) for c in calls}) == len(history)
    assert history[0]["key"] is None and max(h["round"] for h in history) == 2


def test_ties_keep_the_current_setting() -> None:
    best, _ = coordinate_descent(lambda s: 1.0, {"a": 2}, {"a": [1, 2, 3]}, rounds=2)
    assert best == {"a": 2}


def test_tuner_runs_end_to_end_and_picks_the_best_tried_setting(compose_cfg, tiny_town, capsys) -> None:
    # min_length_m=1000 drops every line (AP 0), so it must never be picked.
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", *SMALL_TILE, "tune.max_tiles_per_town=3",
                       "~tune.space", "+tune.space={sigma:[1.0,2.0],min_length_m:[3.0,1000.0]}"],
                      config_name="tune_rule_based")
    result = tune(cfg)

    out = Path(cfg.paths.output_dir)
    record = json.loads((out / "results.json").read_text())
    assert record["best"] == result["best"] and record["split"] == "train"
    assert result["tiles"] == 6  # three of each of the two towns
    scores = [h["score"] for h in result["history"]]
    best_score = result["best_metrics"]["AP"]
    assert best_score == max(scores) > 0.0
    assert result["best"]["min_length_m"] == 3.0
    assert any(h["settings"]["min_length_m"] == 1000.0 and h["score"] == 0.0 for h in result["history"])
    assert len({json.dumps(h["settings"], sort_keys=True) for h in result["history"]}) == len(scores)
    table = (out / "results.md").read_text()
    assert table.count("\n| ") == len(scores) + 1 and "**best**" in table
    assert "[tune] #1" in capsys.readouterr().out


def test_rule_based_model_carries_its_own_grid_sigma(compose_cfg) -> None:
    rule_based = compose_cfg(["model=rule_based", "sigma=4"], config_name="evaluate")
    assert rule_based.data.sigma == rule_based.model.grid_sigma
    follows = compose_cfg(["model=rule_based", "model.grid_sigma=null", "sigma=4"], config_name="evaluate")
    assert follows.data.sigma == 4
    learned = compose_cfg(["sigma=4"])
    assert "grid_sigma" not in learned.model and learned.data.sigma == 4
