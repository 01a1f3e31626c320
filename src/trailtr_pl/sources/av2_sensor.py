"""Argoverse 2 sensor-dataset log -> trail dataset.

A log folder holds ``annotations.feather`` (3D boxes in the *ego* frame, one sweep every 0.1 s),
``city_SE3_egovehicle.feather`` (ego poses in the city frame) and ``map/log_map_archive_*.json``. The
AV2 scenario-mining release names the boxes ``annotations_with_ego.feather`` and adds an
``EGO_VEHICLE`` row per sweep at the ego frame's origin: those rows are the ego itself, whose trail
comes from the poses as for any log, so they are dropped (their box size becomes the ego's).
Boxes are moved into the city frame with the ego pose of the same ``timestamp_ns``; the ego trail is
the pose itself at the annotated sweeps. Coordinates are the AV2 city frame minus ``origin`` (the ego's
first position rounded to whole metres), kept in meta so the city frame can be restored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from trailtr_pl.format import DatasetMeta, Lane
from trailtr_pl.sources.av2_map import read_av2_lanes
from trailtr_pl.sources.errors import RawDataError, require_columns
from trailtr_pl.sources.rotations import heading_of, quaternion_to_matrix
from trailtr_pl.sources.trail_table import concat_trails, trails_frame
from trailtr_pl.sources.vehicle_sizes import TYPICAL_WIDTH_M

SOURCE_NAME = "trailtr_pl.sources.av2_sensor/1"

AV2_VEHICLE_CATEGORIES = {
    "REGULAR_VEHICLE": "car",
    "LARGE_VEHICLE": "truck",
    "BOX_TRUCK": "truck",
    "TRUCK": "truck",
    "TRUCK_CAB": "truck",
    "VEHICULAR_TRAILER": "other",
    "BUS": "bus",
    "SCHOOL_BUS": "bus",
    "ARTICULATED_BUS": "bus",
    "MOTORCYCLE": "motorcycle",
}
ANNOTATION_FILES = ("annotations.feather", "annotations_with_ego.feather")
POSES_FILE = "city_SE3_egovehicle.feather"
EGO_CATEGORY = "EGO_VEHICLE"
POSE_COLUMNS = ("timestamp_ns", "qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m")
BOX_COLUMNS = ("timestamp_ns", "track_uuid", "category", "length_m", "width_m", *POSE_COLUMNS[1:])
# The AV2 ego frame sits on the rear axle; the Ford Fusion's box centre is about 1.35 m ahead of it
# (4.87 m long, about 1.08 m rear overhang).
EGO_AXLE_TO_CENTRE_M = 1.35
EGO_WIDTH_M = TYPICAL_WIDTH_M["car"]
EGO_LENGTH_M = 4.87


def _read_feather(path: Path, required: tuple[str, ...]) -> pd.DataFrame:
    if not path.is_file():
        raise RawDataError(file=path, message="file is missing")
    try:
        frame = pd.read_feather(path)
    except Exception as error:  # pyarrow raises several unrelated types for corrupt files
        raise RawDataError(file=path, message=f"cannot read feather file: {error}") from error
    require_columns(frame.columns, required=required, file=path)
    return frame


def annotations_file(log_dir: Path) -> Path | None:
    """The log's box annotations (either name), or None."""
    for name in ANNOTATION_FILES:
        if (Path(log_dir) / name).is_file():
            return Path(log_dir) / name
    return None


def _map_archive(log_dir: Path) -> Path:
    archives = sorted((log_dir / "map").glob("log_map_archive_*.json"))
    if not archives:
        raise RawDataError(file=log_dir / "map", message="no log_map_archive_*.json in the log's map folder")
    return archives[0]


def city_of(archive: Path) -> str:
    """City code from an archive name like ``log_map_archive_<log>____PIT_city_47896.json``."""
    tail = archive.stem.split("____")
    return tail[1].split("_")[0] if len(tail) > 1 else ""


def convert_av2_sensor_log(log_dir: Path) -> tuple[DatasetMeta, pd.DataFrame, list[Lane]]:
    """Meta, trails (ego + vehicle boxes) and lanes of one sensor log folder."""
    log_dir = Path(log_dir)
    log_id = log_dir.name
    poses = _read_feather(log_dir / POSES_FILE, POSE_COLUMNS)
    boxes = _read_feather(annotations_file(log_dir) or log_dir / ANNOTATION_FILES[0], BOX_COLUMNS)
    ego_boxes = boxes[boxes["category"] == EGO_CATEGORY]
    ego_length = float(ego_boxes["length_m"].median()) if len(ego_boxes) else EGO_LENGTH_M
    ego_width = float(ego_boxes["width_m"].median()) if len(ego_boxes) else EGO_WIDTH_M
    boxes = boxes[boxes["category"].isin(list(AV2_VEHICLE_CATEGORIES))]
    poses = poses.drop_duplicates("timestamp_ns").set_index("timestamp_ns").sort_index()
    if poses.empty:
        raise RawDataError(file=log_dir / "city_SE3_egovehicle.feather", message="no ego poses")

    sweeps = np.unique(boxes["timestamp_ns"].to_numpy()) if len(boxes) else poses.index.to_numpy()
    missing = np.setdiff1d(sweeps, poses.index.to_numpy())
    if len(missing):
        raise RawDataError(
            file=log_dir / "city_SE3_egovehicle.feather",
            record=f"timestamp_ns={missing[0]}",
            message=f"no ego pose for {len(missing)} annotated sweep(s)",
        )
    t0_ns = int(sweeps[0])
    first = poses.loc[t0_ns]
    origin = (float(np.round(first["tx_m"])), float(np.round(first["ty_m"])))

    ego = poses.loc[sweeps]
    ego_rot = quaternion_to_matrix(*(ego[c].to_numpy() for c in ("qw", "qx", "qy", "qz")))
    ego_yaw = heading_of(ego_rot)
    ego_forward = np.stack([np.cos(ego_yaw), np.sin(ego_yaw)], axis=1)
    ego_xy = ego[["tx_m", "ty_m"]].to_numpy() + EGO_AXLE_TO_CENTRE_M * ego_forward - origin
    ego_trail = trails_frame(
        trail_id=f"{log_id}:ego", t=(sweeps - t0_ns) * 1e-9, x=ego_xy[:, 0], y=ego_xy[:, 1],
        yaw=ego_yaw, speed=np.nan,
        width=ego_width, length=ego_length, kind="ego", category="car", recording=log_id,
    )

    box_pose = poses.loc[boxes["timestamp_ns"].to_numpy()]
    city_rot = quaternion_to_matrix(*(box_pose[c].to_numpy() for c in ("qw", "qx", "qy", "qz")))
    box_rot = quaternion_to_matrix(*(boxes[c].to_numpy() for c in ("qw", "qx", "qy", "qz")))
    centre = np.einsum("nij,nj->ni", city_rot, boxes[["tx_m", "ty_m", "tz_m"]].to_numpy())
    xy = centre[:, :2] + box_pose[["tx_m", "ty_m"]].to_numpy() - origin
    category = boxes["category"].map(AV2_VEHICLE_CATEGORIES).to_numpy()
    object_trails = trails_frame(
        trail_id=(log_id + ":" + boxes["track_uuid"].astype(str)).to_numpy(),
        t=(boxes["timestamp_ns"].to_numpy() - t0_ns) * 1e-9, x=xy[:, 0], y=xy[:, 1],
        yaw=heading_of(city_rot @ box_rot), speed=np.nan,
        width=boxes["width_m"].to_numpy(), length=boxes["length_m"].to_numpy(),
        kind="object", category=category, recording=log_id,
    )

    archive = _map_archive(log_dir)
    lanes = read_av2_lanes(archive, origin=origin)
    meta = DatasetMeta(
        name=log_id, frame="local", lefthand=False, origin=origin, source=SOURCE_NAME,
        description=f"Argoverse 2 sensor log {log_id}, city frame of {city_of(archive) or 'unknown city'} minus origin",
        extra={"city": city_of(archive), "time_origin_ns": t0_ns, "has_ego": True},
    )
    return meta, concat_trails([ego_trail, object_trails]), lanes

