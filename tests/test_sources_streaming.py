"""Converter plumbing for city-scale releases: ordered parallel conversion and streamed location datasets."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trailtr_pl.format import DatasetMeta, Lane, TrailFormatError, make_trails, read_dataset
from trailtr_pl.sources.lane_crop import lanes_near
from trailtr_pl.sources.parallel import iter_recordings
from trailtr_pl.sources.streamed_location import StreamedLocation


def _square(value: int) -> int:
    return value * value


@pytest.mark.parametrize("workers", [1, 2])
def test_iter_recordings_yields_in_input_order(workers: int) -> None:
    assert list(iter_recordings(_square, list(range(9)), workers=workers, label="t")) == [v * v for v in range(9)]


def _recording(name: str, x0: float) -> pd.DataFrame:
    xs = x0 + np.arange(0.0, 40.0, 2.0)
    return make_trails(trail_id=[f"{name}:car"] * len(xs) + [f"{name}:ego"] * len(xs), t=np.r_[xs, xs] - x0,
                       x=np.r_[xs, xs], y=np.r_[np.zeros_like(xs), np.full_like(xs, 3.5)] + 5_000_000.0,
                       width=1.8, recording=name)


def test_streamed_location_equals_writing_the_whole_location(tmp_path) -> None:
    recordings = [_recording("log-a", 600_000.0), _recording("log-b", 600_100.0), _recording("log-c", 600_030.0)]
    lanes_world = [Lane("near", "lane", np.array([[600_000.0, 5_000_001.0], [600_050.0, 5_000_001.0]])),
                   Lane("far", "lane", np.array([[601_000.0, 5_000_000.0], [601_050.0, 5_000_000.0]]))]
    stream = StreamedLocation(tmp_path / "scratch.parquet", rows_per_chunk=7)
    for frame in recordings:
        stream.append(frame, source=frame["recording"].iloc[0])

    def shifted_lanes(origin):
        return [Lane(lane.id, lane.kind, lane.points - np.asarray(origin), lane.successors) for lane in lanes_world]

    stream.finish(tmp_path / "loc", margin_m=5.0, lanes=shifted_lanes,
                  meta=lambda origin, n: DatasetMeta(name=f"loc-{n}", origin=origin))
    data = read_dataset(tmp_path / "loc", derive=False)
    whole = pd.concat(recordings, ignore_index=True)
    origin = tuple(np.round(whole[["x", "y"]].to_numpy().mean(axis=0)))
    assert data.meta.origin == origin and data.meta.name == "loc-3"
    expected = whole.assign(x=whole["x"] - origin[0], y=whole["y"] - origin[1])
    pd.testing.assert_frame_equal(data.trails, expected, check_exact=False, rtol=0, atol=1e-9)
    assert [lane.id for lane in data.lanes] == [lane.id for lane in lanes_near(shifted_lanes(origin), expected,
                                                                               margin_m=5.0)] == ["near"]
    assert not (tmp_path / "scratch.parquet").exists()


def test_streamed_location_refuses_recordings_out_of_order(tmp_path) -> None:
    stream = StreamedLocation(tmp_path / "scratch.parquet")
    stream.append(_recording("log-b", 0.0), source="log-b")
    with pytest.raises(TrailFormatError, match="log-a: column 'trail_id'.*sorted"):
        stream.append(_recording("log-a", 0.0), source="log-a")
