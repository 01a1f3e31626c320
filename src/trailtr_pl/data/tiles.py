"""Tile geometry: a rotated rectangle of the world, rasterised on a regular grid.

Tile frame: origin at the tile centre, x axis along world heading ``theta``, y axis 90 degrees
counter-clockwise from it. The tile covers x in [-width_m/2, width_m/2) and y in [-height_m/2, height_m/2).
Grid: ``(H, W) = (height_m / resolution_m, width_m / resolution_m)``; column j covers
x in [-width_m/2 + j*r, -width_m/2 + (j+1)*r), row i covers y in [-height_m/2 + i*r, ...), so row 0 is
the lowest y (plot with ``origin="lower"``). Normalised coordinates, as used by the model and loss, are
``((x + width_m/2) / width_m, (y + height_m/2) / height_m)`` in [0, 1]: u follows columns, v follows rows,
which is also ``grid_sample``'s convention.

Tilings: ``grid_tiles`` lays fixed axis-aligned tiles over an area (validation, test, inference);
``sample_tile`` draws an augmented tile (centre uniform over a ``SamplingArea`` of cells holding both
trails and lanes, heading uniform in [-pi, pi)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trailtr_pl.grid import GridSpec


@dataclass(frozen=True)
class Tile:
    cx: float
    cy: float
    theta: float
    width_m: float
    height_m: float
    resolution_m: float

    @classmethod
    def of_grid(cls, grid: GridSpec, cx: float = 0.0, cy: float = 0.0, theta: float = 0.0) -> Tile:
        """A tile of ``grid``'s size and resolution at pose (cx, cy, theta)."""
        return cls(cx, cy, theta, grid.tile_width_m, grid.tile_height_m, grid.resolution_m)

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (H, W)."""
        return int(round(self.height_m / self.resolution_m)), int(round(self.width_m / self.resolution_m))

    def world_to_tile(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) world metres -> (..., 2) tile-frame metres."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        d = np.asarray(xy, dtype=np.float64) - np.array([self.cx, self.cy])
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    def tile_to_world(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) tile-frame metres -> (..., 2) world metres."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        p = np.asarray(uv, dtype=np.float64)
        return np.stack([c * p[..., 0] - s * p[..., 1] + self.cx, s * p[..., 0] + c * p[..., 1] + self.cy], axis=-1)

    def world_corners(self) -> np.ndarray:
        """(4, 2) world metres of the tile's corners, counter-clockwise from (-width/2, -height/2)."""
        w, h = self.width_m / 2, self.height_m / 2
        return self.tile_to_world(np.array([[-w, -h], [w, -h], [w, h], [-w, h]]))

    def normalise(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) tile-frame metres -> (..., 2) normalised [0, 1] coordinates."""
        p = np.asarray(uv, dtype=np.float64)
        return np.stack([(p[..., 0] + self.width_m / 2) / self.width_m, (p[..., 1] + self.height_m / 2) / self.height_m], axis=-1)

    def denormalise(self, uv01: np.ndarray) -> np.ndarray:
        """(..., 2) normalised coordinates -> (..., 2) tile-frame metres."""
        p = np.asarray(uv01, dtype=np.float64)
        return np.stack([p[..., 0] * self.width_m - self.width_m / 2, p[..., 1] * self.height_m - self.height_m / 2], axis=-1)

    def world_yaw_to_tile(self, yaw: np.ndarray) -> np.ndarray:
        """World heading (rad) -> tile-frame heading wrapped to (-pi, pi]."""
        phi = np.asarray(yaw, dtype=np.float64) - self.theta
        return np.pi - np.mod(np.pi - phi, 2 * np.pi)


def points_bounds(points: np.ndarray) -> tuple[float, float, float, float]:
    """(P, 2) world points -> (xmin, ymin, xmax, ymax)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) == 0:
        raise ValueError("bounds of an empty point set")
    return float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max())


def _axis_centres(lo: float, hi: float, size: float, stride: float) -> np.ndarray:
    """Centres of tiles of ``size`` every ``stride`` covering [lo, hi], the whole row centred on it."""
    count = max(1, int(np.ceil(max(hi - lo - size, 0.0) / stride - 1e-9)) + 1)
    span = (count - 1) * stride
    return (lo + hi) / 2 - span / 2 + stride * np.arange(count)


def grid_tiles(bounds: tuple[float, float, float, float], *, width_m: float, height_m: float, resolution_m: float,
               stride_m: float | tuple[float, float] | None = None,
               stride_fraction: float = 1.0, occupied: np.ndarray | None = None) -> list[Tile]:
    """Axis-aligned (theta = 0) tiles covering ``bounds``, row by row from the lowest y.

    Args:
        bounds: (xmin, ymin, xmax, ymax) world metres, e.g. ``points_bounds(trail_xy)``.
        stride_m: distance between neighbouring tile centres, one value or (x, y); when None it is
            ``stride_fraction`` times the tile size (1.0: edge to edge, 0.5: half overlap).
        occupied: optional (P, 2) world points (trail points); tiles containing none are skipped, which
            drops the empty corners of a non-rectangular area.
    """
    if stride_m is None:
        stride_x, stride_y = stride_fraction * width_m, stride_fraction * height_m
    else:
        stride_x, stride_y = np.broadcast_to(np.asarray(stride_m, dtype=np.float64), (2,))
    if stride_x <= 0 or stride_y <= 0:
        raise ValueError(f"tile stride must be positive, got ({stride_x}, {stride_y})")
    xmin, ymin, xmax, ymax = bounds
    xs = _axis_centres(xmin, xmax, width_m, float(stride_x))
    ys = _axis_centres(ymin, ymax, height_m, float(stride_y))
    cy, cx = (a.ravel() for a in np.meshgrid(ys, xs, indexing="ij"))
    if occupied is not None:
        keep = _tiles_with_points(cx, cy, width_m, height_m, np.asarray(occupied, dtype=np.float64).reshape(-1, 2))
        cx, cy = cx[keep], cy[keep]
    return [Tile(float(x), float(y), 0.0, width_m, height_m, resolution_m) for x, y in zip(cx, cy, strict=True)]


def _tiles_with_points(cx: np.ndarray, cy: np.ndarray, width_m: float, height_m: float,
                       points: np.ndarray) -> np.ndarray:
    """(T,) bool: which axis-aligned tiles (half-open extents) hold at least one of the (P, 2) points.

    Points are sorted by x once, so each tile only looks at the points of its own x slab.
    """
    order = np.argsort(points[:, 0], kind="stable")
    xs, ys = points[order, 0], points[order, 1]
    lo = np.searchsorted(xs, cx - width_m / 2, side="left")
    hi = np.searchsorted(xs, cx + width_m / 2, side="left")
    keep = np.zeros(len(cx), dtype=bool)
    for t in np.flatnonzero(hi > lo):
        slab_y = ys[lo[t]:hi[t]]
        keep[t] = bool(np.any((slab_y >= cy[t] - height_m / 2) & (slab_y < cy[t] + height_m / 2)))
    return keep


@dataclass(frozen=True)
class SamplingArea:
    """Where augmented tile centres may fall: the coarse cells holding both trails and lanes.

    ``cells`` holds the (K, 2) integer indices of the occupied square cells of side ``cell_m``, whose
    lower-left corner is ``origin + index * cell_m``. Centres are drawn uniformly over their union.
    """

    origin: tuple[float, float]
    cell_m: float
    cells: np.ndarray  # (K, 2) int64 cell indices (ix, iy)

    @classmethod
    def from_points(cls, trail_xy: np.ndarray, lane_xy: np.ndarray | None = None, *, cell_m: float = 5.0,
                    lane_margin_m: float = 5.0) -> SamplingArea:
        """Cells with a trail point that are at most ``lane_margin_m`` (rounded up to whole cells, in
        the Chebyshev sense) from a lane vertex; with ``lane_xy=None`` every trail cell counts.

        Args:
            trail_xy: (P, 2) world positions of moving vehicles.
            lane_xy: (L, 2) world lane vertices, densely enough sampled (about ``cell_m`` apart).
        """
        trail_xy = np.asarray(trail_xy, dtype=np.float64).reshape(-1, 2)
        if len(trail_xy) == 0:
            raise ValueError("a sampling area needs at least one trail point")
        origin = trail_xy.min(axis=0)
        trail_cells = np.unique(np.floor((trail_xy - origin) / cell_m).astype(np.int64), axis=0)
        if lane_xy is not None:
            lane_xy = np.asarray(lane_xy, dtype=np.float64).reshape(-1, 2)
            lane_cells = np.unique(np.floor((lane_xy - origin) / cell_m).astype(np.int64), axis=0)
            reach = int(np.ceil(lane_margin_m / cell_m))
            offsets = np.stack(np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1),
                                           indexing="ij"), axis=-1).reshape(-1, 2)
            near_lane = np.unique((lane_cells[:, None, :] + offsets[None]).reshape(-1, 2), axis=0)
            trail_cells = trail_cells[_rows_in(trail_cells, near_lane)]
            if len(trail_cells) == 0:
                raise ValueError("no trail point lies near a lane: nothing to sample tiles from")
        return cls((float(origin[0]), float(origin[1])), float(cell_m), trail_cells)

    def sample_centre(self, rng: np.random.Generator) -> tuple[float, float]:
        """A point drawn uniformly from the union of the cells."""
        cell = self.cells[rng.integers(len(self.cells))]
        offset = rng.random(2)
        x, y = (np.asarray(self.origin) + (cell + offset) * self.cell_m).tolist()
        return x, y


def _rows_in(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    """(R,) bool: which integer rows of (R, 2) ``rows`` occur in (T, 2) ``table``."""
    shift = int(max(np.abs(rows).max(initial=0), np.abs(table).max(initial=0))) + 1
    key_rows = rows[:, 0] * (2 * shift + 1) + rows[:, 1]
    key_table = table[:, 0] * (2 * shift + 1) + table[:, 1]
    return np.isin(key_rows, key_table)


def sample_tile(rng: np.random.Generator, *, area: SamplingArea, width_m: float, height_m: float,
                resolution_m: float, rotate: bool = True) -> Tile:
    """A random tile: centre uniform over ``area``, heading uniform in [-pi, pi) (0 when not ``rotate``)."""
    cx, cy = area.sample_centre(rng)
    theta = float(rng.uniform(-np.pi, np.pi)) if rotate else 0.0
    return Tile(cx, cy, theta, width_m, height_m, resolution_m)
