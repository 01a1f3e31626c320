"""CommonRoad scenario XML (2018b and 2020a+) -> trail dataset, and its source for ``prepare``.

Lanelets become lanes: the centerline is halfway between ``leftBound`` and ``rightBound`` (both run in
the driving direction), successors come from ``<successor ref=.../>``. A lanelet is a connector when it
is clearly part of a junction: typed ``intersection``, or listed as a successor of an ``<incoming>`` of a
2020-format ``<intersection>``. Dynamic obstacles of vehicle types become trails; CommonRoad has no ego
vehicle, so every trail is an "object" and meta records ``has_ego: false``. Orientation, velocity or
time given as an interval use its midpoint. Parsed with ``xml.etree`` (no commonroad-io dependency).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from trailtr_pl.format import DatasetMeta, Lane, write_dataset
from trailtr_pl.sources.boundaries import midline
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError, require_dir
from trailtr_pl.sources.parallel import convert_recordings
from trailtr_pl.sources.trail_table import empty_trails, trails_frame

SOURCE_NAME = "trailtr_pl.sources.commonroad/1"
COMMONROAD_VEHICLE_TYPES = {
    "car": "car", "taxi": "car", "priorityVehicle": "car", "truck": "truck", "bus": "bus",
    "motorcycle": "motorcycle",
}
# Benchmark ids start with an ISO 3166 alpha-3 country code.
LEFTHAND_COUNTRIES = ("GBR", "IRL", "JPN", "SGP", "AUS", "NZL", "IND", "HKG", "ZAF", "MYS", "THA")
COMMONROAD_LAYOUT = "  <root>/**/<benchmark id>.xml   (CommonRoad scenario files, format 2018b or 2020a+)"


def _number(element: ET.Element | None) -> float:
    """An ``exact`` (or ``intStep``) value, the midpoint of an interval, or NaN when absent."""
    if element is None:
        return np.nan
    for tag in ("exact", "intStep"):
        exact = element.find(tag)
        if exact is not None:
            return float(exact.text)
    start, end = element.find("intervalStart"), element.find("intervalEnd")
    if start is not None and end is not None:
        return 0.5 * (float(start.text) + float(end.text))
    return float(element.text) if element.text and element.text.strip() else np.nan


def _bound(lanelet: ET.Element, tag: str, *, file: Path) -> np.ndarray:
    points = lanelet.findall(f"{tag}/point")
    try:
        xy = np.array([[float(p.findtext("x")), float(p.findtext("y"))] for p in points], dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise RawDataError(file=file, record=f"lanelet {lanelet.get('id')}", message=f"bad {tag} point: {error}") from error
    if len(xy) < 2:
        raise RawDataError(file=file, record=f"lanelet {lanelet.get('id')}", message=f"{tag} has fewer than 2 points")
    return xy


def _connector_ids(root: ET.Element) -> set[str]:
    typed = {
        lanelet.get("id") for lanelet in root.iter("lanelet")
        if any(t.text == "intersection" for t in lanelet.findall("laneletType"))
    }
    in_junction = {
        ref.get("ref")
        for incoming in root.iter("incoming")
        for tag in ("successorsRight", "successorsStraight", "successorsLeft")
        for ref in incoming.findall(tag)
    }
    return typed | in_junction


def read_lanelets(root: ET.Element, *, file: Path) -> list[Lane]:
    """Every lanelet of a parsed scenario as a directed lane (successors limited to known lanelets)."""
    lanelets = root.findall("lanelet")
    known = {lanelet.get("id") for lanelet in lanelets}
    connectors = _connector_ids(root)
    lanes = []
    for lanelet in lanelets:
        lanelet_id = lanelet.get("id")
        center, width = midline(_bound(lanelet, "leftBound", file=file), _bound(lanelet, "rightBound", file=file))
        successors = tuple(s.get("ref") for s in lanelet.findall("successor") if s.get("ref") in known)
        kind = "connector" if lanelet_id in connectors else "lane"
        lanes.append(Lane(id=lanelet_id, kind=kind, points=center, successors=successors, width=width))
    return lanes


def _dynamic_vehicles(root: ET.Element) -> list[ET.Element]:
    # 2018b lists every obstacle as <obstacle> with a <role>; 2020a+ has <dynamicObstacle>.
    obstacles = root.findall("dynamicObstacle") + [o for o in root.findall("obstacle") if o.findtext("role") == "dynamic"]
    return [o for o in obstacles if (o.findtext("type") or "").strip() in COMMONROAD_VEHICLE_TYPES]


def read_obstacle_trails(root: ET.Element, *, file: Path, scenario: str, dt: float) -> pd.DataFrame:
    """Trails of the scenario's dynamic vehicles; time is the step index times ``dt``."""
    columns: dict[str, list] = {name: [] for name in ("trail_id", "step", "x", "y", "yaw", "speed", "width", "length", "category")}
    for obstacle in _dynamic_vehicles(root):
        obstacle_id = obstacle.get("id")
        states = [obstacle.find("initialState"), *obstacle.findall("trajectory/state")]
        states = [s for s in states if s is not None]
        values = np.array(
            [[_number(s.find("time")), _coordinate(s, "x"), _coordinate(s, "y"),
              _number(s.find("orientation")), _number(s.find("velocity"))] for s in states],
            dtype=np.float64,
        )
        bad = np.flatnonzero(np.isnan(values[:, :3]).any(axis=1))
        if len(bad):
            raise RawDataError(
                file=file, record=f"dynamicObstacle {obstacle_id} state {bad[0]}",
                message="state lacks an exact time or a position point (x, y)",
            )
        count = len(values)
        columns["trail_id"] += [f"{scenario}:{obstacle_id}"] * count
        for name, col in (("step", 0), ("x", 1), ("y", 2), ("yaw", 3), ("speed", 4)):
            columns[name].append(values[:, col])
        columns["width"] += [float(obstacle.findtext("shape/rectangle/width", "nan"))] * count
        columns["length"] += [float(obstacle.findtext("shape/rectangle/length", "nan"))] * count
        columns["category"] += [COMMONROAD_VEHICLE_TYPES[obstacle.findtext("type").strip()]] * count
    if not columns["trail_id"]:
        return empty_trails()
    stacked = {name: np.concatenate(columns[name]) for name in ("step", "x", "y", "yaw", "speed")}
    return trails_frame(
        trail_id=np.array(columns["trail_id"]), t=stacked["step"] * dt, x=stacked["x"], y=stacked["y"],
        yaw=stacked["yaw"], speed=np.abs(stacked["speed"]), width=np.array(columns["width"]),
        length=np.array(columns["length"]), kind="object", category=np.array(columns["category"]),
        recording=scenario,
    )


def _coordinate(state: ET.Element, axis: str) -> float:
    text = state.findtext(f"position/point/{axis}")
    return float(text) if text is not None else np.nan


def parse_scenario(path: Path) -> ET.Element:
    """The scenario's root element; RawDataError naming the file if it is not CommonRoad XML."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise RawDataError(file=path, message=f"cannot parse CommonRoad XML: {error}") from error
    if root.tag != "commonRoad":
        raise RawDataError(file=path, message=f"root element is <{root.tag}>, expected <commonRoad>")
    return root


def convert_commonroad_scenario(path: Path, *, name: str | None = None) -> tuple[DatasetMeta, pd.DataFrame, list[Lane]]:
    """Meta, trails and lanes of one scenario file, in the scenario's own planar frame.

    ``name`` (default: the benchmark id, else the file stem) names the dataset and its recording.
    """
    path = Path(path)
    root = parse_scenario(path)
    benchmark = root.get("benchmarkID") or path.stem
    scenario = name or benchmark
    try:
        dt = float(root.get("timeStepSize"))
    except (TypeError, ValueError) as error:
        raise RawDataError(file=path, record="commonRoad", message=f"bad timeStepSize {root.get('timeStepSize')!r}") from error
    meta = DatasetMeta(
        name=scenario, frame="local", lefthand=benchmark[:3] in LEFTHAND_COUNTRIES, origin=(0.0, 0.0),
        source=SOURCE_NAME, description=f"CommonRoad scenario {scenario} ({root.get('source', 'unknown source')})",
        extra={"has_ego": False, "commonroad_version": root.get("commonRoadVersion", ""), "dt": dt},
    )
    trails = read_obstacle_trails(root, file=path, scenario=scenario, dt=dt)
    return meta, trails, read_lanelets(root, file=path)


def convert_commonroad_file(task: tuple[Path, Path, str | None]) -> Path:
    """Convert one scenario file and write it to ``out_dir/<name or file stem>``; returns that folder."""
    path, out_dir, name = task
    meta, trails, lanes = convert_commonroad_scenario(path, name=name)
    return write_dataset(out_dir / (name or path.stem), meta, trails, lanes)


def scenario_names(files: list[Path], root: Path) -> list[str | None]:
    """None (the stem will do) for a file whose stem is unique under ``root``; else a name from its path.

    ``a/X.xml`` and ``b/X.xml`` become ``a__X`` and ``b__X``: both convert, into separate folders and
    recordings, instead of one overwriting the other.
    """
    stems = [path.stem for path in files]
    return [None if stems.count(path.stem) == 1 else "__".join(path.relative_to(root).with_suffix("").parts)
            for path in files]


class CommonRoadSource:
    """CommonRoad scenario files under ``root`` (optionally only the named ``scenarios``), one dataset each.

    An unusable file is skipped and listed (``strict=True``: an error); see ``convert_recordings``.
    """

    def __init__(self, *, root: str, scenarios: list[str] | None = None, workers: int = 1,
                 strict: bool = False) -> None:
        self.root = Path(root)
        self.scenarios = list(scenarios) if scenarios is not None else None
        self.workers = int(workers)
        self.strict = bool(strict)

    def scenario_files(self) -> list[Path]:
        """The scenario files, sorted; ``scenarios`` entries match a file stem (every file of that stem) or
        a path below ``root`` without ``.xml`` (``a/X``)."""
        root = require_dir(self.root, dataset="CommonRoad", layout=COMMONROAD_LAYOUT)
        files = sorted(root.rglob("*.xml"))
        if self.scenarios is None:
            chosen = files
        else:
            def matches(path: Path, name: str) -> bool:
                return name in (path.stem, path.relative_to(root).with_suffix("").as_posix())

            absent = [name for name in self.scenarios if not any(matches(path, name) for path in files)]
            if absent:
                raise RawDataNotFoundError(dataset=f"CommonRoad scenario {absent[0]!r}",
                                           path=root / f"{absent[0]}.xml", layout=COMMONROAD_LAYOUT)
            chosen = [path for path in files if any(matches(path, name) for name in self.scenarios)]
        if not chosen:
            raise RawDataNotFoundError(dataset="CommonRoad (no .xml scenarios found)", path=root, layout=COMMONROAD_LAYOUT)
        return chosen

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Convert every scenario into ``out_dir``; returns the skipped ones (see ``convert_recordings``)."""
        files = self.scenario_files()
        names = scenario_names(files, self.root.expanduser())
        tasks = [(path, Path(out_dir), name) for path, name in zip(files, names, strict=True)]
        _, skipped = convert_recordings(convert_commonroad_file, tasks, workers=self.workers, label="commonroad",
                                        strict=self.strict)
        return [skip.as_dict() for skip in skipped]
