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

from trailtr_pl.data.dataset import prepare_trails
from trailtr_pl.format import TrailDataset
from trailtr_pl.grid import PAPER_GRID, GridSpec
from trailtr_pl.mapping.inference import TilePredictor
from trailtr_pl.mapping.pipeline import MapSettings, build_map, plan_hashes
from trailtr_pl.mapping.tiling import MapTiling
from trailtr_pl.synthetic import road_grid_dataset


def _nets(ckpt: str | None) -> dict[str, tuple[torch.nn.Module, GridSpec]]:
    """name -> (network, the GridSpec it reads); a checkpoint brings its own grid."""
    from trailtr_pl.model.rule_based import RuleBasedExtractor
    from trailtr_pl.model.trailtr import TrailTR

    if ckpt:
        from trailtr_pl.checkpoint import load_trained

        learned, learned_grid, _ = load_trained(ckpt)
    else:
        torch.manual_seed(0)
        learned_grid = PAPER_GRID
        learned = TrailTR(grid=learned_grid, backbone="resnet18", d_model=128, num_heads=8, num_layers=3,
                          dim_feedforward=256, num_queries=30, num_queries_one2many=0).eval()
    return {"rule_based": (RuleBasedExtractor(grid=PAPER_GRID), PAPER_GRID), "trailtr_small": (learned, learned_grid)}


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
        settings = MapSettings(grid=grid, tiling=MapTiling.of_grid(grid))
        hashes = plan_hashes(prepared.segments, prepared.index, settings.tiling)
        area = len(hashes) * settings.tiling.tile_area_km2()
        print(f"{name}: area {len(hashes)} tiles, {area:.4f} km2 (tile stride cells), "
              f"{grid.resolution_m} m cells; device {args.device}")
        predictor = TilePredictor(net=net.to(args.device), segments=prepared.segments, index=prepared.index,
                                  grid=grid, device=args.device)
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
