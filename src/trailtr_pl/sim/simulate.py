"""Running a town's traffic with SUMO's sublane model and reading its floating car data (FCD)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from trailtr_pl.sim.sumo_run import SumoError, run_sumo, sumo_binary

# SUMO 1.28 writes FCD as parquet when the file name ends in .parquet: far faster to read than XML.
FCD_ATTRIBUTES = ("x", "y", "angle", "type", "speed", "lane")
FCD_COLUMNS = {"timestep_time": "time", "vehicle_id": "id", "vehicle_x": "x", "vehicle_y": "y",
               "vehicle_angle": "angle", "vehicle_type": "type", "vehicle_speed": "speed", "vehicle_lane": "lane"}


@dataclass(frozen=True)
class SimulationSettings:
    """``step_s``: simulation and recording step. ``lateral_resolution_m``: sublane width; vehicles move
    sideways within lanes in steps of it (SUMO's sublane model); -1, SUMO's own default, switches that
    model off: every vehicle then drives on its lane's centre line and changes lanes within one step.
    ``time_to_teleport_s``: how long a stuck vehicle waits before SUMO moves it ahead (its trail is split
    there)."""

    step_s: float = 0.5
    lateral_resolution_m: float = 0.8
    time_to_teleport_s: float = 120.0


def run_simulation(*, net_file: Path, vtypes_file: Path, trips_file: Path, out_file: Path, end_s: float,
                   settings: SimulationSettings, seed: int, what: str) -> Path:
    """Simulate [0, end_s) and write the FCD parquet ``out_file`` (x, y = front bumper centre)."""
    if out_file.suffix != ".parquet":
        raise ValueError(f"{what}: FCD output must be a .parquet file, got {out_file}")
    args = ["--net-file", net_file, "--additional-files", vtypes_file, "--route-files", trips_file,
            "--begin", "0", "--end", f"{end_s:g}", "--step-length", f"{settings.step_s:g}",
            "--lateral-resolution", f"{settings.lateral_resolution_m:g}",
            "--time-to-teleport", f"{settings.time_to_teleport_s:g}", "--seed", str(seed),
            "--fcd-output", out_file, "--fcd-output.attributes", ",".join(FCD_ATTRIBUTES),
            "--ignore-route-errors", "--no-step-log", "--no-warnings", "--threads", "1"]
    run_sumo(sumo_binary("sumo"), args, cwd=out_file.parent, what=what)
    if not out_file.is_file():
        raise SumoError(f"{what}: SUMO finished but wrote no FCD file {out_file}")
    return out_file


def read_fcd(path: Path) -> pd.DataFrame:
    """FCD parquet -> frame with columns time, id, x, y, angle, type, speed, lane (SUMO's units)."""
    frame = pd.read_parquet(path, columns=list(FCD_COLUMNS))
    return frame.rename(columns=FCD_COLUMNS)
