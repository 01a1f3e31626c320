"""On-disk layout of a predicted map folder (written atomically with ``trailtr_pl.atomic``).

```
DIR/lanes.geojson                 the lane graph (trail format lanes schema, with successors)
DIR/tiles.json                    {"settings": {...}, "tiles": {key: content hash}, "blocks": [[bx, by], ...]}
DIR/predictions/<bx>_<by>.npz     raw world-frame predictions of the tiles whose centre is in the block
DIR/pieces/<bx>_<by>.npz          the block's stitched lane pieces (before the graph snaps endpoints)
DIR/map.png, DIR/summary.json
```
Arrays in the npz files are concatenated with counts: ``keys`` (T,), ``counts`` (T,), ``lines``
(N, m, 2) float64, ``scores`` (N,) for predictions; ``counts`` (P,), ``points`` (sum K, 2) for pieces.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trailtr_pl.errors import OutputTargetError
from trailtr_pl.mapping.tiling import Block

MAP_FORMAT = "trailtr-map/1"  # tiles.json's settings["format"]; any "trailtr-map/..." marks a map folder

TilePrediction = tuple[np.ndarray, np.ndarray]  # lines (Q, m, 2) world metres, scores (Q,)


def block_name(block: Block) -> str:
    return f"{block[0]}_{block[1]}"


def save_npz(path: Path, **arrays: np.ndarray) -> None:
    """Uncompressed npz, fsynced (the zip entries carry a time stamp: equal arrays, not equal bytes)."""
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        handle.write(buffer.getvalue())
        handle.flush()
        os.fsync(handle.fileno())


def save_predictions(path: Path, predictions: dict[str, TilePrediction], num_points: int) -> None:
    keys = sorted(predictions)
    lines = [predictions[k][0].reshape(-1, num_points, 2) for k in keys]
    scores = [predictions[k][1].reshape(-1) for k in keys]
    save_npz(path, keys=np.array(keys, dtype=str), counts=np.array([len(s) for s in scores], dtype=np.int64),
             lines=np.concatenate(lines) if lines else np.zeros((0, num_points, 2)),
             scores=np.concatenate(scores) if scores else np.zeros(0))


def load_predictions(path: Path) -> dict[str, TilePrediction]:
    if not path.is_file():
        return {}
    with np.load(path) as data:
        keys, counts, lines, scores = data["keys"], data["counts"], data["lines"], data["scores"]
    bounds = np.r_[0, np.cumsum(counts)]
    return {str(k): (lines[a:b], scores[a:b]) for k, a, b in zip(keys, bounds[:-1], bounds[1:], strict=True)}


def save_pieces(path: Path, pieces: Sequence[np.ndarray]) -> None:
    save_npz(path, counts=np.array([len(p) for p in pieces], dtype=np.int64),
             points=np.concatenate(pieces) if pieces else np.zeros((0, 2)))


def load_pieces(path: Path) -> list[np.ndarray]:
    with np.load(path) as data:
        counts, points = data["counts"], data["points"]
    bounds = np.r_[0, np.cumsum(counts)]
    return [points[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def write_json(path: Path, obj: Any) -> None:
    path.write_text(json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n")


def read_tiles_json(folder: Path) -> dict[str, Any] | None:
    path = Path(folder) / "tiles.json"
    return json.loads(path.read_text()) if path.is_file() else None



def is_map_folder(path: Path) -> bool:
    """True for a folder that a previous ``build_map`` / ``merge_regions`` wrote (its tiles.json says so)."""
    try:
        tiles = json.loads((Path(path) / "tiles.json").read_text())
    except (OSError, ValueError):
        return False
    settings = tiles.get("settings") if isinstance(tiles, dict) else None
    return isinstance(settings, dict) and str(settings.get("format", "")).startswith("trailtr-map/")


def check_map_target(out: str | Path, *, inputs: Iterable[str | Path] = (), key: str = "out") -> Path:
    """``out`` if a map may be written there (atomically replacing it), else OutputTargetError.

    Allowed: a path that does not exist, an empty folder, or an earlier map folder of this tool. Refused:
    a regular file, any other non-empty folder (never delete unrelated files), and a path equal to, inside
    or around one of ``inputs`` (the dataset folders being read).
    """
    out = Path(out)
    resolved = out.expanduser().resolve()
    for source in inputs:
        source = Path(source).expanduser().resolve()
        if resolved == source or resolved.is_relative_to(source) or source.is_relative_to(resolved):
            raise OutputTargetError(f"{key}={out}: overlaps the input dataset folder {source}; writing the map there "
                                    f"would replace the input. Choose an {key} folder outside it")
    if not out.exists() and not out.is_symlink():
        return out
    if not out.is_dir():
        raise OutputTargetError(f"{key}={out}: exists and is not a folder; refusing to replace it with a map "
                                f"(choose another {key}, or remove it yourself)")
    if any(out.iterdir()) and not is_map_folder(out):
        raise OutputTargetError(f"{key}={out}: folder exists and is not a map written by trailtr_pl.predict (no "
                                f"tiles.json of format trailtr-map); refusing to replace its files (choose another "
                                f"{key}, or remove it yourself)")
    return out


def safe_component(name: str) -> str:
    """``name`` as one harmless path component: no separators, no leading dots, at most 100 characters."""
    text = re.sub(r"[^\w.-]+", "_", str(name)).lstrip(".")[:100]
    return text or "dataset"


def output_names(names: Sequence[str], folders: Sequence[str | Path]) -> list[str]:
    """One distinct, path-safe folder name per dataset (``safe_component`` of its name).

    Datasets whose sanitised names collide each get a suffix hashed from their own folder path, so the
    choice does not depend on which other datasets are present.
    """
    safe = [safe_component(n) for n in names]
    counts = {n: safe.count(n) for n in safe}
    out = [n if counts[n] == 1 else f"{n}-{hashlib.sha1(str(Path(f).resolve()).encode()).hexdigest()[:8]}"
           for n, f in zip(safe, folders, strict=True)]
    if len(set(out)) != len(out):  # only the same folder twice can still collide
        raise OutputTargetError(f"datasets {list(folders)} map to the same output names {out}")
    return out
