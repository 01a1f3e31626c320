"""A checkpoint and the tuned rule-based baseline on real recordings, side by side.

    python -m trailtr_pl.real_report ckpt=PATH                        # the shared AV2 and CommonRoad samples
    python -m trailtr_pl.real_report ckpt=PATH datasets=[av2,commonroad,/data/converted/nuscenes_val]
    python -m trailtr_pl.real_report ckpt=PATH +inference.ridge_search_m=2.0 paths.data_root=/data/raw
    python -m trailtr_pl.real_report datasets=[commonroad]           # no ckpt: the baseline alone

For every dataset (a real preset of ``conf/dataset``, converted through the ``prepare`` cache, or a trail
dataset folder) and every model it measures what the other entry points measure, with their code:

- tile AP (``evaluation.score_tiles``: AP, AP@0.5/1.0/1.5, directed and masked AP) over the evaluation
  tiles of ``split``, for the whole dataset and for each recording (trail dataset folder) in it;
- one whole-area map per recording (``mapping.build.build_maps``, the ``map`` settings) and its geometric and
  topological precision/recall/F1 against the recording's HD map (``mapping.map_score.score_map``, the
  ``metric`` settings). The dataset's map scores pool its recordings as one map: precision weighted by
  predicted length, recall by driven GT length, topology by link counts (``pool_map_scores``).

- with ``reference_ckpt``, a second checkpoint scored the same way (the same ``inference`` overrides, the
  same grid), for comparing two recipes or seeds on the same tiles;
- with ``bootstrap.draws`` > 0, a paired bootstrap of checkpoint minus baseline (and minus the reference)
  (``metrics.bootstrap``): the tiles redrawn for AP, square blocks of every recording's map for map F1,
  both models scored on each draw; an interval for each difference and how often the checkpoint is ahead.
- with ``map.other_score_thresholds``, every map stitched again at each of those thresholds from its
  stored tile predictions (no tile inferred twice) and a table of pooled map F1 by threshold: how far a
  map figure moves with the one setting that trades its precision for recall.
- with ``ceilings``, two reference rows (``metrics.ceiling``): the GT lines cut to the trail mask, and also
  snapped onto the trail ridge as the checkpoint snaps, each at score 1; what a model that draws exactly
  what the trails show would score on the same tiles.

The grid is the checkpoint's; the baseline runs on it with its own smoothing (``baseline.grid_sigma``),
so both models see the same tiles and the same GT lines. Writes ``real_report.md`` and
``real_report.json`` into the run folder, the maps under ``maps/<dataset>/<model>/<recording>``.

Everything below ``real_report`` (the entry point) takes plain values; only it reads the config.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from operator import itemgetter
from pathlib import Path
from typing import Any

from trailtr_pl.errors import ConfigError
from trailtr_pl.sweep_summary import METRIC_COLUMNS

CHECKPOINT, BASELINE, REFERENCE = "checkpoint", "rule-based", "reference checkpoint"
# The two ceilings of ``metrics.ceiling``: the GT lines as far as the trails reach, and also on the ridge.
CEILING_REACH, CEILING_RIDGE = "ceiling: GT cut to the trails", "ceiling: GT cut to the trails, on the ridge"
# Tile metrics shown in the tables (CenterlineAP keys), with their column names: those of the sweep tables.
TILE_COLUMNS = METRIC_COLUMNS


@dataclass(frozen=True)
class DatasetEntry:
    """One entry of ``datasets``: its name, its split specs as ``prepare_dataset`` takes them, and what it is."""

    name: str
    splits: dict[str, Any]
    source: str


def dataset_presets(conf_dir: Path) -> list[str]:
    """The presets of ``conf_dir/dataset`` that ``resolve_dataset`` can read (no defaults list)."""
    from omegaconf import OmegaConf

    return sorted(p.stem for p in (conf_dir / "dataset").glob("*.yaml") if "defaults" not in OmegaConf.load(p))


def resolve_dataset(entry: str, *, data_root: str, conf_dir: Path, key: str = "datasets") -> DatasetEntry:
    """A ``datasets`` entry: the name of a preset in ``conf_dir/dataset`` (its ``${paths.data_root}``
    resolved to ``data_root``), or a trail dataset folder (or a folder of them), used as is for every split."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    text = str(entry)
    preset = conf_dir / "dataset" / f"{text}.yaml"
    if "/" not in text and "\\" not in text and preset.is_file():
        node = OmegaConf.load(preset)
        if "defaults" in node:
            raise ConfigError(f"{key}: preset {text!r} ({preset}) composes other configs (a defaults list), which "
                              f"real_report does not read; prepare it (python -m trailtr_pl.prepare dataset={text}) "
                              f"and give the cache folder instead")
        try:
            resolved = OmegaConf.to_container(OmegaConf.create({"paths": {"data_root": str(data_root)},
                                                               "dataset": node}), resolve=True)["dataset"]
        except OmegaConfBaseException as error:
            raise ConfigError(f"{key}: preset {text!r} ({preset}) cannot be resolved here: "
                              f"{str(error).splitlines()[0]} (real_report reads presets that need only "
                              f"paths.data_root, as the real ones do; prepare any other, python -m "
                              f"trailtr_pl.prepare dataset={text}, and give its cache folder)") from None
        return DatasetEntry(name=str(resolved.get("name", text)), splits=dict(resolved.get("splits") or {}),
                            source=f"preset {text} ({os.path.normpath(Path(data_root) / text)})")
    folder = Path(text).expanduser()
    if not folder.is_dir():
        what = "is a file, not a folder" if folder.exists() else "does not exist"
        raise ConfigError(f"{key}: {text!r} is neither a dataset preset ({', '.join(dataset_presets(conf_dir))}) "
                          f"nor a trail dataset folder: {folder.resolve()} {what}")
    path = str(folder.resolve())
    return DatasetEntry(name=folder.resolve().name, splits={s: {"path": path} for s in ("train", "val", "test")},
                        source=f"folder {path}")


def pool_map_scores(scores: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """The map scores of several recordings as those of one map of all of them: precision weighted by
    predicted length, recall by (driven) GT length, the precision without the length beyond the GT map by
    the predicted length that remains, topology precision / recall by predicted / GT links (recordings
    without links leave them out), F1s of the pooled values, lengths and counts summed."""
    from trailtr_pl.mapping.map_metric import f1_score

    def weighted(value: str, weight: Callable[[Mapping[str, float]], float], empty: float) -> float:
        pairs = [(s[value], weight(s)) for s in scores if weight(s) > 0 and math.isfinite(s[value])]
        total = sum(w for _, w in pairs)
        return sum(v * w for v, w in pairs) / total if total > 0 else empty

    pooled = {key: float(sum(s[key] for s in scores))
              for key in ("pred_km", "gt_km", "pred_lanes", "gt_lanes", "pred_links", "gt_links", "pred_km_unmapped")}
    # As map_metrics: no length gives a share of 0, no links NaN.
    pooled["precision"] = weighted("precision", itemgetter("pred_km"), 0.0)
    pooled["recall"] = weighted("recall", itemgetter("gt_km"), 0.0)
    pooled["precision_mapped"] = weighted("precision_mapped", lambda s: s["pred_km"] - s["pred_km_unmapped"], 0.0)
    pooled["topo_precision"] = weighted("topo_precision", itemgetter("pred_links"), float("nan"))
    pooled["topo_recall"] = weighted("topo_recall", itemgetter("gt_links"), float("nan"))
    pooled["f1"] = f1_score(pooled["precision"], pooled["recall"])
    pooled["topo_f1"] = f1_score(pooled["topo_precision"], pooled["topo_recall"])
    return pooled


def score_row(dataset: str, model: str, tiles: Mapping[str, float], map_scores: Mapping[str, float] | None,
              **extra: Any) -> dict[str, Any]:
    """One table row: the tile metrics and the map scores (None: no map score) of one model on one dataset
    or recording."""
    row: dict[str, Any] = {"dataset": dataset, "model": model, **extra, "tiles": int(tiles["tiles"]),
                           "tiles_with_gt": int(tiles["tiles_with_gt"]), "num_gt": int(tiles["num_gt"])}
    row.update({key: _finite(tiles[key]) for key in tiles if key.startswith("AP")})
    for key in ("precision", "recall", "f1", "topo_precision", "topo_recall", "topo_f1", "pred_km", "gt_km",
                "pred_km_unmapped", "precision_mapped"):
        row[f"map_{key}"] = None if map_scores is None else _finite(map_scores[key])
    return row


def _finite(value: float) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def _ap(row: Mapping[str, Any], key: str) -> str:
    return "–" if row["num_gt"] == 0 or row[key] is None else f"{100 * row[key]:.1f}"


def _f1(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def summary_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown: one row per dataset and model, tile AP (%) and map scores."""
    header = ["dataset", "model", "tiles (GT lines)", *(name for _, name in TILE_COLUMNS), "map P", "map R",
              "map F1", "topology F1", "map km (driven GT km)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        km = "–" if row["map_pred_km"] is None else f"{row['map_pred_km']:.2f} ({row['map_gt_km']:.2f})"
        cells = [row["dataset"], row["model"], f"{row['tiles']} ({row['num_gt']})",
                 *(_ap(row, key) for key, _ in TILE_COLUMNS), _f1(row["map_precision"]), _f1(row["map_recall"]),
                 _f1(row["map_f1"]), _f1(row["map_topo_f1"]), km]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def recording_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown: one row per recording and model (AP '–' where a recording has no GT line in its tiles)."""
    header = ["dataset", "recording", "model", "tiles (GT lines)", "AP", "directed AP", "map F1", "topology F1"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [row["dataset"], row["recording"], row["model"], f"{row['tiles']} ({row['num_gt']})",
                 _ap(row, "AP"), _ap(row, "AP_directed"), _f1(row["map_f1"]), _f1(row["map_topo_f1"])]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def coverage_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown: one row per dataset and model, one column per coverage bucket (``n: recall@0.5 / @1.5``)."""
    rows = [row for row in rows if row.get("coverage")]
    if not rows:
        return ""
    buckets = rows[0]["coverage"]
    names = [f"{100 * b['low']:.0f}–{100 * b['high']:.0f} %" for b in buckets]
    lines = ["| dataset | model | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]

    def cell(bucket: Mapping[str, float]) -> str:
        if not bucket["gt_lines"]:
            return "0"
        return f"{bucket['gt_lines']}: {bucket['recall@0.5']:.2f} / {bucket['recall@1.5']:.2f}"

    for row in rows:
        lines.append(f"| {row['dataset']} | {row['model']} | " + " | ".join(cell(b) for b in row["coverage"]) + " |")
    return "\n".join(lines)


def differences(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Per dataset: checkpoint minus baseline, and minus the reference checkpoint, in AP (points) and map F1."""
    by = {(row["dataset"], row["model"]): row for row in rows}
    lines = []
    for dataset in dict.fromkeys(row["dataset"] for row in rows):
        for other in (BASELINE, REFERENCE):
            learned, rule = by.get((dataset, CHECKPOINT)), by.get((dataset, other))
            if learned is None or rule is None or learned["AP"] is None or rule["AP"] is None:
                continue
            f1 = ("map F1 –" if learned["map_f1"] is None or rule["map_f1"] is None
                  else f"map F1 {learned['map_f1'] - rule['map_f1']:+.3f}")
            lines.append(f"- {dataset}: checkpoint minus {other}: AP {100 * (learned['AP'] - rule['AP']):+.1f} "
                         f"points, {f1}")
    for dataset in dict.fromkeys(row["dataset"] for row in rows):
        ceiling = by.get((dataset, CEILING_RIDGE))
        if ceiling is None or not ceiling["AP"]:
            continue
        shares = [f"{label} {100 * row['AP'] / ceiling['AP']:.0f} %" for label in (CHECKPOINT, BASELINE)
                  if (row := by.get((dataset, label))) is not None and row["AP"] is not None]
        if shares:
            lines.append(f"- {dataset}: AP as a share of the on-ridge ceiling ({100 * ceiling['AP']:.1f}): "
                         + ", ".join(shares))
    return lines


def bootstrap_lines(bootstrap: Mapping[str, Any] | None) -> list[str]:
    """Per dataset: the paired bootstrap's intervals of checkpoint minus baseline (``real_report``'s record)."""
    if not bootstrap:
        return []
    lines = []
    for row in bootstrap["rows"]:
        ap = row["ap"]
        margin = (f" and by more than {100 * ap['margin']:g} points in {100 * ap['share_above_margin']:.0f} %"
                  if ap.get("share_above_margin") is not None else "")
        text = (f"- {row['dataset']}: checkpoint minus {row.get('against', BASELINE)}, {ap['draws']:,} paired redraws, "
                f"{100 * ap['level']:g} % interval: AP {100 * ap['difference']:+.1f} points "
                f"({100 * ap['low']:+.1f} to {100 * ap['high']:+.1f}) over its {ap['units']} tiles, ahead in "
                f"{100 * ap['share_ahead']:.0f} % of the draws{margin}")
        if (f1 := row.get("map_f1")) is not None:
            text += (f"; map F1 {f1['difference']:+.3f} ({f1['low']:+.3f} to {f1['high']:+.3f}) over "
                     f"{f1['units']} blocks of {bootstrap['block_m']:g} m, ahead in {100 * f1['share_ahead']:.0f} %")
        lines.append(text)
    return lines


def unmapped_lines(rows: Sequence[Mapping[str, Any]], unmapped_m: float) -> list[str]:
    """Per dataset: each model's map length beyond the GT map and its precision without that length."""
    lines = []
    for dataset in dict.fromkeys(row["dataset"] for row in rows):
        parts = [f"{row['model']} {row['map_pred_km_unmapped']:.2f} of {row['map_pred_km']:.2f} km "
                 f"(precision without it {_f1(row['map_precision_mapped'])})"
                 for row in rows if row["dataset"] == dataset and row.get("map_pred_km_unmapped") is not None]
        if parts:
            lines.append(f"- {dataset}: map beyond the GT map (over {unmapped_m:g} m from every GT lane): "
                         + ", ".join(parts))
    return lines


def threshold_row(dataset: str, model: str, threshold: float, pooled: Mapping[str, float] | None) -> dict[str, Any]:
    """The pooled map scores of one model on one dataset at one score threshold (None: no map score)."""
    row: dict[str, Any] = {"dataset": dataset, "model": model, "score_threshold": threshold}
    for key in ("precision", "recall", "f1", "topo_f1", "pred_km"):
        row[f"map_{key}"] = None if pooled is None else _finite(pooled[key])
    return row


def threshold_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown: one row per dataset and model, one column per score threshold, "F1 (P / R)" in each cell."""
    thresholds = sorted({row["score_threshold"] for row in rows})
    cells: dict[tuple[str, str], dict[float, str]] = {}
    for row in rows:
        cell = ("–" if row["map_f1"] is None
                else f"{row['map_f1']:.3f} ({row['map_precision']:.3f} / {row['map_recall']:.3f})")
        cells.setdefault((row["dataset"], row["model"]), {})[row["score_threshold"]] = cell
    lines = ["| dataset | model | " + " | ".join(f"threshold {t:g}" for t in thresholds) + " |",
             "|---|---|" + "---|" * len(thresholds)]
    for (dataset, model), by_threshold in cells.items():
        lines.append(f"| {dataset} | {model} | " + " | ".join(by_threshold.get(t, "–") for t in thresholds) + " |")
    return "\n".join(lines)


def restitched_map_scores(mapper: Any, folders: Sequence[Path], maps_root: Path, *, thresholds: Sequence[float],
                          metric: Any, trail_chunk_rows: int, supported_only: bool,
                          min_support_fraction: float) -> dict[float, dict[str, float] | None]:
    """Pooled map scores of the recordings ``folders`` at each of the other score ``thresholds``: each map
    under ``maps_root`` is stitched again from its stored tile predictions into a sibling folder
    ``<maps_root>_threshold_<threshold>`` (``pipeline.build_map`` with the map as the previous one: the
    stitch settings differ, the model and tiling do not, so no tile is inferred), every recording's
    trails bucketed once for all thresholds. None for a threshold: no map scored."""
    from trailtr_pl.errors import DatasetConfigError
    from trailtr_pl.mapping.build import build_map_variants, output_plan
    from trailtr_pl.mapping.map_score import score_map

    variants = []
    for threshold in thresholds:
        stitch = replace(mapper.settings.stitch, score_threshold=threshold)
        restitcher = replace(mapper, settings=replace(mapper.settings, stitch=stitch))
        out = maps_root.with_name(f"{maps_root.name}_threshold_{threshold:g}")
        variants.append((restitcher, output_plan(list(folders), out=out, update=maps_root, subfolders=True)))
    build_map_variants(variants, trail_chunk_rows=trail_chunk_rows)
    pooled: dict[float, dict[str, float] | None] = {}
    for threshold, (_, plan) in zip(thresholds, variants, strict=True):
        scores = []
        for folder, target, _ in plan:
            try:
                scores.append(score_map(target, folder, settings=metric, supported_only=supported_only,
                                        min_support_fraction=min_support_fraction))
            except DatasetConfigError:  # no (driven) GT lanes: the default map's warning already said so
                continue
        pooled[threshold] = pool_map_scores(scores) if scores else None
    return pooled


def report_markdown(record: Mapping[str, Any]) -> str:
    """The whole report: summary table, differences, per-recording table and what was run."""
    parts = [f"# Real-data report ({record['split']} split)", "", summary_table(record["rows"])]
    if diff := differences(record["rows"]):
        parts += ["", *diff]
    if intervals := bootstrap_lines(record.get("bootstrap")):
        parts += ["", *intervals]
    if unmapped := unmapped_lines(record["rows"], float(record["metric"]["unmapped_m"])):
        parts += ["", *unmapped]
    if record.get("thresholds"):
        parts += ["", "Map F1 (precision / recall) at other score thresholds, each map stitched again from the same "
                      "stored tile predictions (`map.other_score_thresholds`); the default's column is the table's:",
                  "", threshold_table(record["thresholds"])]
    if coverage := coverage_table(record["rows"]):
        parts += ["", "Recall by trail coverage: GT lines by the share of their length inside the trail mask, and the "
                      "share of them with a predicted line (any score) within 0.5 m / 1.5 m Chamfer distance:", "",
                  coverage]
    parts += ["", "Per recording:", "", recording_table(record["recordings"])]
    if record["map_errors"]:
        parts += ["", "Recordings without a map score:", *(f"- {e}" for e in record["map_errors"])]
    inference = json.dumps(record["inference"]) if record["inference"] else "as trained"
    model = (f"Checkpoint {record['ckpt']} (inference {inference}), on its grid" if record["ckpt"]
             else "No checkpoint: the rule-based baseline alone, on the config's grid")
    if record.get("reference_ckpt"):
        model += f"; reference checkpoint {record['reference_ckpt']} (the same inference and grid)"
    grid = record["grid"]
    baseline = (f"; the rule-based baseline with its smoothing sigma {record['baseline_grid_sigma']} cells"
                if record["baseline_grid_sigma"] is not None else "")
    support = record["map"].get("min_support_fraction")
    support = f", trail support at least {support} of each lane piece" if support is not None else ""
    parts += ["", f"Tile AP in %, over the evaluation tiles of each dataset; map scores of one map per recording "
                  f"(score threshold {record['map']['score_threshold']}{support}), pooled per dataset. {model}: tiles "
                  f"{grid['tile_width_m']:g} m x {grid['tile_height_m']:g} m at {grid['resolution_m']:g} m, "
                  f"{grid['bins']} bins{' + speed' if grid['speed_channel'] else ''}{baseline}."]
    if ceiling := record.get("ceiling"):
        ridge = ceiling["ridge"]
        nearest = (f"the nearest peak of at least {ridge['nearest_ratio']:g} x the highest"
                   if ridge["nearest_ratio"] is not None else "the highest peak")
        parts += ["", f"Ceiling rows: each GT line cut to its longest stretch inside the trail mask, every line at "
                      f"score 1; \"on the ridge\" also moves it onto the direction-matched trail density "
                      f"(+-{ridge['search_m']:g} m, {nearest}{', gaps filled' if ridge['fill_gaps'] else ''}), "
                      f"as the checkpoint snaps its lines. What a model that draws exactly what the trails show "
                      f"would score; a model that draws lanes past their trails can score more."]
    return "\n".join(parts) + "\n"


def write_report(folder: Path, record: Mapping[str, Any], text: str) -> tuple[Path, Path]:
    """``real_report.md`` and ``real_report.json`` in ``folder`` (each written whole, then renamed)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = folder / "real_report.md", folder / "real_report.json"
    for path, content in zip(paths, (text, json.dumps(record, indent=2, allow_nan=False) + "\n"), strict=True):
        staging = path.with_name(f".{path.name}.tmp")
        staging.write_text(content)
        staging.replace(path)
    return paths


def _check_settings(cfg: Any) -> tuple[str, list[str]]:
    """The checks that need no data: split, datasets, models, map and metric settings."""
    from omegaconf import OmegaConf

    from trailtr_pl.settings import boolean, check_grid, check_loader, choice, fraction, integer, number

    check_grid(cfg)
    check_loader(cfg)
    split = choice(cfg, "split", ("val", "test"))
    choice(cfg, "device", ("auto", "cpu", "cuda"))
    boolean(cfg, "progress")
    boolean(cfg, "ceilings")
    datasets = OmegaConf.to_container(cfg.datasets, resolve=True) if OmegaConf.is_config(cfg.datasets) else None
    if not isinstance(datasets, list) or not datasets or not all(isinstance(d, str) and d for d in datasets):
        raise ConfigError(f"datasets={cfg.datasets!r}: expected a non-empty list of dataset presets or folders, "
                          f"e.g. datasets=[av2,commonroad]")
    if cfg.get("reference_ckpt") and not cfg.get("ckpt"):
        raise ConfigError(f"reference_ckpt={cfg.reference_ckpt}: it is compared with ckpt, which is missing; "
                          f"pass ckpt=PATH")
    if not cfg.get("ckpt") and not boolean(cfg, "baseline_enabled"):
        raise ConfigError("ckpt: missing and baseline_enabled=false: nothing to evaluate; pass ckpt=PATH")
    if boolean(cfg, "baseline_enabled") and cfg.baseline.get("criterion") is not None:
        raise ConfigError(f"baseline: {cfg.baseline.net.get('_target_')} is a learned model (it has a criterion); "
                          f"the baseline must be a rule-based config, model@baseline=rule_based")
    number(cfg, "baseline.grid_sigma", minimum=0.0, allow_none=True)
    number(cfg, "map.stride_fraction", minimum=0.0, strict=True)
    number(cfg, "map.score_threshold", minimum=0.0)
    others = cfg.map.get("other_score_thresholds")
    others = OmegaConf.to_container(others, resolve=True) if OmegaConf.is_config(others) else others
    if others is not None and (not isinstance(others, list) or not all(
            isinstance(t, (int, float)) and not isinstance(t, bool) and t >= 0 for t in others)):
        raise ConfigError(f"map.other_score_thresholds={others!r}: expected a list of numbers >= 0, e.g. "
                          f"'map.other_score_thresholds=[0.15,0.2]' (or [] for none)")
    fraction(cfg, "map.min_support_fraction", allow_none=True)
    number(cfg, "map.block_m", minimum=0.0, strict=True)
    integer(cfg, "map.batch_size", minimum=1)
    integer(cfg, "map.trail_chunk_rows", minimum=1)
    for key in ("tol_m", "max_angle_deg", "end_window_m", "slack_m", "min_support_fraction"):
        number(cfg, f"metric.{key}", minimum=0.0)
    if number(cfg, "metric.unmapped_m", minimum=0.0) < float(cfg.metric.tol_m):
        raise ConfigError(f"metric.unmapped_m={cfg.metric.unmapped_m}: below metric.tol_m={cfg.metric.tol_m}; a "
                          f"matched line would count as beyond the GT map")
    boolean(cfg, "metric.supported_only")
    integer(cfg, "bootstrap.draws", minimum=0)
    integer(cfg, "bootstrap.seed", minimum=0)
    level = number(cfg, "bootstrap.level", minimum=0.0, strict=True)
    if level >= 1:
        raise ConfigError(f"bootstrap.level={level}: the interval's level must lie below 1 (e.g. 0.95)")
    number(cfg, "bootstrap.block_m", minimum=0.0, strict=True)
    number(cfg, "bootstrap.ap_margin", allow_none=True)
    return split, datasets


@dataclass(frozen=True)
class ReportModel:
    label: str
    net: Any
    grid: Any
    model_id: str


def _models(cfg: Any) -> list[ReportModel]:
    """The checkpoint (with the ``inference`` overrides), the reference checkpoint when given (the same
    overrides, its grid the checkpoint's), and the baseline on the checkpoint's grid (or the config's)."""
    from omegaconf import OmegaConf

    from trailtr_pl.checkpoint import inference_overrides, load_trained
    from trailtr_pl.config import grid_from_config, instantiate_with_grid

    models = []
    if cfg.get("ckpt"):
        net, grid, model_id = load_trained(cfg.ckpt, inference_overrides(cfg))
        models.append(ReportModel(CHECKPOINT, net, grid, model_id))
    if cfg.get("reference_ckpt"):
        net, grid, model_id = load_trained(cfg.reference_ckpt, inference_overrides(cfg))
        if grid != models[0].grid:
            raise ConfigError(f"reference_ckpt={cfg.reference_ckpt}: its grid differs from ckpt's ({grid} against "
                              f"{models[0].grid}), so the two would not be scored on the same tiles")
        models.append(ReportModel(REFERENCE, net, grid, model_id))
    if cfg.baseline_enabled:
        grid = models[0].grid if models else grid_from_config(cfg)
        if cfg.baseline.get("grid_sigma") is not None:
            grid = replace(grid, sigma=float(cfg.baseline.grid_sigma))
        net_cfg = {k: v for k, v in OmegaConf.to_container(cfg.baseline.net, resolve=True).items() if k != "grid"}
        digest = hashlib.sha1(json.dumps(net_cfg, sort_keys=True).encode()).hexdigest()[:12]
        models.append(ReportModel(BASELINE, instantiate_with_grid(net_cfg, grid).eval(), grid,
                                  f"config:{net_cfg['_target_']}:{digest}"))
    return models


def ceiling_settings(cfg: Any, models: Sequence[ReportModel]) -> tuple[Any, Any]:
    """(grid, RidgeSettings) of the ceiling rows: the checkpoint's grid and ridge snapping when it snaps
    (the quickstart's ridge settings when it does not), else the config's grid and those settings."""
    from trailtr_pl.config import grid_from_config
    from trailtr_pl.metrics.ceiling import RidgeSettings

    learned = next((m for m in models if m.label == CHECKPOINT), None)
    if learned is None:
        return grid_from_config(cfg), RidgeSettings()
    net = learned.net
    if getattr(net, "ridge_search_m", None) is None:
        return learned.grid, RidgeSettings()
    return learned.grid, RidgeSettings(search_m=float(net.ridge_search_m), nearest_ratio=net.ridge_nearest_ratio,
                                       fill_gaps=bool(net.ridge_fill_gaps))


def paired_bootstrap(dataset: str, decisions: Mapping[str, Any], samples: Mapping[str, Mapping[str, Any]], *,
                     draws: int, seed: int, level: float, block_m: float, ap_margin: float | None,
                     against: str = BASELINE) -> dict[str, Any]:
    """One dataset's bootstrap row: checkpoint minus ``against`` (the baseline or the reference checkpoint)
    in AP over its tiles (``decisions``: label -> ``TileDecisions``) and in map F1 over the blocks of the
    recordings both models have map samples for (``samples``: label -> recording -> ``MapSamples``; None
    when there is none). ``ap_margin`` in points."""
    from trailtr_pl.metrics.bootstrap import paired_ap_bootstrap, paired_map_f1_bootstrap

    ap = paired_ap_bootstrap(decisions[CHECKPOINT], decisions[against], draws=draws, seed=seed, level=level,
                             margin=None if ap_margin is None else ap_margin / 100)
    names = [name for name in samples.get(CHECKPOINT, {}) if name in samples.get(against, {})]
    f1 = (paired_map_f1_bootstrap([samples[CHECKPOINT][n] for n in names], [samples[against][n] for n in names],
                                  block_m=block_m, draws=draws, seed=seed, level=level) if names else None)
    return {"dataset": dataset, "against": against, "ap": ap.to_dict(),
            "map_f1": None if f1 is None else f1.to_dict(), "map_recordings": names}


def real_report(cfg: Any) -> dict[str, Any]:
    """Entry point: every dataset of ``datasets`` prepared first (a missing one fails before any work),
    then tile AP and per-recording maps of every model, printed and written as the report."""
    import torch
    from omegaconf import OmegaConf

    from trailtr_pl.checkpoint import inference_overrides
    from trailtr_pl.config import CONF_DIR
    from trailtr_pl.dataset_cache import prepare_dataset
    from trailtr_pl.errors import DatasetConfigError
    from trailtr_pl.evaluation import (
        ceiling_predictor,
        check_ground_truth,
        format_results,
        net_predictor,
        score_tiles,
        split_loader,
    )
    from trailtr_pl.format import META_FILE, read_meta
    from trailtr_pl.mapping.build import MapModel, build_maps, output_plan, settings_on_grid
    from trailtr_pl.mapping.map_score import metric_settings, score_map_and_samples
    from trailtr_pl.mapping.store import safe_component
    from trailtr_pl.metrics.coverage import coverage_recall

    began = time.perf_counter()
    split, names = _check_settings(cfg)
    output_dir = Path(cfg.paths.output_dir)
    entries = [resolve_dataset(name, data_root=str(cfg.paths.data_root), conf_dir=CONF_DIR,
                               key=f"datasets[{k}]") for k, name in enumerate(names)]
    seen: dict[str, str] = {}
    for entry in entries:
        if entry.name in seen:
            raise ConfigError(f"datasets: two entries are named {entry.name!r} ({seen[entry.name]}; {entry.source})")
        seen[entry.name] = entry.source
        if entry.splits.get(split) is None:
            defined = ", ".join(s for s, spec in entry.splits.items() if spec is not None) or "none"
            raise ConfigError(f"split={split}: dataset {entry.name!r} ({entry.source}) has no {split} split "
                              f"(it defines {defined})")
    folders = {}
    for entry in entries:
        folders[entry.name] = prepare_dataset(name=entry.name, splits=entry.splits, cache_dir=cfg.paths.cache_dir,
                                              only=[split], rebuild=bool(cfg.rebuild))[split]
        print(f"[real_report] {entry.name}/{split}: {len(folders[entry.name])} recordings ({entry.source})")

    models = _models(cfg)
    device = torch.device("cuda" if cfg.device == "cuda" or (cfg.device == "auto" and torch.cuda.is_available())
                          else "cpu")
    metric = metric_settings(cfg.metric)
    ceiling_grid, ridge = ceiling_settings(cfg, models)
    rows, recording_rows, map_errors, bootstrap_rows, threshold_rows = [], [], [], [], []
    other_thresholds = [float(t) for t in cfg.map.get("other_score_thresholds") or []
                        if float(t) != float(cfg.map.score_threshold)]
    draws = int(cfg.bootstrap.draws)
    for entry in entries:
        dataset_folders = folders[entry.name]
        decisions, samples = {}, {}
        recordings = {read_meta(Path(f) / META_FILE).name: Path(f) for f in dataset_folders}
        for model in models:
            where = f"{entry.name}/{split}, {model.label}"
            print(f"[real_report] {where}: tile AP over {len(recordings)} recordings")
            loader = split_loader(cfg, model.grid, split, lambda fs=dataset_folders: {split: list(fs)},
                                  name=entry.name)
            tiles = score_tiles(net_predictor(model.net.to(device), model.grid, device), loader, model.grid,
                                device=device, by_dataset=True, coverage=True, desc=f"real_report {where}",
                                progress=bool(cfg.progress))
            check_ground_truth(tiles.metrics, where=where)
            print(format_results(tiles.metrics, title=f"{where}, {int(tiles.metrics['tiles'])} tiles"))
            mapper = MapModel(net=model.net, model_id=model.model_id, device=device, progress=bool(cfg.progress),
                              settings=settings_on_grid(model.grid, stride_fraction=float(cfg.map.stride_fraction),
                                                        block_m=float(cfg.map.block_m),
                                                        score_threshold=float(cfg.map.score_threshold),
                                                        batch_size=int(cfg.map.batch_size),
                                                        min_support_fraction=cfg.map.get("min_support_fraction")))
            maps_root = output_dir / "maps" / safe_component(entry.name) / safe_component(model.label)
            plan = output_plan(list(recordings.values()), out=maps_root, subfolders=True)
            print(f"[real_report] {where}: maps of {len(plan)} recordings -> {maps_root}")
            build_maps(mapper, plan, trail_chunk_rows=int(cfg.map.trail_chunk_rows))
            map_scores, samples[model.label] = {}, {}
            for (name, folder), (_, out, _) in zip(recordings.items(), plan, strict=True):
                try:
                    map_scores[name], samples[model.label][name] = score_map_and_samples(
                        out, folder, settings=metric, supported_only=bool(cfg.metric.supported_only),
                        min_support_fraction=float(cfg.metric.min_support_fraction))
                except DatasetConfigError as error:  # a recording without (driven) GT lanes has no map score
                    map_errors.append(f"{entry.name}/{name} ({model.label}): {error}")
                    print(f"[real_report] warning: no map score for {entry.name}/{name}: {error}")
            decisions[model.label] = tiles.decisions
            pooled = pool_map_scores(list(map_scores.values())) if map_scores else None
            threshold_rows.append(threshold_row(entry.name, model.label, float(cfg.map.score_threshold), pooled))
            if other_thresholds:
                by_threshold = restitched_map_scores(
                    mapper, list(recordings.values()), maps_root, thresholds=other_thresholds, metric=metric,
                    trail_chunk_rows=int(cfg.map.trail_chunk_rows), supported_only=bool(cfg.metric.supported_only),
                    min_support_fraction=float(cfg.metric.min_support_fraction))
                threshold_rows.extend(threshold_row(entry.name, model.label, threshold, by_threshold[threshold])
                                      for threshold in other_thresholds)
            rows.append(score_row(entry.name, model.label, tiles.metrics, pooled, recordings=len(recordings),
                                  coverage=coverage_recall(*tiles.gt_coverage)))
            for name in recordings:
                if name in tiles.by_dataset:
                    recording_rows.append(score_row(entry.name, model.label, tiles.by_dataset[name],
                                                    map_scores.get(name), recording=name))
            line = rows[-1]
            print(f"[real_report] {where}: AP {100 * line['AP']:.1f}, map F1 {_f1(line['map_f1'])}, "
                  f"topology F1 {_f1(line['map_topo_f1'])}")
        for against in (BASELINE, REFERENCE):
            if not (draws and CHECKPOINT in decisions and against in decisions):
                continue
            margin = cfg.bootstrap.get("ap_margin") if against == BASELINE else None
            bootstrap_rows.append(paired_bootstrap(
                entry.name, decisions, samples, draws=draws, seed=int(cfg.bootstrap.seed),
                level=float(cfg.bootstrap.level), block_m=float(cfg.bootstrap.block_m),
                ap_margin=None if margin is None else float(margin), against=against))
            print(bootstrap_lines({"block_m": float(cfg.bootstrap.block_m), "rows": bootstrap_rows[-1:]})[0])
        if cfg.ceilings:
            loader = split_loader(cfg, ceiling_grid, split, lambda fs=dataset_folders: {split: list(fs)},
                                  name=entry.name)
            for label, snap in ((CEILING_REACH, None), (CEILING_RIDGE, ridge)):
                tiles = score_tiles(ceiling_predictor(ceiling_grid, snap, device), loader, ceiling_grid,
                                    device=device, by_dataset=True, desc=f"real_report {entry.name}/{split}, {label}",
                                    progress=bool(cfg.progress))
                rows.append(score_row(entry.name, label, tiles.metrics, None, recordings=len(recordings)))
                recording_rows += [score_row(entry.name, label, tiles.by_dataset[name], None, recording=name)
                                   for name in recordings if name in tiles.by_dataset]
                print(f"[real_report] {entry.name}/{split}, {label}: AP {100 * rows[-1]['AP']:.1f}")

    grid = models[0].grid
    record = {"split": split, "ckpt": str(cfg.ckpt) if cfg.get("ckpt") else None,
              "reference_ckpt": str(cfg.reference_ckpt) if cfg.get("reference_ckpt") else None,
              "inference": inference_overrides(cfg), "grid": grid.to_dict(),
              "baseline_grid_sigma": next((m.grid.sigma for m in models if m.label == BASELINE), None),
              "datasets": [{"name": e.name, "source": e.source, "recordings": [str(f) for f in folders[e.name]]}
                           for e in entries],
              "map": OmegaConf.to_container(cfg.map, resolve=True),
              "metric": {key: cfg.metric[key] for key in cfg.metric},
              "ceiling": ({"grid_sigma": ceiling_grid.sigma, "ridge": asdict(ridge)} if cfg.ceilings else None),
              "rows": rows, "recordings": recording_rows, "map_errors": map_errors,
              "thresholds": threshold_rows if other_thresholds else None,
              "bootstrap": ({"draws": draws, "level": float(cfg.bootstrap.level), "block_m": float(cfg.bootstrap.block_m),
                             "seed": int(cfg.bootstrap.seed), "rows": bootstrap_rows} if bootstrap_rows else None),
              "wall_seconds": round(time.perf_counter() - began, 1)}
    text = report_markdown(record)
    print(text)
    markdown, data = write_report(output_dir, record, text)
    print(f"[real_report] {record['wall_seconds']:.0f} s; report written to {markdown} and {data}")
    return record


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("real_report", real_report)


if __name__ == "__main__":
    _main()
