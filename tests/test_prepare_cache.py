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


def test_simulated_sources_key_on_the_simulator_version(monkeypatch, tmp_path):
    """SUMO releases drive the same town and seed differently (1.28.0 and 1.29.0 give sim_organic's validation
    town 1,421 and 1,433 trails), so a cache built by another SUMO must not be reused; real data keeps its key."""
    import importlib.metadata

    from trailtr_pl.dataset_cache import simulator_versions, split_cache_dir

    monkeypatch.delenv("SUMO_HOME", raising=False)

    town = {"_target_": "trailtr_pl.sim.source.SimTownSource", "seed": 0}
    windows = {"_target_": "trailtr_pl.sources.windows.RecordingWindowsSource", "source": town, "seconds": 15.0}
    real = {"_target_": "trailtr_pl.sources.av2.Av2Source", "root": str(tmp_path / "absent")}
    installed = simulator_versions(town)
    assert set(installed) == {"eclipse-sumo", "sumo-data"} and simulator_versions(windows) == installed
    assert simulator_versions(real) == {} and simulator_versions({"path": str(tmp_path)}) == {}
    before = {name: split_cache_dir(tmp_path, name, "val", spec)
              for name, spec in (("town", town), ("windows", windows), ("real", real))}
    assert before["town"].name != f"town-val-{split_cache_key(town)}"  # the version is part of the key

    real_version = importlib.metadata.version
    monkeypatch.setattr(importlib.metadata, "version",
                        lambda package: "1.29.0" if package in ("eclipse-sumo", "sumo-data") else real_version(package))
    assert simulator_versions(town) == {"eclipse-sumo": "1.29.0", "sumo-data": "1.29.0"}
    after = {name: split_cache_dir(tmp_path, name, "val", spec)
             for name, spec in (("town", town), ("windows", windows), ("real", real))}
    assert after["town"] != before["town"] and after["windows"] != before["windows"]
    assert after["real"] == before["real"]
    (tmp_path / "sumo" / "bin").mkdir(parents=True)  # a SUMO of its own, which the simulation would run
    monkeypatch.setenv("SUMO_HOME", str(tmp_path / "sumo"))
    assert simulator_versions(town)["SUMO_HOME"] == str((tmp_path / "sumo").resolve())
    assert split_cache_dir(tmp_path, "town", "val", town) != after["town"]


def test_a_simulation_run_in_the_process_leaves_the_key_unchanged(monkeypatch, tmp_path):
    """``import sumo`` exports the wheel's SUMO_HOME; a key that read it changed within one process after
    the first town was simulated, and the next prepare call of the same run built the towns again."""
    import importlib.util

    from trailtr_pl.dataset_cache import _wheel_sumo_home, split_cache_dir

    wheel = Path(next(iter(importlib.util.find_spec("sumo").submodule_search_locations)))
    assert _wheel_sumo_home() == wheel.resolve() and (wheel / "bin").is_dir()
    monkeypatch.delenv("SUMO_HOME", raising=False)
    town = {"_target_": "trailtr_pl.sim.source.SimTownSource", "seed": 0}
    before = split_cache_dir(tmp_path, "town", "val", town)
    monkeypatch.setenv("SUMO_HOME", str(wheel))  # what `import sumo` does, without changing this process for good
    assert split_cache_dir(tmp_path, "town", "val", town) == before
