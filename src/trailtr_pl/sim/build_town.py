"""Simulating one town end to end: network, lanes, demand, SUMO run and ground-truth trails."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from trailtr_pl.format import Lane
from trailtr_pl.sim.demand import write_trips
from trailtr_pl.sim.fcd import fcd_to_trails
from trailtr_pl.sim.net_lanes import net_is_lefthand, read_net_lanes
from trailtr_pl.sim.networks import build_network
from trailtr_pl.sim.simulate import read_fcd, run_simulation
from trailtr_pl.sim.town import TownSpec
from trailtr_pl.sim.vtypes import sample_vtypes, vtypes_additional_xml

# SUMO and randomTrips take seeds as C ints.
_MAX_SEED = 2**31 - 1


@dataclass
class SimulatedTown:
    """Ground truth of one town run: every vehicle's trail (kind "object"), the lanes, the driving side,
    and wall-clock seconds per stage (for progress lines and the benchmark)."""

    vehicles: pd.DataFrame
    lanes: list[Lane]
    lefthand: bool
    vtypes: pd.DataFrame
    seconds: dict[str, float] = field(default_factory=dict)


def run_seeds(town: TownSpec, seed: int) -> dict[str, int]:
    """Independent seeds of one run's random stages, from the source seed and the town's sim seed."""
    # A stage added later goes last: SeedSequence gives the earlier stages the same seeds as before.
    stages = ("vtypes", "demand", "sumo", "fleet", "sensor", "clock")
    states = np.random.SeedSequence([seed, town.sim_seed]).generate_state(len(stages))
    return {stage: int(state) % _MAX_SEED for stage, state in zip(stages, states, strict=True)}


def recording_name(town: TownSpec, seed: int) -> str:
    return f"{town.name}/seed{seed}-run{town.sim_seed}"


def simulate_town(town: TownSpec, *, workdir: Path, seed: int = 0,
                  log: Callable[[str], None] = print) -> SimulatedTown:
    """Simulate ``town`` with SUMO intermediates in ``workdir`` (which must exist and may be discarded).

    Nothing of ``workdir``'s path or the wall clock reaches the result, so it is a function of
    (town, seed) alone.
    """
    seeds = run_seeds(town, seed)
    seconds: dict[str, float] = {}
    what = f"town {town.name!r}"

    def stage(name: str, run: Callable[[], object]) -> object:
        start = time.perf_counter()
        result = run()
        seconds[name] = time.perf_counter() - start
        log(f"[sim] {town.name}: {name} {seconds[name]:.1f} s")
        return result

    workdir = workdir.resolve()
    net_file = workdir / "town.net.xml"
    stage("network", lambda: build_network(town.network, out_file=net_file, lefthand=town.lefthand,
                                           seed=town.network_seed, what=f"{what}: network"))
    lanes = stage("lanes", lambda: read_net_lanes(net_file))
    vtypes = sample_vtypes(seeds["vtypes"], variants=town.vtype_variants)
    vtypes_file = workdir / "vtypes.add.xml"
    vtypes_file.write_text(vtypes_additional_xml(vtypes))
    end_s = town.warmup_s + town.duration_s
    trips_file = workdir / "trips.xml"
    stage("demand", lambda: write_trips(net_file=net_file, vtypes_file=vtypes_file, out_file=trips_file,
                                        end_s=end_s, demand=town.demand, seed=seeds["demand"],
                                        what=f"{what}: demand"))
    fcd_file = workdir / "fcd.parquet"
    stage("simulation", lambda: run_simulation(net_file=net_file, vtypes_file=vtypes_file, trips_file=trips_file,
                                               out_file=fcd_file, end_s=end_s, settings=town.simulation,
                                               seed=seeds["sumo"], what=f"{what}: simulation"))

    def to_trails() -> pd.DataFrame:
        fcd = read_fcd(fcd_file)
        fcd = fcd[fcd["time"].to_numpy() >= town.warmup_s]
        if fcd.empty:
            raise RuntimeError(f"{what}: no vehicle was on the road after the {town.warmup_s:g} s warm-up; "
                               f"raise the demand (period_s {town.demand.period_s:g}) or the duration")
        return fcd_to_trails(fcd, vtypes, step_s=town.simulation.step_s, recording=recording_name(town, seed))

    vehicles = stage("trails", to_trails)
    return SimulatedTown(vehicles=vehicles, lanes=lanes, lefthand=net_is_lefthand(net_file), vtypes=vtypes,
                         seconds=seconds)
