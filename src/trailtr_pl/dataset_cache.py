"""The dataset cache: build (or reuse) the trail datasets of a dataset preset.

``python -m trailtr_pl.prepare dataset=NAME`` is its entry point; ``train``, ``evaluate``, ``predict``,
``show_tiles`` and ``tune_rule_based`` call ``prepare_from_config`` from here, so no entry point imports
another.

Each split of a preset is either a *source* (a ``_target_`` whose object has ``build(out_dir)``) or
``{path: DIR}``, an existing trail dataset folder used as is. Sources are built once into
``<cache_dir>/<name>-<split>-<hash>``, where the hash covers the split's fully resolved config (sensor
preset, seeds and all) and, for converters of real data, the raw files they read: the relative path,
size and modification time of every file under each ``root`` (or ``*_root``) folder of the spec (no
hashing of contents). For simulated sources (a ``trailtr_pl.sim`` target anywhere in the spec) it also
covers the installed simulator's package versions: SUMO releases drive the same town and seed
differently, so a cache built by another SUMO is never taken for this one's. Changing any setting,
the simulator, or adding, deleting or rewriting a raw file, builds a new dataset; a second run with
the same of all reuses the first. ``rebuild=true`` rebuilds regardless.
A build goes to a temporary folder that is renamed into place only when complete: an interrupted build
never leaves a folder that a later run would take as done.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from trailtr_pl.atomic import atomic_directory
from trailtr_pl.errors import DatasetConfigError

# Bump when the meaning of a cached dataset changes in a way its config cannot show.
CACHE_VERSION = "1"
SPLITS = ("train", "val", "test")


def raw_roots(spec: Any) -> list[Path]:
    """Every existing folder or file named by a ``root`` / ``*_root`` key anywhere in a resolved spec."""
    found: list[Path] = []
    if isinstance(spec, Mapping):
        for key, value in spec.items():
            if (key == "root" or str(key).endswith("_root")) and isinstance(value, str | Path):
                path = Path(value).expanduser()
                if path.exists() and path not in found:
                    found.append(path)
            else:
                found += [p for p in raw_roots(value) if p not in found]
    elif isinstance(spec, list | tuple):
        for value in spec:
            found += [p for p in raw_roots(value) if p not in found]
    return found


def raw_manifest(roots: Iterable[Path]) -> list[tuple[str, str, int, int]]:
    """(root, relative path, size, mtime in ns) of every non-hidden file under the roots, sorted."""
    import os

    rows = []
    for root in roots:
        if root.is_file():
            stat = root.stat()
            rows.append((str(root), "", stat.st_size, stat.st_mtime_ns))
            continue
        for current, subdirs, files in os.walk(root):
            subdirs[:] = [d for d in subdirs if not d.startswith(".")]
            for name in files:
                if not name.startswith("."):
                    path = Path(current) / name
                    stat = path.stat()
                    rows.append((str(root), path.relative_to(root).as_posix(), stat.st_size, stat.st_mtime_ns))
    return sorted(rows)


SIMULATOR_PACKAGES = ("eclipse-sumo", "sumo-data")


def _targets(spec: Any) -> list[str]:
    """Every ``_target_`` string anywhere in a resolved spec."""
    if isinstance(spec, Mapping):
        found = [str(spec["_target_"])] if "_target_" in spec else []
        return found + [t for key, value in spec.items() if key != "_target_" for t in _targets(value)]
    if isinstance(spec, list | tuple):
        return [t for value in spec for t in _targets(value)]
    return []


def simulator_versions(spec: Any) -> dict[str, str]:
    """Package -> installed version of the simulator a spec runs ({} for a spec without a ``trailtr_pl.sim``
    target: converters of real data and folders do not depend on it). A ``SUMO_HOME`` that
    ``sim.sumo_run`` would run instead of the wheel's SUMO is recorded too, by its path.

    The wheel's own SUMO_HOME is not recorded: ``import sumo`` (which every simulation does) exports it
    into the environment, so recording it would give one split two keys within one process, before and
    after its first simulation, and build the same towns twice."""
    import importlib.metadata
    import os

    if not any(target.startswith("trailtr_pl.sim.") for target in _targets(spec)):
        return {}
    versions = {}
    for package in SIMULATOR_PACKAGES:
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = "not installed"
    home = os.environ.get("SUMO_HOME")
    if home and Path(home, "bin").is_dir():  # sim.sumo_run.sumo_home's rule
        resolved = Path(home).resolve()
        if resolved != _wheel_sumo_home():
            versions["SUMO_HOME"] = str(resolved)
    return versions


def _wheel_sumo_home() -> Path | None:
    """Resolved folder of the installed ``eclipse-sumo`` wheel's ``sumo`` package (its SUMO_HOME), found
    without importing it (the import would set SUMO_HOME); None when it is not installed."""
    import importlib.util

    spec = importlib.util.find_spec("sumo")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def split_cache_key(split_spec: Mapping[str, Any], manifest: list[tuple[str, str, int, int]] | None = None,
                    simulator: Mapping[str, str] | None = None) -> str:
    """Short, stable hash of a resolved split config (plain dicts/lists/scalars), its raw-file manifest and
    the simulator's package versions (``simulator_versions``).

    An empty manifest (simulated sources, which read no raw files) and no simulator (real data) leave
    them out of the key.
    """
    content: dict[str, Any] = {"cache_version": CACHE_VERSION, "spec": split_spec}
    if manifest:
        content["raw_files"] = manifest
    if simulator:
        content["simulator"] = dict(simulator)
    blob = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:10]


def split_cache_dir(cache_dir: str | Path, name: str, split: str, split_spec: Mapping[str, Any]) -> Path:
    manifest = raw_manifest(raw_roots(split_spec))
    key = split_cache_key(split_spec, manifest, simulator_versions(split_spec))
    return Path(cache_dir) / f"{name}-{split}-{key}"


def _build_split(spec: Mapping[str, Any], target: Path, log: Callable[[str], None], *, replace: bool = False) -> None:
    from hydra.utils import instantiate

    with atomic_directory(target, replace=replace) as tmp:
        start = time.perf_counter()
        source = instantiate(dict(spec), _convert_="all")
        skipped = source.build(tmp) or []  # converters return the recordings they skipped
        (tmp / "prepare.json").write_text(json.dumps({"spec": spec, "cache_version": CACHE_VERSION,
                                                       "simulator": simulator_versions(spec),
                                                       "build_seconds": round(time.perf_counter() - start, 2),
                                                       "skipped": list(skipped)},
                                                      indent=2, sort_keys=True, default=str))
    log(f"  built in {time.perf_counter() - start:.1f} s -> {target}")
    log_skipped(target, log)


def log_skipped(folder: Path, log: Callable[[str], None]) -> list[dict[str, str]]:
    """Print (and return) the recordings the build of a cache folder skipped, from its prepare.json."""
    try:
        skipped = json.loads((folder / "prepare.json").read_text()).get("skipped") or []
    except (OSError, ValueError):
        return []
    for skip in skipped:
        log(f"  skipped {skip.get('recording')}: {skip.get('reason')}")
    return skipped


def prepare_dataset(*, name: str, splits: Mapping[str, Mapping[str, Any] | None], cache_dir: str | Path,
                    only: Iterable[str] | None = None, log: Callable[[str], None] = print,
                    rebuild: bool = False) -> dict[str, list[Path]]:
    """Build or reuse every split and return the trail dataset folders of each.

    Args:
        name: preset name, used in cache folder names.
        splits: split name -> resolved spec (``_target_`` source, or ``{"path": DIR}``); None skips it.
        cache_dir: root of the dataset cache.
        only: restrict to these split names.
        rebuild: build every source split again, replacing its cache folder.
    """
    from trailtr_pl.format import find_datasets

    wanted = set(only) if only is not None else None
    result: dict[str, list[Path]] = {}
    for split, spec in splits.items():
        if spec is None or (wanted is not None and split not in wanted):
            continue
        if "path" in spec and "_target_" not in spec:
            folder = Path(str(spec["path"])).expanduser()
            if not folder.exists():
                raise DatasetConfigError(f"dataset {name!r} split {split!r}: path {folder} does not exist")
            if not folder.is_dir():
                raise DatasetConfigError(f"dataset {name!r} split {split!r}: path {folder} is a file, not a folder "
                                         f"(expected a trail dataset folder, or a folder of them)")
            where = folder
        elif "_target_" in spec:
            where = split_cache_dir(cache_dir, name, split, spec)
            if rebuild:
                log(f"[prepare] {name}/{split}: rebuilding {spec['_target_']} (rebuild=true)")
                _build_split(spec, where, log, replace=True)
            elif where.is_dir():
                log(f"[prepare] {name}/{split}: using cache {where}")
                log_skipped(where, log)
            else:
                log(f"[prepare] {name}/{split}: building {spec['_target_']}")
                _build_split(spec, where, log)
        else:
            raise DatasetConfigError(f"dataset {name!r} split {split!r}: a split needs `_target_` (a source) "
                                     f"or `path` (a trail dataset folder); got keys {sorted(spec)}")
        folders = find_datasets(where)
        if not folders:
            raise DatasetConfigError(f"dataset {name!r} split {split!r}: no trail dataset (meta.json) under {where}")
        result[split] = folders
    return result


def summarise_split(folders: list[Path]) -> dict[str, Any]:
    """Towns, km of lanes, trails, points and yaw-matched coverage of one split's dataset folders."""
    import numpy as np

    from trailtr_pl.data.support import coverage
    from trailtr_pl.format import read_dataset

    lane_km, trails, points, covered_km = 0.0, 0, 0, 0.0
    for folder in folders:
        ds = read_dataset(folder)
        trails += int(ds.trails["trail_id"].nunique())
        points += len(ds.trails)
        if ds.lanes:
            km = sum(float(np.linalg.norm(np.diff(lane.points, axis=0), axis=1).sum()) for lane in ds.lanes) / 1000
            lane_km += km
            covered_km += km * coverage(ds.lanes, ds.trails)
    return {"towns": [f.name for f in folders], "lane_km": lane_km, "trails": trails, "points": points,
            "coverage": covered_km / lane_km if lane_km > 0 else float("nan")}


def format_summary(name: str, summaries: Mapping[str, Mapping[str, Any]]) -> str:
    lines = [f"dataset {name}", f"{'split':<6} {'towns':>5} {'lane km':>8} {'trails':>8} {'points':>10} {'coverage':>8}  names"]
    for split, s in summaries.items():
        lines.append(f"{split:<6} {len(s['towns']):>5} {s['lane_km']:>8.1f} {s['trails']:>8} {s['points']:>10} "
                     f"{s['coverage']:>8.1%}  {', '.join(s['towns'])}")
    return "\n".join(lines)


def prepare_from_config(cfg: Any, only: Iterable[str] | None = None) -> dict[str, list[Path]]:
    """Entry-point glue: a composed Hydra config -> split folders (resolving interpolations first)."""
    from omegaconf import OmegaConf

    dataset = OmegaConf.to_container(cfg.dataset, resolve=True)
    return prepare_dataset(name=dataset["name"], splits=dataset.get("splits") or {}, cache_dir=cfg.paths.cache_dir,
                           only=only, rebuild=bool(cfg.get("rebuild", False)))


