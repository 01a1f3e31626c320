"""Infer a driving map from trails: ``python -m trailtr_pl.predict ckpt=PATH dataset=... out=DIR``.

See ``conf/predict.yaml`` for the keys (``update``, ``region``, ``merge``, ...) and
``trailtr_pl.mapping.pipeline`` for what is written and how memory stays bounded. Several trail
datasets under the split give one map folder each, ``out/<dataset name>``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import tempfile
from pathlib import Path
from typing import Any

from trailtr_pl.data.dataset import RasterSettings
from trailtr_pl.mapping.lane_graph import GraphSettings
from trailtr_pl.mapping.pipeline import MapSettings, build_map, merge_regions
from trailtr_pl.mapping.stitch import StitchSettings
from trailtr_pl.mapping.tiling import MapTiling


def load_model(cfg: Any) -> tuple[Any, dict[str, Any], str]:
    """(net in eval mode, data settings it expects, model id) from ``ckpt`` or from ``cfg.model.net``."""
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    if cfg.ckpt:
        from trailtr_pl.checkpoint import load_net

        net, run_config = load_net(cfg.ckpt)
        stat = Path(cfg.ckpt).stat()
        return net, dict(run_config["data"]), f"ckpt:{Path(cfg.ckpt).resolve()}:{stat.st_size}:{stat.st_mtime_ns}"
    net_cfg = OmegaConf.to_container(cfg.model.net, resolve=True)
    if "rule_based" not in str(net_cfg.get("_target_", "")):
        print("[predict] no ckpt given: the network has RANDOM weights (useful for timing only)")
    net = instantiate(net_cfg).eval()
    digest = hashlib.sha1(json.dumps(net_cfg, sort_keys=True).encode()).hexdigest()[:12]
    return net, OmegaConf.to_container(cfg.data, resolve=True), f"config:{net_cfg['_target_']}:{digest}"


def map_settings(cfg: Any, data: dict[str, Any]) -> MapSettings:
    tiling = MapTiling(width_m=float(data["tile_width_m"]), height_m=float(data["tile_height_m"]),
                       resolution_m=float(data["resolution_m"]), stride_fraction=float(cfg.stride_fraction),
                       block_m=float(cfg.block_m))
    return MapSettings(tiling=tiling, stitch=StitchSettings(score_threshold=float(cfg.score_threshold)),
                       graph=GraphSettings(), num_points=int(data.get("num_points", 20)),
                       batch_size=int(cfg.batch_size))


def raster_settings(data: dict[str, Any]) -> RasterSettings:
    return RasterSettings(bins=int(data["bins"]), speed_channel=bool(data["speed_channel"]),
                          sigma=float(data["sigma"]), min_speed_mps=float(data.get("min_speed_mps", 1.0)),
                          normalise=data.get("normalise", "none"), min_footprint_m=data.get("min_footprint_m"))


def parse_region(text: str | None) -> tuple[int, int]:
    if not text:
        return 0, 1
    k, n = (int(v) for v in str(text).split("/"))
    return k, n


def run(cfg: Any) -> list[dict[str, Any]]:
    """Everything ``python -m trailtr_pl.predict`` does, for a composed config; returns the summaries."""
    from trailtr_pl.format import META_FILE, TRAILS_FILE, read_meta
    from trailtr_pl.mapping.inference import BlockedTilePredictor
    from trailtr_pl.mapping.render import render_map
    from trailtr_pl.mapping.trail_blocks import bucket_segments
    from trailtr_pl.prepare import prepare_from_config

    net, data, model_id = load_model(cfg)
    settings = map_settings(cfg, data)
    if cfg.merge:
        summary = merge_regions([Path(p) for p in cfg.merge], Path(cfg.out), settings=settings)
        print(json.dumps(summary, indent=1))
        return [summary]
    net = net.to(cfg.device)
    folders = prepare_from_config(cfg, only=[cfg.split])[cfg.split]
    summaries = []
    for folder in folders:
        meta = read_meta(Path(folder) / META_FILE)  # inference reads the trails alone, never lanes.geojson
        out = Path(cfg.out) if len(folders) == 1 else Path(cfg.out) / meta.name
        update = None
        previous = cfg["update"]  # item access: ``cfg.update`` is the DictConfig method
        if previous:
            update = Path(previous) if len(folders) == 1 else Path(previous) / meta.name
        out.parent.mkdir(parents=True, exist_ok=True)
        # The bucketed segments can be as large as the trails; keep them on the output's disk.
        with tempfile.TemporaryDirectory(prefix=f".{out.name}.segments-", dir=out.parent) as scratch:
            blocks = bucket_segments(Path(folder) / TRAILS_FILE, scratch, block_m=settings.tiling.block_m,
                                     min_speed_mps=float(data.get("min_speed_mps", 1.0)),
                                     rows_per_chunk=int(cfg.trail_chunk_rows), progress=bool(cfg.progress))
            predictor = BlockedTilePredictor(net=net, blocks=blocks, tiling=settings.tiling,
                                             raster=raster_settings(data), device=cfg.device)
            density = functools.partial(render_map, weights=blocks.density.points()[1],
                                        cell_m=blocks.density.cell_m)
            centres = blocks.density.points()[0]
            summary = build_map(hashes=blocks.tile_hashes(settings.tiling), predictor=predictor, settings=settings,
                                out_dir=out, model_id=model_id, previous=update, region=parse_region(cfg.region),
                                progress=bool(cfg.progress),
                                render=lambda lanes, path, draw=density, xy=centres: draw(lanes, xy, path))
        print(f"[predict] {meta.name}: {json.dumps(summary)} -> {out}")
        summaries.append(summary)
    return summaries


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("predict", run)


if __name__ == "__main__":
    _main()
