"""nuScenes (v1.0-trainval / v1.0-mini + map expansion 1.3) -> one trail dataset per location.

Object trails are the ``sample_annotation`` boxes (2 Hz key frames) of vehicle instances; sizes come
from ``size`` = (w, l, h) and yaw from the ``rotation`` quaternion (w, x, y, z). The ego trail is the
``ego_pose`` of every LIDAR_TOP ``sample_data`` of the scene (20 Hz sweeps, or only the 2 Hz key frames
with ``keyframes_only``), shifted from the rear axle to the box centre of the Renault Zoe. Time is
seconds since the scene's first sample. A location's lanes are the map-expansion lanes and connectors
within ``lane_margin_m`` of the split's trails, so that geographically disjoint splits get disjoint maps.
Coordinates are the map frame minus ``origin`` (the rounded mean trail position).
"""

from __future__ import annotations

import tempfile
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from trailtr_pl.format import DatasetMeta
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError, require_dir
from trailtr_pl.sources.name_lists import parse_names, shipped_names
from trailtr_pl.sources.nuscenes_map import read_expansion_lanes
from trailtr_pl.sources.nuscenes_tables import lookup, read_table
from trailtr_pl.sources.parallel import Skipped, attempt, convert_or_skip, iter_recordings, report_skips
from trailtr_pl.sources.rotations import quaternion_to_yaw
from trailtr_pl.sources.streamed_location import StreamedLocation
from trailtr_pl.sources.trail_table import concat_trails, trails_frame

SOURCE_NAME = "trailtr_pl.sources.nuscenes/1"
NUSCENES_LOCATIONS = {
    "boston-seaport": False, "singapore-onenorth": True, "singapore-hollandvillage": True,
    "singapore-queenstown": True,
}
NUSCENES_VEHICLE_CATEGORIES = {
    "vehicle.car": "car", "vehicle.emergency.police": "car", "vehicle.emergency.ambulance": "truck",
    "vehicle.truck": "truck", "vehicle.construction": "truck", "vehicle.trailer": "other",
    "vehicle.bus.bendy": "bus", "vehicle.bus.rigid": "bus", "vehicle.motorcycle": "motorcycle",
}
# Scene lists shipped in sources/splits/nuscenes_<name>.txt: the official splits (scene names of
# nuscenes-devkit 1.2.0, nuscenes/utils/splits.py; test has no annotations) and the geographic split.
OFFICIAL_SCENE_LISTS = ("train", "val", "test", "mini_train", "mini_val")
SHIPPED_SCENE_LISTS = (*OFFICIAL_SCENE_LISTS, "geo_train", "geo_val", "geo_test")
# Renault Zoe: 4.08 m x 1.73 m; the ego frame sits on the rear axle, about 1.3 m behind the box centre.
EGO_WIDTH_M, EGO_LENGTH_M, EGO_AXLE_TO_CENTRE_M = 1.73, 4.08, 1.3
EGO_CHANNEL = "LIDAR_TOP"
TABLES = ("scene", "log", "sample", "sample_data", "ego_pose", "sample_annotation", "instance", "category",
          "calibrated_sensor", "sensor")
NUSCENES_LAYOUT = """  <root>/<version>/{scene,log,sample,sample_data,ego_pose,sample_annotation,instance,category,
                     calibrated_sensor,sensor}.json   (version e.g. v1.0-trainval or v1.0-mini)
  <root>/maps/expansion/<location>.json              (map expansion 1.3)"""


def scene_list(scenes: list[str] | str | None) -> list[str] | None:
    """Scene names from a list, a shipped list name or a text file with one name per line; None keeps all.

    Shipped names: ``train``/``val``/``test``/``mini_train``/``mini_val`` (the official nuScenes splits,
    700/150/150/8/2 scenes) and ``geo_train``/``geo_val``/``geo_test`` (the geographic split of Lilja et
    al. 2024); a shipped name wins over a file of the same name. In files, ``#`` starts a comment."""
    if scenes is None or isinstance(scenes, list):
        return scenes
    if scenes in SHIPPED_SCENE_LISTS:
        return shipped_names(f"nuscenes_{scenes}.txt")
    path = Path(scenes).expanduser()
    if not path.is_file():
        raise RawDataNotFoundError(dataset="nuScenes scene list", path=path,
                                   layout=f"  a text file with one scene name per line, or one of {SHIPPED_SCENE_LISTS}")
    return parse_names(path.read_text())


class _Tables:
    """The release's tables, each read (and checked) once per conversion, on first use."""

    def __init__(self, version_dir: Path) -> None:
        self.dir = version_dir
        self._read: dict[str, pd.DataFrame] = {}

    def __call__(self, table: str) -> pd.DataFrame:
        if table not in self._read:
            self._read[table] = read_table(self.dir, table)
        return self._read[table]


def scene_recording(version_dir: Path, scene: str) -> str:
    """How a skipped scene is listed: its name and its release folder (the reason names the file at fault)."""
    return f"{scene} ({version_dir})"


def _chosen_scenes(tables: _Tables, names: list[str] | None,
                   missing_scenes: str = "error") -> tuple[pd.DataFrame, list[Skipped]]:
    """The requested scenes with their map location, and those skipped for an unknown location."""
    version_dir = tables.dir
    scenes = tables("scene")
    if names is not None:
        unknown = sorted(set(names) - set(scenes["name"]))
        if unknown and missing_scenes == "error":
            raise RawDataError(file=version_dir / "scene.json", record=unknown[0],
                               message=f"{len(unknown)} requested scene(s) are not in this version "
                                       f"(missing_scenes=skip converts the others)")
        if unknown:
            print(f"[nuscenes] {len(unknown)} of {len(set(names))} requested scenes are not in {version_dir.name} "
                  f"and are skipped (first: {unknown[0]})", flush=True)
        scenes = scenes[scenes["name"].isin(names)]
    logs = tables("log")
    scenes = scenes.assign(location=lookup(scenes["log_token"], logs, "location", records=scenes["token"],
                                           file=version_dir / "scene.json", what="log_token"))
    unknown = ~scenes["location"].isin(list(NUSCENES_LOCATIONS))
    skipped = [Skipped(recording=scene_recording(version_dir, bad["name"]),
                       reason=str(RawDataError(file=version_dir / "log.json", record=f"scene {bad['name']}",
                                               message=f"unknown map location {bad['location']!r}; "
                                                       f"known: {sorted(NUSCENES_LOCATIONS)}")))
               for _, bad in scenes[unknown].iterrows()]
    return scenes[~unknown], skipped


def _object_trails(tables: _Tables, samples: pd.DataFrame) -> pd.DataFrame:
    version_dir = tables.dir
    boxes = tables("sample_annotation")
    boxes = boxes[boxes["sample_token"].isin(samples.index)]
    instances, categories = tables("instance"), tables("category")
    file = version_dir / "sample_annotation.json"
    category_token = lookup(boxes["instance_token"], instances, "category_token", records=boxes["token"],
                            file=file, what="instance_token")
    name = lookup(category_token, categories, "name", records=boxes["token"],
                  file=version_dir / "instance.json", what="category_token")
    boxes = boxes[name.isin(list(NUSCENES_VEHICLE_CATEGORIES)).to_numpy()]
    name = name[boxes.index]
    xyz = np.array(boxes["translation"].tolist(), dtype=np.float64).reshape(-1, 3)
    size = np.array(boxes["size"].tolist(), dtype=np.float64).reshape(-1, 3)
    quat = np.array(boxes["rotation"].tolist(), dtype=np.float64).reshape(-1, 4)
    sample = samples.loc[boxes["sample_token"]]
    return trails_frame(
        trail_id=(sample["scene"].to_numpy() + ":" + boxes["instance_token"].to_numpy()),
        t=sample["t"].to_numpy(), x=xyz[:, 0], y=xyz[:, 1], yaw=quaternion_to_yaw(*quat.T), speed=np.nan,
        width=size[:, 0], length=size[:, 1], kind="object",
        category=name.map(NUSCENES_VEHICLE_CATEGORIES).to_numpy(), recording=sample["scene"].to_numpy(),
    )


def _ego_trails(tables: _Tables, samples: pd.DataFrame, *, keyframes_only: bool) -> pd.DataFrame:
    version_dir = tables.dir
    records = tables("sample_data")
    records = records[records["sample_token"].isin(samples.index)]
    sensors = tables("calibrated_sensor").merge(
        tables("sensor"), left_on="sensor_token", right_on="token", suffixes=("", "_sensor"))
    channel = records["calibrated_sensor_token"].map(sensors.set_index("token")["channel"])
    records = records[(channel == EGO_CHANNEL).to_numpy()]
    if keyframes_only:
        records = records[records["is_key_frame"].astype(bool)]
    poses = tables("ego_pose")
    file = version_dir / "sample_data.json"
    rotation = lookup(records["ego_pose_token"], poses, "rotation", records=records["token"], file=file, what="ego_pose_token")
    translation = lookup(records["ego_pose_token"], poses, "translation", records=records["token"], file=file,
                         what="ego_pose_token")
    yaw = quaternion_to_yaw(*np.array(rotation.tolist(), dtype=np.float64).reshape(-1, 4).T)
    xy = np.array(translation.tolist(), dtype=np.float64).reshape(-1, 3)[:, :2]
    xy = xy + EGO_AXLE_TO_CENTRE_M * np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
    sample = samples.loc[records["sample_token"]]
    t = (records["timestamp"].to_numpy() - sample["start_us"].to_numpy()) * 1e-6
    return trails_frame(
        trail_id=sample["scene"].to_numpy() + ":ego", t=t, x=xy[:, 0], y=xy[:, 1], yaw=yaw, speed=np.nan,
        width=EGO_WIDTH_M, length=EGO_LENGTH_M, kind="ego", category="car", recording=sample["scene"].to_numpy(),
    )


class NuScenesRelease:
    """The chosen scenes of one release, with its tables in memory, converted chunk by chunk of scenes."""

    def __init__(self, version_dir: Path, *, scenes: list[str] | None = None, keyframes_only: bool = False,
                 missing_scenes: str = "error") -> None:
        if missing_scenes not in ("error", "skip"):
            raise ValueError(f"missing_scenes must be 'error' or 'skip', got {missing_scenes!r}")
        self.tables = _Tables(Path(version_dir))
        for table in TABLES:  # a missing or broken table is the whole release's error, not a scene's
            self.tables(table)
        self.keyframes_only = keyframes_only
        self.scenes, self.skipped = _chosen_scenes(self.tables, scenes, missing_scenes)
        samples = self.tables("sample")
        samples = samples[samples["scene_token"].isin(self.scenes["token"])]
        by_token = self.scenes.set_index("token")
        samples = samples.assign(scene=samples["scene_token"].map(by_token["name"]))
        samples["start_us"] = samples.groupby("scene_token")["timestamp"].transform("min")
        samples["t"] = (samples["timestamp"] - samples["start_us"]) * 1e-6
        self.samples = samples.set_index("token")

    def exclude(self, names: set[str]) -> None:
        """Leave the named scenes out of the conversion."""
        self.scenes = self.scenes[~self.scenes["name"].isin(names)]
        self.samples = self.samples[~self.samples["scene"].isin(names)]

    def chunks(self, scenes_per_chunk: int) -> list[tuple[str, list[str]]]:
        """(location, scene names) chunks, location by location, each location's scenes in trail-id order
        (ids are ``<scene>:<instance>``), so they can be appended to the location's file as they come."""
        out = []
        for location in sorted(set(self.scenes["location"])):
            names = sorted(self.scenes.loc[self.scenes["location"] == location, "name"], key=lambda n: n + ":")
            out += [(location, names[k:k + scenes_per_chunk]) for k in range(0, len(names), scenes_per_chunk)]
        return out

    def trails(self, chunk: tuple[str, list[str]]) -> tuple[str, pd.DataFrame]:
        """(location, trails in the map frame) of one chunk."""
        location, names = chunk
        part = self.samples[self.samples["scene"].isin(names)]
        return location, concat_trails([_object_trails(self.tables, part),
                                        _ego_trails(self.tables, part, keyframes_only=self.keyframes_only)])


# Worker processes are forked after this is set, so they share the parent's tables instead of reading
# (and holding) their own copy.
_FORKED_RELEASE: NuScenesRelease | None = None


def _forked_chunk_trails(chunk: tuple[str, list[str]]) -> tuple[str, pd.DataFrame]:
    assert _FORKED_RELEASE is not None
    return _FORKED_RELEASE.trails(chunk)


def _chunk_label(chunk: tuple[str, list[str]]) -> str:
    return f"{chunk[0]} scenes {', '.join(chunk[1])}"


def _scene_by_scene(release: NuScenesRelease, stream: StreamedLocation, location: str,
                    names: list[str]) -> list[Skipped]:
    """Convert and append each scene on its own; returns those that fail, each with the file at fault."""
    skips = []
    for name in names:
        def convert_and_append(name: str = name) -> None:
            stream.append(release.trails((location, [name]))[1], source=f"{release.tables.dir} ({location}) {name}")

        result = attempt(convert_and_append, scene_recording(release.tables.dir, name))
        if isinstance(result, Skipped):
            skips.append(result)
    return skips


def nuscenes_meta(location: str, origin: tuple[float, float], scenes: int) -> DatasetMeta:
    return DatasetMeta(
        name=f"nuscenes-{location}", frame="local", lefthand=NUSCENES_LOCATIONS[location], origin=origin,
        source=SOURCE_NAME, description=f"nuScenes {location}: {scenes} scenes",
        extra={"has_ego": True, "location": location},
    )


class NuScenesSource:
    """nuScenes scenes (all, a list, a list file, or a shipped split), one dataset per location.

    ``scenes`` takes the shipped official splits (``train``, ``val``, ``test``, ``mini_train``,
    ``mini_val``: the devkit's scene lists), the geographic split (``geo_train``/``geo_val``/``geo_test``),
    a list of scene names, or a text file of them (see ``scene_list``).

    Scenes are converted ``scenes_per_chunk`` at a time (``workers`` chunks in parallel, in forked
    processes that share the parent's tables) and streamed into the location's dataset, so the trails
    never sit in memory whole. The release's JSON tables do: every scene needs them, and JSON cannot be
    read record by record.

    An unusable scene (an unknown map location, no map expansion for its location, a record pointing at
    a token no table has, trails failing validation) is skipped and listed with the file at fault, the
    other scenes convert (``strict=True``: an error); see ``parallel.report_skips``. A missing or broken
    table is the whole release's error. Requested scenes absent from the release are ``missing_scenes``'
    business.
    """

    def __init__(self, *, root: str, version: str = "v1.0-trainval", scenes: list[str] | str | None = None,
                 keyframes_only: bool = False, lane_margin_m: float = 30.0, scenes_per_chunk: int = 20,
                 workers: int = 1, missing_scenes: str = "error", strict: bool = False) -> None:
        self.root = Path(root)
        self.strict = bool(strict)
        self.missing_scenes = missing_scenes
        self.version = version
        self.scenes = scenes
        self.keyframes_only = bool(keyframes_only)
        self.lane_margin_m = float(lane_margin_m)
        self.scenes_per_chunk = int(scenes_per_chunk)
        self.workers = int(workers)

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Convert chunk by chunk of scenes, streaming each location into its dataset folder; returns the
        skipped scenes.

        A chunk that fails is converted again scene by scene (in this process), so one broken scene
        costs only itself.
        """
        root = require_dir(self.root, dataset="nuScenes", layout=NUSCENES_LAYOUT)
        version_dir = require_dir(root / self.version, dataset=f"nuScenes {self.version}", layout=NUSCENES_LAYOUT)
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        global _FORKED_RELEASE
        release = NuScenesRelease(version_dir, scenes=scene_list(self.scenes), keyframes_only=self.keyframes_only,
                                  missing_scenes=self.missing_scenes)
        skips = list(release.skipped)
        total = len(skips) + len(release.scenes)
        for location in sorted(set(release.scenes["location"])):
            map_path = root / "maps" / "expansion" / f"{location}.json"
            if not map_path.is_file():
                names = sorted(release.scenes.loc[release.scenes["location"] == location, "name"])
                reason = str(RawDataError(file=map_path, message=f"map expansion 1.3 of location {location!r} is missing"))
                skips += [Skipped(recording=scene_recording(version_dir, name), reason=reason) for name in names]
                release.exclude(set(names))
        plan = release.chunks(self.scenes_per_chunk)
        if self.workers > 1:
            _FORKED_RELEASE = release
            convert = partial(convert_or_skip, _forked_chunk_trails, _chunk_label)
            chunks = iter_recordings(convert, plan, workers=self.workers, label="nuscenes scene chunks",
                                     mp_context="fork")
        else:
            chunks = iter_recordings(partial(convert_or_skip, release.trails, _chunk_label), plan,
                                     label="nuscenes scene chunks")
        with tempfile.TemporaryDirectory(prefix=".nuscenes-", dir=out_dir) as scratch:
            location, stream = None, None
            for (chunk_location, names), outcome in zip(plan, chunks, strict=True):
                if chunk_location != location:
                    if stream is not None:
                        self._finish(stream, location, root, out_dir)
                    location = chunk_location
                    stream = StreamedLocation(Path(scratch) / f"{location}.parquet")
                where = f"{version_dir} ({location})"
                failed = outcome if isinstance(outcome, Skipped) else attempt(
                    partial(stream.append, outcome[1], source=where), where)
                if isinstance(failed, Skipped):  # convert the chunk's scenes one by one
                    skips += _scene_by_scene(release, stream, location, names)
            report_skips(skips, label="nuscenes", strict=self.strict, total=total,
                         converted=total - len(skips))
            if stream is not None:
                self._finish(stream, location, root, out_dir)
        _FORKED_RELEASE = None
        return [skip.as_dict() for skip in skips]

    def _finish(self, stream: StreamedLocation, location: str, root: Path, out_dir: Path) -> None:
        if not stream.recordings:  # every scene of the location was skipped
            stream.discard()
            return
        map_path = root / "maps" / "expansion" / f"{location}.json"
        stream.finish(out_dir / location, margin_m=self.lane_margin_m,
                      meta=lambda origin, scenes: nuscenes_meta(location, origin, scenes),
                      lanes=lambda origin: read_expansion_lanes(map_path, origin=origin))
        print(f"[nuscenes] {location}: {len(stream.recordings)} scenes -> {out_dir / location}", flush=True)
