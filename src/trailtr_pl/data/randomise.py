"""Domain randomisation of the trails an augmented training tile keeps (issue 15, item 2).

The trail-statistics report (``trailtr_pl.trail_stats``, README) finds simulated trails denser, closer to
a fixed side of the lane and less noisy than real ones. These pure functions perturb a tile's moving
segments before rasterisation; ``RandomTileDataset`` calls them with the sample's generator, so a sample
still depends only on (seed, epoch, index). Nothing here knows about configs or Lightning.

- ``sample_keep_fraction``: the share of a tile's trails it keeps, uniform or log-uniform in a range.
- ``TrailVertices`` / ``trail_vertices``: the points the segments of each trail share, their arc length
  along the trail and their unit normal (to the right of the direction of travel), so that a point
  moved for one segment moves identically for the next one and trails stay connected.
- ``lateral_displacement``: a per-trail constant offset plus a slow sinusoidal wander along the arc
  length, clipped to ``max_lateral_m``; positive towards the kerb (right in right-hand traffic, left
  in left-hand traffic), the sign convention of the report.
- ``turn_rate`` / ``turn_cut_shift``: the trail's heading change per metre around each point, and a
  sideways shift to the inside of the turns that cross the opposing traffic (left turns in right-hand
  traffic), growing with that rate: real drivers take those turns tighter than SUMO's internal lanes.
- ``RecordingWindow`` / ``window_mask``: keep only the segments recorded within a short time window,
  as if the tile came from a recording of a few seconds (real scenes last 10-20 s; a simulated town
  runs for 15 minutes), so lanes are driven over part of their length only.
- ``randomise_segments``: draws per-trail parameters (offset, wander, position-jitter level, yaw-noise
  level) and applies them to a subset of a dataset's segments.

Only the segments' endpoints and yaw change; GT lanes never move, so the model learns the lane centre
from trails that sit off it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from trailtr_pl.data.raster import Segments

KEEP_SCALES = ("uniform", "log")


def sample_keep_fraction(rng: np.random.Generator, low: float, high: float, scale: str = "uniform") -> float:
    """One keep fraction in ``[low, high]``: uniform, or log-uniform (uniform in log space) for ``"log"``.

    Both draw exactly one uniform number from ``rng``.
    """
    if scale == "uniform":
        return float(rng.uniform(low, high))
    if scale == "log":
        return float(np.exp(rng.uniform(np.log(low), np.log(high))))
    raise ValueError(f"keep fraction scale must be one of {KEEP_SCALES}, got {scale!r}")


def _range(name: str, value: tuple[float, float] | list[float], minimum: float = 0.0,
           strict: bool = False) -> tuple[float, float]:
    if len(value) != 2:
        raise ValueError(f"{name} must be [min, max], got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not (lo > minimum if strict else lo >= minimum) or not hi >= lo or not np.isfinite([lo, hi]).all():
        bound = "" if minimum == -np.inf else f"{minimum} {'<' if strict else '<='} "
        raise ValueError(f"{name} must satisfy {bound}min <= max, both finite, got {value!r}")
    return lo, hi


def _settings_from_mapping(cls: type, values: Any, what: str) -> Any:
    """``cls`` from a config mapping (unknown keys are an error naming ``what``), an instance, or None (off)."""
    if values is None:
        return cls()
    if isinstance(values, cls):
        return values
    unknown = set(values) - set(cls.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown {what} keys: {', '.join(sorted(unknown))}")
    return cls(**values)


@dataclass(frozen=True)
class RecordingWindow:
    """A short recording cut from a long one (off by default).

    probability: the share of tiles that keep only the segments recorded in one window.
    seconds: the window's length, log-uniform in this range; its centre is the start time of one of
        the tile's segments drawn uniformly, so a window always holds some traffic.
    """

    probability: float = 0.0
    seconds: tuple[float, float] = (8.0, 60.0)

    def __post_init__(self) -> None:
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"recording window probability must lie in [0, 1], got {self.probability}")
        object.__setattr__(self, "seconds", _range("recording window seconds", self.seconds, strict=True))

    @classmethod
    def from_mapping(cls, values: RecordingWindow | dict | None) -> RecordingWindow:
        """From a config mapping (unknown keys are an error), an instance, or None (off)."""
        return _settings_from_mapping(cls, values, "recording window")

    @property
    def active(self) -> bool:
        return self.probability > 0


def window_mask(times: np.ndarray, rng: np.random.Generator, window: RecordingWindow) -> np.ndarray:
    """(S,) bool: the segments (start times ``times`` (S,), s) inside one window drawn as ``window`` says.

    Draws nothing when the window is off; otherwise one uniform number (is this tile windowed?) and, for
    a windowed tile, its length and centre. All True when the tile is not windowed or has no segments.
    """
    keep = np.ones(len(times), dtype=bool)
    if not window.active or len(times) == 0 or rng.uniform() >= window.probability:
        return keep
    lo, hi = window.seconds
    length = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    centre = float(times[rng.integers(len(times))])
    return (times >= centre - length / 2) & (times <= centre + length / 2)


@dataclass(frozen=True)
class TrailRandomisation:
    """Per-trail perturbations of the kept trails (all off by default).

    lateral_offset_mean_m, lateral_offset_std_m: each trail is shifted sideways by a constant drawn from
        a normal distribution (positive towards the kerb).
    wander_amplitude_m: each trail also wanders sideways by ``A sin(2 pi s / L + phase)`` along its arc
        length s, with A uniform in this range, L log-uniform in ``wander_wavelength_m`` and the phase
        uniform.
    max_lateral_m: the total sideways shift (offset + wander) is clipped to +- this.
    position_jitter_m: each trail gets an isotropic Gaussian position noise of std uniform in this range,
        drawn independently per point (a point shared by two segments moves once).
    yaw_noise_deg: each trail gets a Gaussian noise on its recorded yaw of std uniform in this range
        (degrees), drawn per segment. The trail grid takes directions from the displacement and uses the
        yaw only for segments that hardly move, so this matters little to the grid; the jitter is what
        widens the directions it sees.
    turn_cut_m: each trail cuts the inside of its turns away from the kerb (left turns in right-hand
        traffic) by a distance uniform in this range, in full where it turns at least as sharply as a
        circle of ``turn_cut_radius_m`` and in proportion to its turn rate below that
        (``turn_cut_shift``); it adds to the offset and wander before the clip. A negative cut takes the
        turn wide instead (towards the kerb), as some real drivers do; the range may span both signs.
        Turns towards the kerb are left as simulated.
    """

    lateral_offset_mean_m: float = 0.0
    lateral_offset_std_m: float = 0.0
    wander_amplitude_m: tuple[float, float] = (0.0, 0.0)
    wander_wavelength_m: tuple[float, float] = (30.0, 150.0)
    max_lateral_m: float = 3.0
    position_jitter_m: tuple[float, float] = (0.0, 0.0)
    yaw_noise_deg: tuple[float, float] = (0.0, 0.0)
    turn_cut_m: tuple[float, float] = (0.0, 0.0)
    turn_cut_radius_m: float = 20.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.lateral_offset_mean_m):
            raise ValueError(f"lateral_offset_mean_m must be finite, got {self.lateral_offset_mean_m}")
        if not self.lateral_offset_std_m >= 0:
            raise ValueError(f"lateral_offset_std_m must be >= 0, got {self.lateral_offset_std_m}")
        if not self.max_lateral_m > 0:
            raise ValueError(f"max_lateral_m must be > 0, got {self.max_lateral_m}")
        if not self.turn_cut_radius_m > 0:
            raise ValueError(f"turn_cut_radius_m must be > 0, got {self.turn_cut_radius_m}")
        # Lists from a config become tuples, so the object stays hashable and comparable.
        for name, strict in (("wander_amplitude_m", False), ("wander_wavelength_m", True),
                             ("position_jitter_m", False), ("yaw_noise_deg", False)):
            object.__setattr__(self, name, _range(name, getattr(self, name), strict=strict))
        # Signed: negative cuts take turns wide.
        object.__setattr__(self, "turn_cut_m", _range("turn_cut_m", self.turn_cut_m, minimum=-np.inf))

    @classmethod
    def from_mapping(cls, values: TrailRandomisation | dict | None) -> TrailRandomisation:
        """From a config mapping (unknown keys are an error), an instance, or None (all off)."""
        return _settings_from_mapping(cls, values, "trail randomisation")

    @property
    def turn_cut(self) -> bool:
        return self.turn_cut_m != (0.0, 0.0)

    @property
    def lateral(self) -> bool:
        """Whether trails move sideways at all (offset, wander or turn cut)."""
        return (self.lateral_offset_mean_m != 0 or self.lateral_offset_std_m > 0 or self.wander_amplitude_m[1] > 0
                or self.turn_cut)

    @property
    def jitter(self) -> bool:
        return self.position_jitter_m[1] > 0

    @property
    def yaw_noise(self) -> bool:
        return self.yaw_noise_deg[1] > 0

    @property
    def active(self) -> bool:
        return self.lateral or self.jitter or self.yaw_noise

    @property
    def reach_m(self) -> float:
        """How far a point can move (4 std of the largest jitter): the padding of a tile's segment query."""
        return (self.max_lateral_m if self.lateral else 0.0) + 4.0 * self.position_jitter_m[1]


@dataclass(frozen=True)
class TrailVertices:
    """The points of a ``Segments``' trails: segment k runs from point ``start_id[k]`` to ``end_id[k]``.

    Consecutive segments of one trail that share an endpoint (the usual case) share the point id; a
    trail broken by dropped segments (slow or too long) starts a new point after the gap.
    """

    start_id: np.ndarray  # (S,) int64
    end_id: np.ndarray  # (S,) int64
    arc_m: np.ndarray  # (P,) float64 distance along the trail's kept segments from its first point
    normal: np.ndarray  # (P, 2) float64 unit normal, to the right of the direction of travel
    trail_first: np.ndarray  # (P,) int64 id of the first point of the point's trail
    trail_last: np.ndarray  # (P,) int64 id of the last point of the point's trail
    turn_per_m: np.ndarray  # (P,) float64 ``turn_rate`` over ``TURN_WINDOW_M``, 1/m, counter-clockwise positive


def _unit(vectors: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    norm = np.hypot(vectors[:, 0], vectors[:, 1])
    ok = norm > 1e-9
    out = fallback.copy()
    out[ok] = vectors[ok] / norm[ok, None]
    return out


def trail_vertices(segments: Segments) -> TrailVertices:
    """The shared points of ``segments`` (in the order ``segments_from_trails`` writes them: by trail,
    then time), with their arc lengths and normals.

    A point's direction is the segment's; where two segments meet it is their bisector (the normalised
    sum of both unit directions, the next segment's direction where they reverse). Segments that do
    not move use their yaw as direction.
    """
    count = len(segments)
    if count == 0:
        empty = np.zeros(0, dtype=np.int64)
        return TrailVertices(empty, empty.copy(), np.zeros(0), np.zeros((0, 2)), empty.copy(), empty.copy(), np.zeros(0))
    yaw_dir = np.stack([np.cos(segments.yaw), np.sin(segments.yaw)], axis=1)
    delta = segments.end - segments.start
    direction = _unit(delta, yaw_dir)
    length = np.hypot(delta[:, 0], delta[:, 1])
    same_trail = np.zeros(count, dtype=bool)
    same_trail[1:] = segments.trail[1:] == segments.trail[:-1]
    joined = same_trail.copy()
    joined[1:] &= np.all(segments.start[1:] == segments.end[:-1], axis=1)
    # Every segment adds its end point, and its start point unless it continues the previous segment.
    end_id = np.cumsum(1 + (~joined)) - 1
    start_id = end_id - 1
    points = int(end_id[-1]) + 1

    # Arc length within the trail: the running sum of lengths, restarted at each trail's first segment.
    total = np.cumsum(length)
    before = total - length  # sum of all earlier segments' lengths
    first = np.flatnonzero(~same_trail)
    base = np.repeat(before[first], np.diff(np.append(first, count)))
    arc_end = total - base
    arc_start = np.concatenate([[0.0], arc_end[:-1]])
    arc_start[~same_trail] = 0.0
    arc = np.zeros(points)
    arc[end_id] = arc_end
    arc[start_id[~joined]] = arc_start[~joined]

    tangent = np.zeros((points, 2))
    tangent[end_id] = direction
    tangent[start_id[~joined]] = direction[~joined]
    inner = np.flatnonzero(joined)  # segment k continues k - 1 at point start_id[k]
    bisector = _unit(direction[inner - 1] + direction[inner], direction[inner])
    tangent[start_id[inner]] = bisector
    normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)

    # A trail's points are consecutive ids: its first is its first segment's start, its last the end
    # of the segment before the next trail's first.
    first_point = start_id[first]
    last_point = np.append(first_point[1:] - 1, points - 1)
    extent = np.diff(np.append(first_point, points))
    trail_first = np.repeat(first_point, extent).astype(np.int64)
    trail_last = np.repeat(last_point, extent).astype(np.int64)
    return TrailVertices(start_id.astype(np.int64), end_id.astype(np.int64), arc, normal, trail_first, trail_last,
                         turn_rate(arc, normal, trail_first, trail_last))


# The turn rate is a curvature smoothed over about two car lengths: at 10 Hz a point is 0.8 m from the
# next, and a few centimetres of box noise would otherwise read as sharp turns.
TURN_WINDOW_M = 10.0


def turn_rate(arc_m: np.ndarray, normal: np.ndarray, trail_first: np.ndarray, trail_last: np.ndarray,
              window_m: float = TURN_WINDOW_M) -> np.ndarray:
    """(P,) signed heading change per metre at each point (1/m, counter-clockwise positive), from the
    ``TrailVertices`` fields of the same names.

    The heading is the points' direction of travel (from ``normal``), unwrapped along the trail; the
    rate at a point is the heading change between the last point of its trail at least ``window_m / 2``
    behind it and the first at least as far ahead (the trail's ends where it is shorter), over their arc
    distance: a curvature smoothed over about ``window_m``, so that the kinks of a few noisy samples do
    not count as turns. Zero where that distance is zero (a trail of one point, or stops).
    """
    count = len(arc_m)
    if count == 0:
        return np.zeros(0)
    heading = np.arctan2(normal[:, 0], -normal[:, 1])
    step = np.angle(np.exp(1j * np.diff(heading)))  # wrapped to (-pi, pi]
    step[trail_first[1:] == np.arange(1, count)] = 0.0  # no turn across two trails
    unwrapped = np.concatenate([[0.0], np.cumsum(step)])
    # Arc length made non-decreasing over the whole array: each trail starts beyond the previous one's end.
    rank = np.cumsum(trail_first == np.arange(count)) - 1
    along = arc_m + rank * (arc_m.max() + window_m + 1.0)
    ahead = np.minimum(np.searchsorted(along, along + window_m / 2, side="left"), trail_last)
    behind = np.maximum(np.searchsorted(along, along - window_m / 2, side="right") - 1, trail_first)
    distance = along[ahead] - along[behind]
    rate = np.zeros(count)
    moved = distance > 1e-9
    rate[moved] = (unwrapped[ahead] - unwrapped[behind])[moved] / distance[moved]
    return rate


def turn_cut_shift(rate_per_m: np.ndarray, cut_m: np.ndarray, radius_m: float) -> np.ndarray:
    """(P,) sideways shift (positive towards the kerb) of points turning at ``rate_per_m``
    (counter-clockwise positive, in the kerb-mirrored frame: positive = away from the kerb) for trails
    that cut ``cut_m`` (P,): ``-cut * min(1, rate * radius)`` on turns away from the kerb, zero on the
    others. A negative ``cut_m`` shifts towards the kerb: the turn taken wide."""
    return -cut_m * np.clip(rate_per_m * radius_m, 0.0, 1.0)


def lateral_displacement(arc_m: np.ndarray, offset_m: np.ndarray, amplitude_m: np.ndarray, wavelength_m: np.ndarray,
                         phase: np.ndarray, max_lateral_m: float, turn_shift_m: np.ndarray | float = 0.0) -> np.ndarray:
    """(P,) sideways shift of points at arc length ``arc_m``: ``offset + amplitude sin(2 pi arc / wavelength
    + phase) + turn_shift``, clipped to +- ``max_lateral_m``; the other arrays are the points' trails'
    parameters (P,), ``turn_shift_m`` the points' ``turn_cut_shift``."""
    shift = offset_m + amplitude_m * np.sin(2 * np.pi * arc_m / wavelength_m + phase) + turn_shift_m
    return np.clip(shift, -max_lateral_m, max_lateral_m)


@dataclass(frozen=True)
class TrailParameters:
    """Per-trail draws of ``sample_trail_parameters``, each (T,) for T trails."""

    offset_m: np.ndarray
    amplitude_m: np.ndarray
    wavelength_m: np.ndarray
    phase: np.ndarray
    jitter_m: np.ndarray
    yaw_noise_rad: np.ndarray
    turn_cut_m: np.ndarray


def sample_trail_parameters(rng: np.random.Generator, trails: int, settings: TrailRandomisation) -> TrailParameters:
    """Per-trail parameters for ``trails`` trails; components that are off draw nothing and are zero."""
    zeros = np.zeros(trails)
    offset, amplitude, wavelength, phase = zeros, zeros, np.ones(trails), zeros
    if settings.lateral:
        offset = rng.normal(settings.lateral_offset_mean_m, settings.lateral_offset_std_m, trails)
        amplitude = rng.uniform(*settings.wander_amplitude_m, trails)
        lo, hi = settings.wander_wavelength_m
        wavelength = np.exp(rng.uniform(np.log(lo), np.log(hi), trails))
        phase = rng.uniform(0.0, 2 * np.pi, trails)
    jitter = rng.uniform(*settings.position_jitter_m, trails) if settings.jitter else zeros
    yaw = np.deg2rad(rng.uniform(*settings.yaw_noise_deg, trails)) if settings.yaw_noise else zeros
    # Drawn last, so the draws of settings without a turn cut are those of before it existed.
    cut = rng.uniform(*settings.turn_cut_m, trails) if settings.turn_cut else zeros
    return TrailParameters(offset, amplitude, wavelength, phase, jitter, yaw, cut)


def randomise_segments(segments: Segments, vertices: TrailVertices, index: np.ndarray, rng: np.random.Generator,
                       settings: TrailRandomisation, *, lefthand: bool = False) -> Segments:
    """``segments.take(index)`` with its trails perturbed as ``settings`` says (the class docstring).

    ``vertices`` belongs to the whole ``segments`` (``trail_vertices(segments)``), ``index`` the sorted
    segments of one tile. Parameters are drawn per trail of the subset in ascending trail order, then
    jitter per point in ascending point order, then yaw noise per segment, so the result depends only
    on the subset and on ``rng``.
    """
    subset = segments.take(index)
    if not settings.active or len(subset) == 0:
        return subset
    trails, trail_of = np.unique(subset.trail, return_inverse=True)
    params = sample_trail_parameters(rng, len(trails), settings)
    ids = np.concatenate([vertices.start_id[index], vertices.end_id[index]])
    points, first, point_of = np.unique(ids, return_index=True, return_inverse=True)
    count = len(subset)
    # Each point's position and trail, from the first segment end that names it (all agree).
    xy = np.concatenate([subset.start, subset.end])[first]
    point_trail = np.concatenate([trail_of, trail_of])[first]
    if settings.lateral:
        # The sign of "towards the kerb" along the right-hand normal; away from the kerb is counter-clockwise
        # in right-hand traffic, clockwise in left-hand.
        kerb_side = -1.0 if lefthand else 1.0
        turn_shift = 0.0
        if settings.turn_cut:
            rate = vertices.turn_per_m[points] * kerb_side
            turn_shift = turn_cut_shift(rate, params.turn_cut_m[point_trail], settings.turn_cut_radius_m)
        shift = lateral_displacement(vertices.arc_m[points], params.offset_m[point_trail],
                                     params.amplitude_m[point_trail], params.wavelength_m[point_trail],
                                     params.phase[point_trail], settings.max_lateral_m, turn_shift)
        xy = xy + kerb_side * shift[:, None] * vertices.normal[points]
    if settings.jitter:
        xy = xy + rng.standard_normal((len(points), 2)) * params.jitter_m[point_trail, None]
    yaw = subset.yaw
    if settings.yaw_noise:
        yaw = yaw + rng.standard_normal(count) * params.yaw_noise_rad[trail_of]
    return Segments(xy[point_of[:count]], xy[point_of[count:]], yaw, subset.speed, subset.width, subset.trail,
                    subset.time)
