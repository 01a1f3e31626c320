"""Run a centerline network on map tiles: render trail grids, predict, return world-frame lines.

Any module with the ``TrailTR`` output dict works (the learned model, or ``RuleBasedExtractor`` whose
extra ``valid`` mask drops its padding slots).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict

import numpy as np
import torch
from torch import nn

from trailtr_pl.data.raster import RasterSettings, Segments, rasterise_with_mask
from trailtr_pl.data.segment_index import SegmentIndex
from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping.store import TilePrediction
from trailtr_pl.mapping.tiling import MapTiling
from trailtr_pl.mapping.trail_blocks import TrailBlocks
from trailtr_pl.model.postprocess import predictions_in_metres


class TilePredictor:
    """Callable ``tiles -> [(lines (Q, m, 2) world metres float64, scores (Q,) float64)]``.

    Args:
        net: the network, already on ``device`` and in eval mode.
        segments, index: the area's moving trail segments and their bucket index.
        grid: the GridSpec the network was trained with (the tiles must have its size).
        device: where the grids go.
    """

    def __init__(self, *, net: nn.Module, segments: Segments, index: SegmentIndex, grid: GridSpec,
                 device: torch.device | str = "cpu") -> None:
        self.net, self.segments, self.index, self.grid = net, segments, index, grid
        self.raster = RasterSettings.of_grid(grid)
        self.device = torch.device(device)
        self.render_s = 0.0  # time spent rasterising grids (CPU) and in the network (device), for benchmarks
        self.net_s = 0.0

    def render(self, tile: Tile) -> np.ndarray:
        """(C, H, W) float32 trail grid of one tile."""
        grid, _ = rasterise_with_mask(self.segments.take(self.index.query(tile)), tile, **asdict(self.raster))
        return grid

    @torch.no_grad()
    def __call__(self, tiles: Sequence[Tile]) -> list[TilePrediction]:
        if not tiles:
            return []
        started = time.perf_counter()
        grids = torch.from_numpy(np.stack([self.render(tile) for tile in tiles])).to(self.device)
        rendered = time.perf_counter()
        outputs = self.net(grids)
        if self.device.type == "cuda":
            torch.cuda.synchronize(self.device)
        self.render_s += rendered - started
        self.net_s += time.perf_counter() - rendered
        if (tiles[0].width_m, tiles[0].height_m) != self.grid.tile_size_m:
            raise ValueError(f"tiles of {tiles[0].width_m} x {tiles[0].height_m} m for a network of "
                             f"{self.grid.tile_width_m} x {self.grid.tile_height_m} m tiles")
        per_tile = predictions_in_metres({k: v for k, v in outputs.items() if k != "aux_outputs"}, self.grid)
        out = []
        for tile, pred in zip(tiles, per_tile, strict=True):
            lines = tile.tile_to_world(pred["lines"].detach().double().cpu().numpy())
            out.append((lines, pred["scores"].detach().double().cpu().numpy()))
        return out


class BlockedTilePredictor:
    """``TilePredictor`` over an area bucketed on disk: each tile sees its home block's neighbourhood.

    Only the neighbourhoods of recently asked blocks are in memory (``TrailBlocks`` caches a few), so
    the area can be as large as the disk holds.
    """

    def __init__(self, *, net: nn.Module, blocks: TrailBlocks, tiling: MapTiling, grid: GridSpec,
                 device: torch.device | str = "cpu") -> None:
        self.net, self.blocks, self.tiling, self.grid, self.device = net, blocks, tiling, grid, device
        self.radius = blocks.radius(tiling)
        self.render_s = 0.0
        self.net_s = 0.0

    def __call__(self, tiles: Sequence[Tile]) -> list[TilePrediction]:
        out: list[TilePrediction | None] = [None] * len(tiles)
        groups: dict[tuple[int, int], list[int]] = {}
        for position, tile in enumerate(tiles):
            groups.setdefault(self.tiling.block_of(tile), []).append(position)
        for block, positions in groups.items():
            segments, index = self.blocks.neighbourhood(block, self.radius)
            predictor = TilePredictor(net=self.net, segments=segments, index=index, grid=self.grid,
                                      device=self.device)
            for position, prediction in zip(positions, predictor([tiles[p] for p in positions]), strict=True):
                out[position] = prediction
            self.render_s += predictor.render_s
            self.net_s += predictor.net_s
        return out  # type: ignore[return-value]
