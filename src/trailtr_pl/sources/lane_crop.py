"""Keeping only the part of a city-wide map that a split's trails drive through."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from trailtr_pl.format import Lane


def lanes_near(lanes: list[Lane], trails: pd.DataFrame, *, margin_m: float) -> list[Lane]:
    """Lanes with a point within ``margin_m`` of a trail point; successors limited to the kept lanes.

    Cropping keeps geographically disjoint splits disjoint in their maps too, and keeps lanes.geojson
    small (a whole city has tens of thousands of lanes).
    """
    return lanes_near_points(lanes, trails[["x", "y"]].to_numpy(), margin_m=margin_m)


def lanes_near_points(lanes: list[Lane], xy: np.ndarray, *, margin_m: float) -> list[Lane]:
    """``lanes_near`` for (P, 2) trail points (e.g. the occupied cells of a streamed conversion)."""
    tree = cKDTree(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
    kept = [lane for lane in lanes if np.isfinite(tree.query(lane.points, distance_upper_bound=margin_m)[0]).any()]
    ids = {lane.id for lane in kept}
    return [Lane(id=lane.id, kind=lane.kind, points=lane.points, width=lane.width,
                 successors=tuple(s for s in lane.successors if s in ids)) for lane in kept]
