from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from helpers import assert_samples_equal, two_small_towns
from trailtr_pl.data.dataset import (
    GridTileDataset,
    RandomTileDataset,
    TargetSettings,
    render_sample,
)
from trailtr_pl.data.raster import rasterise
from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import GridSpec

SMALL = dict(width_m=30.0, height_m=15.0, resolution_m=0.5)  # the tiles of SMALL_GRID
# 6 bins + speed, 1 cell of smoothing on SMALL tiles (the raster settings these tests were written with).
SMALL_GRID = GridSpec(tile_width_m=30.0, tile_height_m=15.0, resolution_m=0.5, bins=6, speed_channel=True, sigma=1.0)
RAW = SMALL_GRID.replace(bins=4, sigma=0.0)


@pytest.fixture(scope="module")
def towns():
    return two_small_towns()


def test_grid_sample_layout(towns):
    ds = GridTileDataset(towns, grid=SMALL_GRID)
    sample = ds[0]
    assert sample["grid"].shape == (7, 30, 60) and sample["grid"].dtype == torch.float32
    assert sample["mask"].shape == (30, 60) and sample["mask"].dtype == torch.bool
    assert sample["tile_pose"].dtype == torch.float64 and sample["tile_pose"][2] == 0.0
    points, norm = sample["gt_points"], sample["gt_points_norm"]
    assert points.ndim == 3 and points.shape[1:] == (20, 2) and norm.shape == points.shape
    assert points.shape[0] > 0
    np.testing.assert_allclose(norm[..., 0], (points[..., 0] + 15.0) / 30.0, atol=1e-5)
    assert sample["meta"]["dataset"] == "town0" and sample["meta"]["tile_index"] == 0
    assert_samples_equal(ds[3], ds[3])


def test_grid_dataset_concatenates_the_datasets(towns):
    both = GridTileDataset(towns, grid=SMALL_GRID)
    singles = [GridTileDataset([t], grid=SMALL_GRID) for t in towns]
    assert len(both) == sum(len(s) for s in singles)
    assert both.tiles[len(singles[0])][1] == singles[1].tiles[0][1]
    assert {both[i]["meta"]["dataset"] for i in range(len(both))} == {"town0", "town1"}


def test_rotated_evaluation_tiles_keep_their_centres_and_do_not_follow_the_seed(towns):
    aligned = GridTileDataset(towns, grid=SMALL_GRID)
    rotated = GridTileDataset(towns, grid=SMALL_GRID, rotate=True, seed=0)
    other_seed = GridTileDataset(towns, grid=SMALL_GRID, rotate=True, seed=7)
    assert len(rotated) == len(aligned)
    thetas = np.array([tile.theta for _, tile in rotated.tiles])
    assert np.all((thetas >= -np.pi) & (thetas < np.pi)) and np.unique(thetas).size == thetas.size
    assert [(k, t.cx, t.cy) for k, t in rotated.tiles] == [(k, t.cx, t.cy) for k, t in aligned.tiles]
    assert [t.theta for _, t in other_seed.tiles] == thetas.tolist()
    sample = rotated[2]
    assert float(sample["tile_pose"][2]) == pytest.approx(thetas[2])


def test_index_finds_every_segment_that_touches_the_tile(towns):
    source = towns[0]
    ds = RandomTileDataset([source], tiles_per_epoch=20, grid=RAW, keep_fraction=(1.0, 1.0))
    for i in range(20):
        sample = ds[i]
        pose = sample["tile_pose"].tolist()
        tile = Tile(*pose, **SMALL)
        full = rasterise(source.segments, tile, bins=4, sigma=0.0)
        assert torch.equal(sample["grid"], torch.from_numpy(full))


def test_random_samples_depend_only_on_seed_epoch_and_index(towns):
    ds = RandomTileDataset(towns, tiles_per_epoch=8, grid=SMALL_GRID, seed=3)
    again = RandomTileDataset(towns, tiles_per_epoch=8, grid=SMALL_GRID, seed=3)
    assert_samples_equal(ds[5], again[5])
    later = [ds[i] for i in (8, 13)]  # epoch 1 via the index
    ds.set_epoch(1)
    assert_samples_equal(ds[0], later[0])
    assert_samples_equal(ds[5], later[1])
    thetas = {round(float(ds[i]["tile_pose"][2]), 6) for i in range(8)}
    assert len(thetas) == 8
    ds.set_epoch(0)
    assert not torch.equal(ds[0]["tile_pose"], later[0]["tile_pose"])


def test_kept_trails_are_a_subset(towns):
    source = towns[0]
    ds = RandomTileDataset([source], tiles_per_epoch=10, grid=RAW, keep_fraction=(0.3, 0.3))
    reduced = []
    for i in range(10):
        sample = ds[i]
        tile = Tile(*sample["tile_pose"].tolist(), **SMALL)
        full = render_sample(source, tile, grid=RAW, targets=ds.targets)["grid"]
        counts, full_counts = sample["grid"][:4], full[:4]  # the speed channel is a mean, not monotone
        assert torch.all(counts <= full_counts)
        reduced.append(bool(counts.sum() < full_counts.sum()))
        # The kept trails change the grid, never the ground truth.
        assert torch.equal(sample["gt_points"], render_sample(source, tile, grid=RAW, targets=ds.targets)["gt_points"])
    assert sum(reduced) >= 5


def test_weights_choose_the_dataset(towns):
    only_first = RandomTileDataset(towns, tiles_per_epoch=12, grid=SMALL_GRID, weights=[1.0, 0.0])
    assert {only_first[i]["meta"]["dataset"] for i in range(12)} == {"town0"}
    both = RandomTileDataset(towns, tiles_per_epoch=30, grid=SMALL_GRID, weights=[1.0, 1.0])
    assert {both[i]["meta"]["dataset"] for i in range(30)} == {"town0", "town1"}
    with pytest.raises(ValueError):
        RandomTileDataset(towns, grid=SMALL_GRID, tiles_per_epoch=1, weights=[1.0])
    with pytest.raises(ValueError):
        RandomTileDataset(towns, grid=SMALL_GRID, tiles_per_epoch=1, keep_fraction=(0.0, 1.0))


def test_without_lanes_samples_have_no_ground_truth(towns):
    bare = replace(towns[0], graph=None)
    sample = GridTileDataset([bare], grid=SMALL_GRID)[0]
    assert sample["gt_points"].shape == (0, 20, 2) and not sample["gt_truncated"]


def reference_mask_support(line: np.ndarray, mask: np.ndarray, tile: Tile, step: float = 0.01) -> float:
    """Walk the polyline in 1 cm steps and count the steps whose point lies in a mask cell."""
    hits = total = 0
    for a, b in zip(line[:-1], line[1:], strict=True):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        for t in (np.arange(n) + 0.5) / n:
            x, y = a + (b - a) * t
            col = int(np.floor((x + tile.width_m / 2) / tile.resolution_m))
            row = int(np.floor((y + tile.height_m / 2) / tile.resolution_m))
            inside = 0 <= row < mask.shape[0] and 0 <= col < mask.shape[1] and mask[row, col]
            hits += np.hypot(*(b - a)) / n * inside
            total += np.hypot(*(b - a)) / n
    return hits / total


def test_mask_support_matches_a_fine_walk():
    from trailtr_pl.data.dataset import mask_support

    tile = Tile(0.0, 0.0, 0.0, **SMALL)
    rng = np.random.default_rng(0)
    mask = rng.random((30, 60)) < 0.5
    lines = rng.uniform([-16, -8], [16, 8], size=(5, 4, 2))  # partly outside the tile
    fast = mask_support(lines, mask, tile, step_m=0.01)
    slow = [reference_mask_support(line, mask, tile) for line in lines]
    assert np.allclose(fast, slow, atol=0.02)


def test_kept_support_drops_targets_without_evidence(towns):
    source = towns[0]
    targets = TargetSettings(min_kept_support_fraction=0.5)
    plain = RandomTileDataset([source], tiles_per_epoch=40, grid=RAW, keep_fraction=(0.1, 0.1))
    checked = RandomTileDataset([source], tiles_per_epoch=40, grid=RAW, keep_fraction=(0.1, 0.1),
                                targets=targets)
    from trailtr_pl.data.dataset import mask_support

    dropped = 0
    for i in range(40):
        a, b = plain[i], checked[i]
        assert torch.equal(a["grid"], b["grid"])
        tile = Tile(*b["tile_pose"].tolist(), **SMALL)
        if len(b["gt_points"]):
            assert (mask_support(b["gt_points"].numpy(), b["mask"].numpy(), tile) >= 0.5).all()
        dropped += len(a["gt_points"]) - len(b["gt_points"])
    assert dropped > 0


def test_speed_scale_divides_only_the_speed_channel(towns):
    sample = RandomTileDataset([towns[0]], tiles_per_epoch=1, grid=RAW)[0]
    tile = Tile(*sample["tile_pose"].tolist(), **SMALL)
    with_speed = replace(RAW, speed_channel=True)
    plain = render_sample(towns[0], tile, grid=with_speed, targets=TargetSettings())["grid"]
    scaled = render_sample(towns[0], tile, grid=replace(with_speed, speed_scale_mps=10.0),
                           targets=TargetSettings())["grid"]
    assert torch.equal(plain[:4], scaled[:4])
    assert torch.allclose(plain[4] / 10.0, scaled[4])
    assert plain[4].max() > 1.0
