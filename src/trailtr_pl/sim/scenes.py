"""Roadside scenes: fixed observers that record every vehicle in a small area for a few seconds.

The fleet of ``trailtr_pl.sim.fleet`` sees the traffic around moving egos for as long as they drive. The
recorded traffic of CommonRoad (NGSIM's cameras on buildings, inD's drone over a junction, MONA's video)
is the other kind: every vehicle inside a fixed area, over a scene of a few seconds (4 s on the NGSIM
arterial ``USA_Lanker-1_1``). Such a scene turns all lanes that carry traffic into short dashes at
once, which the fleet's 15-minute recordings never show. ``record_scenes`` makes that kind of recording
from a simulation:

* ``count`` scenes per recording. A scene is centred on the position of a vehicle state drawn uniformly
  from the states moving at ``anchor_min_speed_mps`` or more (from all states if none does), so scenes
  fall where traffic flows (busy roads get more of them, as cameras do; centred on any state, 59 % of
  the recorded rows stood still in queues, against 31 % on CommonRoad). It lasts a duration drawn
  uniformly in ``[min_seconds, max_seconds]`` and starts a uniform share of that duration before the
  drawn state's time, so the state lies inside its own scene.
* A scene records every vehicle state with ``start <= t < start + duration`` within ``radius_m`` of its
  centre. Each contiguous stretch of one vehicle inside one scene becomes its own trail
  ``"<id>@<scene>#<k>"`` (kind "object"); stretches shorter than 2 points are dropped. Scenes may
  overlap; a vehicle seen by two of them at once is then two trails, as two datasets' recordings of
  the same street would be.

There are no ego trails: an infrastructure sensor has no vehicle of its own. A sensor model's clutter
(``false_track_rate_per_s``) is then counted per second of each recording's span, not per scene-second
(``trailtr_pl.sim.sensors``); the default ``sensor_source`` (``ground_truth``) has none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from trailtr_pl.format import sort_trails
from trailtr_pl.sim.fleet import split_visible_pieces


@dataclass(frozen=True)
class SceneRecorder:
    """How many roadside scenes a recording holds, how large and how long each one is."""

    count: int = 200
    radius_m: float = 60.0
    min_seconds: float = 3.0
    max_seconds: float = 10.0
    anchor_min_speed_mps: float = 2.0

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"SceneRecorder: count must be at least 1, got {self.count}")
        if not self.radius_m > 0:
            raise ValueError(f"SceneRecorder: radius_m must be positive, got {self.radius_m}")
        if not 0 < self.min_seconds <= self.max_seconds:
            raise ValueError(f"SceneRecorder: need 0 < min_seconds <= max_seconds, got "
                             f"{self.min_seconds} and {self.max_seconds}")


def draw_scenes(vehicles: pd.DataFrame, recorder: SceneRecorder, rng: np.random.Generator) -> pd.DataFrame:
    """(count rows) scene ``x``, ``y`` (centre), ``start`` and ``duration`` (s), drawn as the module says."""
    moving = np.flatnonzero(vehicles["speed"].to_numpy() >= recorder.anchor_min_speed_mps)
    candidates = moving if len(moving) else np.arange(len(vehicles))
    anchor = candidates[rng.integers(0, len(candidates), recorder.count)]
    duration = rng.uniform(recorder.min_seconds, recorder.max_seconds, recorder.count)
    lead = rng.uniform(0.0, 1.0, recorder.count) * duration
    return pd.DataFrame({
        "x": vehicles["x"].to_numpy()[anchor],
        "y": vehicles["y"].to_numpy()[anchor],
        "start": vehicles["t"].to_numpy()[anchor] - lead,
        "duration": duration,
    })


def record_scenes(vehicles: pd.DataFrame, recorder: SceneRecorder, *, seed: int = 0) -> pd.DataFrame:
    """What ``recorder.count`` roadside scenes record of the simulated traffic.

    ``vehicles``: trail-format frame with every simulated vehicle (kind "object"). Returns a trail-format
    frame (same columns and dtypes, sorted by (trail_id, t), RangeIndex) of object trails only.
    """
    if vehicles.empty:
        return vehicles.iloc[:0].reset_index(drop=True)
    vehicles = sort_trails(vehicles)
    scenes = draw_scenes(vehicles, recorder, np.random.default_rng(seed))
    # Rows in time order, so that a scene's time window is one slice.
    by_time = np.argsort(vehicles["t"].to_numpy(), kind="stable")
    times = vehicles["t"].to_numpy()[by_time]
    xy = vehicles[["x", "y"]].to_numpy()
    pieces = []
    for k, scene in enumerate(scenes.itertuples(index=False)):
        lo, hi = np.searchsorted(times, [scene.start, scene.start + scene.duration], side="left")
        rows = np.sort(by_time[lo:hi])  # back in (trail_id, t) order
        near = np.sum((xy[rows] - (scene.x, scene.y)) ** 2, axis=1) <= recorder.radius_m**2
        seen = split_visible_pieces(vehicles.iloc[rows].reset_index(drop=True), near)
        if seen.empty:  # e.g. its anchor was a vehicle's last state and nobody else was near
            continue
        parts = seen["trail_id"].str.rpartition("#")  # "<id>#<k>" -> "<id>@<scene>#<k>"
        seen["trail_id"] = parts[0] + f"@{k}#" + parts[2]
        seen["kind"] = "object"
        pieces.append(seen)
    out = pd.concat(pieces, ignore_index=True) if pieces else vehicles.iloc[:0]
    return sort_trails(out).astype(vehicles.dtypes.to_dict())
