from __future__ import annotations

import numpy as np
import pytest

from trailtr_pl.data.tiles import SamplingArea, Tile, grid_tiles, points_bounds, sample_tile
from trailtr_pl.grid import PAPER_GRID

# Tiles of the paper's size and resolution (60 m x 30 m at 0.3 m).
PAPER = {"width_m": PAPER_GRID.tile_width_m, "height_m": PAPER_GRID.tile_height_m,
         "resolution_m": PAPER_GRID.resolution_m}


def contains(tile: Tile, xy: np.ndarray) -> np.ndarray:
    uv = tile.world_to_tile(xy)
    return (np.abs(uv[:, 0]) <= tile.width_m / 2) & (np.abs(uv[:, 1]) <= tile.height_m / 2)


def test_grid_tiles_cover_the_bounds_edge_to_edge():
    tiles = grid_tiles((0.0, 0.0, 170.0, 50.0), width_m=60.0, height_m=30.0, resolution_m=0.3)
    assert len(tiles) == 3 * 2
    assert all(t.theta == 0.0 and t.shape == (100, 200) for t in tiles)
    xs = sorted({t.cx for t in tiles})
    ys = sorted({t.cy for t in tiles})
    np.testing.assert_allclose(np.diff(xs), 60.0)
    np.testing.assert_allclose(np.diff(ys), 30.0)
    assert xs[0] - 30 <= 0 and xs[-1] + 30 >= 170 and ys[0] - 15 <= 0 and ys[-1] + 15 >= 50
    # The row of tiles is centred on the bounds.
    np.testing.assert_allclose((xs[0] + xs[-1]) / 2, 85.0)


def test_grid_tiles_stride_options_and_tiny_area():
    assert len(grid_tiles((0.0, 0.0, 1.0, 1.0), **PAPER)) == 1
    half = grid_tiles((0.0, 0.0, 120.0, 30.0), stride_fraction=0.5, **PAPER)
    np.testing.assert_allclose(np.diff(sorted({t.cx for t in half})), 30.0)
    explicit = grid_tiles((0.0, 0.0, 120.0, 60.0), stride_m=(40.0, 20.0), **PAPER)
    np.testing.assert_allclose(np.diff(sorted({t.cy for t in explicit})), 20.0)
    with pytest.raises(ValueError):
        grid_tiles((0.0, 0.0, 1.0, 1.0), stride_m=0.0, **PAPER)


def test_grid_tiles_skip_tiles_without_points_and_match_brute_force():
    rng = np.random.default_rng(0)
    # An L-shaped area: the upper-right corner has no trails.
    points = np.concatenate([rng.uniform([0, 0], [200, 20], (300, 2)), rng.uniform([0, 0], [20, 120], (300, 2))])
    every = grid_tiles(points_bounds(points), **PAPER)
    kept = grid_tiles(points_bounds(points), occupied=points, **PAPER)
    expected = [t for t in every if np.any(
        (points[:, 0] >= t.cx - 30) & (points[:, 0] < t.cx + 30) & (points[:, 1] >= t.cy - 15) & (points[:, 1] < t.cy + 15))]
    assert kept == expected
    assert 0 < len(kept) < len(every)


def test_sampling_area_keeps_only_trail_cells_near_lanes():
    trails = np.array([[0.5, 0.5], [50.5, 0.5], [100.5, 0.5]])
    lanes = np.array([[0.0, 0.0], [2.0, 2.0]])
    area = SamplingArea.from_points(trails, lanes, cell_m=5.0, lane_margin_m=5.0)
    assert area.cells.tolist() == [[0, 0]]
    assert len(SamplingArea.from_points(trails, None, cell_m=5.0).cells) == 3
    with pytest.raises(ValueError):
        SamplingArea.from_points(trails, np.array([[1000.0, 1000.0]]))


def test_sample_tile_is_uniform_over_the_area_and_deterministic():
    trails = np.stack(np.meshgrid(np.arange(0.0, 50.0, 1.0), np.arange(0.0, 10.0, 1.0)), -1).reshape(-1, 2)
    area = SamplingArea.from_points(trails, trails, cell_m=5.0)
    tiles = [sample_tile(np.random.default_rng(seed), area=area, **PAPER) for seed in range(2000)]
    centres = np.array([[t.cx, t.cy] for t in tiles])
    thetas = np.array([t.theta for t in tiles])
    assert np.all((centres >= 0) & (centres < [50.0, 10.0]))
    assert np.all((thetas >= -np.pi) & (thetas < np.pi))
    # Roughly uniform: each half of the area gets about half the centres; angles fill all quadrants.
    assert abs(np.mean(centres[:, 0] < 25.0) - 0.5) < 0.05
    assert np.histogram(thetas, bins=4, range=(-np.pi, np.pi))[0].min() > 400
    assert sample_tile(np.random.default_rng(7), area=area, **PAPER) == sample_tile(np.random.default_rng(7), area=area, **PAPER)
    assert sample_tile(np.random.default_rng(7), area=area, rotate=False, **PAPER).theta == 0.0


def test_tile_frame_round_trip_and_contains():
    tile = Tile.of_grid(PAPER_GRID, 10.0, -4.0, 0.8)
    xy = np.random.default_rng(1).uniform(-50, 50, (100, 2))
    np.testing.assert_allclose(tile.tile_to_world(tile.world_to_tile(xy)), xy)
    assert contains(tile, np.array([[10.0, -4.0]])).all()


def test_world_corners_are_the_turned_tile_corners():
    tile = Tile(10.0, -5.0, np.pi / 2, 60.0, 30.0, 0.5)
    # Turned by 90 degrees: the tile's +x axis points along world +y.
    np.testing.assert_allclose(tile.world_corners(), [[25.0, -35.0], [25.0, 25.0], [-5.0, 25.0], [-5.0, -35.0]],
                               atol=1e-9)
