"""Argoverse 2 converters on the real sample logs in ../shared/data/real/av2."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from fixtures_lane_checks import REAL_DATA, inside_drivable_area, lanes_km
from helpers import assert_successor_endpoints_coincide, assert_trails_follow_lanes
from trailtr_pl.format import find_datasets, read_dataset
from trailtr_pl.sources.av2 import AV2Source
from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError

AV2_ROOT = REAL_DATA / "av2"
needs_real = pytest.mark.skipif(not AV2_ROOT.is_dir(), reason=f"real AV2 samples absent at {AV2_ROOT}")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("av2")
    AV2Source(root=str(AV2_ROOT)).build(out)
    return [read_dataset(path, require_lanes=True) for path in find_datasets(out)]


@needs_real
def test_every_log_and_scenario_converts(built):
    assert [d.meta.name[:8] for d in built] == ["0a1e6f0a", "7fab2350", "adcf7d18"]
    for dataset in built:
        kinds = set(dataset.trails["kind"])
        assert kinds == {"ego", "object"}, dataset.meta.name
        assert dataset.trails.groupby("trail_id")["t"].apply(lambda t: np.all(np.diff(t) > 0)).all()
        print(f"{dataset.meta.name}: {dataset.trails['trail_id'].nunique()} trails, {len(dataset.trails)} points, "
              f"{lanes_km(dataset.lanes):.2f} km of lanes")


def _mapped_trails(dataset):
    if not dataset.meta.source.startswith("trailtr_pl.sources.av2_forecasting"):
        return dataset.trails
    # A forecasting map is cropped around the focal track: vehicles beyond it have no lanes at all
    # (the sample's share over every point is 0.65), so measure inside its drivable areas.
    archive = next(AV2_ROOT.glob(f"{dataset.meta.name}/log_map_archive_*.json"))
    return dataset.trails[inside_drivable_area(dataset.trails, archive, origin=dataset.meta.origin)]


@needs_real
def test_moving_vehicles_follow_lanes_in_their_direction(built):
    assert_trails_follow_lanes(built, min_share=0.70, trails_of=_mapped_trails)


@needs_real
def test_successor_endpoints_coincide(built):
    assert_successor_endpoints_coincide(built, min_share=0.95, links_required=True)


@needs_real
def test_widths_are_plausible(built):
    for dataset in built:
        widths = dataset.trails["width"].to_numpy()
        # One articulated bus in adcf7d18 is annotated 3.9 m wide; everything else is 0.5..3.5 m.
        assert np.mean((widths >= 0.5) & (widths <= 3.5)) > 0.97, dataset.meta.name
        # Boundary-to-boundary widths: Pittsburgh's urban lanes include parking strips (median 4.3 m).
        lane_widths = np.array([lane.width for lane in dataset.lanes])
        assert 2.5 <= np.median(lane_widths) <= 5.0 and np.percentile(lane_widths, 5) >= 2.0, dataset.meta.name


@needs_real
def test_ego_is_first_pose_position_minus_origin(built):
    dataset = next(d for d in built if d.meta.name.startswith("adcf7d18"))
    ego = dataset.trails[dataset.trails["kind"] == "ego"]
    assert dataset.meta.origin == (1469.0, 212.0)
    # The pose is the rear axle; the box centre is 1.35 m ahead of it.
    assert np.hypot(ego["x"].iloc[0], ego["y"].iloc[0]) == pytest.approx(1.35, abs=0.6)


def test_missing_root_names_path_and_settings(tmp_path):
    with pytest.raises(RawDataNotFoundError) as info:
        AV2Source(root=str(tmp_path / "nowhere")).build(tmp_path / "out")
    message = str(info.value)
    assert "nowhere" in message and "annotations.feather" in message
    assert "paths.data_root" in message and "TRAILTR_DATA_ROOT" in message


def test_unknown_log_is_reported(tmp_path):
    (tmp_path / "log_a").mkdir()
    (tmp_path / "log_a" / "annotations.feather").write_bytes(b"")
    with pytest.raises(RawDataNotFoundError, match="log_b"):
        AV2Source(root=str(tmp_path), logs=["log_b"]).recordings()


def test_corrupt_annotations_name_the_file(tmp_path):
    log = tmp_path / "log_a"
    log.mkdir()
    (log / "annotations.feather").write_bytes(b"not feather")
    (log / "city_SE3_egovehicle.feather").write_bytes(b"not feather")
    with pytest.raises(RawDataError, match="city_SE3_egovehicle.feather"):
        AV2Source(root=str(tmp_path)).build(tmp_path / "out")


def _copy_log(log: str, to: Path) -> Path:
    shutil.copytree(AV2_ROOT / log, to)
    return to


SENSOR_LOG = "7fab2350-7eaf-3b7e-a39d-6937a4c1bede"


@needs_real
def test_annotations_with_ego_are_read_and_the_ego_rows_dropped(tmp_path):
    """The scenario-mining name: boxes in ``annotations_with_ego.feather`` plus an EGO_VEHICLE row per sweep."""
    import pandas as pd

    from trailtr_pl.sources.av2_sensor import convert_av2_sensor_log

    plain = _copy_log(SENSOR_LOG, tmp_path / "plain" / SENSOR_LOG)
    mined = _copy_log(SENSOR_LOG, tmp_path / "mined" / SENSOR_LOG)
    boxes = pd.read_feather(mined / "annotations.feather")
    ego = boxes.drop_duplicates("timestamp_ns").assign(
        track_uuid="ego", category="EGO_VEHICLE", length_m=4.9, width_m=2.0, tx_m=0.0, ty_m=0.0, tz_m=0.0,
        qw=1.0, qx=0.0, qy=0.0, qz=0.0)
    pd.concat([boxes, ego], ignore_index=True).to_feather(mined / "annotations_with_ego.feather")
    (mined / "annotations.feather").unlink()
    _, expected, _ = convert_av2_sensor_log(plain)
    meta, trails, lanes = convert_av2_sensor_log(mined)
    objects = trails[trails["kind"] == "object"]
    assert len(objects) == (expected["kind"] == "object").sum() and not objects["trail_id"].str.endswith(":ego").any()
    ego_rows = trails[trails["kind"] == "ego"]
    np.testing.assert_allclose(ego_rows[["x", "y"]], expected[expected["kind"] == "ego"][["x", "y"]])
    assert ego_rows["length"].iloc[0] == pytest.approx(4.9) and ego_rows["width"].iloc[0] == pytest.approx(2.0)
    assert [p.name for p in AV2Source(root=str(tmp_path / "mined")).recordings()] == [SENSOR_LOG]


@needs_real
def test_a_log_without_annotations_is_skipped_and_listed(tmp_path):
    """Before: dropped without a word; and with no usable log at all, "raw data not found"."""
    root = tmp_path / "raw"
    _copy_log(SENSOR_LOG, root / SENSOR_LOG)
    broken = _copy_log("adcf7d18-0510-35b0-a2fa-b4cea13a6d76", root / "no_boxes")
    (broken / "annotations.feather").unlink()
    skipped = AV2Source(root=str(root)).build(tmp_path / "out")
    assert [Path(s["recording"]).name for s in skipped] == ["no_boxes"]
    assert "lacks annotations.feather or annotations_with_ego.feather" in skipped[0]["reason"]
    assert [p.name for p in find_datasets(tmp_path / "out")] == [SENSOR_LOG]
    with pytest.raises(RawDataError, match="strict=true"):
        AV2Source(root=str(root), strict=True).build(tmp_path / "strict")
    shutil.rmtree(root / SENSOR_LOG)
    with pytest.raises(RawDataError, match=r"none is usable: .*no_boxes lacks annotations.feather"):
        AV2Source(root=str(root)).build(tmp_path / "none")
