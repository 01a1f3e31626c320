"""Infer a driving map from trails: ``python -m trailtr_pl.predict ckpt=PATH dataset=... out=DIR``.

See ``conf/predict.yaml`` for the keys (``update``, ``region``, ``merge``, ``devices``, ...) and
``trailtr_pl.mapping.pipeline`` for what is written and how memory stays bounded: the trails are
streamed from trails.parquet into per-block segment files (``mapping.trail_blocks``), so no step holds
the whole area. ``devices=N`` runs N processes (Lightning Fabric with DDP spawn; one GPU each with
``device=cuda``), each building one region, and merges them. Several trail datasets under the split
give one map folder each, ``out/<dataset name>``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from trailtr_pl.errors import ConfigError, OutputTargetError
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping.build import (
    MapModel,
    build_folder,
    build_maps,
    density_renderer,
    output_plan,
    settings_on_grid,
)
from trailtr_pl.mapping.pipeline import MapSettings, merge_regions


def map_settings(cfg: Any, grid: GridSpec) -> MapSettings:
    """The map pipeline's settings: the network's grid and the ``predict`` config's tiling and stitching."""
    return settings_on_grid(grid, stride_fraction=float(cfg.stride_fraction), block_m=float(cfg.block_m),
                            score_threshold=float(cfg.score_threshold), batch_size=int(cfg.batch_size),
                            min_support_fraction=cfg.get("min_support_fraction"))


def map_model(cfg: Any, *, device: Any, progress: bool) -> MapModel:
    """``load_model`` (checkpoint or config) and the map settings on its grid."""
    from trailtr_pl.checkpoint import load_model

    net, grid, model_id = load_model(cfg, app="predict")
    return MapModel(net=net.to(device), model_id=model_id, settings=map_settings(cfg, grid), device=device,
                    progress=progress)


def parse_region(text: str | None) -> tuple[int, int]:
    """``"k/n"`` -> (k, n) with 0 <= k < n; None or empty -> the whole area, (0, 1)."""
    if not text:
        return 0, 1
    try:
        k, n = (int(v) for v in str(text).split("/"))
    except ValueError:
        raise ConfigError(f"region={text}: expected k/n with integers 0 <= k < n, e.g. region=0/2") from None
    if not 0 <= k < n:
        raise ConfigError(f"region={text}: expected k/n with integers 0 <= k < n, e.g. region=0/2")
    return k, n


def run(cfg: Any) -> list[dict[str, Any]]:
    """Everything ``python -m trailtr_pl.predict`` does, for a composed config; returns the summaries."""
    check_settings(cfg)
    parse_region(cfg.region)
    if int(cfg.get("devices", 1)) > 1 and not cfg.merge:
        return run_on_devices(cfg)
    model = map_model(cfg, device=cfg.device, progress=bool(cfg.progress))
    if cfg.merge:
        summary = merge_regions([Path(p) for p in cfg.merge], Path(cfg.out), settings=model.settings)
        print(json.dumps(summary, indent=1))
        return [summary]
    from trailtr_pl.dataset_cache import prepare_from_config

    folders = prepare_from_config(cfg, only=[cfg.split])[cfg.split]
    return build_maps(model, plan_outputs(cfg, folders), trail_chunk_rows=int(cfg.trail_chunk_rows),
                      region=parse_region(cfg.region))


def check_settings(cfg: Any) -> None:
    """The checks that need no data, before any work: the settings, ``out`` is set and is not a file."""
    from omegaconf import OmegaConf

    from trailtr_pl.settings import check_grid, check_predict

    check_grid(cfg)
    check_predict(cfg)
    if OmegaConf.is_missing(cfg, "out") or not cfg.out:
        raise ConfigError("out: missing; pass out=DIR, the folder the map is written to")
    if Path(cfg.out).exists() and not Path(cfg.out).is_dir():
        raise OutputTargetError(f"out={cfg.out}: exists and is not a folder; refusing to replace it with a map")
    previous = cfg["update"]  # item access: ``cfg.update`` is the DictConfig method
    if previous and not Path(previous).is_dir():
        print(f"[predict] update={previous} does not exist: building the whole map, nothing is reused")


def plan_outputs(cfg: Any, folders: list[Path]) -> list[tuple[Path, Path, Path | None]]:
    """(dataset folder, its map folder, the earlier map of it to update or None), every target checked.

    One dataset: its map is ``out``. Several: ``out/<name>``, the name from meta.json made into one safe
    path component, unique among them (``store.output_names``). Every map folder is checked with
    ``check_map_target`` (never a file, an unrelated folder or an input) before anything is built.
    """
    previous = cfg["update"]  # item access: ``cfg.update`` is the DictConfig method
    return output_plan(folders, out=Path(cfg.out), update=Path(previous) if previous else None)


def run_on_devices(cfg: Any) -> list[dict[str, Any]]:
    """``devices=N``: N processes (Lightning Fabric, DDP spawn), each building region ``rank/N``; rank 0
    then merges the regions into ``out``.

    Tiles are independent, so the ranks never talk during inference; rank 0 buckets the trails once
    into a scratch store that every rank reads. With ``device=cuda`` each rank gets its own GPU.
    """
    from lightning.fabric import Fabric

    from trailtr_pl.config import run_config
    from trailtr_pl.dataset_cache import prepare_from_config

    if cfg.region:
        raise ConfigError(f"region={cfg.region}: devices > 1 splits the area into regions itself; leave region unset")
    plan_outputs(cfg, prepare_from_config(cfg, only=[cfg.split])[cfg.split])  # refuse a bad target before spawning
    # Resolve here: interpolations such as ${hydra:...} need the parent's Hydra state.
    config = run_config(cfg)
    accelerator = "cuda" if str(cfg.device).startswith("cuda") else "cpu"
    fabric = Fabric(accelerator=accelerator, devices=int(cfg.devices), strategy="ddp_spawn")
    return fabric.launch(_predict_rank, config)


def _predict_rank(fabric: Any, config: dict[str, Any]) -> list[dict[str, Any]]:
    import shutil

    from omegaconf import OmegaConf

    from trailtr_pl.dataset_cache import prepare_from_config
    from trailtr_pl.mapping.store import write_json
    from trailtr_pl.mapping.trail_blocks import TrailBlocks, bucket_segments

    started = time.perf_counter()
    cfg = OmegaConf.create(config)
    rank, world = fabric.global_rank, fabric.world_size
    progress = bool(cfg.progress) and rank == 0
    model = map_model(cfg, device=fabric.device, progress=progress)
    out_root = Path(cfg.out)
    work = out_root.parent / f".{out_root.name}.devices"
    if rank == 0:
        shutil.rmtree(work, ignore_errors=True)
        folders = prepare_from_config(cfg, only=[cfg.split])[cfg.split]
        for k, folder in enumerate(folders):
            bucket_segments(Path(folder) / "trails.parquet", work / f"segments-{k}",
                            block_m=model.settings.tiling.block_m, min_speed_mps=model.grid.min_speed_mps,
                            trail_interval_s=model.grid.trail_interval_s,
                            rows_per_chunk=int(cfg.trail_chunk_rows), progress=progress).save()
    fabric.barrier()
    if rank != 0:
        folders = prepare_from_config(cfg, only=[cfg.split])[cfg.split]  # rank 0 has built them: a cache hit
    plan = plan_outputs(cfg, folders)
    for k, (_, _, update) in enumerate(plan):
        blocks = TrailBlocks.open(work / f"segments-{k}")
        build_folder(model, blocks, work / f"map-{k}" / f"region-{rank}", update, (rank, world))
    fabric.barrier()
    summaries = []
    if rank == 0:
        for k, (_, out, _) in enumerate(plan):
            summary = merge_regions([work / f"map-{k}" / f"region-{r}" for r in range(world)], out,
                                    settings=model.settings,
                                    render=density_renderer(TrailBlocks.open(work / f"segments-{k}")))
            # The merge itself infers nothing; report what the regions did (in parallel: the slowest one).
            regions = [json.loads((work / f"map-{k}" / f"region-{r}" / "summary.json").read_text())
                       for r in range(world)]
            summary.update(devices=world, tiles_inferred=sum(r["tiles_inferred"] for r in regions),
                           blocks_restitched=sum(r["blocks_restitched"] for r in regions),
                           infer_s=max(r["infer_s"] for r in regions), stitch_s=max(r["stitch_s"] for r in regions),
                           merge_s=summary["total_s"], total_s=round(time.perf_counter() - started, 3))
            write_json(out / ".summary.json.tmp", summary)
            (out / ".summary.json.tmp").replace(out / "summary.json")
            print(f"[predict] {out.name}: {json.dumps(summary)} -> {out} ({world} processes)")
            summaries.append(summary)
        shutil.rmtree(work, ignore_errors=True)
    fabric.barrier()
    return summaries


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("predict", run)


if __name__ == "__main__":
    _main()
