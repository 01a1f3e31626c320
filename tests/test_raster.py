from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.ndimage import gaussian_filter

from trailtr_pl.data.raster import (
    Segments,
    accumulate,
    rasterise,
    rasterise_with_mask,
    segments_from_trails,
    yaw_bins,
)
from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import PAPER_GRID


def reference_counts(segments: Segments, tile: Tile, bins: int, min_speed: float = 1.0):
    """Loop over every segment and every cell: centre-in-rectangle test written out by hand."""
    height, width = tile.shape
    r = tile.resolution_m
    counts = np.zeros((bins, height, width))
    speed_sum = np.zeros((height, width))
    c, s = math.cos(tile.theta), math.sin(tile.theta)
    for k in range(len(segments)):
        if segments.speed[k] < min_speed:
            continue
        (ax, ay), (bx, by) = ((c * (px - tile.cx) + s * (py - tile.cy), -s * (px - tile.cx) + c * (py - tile.cy))
                              for px, py in (segments.start[k], segments.end[k]))
        length = math.hypot(bx - ax, by - ay)
        if length == 0:
            continue
        ux, uy = (bx - ax) / length, (by - ay) / length
        phi = math.atan2(by - ay, bx - ax)
        phi = math.pi if phi <= -math.pi else phi
        bin_index = next(j for j in range(bins) if phi <= -math.pi + (j + 1) * 2 * math.pi / bins or j == bins - 1)
        half = max(segments.width[k], r) / 2
        for i in range(height):
            for j in range(width):
                dx = -tile.width_m / 2 + (j + 0.5) * r - ax
                dy = -tile.height_m / 2 + (i + 0.5) * r - ay
                along = dx * ux + dy * uy
                across = dy * ux - dx * uy
                if 0 <= along < length and abs(across) <= half:
                    counts[bin_index, i, j] += 1
                    speed_sum[i, j] += segments.speed[k]
    return counts, speed_sum


def random_segments(rng: np.random.Generator, n: int, extent: float) -> Segments:
    start = rng.uniform(-extent, extent, (n, 2))
    step = rng.uniform(0.05, 3.0, n)
    heading = rng.uniform(-np.pi, np.pi, n)
    end = start + step[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    return Segments(start, end, heading, rng.uniform(0.0, 15.0, n), rng.uniform(0.2, 2.5, n),
                    np.arange(n))


def trail_frame(paths: list[np.ndarray], *, speed: float = 10.0, width: float = 1.8, dt: float = 0.1) -> pd.DataFrame:
    frames = []
    for k, xy in enumerate(paths):
        frames.append(pd.DataFrame({"trail_id": f"t{k:03d}", "t": np.arange(len(xy)) * dt, "x": xy[:, 0],
                                    "y": xy[:, 1], "yaw": np.nan, "speed": speed,
                                    "width": np.float32(width)}))
    return pd.concat(frames, ignore_index=True)


def segment(start, end, *, speed=5.0, width=1.0) -> Segments:
    start, end = np.atleast_2d(np.asarray(start, float)), np.atleast_2d(np.asarray(end, float))
    n = len(start)
    delta = end - start
    return Segments(start, end, np.arctan2(delta[:, 1], delta[:, 0]), np.full(n, speed), np.full(n, width),
                    np.arange(n))


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.9])
def test_counts_match_reference_on_random_segments(theta):
    rng = np.random.default_rng(1)
    tile = Tile(1.0, -0.5, theta, width_m=9.0, height_m=6.0, resolution_m=0.3)
    segs = random_segments(rng, 120, 6.0)
    counts, speed_sum = accumulate(segs, tile, bins=6, min_speed_mps=1.0)
    ref_counts, ref_speed = reference_counts(segs, tile, 6)
    assert ref_counts.sum() > 500
    np.testing.assert_array_equal(counts, ref_counts)
    np.testing.assert_allclose(speed_sum, ref_speed, rtol=1e-5)


@pytest.mark.slow
def test_counts_match_reference_on_many_segments():
    rng = np.random.default_rng(2)
    tile = Tile(0.0, 0.0, 0.3, width_m=18.0, height_m=9.0, resolution_m=0.3)
    segs = random_segments(rng, 400, 11.0)
    np.testing.assert_array_equal(accumulate(segs, tile, bins=8)[0], reference_counts(segs, tile, 8)[0])


def test_bin_edges_pi_minus_pi_boundaries_and_single_bin():
    edges_4 = np.array([-np.pi / 2, 0.0, np.pi / 2, np.pi])
    assert yaw_bins(np.array([np.pi, -np.pi]), 4).tolist() == [3, 3]
    # A yaw exactly on an upper edge belongs to the bin below it (half-open from the left).
    assert yaw_bins(edges_4, 4).tolist() == [0, 1, 2, 3]
    assert yaw_bins(edges_4 + 1e-12, 4).tolist() == [1, 2, 3, 3]
    assert yaw_bins(np.array([-np.pi + 1e-12, 0.0, np.pi]), 1).tolist() == [0, 0, 0]


def test_segment_pointing_to_minus_x_lands_in_last_bin():
    # atan2(-0.0, -1) = -pi, which must count as pi.
    segs = segment([1.0, -0.0], [-1.0, -0.0])
    counts, _ = accumulate(segs, Tile(0.0, 0.0, 0.0, 6.0, 3.0, 0.3), bins=4)
    assert counts[3].sum() > 0 and counts[:3].sum() == 0


def test_straight_trail_counts_one_per_cell_whatever_the_sampling():
    tile = Tile(0.0, 0.0, 0.0, width_m=12.0, height_m=6.0, resolution_m=0.3)
    line = lambda n: np.stack([np.linspace(-8.0, 8.0, n), np.full(n, 0.1)], axis=1)  # noqa: E731
    coarse, _ = accumulate(segments_from_trails(trail_frame([line(5)]))[0], tile, bins=6)
    fine, _ = accumulate(segments_from_trails(trail_frame([line(161)]))[0], tile, bins=6)
    np.testing.assert_array_equal(coarse, fine)
    assert coarse.max() == 1
    # 1.8 m wide footprint at 0.3 m cells: six cell centres across (|y - 0.1| <= 0.9).
    assert coarse.sum(axis=0).sum(axis=0).tolist() == [6.0] * 40


@pytest.mark.parametrize("width, across", [(0.1, 1), (0.8, 3), (1.8, 6), (3.0, 10)])
def test_footprint_width_scales_with_vehicle_width(width, across):
    tile = Tile(0.0, 0.0, 0.0, width_m=6.0, height_m=6.0, resolution_m=0.3)
    # y = 0.05 keeps cell centres (multiples of 0.3 plus 0.15) off the footprint's edges.
    counts, _ = accumulate(segment([-2.0, 0.05], [2.0, 0.05], width=width), tile, bins=1)
    column = counts[0, :, 10]
    assert column.max() == 1
    assert column.sum() == across


def test_narrow_vehicle_hits_a_cell_in_every_row_of_a_diagonal():
    tile = Tile(0.0, 0.0, 0.0, width_m=6.0, height_m=6.0, resolution_m=0.3)
    counts, _ = accumulate(segment([-2.5, -2.4], [2.4, 2.5], width=0.05), tile, bins=1)
    rows_hit = np.flatnonzero(counts[0].sum(axis=1))
    assert np.all(np.diff(rows_hit) == 1) and len(rows_hit) >= 15


def test_rotating_trails_and_tile_together_gives_the_same_grid():
    rng = np.random.default_rng(3)
    segs = random_segments(rng, 300, 20.0)
    segs = Segments(segs.start, segs.end, segs.yaw, np.full(len(segs), 8.0), segs.width, segs.trail)
    tile = Tile(2.0, 1.0, 0.4, width_m=30.0, height_m=15.0, resolution_m=0.3)
    angle, pivot = 1.1, np.array([5.0, -3.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    turn = lambda p: (p - pivot) @ rot.T + pivot  # noqa: E731
    turned = Segments(turn(segs.start), turn(segs.end), segs.yaw + angle, segs.speed, segs.width, segs.trail)
    centre = turn(np.array([tile.cx, tile.cy]))
    turned_tile = Tile(centre[0], centre[1], tile.theta + angle, tile.width_m, tile.height_m, tile.resolution_m)
    a = rasterise(segs, tile, bins=6, sigma=0.0)
    b = rasterise(turned, turned_tile, bins=6, sigma=0.0)
    assert a[:6].sum() > 1000
    # Exact up to rounding of cell centres on footprint edges and yaws on bin edges.
    assert np.mean(a == b) > 0.999
    np.testing.assert_allclose(a[:6].sum(), b[:6].sum(), rtol=1e-3)


def test_speed_channel_is_the_mean_of_covering_segments():
    tile = Tile(0.0, 0.0, 0.0, width_m=6.0, height_m=6.0, resolution_m=0.3)
    segs = Segments(np.array([[-2.0, 0.05], [0.05, -2.0]]), np.array([[2.0, 0.05], [0.05, 2.0]]),
                    np.zeros(2), np.array([4.0, 10.0]), np.array([1.0, 1.0]), np.arange(2))
    grid = rasterise(segs, tile, bins=4, sigma=0.0)
    speed = grid[4]
    crossing = (grid[:4].sum(axis=0) == 2)
    assert crossing.sum() == 9
    np.testing.assert_allclose(speed[crossing], 7.0)
    # With 4 bins yaw 0 falls in bin 1 (-pi/2, 0] and yaw pi/2 in bin 2 (0, pi/2].
    only_first = (grid[1] == 1) & (grid[2] == 0)
    only_second = (grid[1] == 0) & (grid[2] == 1)
    assert only_first.sum() > 0 and only_second.sum() > 0
    np.testing.assert_allclose(speed[only_first], 4.0)
    np.testing.assert_allclose(speed[only_second], 10.0)
    assert np.all(speed[grid[:4].sum(axis=0) == 0] == 0)


def test_stationary_segments_are_skipped():
    tile = Tile(0.0, 0.0, 0.0, width_m=6.0, height_m=6.0, resolution_m=0.3)
    assert accumulate(segment([-2.0, 0.0], [2.0, 0.0], speed=0.5), tile, min_speed_mps=1.0)[0].sum() == 0
    assert accumulate(segment([-2.0, 0.0], [2.0, 0.0], speed=1.5), tile, min_speed_mps=1.0)[0].sum() > 0


def test_segments_never_join_two_trails():
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[10.0, 10.0], [11.0, 10.0]])
    segs, ids = segments_from_trails(trail_frame([a, b]))
    assert len(segs) == 2 and list(ids) == ["t000", "t001"]
    np.testing.assert_array_equal(segs.start, [[0.0, 0.0], [10.0, 10.0]])
    np.testing.assert_array_equal(segs.trail, [0, 1])


def test_smoothing_conserves_mass_away_from_the_border_and_speed_stays_a_mean():
    tile = Tile(0.0, 0.0, 0.0, width_m=12.0, height_m=12.0, resolution_m=0.3)
    segs = segment([-3.0, 0.05], [3.0, 0.05], speed=6.0)
    raw = rasterise(segs, tile, bins=6, sigma=0.0)
    smooth, mask = rasterise_with_mask(segs, tile, bins=6, sigma=2.0)
    np.testing.assert_allclose(smooth[:6].sum(), raw[:6].sum(), rtol=1e-4)
    supported = smooth[:6].sum(axis=0) > 1e-3
    np.testing.assert_allclose(smooth[6][supported], 6.0, rtol=1e-4)
    raw_mask = raw[:6].sum(axis=0) > 0
    assert mask[raw_mask].all() and mask.sum() > raw_mask.sum()


def test_log1p_normalises_counts_only():
    tile = Tile(0.0, 0.0, 0.0, width_m=6.0, height_m=6.0, resolution_m=0.3)
    segs = segment([[-2.0, 0.05], [-2.0, 0.05]], [[2.0, 0.05], [2.0, 0.05]], speed=5.0)
    raw = rasterise(segs, tile, bins=2, sigma=1.0)
    logged = rasterise(segs, tile, bins=2, sigma=1.0, normalise="log1p")
    np.testing.assert_allclose(logged[:2], np.log1p(raw[:2]), rtol=1e-6)
    np.testing.assert_array_equal(logged[2], raw[2])
    np.testing.assert_allclose(raw[:2], gaussian_filter(rasterise(segs, tile, bins=2, sigma=0.0)[:2],
                                                         (0, 1.0, 1.0), mode="constant"), rtol=1e-5)


def test_channel_count_follows_settings():
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0, 0.0)
    segs = segment([-2.0, 0.0], [2.0, 0.0])
    assert rasterise(segs, tile, bins=6, speed_channel=True).shape == (7, 100, 200)
    assert rasterise(segs, tile, bins=4, speed_channel=False).shape == (4, 100, 200)
    assert rasterise(segs.take(np.zeros(1, bool)), tile).sum() == 0
