"""Building tiny simulated towns end to end: determinism, geometry, lanes, driving side, errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
from shapely import STRtree

from trailtr_pl.format import check_successor_gaps, read_dataset
from trailtr_pl.sim.net_lanes import read_net_lanes
from trailtr_pl.sim.networks import GridNetwork, build_network
from trailtr_pl.sim.sensors import SensorModel
from trailtr_pl.sim.simulate import SimulationSettings, run_simulation
from trailtr_pl.sim.source import SimTownSource
from trailtr_pl.sim.sumo_run import SumoError

TINY_TOWN = {"network": {"kind": "grid", "number": 3, "length_m": 150.0, "attach_length_m": 60.0},
             "demand": {"period_s": 1.5, "min_trip_m": 100.0}}


def build(out: Path, *, lefthand: bool = False, seed: int = 0, clock_jitter_s: float = 0.0) -> Path:
    source = SimTownSource(towns=[{"name": "tiny", "lefthand": lefthand, **TINY_TOWN}],
                           sensor=SensorModel(name="ground_truth"), num_egos=4, duration_s=150.0, warmup_s=30.0,
                           seed=seed, clock_jitter_s=clock_jitter_s, log=lambda line: None)
    source.build(out)
    return out / "tiny"


@pytest.fixture(scope="module")
def right_town(tmp_path_factory) -> Path:
    return build(tmp_path_factory.mktemp("right"))


@pytest.fixture(scope="module")
def left_town(tmp_path_factory) -> Path:
    return build(tmp_path_factory.mktemp("left"), lefthand=True)


def lane_segments(lanes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, 2) starts, (S, 2) ends and (S,) half widths of every lane segment."""
    starts = np.concatenate([lane.points[:-1] for lane in lanes])
    ends = np.concatenate([lane.points[1:] for lane in lanes])
    half = np.concatenate([np.full(len(lane.points) - 1, lane.width / 2) for lane in lanes])
    keep = np.hypot(*(ends - starts).T) > 1e-6
    return starts[keep], ends[keep], half[keep]


def nearby_pairs(points: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float):
    """(P,) point index, (P,) segment index, (P,) distance and (P, 2) closest point, for pairs within radius."""
    tree = STRtree(shapely.linestrings(np.stack([starts, ends], axis=1)))
    point_idx, seg_idx = tree.query(shapely.points(points), predicate="dwithin", distance=radius)
    a, b, p = starts[seg_idx], ends[seg_idx], points[point_idx]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    closest = a + s[:, None] * ab
    return point_idx, seg_idx, np.hypot(*(p - closest).T), closest


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def moving_points(trails):
    moving = trails[trails["speed"] > 1.0]
    return moving[["x", "y"]].to_numpy(), moving["yaw"].to_numpy()


def share_on_matching_lanes(folder: Path) -> float:
    """Share of moving cuboid centres within half a lane width of a lane heading within 30 deg of them."""
    ds = read_dataset(folder, require_lanes=True)
    points, yaw = moving_points(ds.trails)
    starts, ends, half = lane_segments(ds.lanes)
    point_idx, seg_idx, dist, _ = nearby_pairs(points, starts, ends, radius=float(half.max()))
    seg_yaw = np.arctan2(*(ends - starts)[:, ::-1].T)
    ok = (dist <= half[seg_idx]) & (angle_between(yaw[point_idx], seg_yaw[seg_idx]) < np.radians(30))
    return np.unique(point_idx[ok]).size / len(points)


def share_with_oncoming_traffic_on_the_right(folder: Path) -> float:
    """Among moving points with an oncoming lane within 8 m, the share whose nearest one is on their right."""
    ds = read_dataset(folder, require_lanes=True)
    points, yaw = moving_points(ds.trails)
    starts, ends, _ = lane_segments([lane for lane in ds.lanes if lane.kind == "lane"])
    point_idx, seg_idx, dist, closest = nearby_pairs(points, starts, ends, radius=8.0)
    seg_yaw = np.arctan2(*(ends - starts)[:, ::-1].T)
    oncoming = angle_between(yaw[point_idx], seg_yaw[seg_idx]) > np.radians(150)
    point_idx, dist, closest = point_idx[oncoming], dist[oncoming], closest[oncoming]
    order = np.lexsort((dist, point_idx))
    first = order[np.r_[True, point_idx[order][1:] != point_idx[order][:-1]]]
    offset = closest[first] - points[point_idx[first]]
    heading = np.stack([np.cos(yaw[point_idx[first]]), np.sin(yaw[point_idx[first]])], axis=1)
    cross = heading[:, 0] * offset[:, 1] - heading[:, 1] * offset[:, 0]
    return float(np.mean(cross < 0))


def test_same_config_and_seed_give_byte_identical_trails(right_town, tmp_path):
    again = build(tmp_path)
    assert (again / "trails.parquet").read_bytes() == (right_town / "trails.parquet").read_bytes()
    assert (again / "lanes.geojson").read_bytes() == (right_town / "lanes.geojson").read_bytes()
    other_seed = build(tmp_path / "other", seed=1)
    assert (other_seed / "trails.parquet").read_bytes() != (right_town / "trails.parquet").read_bytes()


def test_clock_jitter_moves_only_the_time_labels(right_town, tmp_path):
    import json

    jittered_folder = build(tmp_path, clock_jitter_s=0.0005)
    exact, jittered = read_dataset(right_town).trails, read_dataset(jittered_folder).trails
    assert len(exact) == len(jittered)
    moved = jittered["t"] - exact["t"]
    assert moved.abs().max() <= 0.0005 + 1e-9 and moved.abs().max() > 0.0004
    # one stamp per instant: egos and the objects they saw at one time move together
    assert (moved.groupby(exact["t"].round(6)).nunique() == 1).all()
    # the simulation stores yaw and speed, so nothing derived from the moved times changes either
    pd.testing.assert_frame_equal(jittered.drop(columns="t"), exact.drop(columns="t"))
    meta = json.loads((jittered_folder / "meta.json").read_text())
    assert meta["clock_jitter_s"] == 0.0005  # the format keeps a source's extra keys at the top level
    assert "clock_jitter_s" not in json.loads((right_town / "meta.json").read_text())


def test_clock_jitter_beyond_half_the_step_is_refused():
    with pytest.raises(ValueError, match=r"clock_jitter_s 0.3 s must be below half the smallest simulation step"):
        SimTownSource(towns=[{"name": "tiny", **TINY_TOWN}], sensor=SensorModel(name="ground_truth"),
                      clock_jitter_s=0.3)


def test_dataset_has_egos_objects_and_sizes(right_town):
    ds = read_dataset(right_town, require_lanes=True)
    assert not ds.meta.lefthand and ds.meta.frame == "local"
    assert set(ds.trails["kind"]) == {"ego", "object"}
    assert ds.trails["trail_id"].nunique() > 10
    assert ds.trails["width"].between(0.6, 2.7).all()
    assert {"car"} <= set(ds.trails["category"])


def test_vehicles_drive_on_lanes_in_their_direction(right_town):
    assert share_on_matching_lanes(right_town) >= 0.9


def test_successor_endpoints_coincide(right_town):
    lanes = read_dataset(right_town, require_lanes=True).lanes
    assert any(lane.kind == "connector" for lane in lanes)
    assert sum(len(lane.successors) for lane in lanes) > len(lanes) / 2
    assert check_successor_gaps(lanes, tol_m=0.05) == []


def test_left_hand_town_drives_on_the_left(right_town, left_town):
    assert read_dataset(left_town).meta.lefthand
    assert share_on_matching_lanes(left_town) >= 0.9
    assert share_with_oncoming_traffic_on_the_right(left_town) > 0.9
    assert share_with_oncoming_traffic_on_the_right(right_town) < 0.1


def test_wide_road_types_add_four_and_five_lane_roads(tmp_path):
    import sumolib

    from trailtr_pl.sim.networks import RandomNetwork

    def lanes_per_edge(road_types: str) -> set[int]:
        net_file = build_network(RandomNetwork(iterations=30, road_types=road_types),
                                 out_file=tmp_path / f"{road_types}.net.xml", lefthand=False, seed=1, what="test")
        return {edge.getLaneNumber() for edge in sumolib.net.readNet(str(net_file)).getEdges()}

    assert max(lanes_per_edge("town")) == 3
    assert {4, 5} <= lanes_per_edge("wide") and min(lanes_per_edge("wide")) == 1


def test_only_passenger_lanes_are_kept(tmp_path):
    import sumolib

    net_file = build_network(GridNetwork(number=3), out_file=tmp_path / "g.net.xml", lefthand=False, seed=0,
                             what="test")
    # Forbid cars on one lane of one edge: it must disappear from the map, connections and all.
    lane_id = "A0B0_0"
    text = re.sub(rf'(<lane id="{lane_id}" index="0")[^>]*?(speed=)', r'\1 allow="bicycle" \2', net_file.read_text())
    assert 'allow="bicycle"' in text
    net_file.write_text(text)
    lanes = read_net_lanes(net_file)
    ids = {lane.id for lane in lanes}
    net = sumolib.net.readNet(str(net_file), withInternal=True)
    expected = {lane.getID() for edge in net.getEdges(withInternal=True) for lane in edge.getLanes()
                if lane.allows("passenger")}
    assert lane_id not in ids and ids == expected
    assert all(set(lane.successors) <= ids for lane in lanes)


@pytest.mark.parametrize("content", ["this is not a network",
                                     "<net version='1.20'><edge id='e' from='a' to='b'><lane id='e_0' index='0' speed='fast' "
                                     "length='1' shape='0,0 1,1'/></edge></net>"])
def test_garbage_network_error_includes_sumos_message(tmp_path, content):
    net_file = tmp_path / "garbage.net.xml"
    net_file.write_text(content)
    (tmp_path / "trips.xml").write_text("<routes/>")
    (tmp_path / "vtypes.add.xml").write_text("<additional/>")
    with pytest.raises(SumoError) as err:
        run_simulation(net_file=net_file, vtypes_file=tmp_path / "vtypes.add.xml", trips_file=tmp_path / "trips.xml",
                       out_file=tmp_path / "fcd.parquet", end_s=10.0, settings=SimulationSettings(), seed=0,
                       what="garbage test")
    message = str(err.value)
    # SUMO's own words ("Error: invalid document structure ...", "Error: Attribute 'speed' ...").
    assert "garbage test" in message and "Error: " in message and "Quitting (on error)" in message


def test_osm_town_keeps_passenger_roads_and_dead_end_turnarounds_only(tmp_path):
    import sumolib

    source = SimTownSource(towns=[{"name": "ingolstadt", "network": {"kind": "osm", "name": "ingolstadt"},
                                   "demand": {"period_s": 2.0, "min_trip_m": 100.0}}],
                           sensor=SensorModel(name="ground_truth"), num_egos=4, duration_s=120.0, warmup_s=30.0,
                           log=lambda line: None)
    with_net = tmp_path / "net"
    with_net.mkdir()
    net_file = build_network(source.towns[0].network, out_file=with_net / "in.net.xml", lefthand=False, seed=0,
                             what="test")
    net = sumolib.net.readNet(str(net_file))
    assert all(edge.allows("passenger") for edge in net.getEdges())
    for edge in net.getEdges():
        for target, connections in edge.getOutgoing().items():
            if any(c.getDirection() in ("t", "T") for c in connections):
                exits = [e for e in edge.getToNode().getOutgoing() if e is not target and e.allows("passenger")]
                assert not exits, f"turnaround {edge.getID()} -> {target.getID()} at a junction with other exits"
    source.build(tmp_path / "out")
    folder = tmp_path / "out" / "ingolstadt"
    assert check_successor_gaps(read_dataset(folder, require_lanes=True).lanes, tol_m=0.05) == []
    assert share_on_matching_lanes(folder) >= 0.9


def test_osm_speed_factor_scales_every_speed_limit(tmp_path):
    import sumolib

    from trailtr_pl.sim.networks import OsmNetwork

    speeds = {}
    for factor in (1.0, 0.6):
        net_file = build_network(OsmNetwork(name="ingolstadt", speed_factor=factor), lefthand=False, seed=0,
                                 out_file=tmp_path / f"in_{factor:g}.net.xml", what="test")
        net = sumolib.net.readNet(str(net_file))
        speeds[factor] = {edge.getID(): edge.getSpeed() for edge in net.getEdges()}
    assert speeds[1.0].keys() == speeds[0.6].keys() and len(speeds[1.0]) > 10
    assert max(speeds[1.0].values()) > 10.0  # the area's arterials, not a network of walking speeds
    for edge, limit in speeds[1.0].items():
        assert speeds[0.6][edge] == pytest.approx(0.6 * limit, abs=0.01), edge


@pytest.mark.slow
def test_bremen_highway_town_builds_with_trails_on_its_lanes(tmp_path):
    # The motorway network (slip roads, no side streets): trips must still find their way through it.
    source = SimTownSource(towns=[{"name": "bremen_highway", "network": {"kind": "osm", "name": "bremen_highway"},
                                   "demand": {"period_s": 2.0, "min_trip_m": 300.0}}],
                           sensor=SensorModel(name="ground_truth"), num_egos=4, duration_s=120.0, warmup_s=60.0,
                           log=lambda line: None)
    source.build(tmp_path)
    folder = tmp_path / "bremen_highway"
    ds = read_dataset(folder, require_lanes=True)
    assert check_successor_gaps(ds.lanes, tol_m=0.05) == []
    assert ds.trails["trail_id"].nunique() > 10
    assert share_on_matching_lanes(folder) >= 0.9


def test_towns_built_two_at_a_time_equal_towns_built_one_by_one(tmp_path):
    towns = [{"name": name, "sim_seed": seed, **TINY_TOWN} for name, seed in (("a", 1), ("b", 2), ("c", 3))]
    folders = {}
    for workers in (1, 2):
        source = SimTownSource(towns=towns, sensor=SensorModel(name="ground_truth"), num_egos=3, duration_s=90.0,
                               warmup_s=20.0, log=lambda line: None, workers=workers)
        source.build(tmp_path / str(workers))
        folders[workers] = tmp_path / str(workers)
    for name in ("a", "b", "c"):
        for file in ("trails.parquet", "lanes.geojson", "meta.json"):
            assert (folders[1] / name / file).read_bytes() == (folders[2] / name / file).read_bytes(), (name, file)
    with pytest.raises(ValueError, match="workers"):
        SimTownSource(towns=towns, sensor=SensorModel(name="ground_truth"), workers=0)


def test_a_failing_town_stops_the_towns_not_yet_started(tmp_path):
    towns = [{"name": name, "sim_seed": seed, **TINY_TOWN} for name, seed in (("a", 1), ("b", 2), ("c", 3))]
    source = SimTownSource(towns=towns, sensor=SensorModel(name="ground_truth"), log=lambda line: None, workers=1)
    started = []

    def build_town(town, folder):
        started.append(town.name)
        raise RuntimeError(f"town {town.name} broke")

    source.build_town = build_town
    with pytest.raises(RuntimeError, match="town a broke"):
        source.build(tmp_path)
    assert started == ["a"]
