"""Stitching tile predictions into lane pieces and a lane graph, on hand-made world-frame predictions."""

from __future__ import annotations

import numpy as np
import pytest

from trailtr_pl.format import check_successor_gaps, validate_lanes
from trailtr_pl.geometry import polyline_length
from trailtr_pl.mapping.lane_graph import build_lane_graph, cluster_points
from trailtr_pl.mapping.stitch import StitchSettings, stitch_block


def _line(x0: float, x1: float, y: float = 0.0, n: int = 20, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([np.linspace(x0, x1, n), y + rng.normal(0.0, noise, n)], axis=1)


def _split_paths() -> tuple[np.ndarray, np.ndarray]:
    """A straight path along +x and a path sharing its first 30 m, then turning left by 90 degrees."""
    straight = _line(0.0, 60.0, n=40)
    turn = np.linspace(0.0, np.pi / 2, 30)
    branch = np.vstack([_line(0.0, 30.0, n=16)[:-1], np.stack([30 + 20 * np.sin(turn), 20 - 20 * np.cos(turn)], 1)])
    return straight, branch


def test_two_tiles_seeing_one_straight_lane_give_one_lane() -> None:
    left, right = _line(-30.0, 30.0, noise=0.1, seed=1), _line(0.0, 60.0, noise=0.1, seed=2)
    pieces = stitch_block([left, right], [0.9, 0.8])
    assert len(pieces) == 1
    piece = pieces[0]
    assert np.allclose(piece[0], left[0], atol=0.3) and np.allclose(piece[-1], right[-1], atol=0.3)
    assert polyline_length(piece) == pytest.approx(90.0, abs=1.5)
    assert np.abs(piece[:, 1]).max() < 0.5


def test_low_scores_are_dropped_and_opposite_directions_are_kept_apart() -> None:
    forward = _line(0.0, 50.0)
    assert stitch_block([forward], [0.1], settings=StitchSettings(score_threshold=0.3)) == []
    # The same road driven the other way, on the neighbouring lane 1 m away: not a duplicate.
    backward = _line(50.0, 0.0, y=1.0)
    pieces = stitch_block([forward, backward], [0.9, 0.9])
    assert len(pieces) == 2
    assert {np.sign(p[-1, 0] - p[0, 0]) for p in pieces} == {1.0, -1.0}


def test_junction_gives_shared_stretch_once_and_two_successors() -> None:
    straight, branch = _split_paths()
    # Each path seen twice, as by two overlapping tiles.
    lines = [straight, branch, straight + [0.0, 0.1], branch + [0.0, -0.1]]
    pieces = stitch_block(lines, [0.9, 0.85, 0.8, 0.75])
    lanes = build_lane_graph(pieces, [f"p{i}" for i in range(len(pieces))])
    validate_lanes(lanes, "stitched")
    assert len(lanes) == 3
    stem = [lane for lane in lanes if len(lane.successors) == 2]
    assert len(stem) == 1
    children = [lane for lane in lanes if lane.id in stem[0].successors]
    ends = sorted(tuple(np.round(c.points[-1]).astype(int)) for c in children)
    assert ends == [(50, 20), (60, 0)]
    assert check_successor_gaps(lanes, tol_m=1e-9) == []
    total = sum(polyline_length(lane.points) for lane in lanes)
    assert total == pytest.approx(60.0 + polyline_length(branch) - 30.0, abs=8.0)


def test_pieces_meeting_end_to_start_are_linked_and_snapped() -> None:
    first, second = _line(0.0, 20.0), _line(20.4, 40.0, y=0.3)
    sideways = np.array([[20.2, 0.0], [20.2, -20.0]])  # starts at the node but turns 90 degrees
    lanes = build_lane_graph([first, second, sideways], ["a", "b", "c"])
    assert lanes[0].successors == ("b",)
    assert np.array_equal(lanes[0].points[-1], lanes[1].points[0])
    assert lanes[1].successors == () and lanes[2].successors == ()


def test_clipping_to_blocks_partitions_a_lane() -> None:
    lane = _line(0.0, 100.0)
    left = stitch_block([lane], [1.0], bounds=(-10.0, -10.0, 50.0, 10.0))
    right = stitch_block([lane], [1.0], bounds=(50.0, -10.0, 110.0, 10.0))
    assert len(left) == len(right) == 1
    assert left[0][-1, 0] == pytest.approx(50.0) and right[0][0, 0] == pytest.approx(50.0)
    lanes = build_lane_graph(left + right, ["l", "r"])
    assert lanes[0].successors == ("r",)


def test_cluster_points_is_single_linkage() -> None:
    labels = cluster_points(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [10.0, 0.0]]), 1.2)
    assert labels[0] == labels[1] == labels[2] != labels[3]


def _driven(line: np.ndarray, lateral_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Trail segments driving along ``line`` (K, 2), shifted ``lateral_m`` to its left: (K-1, 2) starts, ends."""
    shifted = line + [0.0, lateral_m]
    return shifted[:-1], shifted[1:]


def test_trail_support_filter_keeps_driven_pieces_and_drops_crossing_and_reversed_ones() -> None:
    road = _line(0.0, 60.0, n=61)
    starts, ends = _driven(road, lateral_m=0.6)  # drivers off centre, within half a lane
    # A segment that does not move (the map's trail blocks keep rows by their speed column) and a
    # tracking gap longer than 30 m: neither supports anything, and neither may break the filter.
    segments = (np.vstack([starts, [[10.0, 0.0], [0.0, 0.0]]]), np.vstack([ends, [[10.0, 0.0], [0.0, 40.0]]]))
    crossing = np.array([[30.0, -10.0], [30.0, 10.0]])  # across the road: trails nearby, none along it
    reversed_road = road[::-1] + [0.0, 0.2]  # on the road, against its traffic
    settings = StitchSettings(min_support_fraction=0.5)
    pieces = stitch_block([road, crossing, reversed_road], [0.9, 0.8, 0.7], settings=settings, segments=segments)
    assert len(pieces) == 1
    assert pieces[0][0, 0] < pieces[0][-1, 0] and np.abs(pieces[0][:, 1]).max() < 0.5
    # Off, everything the scores keep stays.
    assert len(stitch_block([road, crossing, reversed_road], [0.9, 0.8, 0.7])) == 3
    # Trails 2.5 m to the side belong to the neighbouring lane: they do not support this one.
    assert stitch_block([road], [0.9], settings=settings, segments=_driven(road, lateral_m=2.5)) == []


def test_trail_support_filter_measures_the_supported_share_of_each_piece() -> None:
    road = _line(0.0, 40.0, n=41)
    # Trails over the first 24 m of the 40 m piece; they support it up to the 1.75 m radius past their end,
    # so the 1 m samples up to 25.75 m (26 of 40: 65 %).
    segments = _driven(road[:25])
    assert len(stitch_block([road], [0.9], settings=StitchSettings(min_support_fraction=0.6), segments=segments)) == 1
    assert stitch_block([road], [0.9], settings=StitchSettings(min_support_fraction=0.7), segments=segments) == []
    with pytest.raises(ValueError, match="trail segments"):
        stitch_block([road], [0.9], settings=StitchSettings(min_support_fraction=0.5))
