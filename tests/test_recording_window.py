"""The recording-window randomisation: short recordings cut from long simulated ones (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from helpers import assert_samples_equal, two_small_towns
from trailtr_pl.data.dataset import RandomTileDataset, TargetSettings, mask_support
from trailtr_pl.data.randomise import (
    RecordingWindow,
    TrailRandomisation,
    randomise_segments,
    trail_vertices,
    window_mask,
)
from trailtr_pl.data.raster import segments_from_trails
from trailtr_pl.data.tiles import Tile
from trailtr_pl.format import make_trails
from trailtr_pl.grid import GridSpec

GRID = GridSpec(tile_width_m=30.0, tile_height_m=15.0, resolution_m=0.5, bins=6, speed_channel=True, sigma=1.0)
SMALL = dict(width_m=30.0, height_m=15.0, resolution_m=0.5)


@pytest.fixture(scope="module")
def towns():
    return two_small_towns()


def reference_window_mask(times: np.ndarray, rng: np.random.Generator, probability: float,
                          seconds: tuple[float, float]) -> np.ndarray:
    """Segment by segment, with the draws spelt out in the order ``window_mask`` makes them."""
    if probability == 0 or len(times) == 0:
        return np.ones(len(times), dtype=bool)
    if not rng.uniform() < probability:
        return np.ones(len(times), dtype=bool)
    length = np.exp(rng.uniform(np.log(seconds[0]), np.log(seconds[1])))
    centre = times[rng.integers(len(times))]
    return np.array([centre - length / 2 <= t <= centre + length / 2 for t in times])


@pytest.mark.parametrize("probability", [0.0, 0.5, 1.0])
def test_window_mask_matches_a_reference(probability):
    window = RecordingWindow(probability=probability, seconds=(5.0, 40.0))
    for seed in range(30):
        times = np.sort(np.random.default_rng(100 + seed).uniform(0, 900, 400))
        rng, ref_rng = np.random.default_rng(seed), np.random.default_rng(seed)
        assert np.array_equal(window_mask(times, rng, window), reference_window_mask(times, ref_rng, probability,
                                                                                      (5.0, 40.0)))
        assert rng.uniform() == ref_rng.uniform()  # the same number of draws


def test_window_keeps_a_span_in_range_around_a_segment():
    times = np.arange(0.0, 900.0, 0.5)
    window = RecordingWindow(probability=1.0, seconds=(8.0, 60.0))
    spans = []
    for seed in range(200):
        kept = times[window_mask(times, np.random.default_rng(seed), window)]
        assert len(kept) > 0
        spans.append(kept.max() - kept.min())
    spans = np.array(spans)
    # Windows near the recording's ends are cut short; inside, the kept span is the window to one sample.
    assert spans.max() <= 60.0 and np.median(spans) > 8.0
    # Log-uniform in [8, 60]: the median window is sqrt(8 x 60) = 21.9 s.
    assert 15.0 < np.median(spans) < 30.0


def test_window_off_draws_nothing_and_validates():
    rng = np.random.default_rng(0)
    assert window_mask(np.arange(5.0), rng, RecordingWindow()).all()
    assert rng.uniform() == np.random.default_rng(0).uniform()
    with pytest.raises(ValueError, match="probability"):
        RecordingWindow(probability=1.5)
    with pytest.raises(ValueError, match="seconds"):
        RecordingWindow(probability=0.5, seconds=(0.0, 10.0))
    with pytest.raises(ValueError, match="unknown"):
        RecordingWindow.from_mapping({"probabilty": 0.5})


def test_segments_carry_their_start_time_through_take_and_randomisation():
    trails = make_trails(trail_id=["a"] * 4 + ["b"] * 3, t=[0.0, 0.5, 1.0, 1.5, 10.0, 10.5, 11.0],
                         x=[0.0, 5.0, 10.0, 15.0, 0.0, 0.0, 0.0], y=[0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 8.0],
                         speed=[10.0] * 4 + [8.0] * 3, width=1.8)
    segments, _ = segments_from_trails(trails, min_speed_mps=1.0)
    assert segments.time.tolist() == [0.0, 0.5, 1.0, 10.0, 10.5]
    assert segments.take(np.array([1, 4])).time.tolist() == [0.5, 10.5]
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)), np.random.default_rng(0),
                               TrailRandomisation(lateral_offset_std_m=0.5))
    assert moved.time.tolist() == segments.time.tolist()


def test_window_off_gives_the_tiles_of_before(towns):
    targets = TargetSettings(min_kept_support_fraction=0.5)
    plain = RandomTileDataset(towns, tiles_per_epoch=10, grid=GRID, targets=targets, seed=4)
    off = RandomTileDataset(towns, tiles_per_epoch=10, grid=GRID, targets=targets, seed=4, window=RecordingWindow())
    for index in range(10):
        assert_samples_equal(plain[index], off[index])


def test_windowed_tiles_are_sparser_keep_gt_with_evidence_and_repeat(towns):
    targets = TargetSettings(min_kept_support_fraction=0.5)
    window = RecordingWindow(probability=1.0, seconds=(2.0, 6.0))
    kwargs = dict(tiles_per_epoch=30, grid=GRID, targets=targets, keep_fraction=(1.0, 1.0), seed=6)
    cut, again = RandomTileDataset(towns, window=window, **kwargs), RandomTileDataset(towns, window=window, **kwargs)
    whole = RandomTileDataset(towns, **kwargs)
    ratios, dropped = [], 0
    for i in range(30):
        sample, full = cut[i], whole[i]
        assert_samples_equal(sample, again[i])
        assert torch.equal(sample["tile_pose"], full["tile_pose"])  # the same tile, less traffic
        tile = Tile(*sample["tile_pose"].tolist(), **SMALL)
        if len(sample["gt_points"]):
            assert (mask_support(sample["gt_points"].numpy(), sample["mask"].numpy(), tile) >= 0.5).all()
        dropped += len(full["gt_points"]) - len(sample["gt_points"])
        if full["grid"][:6].sum() > 0:
            ratios.append(float(sample["grid"][:6].sum() / full["grid"][:6].sum()))
    assert max(ratios) <= 1.0 + 1e-6 and np.median(ratios) < 0.9
    assert dropped > 0  # lanes the window leaves without evidence lose their GT


def test_quickstart_window_turns_the_window_on(compose_cfg):
    from trailtr_pl.config import build_datamodule, grid_from_config

    cfg = compose_cfg(["experiment=quickstart_window"])
    dm = build_datamodule(cfg, grid_from_config(cfg))
    assert dm.recording_window == RecordingWindow(probability=0.5, seconds=(8.0, 60.0))
    assert not build_datamodule(compose_cfg([]), grid_from_config(compose_cfg([]))).recording_window.active
