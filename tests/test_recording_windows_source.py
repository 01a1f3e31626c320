"""RecordingWindowsSource: short recordings cut from long ones, checked against a loop over its definition."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trailtr_pl.format.dataset import find_datasets, read_dataset, write_dataset
from trailtr_pl.format.lanes import Lane
from trailtr_pl.format.meta import DatasetMeta
from trailtr_pl.format.trails import make_trails
from trailtr_pl.sources.windows import RecordingWindowsSource

LANES = [Lane(id="a", kind="lane", points=np.array([[0.0, 0.0], [100.0, 0.0]]), successors=("b",)),
         Lane(id="b", kind="lane", points=np.array([[100.0, 0.0], [200.0, 0.0]]))]


class TwoTowns:
    """A stand-in source: two recordings in subfolders, trails every 0.5 s at staggered times."""

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        for town, offset in (("town_a", 0.0), ("town_b", 7.0)):
            ids, times = [], []
            for trail in range(6):  # trail k is recorded from 10 k + offset s for 12 s
                t = np.arange(0.0, 12.0, 0.5) + 10 * trail + offset
                ids += [f"v{trail}"] * len(t)
                times.append(t)
            t = np.concatenate(times)
            trails = make_trails(trail_id=ids, t=t, x=t, y=np.zeros_like(t), width=1.8, speed=1.0, yaw=0.0)
            write_dataset(Path(out_dir) / "towns" / town, DatasetMeta(name=town, extra={"seed": 1}), trails, LANES)
        return [{"recording": "town_c", "reason": "stand-in skip"}]


def reference_windows(trails, starts, seconds):
    """Per window, the kept (trail_id, t) pairs, by a loop over every trail."""
    kept = []
    for start in starts:
        rows = set()
        for trail_id, group in trails.groupby("trail_id"):
            inside = [t for t in group["t"] if start <= t < start + seconds]
            if len(inside) >= 2:
                rows |= {(trail_id, float(t)) for t in inside}
        kept.append(rows)
    return kept


def test_windows_hold_exactly_the_points_of_their_time_span(tmp_path):
    source = RecordingWindowsSource(source=TwoTowns(), seconds=8.0, count=4, margin_s=2.0)
    skipped = source.build(tmp_path / "out")
    folders = find_datasets(tmp_path / "out")
    assert [f.name for f in folders] == [f"town_{c}_w8s_{k}" for c in "ab" for k in range(4)]
    assert all(f.parent == tmp_path / "out" / "towns" for f in folders)  # the source's layout is kept
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]  # staging removed
    assert skipped == [{"recording": "town_c", "reason": "stand-in skip"}]

    full = {}
    TwoTowns().build(tmp_path / "full")
    for folder in find_datasets(tmp_path / "full"):
        full[folder.name] = read_dataset(folder, derive=False)
    for folder in folders:
        window = read_dataset(folder, derive=False)
        parent = full[window.meta.extra["windowed_from"]]
        first, last = parent.trails["t"].min(), parent.trails["t"].max()
        k = int(folder.name.rsplit("_", 1)[1])
        start = np.linspace(first + 2.0, last - 2.0 - 8.0, 4)[k]
        assert window.meta.extra["window_s"] == [round(start, 3), round(start + 8.0, 3)]
        assert window.meta.extra["seed"] == 1  # the parent's extra is kept
        assert window.lanes == LANES  # lanes whole: the GT filter decides on the window's trails
        got = {(i, float(t)) for i, t in zip(window.trails["trail_id"], window.trails["t"], strict=True)}
        assert got == reference_windows(parent.trails, [start], 8.0)[0]


def test_single_window_starts_at_the_first_time_stamp_plus_margin():
    source = RecordingWindowsSource(source=TwoTowns(), seconds=30.0, count=1, margin_s=5.0)
    assert source.window_starts(100.0, 1000.0).tolist() == [105.0]
    # A recording shorter than the window: every window starts at the first stamp plus the margin.
    assert RecordingWindowsSource(source=TwoTowns(), seconds=30.0, count=3).window_starts(0.0, 10.0).tolist() \
        == [0.0, 0.0, 0.0]


def test_a_window_without_trails_is_skipped_and_reported(tmp_path):
    class Sparse:
        def build(self, out_dir: Path) -> None:
            # Windows [0, 10), [45.5, 55.5) (empty), [91, 101): the half-open last one leaves out the stamp at 101 s.
            t = np.array([0.0, 0.5, 100.0, 100.5, 101.0])
            trails = make_trails(trail_id=["a", "a", "b", "b", "b"], t=t, x=t, y=np.zeros(5), width=1.8)
            write_dataset(Path(out_dir) / "one", DatasetMeta(name="one"), trails, LANES)

    skipped = RecordingWindowsSource(source=Sparse(), seconds=10.0, count=3).build(tmp_path)
    assert [f.name for f in find_datasets(tmp_path)] == ["one_w10s_0", "one_w10s_2"]
    assert skipped == [{"recording": "one [45.5, 55.5) s", "reason": "no trail with two points in the 10 s window"}]


@pytest.mark.parametrize(("field", "kwargs"), [("seconds", {"seconds": 0.0, "count": 2}),
                                                 ("seconds", {"seconds": float("nan"), "count": 2}),
                                                 ("count", {"seconds": 5.0, "count": 0}),
                                                 ("count", {"seconds": 5.0, "count": 1.5}),
                                                 ("margin_s", {"seconds": 5.0, "count": 2, "margin_s": -1.0})])
def test_bad_settings_name_the_field_and_value(field, kwargs):
    with pytest.raises(ValueError, match=rf"RecordingWindowsSource: {field}="):
        RecordingWindowsSource(source=TwoTowns(), **kwargs)
