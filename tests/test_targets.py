from __future__ import annotations

import math
import time

import networkx as nx
import numpy as np
import pytest
from shapely.geometry import LineString, Point

from helpers import reference_clip
from trailtr_pl.data.targets import LaneGraph, tile_targets
from trailtr_pl.data.tiles import Tile
from trailtr_pl.format import Lane
from trailtr_pl.grid import PAPER_GRID
from trailtr_pl.synthetic import synthetic_city_lanes

TILE = Tile.of_grid(PAPER_GRID, cx=0.0, cy=0.0)  # x in [-30, 30], y in [-15, 15]
M = PAPER_GRID.num_points


def _lane(lane_id: str, pts, successors=(), kind: str = "lane") -> Lane:
    return Lane(lane_id, kind, np.asarray(pts, dtype=np.float64), tuple(successors), None)


def _starts_and_ends(targets) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [(tuple(np.round(p[0], 6)), tuple(np.round(p[-1], 6))) for p in targets.points.astype(np.float64)]


def test_merge_gives_two_paths():
    lanes = [
        _lane("a", [[-20, 5], [0, 0]], ["c"]),
        _lane("b", [[-20, -5], [0, 0]], ["c"]),
        _lane("c", [[0, 0], [20, 0]]),
    ]
    t = tile_targets(LaneGraph(lanes), TILE, num_points=M)
    assert t.points.shape == (2, 20, 2) and t.points.dtype == np.float32
    assert _starts_and_ends(t) == [((-20, 5), (20, 0)), ((-20, -5), (20, 0))]
    assert not t.truncated and t.num_paths_total == 2


def test_split_gives_two_paths_and_normalised_points():
    lanes = [
        _lane("a", [[-20, 0], [0, 0]], ["b", "c"]),
        _lane("b", [[0, 0], [20, 5]]),
        _lane("c", [[0, 0], [20, -5]]),
    ]
    t = tile_targets(LaneGraph(lanes), TILE, num_points=11)
    assert _starts_and_ends(t) == [((-20, 0), (20, 5)), ((-20, 0), (20, -5))]
    np.testing.assert_allclose(t.points_norm, TILE.normalise(t.points), atol=1e-6)
    np.testing.assert_allclose(
        t.points[0], _ref_resample(np.array([[-20, 0], [0, 0], [20, 5]]), 11), atol=1e-5
    )


def test_ring_road_with_entry_terminates_with_simple_paths():
    ring = [[-10, -10], [10, -10], [10, 10], [-10, 10]]
    lanes = [_lane("entry", [[-25, -10], [-10, -10]], ["r0"])]
    for i in range(4):
        lanes.append(_lane(f"r{i}", [ring[i], ring[(i + 1) % 4]], [f"r{(i + 1) % 4}"]))
    t = tile_targets(LaneGraph(lanes), TILE, num_points=M)
    # Clipping to |y| <= 15 keeps the ring whole: entry, then one lap ending where r0 would repeat.
    assert len(t.points) == 1
    np.testing.assert_allclose(t.points[0, 0], [-25, -10])
    np.testing.assert_allclose(t.points[0, -1], [-10, -10], atol=1e-5)
    assert LineString(t.points[0]).length == pytest.approx(15 + 80, rel=0.05)
    # A ring with no entry starts at its first lane.
    ring_only = tile_targets(LaneGraph(lanes[1:]), TILE, num_points=M)
    assert len(ring_only.points) == 1
    np.testing.assert_allclose(ring_only.points[0, 0], ring[0])


def test_clipped_reentry_gives_separate_paths():
    u_turn = _lane("u", [[-20, 0], [40, 0], [40, 5], [-20, 5]])
    t = tile_targets(LaneGraph([u_turn]), TILE, num_points=M)
    assert _starts_and_ends(t) == [((-20, 0), (30, 0)), ((30, 5), (-20, 5))]
    assert t.num_paths_total == 2


def test_successor_outside_tile_is_not_joined():
    lanes = [_lane("a", [[-20, 0], [40, 0]], ["b"]), _lane("b", [[40, 0], [40, 10], [20, 10]])]
    t = tile_targets(LaneGraph(lanes), TILE, num_points=M)
    assert _starts_and_ends(t) == [((-20, 0), (30, 0)), ((30, 10), (20, 10))]


def test_chain_of_connectors_is_one_path():
    lanes = [
        _lane("in", [[-25, 0], [-5, 0]], ["c1"]),
        _lane("c1", [[-5, 0], [0, 1]], ["c2"], kind="connector"),
        _lane("c2", [[0, 1], [5, 0]], ["out"], kind="connector"),
        _lane("out", [[5, 0], [25, 0]]),
    ]
    t = tile_targets(LaneGraph(lanes), TILE, num_points=50)
    assert len(t.points) == 1
    expected = LineString(np.concatenate([lane.points for lane in lanes]))
    assert max(expected.distance(Point(p)) for p in t.points[0]) < 1e-4
    np.testing.assert_allclose(t.points[0, [0, -1]], [[-25, 0], [25, 0]])


def test_degenerate_paths_are_dropped():
    corner = _lane("corner", [[29.5, 20], [29.5, 14.5], [40, 14.5]])  # 0.5 + 0.5 m inside the tile
    keep = _lane("keep", [[-10, 0], [10, 0]])
    t = tile_targets(LaneGraph([corner, keep]), TILE, min_path_length_m=1.5, num_points=M)
    assert _starts_and_ends(t) == [((-10, 0), (10, 0))]
    assert t.num_paths_total == 2
    assert len(tile_targets(LaneGraph([corner, keep]), TILE, min_path_length_m=0.9, num_points=M).points) == 2


def test_empty_tile():
    t = tile_targets(LaneGraph([_lane("far", [[500, 0], [600, 0]])]), TILE, num_points=7)
    assert t.points.shape == (0, 7, 2) and t.points_norm.shape == (0, 7, 2)
    assert t.num_paths_total == 0 and not t.truncated
    assert tile_targets(LaneGraph([]), TILE, num_points=M).points.shape == (0, 20, 2)


def test_truncation_on_dense_grid_is_fast():
    lanes = synthetic_city_lanes(blocks_x=4, blocks_y=4, block_m=12.0, junction_radius_m=3.0)
    graph = LaneGraph(lanes)
    t0 = time.perf_counter()
    t = tile_targets(graph, Tile.of_grid(PAPER_GRID, cx=24.0, cy=24.0), max_paths=50, count_limit=300, num_points=M)
    assert time.perf_counter() - t0 < 2.0
    assert t.truncated and t.num_paths_total == 300 and len(t.points) == 50
    again = tile_targets(graph, Tile.of_grid(PAPER_GRID, cx=24.0, cy=24.0), max_paths=50, count_limit=300, num_points=M)
    np.testing.assert_array_equal(again.points, t.points)


def test_rotated_tile_points_inside_and_in_tile_frame():
    lanes = synthetic_city_lanes(blocks_x=3, blocks_y=3)
    tile = Tile.of_grid(PAPER_GRID, cx=90.0, cy=80.0, theta=0.7)
    t = tile_targets(LaneGraph(lanes), tile, num_points=M)
    assert len(t.points) > 0
    assert np.all(np.abs(t.points[..., 0]) <= 30 + 1e-4) and np.all(np.abs(t.points[..., 1]) <= 15 + 1e-4)
    assert np.all((t.points_norm >= -1e-6) & (t.points_norm <= 1 + 1e-6))
    # Every GT point lies on some lane in the world.
    world = tile.tile_to_world(t.points.reshape(-1, 2).astype(np.float64))
    lines = [LineString(lane.points) for lane in lanes]
    assert max(min(line.distance(Point(p)) for line in lines) for p in world[::7]) < 1e-3


# ---- slow reference: shapely clipping, networkx paths, walking resampler ----


def _ref_resample(p: np.ndarray, m: int) -> np.ndarray:
    total = LineString(p).length
    return np.array([LineString(p).interpolate(s).coords[0] for s in np.linspace(0, total, m)])


def _reference_targets(lanes, tile: Tile, m: int) -> list[np.ndarray]:
    c, s = math.cos(tile.theta), math.sin(tile.theta)
    g = nx.DiGraph()
    pieces = []
    for lane in lanes:
        local = np.array(
            [
                [c * (x - tile.cx) + s * (y - tile.cy), -s * (x - tile.cx) + c * (y - tile.cy)]
                for x, y in lane.points
            ]
        )
        for q in reference_clip(local, (-tile.width_m / 2, -tile.height_m / 2, tile.width_m / 2, tile.height_m / 2)):
            pieces.append((lane, q, np.allclose(q[0], local[0]), np.allclose(q[-1], local[-1])))
            g.add_node(len(pieces) - 1)
    for i, (la, _, _, end_a) in enumerate(pieces):
        for j, (lb, _, start_b, _) in enumerate(pieces):
            if end_a and start_b and lb.id in la.successors:
                g.add_edge(i, j)
    cond = nx.condensation(g)
    starts = [min(cond.nodes[k]["members"]) for k in cond if cond.in_degree(k) == 0]
    paths = set()  # networkx may list the one-node path [st] itself, so collect a set
    for st in starts:
        for path in [[st]] + [p for t in g for p in nx.all_simple_paths(g, st, t)]:
            if all(w in path for w in g.successors(path[-1])):
                paths.add(tuple(path))
    out = []
    for path in sorted(paths):
        poly = np.concatenate([pieces[path[0]][1]] + [pieces[k][1][1:] for k in path[1:]])
        if LineString(poly).length >= 1.0:
            out.append(_ref_resample(poly, m))
    return out


def _as_sorted(arrays) -> np.ndarray:
    a = np.asarray(arrays, dtype=np.float64).reshape(len(arrays), -1)
    return a[np.lexsort(np.round(a, 3).T[::-1])] if len(a) else a


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_agrees_with_slow_reference_on_city_tiles(seed):
    lanes = synthetic_city_lanes(blocks_x=3, blocks_y=3, block_m=50.0)
    graph = LaneGraph(lanes)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        tile = Tile.of_grid(
            PAPER_GRID, cx=float(rng.uniform(0, 150)), cy=float(rng.uniform(0, 150)), theta=float(rng.uniform(-3, 3))
        )
        ours = tile_targets(graph, tile, num_points=12).points
        ref = _reference_targets(lanes, tile, 12)
        assert len(ours) == len(ref)
        np.testing.assert_allclose(_as_sorted(ours), _as_sorted(ref), atol=1e-3)


def test_gt_summary_on_tiny_dataset(tmp_path, capsys):
    from trailtr_pl.format import DatasetMeta, make_trails, write_dataset
    from trailtr_pl.gt_summary import main

    lanes = synthetic_city_lanes(blocks_x=2, blocks_y=2, block_m=50.0)
    # Drive every lane that heads east or north, 1 m between observations at 10 m/s.
    driven = [lane for lane in lanes if np.all(np.diff(lane.points, axis=0).sum(axis=0) >= -1e-9)]
    rows = {"trail_id": [], "t": [], "x": [], "y": []}
    for k, lane in enumerate(driven):
        line = LineString(lane.points)
        s = np.arange(0.0, line.length, 1.0)
        xy = np.array([line.interpolate(v).coords[0] for v in s])
        rows["trail_id"] += [f"car{k}"] * len(s)
        rows["t"] += list(s / 10.0)
        rows["x"] += list(xy[:, 0])
        rows["y"] += list(xy[:, 1])
    trails = make_trails(**rows, width=1.8)
    write_dataset(tmp_path / "town", DatasetMeta(name="town"), trails, lanes)
    main([str(tmp_path), "--tiles", "6"])
    out = capsys.readouterr().out
    assert f"lanes kept {len(driven)}/{len(lanes)}" in out
    assert "tiles 6" in out and "paths/tile: min=" in out and "truncated 0" in out
