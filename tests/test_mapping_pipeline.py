"""Map folders from a stand-in predictor (ground truth clipped to each tile): one pass, regions, updates."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trailtr_pl.data.raster import segments_from_trails
from trailtr_pl.data.segment_index import SegmentIndex
from trailtr_pl.format import Lane, make_trails, read_lanes
from trailtr_pl.geometry import clip_polylines_to_rect, polyline_length, resample_polylines
from trailtr_pl.grid import PAPER_GRID
from trailtr_pl.mapping.map_metric import map_metrics
from trailtr_pl.mapping.pipeline import MapSettings, build_map, merge_regions, plan_hashes
from trailtr_pl.mapping.tiling import MapTiling

SETTINGS = MapSettings(grid=PAPER_GRID, tiling=MapTiling.of_grid(PAPER_GRID, block_m=120.0))


def _road(length_m: float = 400.0) -> list[Lane]:
    """Two opposite lanes along x, and a left branch leaving the eastbound lane at x = 150."""
    turn = np.linspace(0.0, np.pi / 2, 20)
    return [Lane("east", "lane", np.array([[0.0, 0.0], [length_m, 0.0]])),
            Lane("west", "lane", np.array([[length_m, 3.5], [0.0, 3.5]])),
            Lane("branch", "lane", np.vstack([[[140.0, 0.0]],
                                              np.stack([150 + 25 * np.sin(turn), 25 - 25 * np.cos(turn)], 1),
                                              [[175.0, 60.0]]]))]


def _trails(lanes: list[Lane], prefix: str = "v"):
    ids, t, x, y = [], [], [], []
    for k, lane in enumerate(lanes):
        points = resample_polylines([lane.points], max(2, int(polyline_length(lane.points))))[0]
        ids += [f"{prefix}{k}"] * len(points)
        t += list(np.arange(len(points)) * 0.1)
        x += list(points[:, 0])
        y += list(points[:, 1])
    trails = make_trails(trail_id=ids, t=t, x=x, y=y, width=1.8, speed=10.0)
    segments, _ = segments_from_trails(trails, min_speed_mps=1.0)
    return segments, SegmentIndex(segments)


def _perfect_predictor(lanes: list[Lane]):
    """Each tile 'predicts' the lanes inside it, cut at its edges, as a well-trained model would."""
    def predict(tiles):
        out = []
        for tile in tiles:
            half_w, half_h = tile.width_m / 2 - 0.5, tile.height_m / 2 - 0.5
            clipped = clip_polylines_to_rect([lane.points for lane in lanes], xmin=tile.cx - half_w,
                                             ymin=tile.cy - half_h, xmax=tile.cx + half_w, ymax=tile.cy + half_h)
            pieces = [p for p, length in zip(clipped.points, clipped.length, strict=True) if length > 3.0]
            lines = resample_polylines(pieces, 20) if pieces else np.zeros((0, 20, 2))
            out.append((lines, np.ones(len(lines))))
        return out
    return predict


def _build(tmp: Path, lanes: list[Lane], name: str, **kwargs) -> dict:
    segments, index = _trails(lanes)
    hashes = plan_hashes(segments, index, SETTINGS.tiling)
    return build_map(hashes=hashes, predictor=_perfect_predictor(lanes), settings=SETTINGS, out_dir=tmp / name,
                     model_id="perfect", progress=False, **kwargs)


def test_one_pass_reproduces_the_road_graph(tmp_path: Path) -> None:
    road = _road()
    summary = _build(tmp_path, road, "map")
    lanes = read_lanes(tmp_path / "map" / "lanes.geojson")  # validates the format
    assert summary["lanes"] == len(lanes) and summary["tiles_inferred"] == summary["tiles"]
    scores = map_metrics(lanes, road)
    assert scores["precision"] > 0.97 and scores["recall"] > 0.9
    # The branch leaves the eastbound lane: some eastbound piece has two successors.
    by_id = {lane.id: lane for lane in lanes}
    forks = [lane for lane in lanes if len(lane.successors) == 2]
    assert len(forks) == 1
    heads = sorted(by_id[s].points[-1][1] > 1.0 for s in forks[0].successors)
    assert heads == [False, True]


def test_two_regions_merged_equal_one_pass(tmp_path: Path) -> None:
    road = _road()
    _build(tmp_path, road, "whole")
    _build(tmp_path, road, "left", region=(0, 2))
    _build(tmp_path, road, "right", region=(1, 2))
    merge_regions([tmp_path / "left", tmp_path / "right"], tmp_path / "merged", settings=SETTINGS)
    whole = read_lanes(tmp_path / "whole" / "lanes.geojson")
    merged = read_lanes(tmp_path / "merged" / "lanes.geojson")
    left = read_lanes(tmp_path / "left" / "lanes.geojson")
    assert 0 < len(left) < len(whole)
    assert [lane.id for lane in merged] == [lane.id for lane in whole]
    for a, b in zip(merged, whole, strict=True):
        assert a.successors == b.successors and a.kind == b.kind
        assert np.allclose(a.points, b.points, atol=1e-6)


def test_update_touching_one_spot_leaves_far_lanes_byte_identical(tmp_path: Path) -> None:
    road = _road()
    before = _build(tmp_path, road, "map")
    old_text = (tmp_path / "map" / "lanes.geojson").read_text().splitlines()
    extra = Lane("spur", "lane", np.array([[380.0, 40.0], [390.0, 60.0]]))
    segments, index = _trails(road + [extra])
    after = build_map(hashes=plan_hashes(segments, index, SETTINGS.tiling),
                      predictor=_perfect_predictor(road + [extra]), settings=SETTINGS, out_dir=tmp_path / "map",
                      model_id="perfect", previous=tmp_path / "map", progress=False)
    # The 22 m spur (plus the 3 m hash pad) lies in at most 3 x 4 half-overlapping tiles.
    assert 0 < after["tiles_inferred"] <= 12 < before["tiles"]
    assert 0 < after["blocks_restitched"] < after["blocks"]
    new_lanes = read_lanes(tmp_path / "map" / "lanes.geojson")
    assert any(np.allclose(lane.points[-1], [390.0, 60.0], atol=0.6) for lane in new_lanes)
    new_text = (tmp_path / "map" / "lanes.geojson").read_text().splitlines()
    far_old = [line for line in old_text if '"id": "b0_' in line or '"id": "b1_' in line]
    far_new = [line for line in new_text if '"id": "b0_' in line or '"id": "b1_' in line]
    assert far_old and far_old == far_new
    assert old_text != new_text


def _road_with_undriven_crossing():
    """The road, a crossing line the predictor draws but no trail drives, the road's trail segments, the
    tile hashes, and SETTINGS with the trail-support filter on."""
    import dataclasses

    from trailtr_pl.mapping.stitch import StitchSettings

    road = _road()
    crossing = Lane("crossing", "lane", np.array([[250.0, -20.0], [250.0, 25.0]]))
    segments, index = _trails(road)
    hashes = plan_hashes(segments, index, SETTINGS.tiling)
    filtered = dataclasses.replace(SETTINGS, stitch=StitchSettings(min_support_fraction=0.5))
    return road, crossing, segments, hashes, filtered


def test_trail_support_filter_drops_an_undriven_line_from_the_map(tmp_path: Path) -> None:
    import pytest

    road, crossing, segments, hashes, filtered = _road_with_undriven_crossing()

    def build(name: str, settings: MapSettings, **kwargs) -> list[Lane]:
        build_map(hashes=hashes, predictor=_perfect_predictor(road + [crossing]), settings=settings,
                  out_dir=tmp_path / name, model_id="perfect", progress=False, **kwargs)
        return read_lanes(tmp_path / name / "lanes.geojson")

    def crosses(lanes: list[Lane]) -> bool:
        return any(np.ptp(lane.points[:, 1]) > 10 and abs(lane.points[:, 0].mean() - 250.0) < 1 for lane in lanes)

    assert crosses(build("plain", SETTINGS))
    lanes = build("filtered", filtered, block_segments=lambda block: (segments.start, segments.end))
    assert not crosses(lanes)
    assert map_metrics(lanes, road)["recall"] > 0.9
    with pytest.raises(ValueError, match="block_segments"):
        build("no_segments", filtered)


def test_update_with_other_stitch_settings_restitches_every_block_from_stored_predictions(tmp_path: Path) -> None:
    road, crossing, segments, hashes, filtered = _road_with_undriven_crossing()
    trail_segments = {"block_segments": lambda block: (segments.start, segments.end)}
    build_map(hashes=hashes, predictor=_perfect_predictor(road + [crossing]), settings=SETTINGS,
              out_dir=tmp_path / "plain", model_id="perfect", progress=False)
    fresh = build_map(hashes=hashes, predictor=_perfect_predictor(road + [crossing]), settings=filtered,
                      out_dir=tmp_path / "fresh", model_id="perfect", progress=False, **trail_segments)

    def no_inference(tiles):
        raise AssertionError(f"{len(tiles)} tiles inferred again; only the stitching changed")

    updated = build_map(hashes=hashes, predictor=no_inference, settings=filtered, out_dir=tmp_path / "updated",
                        model_id="perfect", previous=tmp_path / "plain", progress=False, **trail_segments)
    assert updated["tiles_inferred"] == 0 and updated["blocks_restitched"] == updated["blocks"] == fresh["blocks"]
    assert (tmp_path / "updated" / "lanes.geojson").read_text() == (tmp_path / "fresh" / "lanes.geojson").read_text()
    assert (tmp_path / "updated" / "lanes.geojson").read_text() != (tmp_path / "plain" / "lanes.geojson").read_text()
    # Another model is another fingerprint beyond the stitching: nothing of the previous map is reused.
    other = build_map(hashes=hashes, predictor=_perfect_predictor(road), settings=filtered,
                      out_dir=tmp_path / "other", model_id="another", previous=tmp_path / "plain", progress=False,
                      **trail_segments)
    assert other["tiles_inferred"] == other["tiles"]
