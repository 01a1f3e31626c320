"""Ground-truth paths of a tile from the (support-filtered) lane graph.

Per tile: every lane near the tile is clipped to the tile rectangle in the tile frame; a lane that
leaves and re-enters gives one *piece* per visit. Piece a leads to piece b when a ends at the end of its
lane A, b begins at the start of lane B, and B is a successor of A, i.e. both meet at a junction inside
the tile; pieces of one lane are never joined. The drivable paths of this piece graph
(``trailtr_pl.data.paths``) are concatenated, resampled to ``num_points`` equally spaced points and
normalised with ``Tile.normalise``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from trailtr_pl.data.paths import enumerate_paths
from trailtr_pl.data.tiles import Tile
from trailtr_pl.geometry import clip_polylines_to_rect, resample_polylines

if TYPE_CHECKING:
    from trailtr_pl.format import Lane


class LaneGraph:
    """Directed lane graph with per-lane bounding boxes, built once per dataset.

    Successor ids that name no lane of the graph are ignored (e.g. lanes removed by the support filter).
    """

    def __init__(self, lanes: Sequence[Lane]) -> None:
        self.lanes = list(lanes)
        self.ids = [lane.id for lane in self.lanes]
        index = {lane_id: i for i, lane_id in enumerate(self.ids)}
        if len(index) != len(self.ids):
            raise ValueError("LaneGraph: lane ids must be unique")
        self.points = [np.asarray(lane.points, dtype=np.float64).reshape(-1, 2) for lane in self.lanes]
        self.bounds = np.array(
            [np.r_[p.min(axis=0), p.max(axis=0)] for p in self.points], dtype=np.float64
        ).reshape(-1, 4)  # (L, 4) xmin, ymin, xmax, ymax
        succ = [[index[s] for s in lane.successors if s in index] for lane in self.lanes]
        # CSR successor table: lane i's successors are succ_index[succ_ptr[i]:succ_ptr[i + 1]].
        self.succ_ptr = np.concatenate([[0], np.cumsum([len(s) for s in succ])]).astype(np.int64)
        self.succ_index = np.array([j for s in succ for j in s], dtype=np.int64)

    def __len__(self) -> int:
        return len(self.lanes)

    def lanes_in_box(self, *, xmin: float, ymin: float, xmax: float, ymax: float) -> np.ndarray:
        """Ascending indices of lanes whose bounding box meets the world box."""
        b = self.bounds
        return np.flatnonzero((b[:, 0] <= xmax) & (b[:, 2] >= xmin) & (b[:, 1] <= ymax) & (b[:, 3] >= ymin))

    def successors_of(self, lane_index: int) -> np.ndarray:
        return self.succ_index[self.succ_ptr[lane_index] : self.succ_ptr[lane_index + 1]]


@dataclass(frozen=True)
class TileTargets:
    points: np.ndarray  # (N, m, 2) float32 tile-frame metres, driving order
    points_norm: np.ndarray  # (N, m, 2) float32 normalised [0, 1] coordinates
    truncated: bool  # the tile had more than max_paths paths; the first max_paths are kept
    num_paths_total: int  # paths enumerated (before the length filter), counted up to count_limit


def _piece_successors(
    graph: LaneGraph, lane_of_piece: np.ndarray, has_start: np.ndarray, has_end: np.ndarray
) -> list[list[int]]:
    """Successor lists of the piece graph (see module doc) for P pieces."""
    start_piece = np.full(len(graph), -1, dtype=np.int64)
    starting = np.flatnonzero(has_start)
    start_piece[lane_of_piece[starting]] = starting
    ending = np.flatnonzero(has_end)
    ending_lane = lane_of_piece[ending]
    fan_out = graph.succ_ptr[ending_lane + 1] - graph.succ_ptr[ending_lane]
    src = np.repeat(ending, fan_out)
    rank = np.arange(len(src)) - np.repeat(np.cumsum(fan_out) - fan_out, fan_out)
    dst = start_piece[graph.succ_index[np.repeat(graph.succ_ptr[ending_lane], fan_out) + rank]]
    successors: list[list[int]] = [[] for _ in range(len(lane_of_piece))]
    for a, b in zip(src[dst >= 0].tolist(), dst[dst >= 0].tolist(), strict=True):
        successors[a].append(b)
    return successors


def tile_targets(
    graph: LaneGraph,
    tile: Tile,
    *,
    num_points: int,
    max_paths: int = 200,
    min_path_length_m: float = 1.0,
    count_limit: int = 1000,
) -> TileTargets:
    """Ground-truth paths of one tile (see module doc).

    Paths shorter than ``min_path_length_m`` (corner clips) are dropped after enumeration, so
    ``len(points) <= min(max_paths, num_paths_total)``.
    """
    half_w, half_h = tile.width_m / 2, tile.height_m / 2
    corners = tile.world_corners()
    (xmin, ymin), (xmax, ymax) = corners.min(axis=0), corners.max(axis=0)
    near = graph.lanes_in_box(xmin=xmin, ymin=ymin, xmax=xmax, ymax=ymax)
    empty = np.zeros((0, num_points, 2), dtype=np.float32)
    if len(near) == 0:
        return TileTargets(empty, empty.copy(), False, 0)
    world = [graph.points[i] for i in near]
    sizes = np.fromiter((len(p) for p in world), dtype=np.int64, count=len(world))
    local = np.split(tile.world_to_tile(np.concatenate(world)), np.cumsum(sizes)[:-1])
    pieces = clip_polylines_to_rect(local, xmin=-half_w, ymin=-half_h, xmax=half_w, ymax=half_h)
    if len(pieces.points) == 0:
        return TileTargets(empty, empty.copy(), False, 0)
    successors = _piece_successors(graph, near[pieces.owner], pieces.has_start, pieces.has_end)
    found = enumerate_paths(successors, max_paths=max_paths, count_limit=count_limit)
    # Junction points coincide up to centimetres, so a path's length is the sum of its pieces'.
    long_enough = [p for p in found.paths if pieces.length[p].sum() >= min_path_length_m]
    if not long_enough:
        return TileTargets(empty, empty.copy(), found.truncated, found.num_total)
    polylines = [
        np.concatenate([pieces.points[p[0]]] + [pieces.points[q][1:] for q in p[1:]]) for p in long_enough
    ]
    points = resample_polylines(polylines, num_points)
    return TileTargets(
        points=points.astype(np.float32),
        points_norm=tile.normalise(points).astype(np.float32),
        truncated=found.truncated,
        num_paths_total=found.num_total,
    )
