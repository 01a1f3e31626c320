"""Trail statistics (``trailtr_pl.trail_stats``): each statistic against a slow, literal reference, the
report on small generated towns, and one run on the shared real samples."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fixtures_lane_checks import REAL_DATA
from hydra_overrides import SMALL_TILE
from trailtr_pl.errors import ConfigError
from trailtr_pl.format import DatasetMeta, Lane, TrailFormatError, make_trails, read_dataset, write_dataset
from trailtr_pl.grid import PAPER_GRID
from trailtr_pl.trail_stats import (
    STATISTICS,
    TILE_STATISTICS,
    StatsSettings,
    TileRecord,
    compare_statistics,
    inside_tile,
    ks_distance,
    lane_length_in_tile,
    lane_statistics,
    lane_turn,
    match_points_to_lanes,
    measure_dataset,
    measure_training_tiles,
    per_trail,
    range_coverage,
    sample_gaps,
    tile_statistics,
    tile_trail_amount,
    trail_stats,
)

# ---------------------------------------------------------------------------------------------------
# Slow references, written to be obviously right rather than fast
# ---------------------------------------------------------------------------------------------------


def reference_match(points, headings, polylines, *, max_distance_m, yaw_tolerance_rad):
    """For every point, loop over every segment of every lane: the nearest segment whose direction is
    within the tolerance and within the distance; signed + to the right of the segment's direction."""
    lanes, offsets = [], []
    for (px, py), heading in zip(points, headings, strict=True):
        best = (math.inf, -1, math.nan)
        for i, line in enumerate(polylines):
            for (ax, ay), (bx, by) in zip(line[:-1], line[1:], strict=True):
                dx, dy = bx - ax, by - ay
                length2 = dx * dx + dy * dy
                if length2 == 0:
                    continue
                seg_heading = math.atan2(dy, dx)
                diff = (heading - seg_heading + math.pi) % (2 * math.pi) - math.pi
                if abs(diff) > yaw_tolerance_rad:
                    continue
                s = min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / length2))
                cx, cy = ax + s * dx, ay + s * dy
                distance = math.hypot(px - cx, py - cy)
                if distance > max_distance_m or distance >= best[0]:
                    continue
                cross = dx * (py - ay) - dy * (px - ax)  # > 0: the point is left of the direction
                right = -distance if cross > 0 else (distance if cross < 0 else 0.0)
                best = (distance, i, right)
        lanes.append(best[1])
        offsets.append(best[2])
    return np.array(lanes), np.array(offsets)


def reference_per_trail(ids, t, xy):
    out = {"track_duration_s": [], "track_length_m": [], "track_points": []}
    gaps = []
    order = list(dict.fromkeys(ids))
    for trail in order:
        rows = [i for i, k in enumerate(ids) if k == trail]
        out["track_duration_s"].append(t[rows[-1]] - t[rows[0]])
        out["track_length_m"].append(sum(math.dist(xy[a], xy[b]) for a, b in zip(rows[:-1], rows[1:], strict=True)))
        out["track_points"].append(len(rows))
        gaps += [t[b] - t[a] for a, b in zip(rows[:-1], rows[1:], strict=True)]
    return {k: np.array(v, dtype=float) for k, v in out.items()}, np.array(gaps)


# ---------------------------------------------------------------------------------------------------
# Pure functions
# ---------------------------------------------------------------------------------------------------


def test_per_trail_and_gaps_match_the_reference():
    rng = np.random.default_rng(0)
    sizes = [1, 2, 5, 17, 3]
    ids = [f"v{k}" for k, n in enumerate(sizes) for _ in range(n)]
    codes = np.repeat(np.arange(len(sizes)), sizes)
    t = np.concatenate([np.cumsum(rng.uniform(0.05, 1.0, n)) for n in sizes])
    xy = rng.normal(0, 10, (len(ids), 2))
    expected, gaps = reference_per_trail(ids, t, xy)
    got = per_trail(codes, t, xy)
    for key, values in expected.items():
        np.testing.assert_allclose(got[key], values, err_msg=key)
    np.testing.assert_allclose(sample_gaps(codes, t), gaps)
    assert len(sample_gaps(codes, t)) == len(ids) - len(sizes)


def reference_inside(point, tile):
    """The tile's rectangle in its own frame, one point at a time: rotate by -theta about the centre."""
    dx, dy = point[0] - tile.cx, point[1] - tile.cy
    u = math.cos(tile.theta) * dx + math.sin(tile.theta) * dy
    v = -math.sin(tile.theta) * dx + math.cos(tile.theta) * dy
    return -tile.width_m / 2 <= u < tile.width_m / 2 and -tile.height_m / 2 <= v < tile.height_m / 2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_trail_amount_of_a_rotated_tile_matches_the_reference(seed):
    """Trails, points and metres driven of a rotated tile against a loop over the segments."""
    from trailtr_pl.data.raster import Segments
    from trailtr_pl.data.tiles import Tile

    rng = np.random.default_rng(seed)
    tile = Tile(cx=rng.uniform(-5, 5), cy=rng.uniform(-5, 5), theta=rng.uniform(-np.pi, np.pi), width_m=60.0,
                height_m=30.0, resolution_m=0.5)
    start = rng.uniform(-50, 50, (400, 2))
    end = start + rng.normal(0, 3, (400, 2))
    trail = rng.integers(0, 30, 400)
    segments = Segments(start, end, np.zeros(400), np.full(400, 5.0), np.full(400, 1.8), trail)
    trails, points, driven = set(), 0, 0.0
    for k in range(400):
        if reference_inside(start[k], tile):
            trails.add(int(trail[k]))
            points += 1
            driven += math.hypot(*(end[k] - start[k]))
    assert tile_trail_amount(segments, tile) == (len(trails), points, pytest.approx(driven))
    np.testing.assert_array_equal(inside_tile(start, tile), [reference_inside(x, tile) for x in start])


def test_lane_length_in_a_rotated_tile():
    """A 100 m lane through the centre of a tile turned by 30 degrees, along the tile's long axis: the
    tile's 60 m of it; along the short axis: 30 m; beside the tile: none."""
    from trailtr_pl.data.tiles import Tile
    from trailtr_pl.geometry import sample_polylines

    tile = Tile(cx=10.0, cy=-4.0, theta=np.radians(30), width_m=60.0, height_m=30.0, resolution_m=0.5)
    along = tile.tile_to_world(np.array([[-50.0, 1.0], [50.0, 1.0]]))
    across = tile.tile_to_world(np.array([[3.0, -50.0], [3.0, 50.0]]))
    beside = tile.tile_to_world(np.array([[-50.0, 20.0], [50.0, 20.0]]))
    for line, metres in ((along, 60.0), (across, 30.0), (beside, 0.0)):
        assert lane_length_in_tile(sample_polylines([line], 0.25), tile) == pytest.approx(metres, abs=0.25)


def test_tile_statistics_per_lane_km_only_over_tiles_with_enough_lane():
    records = [TileRecord(500.0, 10, 200, 1000.0, np.array([1.0, 0.5])),
               TileRecord(10.0, 3, 30, 40.0, np.zeros(0)),  # too little lane for the per-lane-km figures
               TileRecord(100.0, 0, 0, 0.0, np.array([0.9]))]
    values = tile_statistics(records, min_tile_lane_m=30.0)
    assert set(values) == set(TILE_STATISTICS)
    np.testing.assert_allclose(values["trails_per_lane_km"], [20.0, 0.0])
    np.testing.assert_allclose(values["points_per_lane_km"], [400.0, 0.0])
    np.testing.assert_allclose(values["trail_km_per_lane_km"], [2.0, 0.0])
    np.testing.assert_allclose(values["lane_km_per_tile"], [0.5, 0.01, 0.1])
    np.testing.assert_array_equal(values["gt_lines_per_tile"], [2, 0, 1])
    np.testing.assert_array_equal(values["tile_has_gt"], [1, 0, 1])
    np.testing.assert_array_equal(values["gt_in_trail_mask"], [1.0, 0.5, 0.9])
    np.testing.assert_array_equal(values["gt_mostly_in_trail_mask"], [1, 0, 1])


def test_offset_sign_is_right_of_the_driving_direction():
    lane = [np.array([[0.0, 0.0], [10.0, 0.0]])]  # drives towards +x
    points = np.array([[5.0, -0.4], [5.0, 0.7], [5.0, 0.7], [5.0, 3.0]])
    headings = np.array([0.0, 0.1, np.pi, 0.0])  # the third drives against the lane, the fourth is too far
    match = match_points_to_lanes(points, headings, lane, max_distance_m=2.5, yaw_tolerance_rad=np.radians(30))
    np.testing.assert_array_equal(match.lane, [0, 0, -1, -1])
    np.testing.assert_allclose(match.offset_m[:2], [0.4, -0.7])
    assert np.isnan(match.offset_m[2:]).all()
    np.testing.assert_allclose(match.lane_heading[:2], 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_lane_match_equals_the_slow_reference(seed):
    """Random wiggly lanes (long segments, so the k-d tree's short pieces matter) and random points."""
    rng = np.random.default_rng(seed)
    polylines = []
    for _ in range(12):
        start = rng.uniform(0, 60, 2)
        steps = rng.normal(0, 1, (int(rng.integers(1, 6)), 2)) * rng.uniform(1, 25)
        polylines.append(np.vstack([start, start + np.cumsum(steps, axis=0)]))
    polylines.append(np.array([[5.0, 5.0], [5.0, 5.0], [20.0, 5.0]]))  # a repeated vertex
    points = rng.uniform(-10, 70, (600, 2))
    headings = rng.uniform(-np.pi, np.pi, 600)
    kwargs = dict(max_distance_m=3.0, yaw_tolerance_rad=np.radians(45))
    got = match_points_to_lanes(points, headings, polylines, piece_m=1.5, chunk=97, **kwargs)
    lanes, offsets = reference_match(points, headings, polylines, **kwargs)
    assert (lanes >= 0).sum() > 50  # the test exercises matches, not only misses
    np.testing.assert_array_equal(got.lane, lanes)
    np.testing.assert_allclose(got.offset_m, offsets, atol=1e-9)


def test_ks_distance_and_range_coverage():
    from scipy.stats import ks_2samp

    rng = np.random.default_rng(0)
    for a, b in [(rng.normal(0, 1, 300), rng.normal(0.4, 2, 211)), (rng.integers(0, 4, 50), rng.integers(1, 6, 80))]:
        assert ks_distance(a, b) == pytest.approx(ks_2samp(a, b).statistic)
    assert ks_distance(np.arange(10), np.arange(10)) == 0.0
    assert ks_distance(np.zeros(3), np.ones(4)) == 1.0
    assert math.isnan(ks_distance(np.zeros(0), np.ones(4)))
    a = np.arange(101.0)  # p1 = 1, p99 = 99
    assert range_coverage(a, np.array([0.5, 1.0, 50.0, 99.0, 100.0])) == pytest.approx(3 / 5)


def test_comparison_is_sorted_by_ks_and_signed_statistics_differ_by_difference():
    a = {"speed_mps": np.array([10.0, 10.0, 12.0]), "lateral_offset_lane_m": np.array([0.2, 0.3, 0.4]),
         "tile_has_gt": np.array([1.0, 1.0, 0.0, 0.0]), "gap_s": np.array([0.5, 0.5])}
    b = {"speed_mps": np.array([5.0, 5.0, 6.0]), "lateral_offset_lane_m": np.array([-0.1, 0.0, 0.35]),
         "tile_has_gt": np.array([1.0, 1.0, 1.0, 0.0]), "track_points": np.array([3.0])}
    rows = compare_statistics(a, b)
    assert [r["statistic"] for r in rows] == ["speed_mps", "lateral_offset_lane_m", "tile_has_gt"]
    speed, offset, gt = rows
    assert speed["ks"] == 1.0 and speed["ratio"] == pytest.approx(0.5)
    assert math.isnan(offset["ratio"]) and offset["difference"] == pytest.approx(-0.3)
    assert gt["centre_a"] == 0.5 and gt["centre_b"] == 0.75 and gt["ks"] == pytest.approx(0.25)


# ---------------------------------------------------------------------------------------------------
# One dataset: a straight two-way road with a junction connector, trails at known offsets
# ---------------------------------------------------------------------------------------------------


def _road_dataset(path: Path, *, lefthand: bool = False) -> Path:
    """Two lanes along x (eastbound at y = -1.75, westbound at y = +1.75), a connector curving north at
    the east end; east- and westbound cars drive 0.3 m to the kerb side of their lane (right in
    right-hand traffic, left, i.e. mirrored, in left-hand traffic), sampled every 0.5 s at 10 m/s;
    one parked car."""
    kerb = -1.0 if lefthand else 1.0
    east_y, west_y = (-1.75, 1.75) if not lefthand else (1.75, -1.75)
    lanes = [Lane("east", "lane", np.array([[0.0, east_y], [200.0, east_y]]), ("turn",), 3.5),
             Lane("west", "lane", np.array([[200.0, west_y], [0.0, west_y]]), (), 3.5),
             Lane("turn", "connector", np.array([[200.0, east_y], [210.0, east_y + 2], [215.0, east_y + 10]]), (),
                  3.5)]
    columns = {k: [] for k in ("trail_id", "t", "x", "y", "yaw", "speed", "width")}
    for k in range(6):
        t = np.arange(0.0, 18.0, 0.5)
        x = 5.0 + 10.0 * t
        eastbound = k % 2 == 0
        y = np.full(len(t), east_y - kerb * 0.3 if eastbound else west_y + kerb * 0.3)
        if not eastbound:
            x = 200.0 - x
        columns["trail_id"] += [f"car{k}"] * len(t)
        columns["t"] += list(t + k)
        columns["x"] += list(x)
        columns["y"] += list(y)
        columns["yaw"] += [0.0 if eastbound else np.pi] * len(t)
        columns["speed"] += [np.nan] * len(t)  # derived from the positions
        columns["width"] += [1.8] * len(t)
    for i in range(10):  # parked, no yaw
        for key, value in (("trail_id", "parked"), ("t", float(i)), ("x", 50.0), ("y", 5.0), ("yaw", np.nan),
                           ("speed", 0.0), ("width", 1.8)):
            columns[key].append(value)
    trails = make_trails(**{k: (np.asarray(v) if k != "trail_id" else v) for k, v in columns.items()})
    write_dataset(path, DatasetMeta(name=path.name, lefthand=lefthand), trails, lanes)
    return path


@pytest.mark.parametrize("lefthand", [False, True])
def test_measure_dataset_on_a_known_road(tmp_path, lefthand):
    data = measure_dataset(read_dataset(_road_dataset(tmp_path / "road", lefthand=lefthand), derive=False),
                           settings=StatsSettings(min_tile_lane_m=10.0), grid=PAPER_GRID)
    v = data.values
    # +0.3 m towards the kerb, whichever side the kerb is on; headings of motion along the lane
    np.testing.assert_allclose(v["lateral_offset_lane_m"], 0.3, atol=1e-9)
    np.testing.assert_allclose(v["heading_vs_lane_deg"], 0.0, atol=1e-6)
    np.testing.assert_allclose(v["yaw_vs_motion_deg"], 0.0, atol=1e-6)
    assert len(v["lateral_offset_connector_m"]) == 0 and v["on_lane"].mean() == 1.0
    np.testing.assert_allclose(sorted(v["gap_s"]), [0.5] * (6 * 35) + [1.0] * 9)  # the parked car: every 1 s
    assert sorted(v["track_points"]) == [10] + [36] * 6
    np.testing.assert_allclose(sorted(v["track_duration_s"]), [9.0] + [17.5] * 6)
    np.testing.assert_allclose(sorted(v["track_length_m"]), [0.0] + [175.0] * 6)
    assert v["stationary"].sum() == 10 and np.median(v["speed_mps"]) == pytest.approx(10.0)
    # 60 x 30 m tiles along the road: every tile holds road, every GT tile holds both directions
    assert data.counts["tiles"] == len(v["gt_lines_per_tile"]) >= 3
    assert v["tile_has_gt"].mean() == 1.0 and np.all(v["gt_lines_per_tile"] >= 2)
    assert np.all(v["trails_per_lane_km"] > 0) and np.all(v["points_per_lane_km"] >= v["trails_per_lane_km"])
    # the parked car counts as stationary but not as trail amount: 6 moving cars over 400 m of road
    # lanes and 28 m of connector, each driving 175 m of it
    lane_km = data.counts["lane_km"]
    assert v["trail_km_per_lane_km"].mean() == pytest.approx(6 * 0.175 / lane_km, rel=0.05)
    np.testing.assert_allclose(np.sort(v["moving_speed_mps"]), 10.0)
    assert data.counts["lane_km"] == pytest.approx(0.4 + np.hypot(10, 2) / 1000 + np.hypot(5, 8) / 1000, abs=1e-3)


def test_offset_on_a_connector_counts_as_connector(tmp_path):
    path = _road_dataset(tmp_path / "road")
    dataset = read_dataset(path, derive=False)
    # one car along the connector's first leg at 5 m/s, 0.2 m to its left
    leg = np.array([10.0, 2.0]) / np.hypot(10, 2)
    left = np.array([-leg[1], leg[0]])
    s = np.linspace(1.0, 9.0, 9)
    xy = np.array([200.0, -1.75]) + s[:, None] * leg * np.hypot(10, 2) / 10 + 0.2 * left
    extra = make_trails(trail_id=["turner"] * 9, t=s / 5, x=xy[:, 0], y=xy[:, 1], width=np.full(9, 1.8))
    import pandas as pd

    trails = pd.concat([dataset.trails, extra], ignore_index=True)
    write_dataset(tmp_path / "road2", dataset.meta, trails, dataset.lanes)
    v = measure_dataset(read_dataset(tmp_path / "road2", derive=False), grid=PAPER_GRID).values
    assert len(v["lateral_offset_connector_m"]) >= 7
    np.testing.assert_allclose(np.median(v["lateral_offset_connector_m"]), -0.2, atol=1e-6)
    assert "yaw_vs_motion_deg" in v  # from the other cars; the turner has no stored yaw


@pytest.mark.parametrize("lefthand", [False, True])
def test_offsets_on_turns_across_traffic(lefthand):
    """Quarter-circle connectors of radius 10 m, one turning left and one right, with points 0.4 m
    inside each: only the turn across the opposing traffic (left in right-hand traffic, right in
    left-hand) lands in that row, at -0.4 m (away from the kerb)."""
    angle = np.linspace(0.0, np.pi / 2, 31)
    left = np.stack([10 * np.sin(angle), 10 * (1 - np.cos(angle))], axis=1)  # centre (0, 10)
    right = np.stack([10 * np.sin(angle), -10 * (1 - np.cos(angle))], axis=1) + [0.0, 100.0]  # centre (0, 90)
    lanes = [Lane("left", "connector", left), Lane("right", "connector", right),
             Lane("road", "lane", np.array([[-50.0, 200.0], [50.0, 200.0]]))]
    # 30 chords: the first points pi / 120 past east, the last pi / 120 short of north
    assert lane_turn(left) == pytest.approx(np.pi / 2 - np.pi / 60) and lane_turn(right) == pytest.approx(-lane_turn(left))
    assert lane_turn(np.array([[0.0, 0.0], [1.0, 0.0]])) == 0.0
    mid = np.linspace(0.2, np.pi / 2 - 0.2, 9)
    inside_left = np.stack([9.6 * np.sin(mid), 10 - 9.6 * np.cos(mid)], axis=1)
    inside_right = np.stack([9.6 * np.sin(mid), 90 + 9.6 * np.cos(mid)], axis=1)
    xy = np.concatenate([inside_left, inside_right, [[0.0, 200.3]]])
    heading = np.concatenate([mid, -mid, [0.0]])
    values = lane_statistics(xy, heading, lanes, mirror=-1.0 if lefthand else 1.0, settings=StatsSettings())
    assert values["on_lane"].mean() == 1.0 and len(values["lateral_offset_connector_m"]) == 18
    np.testing.assert_allclose(values["lateral_offset_turn_across_m"], np.full(9, -0.4), atol=1e-2)
    # The same points, by connector: inside a left turn is left of it (-), inside a right turn right (+).
    kerb = -1.0 if lefthand else 1.0
    np.testing.assert_allclose(np.sort(values["lateral_offset_connector_m"]),
                               np.sort(np.concatenate([np.full(9, -0.4 * kerb), np.full(9, 0.4 * kerb)])), atol=1e-2)


def test_without_lanes_only_trail_statistics(tmp_path):
    dataset = read_dataset(_road_dataset(tmp_path / "road"), derive=False)
    write_dataset(tmp_path / "bare", dataset.meta, dataset.trails)
    data = measure_dataset(read_dataset(tmp_path / "bare", derive=False), grid=PAPER_GRID)
    assert {"speed_mps", "gap_s", "track_length_m"} <= set(data.values)
    assert "lateral_offset_lane_m" not in data.values and "tile_has_gt" not in data.values
    assert "no lanes.geojson" in data.notes[0]


# ---------------------------------------------------------------------------------------------------
# The entry point
# ---------------------------------------------------------------------------------------------------


def test_entry_point_writes_the_report(compose_cfg, tiny_town):
    """The same folder against itself: every KS distance is 0, every ratio 1; files in the run folder."""
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", "split=val", "dataset@compare=folder",
                       f"compare.path={tiny_town}", "compare_split=val", *SMALL_TILE], config_name="trail_stats")
    record = trail_stats(cfg)
    out = Path(cfg.paths.output_dir) / "trail_stats"
    assert sorted(p.name for p in out.iterdir()) == ["lateral_offset.png", "overview.png", "trail_stats.json",
                                                     "trail_stats.md"]
    assert json.loads((out / "trail_stats.json").read_text()) == json.loads(json.dumps(record))
    rows = record["comparison"]
    assert {r["statistic"] for r in rows} == set(STATISTICS) - {"yaw_vs_motion_deg"}  # no stored yaw
    # the synthetic towns have no junction connectors: those rows are there, empty, and sorted last
    assert {r["statistic"] for r in rows[-2:]} == {"lateral_offset_connector_m", "lateral_offset_turn_across_m"}
    assert all(r["ks"] is None for r in rows[-2:]) and all(r["ks"] == 0 for r in rows[:-2])
    assert all(r["ratio"] == pytest.approx(1.0) for r in rows if r["kind"] != "signed" and r["ratio"] is not None)
    assert record["datasets"][0]["counts"]["trails"] == 60
    assert "| statistic (sorted by KS)" in (out / "trail_stats.md").read_text()


def test_entry_point_single_dataset(compose_cfg, tiny_town, capsys):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", *SMALL_TILE], config_name="trail_stats")
    record = trail_stats(cfg)
    assert record["comparison"] is None and len(record["datasets"]) == 1
    printed = capsys.readouterr().out
    assert "GT lines per tile" in printed and "report written to" in printed


@pytest.mark.parametrize("override, message", [
    ("compare_split=test", "compare_split=test: dataset 'commonroad' has no test split"),
    ("stats.max_offset_m=-1", "stats.max_offset_m=-1"),
    ("split=vall", "split='vall'"),
])
def test_bad_settings_are_config_errors(compose_cfg, tiny_town, override, message):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", "dataset@compare=commonroad", override],
                      config_name="trail_stats")
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        trail_stats(cfg)


def test_folder_preset_without_path_is_a_config_error(compose_cfg, tiny_town):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", "dataset@compare=folder"],
                      config_name="trail_stats")
    with pytest.raises(ConfigError, match=r"compare: cannot be resolved .*compare\.path=DIR"):
        trail_stats(cfg)


def test_bad_trail_file_names_file_field_and_value(compose_cfg, tmp_path):
    road = _road_dataset(tmp_path / "data" / "road")
    dataset = read_dataset(road, derive=False)
    trails = dataset.trails.copy()
    trails.loc[3, "t"] = trails.loc[2, "t"]  # not strictly increasing
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pandas(trails, preserve_index=False), road / "trails.parquet")
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tmp_path / 'data'}"], config_name="trail_stats")
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 't': row 3 .*car0"):
        trail_stats(cfg)


# ---------------------------------------------------------------------------------------------------
# The shared real samples
# ---------------------------------------------------------------------------------------------------


@pytest.mark.skipif(not (REAL_DATA / "av2").is_dir() or not (REAL_DATA / "commonroad").is_dir(),
                    reason=f"real samples absent at {REAL_DATA}")
def test_real_samples_av2_against_commonroad(compose_cfg):
    cfg = compose_cfg(["dataset=av2", "split=val", "dataset@compare=commonroad", "compare_split=val",
                       f"paths.data_root={REAL_DATA}"], config_name="trail_stats")
    record = trail_stats(cfg)
    av2, commonroad = ({n: s for n, s in d["summaries"].items()} for d in record["datasets"])
    for summaries in (av2, commonroad):
        assert summaries["gap_s"]["p50"] == pytest.approx(0.1, abs=0.01)  # 10 Hz boxes and NGSIM/inD tracks
        assert summaries["on_lane"]["mean"] > 0.8  # moving vehicles drive on their lanes
        assert abs(summaries["lateral_offset_lane_m"]["p50"]) < 0.5
        assert summaries["tile_has_gt"]["mean"] > 0.5
        assert summaries["lateral_offset_connector_m"]["n"] > 0  # both maps have junction connectors
    assert av2["stationary"]["mean"] > commonroad["stationary"]["mean"]  # parked cars around the AV2 ego
    assert [d["counts"]["trails"] for d in record["datasets"]] == [165, 203]  # as the README's table says
    assert record["comparison"][0]["ks"] >= record["comparison"][-1]["ks"]


def test_gt_share_inside_the_trail_mask(tmp_path):
    """Lanes driven end to end have their GT lines inside the trail mask; a lane driven over part of its
    length keeps its GT (the support filter needs half of it) but that line lies partly outside."""
    full = read_dataset(_road_dataset(tmp_path / "road"), derive=False)
    v = measure_dataset(full, grid=PAPER_GRID).values
    assert len(v["gt_in_trail_mask"]) == v["gt_lines_per_tile"].sum() > 0
    assert np.all((v["gt_in_trail_mask"] >= 0) & (v["gt_in_trail_mask"] <= 1))
    assert np.median(v["gt_in_trail_mask"]) > 0.9
    np.testing.assert_array_equal(v["gt_mostly_in_trail_mask"], (v["gt_in_trail_mask"] >= 0.8).astype(float))
    # Eastbound cars stop recording at x = 130 m: 65 % of the eastbound lane stays supported.
    trails = full.trails
    eastbound = trails["trail_id"].isin(["car0", "car2", "car4"])
    cut = trails[~eastbound | (trails["x"] < 130.0)].reset_index(drop=True)
    write_dataset(tmp_path / "half", full.meta, cut, full.lanes)
    w = measure_dataset(read_dataset(tmp_path / "half", derive=False), grid=PAPER_GRID).values
    assert w["gt_lines_per_tile"].sum() == v["gt_lines_per_tile"].sum()  # no GT line lost
    assert w["gt_in_trail_mask"].min() < 0.2  # the tile beyond x = 130 m: its eastbound line has no trail
    assert w["gt_mostly_in_trail_mask"].mean() < v["gt_mostly_in_trail_mask"].mean()


# ---------------------------------------------------------------------------------------------------
# The augmented training tiles
# ---------------------------------------------------------------------------------------------------


def _training_tiles(dataset, *, keep_fraction=(1.0, 1.0), window=None, randomise=None):
    from trailtr_pl.data.dataset import RandomTileDataset, TargetSettings, prepare_trails
    from trailtr_pl.grid import GridSpec

    grid = GridSpec(tile_width_m=60.0, tile_height_m=30.0, resolution_m=0.5, bins=1, speed_channel=False)
    targets = TargetSettings(min_kept_support_fraction=0.5)
    source = prepare_trails(dataset, targets=targets)
    return RandomTileDataset([source], grid=grid, tiles_per_epoch=50, targets=targets,
                             keep_fraction=keep_fraction, window=window, randomise=randomise, seed=3), grid, targets


def test_training_tiles_with_nothing_dropped_measure_like_the_grid_tiles(tmp_path):
    """Keeping every trail, a training tile's statistics are those of its tile measured on all segments
    near it, with the GT lines of the lane graph: the per-tile code of the grid path, tile by tile."""
    from trailtr_pl.data.dataset import mask_support
    from trailtr_pl.data.raster import rasterise_with_mask
    from trailtr_pl.data.targets import tile_targets
    from trailtr_pl.geometry import sample_polylines

    dataset = read_dataset(_road_dataset(tmp_path / "road"))
    tiles, grid, targets = _training_tiles(dataset)
    source = tiles.sources[0]
    lanes = [lane.points for lane in dataset.lanes]
    records = []
    for index in range(30):
        tile = tiles.draw(index).tile
        segments = source.segments.take(source.index.query(tile))
        lines = tile_targets(source.graph, tile, num_points=grid.num_points).points
        inside = np.zeros(0)
        if len(lines):
            _, mask = rasterise_with_mask(segments, tile, bins=1, speed_channel=False, sigma=grid.sigma)
            lines = lines[mask_support(lines, mask, tile) >= 0.5]
            inside = mask_support(lines, mask, tile)
        records.append(TileRecord(lane_length_in_tile(sample_polylines(lanes, 0.5), tile),
                                  *tile_trail_amount(segments, tile), gt_in_mask=inside))
    expected = tile_statistics(records, min_tile_lane_m=30.0)
    measured = measure_training_tiles(tiles, [dataset.lanes], count=30).values
    assert set(TILE_STATISTICS) <= set(measured)
    for name in TILE_STATISTICS:
        np.testing.assert_allclose(measured[name], expected[name], err_msg=name)
    assert measured["trail_km_per_lane_km"].max() > 0


def test_training_tiles_that_keep_a_share_of_the_trails_have_fewer(tmp_path):
    """The same seeds draw the same tiles; keeping 30 % of the trails, no tile has more of them and the
    split as a whole has fewer, as has one with a short recording window."""
    from trailtr_pl.data.randomise import RecordingWindow

    dataset = read_dataset(_road_dataset(tmp_path / "road"))
    lanes = [dataset.lanes]
    full = measure_training_tiles(_training_tiles(dataset)[0], lanes, count=40).values
    some = measure_training_tiles(_training_tiles(dataset, keep_fraction=(0.3, 0.3))[0], lanes, count=40).values
    short = measure_training_tiles(_training_tiles(dataset, window=RecordingWindow(probability=1.0, seconds=(2.0, 2.0)))[0],
                                   lanes, count=40).values
    np.testing.assert_array_equal(some["lane_km_per_tile"], full["lane_km_per_tile"])
    assert np.all(some["trails_per_lane_km"] <= full["trails_per_lane_km"])
    assert some["trail_km_per_lane_km"].sum() < full["trail_km_per_lane_km"].sum()
    assert short["trail_km_per_lane_km"].sum() < full["trail_km_per_lane_km"].sum()


def test_drawn_training_tile_is_the_sample_the_loader_gets(tmp_path):
    """``draw`` gives the very sample of ``__getitem__``, and its segments are what that sample's grid
    rasterises."""
    from dataclasses import asdict

    import torch

    from trailtr_pl.data.raster import RasterSettings, rasterise_with_mask

    dataset = read_dataset(_road_dataset(tmp_path / "road"))
    tiles, grid, _ = _training_tiles(dataset, keep_fraction=(0.3, 1.0))
    for index in (0, 7, 63):  # 63: an index of the second epoch
        drawn, sample = tiles.draw(index), tiles[index]
        assert torch.equal(drawn.sample["grid"], sample["grid"])
        assert torch.equal(drawn.sample["gt_points"], sample["gt_points"])
        raster, _ = rasterise_with_mask(drawn.segments, drawn.tile, **asdict(RasterSettings.of_grid(grid)))
        np.testing.assert_array_equal(raster, sample["grid"].numpy())


def test_entry_point_measures_training_tiles(compose_cfg, tiny_town, capsys):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", "tiles=training", "training_tiles=25",
                       "dataset@compare=folder", f"compare.path={tiny_town}", *SMALL_TILE], config_name="trail_stats")
    record = trail_stats(cfg)
    first = record["datasets"][0]
    assert record["tiles"] == "training" and record["training_tiles"] == 25
    assert first["name"].endswith("(training tiles)") and first["counts"]["training_tiles"] == 25
    assert first["summaries"]["lane_km_per_tile"]["n"] == 25
    recordings = record["datasets"][1]["summaries"]
    # per trail and, without trail randomisation, per moving point: the recordings' own values
    for name in ("track_points", "lateral_offset_lane_m", "heading_vs_lane_deg"):
        assert first["summaries"][name] == recordings[name]
    assert "25 training tiles drawn as training draws them" in capsys.readouterr().out


@pytest.mark.parametrize("overrides, message", [
    (["tiles=training", "data.augment=false"], "tiles=training: data.augment is false"),
    (["tiles=random"], "tiles: must be one of grid, training, got 'random'"),
    (["tiles=training", "training_tiles=0"], "training_tiles=0"),
])
def test_bad_tile_source_is_a_config_error(compose_cfg, tiny_town, overrides, message):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", *overrides], config_name="trail_stats")
    with pytest.raises(ConfigError, match=message):
        trail_stats(cfg)


@pytest.mark.parametrize("lefthand", [False, True])
def test_training_tile_offsets_follow_the_trail_randomisation(tmp_path, lefthand):
    """The road's cars drive 0.3 m to the kerb side; shifted 1 m further that way by the randomisation,
    its training tiles' points sit 1.3 m to the kerb side, in either traffic; the heading and the yaw
    stay along the lane."""
    from trailtr_pl.data.randomise import TrailRandomisation

    dataset = read_dataset(_road_dataset(tmp_path / "road", lefthand=lefthand))
    plain = measure_training_tiles(_training_tiles(dataset)[0], [dataset.lanes], count=40).values
    moved = measure_training_tiles(_training_tiles(dataset, randomise=TrailRandomisation(lateral_offset_mean_m=1.0))[0],
                                   [dataset.lanes], count=40).values
    assert np.median(plain["lateral_offset_lane_m"]) == pytest.approx(0.3, abs=0.02)
    assert np.median(moved["lateral_offset_lane_m"]) == pytest.approx(1.3, abs=0.02)
    assert plain["on_lane"].mean() > 0.95 and moved["on_lane"].mean() > 0.95
    for values in (plain, moved):
        assert np.abs(values["heading_vs_lane_deg"]).max() < 1.0
        assert np.abs(values["yaw_vs_motion_deg"]).max() < 1.0


def test_entry_point_training_tiles_with_trail_randomisation_measure_moved_points(compose_cfg, tiny_town):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}", "tiles=training", "training_tiles=25",
                       "data.trail_randomisation.lateral_offset_mean_m=1.0", *SMALL_TILE], config_name="trail_stats")
    first = trail_stats(cfg)["datasets"][0]["summaries"]
    # the tiny towns' cars drive on their lane centres: moved 1 m towards the kerb
    assert first["lateral_offset_lane_m"]["p50"] == pytest.approx(1.0, abs=0.1)
