"""Tune the rule-based baseline on the training towns: ``python -m trailtr_pl.tune_rule_based experiment=quickstart``.

The extractor is scored on the fixed, axis-aligned grid tiles of the dataset preset's TRAIN split (no
augmentation; the validation and test towns are never read), with the metric ``evaluate`` reports.
Coordinate descent over ``tune.space`` (``conf/tune_rule_based.yaml``): one setting at a time, every
listed value with the others at their best so far, ``tune.rounds`` passes, stopping early when a pass
changes nothing. ``sigma`` is the grid's smoothing (``model.grid_sigma``, which re-renders the tiles);
every other key is a ``RuleBasedExtractor`` argument (``model.net.<key>``). Tiles are rendered once per
sigma and reused by every setting of the extractor, and each configuration is scored once.

Writes ``results.json`` (start, best, every evaluation) and ``results.md`` (a table) into the run folder.
"""

from __future__ import annotations

import inspect
import itertools
import json
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from trailtr_pl.config import build_datamodule, grid_from_config, instantiate_with_grid
from trailtr_pl.data.collate import collate_tiles
from trailtr_pl.data.dataset import GridTileDataset
from trailtr_pl.dataset_cache import prepare_from_config
from trailtr_pl.evaluation import batch_predictions, centerline_metric, format_results, net_predictor
from trailtr_pl.model.rule_based import RuleBasedExtractor

GRID_SIGMA = "sigma"  # the one search key that is not an extractor argument
REPORTED = ("AP", "AP@0.5", "AP@1.0", "AP@1.5", "AP_directed")


def coordinate_descent(score: Callable[[dict[str, Any]], float], start: Mapping[str, Any],
                       space: Mapping[str, Sequence[Any]], *, rounds: int = 2,
                       on_result: Callable[[dict[str, Any]], None] | None = None) -> tuple[dict[str, Any], list[dict]]:
    """Maximise ``score(settings)`` one key of ``space`` at a time, starting from ``start``.

    A value replaces the current one only when it scores strictly higher, so ties keep the earlier
    setting. Every distinct configuration is scored once (results are remembered across rounds).

    Returns:
        (best settings, history): one ``{"round", "key", "settings", "score", "seconds"}`` per scored
        configuration, in order; ``key`` is None for the start.
    """
    best = dict(start)
    seen: dict[tuple, float] = {}
    history: list[dict[str, Any]] = []

    def evaluate(settings: dict[str, Any], round_: int, key: str | None) -> float:
        fingerprint = tuple(sorted(settings.items()))
        if fingerprint not in seen:
            began = time.perf_counter()
            seen[fingerprint] = float(score(settings))
            record = {"round": round_, "key": key, "settings": dict(settings), "score": seen[fingerprint],
                      "seconds": time.perf_counter() - began}
            history.append(record)
            if on_result is not None:
                on_result(record)
        return seen[fingerprint]

    best_score = evaluate(best, 0, None)
    for round_ in range(1, rounds + 1):
        changed = False
        for key, values in space.items():
            for value in values:
                candidate = {**best, key: value}
                value_score = evaluate(candidate, round_, key)
                if value_score > best_score:
                    best, best_score, changed = candidate, value_score, True
        if not changed:
            break
    return best, history


class TileBatches:
    """The chosen training tiles as collated batches, rendered once per grid sigma (the last ``keep`` kept)."""

    def __init__(self, dataset: GridTileDataset, indices: Sequence[int], *, batch_size: int, keep: int = 2) -> None:
        self.dataset, self.indices = dataset, list(indices)
        self.batch_size, self.keep = int(batch_size), int(keep)
        self._cache: OrderedDict[float, list[dict[str, Any]]] = OrderedDict()

    def __call__(self, sigma: float) -> list[dict[str, Any]]:
        sigma = float(sigma)
        if sigma not in self._cache:
            while len(self._cache) >= self.keep:
                self._cache.popitem(last=False)
            rendered = GridTileDataset(self.dataset.sources, grid=self.dataset.grid.replace(sigma=sigma),
                                       targets=self.dataset.targets, seed=self.dataset.seed)
            samples = [rendered[i] for i in self.indices]
            self._cache[sigma] = [collate_tiles(samples[i:i + self.batch_size])
                                  for i in range(0, len(samples), self.batch_size)]
        self._cache.move_to_end(sigma)
        return self._cache[sigma]


def spread_tiles(dataset: GridTileDataset, max_per_source: int | None) -> list[int]:
    """Indices of at most ``max_per_source`` tiles of each town, evenly spread over its tiling (all when None)."""
    per_source: dict[int, list[int]] = {}
    for index, (source, _) in enumerate(dataset.tiles):
        per_source.setdefault(source, []).append(index)
    chosen = []
    for indices in per_source.values():
        if max_per_source is None or len(indices) <= max_per_source:
            chosen += indices
        else:
            picks = np.unique(np.linspace(0, len(indices) - 1, int(max_per_source)).round().astype(int))
            chosen += [indices[k] for k in picks]
    return chosen


def _check_space(space: Mapping[str, Sequence[Any]]) -> None:
    arguments = set(inspect.signature(RuleBasedExtractor).parameters) - {"grid"}
    unknown = sorted(set(space) - arguments - {GRID_SIGMA})
    if unknown:
        raise ValueError(f"tune.space: {unknown} are neither '{GRID_SIGMA}' nor RuleBasedExtractor arguments "
                         f"({sorted(arguments)})")
    empty = [key for key, values in space.items() if not values]
    if empty:
        raise ValueError(f"tune.space: no values to try for {empty}")


def tune(cfg: DictConfig) -> dict[str, Any]:
    """Coordinate descent of the rule-based settings on the training tiles; returns the results record."""
    began = time.perf_counter()
    output_dir = Path(cfg.paths.output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    space = {str(k): list(v) for k, v in OmegaConf.to_container(cfg.tune.space, resolve=True).items()}
    _check_space(space)
    metric_name = str(cfg.tune.metric)

    grid = grid_from_config(cfg)
    # The fixed grid tiles of the training towns, in this process.
    datamodule = build_datamodule(cfg, grid, augment=False, num_workers=0, persistent_workers=False,
                                  pin_memory=False, prepare_fn=partial(prepare_from_config, cfg, only=["train"]))
    datamodule.prepare_data()
    datamodule.setup("fit")
    dataset = datamodule.datasets.get("train")
    if not isinstance(dataset, GridTileDataset) or not len(dataset):
        raise ValueError(f"dataset {cfg.dataset.name!r} has no training tiles to tune on")
    indices = spread_tiles(dataset, cfg.tune.max_tiles_per_town)
    towns = sorted({source.name for source in dataset.sources})
    print(f"[tune] {len(indices)} of {len(dataset)} grid tiles of the training towns {towns}")
    batches = TileBatches(dataset, indices, batch_size=int(cfg.tune.batch_size))

    device = torch.device("cpu")  # the extractor is numpy; the metric is cheap
    start = {GRID_SIGMA: grid.sigma, **{key: cfg.model.net[key] for key in space if key != GRID_SIGMA}}
    metrics: dict[tuple, dict[str, float]] = {}

    def score(settings: dict[str, Any]) -> float:
        net = instantiate_with_grid(cfg.model.net, grid.replace(sigma=settings[GRID_SIGMA]),
                                    **{k: v for k, v in settings.items() if k != GRID_SIGMA}).eval()
        metric, predict = centerline_metric(grid).to(device), net_predictor(net, grid, device)
        with torch.no_grad():
            for batch in batches(settings[GRID_SIGMA]):
                metric.update(*batch_predictions(predict, batch, device))
        values = {k: float(v) for k, v in metric.compute().items()}
        metrics[tuple(sorted(settings.items()))] = values
        return values[metric_name]

    evaluations = itertools.count(1)

    def log(record: dict[str, Any]) -> None:
        values = metrics[tuple(sorted(record["settings"].items()))]
        what = "start" if record["key"] is None else f"{record['key']}={record['settings'][record['key']]}"
        print(f"[tune] #{next(evaluations):<3d} round {record['round']} {what:<26} "
              f"AP {100 * values['AP']:5.2f}  directed {100 * values['AP_directed']:5.2f}  "
              f"({record['seconds']:.1f} s)", flush=True)

    best, history = coordinate_descent(score, start, space, rounds=int(cfg.tune.rounds), on_result=log)
    for record in history:
        record["metrics"] = metrics[tuple(sorted(record["settings"].items()))]
    best_metrics = metrics[tuple(sorted(best.items()))]
    wall = time.perf_counter() - began
    result = {"dataset": cfg.dataset.name, "split": "train", "towns": towns, "tiles": len(indices),
              "metric": metric_name, "space": space, "rounds": int(cfg.tune.rounds), "start": start,
              "start_metrics": history[0]["metrics"], "best": best, "best_metrics": best_metrics,
              "evaluations": len(history), "wall_seconds": round(wall, 1), "history": history,
              "grid": {k: grid.to_dict()[k] for k in ("bins", "speed_channel", "resolution_m", "tile_width_m",
                                                      "tile_height_m", "normalise")}}
    (output_dir / "results.json").write_text(json.dumps(result, indent=2, default=str))
    (output_dir / "results.md").write_text(results_markdown(result))
    print(format_results(best_metrics, title=f"best on {cfg.dataset.name}/train, {len(indices)} tiles"))
    print("[tune] best: " + " ".join(f"{'model.grid_sigma' if k == GRID_SIGMA else 'model.net.' + k}={v}"
                                     for k, v in best.items()))
    print(f"[tune] {len(history)} evaluations in {wall:.0f} s; results in {output_dir / 'results.json'} "
          f"and {output_dir / 'results.md'}")
    return result


def results_markdown(result: dict[str, Any]) -> str:
    keys = list(result["space"])
    lines = [f"# Rule-based tuning on {result['dataset']}/train ({', '.join(result['towns'])}), "
             f"{result['tiles']} tiles, by {result['metric']}", "",
             f"{result['evaluations']} evaluations, {result['wall_seconds']:.0f} s. Best: "
             + ", ".join(f"{k}={v}" for k, v in result["best"].items()), "",
             "| # | round | changed | " + " | ".join(keys) + " | " + " | ".join(REPORTED) + " | s |",
             "|" + "---|" * (4 + len(keys) + len(REPORTED))]
    for n, record in enumerate(result["history"], 1):
        best = " **best**" if record["settings"] == result["best"] else ""
        lines.append(f"| {n}{best} | {record['round']} | {record['key'] or 'start'} | "
                     + " | ".join(str(record["settings"][k]) for k in keys) + " | "
                     + " | ".join(f"{100 * record['metrics'][m]:.2f}" for m in REPORTED)
                     + f" | {record['seconds']:.1f} |")
    return "\n".join(lines) + "\n"


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("tune_rule_based", tune)


if __name__ == "__main__":
    _main()
