"""Streaming trails: chunked reading and writing of trails.parquet, and the per-block segment store that
map inference builds from it. The streamed results must equal the whole-table ones exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from trailtr_pl.data.dataset import prepare_trails
from trailtr_pl.format import (
    DatasetMeta,
    TrailFormatError,
    TrailsWriter,
    iter_trails,
    make_trails,
    read_dataset,
    read_trails,
    write_dataset,
)
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping.inference import BlockedTilePredictor, TilePredictor
from trailtr_pl.mapping.pipeline import MapSettings, build_map, plan_hashes
from trailtr_pl.mapping.tiling import MapTiling
from trailtr_pl.mapping.trail_blocks import bucket_segments
from trailtr_pl.model.rule_based import RuleBasedExtractor
from trailtr_pl.synthetic import road_grid_dataset


def _town(tmp_path: Path) -> Path:
    meta, trails, lanes = road_grid_dataset(np.random.default_rng(3), blocks=2, trails=40)
    return write_dataset(tmp_path / "town", meta, trails, lanes)


def test_chunks_hold_whole_trails_and_rebuild_the_table(tmp_path: Path) -> None:
    path = _town(tmp_path) / "trails.parquet"
    whole = read_trails(path)
    chunks = list(iter_trails(path, rows_per_chunk=97))
    assert len(chunks) > 5
    ids = [set(chunk["trail_id"]) for chunk in chunks]
    assert all(a.isdisjoint(b) for k, a in enumerate(ids) for b in ids[k + 1:])
    pd.testing.assert_frame_equal(pd.concat(chunks, ignore_index=True), whole)


def test_chunked_reading_names_the_file_row_of_a_bad_value(tmp_path: Path) -> None:
    trails = make_trails(trail_id=["a"] * 5 + ["b"] * 5, t=list(range(5)) * 2, x=np.arange(10.0), y=0.0,
                         width=1.8)
    path = write_dataset(tmp_path / "d", DatasetMeta(name="d"), trails) / "trails.parquet"
    frame = read_trails(path)
    frame.loc[7, "t"] = 0.5  # trail b: 0, 1, 0.5: not increasing at file row 7
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), path)
    with pytest.raises(TrailFormatError, match=r"trails.parquet: column 't': row 7 \(trail_id 'b'\)"):
        list(iter_trails(path, rows_per_chunk=3))


def test_writer_appends_recordings_into_the_same_file_as_one_write(tmp_path: Path) -> None:
    whole = read_trails(_town(tmp_path) / "trails.parquet")
    streamed = tmp_path / "streamed.parquet"
    groups = [frame for _, frame in whole.groupby("trail_id", sort=True)]
    with TrailsWriter(streamed) as writer:
        for k in range(0, len(groups), 7):
            writer.append(pd.concat(groups[k:k + 7]), source=f"chunk {k}")
    pd.testing.assert_frame_equal(read_trails(streamed), whole)


def test_writer_refuses_out_of_order_recordings_and_empty_tables(tmp_path: Path) -> None:
    frame = make_trails(trail_id="rec-b/1", t=[0.0, 1.0], x=[0.0, 1.0], y=0.0, width=1.8)
    writer = TrailsWriter(tmp_path / "t.parquet")
    writer.append(frame, source="rec-b")
    with pytest.raises(TrailFormatError, match=r"rec-a: column 'trail_id': row 2 .*sorted"):
        writer.append(frame.assign(trail_id="rec-a/1"), source="rec-a")
    writer.close()
    with pytest.raises(TrailFormatError, match="no rows"):
        TrailsWriter(tmp_path / "empty.parquet").close()


@pytest.fixture
def blocked(tmp_path: Path):
    folder = _town(tmp_path)
    tiling = MapTiling(width_m=60.0, height_m=30.0, resolution_m=0.3, block_m=60.0)
    blocks = bucket_segments(folder / "trails.parquet", tmp_path / "segments", block_m=tiling.block_m,
                             rows_per_chunk=250, progress=False)
    dataset = read_dataset(folder)
    dataset.lanes = None
    return folder, tiling, blocks, prepare_trails(dataset)


def test_bucketed_segments_are_the_whole_tables_segments(blocked) -> None:
    _, tiling, blocks, prepared = blocked
    assert len(blocks.parts) > 4 and max(len(p) for p in blocks.parts.values()) > 1
    assert blocks.segments == len(prepared.segments)
    assert blocks.tile_hashes(tiling) == plan_hashes(prepared.segments, prepared.index, tiling)


def test_streamed_map_is_byte_identical_to_the_in_memory_map(blocked, tmp_path: Path) -> None:
    _, tiling, blocks, prepared = blocked
    grid = GridSpec(bins=6, speed_channel=True, sigma=2.0)
    net = RuleBasedExtractor(grid=grid)
    settings = MapSettings(grid=grid, tiling=tiling)
    whole = TilePredictor(net=net, segments=prepared.segments, index=prepared.index, grid=grid)
    streamed = BlockedTilePredictor(net=net, blocks=blocks, tiling=tiling, grid=grid)
    a = build_map(hashes=plan_hashes(prepared.segments, prepared.index, tiling), predictor=whole,
                  settings=settings, out_dir=tmp_path / "a", model_id="rb", progress=False)
    b = build_map(hashes=blocks.tile_hashes(tiling), predictor=streamed, settings=settings,
                  out_dir=tmp_path / "b", model_id="rb", progress=False)
    assert a["lanes"] > 0 and a["tiles"] == b["tiles"]
    assert (tmp_path / "a" / "lanes.geojson").read_bytes() == (tmp_path / "b" / "lanes.geojson").read_bytes()


def test_thinned_trails_bucket_like_the_whole_table_and_keep_the_targets(tmp_path: Path) -> None:
    folder = _town(tmp_path)  # sampled every 0.1 s
    tiling = MapTiling(width_m=60.0, height_m=30.0, resolution_m=0.3, block_m=60.0)
    blocks = bucket_segments(folder / "trails.parquet", tmp_path / "segments", block_m=tiling.block_m,
                             rows_per_chunk=250, trail_interval_s=0.5, progress=False)
    dataset = read_dataset(folder)
    thinned, recorded = prepare_trails(dataset, trail_interval_s=0.5), prepare_trails(dataset)
    assert blocks.segments == len(thinned.segments) < len(recorded.segments) / 4
    assert blocks.tile_hashes(tiling) == plan_hashes(thinned.segments, thinned.index, tiling)
    # Thinning changes what is drawn, not which tiles there are or which lanes the trails support.
    np.testing.assert_array_equal(thinned.trail_points, recorded.trail_points)
    assert [lane.id for lane in thinned.graph.lanes] == [lane.id for lane in recorded.graph.lanes]


def test_neighbourhood_radius_covers_long_segments(blocked) -> None:
    _, tiling, blocks, _ = blocked
    assert blocks.radius(tiling) >= 1
    wide = MapTiling(width_m=200.0, height_m=30.0, resolution_m=0.5, block_m=120.0)
    assert blocks.radius(wide) >= 2  # half of a 200 m tile alone spans more than one 60 m block


def test_hashes_agree_when_far_segments_are_long_and_wide(tmp_path: Path) -> None:
    """The whole-table index reaches further than a neighbourhood's (a long, wide truck elsewhere); the
    content hash must not depend on that reach."""
    meta, trails, _ = road_grid_dataset(np.random.default_rng(5), blocks=2, trails=30)
    xs = np.arange(1000.0, 1400.0, 45.0)
    truck = make_trails(trail_id="zz-truck", t=np.arange(len(xs)) * 4.5, x=xs, y=0.0, width=4.0, speed=10.0)
    narrow = trails.assign(width=np.float32(1.0))  # a neighbourhood of narrow vehicles has a short reach
    folder = write_dataset(tmp_path / "d", meta, pd.concat([narrow, truck], ignore_index=True))
    tiling = MapTiling(width_m=60.0, height_m=30.0, resolution_m=0.3, block_m=120.0)
    blocks = bucket_segments(folder / "trails.parquet", tmp_path / "s", block_m=120.0, progress=False)
    dataset = read_dataset(folder)
    dataset.lanes = None
    prepared = prepare_trails(dataset)
    assert prepared.index.reach > 20  # the truck's 45 m segments set the whole table's reach
    assert blocks.tile_hashes(tiling) == plan_hashes(prepared.segments, prepared.index, tiling)


def test_density_coarsens_instead_of_growing() -> None:
    from trailtr_pl.mapping.trail_blocks import TrailDensity

    rng = np.random.default_rng(0)
    points = rng.uniform(0, 1000, (20_000, 2))
    fine, capped = TrailDensity(cell_m=5.0), TrailDensity(cell_m=5.0, max_cells=1_000)
    for chunk in np.array_split(points, 7):
        fine.add(chunk)
        capped.add(chunk)
    assert fine.counts.sum() == capped.counts.sum() == len(points)
    assert len(capped.cells) <= 1_000 and capped.cell_m in (40.0, 80.0)
    # Re-binning equals binning at the coarse size directly.
    direct = TrailDensity(cell_m=capped.cell_m, max_cells=10**9)
    direct.add(points)
    np.testing.assert_array_equal(direct.cells, capped.cells)
    np.testing.assert_array_equal(direct.counts, capped.counts)
