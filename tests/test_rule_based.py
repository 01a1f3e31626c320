from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from trailtr_pl.data.raster import rasterise, segments_from_trails
from trailtr_pl.data.tiles import Tile
from trailtr_pl.geometry import clip_polylines_to_rect, resample_polylines
from trailtr_pl.grid import PAPER_GRID, GridSpec
from trailtr_pl.metrics.functional import chamfer_distance, mean_tangent_cosine
from trailtr_pl.model.postprocess import predictions_in_metres
from trailtr_pl.model.rule_based import RuleBasedExtractor, link_lines
from trailtr_pl.model.skeleton_trace import skeleton_paths
from trailtr_pl.model.trailtr import TrailTR

CONF = Path(__file__).resolve().parents[1] / "conf"
BINS = 6
M = 20
LANE_OFFSET_M = 1.75
PASSES = 3  # vehicles per lane


def trail_table(polylines: list[np.ndarray], *, speed: float = 10.0) -> pd.DataFrame:
    """One trail per (K, 2) world polyline, in the format's columns."""
    frames = [pd.DataFrame({"trail_id": f"t{i:03d}", "t": np.arange(len(p), dtype=np.float64),
                            "x": p[:, 0], "y": p[:, 1], "yaw": np.nan, "speed": speed,
                            "width": np.float32(1.8), "length": np.float32(4.5), "kind": "object",
                            "category": "car", "recording": "r0"})
              for i, p in enumerate(polylines)]
    return pd.concat(frames, ignore_index=True)


def grid_of(polylines: list[np.ndarray], tile: Tile, *, speed_channel: bool = True) -> torch.Tensor:
    """(1, C, H, W) trail grid of the tile, rasterised by the real rasteriser (sigma 2 cells)."""
    segments, _ = segments_from_trails(trail_table([p for p in polylines for _ in range(PASSES)]))
    grid = rasterise(segments, tile, bins=BINS, speed_channel=speed_channel, sigma=2.0)
    return torch.from_numpy(grid)[None]


def extractor(speed_channel: bool = True, **kwargs) -> RuleBasedExtractor:
    grid = GridSpec(bins=BINS, speed_channel=speed_channel, num_points=M)
    return RuleBasedExtractor(**({"grid": grid, "density_threshold": 0.5, "min_length_m": 3.0, "max_lines": 10}
                                 | kwargs))


def predicted_lines(net: RuleBasedExtractor, grid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Lines (N, m, 2) in tile metres and scores (N,) of the only tile, via the LightningModule's path."""
    pred = predictions_in_metres(net(grid), net.grid)[0]
    return pred["lines"].double(), pred["scores"].double()


def truth_in_tile(world_line: np.ndarray, tile: Tile) -> torch.Tensor:
    """(1, 100, 2) tile-frame truth: the world polyline clipped to the tile, densely resampled."""
    local = tile.world_to_tile(world_line)
    pieces = clip_polylines_to_rect([local], xmin=-tile.width_m / 2, ymin=-tile.height_m / 2,
                                    xmax=tile.width_m / 2, ymax=tile.height_m / 2)
    assert len(pieces.points) == 1
    return torch.from_numpy(resample_polylines(pieces.points, 100))


def best_match(lines: torch.Tensor, truth: torch.Tensor) -> tuple[float, float]:
    """Chamfer distance (m) and mean tangent cosine of the predicted line closest to the truth."""
    dense = torch.from_numpy(resample_polylines(list(lines.numpy()), truth.shape[1]))
    distances = chamfer_distance(dense, truth.expand(len(dense), -1, -1))
    best = int(distances.argmin())
    cosine = mean_tangent_cosine(dense[best:best + 1], truth)
    return float(distances[best]), float(cosine[0])


def two_way_road(direction_deg: float, length_m: float = 120.0) -> tuple[np.ndarray, np.ndarray]:
    """World polylines of the two lanes of a road through the origin, right-hand traffic."""
    heading = np.radians(direction_deg)
    along = np.array([np.cos(heading), np.sin(heading)])
    left = np.array([-along[1], along[0]])
    s = np.linspace(-length_m / 2, length_m / 2, 241)[:, None]
    forward = s * along + LANE_OFFSET_M * left
    backward = (s * along - LANE_OFFSET_M * left)[::-1]
    return forward, backward


@pytest.mark.parametrize(("tile_theta_deg", "road_deg"), [(0.0, 0.0), (-45.0, 0.0), (0.0, 45.0), (30.0, 100.0)])
def test_two_way_road_gives_two_opposite_centerlines(tile_theta_deg: float, road_deg: float) -> None:
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0, np.radians(tile_theta_deg))
    forward, backward = two_way_road(road_deg)
    lines, scores = predicted_lines(extractor(), grid_of([forward, backward], tile))

    assert len(lines) == 2
    assert torch.all((scores > 0) & (scores < 1))
    for truth_world in (forward, backward):
        distance, cosine = best_match(lines, truth_in_tile(truth_world, tile))
        assert distance < 0.5
        assert cosine > 0.95


def test_rotated_road_lines_fall_in_their_direction_bins() -> None:
    """A road along 45 degrees in the tile frame: each line heads along its lane, never against it."""
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0, 0.0)
    forward, backward = two_way_road(45.0)
    lines, _ = predicted_lines(extractor(), grid_of([forward, backward], tile))
    headings = np.degrees(np.arctan2(*(lines[:, -1] - lines[:, 0]).numpy()[:, ::-1].T))
    assert sorted(np.round(headings / 45.0).astype(int).tolist()) == [-3, 1]


def test_curved_lane_gives_one_line_in_driving_direction() -> None:
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0)
    angle = np.linspace(-np.pi / 2, np.pi / 2, 300)
    # Half circle of radius 12 m, driven counter-clockwise: heading sweeps through four bins.
    lane = np.stack([-10.0 + 12.0 * np.cos(angle), 12.0 * np.sin(angle)], axis=1)
    lines, _ = predicted_lines(extractor(), grid_of([lane], tile))

    assert len(lines) == 1
    distance, cosine = best_match(lines, truth_in_tile(lane, tile))
    assert distance < 0.5
    assert cosine > 0.9


def test_empty_grid_gives_no_valid_lines() -> None:
    net = extractor()
    out = net(torch.zeros(2, BINS + 1, *net.tile.shape))
    assert not out["valid"].any()
    assert all(len(p["lines"]) == 0 for p in predictions_in_metres(out, GridSpec()))


def test_output_matches_learned_model_contract() -> None:
    net = extractor(max_lines=5)
    grid = grid_of(list(two_way_road(0.0)), Tile.of_grid(PAPER_GRID, 0.0, 0.0)).repeat(2, 1, 1, 1)
    out = net(grid)
    learned = TrailTR(grid=GridSpec(bins=BINS, num_points=M), backbone="resnet18", d_model=32, num_heads=4,
                      num_layers=1, dim_feedforward=64, num_queries=5, num_queries_one2many=0).eval()
    with torch.no_grad():
        reference = learned(grid)

    for key in ("pred_points", "pred_logits"):
        assert out[key].shape == reference[key].shape
        assert out[key].dtype == reference[key].dtype
    assert out["valid"].shape == (2, 5) and out["valid"].dtype == torch.bool
    assert out["valid"].sum(dim=1).tolist() == [2, 2]
    points = out["pred_points"][out["valid"]]
    assert torch.all((points >= 0) & (points <= 1))
    # Valid lines come first and in decreasing score.
    logits = out["pred_logits"].squeeze(-1)
    assert torch.all(logits[:, :2].min(dim=1).values > logits[:, 2:].max(dim=1).values)


def test_threshold_and_length_filter_suppress_lines() -> None:
    grid = grid_of(list(two_way_road(0.0)), Tile.of_grid(PAPER_GRID, 0.0, 0.0))
    assert not extractor(density_threshold=float(grid[:, :BINS].max()) * 2)(grid)["valid"].any()
    assert not extractor(min_length_m=80.0)(grid)["valid"].any()


def test_speed_channel_is_ignored_and_channel_count_checked() -> None:
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0)
    roads = list(two_way_road(0.0))
    with_speed = extractor(speed_channel=True)(grid_of(roads, tile))
    without_speed = extractor(speed_channel=False)(grid_of(roads, tile, speed_channel=False))
    torch.testing.assert_close(with_speed["pred_points"], without_speed["pred_points"])
    with pytest.raises(ValueError, match="channels"):
        extractor(speed_channel=True)(grid_of(roads, tile, speed_channel=False))


def test_skeleton_paths_split_at_forks_and_close_loops() -> None:
    skeleton = np.zeros((20, 30), dtype=bool)
    skeleton[5, 2:20] = True
    skeleton[6:15, 10] = True  # a branch down from (5, 10)
    skeleton[12, 22:28] = skeleton[17, 22:28] = True
    skeleton[12:18, 22] = skeleton[12:18, 27] = True  # a square ring
    paths = skeleton_paths(skeleton)
    ends = sorted(tuple(map(tuple, p[[0, -1]].tolist())) for p in paths)
    loops = [p for p in paths if np.array_equal(p[0], p[-1])]

    assert len(paths) == 4 and len(loops) == 1
    assert len(loops[0]) == 2 * (5 + 5) + 1
    fork = (5, 10)
    assert sum(fork in e for e in ends) == 3  # each branch shares the fork pixel
    for path in paths:
        steps = np.abs(np.diff(path, axis=0))
        assert steps.max() <= 1 and np.all(steps.sum(axis=1) >= 1)


def test_skeleton_spurs_are_pruned() -> None:
    skeleton = np.zeros((20, 40), dtype=bool)
    skeleton[10, 2:38] = True
    skeleton[11:13, 20] = True  # a two-pixel spur would cut the line at a fake fork
    assert len(skeleton_paths(skeleton)) == 3
    (line,) = skeleton_paths(skeleton, max_spur_px=3)
    assert {tuple(line[0]), tuple(line[-1])} == {(10, 2), (10, 37)}


def test_link_lines_joins_only_aligned_neighbours() -> None:
    from trailtr_pl.model.rule_based import _Line

    def line(a: tuple[float, float], b: tuple[float, float]) -> _Line:
        xy = np.linspace(a, b, 10)
        return _Line(xy, np.ones(len(xy)))

    pieces = [line((0, 0), (10, 0)), line((12, 0.5), (20, 0.5)), line((10.5, 3.5), (20, 3.5)),
              line((9, 1), (0, 1))]
    linked = link_lines(pieces, gap_m=4.0, max_angle_deg=60.0)
    assert len(linked) == 3
    joined = max(linked, key=lambda piece: len(piece.xy))
    assert np.allclose(joined.xy[[0, -1]], [[0, 0], [20, 0.5]])


def test_config_instantiates() -> None:
    from hydra.utils import instantiate

    spec = yaml.safe_load((CONF / "model" / "rule_based.yaml").read_text())
    assert spec["criterion"] is None
    values = {"${grid}": {"_target_": "trailtr_pl.grid.GridSpec", "bins": BINS, "speed_channel": True,
                          "tile_width_m": 60.0, "tile_height_m": 30.0, "resolution_m": 0.3, "num_points": M}}
    net_spec = {k: values.get(v, v) if isinstance(v, str) else v for k, v in spec["net"].items()}
    net = instantiate(net_spec)
    assert isinstance(net, RuleBasedExtractor) and net.settings.num_points == M


@pytest.mark.parametrize("tile_theta_deg", [0.0, 17.0])
def test_noisy_trails_on_a_bin_edge_still_give_two_lines(tile_theta_deg: float) -> None:
    """Heading 0 lies on the edge between two of the six bins: noisy trails split their mass between them."""
    rng = np.random.default_rng(0)
    tile = Tile.of_grid(PAPER_GRID, 0.0, 0.0, np.radians(tile_theta_deg))
    forward, backward = two_way_road(0.0)
    noisy = [lane[::4] + rng.normal(0.0, 0.1, lane[::4].shape) + rng.normal(0.0, 0.2, 2)
             for lane in (forward, backward) for _ in range(5)]
    segments, _ = segments_from_trails(trail_table(noisy))
    grid = torch.from_numpy(rasterise(segments, tile, bins=BINS, speed_channel=True, sigma=2.0))[None]
    lines, _ = predicted_lines(extractor(), grid)

    assert len(lines) == 2
    for truth_world in (forward, backward):
        distance, cosine = best_match(lines, truth_in_tile(truth_world, tile))
        # Looser than the clean road: the five trails' own lateral offsets move the lane they trace.
        assert distance < 0.6
        assert cosine > 0.95


def test_suppress_covered_keeps_only_the_uncovered_part() -> None:
    from trailtr_pl.model.rule_based import _Line, suppress_covered

    long = _Line(np.linspace((0.0, 0.0), (20.0, 0.0), 41), np.ones(41))
    overlapping = _Line(np.linspace((10.0, 0.3), (25.0, 0.3), 31), np.ones(31))
    opposite = _Line(np.linspace((20.0, 0.2), (0.0, 0.2), 40), np.ones(40))
    kept = suppress_covered([overlapping, long, opposite], radius_m=1.0)
    assert len(kept) == 3
    assert np.allclose(kept[0].xy[[0, -1]], [[0, 0], [20, 0]])
    assert np.allclose(kept[1].xy[[0, -1]], [[20, 0.2], [0, 0.2]])  # opposite direction: not covered
    assert kept[2].xy[:, 0].min() > 20.0 and np.isclose(kept[2].xy[-1, 0], 25.0)
