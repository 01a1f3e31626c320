"""Tile-level evaluation shared by ``evaluate``, ``tune_rule_based``, ``real_report`` and ``bench learning``:
the reported metric, the predictions of a batch in tile metres, the metric over a loader (``score_tiles``,
also per trail dataset), the printed table, and a whole evaluation of a composed ``evaluate`` config
(``evaluate_split``, then ``report_evaluation`` for its files)."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from trailtr_pl.errors import DatasetConfigError
from trailtr_pl.grid import GridSpec
from trailtr_pl.metrics import CenterlineAP
from trailtr_pl.metrics.bootstrap import TileDecisions
from trailtr_pl.model.postprocess import predictions_in_metres


def centerline_metric(grid: GridSpec) -> CenterlineAP:
    """The metric ``evaluate`` reports: plain, directed, masked and oracle-ranked AP (mask cells of the
    grid's resolution)."""
    return CenterlineAP(directed=True, use_mask=True, mask_resolution=grid.resolution_m, oracle=True)


# batch -> each tile's predicted lines and scores, in tile metres.
Predictor = Callable[[dict[str, Any]], list[dict[str, torch.Tensor]]]


def net_predictor(net: nn.Module, grid: GridSpec, device: torch.device) -> Predictor:
    """batch -> ``net``'s predictions in tile metres (the grid's tile size)."""
    return lambda batch: predictions_in_metres(net(batch["grid"].to(device)), grid)


def batch_predictions(predict: Predictor, batch: dict[str, Any], device: torch.device,
                      ) -> tuple[list[dict[str, torch.Tensor]], list[dict[str, torch.Tensor]]]:
    """(predictions, targets) of one batch of tiles, in tile metres, as ``CenterlineAP.update`` takes them."""
    preds = predict(batch)
    targets = [{"lines": lines.to(device), "mask": mask.to(device)}
               for lines, mask in zip(batch["gt_points"], batch["mask"], strict=True)]
    return preds, targets


def format_results(results: dict[str, float], title: str) -> str:
    rows = [("plain", ""), ("directed", "_directed"), ("masked", "_masked"), ("oracle", "_oracle")]
    header = f"{'AP (%)':<10}{'mean':>8}{'@0.5':>8}{'@1.0':>8}{'@1.5':>8}"
    lines = [title, header]
    for name, suffix in rows:
        if f"AP{suffix}" not in results:
            continue
        values = [results[f"AP{suffix}"]] + [results[f"AP{suffix}@{t}"] for t in ("0.5", "1.0", "1.5")]
        lines.append(f"{name:<10}" + "".join(f"{100 * v:>8.1f}" for v in values))
    gt_tiles = f" in {int(results['tiles_with_gt'])} of {int(results['tiles'])} tiles" if "tiles_with_gt" in results else ""
    lines.append(f"GT lines {int(results['num_gt'])}{gt_tiles}, predictions {int(results['num_pred'])}")
    return "\n".join(lines)


def tile_ap(pred: dict[str, torch.Tensor], target: dict[str, torch.Tensor]) -> float:
    """AP of a single tile, to rank tiles for the example drawings."""
    metric = CenterlineAP(directed=False)
    metric.update([pred], [target])
    return float(metric.compute()["AP"])


@dataclass
class TileScores:
    """What ``score_tiles`` measured: the metric of every tile together (``CenterlineAP`` keys plus
    ``tiles`` and ``tiles_with_gt``), the same per trail dataset (its meta.json name) when asked, and the
    (tile AP, tile) pairs for the example drawings when asked."""

    metrics: dict[str, float]
    by_dataset: dict[str, dict[str, float]] = field(default_factory=dict)
    ranked: list[tuple[float, dict[str, Any]]] = field(default_factory=list)
    # With ``coverage``: per GT line, the share of it inside the trail mask and the Chamfer distance to
    # the nearest prediction (``metrics.coverage``), both (G,) over every tile.
    gt_coverage: tuple[np.ndarray, np.ndarray] | None = None
    # The plain AP's decisions with their tiles, for a paired bootstrap (``metrics.bootstrap``).
    decisions: TileDecisions | None = None


def score_tiles(predict: Predictor, loader: Iterable[dict[str, Any]], grid: GridSpec, *, device: torch.device,
                max_tiles: int | None = None, keep_examples: bool = False, by_dataset: bool = False,
                coverage: bool = False, desc: str = "evaluate", progress: bool = True) -> TileScores:
    """The tile metric (``centerline_metric``) of ``predict`` (``net_predictor`` for a network,
    ``ceiling_predictor`` for the GT-derived ceilings) over the batches of ``loader``, stopping after
    ``max_tiles`` tiles (None: all); ``by_dataset`` adds one metric per trail dataset the tiles come from,
    ``coverage`` each GT line's trail coverage and nearest prediction (``TileScores.gt_coverage``);
    ``progress`` shows a progress bar named ``desc``."""
    from tqdm import tqdm

    from trailtr_pl.metrics.coverage import gt_coverage_and_nearest

    metric = centerline_metric(grid).to(device)
    per: dict[str, Any] = {}
    counts: dict[str, list[int]] = {}
    ranked: list[tuple[float, dict[str, Any]]] = []
    shares: list[np.ndarray] = []
    nearest: list[np.ndarray] = []
    seen = tiles_with_gt = 0
    with torch.no_grad():
        for batch in tqdm(loader, desc=desc, unit="batch", disable=not progress):
            preds, targets = batch_predictions(predict, batch, device)
            metric.update(preds, targets)
            if coverage:
                for pred, target in zip(preds, targets, strict=True):
                    share, distance = gt_coverage_and_nearest(pred["lines"], target["lines"], target["mask"],
                                                              grid.resolution_m)
                    shares.append(share)
                    nearest.append(distance)
            if keep_examples:
                for i, (pred, target) in enumerate(zip(preds, targets, strict=True)):
                    ranked.append((tile_ap(pred, target), {"grid": batch["grid"][i].numpy(),
                                                           "gt": batch["gt_points"][i].numpy(),
                                                           "pred": {k: v.cpu().numpy() for k, v in pred.items()},
                                                           "meta": batch["meta"][i]}))
            if by_dataset:
                for i, meta in enumerate(batch["meta"]):
                    name = str(meta["dataset"])
                    if name not in per:
                        per[name], counts[name] = centerline_metric(grid).to(device), [0, 0]
                    per[name].update([preds[i]], [targets[i]])
                    counts[name][0] += 1
                    counts[name][1] += int(len(batch["gt_points"][i]) > 0)
            seen += len(preds)
            tiles_with_gt += sum(int(len(lines) > 0) for lines in batch["gt_points"])
            if max_tiles is not None and seen >= max_tiles:
                break
    results = {k: float(v) for k, v in metric.compute().items()}
    results["tiles"], results["tiles_with_gt"] = seen, tiles_with_gt
    by = {}
    for name in sorted(per):
        by[name] = {k: float(v) for k, v in per[name].compute().items()}
        by[name]["tiles"], by[name]["tiles_with_gt"] = counts[name]
    # np.concatenate needs one array at least: a run without tiles has no GT lines.
    gt_coverage = (np.concatenate([np.zeros(0), *shares]), np.concatenate([np.zeros(0), *nearest])) if coverage else None
    return TileScores(metrics=results, by_dataset=by, ranked=ranked, gt_coverage=gt_coverage,
                      decisions=metric.tile_decisions())


def split_loader(cfg: Any, grid: GridSpec, split: str, prepare_fn: Callable[[], dict[str, list[Path]]], *,
                 name: str) -> Any:
    """Entry-point glue: the evaluation tiles (``cfg.data``'s data module on ``grid``) of the ``val`` or
    ``test`` folders that ``prepare_fn`` returns; ``name`` is the dataset's, for the error."""
    from trailtr_pl.config import build_datamodule

    datamodule = build_datamodule(cfg, grid, persistent_workers=False, prepare_fn=prepare_fn)
    datamodule.prepare_data()
    datamodule.setup("validate" if split == "val" else "test")
    loader = datamodule.val_dataloader() if split == "val" else datamodule.test_dataloader()
    if not loader:
        raise DatasetConfigError(f"dataset {name!r} has no {split!r} split")
    return loader


def ceiling_predictor(grid: GridSpec, ridge: Any | None, device: torch.device) -> Predictor:
    """batch -> each tile's GT lines cut to the trail mask (and with ``ridge``, a ``metrics.ceiling.RidgeSettings``,
    snapped onto the ridge), every line at score 1: what a trail-faithful model could score at best."""
    from trailtr_pl.metrics.ceiling import trail_ceiling_lines

    def predict(batch: dict[str, Any]) -> list[dict[str, torch.Tensor]]:
        preds = []
        for tile, lines, mask in zip(batch["grid"], batch["gt_points"], batch["mask"], strict=True):
            drawn = trail_ceiling_lines(tile.to(device), lines.to(device), mask.to(device),
                                        resolution_m=grid.resolution_m, tile_size_m=grid.tile_size_m,
                                        bins=grid.bins, num_points=grid.num_points, ridge=ridge)
            preds.append({"lines": drawn, "scores": drawn.new_ones(len(drawn))})
        return preds

    return predict


@dataclass
class SplitEvaluation:
    """What ``evaluate_split`` measured: the metric's results (plus ``tiles`` and ``tiles_with_gt``), the
    grid the model ran on, the ranked example tiles (empty unless ``example_tiles``) and the wall time."""

    results: dict[str, float]
    grid: GridSpec
    ranked: list[tuple[float, dict[str, Any]]]
    wall_seconds: float


def evaluate_split(cfg: Any) -> SplitEvaluation:
    """Check the settings, load the model (``ckpt``, whose grid wins over the config's, or the configured
    rule-based one), and score it on ``cfg.split`` of ``cfg.dataset``; refuses an AP over zero GT lines."""
    from trailtr_pl.checkpoint import load_model
    from trailtr_pl.dataset_cache import prepare_from_config
    from trailtr_pl.settings import check_grid, check_loader, check_split, integer

    start = time.perf_counter()
    check_grid(cfg)
    check_loader(cfg)
    check_split(cfg, allowed=("val", "test"))
    integer(cfg, "example_tiles", minimum=0)
    integer(cfg, "max_tiles", minimum=1, allow_none=True)
    output_dir = Path(cfg.paths.output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    # From ckpt (its grid wins over the current config's), or the configured rule-based model.
    net, grid, _ = load_model(cfg, app="evaluate", require_ckpt=True)
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    net.to(device)

    split = cfg.split
    loader = split_loader(cfg, grid, split, partial(prepare_from_config, cfg, only=[split]), name=cfg.dataset.name)
    scores = score_tiles(net_predictor(net, grid, device), loader, grid, device=device, max_tiles=cfg.max_tiles,
                         keep_examples=bool(cfg.example_tiles), desc=f"evaluate {cfg.dataset.name}/{split}")
    results, ranked = scores.metrics, scores.ranked
    check_ground_truth(results, where=f"{cfg.dataset.name}/{split}")
    return SplitEvaluation(results, grid, ranked, time.perf_counter() - start)


def report_evaluation(cfg: Any, evaluation: SplitEvaluation) -> None:
    """Print the results table, write ``metrics.json`` into ``cfg.paths.output_dir`` and, with
    ``example_tiles=N``, PNGs of the N best and N worst tiles."""
    from omegaconf import OmegaConf

    from trailtr_pl.checkpoint import inference_overrides

    results, grid, output_dir = evaluation.results, evaluation.grid, Path(cfg.paths.output_dir)
    print(format_results(results, title=f"{cfg.dataset.name}/{cfg.split}, {int(results['tiles'])} tiles"))
    record = {"metrics": results, "ckpt": cfg.get("ckpt"), "model": cfg.model.net["_target_"] if not cfg.get("ckpt")
              else "checkpoint", "dataset": cfg.dataset.name, "split": cfg.split, "grid": grid.to_dict(),
              "inference": inference_overrides(cfg),
              "wall_seconds": round(evaluation.wall_seconds, 1),
              "config": OmegaConf.to_container(cfg.dataset, resolve=True)}
    (output_dir / "metrics.json").write_text(json.dumps(record, indent=2, default=str))
    if evaluation.ranked:
        write_examples(evaluation.ranked, int(cfg.example_tiles), output_dir / "tiles", grid.tile_size_m)
    print(f"[evaluate] metrics written to {output_dir / 'metrics.json'}")


def check_ground_truth(results: dict[str, float], *, where: str) -> None:
    """Refuse an AP without any GT line (it is 0 whatever the model does); warn when most tiles have none."""
    tiles, with_gt = int(results["tiles"]), int(results["tiles_with_gt"])
    if results["num_gt"] == 0:
        raise DatasetConfigError(f"{where}: no ground-truth lane in any of its {tiles} tiles, so AP would be 0 "
                                 f"whatever the model predicts. Does the dataset have lanes.geojson, and do its "
                                 f"trails drive on those lanes (same frame, yaw-matched)? Lanes without trail "
                                 f"support are dropped (data.min_support_fraction)")
    if with_gt < tiles / 2:
        print(f"warning: {where}: only {with_gt} of {tiles} tiles have a ground-truth lane; the AP describes "
              f"those few (are the trails on their lanes?)", file=sys.stderr)


def write_examples(ranked: list[tuple[float, dict[str, Any]]], count: int, folder: Path,
                   tile_size: tuple[float, float]) -> None:
    import matplotlib.pyplot as plt

    from trailtr_pl.visualise import draw_predictions

    folder.mkdir(parents=True, exist_ok=True)
    order = sorted(range(len(ranked)), key=lambda i: ranked[i][0])
    chosen = {"worst": order[:count], "best": order[::-1][:count]}
    for label, indices in chosen.items():
        for rank, i in enumerate(indices):
            ap, tile = ranked[i]
            figure = draw_predictions(grid=tile["grid"], gt_lines=tile["gt"], pred_lines=tile["pred"]["lines"],
                                      pred_scores=tile["pred"]["scores"], tile_size_m=tile_size,
                                      title=f"{label} {rank + 1}: tile {tile['meta'].get('tile_index')} "
                                            f"of {tile['meta'].get('dataset')}, AP {100 * ap:.1f}")
            figure.savefig(folder / f"{label}_{rank + 1:02d}.png")
            plt.close(figure)
    print(f"[evaluate] {2 * count} example tiles written to {folder}")
