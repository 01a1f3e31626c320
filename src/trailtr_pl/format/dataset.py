"""A trail dataset folder as a whole: atomic writing, reading, and discovery under a root."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from trailtr_pl.atomic import atomic_directory

from .lanes import Lane, encode_lanes, read_lanes, validate_lanes
from .meta import DatasetMeta, encode_meta, read_meta, validate_meta
from .motion import derive_motion
from .schema import LANES_FILE, META_FILE, TRAILS_FILE, TrailFormatError
from .trails import TrailsWriter, coerce_trails, read_trails, sort_trails, validate_trails, write_trails


@dataclass
class TrailDataset:
    """One dataset folder in memory; ``lanes`` is None when the folder has no lanes.geojson."""

    path: Path
    meta: DatasetMeta
    trails: pd.DataFrame
    lanes: list[Lane] | None


def write_dataset(path: str | Path, meta: DatasetMeta, trails: pd.DataFrame,
                  lanes: Sequence[Lane] | None = None) -> Path:
    """Validate, then write a dataset folder atomically; returns the folder path.

    Rows are stably sorted by (trail_id, t) first. Files go into a hidden sibling ``.<name>.tmp-<hex>``
    that is renamed into place only when complete (``trailtr_pl.atomic``), so a crash leaves either the
    previous folder or the new one, never a half-written one. An existing dataset folder (one holding
    meta.json) is replaced; an existing non-empty folder that is not a dataset is refused, to never
    delete unrelated files.
    """
    path = Path(path)
    canonical = sort_trails(coerce_trails(trails, str(path / TRAILS_FILE)))
    validate_trails(canonical, str(path / TRAILS_FILE))
    return _write_folder(path, meta, lanes, lambda target: write_trails(canonical, target))


def write_dataset_chunks(path: str | Path, meta: DatasetMeta, trail_chunks: Iterable[pd.DataFrame],
                         lanes: Sequence[Lane] | None = None) -> Path:
    """``write_dataset`` for a trails table that does not fit in memory: chunks appended in order.

    The chunks must follow the table's (trail_id, t) order (``TrailsWriter`` checks, and each chunk is
    validated before it is written); only one chunk is in memory at a time. Atomic like
    ``write_dataset``: on any error the previous folder stays as it was.
    """
    path = Path(path)

    def write(target: Path) -> None:
        with TrailsWriter(target) as writer:
            for chunk in trail_chunks:
                writer.append(chunk, source=str(path / TRAILS_FILE))

    return _write_folder(path, meta, lanes, write)


def _write_folder(path: Path, meta: DatasetMeta, lanes: Sequence[Lane] | None,
                  write_trails_file: Callable[[Path], None]) -> Path:
    validate_meta(meta, str(path / META_FILE))
    if lanes is not None:
        lanes = list(lanes)
        validate_lanes(lanes, str(path / LANES_FILE))
    if path.exists() and not (path / META_FILE).is_file() and (not path.is_dir() or any(path.iterdir())):
        raise FileExistsError(f"{path}: exists and is not a trail dataset folder; refusing to replace it")
    with atomic_directory(path, replace=True) as staging:
        write_trails_file(staging / TRAILS_FILE)
        if lanes is not None:
            _write_bytes(staging / LANES_FILE, encode_lanes(lanes))
        # meta.json last: its presence is what makes a folder count as a dataset.
        _write_bytes(staging / META_FILE, encode_meta(meta))
        _fsync(staging / TRAILS_FILE)
    return path


def _write_bytes(path: Path, data: bytes) -> None:
    with open(path, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def _fsync(path: Path) -> None:
    with open(path, "rb") as handle:
        os.fsync(handle.fileno())


def read_dataset(path: str | Path, require_lanes: bool = False, derive: bool = True) -> TrailDataset:
    """Read and validate a dataset folder; with ``derive``, NaN yaw/speed are filled (see derive_motion)."""
    path = Path(path)
    if not path.is_dir():
        raise TrailFormatError(f"{path}: not a directory (expected a trail dataset folder)")
    for required in (META_FILE, TRAILS_FILE) + ((LANES_FILE,) if require_lanes else ()):
        if not (path / required).is_file():
            raise TrailFormatError(f"{path}: dataset folder has no {required}")
    meta = read_meta(path / META_FILE)
    trails = read_trails(path / TRAILS_FILE)
    lanes = read_lanes(path / LANES_FILE) if (path / LANES_FILE).is_file() else None
    return TrailDataset(path=path, meta=meta, trails=derive_motion(trails) if derive else trails, lanes=lanes)


def find_datasets(root: str | Path) -> list[Path]:
    """``[root]`` if it holds meta.json, else every folder below it that does, sorted.

    Hidden folders (staging and retired folders of interrupted writes) are skipped, and the search does
    not descend into a dataset folder.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory to search for trail datasets")
    found = []
    for current, subdirs, files in os.walk(root):
        if META_FILE in files:
            found.append(Path(current))
            subdirs.clear()
            continue
        subdirs[:] = sorted(d for d in subdirs if not d.startswith("."))
    return sorted(found)
