"""Jittered sample times of a recording (trailtr_pl.sim.clock) against a per-instant reference."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trailtr_pl.sim.clock import jitter_sample_times


def recording(step_s: float = 0.1, seed: int = 0, scale: int = 1) -> pd.DataFrame:
    """Three trails sampled on one clock, overlapping in time, rows grouped by trail."""
    rng = np.random.default_rng(seed)
    rows = []
    for trail, (first, count) in enumerate(((0, 40 * scale), (10, 25 * scale), (5, 60 * scale))):
        t = np.round((first + np.arange(count)) * step_s, 6)
        rows.append(pd.DataFrame({"trail_id": f"v{trail}", "t": t, "x": rng.normal(size=count),
                                  "y": rng.normal(size=count)}))
    return pd.concat(rows, ignore_index=True)


def reference_jitter(trails: pd.DataFrame, jitter_s: float, rng: np.random.Generator) -> pd.DataFrame:
    """One offset per distinct instant, drawn in increasing time order, looked up row by row."""
    offset = {}
    for instant in sorted({round(float(t), 6) for t in trails["t"]}):
        offset[instant] = rng.uniform(-jitter_s, jitter_s)
    out = trails.copy()
    out["t"] = [float(t) + offset[round(float(t), 6)] for t in trails["t"]]
    return out


def test_fast_jitter_equals_the_per_instant_reference():
    trails = recording()
    fast = jitter_sample_times(trails, 0.0005, np.random.default_rng(7))
    slow = reference_jitter(trails, 0.0005, np.random.default_rng(7))
    pd.testing.assert_frame_equal(fast, slow)


def test_rows_of_one_instant_share_their_offset_and_only_t_moves():
    trails = recording()
    jittered = jitter_sample_times(trails, 0.0005, np.random.default_rng(1))
    offset = jittered["t"] - trails["t"]
    assert (offset.abs() <= 0.0005).all() and offset.abs().max() > 0.0004
    per_instant = offset.groupby(trails["t"].round(6)).nunique()
    assert (per_instant == 1).all()
    pd.testing.assert_frame_equal(jittered.drop(columns="t"), trails.drop(columns="t"))
    for _, trail in jittered.groupby("trail_id"):
        assert np.all(np.diff(trail["t"].to_numpy()) > 0)


def test_gaps_straddle_the_step_as_a_real_sensor_logs_do():
    # Argoverse 2's sweeps: gaps of 0.0995 and 0.1002 s where every simulated gap is exactly 0.1 s.
    trails = recording(scale=20)  # 1,200 instants: the two shares (1/8 each in expectation) to within a few %
    jittered = jitter_sample_times(trails, 0.0005, np.random.default_rng(2))
    same = jittered["trail_id"].to_numpy()[1:] == jittered["trail_id"].to_numpy()[:-1]
    gaps = np.diff(jittered["t"].to_numpy())[same]
    assert 0.09 < (gaps < 0.0995).mean() < 0.16 and 0.09 < (gaps > 0.1005).mean() < 0.16
    assert np.all(np.abs(gaps - 0.1) <= 0.001 + 1e-12)


def test_zero_jitter_returns_the_frame_and_draws_nothing():
    trails = recording()
    rng = np.random.default_rng(3)
    assert jitter_sample_times(trails, 0.0, rng) is trails
    assert rng.uniform() == np.random.default_rng(3).uniform()


@pytest.mark.parametrize("jitter", [-0.001, float("nan")])
def test_negative_or_nan_jitter_is_refused(jitter):
    with pytest.raises(ValueError, match="clock jitter_s must be >= 0"):
        jitter_sample_times(recording(), jitter, np.random.default_rng(0))


def test_jitter_that_could_swap_samples_is_refused_naming_the_gap():
    with pytest.raises(ValueError, match=r"clock jitter_s 0.05 s must be below half .* \(0.1 s\)"):
        jitter_sample_times(recording(), 0.05, np.random.default_rng(0))
