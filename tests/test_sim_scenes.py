"""Roadside scenes (sim/scenes.py): every vehicle inside a disk over a few seconds, against a slow reference."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from test_sim_fleet import straight_traffic
from test_sim_towns import TINY_TOWN
from trailtr_pl.format import sort_trails, validate_trails
from trailtr_pl.sim.scenes import SceneRecorder, draw_scenes, record_scenes
from trailtr_pl.sim.sensors import SensorModel
from trailtr_pl.sim.source import SimTownSource

RECORDER = SceneRecorder(count=25, radius_m=40.0, min_seconds=3.0, max_seconds=10.0)


def reference_scenes(vehicles: pd.DataFrame, scenes: pd.DataFrame, radius_m: float) -> list[tuple]:
    """Slow reference: per scene, per vehicle, walk its states in time and cut a trail at every state that
    is outside the scene (in time or space); keep runs of at least 2 states."""
    found = []
    for k, scene in enumerate(scenes.itertuples(index=False)):
        for vid, rows in vehicles.groupby("trail_id"):
            run: list[float] = []
            for t, x, y in zip(rows["t"], rows["x"], rows["y"], strict=True):
                inside = (scene.start <= t < scene.start + scene.duration
                          and np.hypot(x - scene.x, y - scene.y) <= radius_m)
                if inside:
                    run.append(t)
                else:
                    if len(run) >= 2:
                        found.append((vid, k, tuple(run)))
                    run = []
            if len(run) >= 2:
                found.append((vid, k, tuple(run)))
    return sorted(found)


def as_runs(recorded: pd.DataFrame) -> list[tuple]:
    runs = []
    for tid, rows in recorded.groupby("trail_id"):
        vid, _, rest = tid.rpartition("@")
        runs.append((vid, int(rest.split("#")[0]), tuple(rows["t"])))
    return sorted(runs)


def test_scenes_record_every_state_inside_them_as_the_reference_does() -> None:
    vehicles = straight_traffic(30, duration_s=60.0, seed=3)
    recorded = record_scenes(vehicles, RECORDER, seed=7)
    scenes = draw_scenes(sort_trails(vehicles), RECORDER, np.random.default_rng(7))
    expected = reference_scenes(vehicles, scenes, RECORDER.radius_m)
    assert as_runs(recorded) == expected
    assert len(expected) > 20
    assert len({k for _, k, _ in expected}) > 10  # most scenes saw someone


def test_recorded_trails_are_valid_objects_within_a_scene_s_duration_and_seed_determined() -> None:
    vehicles = straight_traffic(30, duration_s=60.0, seed=4)
    recorded = record_scenes(vehicles, RECORDER, seed=1)
    validate_trails(recorded, "record_scenes")
    assert list(recorded.columns) == list(vehicles.columns)
    assert recorded.dtypes.to_dict() == vehicles.dtypes.to_dict()
    assert set(recorded["kind"]) == {"object"}
    span = recorded.groupby("trail_id")["t"].agg(lambda t: t.max() - t.min())
    assert span.max() < RECORDER.max_seconds
    pd.testing.assert_frame_equal(recorded, record_scenes(vehicles, RECORDER, seed=1))
    assert not recorded.equals(record_scenes(vehicles, RECORDER, seed=2))


def test_scenes_are_centred_on_moving_vehicles_and_contain_their_anchor() -> None:
    vehicles = straight_traffic(20, duration_s=40.0, seed=5)
    # Half of the states stand still: no scene may be centred on one of them.
    vehicles.loc[vehicles.index % 2 == 0, "speed"] = 0.0
    recorder = SceneRecorder(count=200, radius_m=30.0, anchor_min_speed_mps=2.0)
    scenes = draw_scenes(vehicles, recorder, np.random.default_rng(0))
    moving = vehicles[vehicles["speed"] >= 2.0]
    key = set(zip(moving["x"], moving["y"], strict=True))
    assert all((x, y) in key for x, y in zip(scenes["x"], scenes["y"], strict=True))
    assert scenes["duration"].between(recorder.min_seconds, recorder.max_seconds).all()
    # The anchor state's time lies inside its scene: start <= t_anchor <= start + duration.
    anchor_t = {(x, y): t for x, y, t in zip(moving["x"], moving["y"], moving["t"], strict=True)}
    t = np.array([anchor_t[(x, y)] for x, y in zip(scenes["x"], scenes["y"], strict=True)])
    assert np.all(scenes["start"] <= t) and np.all(t <= scenes["start"] + scenes["duration"])


def test_scenes_that_see_no_trail_are_skipped_and_an_empty_recording_keeps_the_columns() -> None:
    # Scenes shorter than the 0.5 s step hold at most one state of a vehicle, which is no trail, so
    # every scene sees nothing (a tiny town's scene anchored on a vehicle's last state did, and crashed).
    vehicles = straight_traffic(2, duration_s=1.0, seed=0)
    recorder = SceneRecorder(count=50, radius_m=1.0, min_seconds=0.1, max_seconds=0.2)
    recorded = record_scenes(vehicles, recorder, seed=0)
    assert recorded.empty
    assert list(recorded.columns) == list(vehicles.columns)
    assert recorded.dtypes.to_dict() == vehicles.dtypes.to_dict()
    assert record_scenes(vehicles.iloc[:0], recorder).empty


@pytest.mark.parametrize("kwargs, word", [({"count": 0}, "count"), ({"radius_m": 0.0}, "radius_m"),
                                          ({"min_seconds": 5.0, "max_seconds": 2.0}, "min_seconds")])
def test_bad_recorder_settings_are_refused_by_name(kwargs, word) -> None:
    with pytest.raises(ValueError, match=word):
        SceneRecorder(**kwargs)


def test_a_town_recorded_by_scenes_has_no_egos_and_short_tracks(tmp_path) -> None:
    from trailtr_pl.format import read_dataset

    source = SimTownSource(towns=[{"name": "tiny", **TINY_TOWN}], sensor=SensorModel(name="ground_truth"),
                           duration_s=150.0, warmup_s=30.0, log=lambda line: None,
                           scenes={"count": 40, "radius_m": 50.0, "min_seconds": 3.0, "max_seconds": 6.0})
    source.build(tmp_path)
    ds = read_dataset(tmp_path / "tiny", require_lanes=True)
    assert set(ds.trails["kind"]) == {"object"}
    assert ds.trails["trail_id"].nunique() > 20
    span = ds.trails.groupby("trail_id")["t"].agg(lambda t: t.max() - t.min())
    assert span.max() < 6.0
    assert ds.meta.extra["scenes"]["count"] == 40 and "num_egos" not in ds.meta.extra
