"""A tiny nuPlan root: one log database with the devkit's table definitions, and a map.gpkg.

Log ``2021.05.12.22.00.38_veh-35_01008_01518`` (us-ma-boston): 5 lidar sweeps at 20 Hz, the ego driving
east from the map origin, one vehicle track (yaw 0.3 rad) and one pedestrian. Map (UTM metres):
lane 10 east for 20 m, connector 20 turning north, lane 11 north for 20 m.
"""

from __future__ import annotations

import math
import sqlite3
from pathlib import Path

import numpy as np
import pyogrio.raw
import shapely

LOG = "2021.05.12.22.00.38_veh-35_01008_01518"
X0, Y0 = 331_000.0, 4_690_000.0
CAR_YAW = 0.3

SCHEMA = """
CREATE TABLE log (token BLOB NOT NULL PRIMARY KEY, vehicle_name VARCHAR(64), date VARCHAR(64),
    timestamp INTEGER, logfile VARCHAR(64), location VARCHAR(64), map_version VARCHAR(64));
CREATE TABLE ego_pose (token BLOB NOT NULL PRIMARY KEY, timestamp INTEGER, x FLOAT, y FLOAT, z FLOAT,
    qw FLOAT, qx FLOAT, qy FLOAT, qz FLOAT, vx FLOAT, vy FLOAT, vz FLOAT, acceleration_x FLOAT,
    acceleration_y FLOAT, acceleration_z FLOAT, angular_rate_x FLOAT, angular_rate_y FLOAT, angular_rate_z FLOAT,
    epsg INTEGER, log_token BLOB REFERENCES log(token));
CREATE TABLE lidar (token BLOB NOT NULL PRIMARY KEY, log_token BLOB REFERENCES log(token), channel VARCHAR(64),
    model VARCHAR(64), translation BLOB, rotation BLOB);
CREATE TABLE scene (token BLOB NOT NULL PRIMARY KEY, log_token BLOB REFERENCES log(token), name TEXT,
    goal_ego_pose_token BLOB, roadblock_ids TEXT);
CREATE TABLE lidar_pc (token BLOB NOT NULL PRIMARY KEY, next_token BLOB, prev_token BLOB,
    scene_token BLOB REFERENCES scene(token), ego_pose_token BLOB REFERENCES ego_pose(token),
    lidar_token BLOB REFERENCES lidar(token), timestamp INTEGER, filename VARCHAR(128));
CREATE TABLE category (token BLOB NOT NULL PRIMARY KEY, name VARCHAR(64), description TEXT);
CREATE TABLE track (token BLOB NOT NULL PRIMARY KEY, category_token BLOB REFERENCES category(token),
    width FLOAT, length FLOAT, height FLOAT);
CREATE TABLE lidar_box (token BLOB NOT NULL PRIMARY KEY, lidar_pc_token BLOB REFERENCES lidar_pc(token),
    track_token BLOB REFERENCES track(token), next_token BLOB, prev_token BLOB, x FLOAT, y FLOAT, z FLOAT,
    width FLOAT, length FLOAT, height FLOAT, vx FLOAT, vy FLOAT, vz FLOAT, yaw FLOAT, confidence FLOAT);
"""


def _token(name: str) -> bytes:
    return name.encode().ljust(8, b"_")


def write_db(path: Path, *, location: str = "boston", map_version: str = "us-ma-boston", drop: str = "",
             log: str = LOG) -> Path:
    """The log database ``log``; ``drop`` names a table to leave out (for error tests)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    db = sqlite3.connect(path)
    db.executescript(SCHEMA)
    db.execute("INSERT INTO log VALUES (?,?,?,?,?,?,?)",
               (_token("log"), "veh-35", "2021-05-12", 1_620_857_000_000_000, log, location, map_version))
    db.execute("INSERT INTO scene VALUES (?,?,?,?,?)", (_token("scene"), _token("log"), "scene-a", None, ""))
    db.executemany("INSERT INTO category VALUES (?,?,?)",
                   [(_token("cveh"), "vehicle", ""), (_token("cped"), "pedestrian", "")])
    db.executemany("INSERT INTO track VALUES (?,?,?,?,?)",
                   [(_token("tcar"), _token("cveh"), 1.9, 4.7, 1.5), (_token("tped"), _token("cped"), 0.6, 0.6, 1.8)])
    for k in range(5):
        stamp = 1_620_857_000_000_000 + k * 50_000
        db.execute("INSERT INTO ego_pose VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                   (_token(f"ep{k}"), stamp, X0 + k * 0.5, Y0, 0.0, 1.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 32619, _token("log")))
        db.execute("INSERT INTO lidar_pc VALUES (?,?,?,?,?,?,?,?)",
                   (_token(f"pc{k}"), None, None, _token("scene"), _token(f"ep{k}"), None, stamp, f"{k}.pcd"))
        for track, yaw, xy in (("tcar", CAR_YAW, (X0 + 5 + k * 0.4, Y0 + 0.2)), ("tped", 0.0, (X0 + 8, Y0 + 6))):
            db.execute("INSERT INTO lidar_box VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                       (_token(f"b{track}{k}"), _token(f"pc{k}"), _token(track), None, None, *xy, 0.0,
                        1.9, 4.7, 1.5, 8.0 * math.cos(yaw), 8.0 * math.sin(yaw), 0.0, yaw, 0.9))
    if drop:
        db.execute(f"DROP TABLE {drop}")
    db.commit()
    db.close()
    return path


def write_gpkg(path: Path) -> Path:
    """map.gpkg with ``baseline_paths`` and ``lane_connectors`` in nuPlan's field names."""
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = shapely.to_wkb(np.array([
        shapely.LineString([(X0, Y0), (X0 + 20, Y0)]),
        shapely.LineString([(X0 + 30, Y0 + 10), (X0 + 30, Y0 + 30)]),
        shapely.LineString([(X0 + 20, Y0), (X0 + 27, Y0 + 3), (X0 + 30, Y0 + 10)]),
    ]))
    fields = [np.array(["10", "11", None], dtype=object), np.array([None, None, "1"], dtype=object)]
    pyogrio.raw.write(path, lines, fields, fields=["lane_fid", "lane_connector_fid"], layer="baseline_paths",
                      driver="GPKG", geometry_type="LineString", crs="EPSG:32619")
    polygon = shapely.to_wkb(np.array([shapely.Polygon([(X0 + 20, Y0 - 2), (X0 + 32, Y0 + 10), (X0 + 28, Y0 + 10)])]))
    # Feature 1 of lane_connectors is connector "1": it leaves lane 10 and enters lane 11.
    pyogrio.raw.write(path, polygon, [np.array([10]), np.array([11])], fields=["exit_lane_fid", "entry_lane_fid"],
                      layer="lane_connectors", driver="GPKG", geometry_type="Polygon", crs="EPSG:32619", append=True)
    return path


def write_nuplan(root: Path, **db_options: str) -> Path:
    write_db(root / "nuplan-v1.1" / "splits" / "mini" / f"{LOG}.db", **db_options)
    write_gpkg(root / "maps" / "us-ma-boston" / "9.12.1817" / "map.gpkg")
    return root
