"""Tests for trailtr_pl.format: round trips, determinism, derivation, atomic writes, and every bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from trailtr_pl.format import (
    TRAIL_COLUMNS,
    DatasetMeta,
    Lane,
    TrailFormatError,
    check_successor_gaps,
    derive_motion,
    find_datasets,
    make_trails,
    read_dataset,
    read_lanes,
    read_meta,
    read_trails,
    thin_trails,
    write_dataset,
)


def sample_trails() -> pd.DataFrame:
    return make_trails(
        trail_id=["car_2", "car_1", "car_1", "car_1", "ego"],
        t=[0.0, 0.0, 0.5, 1.0, 3.0],
        x=[5.0, 0.0, 1.0, 2.5, -1.0],
        y=[5.0, 0.0, 0.5, 0.5, 2.0],
        yaw=[0.1, np.nan, np.nan, 0.0, np.nan],
        speed=[np.nan, 2.0, np.nan, np.nan, np.nan],
        width=[1.8, 1.9, 1.9, 1.9, 2.0],
        length=[4.5, np.nan, np.nan, np.nan, 4.8],
        kind=["object", "object", "object", "object", "ego"],
        category=["car", "truck", "truck", "truck", ""],
        recording="scene-1",
    )


def sample_lanes() -> list[Lane]:
    return [
        Lane(id="lane_1", kind="lane", points=np.array([[0.0, 0.0], [10.0, 0.0]]), successors=("conn_1",),
             width=3.2),
        Lane(id="conn_1", kind="connector", points=np.array([[10.0, 0.0], [12.0, 1.0], [13.0, 3.0]]),
             successors=("lane_2",)),
        Lane(id="lane_2", kind="lane", points=np.array([[13.0, 3.1], [13.0, 20.0]])),
    ]


SAMPLE_META = DatasetMeta(name="town-a", frame="EPSG:32619", lefthand=True, origin=(100.5, -20.25),
                          source="unit test", description="tiny", extra={"has_ego": False, "hz": 10})


@pytest.fixture
def dataset_dir(tmp_path: Path) -> Path:
    return write_dataset(tmp_path / "town-a", SAMPLE_META, sample_trails(), sample_lanes())


def write_raw_trails(folder: Path, frame: pd.DataFrame) -> Path:
    """Store a frame as trails.parquet without any validation, to plant bad content."""
    path = folder / "trails.parquet"
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), path)
    return path


def write_raw_json(path: Path, obj: object) -> Path:
    path.write_text(json.dumps(obj))
    return path


def lane_feature(lane_id: object = "a", kind: str = "lane", coords: list | None = None,
                 successors: list | None = None, geometry_type: str = "LineString") -> dict:
    return {"type": "Feature",
            "geometry": {"type": geometry_type, "coordinates": coords if coords is not None else [[0, 0], [1, 0]]},
            "properties": {"id": lane_id, "kind": kind, "successors": successors or []}}


def collection(*features: dict) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


# ---------------------------------------------------------------- round trip and determinism


def test_round_trip_preserves_frame_lanes_and_meta(dataset_dir: Path) -> None:
    loaded = read_dataset(dataset_dir, derive=False)
    expected = sample_trails()
    pd.testing.assert_frame_equal(loaded.trails, expected)
    assert list(loaded.trails.columns) == list(TRAIL_COLUMNS)
    assert isinstance(loaded.trails.index, pd.RangeIndex)
    assert loaded.lanes == sample_lanes()
    assert loaded.meta == SAMPLE_META
    assert loaded.meta.extra == {"has_ego": False, "hz": 10}
    assert loaded.path == dataset_dir


def test_dataset_without_lanes_reads_lanes_as_none(tmp_path: Path) -> None:
    folder = write_dataset(tmp_path / "d", DatasetMeta(name="d"), sample_trails())
    assert read_dataset(folder).lanes is None
    with pytest.raises(TrailFormatError, match=r"d: dataset folder has no lanes\.geojson"):
        read_dataset(folder, require_lanes=True)


def test_rewrite_is_byte_identical_even_from_shuffled_rows(tmp_path: Path) -> None:
    first = write_dataset(tmp_path / "one", SAMPLE_META, sample_trails(), sample_lanes())
    shuffled = sample_trails().sample(frac=1.0, random_state=3)
    second = write_dataset(tmp_path / "two", SAMPLE_META, shuffled, sample_lanes())
    for name in ("trails.parquet", "meta.json", "lanes.geojson"):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name


def test_writer_accepts_integer_numbers_and_casts_them(tmp_path: Path) -> None:
    frame = sample_trails()
    frame["width"] = [2, 2, 2, 2, 2]
    frame["t"] = np.array([0, 1, 2, 0, 3], dtype=np.int64)
    folder = write_dataset(tmp_path / "ints", DatasetMeta(name="ints"), frame)
    trails = read_trails(folder / "trails.parquet")
    assert trails["width"].dtype == np.float32 and trails["t"].dtype == np.float64
    assert trails["width"].tolist() == [2.0] * 5


def test_reader_accepts_integer_parquet_columns(dataset_dir: Path) -> None:
    frame = sample_trails()
    frame["t"] = [0, 1, 2, 0, 0]
    frame["width"] = np.array([2, 2, 2, 2, 2], dtype=np.int32)
    write_raw_trails(dataset_dir, frame)
    trails = read_trails(dataset_dir / "trails.parquet")
    assert trails["t"].dtype == np.float64 and trails["width"].dtype == np.float32


def test_writer_does_not_modify_its_input(tmp_path: Path) -> None:
    frame = sample_trails().iloc[::-1]
    before = frame.copy()
    write_dataset(tmp_path / "d", DatasetMeta(name="d"), frame)
    pd.testing.assert_frame_equal(frame, before)


# ---------------------------------------------------------------- make_trails


def test_make_trails_fills_defaults_and_sorts_stably() -> None:
    frame = make_trails(trail_id=["b", "a", "a"], t=[0.0, 2.0, 1.0], x=[0, 1, 2], y=[0, 0, 0], width=2.0)
    assert list(frame.columns) == list(TRAIL_COLUMNS)
    assert frame["trail_id"].tolist() == ["a", "a", "b"]
    assert frame["t"].tolist() == [1.0, 2.0, 0.0]
    assert frame["x"].tolist() == [2.0, 1.0, 0.0]
    assert frame[["yaw", "speed", "length"]].isna().all().all()
    assert set(frame["kind"]) == {"object"} and set(frame["category"]) == {""} and set(frame["recording"]) == {""}
    assert frame["width"].dtype == np.float32 and frame["x"].dtype == np.float64


def test_make_trails_rejects_wrong_length_and_strings_in_numbers() -> None:
    with pytest.raises(TrailFormatError, match=r"make_trails: column 'x': shape \(2,\)"):
        make_trails(trail_id="a", t=[0.0, 1.0, 2.0], x=[0.0, 1.0], y=[0, 0, 0], width=2.0)
    with pytest.raises(TrailFormatError, match=r"column 'y': expected numbers"):
        make_trails(trail_id="a", t=[0.0], x=[0.0], y=["north"], width=2.0)


# ---------------------------------------------------------------- derivation


def reference_motion(frame: pd.DataFrame) -> tuple[list[float], list[float]]:
    """Per-row loop: forward difference first, central inside, previous segment last."""
    yaws, speeds = [], []
    rows = frame.to_dict("records")
    for i, row in enumerate(rows):
        prev_ok = i > 0 and rows[i - 1]["trail_id"] == row["trail_id"]
        next_ok = i + 1 < len(rows) and rows[i + 1]["trail_id"] == row["trail_id"]
        a = rows[i - 1] if prev_ok else row
        b = rows[i + 1] if next_ok else row
        dt, dx, dy = b["t"] - a["t"], b["x"] - a["x"], b["y"] - a["y"]
        speed = math.hypot(dx, dy) / dt if dt > 0 else math.nan
        yaw = math.atan2(dy, dx) if dt > 0 and (dx or dy) else math.nan
        if yaw == -math.pi:
            yaw = math.pi
        yaws.append(row["yaw"] if not math.isnan(row["yaw"]) else yaw)
        speeds.append(row["speed"] if not math.isnan(row["speed"]) else speed)
    return yaws, speeds


def test_derive_motion_matches_loop_reference() -> None:
    rng = np.random.default_rng(0)
    n = 40
    ids = np.repeat(["a", "b", "c", "d", "e"], [12, 1, 9, 15, 3])
    single = ids == "b"
    frame = make_trails(trail_id=ids, t=np.arange(n) * 0.1 + rng.uniform(0, 0.05, n), x=rng.normal(0, 5, n),
                        y=rng.normal(0, 5, n), width=2.0,
                        yaw=np.where((rng.random(n) < 0.3) & ~single, 0.5, np.nan),
                        speed=np.where((rng.random(n) < 0.3) & ~single, 7.0, np.nan))
    derived = derive_motion(frame)
    yaw, speed = reference_motion(frame)
    np.testing.assert_allclose(derived["yaw"], yaw, rtol=0, atol=1e-12)
    np.testing.assert_allclose(derived["speed"], speed, rtol=0, atol=1e-12)
    assert derived.loc[single, ["yaw", "speed"]].isna().all().all()


def reference_thinning(frame: pd.DataFrame, interval_s: float) -> list[int]:
    """Row numbers kept by thin_trails, one trail and one row at a time."""
    kept = []
    for _, rows in frame.groupby("trail_id", sort=False):
        t0, last_window = rows["t"].iloc[0], None
        for row, t in zip(rows.index, rows["t"], strict=True):
            window = math.floor(round((t - t0) / interval_s, 6))
            if window != last_window:
                kept.append(row)
                last_window = window
    return kept


def test_thin_trails_matches_loop_reference() -> None:
    rng = np.random.default_rng(1)
    sizes = [30, 1, 17, 44, 5]
    ids = np.repeat([f"r{k}" for k in range(len(sizes))], sizes)
    # Irregular sampling with gaps and exact 0.1 s steps (whose multiples hit window edges up to rounding).
    steps = np.where(rng.random(len(ids)) < 0.5, 0.1, rng.uniform(0.02, 0.9, len(ids)))
    t = np.concatenate([np.cumsum(steps[ids == f"r{k}"]) + 10 * k for k in range(len(sizes))])
    frame = make_trails(trail_id=ids, t=t, x=rng.normal(0, 5, len(ids)), y=rng.normal(0, 5, len(ids)), width=2.0)
    for interval in (0.25, 0.5, 1.3):
        thinned = thin_trails(frame, interval)
        expected = frame.loc[reference_thinning(frame, interval)].reset_index(drop=True)
        pd.testing.assert_frame_equal(thinned, expected)
        assert set(thinned["trail_id"]) == set(frame["trail_id"])  # every trail keeps its first row


def test_thin_trails_keeps_every_fifth_row_of_10_hz_and_all_of_2_hz() -> None:
    ten_hz = make_trails(trail_id="a", t=np.arange(50) * 0.1, x=np.arange(50.0), y=0.0, width=2.0)
    assert thin_trails(ten_hz, 0.5)["t"].round(6).tolist() == [0.5 * k for k in range(10)]
    two_hz = make_trails(trail_id="b", t=np.arange(20) * 0.5, x=np.arange(20.0), y=0.0, width=2.0)
    pd.testing.assert_frame_equal(thin_trails(two_hz, 0.5), two_hz)
    with pytest.raises(ValueError, match=r"interval_s=0: expected a finite number of seconds > 0"):
        thin_trails(two_hz, 0)


def test_derive_motion_heading_conventions() -> None:
    # Westward travel must give +pi (not -pi); a parked car gets speed 0 and no heading.
    frame = make_trails(trail_id=["w", "w", "p", "p"], t=[0, 1, 0, 1], x=[0.0, -1.0, 3.0, 3.0],
                        y=[0.0, -0.0, 1.0, 1.0], width=2.0)
    derived = derive_motion(frame)
    assert derived["yaw"].iloc[2:].tolist() == [math.pi, math.pi]
    assert derived["speed"].iloc[:2].tolist() == [0.0, 0.0] and derived["yaw"].iloc[:2].isna().all()


def test_read_dataset_derives_by_default(dataset_dir: Path) -> None:
    trails = read_dataset(dataset_dir).trails
    car_1 = trails[trails["trail_id"] == "car_1"]
    np.testing.assert_allclose(car_1["speed"], [2.0, math.hypot(2.5, 0.5), math.hypot(1.5, 0.0) / 0.5])
    np.testing.assert_allclose(car_1["yaw"], [math.atan2(0.5, 1.0), math.atan2(0.5, 2.5), 0.0])


# ---------------------------------------------------------------- trails.parquet bad input


def test_missing_column_is_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().drop(columns=["speed"]))
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: missing required column\(s\) \['speed'\]"):
        read_dataset(dataset_dir)


def test_unknown_column_is_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().assign(colour="red"))
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: unknown column\(s\) \['colour'\]"):
        read_dataset(dataset_dir)


def test_numeric_column_stored_as_string_is_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().assign(x=["1.0", "2", "3", "4", "5"]))
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 'x': expected numbers .*row 0: value '1\.0'"):
        read_dataset(dataset_dir)


def test_string_column_stored_as_numbers_is_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().assign(trail_id=[1, 2, 2, 2, 3]))
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 'trail_id': expected strings"):
        read_dataset(dataset_dir)


def test_boolean_numeric_column_is_rejected(tmp_path: Path) -> None:
    frame = sample_trails().assign(width=True)
    with pytest.raises(TrailFormatError, match=r"town/trails\.parquet: column 'width': expected numbers"):
        write_dataset(tmp_path / "town", DatasetMeta(name="town"), frame)


@pytest.mark.parametrize("column, value, problem", [
    ("x", np.nan, "must be finite"),
    ("y", np.inf, "must be finite"),
    ("t", -np.inf, "must be finite"),
    ("yaw", np.inf, r"must be in \(-pi, pi\]"),
    ("yaw", 3.5, r"must be in \(-pi, pi\]"),
    ("speed", np.inf, "must be finite and >= 0"),
    ("speed", -1.0, "must be finite and >= 0"),
    ("width", 0.0, "must be finite and > 0"),
    ("width", np.nan, "must be finite and > 0"),
    ("length", np.inf, "must be finite and > 0"),
    ("kind", "pedestrian", "kind must be one of"),
    ("category", "tram", "category must be one of"),
])
def test_bad_value_names_file_column_row_and_trail(dataset_dir: Path, column: str, value: object,
                                                   problem: str) -> None:
    frame = sample_trails()
    frame.loc[2, column] = value
    write_raw_trails(dataset_dir, frame)
    with pytest.raises(TrailFormatError, match=rf"trails\.parquet: column '{column}': row 2 \(trail_id 'car_1'\): {problem}"):
        read_dataset(dataset_dir)


def test_nan_yaw_speed_length_and_empty_category_are_valid(dataset_dir: Path) -> None:
    frame = sample_trails().assign(yaw=np.nan, speed=np.nan, length=np.float32("nan"), category="")
    write_raw_trails(dataset_dir, frame)
    assert read_dataset(dataset_dir, derive=False).trails["yaw"].isna().all()


def test_yaw_of_exactly_pi_and_tiny_overshoot_are_valid(dataset_dir: Path) -> None:
    frame = sample_trails()
    frame.loc[0, "yaw"] = math.pi
    frame.loc[1, "yaw"] = -math.pi - 1e-9
    write_raw_trails(dataset_dir, frame)
    assert read_trails(dataset_dir / "trails.parquet")["yaw"].iloc[0] == math.pi


def test_t_not_strictly_increasing_names_trail_and_row(dataset_dir: Path) -> None:
    frame = sample_trails()
    frame.loc[2, "t"] = 0.0  # equal to the previous row of car_1
    write_raw_trails(dataset_dir, frame)
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 't': row 2 \(trail_id 'car_1'\): t must be strictly increasing"):
        read_dataset(dataset_dir)


def test_rows_not_sorted_by_trail_id_are_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().iloc[::-1].reset_index(drop=True))
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 'trail_id': row 1 \(trail_id 'car_2'\): rows must be sorted"):
        read_dataset(dataset_dir)


def test_null_trail_id_is_rejected(dataset_dir: Path) -> None:
    frame = sample_trails()
    frame["trail_id"] = frame["trail_id"].astype(object)
    frame.loc[3, "trail_id"] = None
    write_raw_trails(dataset_dir, frame)
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: column 'trail_id': row 3: missing value"):
        read_dataset(dataset_dir)


def test_empty_trails_file_is_rejected(dataset_dir: Path) -> None:
    write_raw_trails(dataset_dir, sample_trails().iloc[:0])
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: the trails table has no rows"):
        read_dataset(dataset_dir)


def test_garbage_parquet_is_rejected(dataset_dir: Path) -> None:
    (dataset_dir / "trails.parquet").write_bytes(b"this is not parquet at all" * 10)
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: not a readable parquet file"):
        read_dataset(dataset_dir)


def test_truncated_parquet_is_rejected(dataset_dir: Path) -> None:
    path = dataset_dir / "trails.parquet"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(TrailFormatError, match=r"trails\.parquet: not a readable parquet file"):
        read_dataset(dataset_dir)


# ---------------------------------------------------------------- lanes.geojson bad input


def test_lanes_not_a_feature_collection(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", {"type": "Feature"})
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: top level must be a GeoJSON FeatureCollection"):
        read_lanes(path)


def test_lane_geometry_not_linestring(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature(geometry_type="Point", coords=[0, 0])))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0 \(lane 'a'\): geometry must be a LineString"):
        read_lanes(path)


def test_lane_with_one_point(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature(coords=[[0, 0]])))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0 \(lane 'a'\): geometry: needs at least 2 points"):
        read_lanes(path)


def test_lane_with_non_finite_coordinate(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson",
                          collection(lane_feature("a"), lane_feature("b", coords=[[0, 0], [1, 0], [float("nan"), 2]])))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 1 \(lane 'b'\): geometry: point 2 is not finite"):
        read_lanes(path)


def test_lane_with_unknown_kind(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature(kind="crosswalk")))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0 \(lane 'a'\): property 'kind'.*'crosswalk'"):
        read_lanes(path)


def test_duplicate_lane_id(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature("a"), lane_feature("a")))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 1 \(lane 'a'\): property 'id': duplicate"):
        read_lanes(path)


def test_dangling_successor(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature("a", successors=["ghost"])))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0 \(lane 'a'\): property 'successors': unknown lane id 'ghost'"):
        read_lanes(path)


def test_non_string_lane_id(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "lanes.geojson", collection(lane_feature(17)))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0: property 'id' must be a string \(value 17\)"):
        read_lanes(path)


def test_misspelt_lane_property(tmp_path: Path) -> None:
    feature = lane_feature("a")
    feature["properties"]["sucessors"] = feature["properties"].pop("successors")
    path = write_raw_json(tmp_path / "lanes.geojson", collection(feature))
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: feature 0 \(lane 'a'\): unknown propert\(ies\) \['sucessors'\]"):
        read_lanes(path)


def test_corrupt_lanes_json(dataset_dir: Path) -> None:
    (dataset_dir / "lanes.geojson").write_text('{"type": "FeatureCollection", "features": [{"type": ')
    with pytest.raises(TrailFormatError, match=r"lanes\.geojson: not valid JSON"):
        read_dataset(dataset_dir)


def test_writer_rejects_bad_lanes_before_writing(tmp_path: Path) -> None:
    lanes = sample_lanes() + [Lane(id="lane_9", kind="lane", points=np.zeros((1, 2)))]
    with pytest.raises(TrailFormatError, match=r"new/lanes\.geojson: feature 3 \(lane 'lane_9'\): geometry"):
        write_dataset(tmp_path / "new", DatasetMeta(name="new"), sample_trails(), lanes)
    assert list(tmp_path.iterdir()) == []


def test_successor_gaps_are_reported_not_raised(dataset_dir: Path) -> None:
    lanes = read_lanes(dataset_dir / "lanes.geojson")
    gaps = check_successor_gaps(lanes, tol_m=0.05)
    assert [(p, s) for p, s, _ in gaps] == [("conn_1", "lane_2")]
    assert gaps[0][2] == pytest.approx(0.1)
    assert check_successor_gaps(lanes, tol_m=0.2) == []


# ---------------------------------------------------------------- meta.json and folder bad input


def test_missing_meta_names_folder(dataset_dir: Path) -> None:
    (dataset_dir / "meta.json").unlink()
    with pytest.raises(TrailFormatError, match=rf"{dataset_dir.name}: dataset folder has no meta\.json"):
        read_dataset(dataset_dir)


def test_missing_trails_names_folder(dataset_dir: Path) -> None:
    (dataset_dir / "trails.parquet").unlink()
    with pytest.raises(TrailFormatError, match=rf"{dataset_dir.name}: dataset folder has no trails\.parquet"):
        read_dataset(dataset_dir)


def test_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(TrailFormatError, match=r"nowhere: not a directory"):
        read_dataset(tmp_path / "nowhere")


def meta_object(**changes: object) -> dict:
    obj = {"format": "trailtr-trails/1", "name": "m", "frame": "local", "lefthand": False, "origin": [0.0, 0.0]}
    obj.update(changes)
    return obj


def test_wrong_format_version(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "meta.json", meta_object(format="trailtr-trails/2"))
    with pytest.raises(TrailFormatError, match=r"meta\.json: key 'format': expected 'trailtr-trails/1' \(value 'trailtr-trails/2'\)"):
        read_meta(path)


def test_bad_frame(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "meta.json", meta_object(frame="WGS84"))
    with pytest.raises(TrailFormatError, match=r"meta\.json: key 'frame'.*'WGS84'"):
        read_meta(path)


def test_lefthand_not_bool(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "meta.json", meta_object(lefthand="yes"))
    with pytest.raises(TrailFormatError, match=r"meta\.json: key 'lefthand': must be true or false \(value 'yes'\)"):
        read_meta(path)


def test_origin_not_finite_pair(tmp_path: Path) -> None:
    path = write_raw_json(tmp_path / "meta.json", meta_object(origin=[1.0, float("inf")]))
    with pytest.raises(TrailFormatError, match=r"meta\.json: key 'origin'"):
        read_meta(path)


def test_corrupt_meta_json(dataset_dir: Path) -> None:
    (dataset_dir / "meta.json").write_bytes(b"\x00\xff not json")
    with pytest.raises(TrailFormatError, match=r"meta\.json: not valid JSON"):
        read_dataset(dataset_dir)


def test_truncated_meta_json(dataset_dir: Path) -> None:
    path = dataset_dir / "meta.json"
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(TrailFormatError, match=r"meta\.json: not valid JSON"):
        read_dataset(dataset_dir)


def test_extra_key_shadowing_format_key_is_rejected(tmp_path: Path) -> None:
    meta = DatasetMeta(name="d", extra={"frame": "x"})
    with pytest.raises(TrailFormatError, match=r"d/meta\.json: key 'frame': extra keys"):
        write_dataset(tmp_path / "d", meta, sample_trails())


# ---------------------------------------------------------------- atomic writing


def failing_parquet_writer(table: pa.Table, where: Path, **options: object) -> None:
    Path(where).write_bytes(b"PAR1 half a file")
    raise OSError("disk full")


def test_failed_rewrite_keeps_previous_dataset_and_leaves_no_temp(dataset_dir: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    before = {p.name: p.read_bytes() for p in dataset_dir.iterdir()}
    monkeypatch.setattr(pq, "write_table", failing_parquet_writer)
    with pytest.raises(OSError, match="disk full"):
        write_dataset(dataset_dir, DatasetMeta(name="other"), sample_trails())
    assert {p.name: p.read_bytes() for p in dataset_dir.iterdir()} == before
    assert [p.name for p in dataset_dir.parent.iterdir()] == [dataset_dir.name]


def test_failed_first_write_leaves_nothing_findable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pq, "write_table", failing_parquet_writer)
    with pytest.raises(OSError):
        write_dataset(tmp_path / "new", DatasetMeta(name="new"), sample_trails())
    assert list(tmp_path.iterdir()) == []
    assert find_datasets(tmp_path) == []


def test_failed_swap_restores_previous_dataset(dataset_dir: Path, staging_rename_refused: None) -> None:
    before = (dataset_dir / "meta.json").read_bytes()
    with pytest.raises(OSError, match="rename refused"):
        write_dataset(dataset_dir, DatasetMeta(name="other"), sample_trails())
    assert (dataset_dir / "meta.json").read_bytes() == before
    assert [p.name for p in dataset_dir.parent.iterdir()] == [dataset_dir.name]


def test_successful_rewrite_replaces_old_files(dataset_dir: Path) -> None:
    write_dataset(dataset_dir, DatasetMeta(name="fresh"), sample_trails())
    assert read_meta(dataset_dir / "meta.json").name == "fresh"
    assert not (dataset_dir / "lanes.geojson").exists()
    assert [p.name for p in dataset_dir.parent.iterdir()] == [dataset_dir.name]


def test_writer_refuses_to_replace_a_non_dataset_folder(tmp_path: Path) -> None:
    precious = tmp_path / "photos"
    precious.mkdir()
    (precious / "holiday.jpg").write_bytes(b"jpeg")
    with pytest.raises(FileExistsError, match="not a trail dataset folder"):
        write_dataset(precious, DatasetMeta(name="p"), sample_trails())
    assert (precious / "holiday.jpg").read_bytes() == b"jpeg"


def test_writer_validates_before_touching_disk(tmp_path: Path) -> None:
    frame = sample_trails()
    frame.loc[0, "x"] = np.nan
    with pytest.raises(TrailFormatError, match=r"bad/trails\.parquet: column 'x'"):
        write_dataset(tmp_path / "bad", DatasetMeta(name="bad"), frame)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- find_datasets


def test_find_datasets_returns_root_when_it_is_a_dataset(dataset_dir: Path) -> None:
    assert find_datasets(dataset_dir) == [dataset_dir]


def test_find_datasets_searches_recursively_sorted_and_skips_incomplete(tmp_path: Path) -> None:
    meta = DatasetMeta(name="x")
    for rel in ("b/town", "a", "c/deep/er"):
        write_dataset(tmp_path / rel, meta, sample_trails())
    (tmp_path / "no_meta").mkdir()
    (tmp_path / "no_meta" / "trails.parquet").write_bytes(b"")
    (tmp_path / ".x.tmp-abcd").mkdir()
    (tmp_path / ".x.tmp-abcd" / "meta.json").write_text("{}")
    assert find_datasets(tmp_path) == [tmp_path / "a", tmp_path / "b" / "town", tmp_path / "c" / "deep" / "er"]


def test_find_datasets_on_missing_root(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="missing"):
        find_datasets(tmp_path / "missing")
