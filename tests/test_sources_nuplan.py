"""nuPlan converter on a tiny fixture (tests/fixtures_nuplan.py) in the devkit's schemas."""

from __future__ import annotations

import numpy as np
import pytest

from fixtures_nuplan import CAR_YAW, LOG, X0, Y0, write_nuplan
from trailtr_pl.format import find_datasets, read_dataset
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError
from trailtr_pl.sources.nuplan import NuPlanSource


@pytest.fixture()
def dataset(tmp_path):
    root = write_nuplan(tmp_path / "nuplan")
    NuPlanSource(root=str(root), lane_margin_m=100.0).build(tmp_path / "out")
    (path,) = find_datasets(tmp_path / "out")
    return read_dataset(path, require_lanes=True)


def test_vehicle_boxes_and_ego(dataset):
    assert dataset.path.name == "us-ma-boston" and dataset.meta.lefthand is False
    trails = dataset.trails
    assert set(trails["kind"]) == {"ego", "object"} and trails["trail_id"].nunique() == 2
    car = trails[trails["kind"] == "object"]
    np.testing.assert_allclose(car["yaw"], CAR_YAW)
    np.testing.assert_allclose(car["speed"], 8.0)
    np.testing.assert_allclose(car["t"], np.arange(5) * 0.05, atol=1e-9)
    ego = trails[trails["kind"] == "ego"]
    # Rear axle at X0 at t = 0; the box centre is 1.46 m ahead.
    assert ego["x"].iloc[0] + dataset.meta.origin[0] == pytest.approx(X0 + 1.46)
    assert ego["trail_id"].iloc[0] == f"{LOG}:ego"


def test_connector_links_exit_and_entry_lanes(dataset):
    lanes = {lane.id: lane for lane in dataset.lanes}
    assert lanes["lane_10"].successors == ("connector_1",)
    assert lanes["connector_1"].successors == ("lane_11",) and lanes["connector_1"].kind == "connector"
    np.testing.assert_allclose(lanes["connector_1"].points[0], lanes["lane_10"].points[-1])
    np.testing.assert_allclose(lanes["connector_1"].points[-1], lanes["lane_11"].points[0])
    np.testing.assert_allclose(lanes["lane_10"].points[0] + dataset.meta.origin, [X0, Y0])


def test_missing_table_corrupt_db_and_unknown_map(tmp_path):
    root = write_nuplan(tmp_path / "a", drop="track")
    with pytest.raises(RawDataError, match=rf"{LOG}\.db.*'track' is missing"):
        NuPlanSource(root=str(root)).build(tmp_path / "out")
    root = write_nuplan(tmp_path / "b", location="atlantis", map_version="atlantis-1")
    with pytest.raises(RawDataError, match=rf"{LOG}\.db \(record log {LOG}\).*atlantis"):
        NuPlanSource(root=str(root)).build(tmp_path / "out")
    root = write_nuplan(tmp_path / "c")
    (root / "nuplan-v1.1" / "splits" / "mini" / f"{LOG}.db").write_bytes(b"garbage" * 200)
    with pytest.raises(RawDataError, match="not a readable SQLite database"):
        NuPlanSource(root=str(root)).build(tmp_path / "out")


def test_a_broken_log_among_good_ones_is_skipped_and_listed(tmp_path, capsys):
    """A good log, one lacking the track table, one corrupt, one of an unknown map: the good log converts,
    each broken one is listed by its own .db path with its reason (stderr, prepare.json); strict: an error."""
    import json

    from fixtures_nuplan import write_db
    from trailtr_pl.prepare import prepare_dataset

    root = write_nuplan(tmp_path / "nuplan")
    logs = tmp_path / "nuplan" / "nuplan-v1.1" / "splits" / "trainval"
    no_track = write_db(logs / "2021.01.01.00.00.00_veh-1_00001_00002.db", log="2021.01.01.00.00.00_veh-1_00001_00002",
                        drop="track")
    corrupt = logs / "2021.01.02.00.00.00_veh-1_00001_00002.db"
    corrupt.write_bytes(b"garbage" * 200)
    atlantis = write_db(logs / "2021.01.03.00.00.00_veh-1_00001_00002.db", log="2021.01.03.00.00.00_veh-1_00001_00002",
                        location="atlantis", map_version="atlantis-1")
    spec = {"_target_": "trailtr_pl.sources.nuplan.NuPlanSource", "root": str(root), "lane_margin_m": 100.0}
    log: list[str] = []
    found = prepare_dataset(name="np", splits={"train": spec}, cache_dir=tmp_path / "cache", log=log.append)
    (folder,) = found["train"]
    assert set(read_dataset(folder).trails["recording"]) == {LOG}
    assert read_dataset(folder).meta.description.startswith("nuPlan us-ma-boston: 1 logs")
    skipped = json.loads((folder.parent / "prepare.json").read_text())["skipped"]
    reasons = {s["recording"]: s["reason"] for s in skipped}
    assert set(reasons) == {str(no_track), str(corrupt), str(atlantis)}
    assert "'track' is missing" in reasons[str(no_track)] and reasons[str(no_track)].startswith(str(no_track))
    assert "not a readable SQLite database" in reasons[str(corrupt)]
    assert "atlantis" in reasons[str(atlantis)]
    assert all(any(f"skipped {path}" in line for line in log) for path in reasons)
    assert "[nuplan] 1 recordings converted, 3 skipped" in capsys.readouterr().err
    with pytest.raises(RawDataError, match=r"2021\.01\.01\.00\.00\.00_veh-1_00001_00002\.db.*'track'.*strict=true"):
        NuPlanSource(root=str(root), strict=True).build(tmp_path / "strict")


def test_missing_map_skips_the_logs_of_its_location(tmp_path):
    from fixtures_nuplan import write_db

    root = write_nuplan(tmp_path / "nuplan")
    other = write_db(root / "nuplan-v1.1" / "splits" / "mini" / "2021.01.01.00.00.00_veh-1_00001_00002.db",
                     log="2021.01.01.00.00.00_veh-1_00001_00002", location="las_vegas",
                     map_version="us-nv-las-vegas-strip")
    [skip] = NuPlanSource(root=str(root), lane_margin_m=100.0).build(tmp_path / "out")
    assert skip["recording"] == str(other) and "us-nv-las-vegas-strip" in skip["reason"]
    assert [p.name for p in find_datasets(tmp_path / "out")] == ["us-ma-boston"]
    with pytest.raises(RawDataError, match=r"us-nv-las-vegas-strip.*strict=true"):
        NuPlanSource(root=str(root), strict=True).build(tmp_path / "strict")


def test_missing_root_log_and_map(tmp_path):
    with pytest.raises(RawDataNotFoundError, match="map.gpkg"):
        NuPlanSource(root=str(tmp_path / "absent")).build(tmp_path / "out")
    root = write_nuplan(tmp_path / "r")
    with pytest.raises(RawDataNotFoundError, match="other_log"):
        NuPlanSource(root=str(root), logs=["other_log"]).log_files()
    (root / "maps" / "us-ma-boston" / "9.12.1817" / "map.gpkg").unlink()
    with pytest.raises(RawDataError, match="us-ma-boston"):
        NuPlanSource(root=str(root)).build(tmp_path / "out")


def test_logs_stream_into_one_sorted_location_dataset(tmp_path):
    from fixtures_nuplan import write_db

    root = write_nuplan(tmp_path / "nuplan")
    logs = [LOG, "2021.05.12.22.00.38_veh-35_01520_01600", "2021.05.11.10.00.00_veh-30_00005_00100"]
    for name in logs[1:]:
        write_db(root / "nuplan-v1.1" / "splits" / "trainval" / f"{name}.db", log=name)
    NuPlanSource(root=str(root), lane_margin_m=100.0, workers=2).build(tmp_path / "out")
    (path,) = find_datasets(tmp_path / "out")
    data = read_dataset(path, require_lanes=True)
    assert sorted(data.trails["recording"].unique()) == sorted(logs)
    assert data.trails["trail_id"].nunique() == 6  # ego + one car per log (pedestrians dropped)
    assert data.meta.description.startswith("nuPlan us-ma-boston: 3 logs")
    assert not any(p.name.startswith(".nuplan-") for p in (tmp_path / "out").iterdir())  # scratch removed
    assert {lane.id for lane in data.lanes} >= {"lane_10", "connector_1"}


def test_shipped_log_lists_are_the_devkit_splits():
    import re

    from trailtr_pl.sources.nuplan import shipped_logs

    val, test = shipped_logs("val"), shipped_logs("test")
    assert (len(val), len(test)) == (1381, 1349)
    pattern = re.compile(r"^\d{4}(\.\d{2}){5}_veh-\d+_\d{5}_\d{5}$")
    assert all(pattern.match(name) for name in val + test)
    assert len(set(val)) == len(val) and not set(val) & set(test)
    assert LOG not in val and LOG not in test  # the fixture's log is a devkit train log


def test_train_is_every_log_outside_val_and_test(tmp_path):
    from fixtures_nuplan import write_db
    from trailtr_pl.sources.nuplan import shipped_logs

    root = write_nuplan(tmp_path / "nuplan")
    val_log = shipped_logs("val")[0]
    write_db(root / "nuplan-v1.1" / "splits" / "val" / f"{val_log}.db", log=val_log)
    assert [p.stem for p in NuPlanSource(root=str(root), logs="train").log_files()] == [LOG]
    with pytest.raises(RawDataNotFoundError, match=shipped_logs("val")[1]):
        NuPlanSource(root=str(root), logs="val").log_files()
    assert [p.stem for p in NuPlanSource(root=str(root), logs="val", missing_logs="skip").log_files()] == [val_log]
