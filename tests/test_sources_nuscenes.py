"""nuScenes converter on a tiny fixture in the real table schemas (tests/fixtures_nuscenes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fixtures_nuscenes import CAR_YAW, VERSION, map_expansion, tables, write_nuscenes
from trailtr_pl.format import find_datasets, read_dataset
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError
from trailtr_pl.sources.nuscenes import NuScenesSource, scene_list
from trailtr_pl.sources.nuscenes_map import discretise_lane


@pytest.fixture()
def built(tmp_path):
    root = write_nuscenes(tmp_path / "nuscenes")
    NuScenesSource(root=str(root), version=VERSION, lane_margin_m=1000.0).build(tmp_path / "out")
    return {path.name: read_dataset(path, require_lanes=True) for path in find_datasets(tmp_path / "out")}


def test_one_dataset_per_location_with_traffic_side(built):
    assert sorted(built) == ["boston-seaport", "singapore-onenorth"]
    assert built["singapore-onenorth"].meta.lefthand is True
    assert built["boston-seaport"].meta.lefthand is False


def test_vehicle_boxes_and_ego_sweeps(built):
    trails = built["boston-seaport"].trails
    origin = built["boston-seaport"].meta.origin
    car = trails[trails["trail_id"] == "scene-0001:inst_car"]
    assert len(car) == 4 and not trails["trail_id"].str.contains("inst_ped").any()
    np.testing.assert_allclose(car["yaw"], CAR_YAW)
    np.testing.assert_allclose(car["t"], [0.0, 0.5, 1.0, 1.5])
    assert car["width"].iloc[0] == pytest.approx(1.9) and car["length"].iloc[0] == pytest.approx(4.6)
    ego = trails[trails["kind"] == "ego"]
    assert len(ego) == 8  # every LIDAR_TOP sweep, not the camera records
    # Rear axle at x = 100 at t = 0, box centre 1.3 m ahead.
    assert ego["x"].iloc[0] + origin[0] == pytest.approx(101.3)


def test_keyframes_only_keeps_two_hertz(tmp_path):
    root = write_nuscenes(tmp_path / "nuscenes")
    NuScenesSource(root=str(root), version=VERSION, keyframes_only=True, scenes=["scene-0001"]).build(tmp_path / "o")
    trails = read_dataset(tmp_path / "o" / "boston-seaport").trails
    assert (trails["kind"] == "ego").sum() == 4
    assert find_datasets(tmp_path / "o") == [tmp_path / "o" / "boston-seaport"]


def test_straight_arcline_lane_has_length_and_heading():
    points = discretise_lane(map_expansion()["arcline_path_3"]["A"])
    np.testing.assert_allclose(points[0], [100, 100])
    np.testing.assert_allclose(points[-1], [120, 100], atol=1e-9)
    np.testing.assert_allclose(points[:, 1], 100.0)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert steps.max() <= 0.5 + 1e-9 and steps.sum() == pytest.approx(20.0)


def test_turn_and_s_curve_shapes():
    paths = map_expansion()["arcline_path_3"]
    turn = discretise_lane(paths["C"])
    np.testing.assert_allclose(turn[-1], [130, 110], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(turn - [120, 110], axis=1), 10.0)  # on the turning circle
    s_curve = discretise_lane(paths["D"])
    # Right arc of 3 m (turning 3/8 rad), 4 m straight, left arc back to heading 0, radius 8 m.
    turned = 3 / 8
    expected_end = [100 + 16 * math.sin(turned) + 4 * math.cos(turned),
                    90 - 16 * (1 - math.cos(turned)) - 4 * math.sin(turned)]
    np.testing.assert_allclose(s_curve[-1], expected_end, atol=1e-9)
    steps = np.linalg.norm(np.diff(s_curve, axis=0), axis=1)
    assert steps.max() <= 0.5 + 1e-9 and steps.sum() == pytest.approx(10.0, abs=1e-3)


def test_connector_joins_its_lanes(built):
    lanes = {lane.id: lane for lane in built["boston-seaport"].lanes}
    assert lanes["A"].successors == ("C",) and lanes["C"].successors == ("B",) and lanes["C"].kind == "connector"
    np.testing.assert_allclose(lanes["C"].points[0], lanes["A"].points[-1], atol=1e-9)
    np.testing.assert_allclose(lanes["C"].points[-1], lanes["B"].points[0], atol=1e-9)


def test_geographic_split_lists_are_shipped():
    assert len(scene_list("geo_train")) == 657 and len(scene_list("geo_val")) == 124
    assert len(scene_list("geo_test")) == 137


def test_official_split_lists_are_shipped_and_disjoint():
    lists = {name: scene_list(name) for name in ("train", "val", "test", "mini_train", "mini_val")}
    assert {name: len(names) for name, names in lists.items()} == {
        "train": 700, "val": 150, "test": 150, "mini_train": 8, "mini_val": 2}
    assert all(len(set(names)) == len(names) and not any(n.startswith("#") for n in names) for names in lists.values())
    train, val, test = set(lists["train"]), set(lists["val"]), set(lists["test"])
    assert not train & val and not train & test and not val & test
    assert len(train | val | test) == 1000
    # The devkit's mini split is not nested in train/val: two mini_train scenes are official val scenes.
    assert set(lists["mini_train"]) - train == {"scene-0553", "scene-0796"} <= val
    assert set(lists["mini_val"]) <= val


def test_scene_list_files_take_comments(tmp_path):
    listing = tmp_path / "mine.txt"
    listing.write_text("# my split\nscene-0001  # boston\n\n  scene-0002\n")
    assert scene_list(str(listing)) == ["scene-0001", "scene-0002"]
    assert scene_list(["scene-0003"]) == ["scene-0003"] and scene_list(None) is None


def test_nuscenes_config_uses_the_shipped_official_split(compose_cfg):
    from hydra.utils import instantiate

    cfg = compose_cfg(["dataset=nuscenes"])
    sources = {split: instantiate(cfg.dataset.splits[split]) for split in ("train", "val")}
    assert [s.scenes for s in sources.values()] == ["train", "val"]
    assert scene_list(sources["train"].scenes) == scene_list("train") and len(scene_list(sources["val"].scenes)) == 150


def test_official_split_on_a_partial_version_names_the_missing_scenes(tmp_path):
    root = write_nuscenes(tmp_path / "n")  # scene-0001 and scene-0002: both in the official train split
    assert {"scene-0001", "scene-0002"} <= set(scene_list("train"))
    with pytest.raises(RawDataError, match="698 requested scene"):
        NuScenesSource(root=str(root), version=VERSION, scenes="train").build(tmp_path / "out")


def test_annotation_with_missing_instance_is_named(tmp_path):
    boxes = tables()["sample_annotation"]
    boxes[2]["instance_token"] = "ghost"
    root = write_nuscenes(tmp_path / "n", table_edits={"sample_annotation": boxes})
    with pytest.raises(RawDataError, match=rf"sample_annotation.json \(record token {boxes[2]['token']}\).*ghost"):
        NuScenesSource(root=str(root), version=VERSION, strict=True).build(tmp_path / "out")


def test_unknown_location_is_named(tmp_path):
    logs = tables()["log"]
    logs[1]["location"] = "atlantis"
    root = write_nuscenes(tmp_path / "n", table_edits={"log": logs})
    with pytest.raises(RawDataError, match=r"log.json \(record scene scene-0002\).*atlantis"):
        NuScenesSource(root=str(root), version=VERSION, strict=True).build(tmp_path / "out")


def _recordings(out):
    return {r for folder in find_datasets(out) for r in read_dataset(folder).trails["recording"]}


def test_a_broken_scene_among_good_ones_is_skipped_and_listed(tmp_path, capsys):
    """Two scenes in one chunk (one location), one with a box of an instance no table has: the good one
    converts, the broken one is listed with the file at fault (stderr, prepare.json); strict: an error."""
    import json

    from trailtr_pl.prepare import prepare_dataset

    logs, boxes = tables()["log"], tables()["sample_annotation"]
    logs[1]["location"] = "boston-seaport"
    boxes[2]["instance_token"] = "ghost"  # a box of scene-0001
    root = write_nuscenes(tmp_path / "n", table_edits={"log": logs, "sample_annotation": boxes})
    spec = {"_target_": "trailtr_pl.sources.nuscenes.NuScenesSource", "root": str(root), "version": VERSION,
            "lane_margin_m": 1000.0}
    log: list[str] = []
    found = prepare_dataset(name="ns", splits={"train": spec}, cache_dir=tmp_path / "cache", log=log.append)
    (folder,) = found["train"]
    assert folder.name == "boston-seaport" and _recordings(folder) == {"scene-0002"}
    [skip] = json.loads((folder.parent / "prepare.json").read_text())["skipped"]
    assert skip["recording"] == f"scene-0001 ({root / VERSION})"
    assert f"{root / VERSION / 'sample_annotation.json'} (record token {boxes[2]['token']})" in skip["reason"]
    assert "ghost" in skip["reason"]
    assert any("skipped scene-0001" in line for line in log)
    assert "[nuscenes] 1 recordings converted, 1 skipped" in capsys.readouterr().err
    # The same in two forked workers (one-scene chunks): the broken chunk is found in a worker, retried here.
    parallel = NuScenesSource(root=str(root), version=VERSION, workers=2, scenes_per_chunk=1).build(tmp_path / "par")
    assert parallel == [skip] and _recordings(tmp_path / "par") == {"scene-0002"}
    with pytest.raises(RawDataError, match=r"sample_annotation\.json.*ghost.*strict=true"):
        NuScenesSource(root=str(root), version=VERSION, strict=True).build(tmp_path / "strict")


def test_unknown_location_or_missing_map_skips_only_its_scenes(tmp_path):
    logs = tables()["log"]
    logs[1]["location"] = "atlantis"
    root = write_nuscenes(tmp_path / "a", table_edits={"log": logs})
    [skip] = NuScenesSource(root=str(root), version=VERSION).build(tmp_path / "out_a")
    assert skip["recording"].startswith("scene-0002 ") and "log.json (record scene scene-0002)" in skip["reason"]
    assert _recordings(tmp_path / "out_a") == {"scene-0001"}
    root = write_nuscenes(tmp_path / "b")
    (root / "maps" / "expansion" / "singapore-onenorth.json").unlink()
    [skip] = NuScenesSource(root=str(root), version=VERSION).build(tmp_path / "out_b")
    assert skip["recording"].startswith("scene-0002 ")
    assert str(root / "maps" / "expansion" / "singapore-onenorth.json") in skip["reason"]
    assert [p.name for p in find_datasets(tmp_path / "out_b")] == ["boston-seaport"]
    assert not any(p.name.startswith(".nuscenes-") for p in (tmp_path / "out_b").iterdir())  # scratch removed
    with pytest.raises(RawDataError, match=r"singapore-onenorth\.json.*strict=true"):
        NuScenesSource(root=str(root), version=VERSION, strict=True).build(tmp_path / "strict")


def test_missing_or_corrupt_tables_and_maps(tmp_path):
    root = write_nuscenes(tmp_path / "n")
    (root / VERSION / "ego_pose.json").unlink()
    with pytest.raises(RawDataError, match="ego_pose.json.*missing"):
        NuScenesSource(root=str(root), version=VERSION).build(tmp_path / "out")
    (root / VERSION / "ego_pose.json").write_text("[{")
    with pytest.raises(RawDataError, match="ego_pose.json.*not valid JSON"):
        NuScenesSource(root=str(root), version=VERSION).build(tmp_path / "out")
    root = write_nuscenes(tmp_path / "m")
    (root / "maps" / "expansion" / "boston-seaport.json").unlink()
    with pytest.raises(RawDataError, match="boston-seaport.json.*missing"):
        NuScenesSource(root=str(root), version=VERSION, strict=True).build(tmp_path / "out")


def test_missing_root_and_unknown_scene(tmp_path):
    with pytest.raises(RawDataNotFoundError, match="TRAILTR_DATA_ROOT"):
        NuScenesSource(root=str(tmp_path / "absent")).build(tmp_path / "out")
    root = write_nuscenes(tmp_path / "n")
    with pytest.raises(RawDataError, match="scene-9999"):
        NuScenesSource(root=str(root), version=VERSION, scenes=["scene-9999"]).build(tmp_path / "out")


def test_geo_presets_skip_scenes_missing_from_the_release(tmp_path):
    """The geo split holds official test scenes that v1.0-trainval lacks: its presets skip them."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from trailtr_pl.config import CONF_DIR

    for preset in ("nuscenes_geo", "nuscenes_nuplan"):
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            cfg = compose("train", overrides=[f"dataset={preset}", f"paths.data_root={tmp_path}"])
        splits = OmegaConf.to_container(cfg.dataset.splits, resolve=True)
        specs = [splits["train"]["sources"]["nuscenes"] if "sources" in splits["train"] else splits["train"],
                 splits["val"]]
        assert all(spec["missing_scenes"] == "skip" for spec in specs)


def test_missing_scenes_skip_converts_the_scenes_that_are_there(tmp_path):
    root = write_nuscenes(tmp_path / "n")
    NuScenesSource(root=str(root), version=VERSION, scenes="train", missing_scenes="skip").build(tmp_path / "out")
    recordings = {r for folder in find_datasets(tmp_path / "out") for r in read_dataset(folder).trails["recording"]}
    assert recordings == {"scene-0001", "scene-0002"}


def test_parallel_scene_chunks_give_the_serial_dataset(tmp_path):
    """Two forked workers over one-scene chunks write exactly what one process writes."""
    root = write_nuscenes(tmp_path / "ns")
    NuScenesSource(root=str(root), version=VERSION, lane_margin_m=1000.0).build(tmp_path / "serial")
    NuScenesSource(root=str(root), version=VERSION, lane_margin_m=1000.0, workers=2,
                   scenes_per_chunk=1).build(tmp_path / "parallel")
    serial, parallel = find_datasets(tmp_path / "serial"), find_datasets(tmp_path / "parallel")
    assert [p.name for p in serial] == [p.name for p in parallel] and serial
    for a, b in zip(serial, parallel, strict=True):
        assert (a / "trails.parquet").read_bytes() == (b / "trails.parquet").read_bytes()
        assert (a / "lanes.geojson").read_bytes() == (b / "lanes.geojson").read_bytes()
