"""Short recordings cut from long ones: a simulated town seen the way a real scene sees its streets.

A simulated town records 15 minutes of traffic, so its trails cover nearly every lane end to end; a real
scene lasts seconds (the shared AV2 and CommonRoad samples: track duration p95 10-16 s), so its trails
cover many lanes over part of their length, and its HD-map GT runs on past them. ``RecordingWindowsSource``
builds another source and replaces each of its recordings by ``count`` recordings, each holding only the
trail points recorded within one window of ``seconds``. The lanes are kept whole: the GT support filter
of the data pipeline then decides, on the window's trails alone, which lanes a tile's targets hold, as it
does for a real recording. Used for validation sets that look like the real samples
(``conf/dataset/sim_organic_short.yaml``), never for the towns a model trains on.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from trailtr_pl.sources.combined import Source


class RecordingWindowsSource:
    """Each recording of ``source`` becomes ``count`` recordings of ``seconds`` each.

    The windows' starts are spaced evenly from the recording's first time stamp plus ``margin_s`` to its
    last minus ``margin_s + seconds`` (so a single window starts at the first), and windows may overlap
    when ``count * seconds`` exceeds that span. A point belongs to a window when ``start <= t < start +
    seconds``; a trail keeps its points inside and is left out with fewer than two. Window ``k`` of a
    recording ``name`` is written to ``<name>_w<seconds>s_<k>`` with ``meta.extra["window_s"] = [start,
    end]`` and ``meta.extra["windowed_from"] = name``. A window without any trail of two points is
    skipped and reported (as converters report recordings they cannot read).
    """

    def __init__(self, *, source: Source, seconds: float, count: int, margin_s: float = 0.0) -> None:
        if not (np.isfinite(seconds) and seconds > 0):
            raise ValueError(f"RecordingWindowsSource: seconds={seconds!r}: expected a positive window length")
        if int(count) != count or count < 1:
            raise ValueError(f"RecordingWindowsSource: count={count!r}: expected a whole number of windows >= 1")
        if not (np.isfinite(margin_s) and margin_s >= 0):
            raise ValueError(f"RecordingWindowsSource: margin_s={margin_s!r}: expected a margin >= 0 seconds")
        self.source, self.seconds, self.count, self.margin_s = source, float(seconds), int(count), float(margin_s)

    def window_starts(self, first_s: float, last_s: float) -> np.ndarray:
        """(count,) start times of the windows of a recording whose time stamps run from first_s to last_s."""
        lo = first_s + self.margin_s
        hi = max(lo, last_s - self.margin_s - self.seconds)
        return np.linspace(lo, hi, self.count) if self.count > 1 else np.array([lo])

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Build ``source`` into a hidden staging folder of ``out_dir``, then write the windows beside it."""
        from trailtr_pl.format.dataset import find_datasets, read_dataset, write_dataset

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".full-", dir=out_dir))  # hidden: find_datasets skips it
        try:
            skipped = list(self.source.build(staging) or [])
            for folder in find_datasets(staging):
                dataset = read_dataset(folder, derive=False)
                trails = dataset.trails
                if trails.empty:
                    skipped.append({"recording": dataset.meta.name, "reason": "no trail points to cut windows from"})
                    continue
                times = trails["t"].to_numpy()
                written = 0
                for k, start in enumerate(self.window_starts(float(times.min()), float(times.max()))):
                    end = start + self.seconds
                    window = trails[(times >= start) & (times < end)]
                    points = window.groupby("trail_id", sort=False)["t"].transform("size")
                    window = window[points.to_numpy() >= 2].reset_index(drop=True)
                    name = f"{dataset.meta.name}_w{self.seconds:g}s_{k}"
                    if window.empty:
                        skipped.append({"recording": f"{dataset.meta.name} [{start:.1f}, {end:.1f}) s",
                                        "reason": f"no trail with two points in the {self.seconds:g} s window"})
                        continue
                    meta = replace(dataset.meta, name=name,
                                   extra={**dataset.meta.extra, "window_s": [round(start, 3), round(end, 3)],
                                          "windowed_from": dataset.meta.name})
                    write_dataset(out_dir / folder.relative_to(staging).parent / name, meta, window, dataset.lanes)
                    written += 1
                print(f"[windows] {dataset.meta.name}: {written} of {self.count} windows of {self.seconds:g} s written",
                      flush=True)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        return skipped
