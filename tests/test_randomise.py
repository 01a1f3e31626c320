"""Domain randomisation of the augmented training tiles (issue 15, item 2): geometry against a slow
reference, distributions of the sampled parameters, determinism, and off = the tiles of before."""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np
import pytest
import torch
from scipy import stats
from torch.utils.data import DataLoader

from helpers import assert_samples_equal, two_small_towns
from trailtr_pl.data.collate import collate_tiles
from trailtr_pl.data.dataset import (
    RandomTileDataset,
    TargetSettings,
    _targets,
    mask_support,
    sample_seed,
)
from trailtr_pl.data.randomise import (
    TrailRandomisation,
    lateral_displacement,
    randomise_segments,
    sample_keep_fraction,
    sample_trail_parameters,
    trail_vertices,
    turn_cut_shift,
)
from trailtr_pl.data.raster import RasterSettings, rasterise_with_mask, segments_from_trails
from trailtr_pl.data.tiles import Tile, sample_tile
from trailtr_pl.format import make_trails
from trailtr_pl.grid import GridSpec
from trailtr_pl.synthetic import road_grid_dataset

GRID = GridSpec(tile_width_m=30.0, tile_height_m=15.0, resolution_m=0.5, bins=6, speed_channel=True, sigma=1.0)
SMALL = dict(width_m=30.0, height_m=15.0, resolution_m=0.5)
# The ranges of conf/experiment/quickstart_dr.yaml.
DR = TrailRandomisation(lateral_offset_mean_m=-0.3, lateral_offset_std_m=0.7, wander_amplitude_m=(0.0, 0.5),
                        wander_wavelength_m=(30.0, 150.0), max_lateral_m=2.0, position_jitter_m=(0.0, 0.3),
                        yaw_noise_deg=(0.0, 3.0))
LATERAL = replace(DR, position_jitter_m=(0.0, 0.0), yaw_noise_deg=(0.0, 0.0))


@pytest.fixture(scope="module")
def towns():
    return two_small_towns()


# --- geometry against a slow reference --------------------------------------------------------------

def reference_displaced(xy: np.ndarray, offset: float, amplitude: float, wavelength: float, phase: float,
                        max_lateral: float, sign: float = 1.0) -> np.ndarray:
    """One trail's points moved sideways, one point at a time (arc length, bisector normal, shift)."""
    out = np.empty_like(xy)
    arc = 0.0
    for i in range(len(xy)):
        if i > 0:
            arc += float(np.hypot(*(xy[i] - xy[i - 1])))
        before = xy[i] - xy[i - 1] if i > 0 else None
        after = xy[i + 1] - xy[i] if i + 1 < len(xy) else None
        units = [v / np.hypot(*v) for v in (before, after) if v is not None]
        tangent = units[0] + units[1] if len(units) == 2 else units[0]
        tangent = tangent / np.hypot(*tangent)
        normal = np.array([tangent[1], -tangent[0]])
        shift = offset + amplitude * np.sin(2 * np.pi * arc / wavelength + phase)
        shift = min(max(shift, -max_lateral), max_lateral)
        out[i] = xy[i] + sign * shift * normal
    return out


@pytest.mark.parametrize("lefthand", [False, True])
def test_lateral_displacement_matches_a_point_by_point_reference(lefthand):
    meta, frame, _ = road_grid_dataset(np.random.default_rng(5), blocks=2, block_m=60.0, trails=12, dt=0.2)
    segments, trail_ids = segments_from_trails(frame, min_speed_mps=1.0)
    assert len(segments) == len(frame) - frame["trail_id"].nunique()  # every segment moves: one polyline each
    vertices = trail_vertices(segments)
    index = np.arange(len(segments))
    moved = randomise_segments(segments, vertices, index, np.random.default_rng(9), LATERAL, lefthand=lefthand)
    params = sample_trail_parameters(np.random.default_rng(9), len(trail_ids), LATERAL)  # the same draws
    for k, trail_id in enumerate(trail_ids):
        xy = frame.loc[frame["trail_id"] == trail_id, ["x", "y"]].to_numpy(np.float64)
        expected = reference_displaced(xy, params.offset_m[k], params.amplitude_m[k], params.wavelength_m[k],
                                       params.phase[k], LATERAL.max_lateral_m, -1.0 if lefthand else 1.0)
        mine = segments.trail == k
        np.testing.assert_allclose(moved.start[mine], expected[:-1], atol=1e-9)
        np.testing.assert_allclose(moved.end[mine], expected[1:], atol=1e-9)
    assert np.abs(moved.start - segments.start).max() > 0.5  # something moved


def test_shared_points_stay_shared_across_gaps_and_stops():
    # One trail: drives, stops (slow segments dropped), drives on; a second trail after it.
    t = np.arange(30) * 0.5
    x = np.concatenate([np.arange(10) * 4.0, 36.0 + np.arange(1, 11) * 0.01, 36.1 + np.arange(1, 11) * 4.0])
    speed = np.where((np.arange(30) >= 10) & (np.arange(30) < 20), 0.0, 8.0)
    a = make_trails(trail_id="a", t=t, x=x, y=0.05 * x ** 1.2, speed=speed, width=1.8)
    b = make_trails(trail_id="b", t=t[:8], x=np.arange(8) * 4.0, y=np.full(8, 10.0), speed=8.0, width=1.8)
    import pandas as pd

    segments, _ = segments_from_trails(pd.concat([a, b], ignore_index=True), min_speed_mps=1.0)
    vertices = trail_vertices(segments)
    joined = (segments.trail[1:] == segments.trail[:-1]) & np.all(segments.start[1:] == segments.end[:-1], axis=1)
    assert (~joined).sum() == 2  # the stop and the new trail
    np.testing.assert_array_equal(vertices.start_id[1:][joined], vertices.end_id[:-1][joined])
    assert np.all(vertices.arc_m[vertices.end_id] > vertices.arc_m[vertices.start_id])
    np.testing.assert_allclose(np.hypot(*vertices.normal.T), 1.0)
    moved = randomise_segments(segments, vertices, np.arange(len(segments)), np.random.default_rng(0), DR)
    assert np.array_equal(moved.start[1:][joined], moved.end[:-1][joined])
    assert np.all(moved.trail == segments.trail) and np.all(moved.speed == segments.speed)


def test_displacement_is_clipped_and_a_subset_moves_like_the_whole():
    arc = np.linspace(0, 500, 2001)
    ones = np.ones_like(arc)
    shift = lateral_displacement(arc, 1.8 * ones, 0.5 * ones, 60.0 * ones, 0.0 * ones, 2.0)
    assert shift.max() == 2.0 and shift.min() == pytest.approx(1.3, abs=1e-3)
    meta, frame, _ = road_grid_dataset(np.random.default_rng(2), blocks=2, block_m=60.0, trails=10, dt=0.2)
    segments, _ = segments_from_trails(frame, min_speed_mps=1.0)
    vertices = trail_vertices(segments)
    subset = np.flatnonzero(segments.trail == 3)
    whole = randomise_segments(segments, vertices, subset, np.random.default_rng(4), LATERAL)
    alone = randomise_segments(segments.take(subset), trail_vertices(segments.take(subset)), np.arange(len(subset)),
                               np.random.default_rng(4), LATERAL)
    np.testing.assert_allclose(whole.start, alone.start, atol=1e-9)


def reference_turn_rate(xy: np.ndarray, window_m: float) -> np.ndarray:
    """One trail's heading change per metre at each point, one point at a time: the unwrapped heading
    of travel (bisector at inner points) between the last point >= window/2 behind and the first
    >= window/2 ahead (the ends where there is none), over their arc distance."""
    n = len(xy)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    heading = []
    for i in range(n):
        before = xy[i] - xy[i - 1] if i > 0 else None
        after = xy[i + 1] - xy[i] if i + 1 < n else None
        units = [v / np.hypot(*v) for v in (before, after) if v is not None]
        tangent = units[0] + units[1] if len(units) == 2 else units[0]
        heading.append(float(np.arctan2(tangent[1], tangent[0])))
    unwrapped = [heading[0]]
    for i in range(1, n):
        step = (heading[i] - heading[i - 1] + np.pi) % (2 * np.pi) - np.pi
        unwrapped.append(unwrapped[-1] + step)
    rate = np.zeros(n)
    for i in range(n):
        behind = max([j for j in range(n) if arc[j] <= arc[i] - window_m / 2], default=0)
        ahead = min([j for j in range(n) if arc[j] >= arc[i] + window_m / 2], default=n - 1)
        if arc[ahead] - arc[behind] > 1e-9:
            rate[i] = (unwrapped[ahead] - unwrapped[behind]) / (arc[ahead] - arc[behind])
    return rate


def test_turn_rate_matches_a_point_by_point_reference():
    meta, frame, _ = road_grid_dataset(np.random.default_rng(6), blocks=2, block_m=60.0, trails=12, dt=0.2)
    segments, trail_ids = segments_from_trails(frame, min_speed_mps=1.0)
    vertices = trail_vertices(segments)
    assert np.abs(vertices.turn_per_m).max() > 0.02  # the trails turn at junctions
    for k, trail_id in enumerate(trail_ids):
        xy = frame.loc[frame["trail_id"] == trail_id, ["x", "y"]].to_numpy(np.float64)
        ids = np.unique(np.concatenate([vertices.start_id[segments.trail == k], vertices.end_id[segments.trail == k]]))
        np.testing.assert_allclose(vertices.turn_per_m[ids], reference_turn_rate(xy, 10.0), atol=1e-9)
        assert np.all(vertices.trail_first[ids] == ids[0]) and np.all(vertices.trail_last[ids] == ids[-1])


def quarter_turn_trail(trail_id: str, left: bool, radius_m: float = 10.0, y0: float = 0.0):
    """40 m east, a quarter circle of ``radius_m`` to the left (north) or right (south), 40 m on; 0.5 m apart."""
    straight = np.arange(0.0, 40.0, 0.5)
    angle = np.arange(0.0, np.pi / 2, 0.5 / radius_m)
    turn = 1.0 if left else -1.0
    arc_x = 40.0 + radius_m * np.sin(angle)
    arc_y = turn * radius_m * (1 - np.cos(angle))
    out_y = turn * (radius_m + np.arange(0.0, 40.0, 0.5))
    x = np.concatenate([straight, arc_x, np.full(len(out_y), 40.0 + radius_m)])
    y = y0 + np.concatenate([np.zeros(len(straight)), arc_y, out_y])
    return make_trails(trail_id=trail_id, t=np.arange(len(x)) * 0.1, x=x, y=y, speed=5.0, width=1.8)


@pytest.mark.parametrize("lefthand", [False, True])
def test_turn_cut_moves_turns_across_traffic_to_their_inside_only(lefthand):
    import pandas as pd

    trails = pd.concat([quarter_turn_trail("left", True), quarter_turn_trail("right", False, y0=100.0)],
                       ignore_index=True)
    segments, trail_ids = segments_from_trails(trails, min_speed_mps=1.0)
    cut = TrailRandomisation(turn_cut_m=(1.2, 1.2), max_lateral_m=3.0)
    assert cut.lateral and cut.active and not cut.jitter
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)),
                               np.random.default_rng(0), cut, lefthand=lefthand)
    across = "right" if lefthand else "left"  # the turn that crosses the opposing traffic
    centre = np.array([40.0, 10.0]) if across == "left" else np.array([40.0, 90.0])  # its circle's centre
    for k, name in enumerate(trail_ids):
        mine = segments.trail == k
        before, after = segments.start[mine], moved.start[mine]
        shift = np.hypot(*(after - before).T)
        on_arc = (before[:, 0] > 41.0) & (np.abs(before[:, 1] - (0.0 if name == "left" else 100.0)) < 9.0) \
            & (before[:, 0] < 49.0)
        far = (before[:, 0] < 30.0) | (np.abs(before[:, 1] - (0.0 if name == "left" else 100.0)) > 20.0)
        if name == across:
            # Radius 10 m is sharper than turn_cut_radius_m (20 m): the full 1.2 m towards the centre.
            np.testing.assert_allclose(shift[on_arc], 1.2, atol=1e-6)
            inward = np.hypot(*(before[on_arc] - centre).T) - np.hypot(*(after[on_arc] - centre).T)
            np.testing.assert_allclose(inward, 1.2, atol=1e-6)
            np.testing.assert_allclose(shift[far], 0.0, atol=1e-12)
        else:
            np.testing.assert_allclose(shift, 0.0, atol=1e-12)


def test_negative_turn_cut_takes_the_turn_wide():
    segments, _ = segments_from_trails(quarter_turn_trail("left", True), min_speed_mps=1.0)
    wide = TrailRandomisation(turn_cut_m=(-0.8, -0.8), max_lateral_m=3.0)
    assert wide.turn_cut and wide.lateral
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)), np.random.default_rng(0),
                               wide)
    before, after = segments.start, moved.start
    on_arc = (before[:, 0] > 41.0) & (before[:, 1] < 9.0) & (before[:, 0] < 49.0)
    centre = np.array([40.0, 10.0])
    # Away from the circle's centre, i.e. towards the kerb, by the full 0.8 m (radius 10 m < 20 m).
    outward = np.hypot(*(after[on_arc] - centre).T) - np.hypot(*(before[on_arc] - centre).T)
    np.testing.assert_allclose(outward, 0.8, atol=1e-6)
    np.testing.assert_allclose(turn_cut_shift(np.array([-0.1, 0.05]), np.array([-1.0, -1.0]), 20.0), [0.0, 1.0])


def test_turn_cut_scales_with_the_turn_rate_below_the_radius():
    rate = np.array([-0.2, 0.0, 0.01, 0.025, 0.05, 0.5])
    np.testing.assert_allclose(turn_cut_shift(rate, np.full(6, 1.0), 20.0), [0.0, 0.0, -0.2, -0.5, -1.0, -1.0])
    segments, _ = segments_from_trails(quarter_turn_trail("wide", True, radius_m=40.0), min_speed_mps=1.0)
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)), np.random.default_rng(0),
                               TrailRandomisation(turn_cut_m=(1.0, 1.0)))
    middle = np.argmin(np.hypot(*(segments.start - [40 + 40 * np.sin(np.pi / 4), 40 * (1 - np.cos(np.pi / 4))]).T))
    # A 40 m radius turns at half the full-cut rate: half the cut.
    assert np.hypot(*(moved.start[middle] - segments.start[middle])) == pytest.approx(0.5, abs=1e-3)


# --- distributions of the sampled parameters -------------------------------------------------------

def test_keep_fraction_distributions():
    rng = np.random.default_rng(0)
    log = np.array([sample_keep_fraction(rng, 0.05, 1.0, "log") for _ in range(20000)])
    assert log.min() >= 0.05 and log.max() <= 1.0
    assert stats.kstest(log, stats.loguniform(0.05, 1.0).cdf).pvalue > 0.01
    assert np.median(log) == pytest.approx(np.sqrt(0.05), rel=0.05)
    uniform = np.array([sample_keep_fraction(rng, 0.3, 1.0) for _ in range(20000)])
    assert stats.kstest(uniform, stats.uniform(0.3, 0.7).cdf).pvalue > 0.01
    assert sample_keep_fraction(np.random.default_rng(7), 0.3, 1.0) == float(np.random.default_rng(7).uniform(0.3, 1.0))
    with pytest.raises(ValueError):
        sample_keep_fraction(rng, 0.3, 1.0, "cubic")


def test_trail_parameter_distributions():
    params = sample_trail_parameters(np.random.default_rng(1), 50000, DR)
    assert params.offset_m.mean() == pytest.approx(-0.3, abs=0.02)
    assert params.offset_m.std() == pytest.approx(0.7, rel=0.02)
    assert stats.kstest(params.amplitude_m, stats.uniform(0.0, 0.5).cdf).pvalue > 0.01
    assert stats.kstest(params.wavelength_m, stats.loguniform(30.0, 150.0).cdf).pvalue > 0.01
    assert stats.kstest(params.phase, stats.uniform(0.0, 2 * np.pi).cdf).pvalue > 0.01
    assert stats.kstest(params.jitter_m, stats.uniform(0.0, 0.3).cdf).pvalue > 0.01
    assert stats.kstest(np.rad2deg(params.yaw_noise_rad), stats.uniform(0.0, 3.0).cdf).pvalue > 0.01
    off = sample_trail_parameters(np.random.default_rng(1), 10, TrailRandomisation())
    assert not np.any(off.offset_m) and not np.any(off.jitter_m) and not np.any(off.yaw_noise_rad)
    assert not np.any(params.turn_cut_m) and not np.any(off.turn_cut_m)
    cut = replace(DR, turn_cut_m=(0.0, 1.5))
    with_cut = sample_trail_parameters(np.random.default_rng(1), 50000, cut)
    assert stats.kstest(with_cut.turn_cut_m, stats.uniform(0.0, 1.5).cdf).pvalue > 0.01
    signed = sample_trail_parameters(np.random.default_rng(1), 50000, replace(DR, turn_cut_m=(-1.0, 2.0)))
    assert stats.kstest(signed.turn_cut_m, stats.uniform(-1.0, 3.0).cdf).pvalue > 0.01
    # The cut is drawn last: every other draw is that of the same settings without it.
    np.testing.assert_array_equal(with_cut.offset_m, params.offset_m)
    np.testing.assert_array_equal(with_cut.yaw_noise_rad, params.yaw_noise_rad)


def test_applied_noise_has_the_sampled_spread():
    """Per trail, the jitter and yaw noise that reach the segments have the std drawn for that trail."""
    meta, frame, _ = road_grid_dataset(np.random.default_rng(3), blocks=3, block_m=80.0, trails=40, dt=0.1)
    segments, trail_ids = segments_from_trails(frame, min_speed_mps=1.0)
    settings = TrailRandomisation(position_jitter_m=(0.1, 0.4), yaw_noise_deg=(1.0, 7.0))
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)),
                               np.random.default_rng(8), settings)
    params = sample_trail_parameters(np.random.default_rng(8), len(trail_ids), settings)
    for k in range(len(trail_ids)):
        mine = segments.trail == k
        if mine.sum() < 200:
            continue
        jitter = (moved.start - segments.start)[mine]
        assert jitter.std() == pytest.approx(params.jitter_m[k], rel=0.15)
        assert (moved.yaw - segments.yaw)[mine].std() == pytest.approx(params.yaw_noise_rad[k], rel=0.15)


def test_lateral_shift_statistics_on_straight_trails():
    """Moving points of straight eastbound trails: the sideways shift has the configured mean and spread."""
    rows = []
    for k in range(400):
        x = np.arange(0.0, 200.0, 4.0)
        rows.append(make_trails(trail_id=f"t{k:03d}", t=np.arange(len(x)) * 0.5, x=x, y=np.full(len(x), 5.0 * k),
                                speed=8.0, width=1.8))
    import pandas as pd

    segments, _ = segments_from_trails(pd.concat(rows, ignore_index=True), min_speed_mps=1.0)
    moved = randomise_segments(segments, trail_vertices(segments), np.arange(len(segments)),
                               np.random.default_rng(0), LATERAL)
    kerb = -(moved.start[:, 1] - segments.start[:, 1])  # right of an eastbound trail is -y
    np.testing.assert_allclose(moved.start[:, 0], segments.start[:, 0], atol=1e-9)  # only sideways
    assert kerb.mean() == pytest.approx(-0.3, abs=0.1)
    # offset std 0.7 and a wander of mean square 0.5^2 / 6 (clipped at 2 m): about 0.73 m together
    assert kerb.std() == pytest.approx(np.sqrt(0.7 ** 2 + 0.5 ** 2 / 6), rel=0.1)
    assert np.abs(kerb).max() <= 2.0


# --- datasets: off = before, determinism, GT evidence ----------------------------------------------

def before_sample(source, grid: GridSpec, targets: TargetSettings, keep_fraction, seed: int, epoch: int, item: int):
    """``RandomTileDataset.__getitem__`` of a single dataset as it was before domain randomisation."""
    rng = np.random.default_rng(sample_seed(seed, epoch, item))
    rng.choice(1, p=np.ones(1))
    tile = sample_tile(rng, area=source.area, width_m=grid.tile_width_m, height_m=grid.tile_height_m,
                       resolution_m=grid.resolution_m, rotate=True)
    keep = float(rng.uniform(*keep_fraction))
    segments = source.segments.take(source.index.query(tile))
    if len(segments):
        trails = np.unique(segments.trail)
        kept = rng.choice(trails, size=max(1, int(round(keep * len(trails)))), replace=False)
        segments = segments.take(np.isin(segments.trail, kept))
    raster, mask = rasterise_with_mask(segments, tile, **asdict(RasterSettings.of_grid(grid)))
    points, norm, truncated = _targets(source, tile, targets, grid.num_points)
    if targets.min_kept_support_fraction is not None and len(points):
        ok = mask_support(points, mask, tile) >= targets.min_kept_support_fraction
        points, norm = points[ok], norm[ok]
    return raster, mask, points, norm, truncated


@pytest.mark.parametrize("support", [None, 0.5])
def test_switches_off_give_the_tiles_of_before(towns, support):
    targets = TargetSettings(min_kept_support_fraction=support)
    plain = RandomTileDataset(towns[:1], tiles_per_epoch=12, grid=GRID, targets=targets, seed=2)
    off = RandomTileDataset(towns[:1], tiles_per_epoch=12, grid=GRID, targets=targets, seed=2,
                            keep_scale="uniform", randomise=TrailRandomisation())
    for index in range(24):
        sample = plain[index]
        assert_samples_equal(sample, off[index])
        raster, mask, points, norm, truncated = before_sample(towns[0], GRID, targets, (0.3, 1.0), 2, *divmod(index, 12))
        assert sample["grid"].numpy().tobytes() == raster.tobytes()
        assert sample["mask"].numpy().tobytes() == mask.tobytes()
        assert sample["gt_points"].numpy().tobytes() == points.tobytes()
        assert sample["gt_points_norm"].numpy().tobytes() == norm.tobytes()
        assert sample["gt_truncated"] == truncated


def test_randomised_samples_depend_only_on_seed_epoch_and_index(towns):
    kwargs = dict(tiles_per_epoch=8, grid=GRID, seed=3, keep_fraction=(0.05, 1.0), keep_scale="log", randomise=DR)
    ds, again = RandomTileDataset(towns, **kwargs), RandomTileDataset(towns, **kwargs)
    plain = RandomTileDataset(towns, tiles_per_epoch=8, grid=GRID, seed=3)
    for i in (0, 5):
        assert_samples_equal(ds[i], again[i])
        assert_samples_equal(ds[i], ds[i])
        assert torch.equal(ds[i]["tile_pose"], plain[i]["tile_pose"])  # same tiles, other trails
    later = ds[13]
    ds.set_epoch(1)
    assert_samples_equal(ds[5], later)
    ds.set_epoch(0)
    differs = [not torch.equal(ds[i]["grid"], plain[i]["grid"]) for i in range(8)]
    assert all(differs)


def test_randomised_batches_do_not_depend_on_loader_workers(towns):
    ds = RandomTileDataset(towns, tiles_per_epoch=6, grid=GRID, seed=1, keep_fraction=(0.05, 1.0), keep_scale="log",
                           randomise=DR)
    batches = [list(DataLoader(ds, batch_size=3, num_workers=w, collate_fn=collate_tiles)) for w in (0, 2)]
    for a, b in zip(*batches, strict=True):
        assert torch.equal(a["grid"], b["grid"]) and torch.equal(a["mask"], b["mask"])


def test_randomised_tiles_keep_gt_with_evidence_and_span_sparse_tiles(towns):
    targets = TargetSettings(min_kept_support_fraction=0.5)
    ds = RandomTileDataset(towns[:1], tiles_per_epoch=40, grid=GRID, targets=targets, keep_fraction=(0.05, 1.0),
                           keep_scale="log", randomise=DR, seed=5)
    full = RandomTileDataset(towns[:1], tiles_per_epoch=40, grid=GRID, keep_fraction=(1.0, 1.0), seed=5)
    ratios = []
    for i in range(40):
        sample = ds[i]
        tile = Tile(*sample["tile_pose"].tolist(), **SMALL)
        if len(sample["gt_points"]):
            assert (mask_support(sample["gt_points"].numpy(), sample["mask"].numpy(), tile) >= 0.5).all()
        dense = full[i]["grid"][:6].sum()
        if dense > 0:
            ratios.append(float(sample["grid"][:6].sum() / dense))
    # Log-uniform in [0.05, 1]: about half the tiles keep under a quarter of the trail mass.
    assert np.median(ratios) < 0.4 and min(ratios) < 0.15


def test_datamodule_takes_the_switches_and_validates_them(tmp_path):
    from trailtr_pl.data.datamodule import TrailDataModule

    dm = TrailDataModule(grid=GRID, keep_fraction_scale="log", trail_randomisation={"lateral_offset_std_m": 0.5,
                                                                                    "wander_amplitude_m": [0, 0.3]})
    assert dm.trail_randomisation.lateral and dm.trail_randomisation.wander_amplitude_m == (0.0, 0.3)
    assert not TrailDataModule(grid=GRID).trail_randomisation.active
    with pytest.raises(ValueError, match="keep_fraction_scale"):
        TrailDataModule(grid=GRID, keep_fraction_scale="square")
    with pytest.raises(ValueError, match="unknown"):
        TrailDataModule(grid=GRID, trail_randomisation={"lateral_ofset_std_m": 0.5})
    with pytest.raises(ValueError, match="position_jitter_m"):
        TrailRandomisation(position_jitter_m=(0.3, 0.1))
    with pytest.raises(ValueError, match="turn_cut_m"):
        TrailRandomisation(turn_cut_m=(1.0, 0.5))
    for bad in [(float("nan"), 1.0), (0.0, float("inf")), (-float("inf"), 0.0)]:
        with pytest.raises(ValueError, match="turn_cut_m must satisfy min <= max, both finite"):
            TrailRandomisation(turn_cut_m=bad)
    assert TrailRandomisation(turn_cut_m=(-1.0, 0.0)).turn_cut and not TrailRandomisation().turn_cut
    with pytest.raises(ValueError, match="turn_cut_radius_m"):
        TrailRandomisation(turn_cut_m=(0.0, 1.0), turn_cut_radius_m=0.0)


def test_quickstart_coverage_is_the_window_recipe_with_trail_randomisation_on_the_rate_towns(compose_cfg):
    from trailtr_pl.config import build_datamodule, grid_from_config

    cfg = compose_cfg(["experiment=quickstart_coverage"])
    window = compose_cfg(["experiment=quickstart_window"])
    assert cfg.dataset.name == "sim_organic_plus_wide_scenes_rates"
    dm, window_dm = (build_datamodule(c, grid_from_config(c)) for c in (cfg, window))
    # The window recipe's sampling of tiles, with the quickstart's keep fraction, not quickstart_dr's sparse one.
    assert dm.recording_window == window_dm.recording_window and dm.recording_window.probability == 0.5
    assert (dm.keep_fraction, dm.keep_fraction_scale) == ((0.3, 1.0), "uniform")
    # quickstart_dr's ranges except the two measured on the 10 Hz towns.
    assert dm.trail_randomisation == replace(DR, position_jitter_m=(0.0, 0.1), lateral_offset_std_m=0.9)
    assert cfg.trainer.max_epochs == window.trainer.max_epochs and cfg.module == window.module


def test_quickstart_turn_cut_is_the_coverage_recipe_on_sim_coverage_with_the_cut(compose_cfg):
    from trailtr_pl.config import build_datamodule, grid_from_config

    cfg = compose_cfg(["experiment=quickstart_turn_cut"])
    coverage = compose_cfg(["experiment=quickstart_coverage", "dataset=sim_coverage"])
    assert cfg.dataset == coverage.dataset and cfg.dataset.name == "sim_coverage"
    dm, coverage_dm = (build_datamodule(c, grid_from_config(c)) for c in (cfg, coverage))
    assert dm.trail_randomisation == replace(coverage_dm.trail_randomisation, turn_cut_m=(0.0, 2.0),
                                             max_lateral_m=2.5)
    assert not coverage_dm.trail_randomisation.turn_cut and dm.trail_randomisation.turn_cut_radius_m == 20.0
    assert cfg.trainer == coverage.trainer and cfg.module == coverage.module and cfg.model == coverage.model


def test_quickstart_dr_turns_the_switches_on(compose_cfg):
    from trailtr_pl.config import build_datamodule, grid_from_config

    cfg = compose_cfg(["experiment=quickstart_dr"])
    dm = build_datamodule(cfg, grid_from_config(cfg))
    assert dm.keep_fraction == (0.05, 1.0) and dm.keep_fraction_scale == "log"
    assert dm.trail_randomisation == DR
    default = build_datamodule(compose_cfg([]), grid_from_config(compose_cfg([])))
    assert default.keep_fraction_scale == "uniform" and not default.trail_randomisation.active
