"""Filling unknown heading and speed from consecutive positions of each trail, and thinning trails to a
coarser sampling interval."""

from __future__ import annotations

import numpy as np
import pandas as pd


def derive_motion(trails: pd.DataFrame) -> pd.DataFrame:
    """Return a copy of a canonical, sorted trails frame with NaN ``yaw``/``speed`` filled where possible.

    The velocity at row i is a finite difference within its trail: forward at a trail's first point,
    central inside, and at the last point the previous segment's value. ``speed`` = |v|,
    ``yaw`` = atan2(vy, vx) wrapped to (-pi, pi]. Known values are kept. Single-point trails stay NaN,
    and so does ``yaw`` where the vehicle did not move (zero displacement has no heading; calling it 0
    would paint parked cars as driving east).
    """
    ids = trails["trail_id"].to_numpy(dtype=object)
    t = trails["t"].to_numpy(dtype=np.float64)
    x = trails["x"].to_numpy(dtype=np.float64)
    y = trails["y"].to_numpy(dtype=np.float64)
    rows = np.arange(len(trails))
    same_as_next = np.r_[ids[1:] == ids[:-1], False]
    same_as_prev = np.r_[False, ids[1:] == ids[:-1]]
    # Pointing a missing neighbour at the row itself turns the central difference into a one-sided one
    # at trail ends, and into 0/0 (NaN) for single-point trails.
    after = np.where(same_as_next, rows + 1, rows)
    before = np.where(same_as_prev, rows - 1, rows)
    dt = t[after] - t[before]
    dx = x[after] - x[before]
    dy = y[after] - y[before]
    has_motion = dt > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(has_motion, np.hypot(dx, dy) / np.where(has_motion, dt, 1.0), np.nan)
    moved = has_motion & ((dx != 0) | (dy != 0))
    yaw = np.where(moved, wrap_angle(np.arctan2(dy, dx)), np.nan)

    out = trails.copy()
    known_yaw = out["yaw"].to_numpy(dtype=np.float64)
    known_speed = out["speed"].to_numpy(dtype=np.float64)
    out["yaw"] = np.where(np.isnan(known_yaw), yaw, known_yaw)
    out["speed"] = np.where(np.isnan(known_speed), speed, known_speed)
    return out


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap radians to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2 * np.pi)


def thin_trails(trails: pd.DataFrame, interval_s: float) -> pd.DataFrame:
    """Keep one row per ``interval_s`` of each trail of a canonical, sorted trails frame.

    Time from a trail's first row is cut into windows [k * interval_s, (k + 1) * interval_s), and the first
    row in each window is kept, so a 10 Hz recording thinned to 0.5 s keeps every fifth row and a recording
    already that coarse keeps every row. Why: a trail adds one count per segment to every cell that the
    segment's footprint covers, so the same drive recorded at 10 Hz paints several times the counts of the
    simulation's 0.5 s sampling wherever it is slow; thinning makes a recording look sampled like the
    training data. Kept rows keep their columns (recorded or derived ``yaw``/``speed`` included).
    """
    if not (np.isfinite(interval_s) and interval_s > 0):
        raise ValueError(f"interval_s={interval_s!r}: expected a finite number of seconds > 0")
    if len(trails) == 0:
        return trails.copy()
    ids = trails["trail_id"].to_numpy(dtype=object)
    t = trails["t"].to_numpy(dtype=np.float64)
    starts = np.r_[True, ids[1:] != ids[:-1]]
    first_row = np.maximum.accumulate(np.where(starts, np.arange(len(trails)), 0))
    # The small slack keeps a row that lands on a window edge up to float rounding (0.1 * 5 != 0.5)
    # in the window it starts.
    window = np.floor((t - t[first_row]) / interval_s + 1e-6).astype(np.int64)
    keep = starts | np.r_[True, window[1:] != window[:-1]]
    return trails.loc[keep].reset_index(drop=True)
