"""The tile grid: the one seam between data and model.

``GridSpec`` says what a tile is (its size in metres and the cell size), what the trail grid on it holds
(direction bins, the speed channel, smoothing, normalisation and the segments that are drawn) and how many
points a centerline has. The data module renders tiles with it; the network takes its channel count and
``num_points`` from it; the loss, the metric, the rule-based baseline, map inference and the benchmarks
read the tile size and resolution from it. Nothing else carries a default tile size, resolution or
``num_points``: every caller passes its GridSpec (entry points and benchmarks name ``PAPER_GRID``).

The Hydra configs build it once from the top-level ``grid`` node (``conf/train.yaml``), whose values
are the user-facing keys ``bins``, ``speed_channel``, ``sigma`` and ``data.tile_width_m``,
``data.resolution_m``, ``data.num_points``, ...; a ``train`` checkpoint stores that node, and
``trailtr_pl.checkpoint.load_model`` rebuilds the GridSpec of older checkpoints from their ``data`` keys.

This module sits at the bottom of the package: it imports nothing of it but the error types.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

from trailtr_pl.errors import ConfigError

Normalise = Literal["none", "log1p"]
NORMALISE = ("none", "log1p")


class GridValueError(ConfigError):
    """A GridSpec field outside its allowed values; ``field``, ``value`` and ``expected`` say which."""

    def __init__(self, field: str, value: Any, expected: str) -> None:
        self.field, self.value, self.expected = field, value, expected
        super().__init__(f"{field}={value!r}: expected {expected}")


def _integer(name: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise GridValueError(name, value, f"an integer >= {minimum}")


def _number(name: str, value: Any, minimum: float, *, strict: bool, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = value > minimum if strict else value >= minimum
    if not ok:
        relation = ">" if strict else ">="
        raise GridValueError(name, value, f"a finite number {relation} {float(minimum)}"
                                          f"{' or null' if allow_none else ''}")


@dataclass(frozen=True)
class GridSpec:
    """Tile geometry, trail-grid settings and points per line (paper: 60 m x 30 m at 0.3 m, 6 bins + speed,
    sigma 2 cells, m = 20).

    Attributes:
        tile_width_m, tile_height_m: tile size along its x (columns) and y (rows) axes.
        resolution_m: cell size; the grid is ``shape`` = (H, W) cells.
        bins: direction channels n; speed_channel: a mean-speed channel after them.
        sigma: Gaussian smoothing of the direction channels, in cells (0: none).
        normalise: ``none`` or ``log1p`` of the direction counts.
        min_speed_mps: slower segments (parked vehicles) are not rasterised.
        min_footprint_m: footprint width floor; None: one cell.
        speed_scale_mps: the speed channel is mean speed / this (1: m/s).
        num_points: points per centerline, m (ground truth and network alike).
        trail_interval_s: trails are thinned to one point per this many seconds before they are drawn
            (``format.thin_trails``), so recordings sampled finer than the training data paint the same
            counts; None: drawn as recorded. The GT support filter always sees the recorded trails.
    """

    tile_width_m: float = 60.0
    tile_height_m: float = 30.0
    resolution_m: float = 0.3
    bins: int = 6
    speed_channel: bool = True
    sigma: float = 2.0
    normalise: Normalise = "none"
    min_speed_mps: float = 1.0
    min_footprint_m: float | None = None
    speed_scale_mps: float = 1.0
    num_points: int = 20
    trail_interval_s: float | None = None

    def __post_init__(self) -> None:
        # In the order the settings checks of the entry points named them before (the first bad one is reported).
        _integer("bins", self.bins, 1)
        if not isinstance(self.speed_channel, bool):
            raise GridValueError("speed_channel", self.speed_channel, "true or false")
        _number("sigma", self.sigma, 0.0, strict=False)
        for name in ("tile_width_m", "tile_height_m", "resolution_m", "speed_scale_mps"):
            _number(name, getattr(self, name), 0.0, strict=True)
        if self.normalise not in NORMALISE:
            raise GridValueError("normalise", self.normalise, f"one of {', '.join(NORMALISE)}")
        _number("min_speed_mps", self.min_speed_mps, 0.0, strict=False)
        _number("min_footprint_m", self.min_footprint_m, 0.0, strict=True, allow_none=True)
        _integer("num_points", self.num_points, 2)
        _number("trail_interval_s", self.trail_interval_s, 0.0, strict=True, allow_none=True)
        for name in ("tile_width_m", "tile_height_m", "resolution_m", "sigma", "min_speed_mps", "speed_scale_mps"):
            object.__setattr__(self, name, float(getattr(self, name)))
        for name in ("min_footprint_m", "trail_interval_s"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (H, W) in cells."""
        return int(round(self.tile_height_m / self.resolution_m)), int(round(self.tile_width_m / self.resolution_m))

    @property
    def channels(self) -> int:
        """Grid channels C: the direction bins, plus the speed channel when it is on."""
        return self.bins + int(self.speed_channel)

    @property
    def tile_size_m(self) -> tuple[float, float]:
        """(width, height) in metres: also the metres per normalised unit of (u, v)."""
        return self.tile_width_m, self.tile_height_m

    @property
    def metres_per_unit(self) -> tuple[float, float]:
        """Metres per normalised unit of u (columns) and v (rows); normalised coordinates span [0, 1]."""
        return self.tile_size_m

    def to_dict(self) -> dict[str, Any]:
        """Plain values (for checkpoints, fingerprints and metrics.json)."""
        return asdict(self)

    def replace(self, **changes: Any) -> GridSpec:
        return GridSpec(**(self.to_dict() | changes))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], *, keys: Mapping[str, str] | None = None) -> GridSpec:
        """The GridSpec of the fields found in ``values`` (other entries are ignored, missing fields keep
        their defaults). ``keys`` names each field as the user typed it (``resolution_m`` ->
        ``data.resolution_m``) in the error of a bad value."""
        given = {f.name: values[f.name] for f in fields(cls) if f.name in values}
        try:
            return cls(**given)
        except GridValueError as error:
            name = (keys or {}).get(error.field, error.field)
            raise GridValueError(name, error.value, error.expected) from None


GRID_FIELDS = tuple(f.name for f in fields(GridSpec))
# The paper's grid: the only place the default tile size and resolution are written down.
PAPER_GRID = GridSpec()
