"""nuPlan source for ``prepare``: log databases -> one trail dataset per map location.

Layout: ``<root>/**/<log>.db`` and ``<root>/maps/<location>/<version>/map.gpkg``. A log's location is
its ``log.map_version`` when that names a map folder, else its ``log.location`` (short names such as
``las_vegas`` are mapped to the map folder names). Lanes are cropped to ``lane_margin_m`` around the
split's trails. Logs are converted one at a time (``workers`` in parallel) and streamed into their
location's dataset (``StreamedLocation``), so memory does not grow with the number of logs.
Coordinates are the map's UTM frame minus ``origin`` (the rounded mean trail position).
The original split: ``logs=val`` and ``logs=test`` are the devkit's log lists (shipped in
``sources/splits/nuplan_{val,test}.txt``), ``logs=train`` every log under the root that is in neither
(the devkit's 13,180 train logs when the root holds the whole release). ``logs`` also takes a list
of names or a text file with one per line.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from trailtr_pl.format import DatasetMeta
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError, require_dir
from trailtr_pl.sources.name_lists import parse_names, shipped_names
from trailtr_pl.sources.nuplan_db import read_log_info, read_nuplan_log
from trailtr_pl.sources.nuplan_map import read_nuplan_lanes
from trailtr_pl.sources.parallel import Skipped, attempt, iter_convert_recordings, report_skips
from trailtr_pl.sources.streamed_location import StreamedLocation

SOURCE_NAME = "trailtr_pl.sources.nuplan/1"
NUPLAN_LOCATIONS = {
    "us-nv-las-vegas-strip": False, "us-pa-pittsburgh-hazelwood": False, "us-ma-boston": False,
    "sg-one-north": True,
}
LOCATION_ALIASES = {"las_vegas": "us-nv-las-vegas-strip", "pittsburgh": "us-pa-pittsburgh-hazelwood",
                    "boston": "us-ma-boston", "singapore": "sg-one-north"}
NUPLAN_LAYOUT = """  <root>/**/<log name>.db                       (nuPlan log databases, e.g. <root>/nuplan-v1.1/splits/mini/)
  <root>/maps/<location>/<version>/map.gpkg      (locations: us-nv-las-vegas-strip, us-pa-pittsburgh-hazelwood,
                                                  us-ma-boston, sg-one-north)"""

SHIPPED_LOG_LISTS = ("val", "test")  # log_splits of nuplan-devkit's splitter/nuplan.yaml
TRAIN_LOGS = "train"  # every log in the root that is in no shipped list


def shipped_logs(name: str) -> list[str]:
    """The devkit's ``val`` (1,381) or ``test`` (1,349) log names."""
    return shipped_names(f"nuplan_{name}.txt")


def log_location(path: Path) -> str:
    """The map location of a log database (RawDataError naming the log if it is not a known map)."""
    info = read_log_info(path)
    for candidate in (info["map_version"], info["location"]):
        name = LOCATION_ALIASES.get(candidate, candidate)
        if name in NUPLAN_LOCATIONS:
            return name
    raise RawDataError(file=path, record=f"log {info['logfile']}",
                       message=f"unknown map location {info['location']!r} / {info['map_version']!r}; "
                               f"known: {sorted(NUPLAN_LOCATIONS)}")


def map_file(root: Path, location: str) -> Path:
    """The newest ``map.gpkg`` version of a location."""
    versions = sorted((root / "maps" / location).glob("*/map.gpkg"))
    if not versions:
        raise RawDataError(file=root / "maps" / location, message=f"no <version>/map.gpkg for location {location!r}")
    return versions[-1]


def nuplan_meta(location: str, gpkg: Path, origin: tuple[float, float], logs: int) -> DatasetMeta:
    return DatasetMeta(
        name=f"nuplan-{location}", frame="local", lefthand=NUPLAN_LOCATIONS[location], origin=origin,
        source=SOURCE_NAME, description=f"nuPlan {location}: {logs} logs, map {gpkg.parent.name}",
        extra={"has_ego": True, "location": location, "map_version": gpkg.parent.name},
    )


class NuPlanSource:
    """nuPlan logs under ``root`` (all, a list of log names, or a text file of them).

    An unusable log (unreadable database, a missing table or column, an unknown map location, no map
    for its location, trails failing validation) is skipped and listed by its ``.db`` path, the other
    logs convert (``strict=True``: an error); see ``parallel.report_skips``. Listed logs absent from the
    root are ``missing_logs``' business.
    """

    def __init__(self, *, root: str, logs: list[str] | str | None = None, lane_margin_m: float = 30.0,
                 workers: int = 1, missing_logs: str = "error", strict: bool = False) -> None:
        if missing_logs not in ("error", "skip"):
            raise ValueError(f"missing_logs must be 'error' or 'skip', got {missing_logs!r}")
        self.root = Path(root)
        self.logs = logs
        self.lane_margin_m = float(lane_margin_m)
        self.workers = int(workers)
        self.missing_logs = missing_logs
        self.strict = bool(strict)

    def log_files(self) -> list[Path]:
        """The chosen logs' database files; listed logs absent from the root are an error (or skipped)."""
        root = require_dir(self.root, dataset="nuPlan", layout=NUPLAN_LAYOUT)
        found = {p.stem: p for p in sorted(root.rglob("*.db"))}
        names = self.logs
        if names == TRAIN_LOGS:
            held_out = {name for split in SHIPPED_LOG_LISTS for name in shipped_logs(split)}
            names = sorted(set(found) - held_out)
        elif isinstance(names, str) and names in SHIPPED_LOG_LISTS:
            names = shipped_logs(names)
        elif isinstance(names, str):
            listing = Path(names).expanduser()
            if not listing.is_file():
                raise RawDataNotFoundError(dataset="nuPlan log list", path=listing,
                                           layout=f"  one log name per line, or one of {[TRAIN_LOGS, *SHIPPED_LOG_LISTS]}")
            names = parse_names(listing.read_text())
        names = sorted(found) if names is None else list(names)
        absent = [name for name in names if name not in found]
        if absent and self.missing_logs == "skip" and len(absent) < len(names):
            print(f"[nuplan] {len(absent)} of {len(names)} listed logs are not under {root} and are skipped "
                  f"(first: {absent[0]})", flush=True)
            names, absent = [name for name in names if name in found], []
        if absent or not names:
            raise RawDataNotFoundError(dataset=f"nuPlan log {absent[0]!r}" if absent else "nuPlan (no .db logs found)",
                                       path=root / f"{absent[0]}.db" if absent else root, layout=NUPLAN_LAYOUT)
        return [found[name] for name in names]

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Convert log by log: each log's trails go straight to its location's scratch file; returns the
        skipped logs.

        Logs are visited in trail-id order (ids are ``<log>:<track>``), so every location's file comes
        out sorted without a sort over the whole location; memory holds a few logs at a time.
        """
        out_dir = Path(out_dir)
        files = sorted(self.log_files(), key=lambda p: p.stem + ":")
        skips: list[Skipped] = []
        located = {path: attempt(lambda path=path: log_location(path), str(path)) for path in files}
        skips += [outcome for outcome in located.values() if isinstance(outcome, Skipped)]
        locations = {path: loc for path, loc in located.items() if not isinstance(loc, Skipped)}
        gpkgs = {}
        for location in sorted(set(locations.values())):
            gpkg = attempt(lambda location=location: map_file(self.root, location), str(self.root / "maps" / location))
            if isinstance(gpkg, Skipped):  # every log of the location is unusable without its map
                skips += [Skipped(recording=str(path), reason=gpkg.reason) for path, loc in locations.items()
                          if loc == location]
            else:
                gpkgs[location] = gpkg
        usable = [path for path in files if locations.get(path) in gpkgs]
        out_dir.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".nuplan-", dir=out_dir) as scratch:
            streams = {location: StreamedLocation(Path(scratch) / f"{location}.parquet") for location in gpkgs}
            converted = 0
            for path, log_trails in iter_convert_recordings(read_nuplan_log, usable, skips, workers=self.workers,
                                                            label="nuplan logs"):
                appended = attempt(lambda p=path, t=log_trails: streams[locations[p]].append(t, source=str(p)),
                                   str(path))
                if isinstance(appended, Skipped):
                    skips.append(appended)
                else:
                    converted += 1
            report_skips(skips, label="nuplan", strict=self.strict, total=len(files), converted=converted)
            for location, stream in streams.items():
                if not stream.recordings:
                    stream.discard()
                    continue
                gpkg = gpkgs[location]
                stream.finish(out_dir / location, margin_m=self.lane_margin_m,
                              meta=lambda origin, logs, loc=location, g=gpkg: nuplan_meta(loc, g, origin, logs),
                              lanes=lambda origin, g=gpkg: read_nuplan_lanes(g, origin=origin))
                print(f"[nuplan] {location}: {len(stream.recordings)} logs -> {out_dir / location}", flush=True)
        return [skip.as_dict() for skip in skips]
