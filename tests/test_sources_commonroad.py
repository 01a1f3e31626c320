"""CommonRoad converter on the real scenario files in ../shared/data/real/commonroad."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fixtures_lane_checks import REAL_DATA, lanes_km
from helpers import assert_successor_endpoints_coincide, assert_trails_follow_lanes
from trailtr_pl.format import find_datasets, read_dataset
from trailtr_pl.sources.commonroad import CommonRoadSource, convert_commonroad_scenario
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError

CR_ROOT = REAL_DATA / "commonroad"
needs_real = pytest.mark.skipif(not CR_ROOT.is_dir(), reason=f"real CommonRoad samples absent at {CR_ROOT}")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("commonroad")
    CommonRoadSource(root=str(CR_ROOT), workers=2).build(out)
    return [read_dataset(path, require_lanes=True) for path in find_datasets(out)]


@needs_real
def test_all_scenarios_convert_without_ego(built):
    assert len(built) == 8
    for dataset in built:
        assert dataset.meta.extra["has_ego"] is False
        assert set(dataset.trails["kind"]) == {"object"}
        assert dataset.trails.groupby("trail_id")["t"].apply(lambda t: np.all(np.diff(t) > 0)).all()
        print(f"{dataset.meta.name} ({dataset.meta.extra['commonroad_version']}): "
              f"{dataset.trails['trail_id'].nunique()} trails, {len(dataset.trails)} points, "
              f"{lanes_km(dataset.lanes):.2f} km of lanes")


@needs_real
def test_moving_vehicles_follow_lanes_in_their_direction(built):
    assert_trails_follow_lanes(built, min_share=0.70)


@needs_real
def test_successor_endpoints_coincide(built):
    assert_successor_endpoints_coincide(built, min_share=0.9, links_required=False)


@needs_real
def test_widths_are_plausible(built):
    for dataset in built:
        widths = dataset.trails["width"].to_numpy()
        assert ((widths >= 0.5) & (widths <= 3.5)).all(), dataset.meta.name
        lane_widths = np.array([lane.width for lane in dataset.lanes])
        assert 2.0 <= np.median(lane_widths) <= 5.0, dataset.meta.name


@needs_real
def test_intersection_lanelets_become_connectors(built):
    kinds = {d.meta.name: {lane.kind for lane in d.lanes} for d in built}
    assert kinds["USA_Peach-3_1_T-1"] == {"lane", "connector"}
    assert kinds["USA_US101-15_1_T-1"] == {"lane"}


SCENARIO = """<?xml version="1.0"?>
<commonRoad timeStepSize="0.5" commonRoadVersion="2020a" benchmarkID="DEU_Test-1_1_T-1">
  <lanelet id="1">
    <leftBound><point><x>0</x><y>2</y></point><point><x>10</x><y>2</y></point></leftBound>
    <rightBound><point><x>0</x><y>-2</y></point><point><x>5</x><y>-2</y></point><point><x>10</x><y>-2</y></point></rightBound>
    <successor ref="2"/>
  </lanelet>
  <lanelet id="2">
    <leftBound><point><x>10</x><y>2</y></point><point><x>20</x><y>2</y></point></leftBound>
    <rightBound><point><x>10</x><y>-2</y></point><point><x>20</x><y>-2</y></point></rightBound>
  </lanelet>
  <dynamicObstacle id="7">
    <type>car</type>
    <shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>
    <initialState>
      <position><point><x>1</x><y>0</y></point></position>
      <orientation><intervalStart>6.0</intervalStart><intervalEnd>6.4</intervalEnd></orientation>
      <time><exact>2</exact></time><velocity><exact>-1.0</exact></velocity>
    </initialState>
    <trajectory><state>
      <position><point><x>2</x><y>0</y></point></position>
      <orientation><exact>0.0</exact></orientation><time><exact>3</exact></time><velocity><exact>2.0</exact></velocity>
    </state></trajectory>
  </dynamicObstacle>
  <dynamicObstacle id="8"><type>pedestrian</type></dynamicObstacle>
</commonRoad>
"""


def test_synthetic_scenario_geometry_and_states(tmp_path):
    path = tmp_path / "DEU_Test-1_1_T-1.xml"
    path.write_text(SCENARIO)
    meta, trails, lanes = convert_commonroad_scenario(path)
    first = lanes[0]
    np.testing.assert_allclose(first.points[:, 1], 0.0, atol=1e-12)
    assert first.points[0, 0] == 0.0 and first.points[-1, 0] == 10.0
    assert first.width == pytest.approx(4.0) and first.successors == ("2",)
    assert trails["trail_id"].tolist() == ["DEU_Test-1_1_T-1:7"] * 2
    np.testing.assert_allclose(trails["t"], [1.0, 1.5])
    # Interval orientation -> midpoint 6.2 rad, wrapped into (-pi, pi]; speed is the magnitude.
    assert trails["yaw"].iloc[0] == pytest.approx(6.2 - 2 * np.pi)
    np.testing.assert_allclose(trails["speed"], [1.0, 2.0])
    assert meta.extra["dt"] == 0.5 and meta.lefthand is False


def test_state_without_position_names_obstacle(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text(SCENARIO.replace("<position><point><x>2</x><y>0</y></point></position>", ""))
    with pytest.raises(RawDataError, match=r"bad\.xml.*dynamicObstacle 7 state 1"):
        convert_commonroad_scenario(path)


def test_corrupt_xml_names_file(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text(SCENARIO[:300])
    with pytest.raises(RawDataError, match="broken.xml"):
        convert_commonroad_scenario(path)


def test_missing_root_and_unknown_scenario(tmp_path):
    with pytest.raises(RawDataNotFoundError, match="paths.data_root"):
        CommonRoadSource(root=str(tmp_path / "absent")).scenario_files()
    (tmp_path / "A.xml").write_text(SCENARIO)
    with pytest.raises(RawDataNotFoundError, match="'B'"):
        CommonRoadSource(root=str(tmp_path), scenarios=["B"]).scenario_files()


def test_same_stem_in_two_folders_both_convert(tmp_path):
    """``a/X.xml`` and ``b/X.xml``: two datasets with distinct names and recordings (one was lost before)."""
    raw = tmp_path / "raw"
    for folder, x in (("a", "0"), ("b", "100")):
        (raw / folder).mkdir(parents=True)
        (raw / folder / "DEU_Test-1_1_T-1.xml").write_text(SCENARIO.replace("<x>0</x>", f"<x>{x}</x>", 1))
    (raw / "DEU_Other-1_1_T-1.xml").write_text(SCENARIO)
    out = tmp_path / "out"
    CommonRoadSource(root=str(raw)).build(out)
    folders = find_datasets(out)
    assert [f.name for f in folders] == ["DEU_Other-1_1_T-1", "a__DEU_Test-1_1_T-1", "b__DEU_Test-1_1_T-1"]
    datasets = [read_dataset(f) for f in folders]
    assert [d.meta.name for d in datasets] == ["DEU_Test-1_1_T-1", "a__DEU_Test-1_1_T-1", "b__DEU_Test-1_1_T-1"]
    assert datasets[1].trails["recording"].unique().tolist() == ["a__DEU_Test-1_1_T-1"]
    assert datasets[1].lanes[0].points[0, 0] != datasets[2].lanes[0].points[0, 0]
    assert len(CommonRoadSource(root=str(raw), scenarios=["DEU_Test-1_1_T-1"]).scenario_files()) == 2
    assert len(CommonRoadSource(root=str(raw), scenarios=["b/DEU_Test-1_1_T-1"]).scenario_files()) == 1


def test_one_broken_file_is_skipped_and_listed_not_fatal(tmp_path):
    """Eight good scenarios and a broken one: eight datasets, the broken file named by its own path."""
    from trailtr_pl.prepare import prepare_dataset

    raw = tmp_path / "raw"
    raw.mkdir()
    for k in range(3):
        (raw / f"DEU_Good-{k}_1_T-1.xml").write_text(SCENARIO)
    broken = raw / "DEU_Broken-1_1_T-1.xml"
    broken.write_text(SCENARIO[:300])
    spec = {"_target_": "trailtr_pl.sources.commonroad.CommonRoadSource", "root": str(raw), "scenarios": None}
    log: list[str] = []
    found = prepare_dataset(name="cr", splits={"train": spec}, cache_dir=tmp_path / "cache", log=log.append)
    assert len(found["train"]) == 3
    record = json.loads((found["train"][0].parent / "prepare.json").read_text())
    [skip] = record["skipped"]
    assert skip["recording"] == str(broken) and "cannot parse CommonRoad XML" in skip["reason"]
    assert any(f"skipped {broken}" in line for line in log)
    with pytest.raises(RawDataError, match=r"DEU_Broken.*strict=true"):
        CommonRoadSource(root=str(raw), strict=True).build(tmp_path / "strict")
