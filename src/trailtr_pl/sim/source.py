"""The built-in dataset source: simulated towns, recorded by a fleet through a sensor model.

``SimTownSource(...).build(out_dir)`` writes one trail dataset folder per town, ``out_dir/<town name>/``
(see docs/contracts.md, "Dataset sources").
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from trailtr_pl.atomic import scratch_directory
from trailtr_pl.format import DatasetMeta, write_dataset
from trailtr_pl.sim.build_town import recording_name, run_seeds, simulate_town
from trailtr_pl.sim.clock import jitter_sample_times
from trailtr_pl.sim.fleet import record_fleet
from trailtr_pl.sim.scenes import SceneRecorder, record_scenes
from trailtr_pl.sim.sensors import SensorModel, apply_sensor_model
from trailtr_pl.sim.town import TownSpec, town_from_dict, town_to_dict


class SimTownSource:
    """Simulate each town with SUMO, record it with ``num_egos`` fleet vehicles (or with roadside
    ``scenes``) and a sensor model.

    Args:
        towns: town specs as dicts (see ``town.town_from_dict``): ``name``, ``network``, seeds, ...
        sensor: how the fleet perceives other vehicles (a dict is taken as SensorModel keywords).
        num_egos: recording vehicles per town.
        sensor_range_m: egos see vehicles within this distance.
        duration_s, warmup_s: recorded simulated time per town, and the warm-up before it; a town's
            own keys override them.
        seed: run seed, mixed with each town's ``sim_seed``: a different seed gives new traffic on the
            same road networks.
        town_defaults: keys every town gets unless it sets them (e.g. ``{"lefthand": true}``).
        ego_position_noise_m, ego_yaw_noise_rad: localisation noise of the egos' own trails.
        scenes: record each town with fixed roadside observers instead of the fleet
            (``trailtr_pl.sim.scenes``; a dict is taken as SceneRecorder keywords); ``num_egos``,
            ``sensor_range_m`` and the ego noise are then unused.
        clock_jitter_s: each sampling instant of a recording is stamped up to this far (uniform) from
            its exact simulation time, all rows of the instant alike (``trailtr_pl.sim.clock``); 0 keeps
            the exact steps.
        log: progress printer (one line per town and stage; every line names its town).
        workers: towns built at a time. SUMO runs as a subprocess and most of a town's time is spent
            there, so two threads keep two cores busy; each town depends only on its own seeds, so the
            folders are the same for any number of workers.
    """

    def __init__(self, *, towns: list[dict[str, Any]], sensor: SensorModel | dict[str, Any], num_egos: int = 20,
                 sensor_range_m: float = 50.0, duration_s: float = 900.0, warmup_s: float = 120.0,
                 seed: int = 0, town_defaults: dict[str, Any] | None = None,
                 ego_position_noise_m: float = 0.05, ego_yaw_noise_rad: float = 0.005,
                 scenes: SceneRecorder | dict[str, Any] | None = None, clock_jitter_s: float = 0.0,
                 log: Callable[[str], None] | None = None, workers: int = 2) -> None:
        defaults = {"duration_s": duration_s, "warmup_s": warmup_s, **(town_defaults or {})}
        self.towns: list[TownSpec] = [town_from_dict(t, defaults) for t in towns]
        names = [t.name for t in self.towns]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ValueError(f"SimTownSource: town name(s) {duplicated} appear more than once; "
                             f"each town is written to its own folder")
        if not self.towns:
            raise ValueError("SimTownSource: no towns given")
        self.sensor = sensor if isinstance(sensor, SensorModel) else SensorModel(**sensor)
        self.num_egos = num_egos
        self.sensor_range_m = sensor_range_m
        self.seed = seed
        self.ego_position_noise_m = ego_position_noise_m
        self.ego_yaw_noise_rad = ego_yaw_noise_rad
        self.scenes = scenes if isinstance(scenes, SceneRecorder) or scenes is None else SceneRecorder(**scenes)
        if not 0.0 <= clock_jitter_s < float("inf"):
            raise ValueError(f"SimTownSource: clock_jitter_s must be >= 0, got {clock_jitter_s}")
        steps = sorted({t.simulation.step_s for t in self.towns})
        if 2 * clock_jitter_s >= steps[0]:
            raise ValueError(f"SimTownSource: clock_jitter_s {clock_jitter_s} s must be below half the smallest "
                             f"simulation step ({steps[0]} s)")
        self.clock_jitter_s = clock_jitter_s
        self.log = log or _print_flush
        if workers < 1:
            raise ValueError(f"SimTownSource: workers must be at least 1, got {workers}")
        self.workers = workers

    def build(self, out_dir: Path) -> None:
        out_dir = Path(out_dir)

        def build_one(index: int, town: TownSpec) -> None:
            self.log(f"[sim] town {index}/{len(self.towns)}: {town.name} ({town.network.kind})")
            start = time.perf_counter()
            self.build_town(town, out_dir / town.name)
            self.log(f"[sim] {town.name}: done in {time.perf_counter() - start:.1f} s")

        # One worker builds the towns in order; list() re-raises the first town's error once the running
        # towns have finished.
        with ThreadPoolExecutor(max_workers=min(self.workers, len(self.towns))) as pool:
            list(pool.map(build_one, range(1, len(self.towns) + 1), self.towns))

    def build_town(self, town: TownSpec, folder: Path) -> dict[str, float]:
        """Simulate, record and write one town's dataset folder; returns wall-clock seconds per stage."""
        seeds = run_seeds(town, self.seed)
        # pid-named, so a later build removes the folders of killed ones (see trailtr_pl.atomic)
        with scratch_directory(tempfile.gettempdir(), "trailtr-sim-") as workdir:
            sim = simulate_town(town, workdir=workdir, seed=self.seed, log=self.log)
        seconds = dict(sim.seconds)
        start = time.perf_counter()
        if self.scenes is None:
            recorded = record_fleet(sim.vehicles, num_egos=self.num_egos, sensor_range_m=self.sensor_range_m,
                                    ego_position_noise_m=self.ego_position_noise_m,
                                    ego_yaw_noise_rad=self.ego_yaw_noise_rad, seed=seeds["fleet"])
            recorder = {"num_egos": self.num_egos, "sensor_range_m": self.sensor_range_m}
            seen_by = ""
        else:
            recorded = record_scenes(sim.vehicles, self.scenes, seed=seeds["fleet"])
            recorder = {"scenes": dataclasses.asdict(self.scenes)}
            seen_by = f" by {self.scenes.count} roadside scenes"
        sensed = apply_sensor_model(recorded, self.sensor, seed=seeds["sensor"])
        sensed = jitter_sample_times(sensed, self.clock_jitter_s, np.random.default_rng(seeds["clock"]))
        seconds["fleet and sensor"] = time.perf_counter() - start
        self.log(f"[sim] {town.name}: fleet and sensor {seconds['fleet and sensor']:.1f} s, "
                 f"{len(sensed)} of {len(sim.vehicles)} vehicle states observed")
        meta = DatasetMeta(name=town.name, frame="local", lefthand=sim.lefthand, source=_source_label(),
                           description=f"SUMO simulation of town {town.name!r}, recording "
                                       f"{recording_name(town, self.seed)}{seen_by}, sensor "
                                       f"{self.sensor.name!r}",
                           extra={"town": town_to_dict(town), "seed": self.seed, **recorder,
                                  "sensor": self.sensor.name,
                                  **({"clock_jitter_s": self.clock_jitter_s} if self.clock_jitter_s else {})})
        start = time.perf_counter()
        write_dataset(folder, meta, sensed, sim.lanes)
        seconds["write"] = time.perf_counter() - start
        return seconds


def _source_label() -> str:
    return (f"trailtr_pl.sim {importlib.metadata.version('trailtr_pl')}, "
            f"SUMO {importlib.metadata.version('eclipse-sumo')}")


def _print_flush(line: str) -> None:
    print(line, flush=True)
