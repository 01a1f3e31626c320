"""Argoverse 2 source for ``prepare``: sensor logs and forecasting scenarios, one dataset per log."""

from __future__ import annotations

from pathlib import Path

from trailtr_pl.format import write_dataset
from trailtr_pl.sources.av2_forecasting import convert_av2_scenario
from trailtr_pl.sources.av2_sensor import (
    ANNOTATION_FILES,
    POSES_FILE,
    annotations_file,
    convert_av2_sensor_log,
)
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError, require_dir
from trailtr_pl.sources.parallel import Skipped, convert_recordings

AV2_LAYOUT = """  <root>/**/<log_id>/annotations.feather (or annotations_with_ego.feather), city_SE3_egovehicle.feather,
      map/log_map_archive_*.json (sensor dataset logs, e.g. <root>/sensor/train/<log_id>/)
  <root>/**/<scenario_id>/scenario_<scenario_id>.parquet, log_map_archive_<scenario_id>.json
      (motion-forecasting scenarios)"""


def find_av2_recordings(root: Path) -> list[Path]:
    """Every sensor-log or forecasting-scenario folder below ``root``, sorted by path."""
    sensor = {p.parent for name in ANNOTATION_FILES for p in root.rglob(name)}
    forecasting = {p.parent for p in root.rglob("scenario_*.parquet")}
    return sorted(sensor | forecasting)


def find_unusable_logs(root: Path, recordings: list[Path]) -> list[Skipped]:
    """Folders that look like sensor logs (they hold ego poses) but lack the box annotations."""
    usable = set(recordings)
    return [Skipped(recording=str(p.parent), reason=f"lacks {' or '.join(ANNOTATION_FILES)} (the vehicle boxes)")
            for p in sorted(root.rglob(POSES_FILE)) if p.parent not in usable]


def convert_av2_recording(task: tuple[Path, Path]) -> Path:
    """Convert one recording folder and write it to ``out_dir/<recording name>``; returns that folder."""
    folder, out_dir = task
    if annotations_file(folder) is not None:
        meta, trails, lanes = convert_av2_sensor_log(folder)
    else:
        meta, trails, lanes = convert_av2_scenario(folder)
    return write_dataset(out_dir / folder.name, meta, trails, lanes)


class AV2Source:
    """Argoverse 2 logs under ``root`` (optionally only those named in ``logs``), one dataset each.

    Each log keeps its own map archive and its own origin, so logs are not merged even when they cover
    the same city: a split by log list is an "original" (same-area) split. An unusable log is skipped
    and listed (``strict=True``: an error); see ``convert_recordings``.
    """

    def __init__(self, *, root: str, logs: list[str] | None = None, workers: int = 1, strict: bool = False) -> None:
        self.root = Path(root)
        self.logs = list(logs) if logs is not None else None
        self.workers = int(workers)
        self.strict = bool(strict)

    def unusable(self) -> list[Skipped]:
        """Log folders under ``root`` that cannot be converted, each with the file it lacks."""
        root = require_dir(self.root, dataset="Argoverse 2", layout=AV2_LAYOUT)
        found = find_unusable_logs(root, find_av2_recordings(root))
        return [s for s in found if self.logs is None or Path(s.recording).name in self.logs]

    def recordings(self) -> list[Path]:
        root = require_dir(self.root, dataset="Argoverse 2", layout=AV2_LAYOUT)
        found = find_av2_recordings(root)
        unusable = {Path(s.recording).name: s for s in self.unusable()}
        if self.logs is not None:
            by_name = {p.name: p for p in found}
            absent = [name for name in self.logs if name not in by_name and name not in unusable]
            if absent:
                raise RawDataNotFoundError(
                    dataset=f"Argoverse 2 log {absent[0]!r}", path=root / absent[0], layout=AV2_LAYOUT
                )
            found = [by_name[name] for name in self.logs if name in by_name]
        if not found and unusable:
            lacking = "; ".join(f"{s.recording} {s.reason}" for s in unusable.values())
            raise RawDataError(file=root, message=f"Argoverse 2 logs found, but none is usable: {lacking}")
        if not found:
            raise RawDataNotFoundError(dataset="Argoverse 2 (no logs found)", path=root, layout=AV2_LAYOUT)
        return found

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Convert every usable log into ``out_dir``; returns the skipped ones (see ``convert_recordings``)."""
        tasks = [(folder, Path(out_dir)) for folder in self.recordings()]
        _, skipped = convert_recordings(convert_av2_recording, tasks, workers=self.workers, label="av2",
                                        strict=self.strict, skipped=self.unusable())
        return [skip.as_dict() for skip in skipped]
