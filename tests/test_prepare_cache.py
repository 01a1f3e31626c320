"""The dataset cache follows the raw files, not only the config (issue 13, item 7)."""

from __future__ import annotations

import os
from pathlib import Path

from trailtr_pl.format import find_datasets
from trailtr_pl.prepare import prepare_dataset, raw_roots, split_cache_key

SCENARIO = (Path(__file__).with_name("test_sources_commonroad.py").read_text().split('SCENARIO = """', 1)[1]
            .split('"""', 1)[0])


def _prepare(raw: Path, cache: Path, log: list[str], **kwargs) -> list[str]:
    spec = {"_target_": "trailtr_pl.sources.commonroad.CommonRoadSource", "root": str(raw), "scenarios": None}
    found = prepare_dataset(name="cr", splits={"train": spec}, cache_dir=cache, log=log.append, **kwargs)
    return [folder.name for folder in found["train"]]


def test_deleting_and_adding_a_raw_file_rebuilds(tmp_path):
    raw, cache, log = tmp_path / "raw", tmp_path / "cache", []
    raw.mkdir()
    (raw / "DEU_A-1_1_T-1.xml").write_text(SCENARIO)
    (raw / "DEU_B-1_1_T-1.xml").write_text(SCENARIO)
    assert _prepare(raw, cache, log) == ["DEU_A-1_1_T-1", "DEU_B-1_1_T-1"]
    assert _prepare(raw, cache, log) == ["DEU_A-1_1_T-1", "DEU_B-1_1_T-1"] and "using cache" in log[-1]
    (raw / "DEU_B-1_1_T-1.xml").unlink()
    (raw / "DEU_C-1_1_T-1.xml").write_text(SCENARIO)
    assert _prepare(raw, cache, log) == ["DEU_A-1_1_T-1", "DEU_C-1_1_T-1"]  # before: "using cache", A and B
    assert "building" in log[-2]


def test_rewriting_a_raw_file_rebuilds_and_rebuild_forces(tmp_path):
    raw, cache, log = tmp_path / "raw", tmp_path / "cache", []
    raw.mkdir()
    path = raw / "DEU_A-1_1_T-1.xml"
    path.write_text(SCENARIO)
    _prepare(raw, cache, log)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    _prepare(raw, cache, log)
    assert "building" in log[-2] and len(list(cache.iterdir())) == 2
    _prepare(raw, cache, log, rebuild=True)
    assert any("rebuilding" in line for line in log) and len(find_datasets(sorted(cache.iterdir())[0])) == 1


def test_sources_without_raw_files_keep_their_key(tmp_path):
    """Simulated towns read no raw files: their cache folders (and minutes of SUMO) stay valid."""
    spec = {"_target_": "x.Sim", "seed": 1, "nested": [{"root": str(tmp_path / "absent")}]}
    assert raw_roots(spec) == []
    assert split_cache_key(spec, []) == split_cache_key(spec)
    assert raw_roots({"a": {"map_root": str(tmp_path)}}) == [tmp_path]
