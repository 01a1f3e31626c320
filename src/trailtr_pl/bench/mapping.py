"""Map inference throughput: ``python -m trailtr_pl.bench mapping [--blocks N] [--trails N] [--ckpt PATH]``.

On ``trailtr_pl.synthetic.road_grid_dataset`` it builds the whole map with the rule-based baseline and with a
small TrailTR (``conf/model/trailtr_small.yaml`` figures; RANDOM weights unless ``--ckpt``: the timing
is the same, the map is not), then an update that adds one trail inside a single tile. Prints km^2 per
minute on this machine, per-tile inference time, update vs rebuild time, and a 100 km^2 estimate:
tiles = 100 km^2 / (stride_x * stride_y) (every tile adds one stride cell at half overlap), time =
tiles * measured per-tile time on the device given (``--device cuda`` to measure a GPU) + stitching at
the measured stitch time per km^2 (CPU, parallel over regions in practice).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from trailtr_pl.data.dataset import RasterSettings, prepare_trails
from trailtr_pl.format import TrailDataset
from trailtr_pl.mapping.inference import TilePredictor
from trailtr_pl.mapping.pipeline import MapSettings, build_map, plan_hashes
from trailtr_pl.mapping.tiling import MapTiling
from trailtr_pl.synthetic import road_grid_dataset

DEFAULT_GRID = {"bins": 6, "speed_channel": True, "sigma": 2.0, "tile_width_m": 60.0, "tile_height_m": 30.0,
                "resolution_m": 0.3, "num_points": 20}


def _nets(ckpt: str | None) -> dict[str, tuple[torch.nn.Module, dict]]:
    """name -> (network, the grid settings it reads); a checkpoint brings its own grid settings."""
    from trailtr_pl.model.rule_based import RuleBasedExtractor
    from trailtr_pl.model.trailtr import TrailTR

    if ckpt:
        from trailtr_pl.checkpoint import load_net

        learned, run_config = load_net(ckpt)
        learned_grid = {**DEFAULT_GRID, **{k: run_config["data"][k] for k in DEFAULT_GRID if k in run_config["data"]}}
    else:
        torch.manual_seed(0)
        learned = TrailTR(in_channels=7, backbone="resnet18", d_model=128, num_heads=8, num_layers=3,
                          dim_feedforward=256, num_queries=30, num_queries_one2many=0).eval()
        learned_grid = DEFAULT_GRID
    return {"rule_based": (RuleBasedExtractor(bins=6, speed_channel=True), DEFAULT_GRID),
            "trailtr_small": (learned, learned_grid)}


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench mapping")
    parser.add_argument("--blocks", type=int, default=2, help="road grid blocks per side (80 m each)")
    parser.add_argument("--trails", type=int, default=80)
    parser.add_argument("--ckpt", default=None)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    meta, trails, _ = road_grid_dataset(np.random.default_rng(0), blocks=args.blocks, trails=args.trails)
    from trailtr_pl.format import derive_motion

    prepared = prepare_trails(TrailDataset(Path("."), meta, derive_motion(trails), None))
    for name, (net, grid) in _nets(args.ckpt).items():
        settings = MapSettings(tiling=MapTiling(width_m=grid["tile_width_m"], height_m=grid["tile_height_m"],
                                                resolution_m=grid["resolution_m"]), num_points=grid["num_points"])
        hashes = plan_hashes(prepared.segments, prepared.index, settings.tiling)
        area = len(hashes) * settings.tiling.tile_area_km2()
        print(f"{name}: area {len(hashes)} tiles, {area:.4f} km2 (tile stride cells), "
              f"{grid['resolution_m']} m cells; device {args.device}")
        raster = RasterSettings(bins=grid["bins"], speed_channel=grid["speed_channel"], sigma=grid["sigma"])
        predictor = TilePredictor(net=net.to(args.device), segments=prepared.segments, index=prepared.index,
                                  raster=raster, device=args.device)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "map"
            full = build_map(hashes=hashes, predictor=predictor, settings=settings, out_dir=out, model_id=name,
                             progress=False)
            changed = dict(hashes)
            changed[next(iter(hashes))] = "changed"  # as if one tile's trails had changed
            started = time.perf_counter()
            update = build_map(hashes=changed, predictor=predictor, settings=settings, out_dir=out, model_id=name,
                               previous=out, progress=False)
            update_s = time.perf_counter() - started
        per_tile = full["infer_s"] / max(full["tiles"], 1)
        tiles_run = full["tiles"] + update["tiles_inferred"]
        render_ms = predictor.render_s / tiles_run * 1000
        net_ms = predictor.net_s / tiles_run * 1000
        stitch_per_km2 = full["stitch_s"] / area
        city_tiles = 100.0 / settings.tiling.tile_area_km2()
        flops = _flops_per_tile(net, predictor, settings.tiling, next(iter(hashes)), args.device)
        print(f"{name:>14}: full {full['total_s']:.1f} s ({area / full['total_s'] * 60:.3f} km2/min; "
              f"{per_tile * 1000:.1f} ms/tile = {render_ms:.1f} ms rendering the grid + {net_ms:.1f} ms network on "
              f"{args.device}; stitch {full['stitch_s']:.2f} s), {full['lanes']} lanes {full['lane_km']:.2f} km; "
              f"update of {update['tiles_inferred']} tile: {update_s:.2f} s "
              f"({update['blocks_restitched']}/{update['blocks']} blocks restitched)")
        print(f"{'':>14}  100 km2 = {city_tiles:.0f} tiles: {city_tiles * per_tile / 3600:.2f} h inference at the "
              f"measured per-tile time + {100 * stitch_per_km2 / 3600:.2f} h stitching")
        if flops:
            # One GPU: the network part scales with its speed; rendering and stitching stay on the CPU cores.
            gpu_s = city_tiles * flops / (GPU_TFLOPS * 1e12 * GPU_UTILISATION)
            print(f"{'':>14}  one GPU (estimate, not measured): network {flops / 1e9:.2f} GFLOP/tile -> "
                  f"{gpu_s / 60:.1f} min at {GPU_UTILISATION:.0%} of {GPU_TFLOPS:.0f} TFLOP/s; the CPU parts "
                  f"(rendering {city_tiles * render_ms / 3.6e6:.2f} h + stitching {100 * stitch_per_km2 / 3600:.2f} h "
                  f"on one core) then dominate and split over cores and regions")


# The estimate for a GPU that was not available: H100 dense FP32 (no tensor cores) is 67 TFLOP/s; small
# batches of a small network reach a fraction of it.
GPU_TFLOPS = 67.0
GPU_UTILISATION = 0.1


def _flops_per_tile(net: torch.nn.Module, predictor: TilePredictor, tiling: MapTiling, key: str,
                    device: str) -> float:
    """Forward FLOPs of one tile (matmuls and convolutions, via torch's FLOP counter); 0 for non-networks."""
    from torch.utils.flop_counter import FlopCounterMode

    if not any(True for _ in net.parameters()):
        return 0.0
    grid = torch.from_numpy(predictor.render(tiling.tile(key)))[None].to(device)
    counter = FlopCounterMode(display=False)
    with counter, torch.no_grad():
        net(grid)
    return float(counter.get_total_flops())
