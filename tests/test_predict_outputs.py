"""``predict out=DIR`` never deletes what it did not write, and never writes outside ``out`` (issue 13, items 1-2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig

from trailtr_pl.config import CONF_DIR
from trailtr_pl.errors import OutputTargetError
from trailtr_pl.format import DatasetMeta, Lane, make_trails, write_dataset
from trailtr_pl.mapping.store import check_map_target, output_names, safe_component


def _road(path: Path, name: str = "road", offset: float = 0.0) -> Path:
    """Six vehicles each way along a 60 m two-lane road."""
    ids, t, x, y = [], [], [], []
    for k in range(12):
        xs = np.arange(0.0, 60.0, 1.0)
        forward = k % 2 == 0
        ids += [f"v{k:02d}"] * len(xs)
        t += list(np.arange(len(xs)) * 0.1)
        x += list(offset + (xs if forward else xs[::-1]))
        y += [0.0 if forward else 3.5] * len(xs)
    lanes = [Lane("e", "lane", np.array([[offset, 0.0], [offset + 59.0, 0.0]]))]
    return write_dataset(path, DatasetMeta(name=name), make_trails(trail_id=ids, t=t, x=x, y=y, width=1.8), lanes)


def _predict(tmp_path: Path, *overrides: str):
    from trailtr_pl import predict

    GlobalHydra.instance().clear()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("predict", overrides=["model=rule_based", "dataset=folder", "progress=false", "block_m=60",
                                            f"paths.log_dir={tmp_path / 'logs'}", "logger=none", *overrides],
                      return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    try:
        return predict.run(cfg)
    finally:
        GlobalHydra.instance().clear()


def test_an_unrelated_folder_is_refused_and_kept(tmp_path):
    data = _road(tmp_path / "road")
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputTargetError, match="not a map written by trailtr_pl.predict"):
        _predict(tmp_path, f"dataset.path={data}", f"out={precious}")
    assert (precious / "thesis.tex").read_text() == "years of work"


def test_a_regular_file_is_refused_and_kept(tmp_path):
    data = _road(tmp_path / "road")
    target = tmp_path / "notes.txt"
    target.write_text("keep me")
    with pytest.raises(OutputTargetError, match="not a folder"):
        _predict(tmp_path, f"dataset.path={data}", f"out={target}")
    assert target.read_text() == "keep me"


@pytest.mark.parametrize("where", ["same", "inside"])
def test_out_on_the_input_dataset_is_refused(tmp_path, where):
    data = _road(tmp_path / "road")
    before = sorted(p.name for p in data.iterdir())
    out = data if where == "same" else data / "map"
    with pytest.raises(OutputTargetError, match="overlaps the input dataset"):
        _predict(tmp_path, f"dataset.path={data}", f"out={out}")
    assert sorted(p.name for p in data.iterdir()) == before


def test_an_earlier_map_is_replaced(tmp_path):
    data = _road(tmp_path / "road")
    out = tmp_path / "map"
    [first] = _predict(tmp_path, f"dataset.path={data}", f"out={out}")
    (out / "stale.txt").write_text("from an earlier run")
    [second] = _predict(tmp_path, f"dataset.path={data}", f"out={out}")
    assert second["lanes"] == first["lanes"] and not (out / "stale.txt").exists()


def test_missing_out_is_refused_before_any_work(tmp_path):
    """Without ``out=`` the command stops at once with one line naming the key (exit code 2)."""
    command = [sys.executable, "-m", "trailtr_pl.predict", "model=rule_based", "dataset=folder",
               f"dataset.path={tmp_path / 'nowhere'}", f"hydra.run.dir={tmp_path / 'run'}", "logger=none"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert "error: out: missing" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize("name", ["/tmp/abs/path", "../../escape", "..", ".hidden", "a/b\\c", ""])
def test_names_become_one_safe_component(name):
    safe = safe_component(name)
    assert safe and "/" not in safe and "\\" not in safe and not safe.startswith(".")
    assert Path("out", safe).resolve().parent == Path("out").resolve()


def test_colliding_names_are_disambiguated_stably(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    names = output_names(["x", "x", "y"], [a, b, c])
    assert len(set(names)) == 3 and names[2] == "y"
    assert output_names(["x", "x"], [a, b]) == names[:2]  # the suffix depends on the folder, not on the others


def test_several_datasets_stay_inside_out(tmp_path):
    """A dataset named like an absolute path or with ``..``, and two datasets with one name: all inside out."""
    root = tmp_path / "fleet"
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "data.txt").write_text("not yours")
    _road(root / "one", name=str(victim))
    _road(root / "two", name="../../victim", offset=100.0)
    _road(root / "three", name="same", offset=200.0)
    _road(root / "four", name="same", offset=300.0)
    out = tmp_path / "maps"
    summaries = _predict(tmp_path, f"dataset.path={root}", f"out={out}")
    assert len(summaries) == 4
    maps = sorted(p for p in out.iterdir() if not p.name.startswith("."))
    assert len(maps) == 4 and all((p / "tiles.json").is_file() for p in maps)
    assert (victim / "data.txt").read_text() == "not yours" and sorted(victim.iterdir()) == [victim / "data.txt"]
    assert sum(p.name.startswith("same-") for p in maps) == 2


def test_check_map_target_accepts_empty_and_missing_folders(tmp_path):
    (tmp_path / "empty").mkdir()
    assert check_map_target(tmp_path / "empty") == tmp_path / "empty"
    assert check_map_target(tmp_path / "new") == tmp_path / "new"
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "tiles.json").write_text(json.dumps({"settings": {"format": "something-else"}}))
    with pytest.raises(OutputTargetError):
        check_map_target(fake)


def test_update_from_a_missing_map_says_it_rebuilds(tmp_path, capsys):
    data = _road(tmp_path / "road")
    _predict(tmp_path, f"dataset.path={data}", f"out={tmp_path / 'map'}", f"update={tmp_path / 'nowhere'}")
    assert f"update={tmp_path / 'nowhere'} does not exist: building the whole map" in capsys.readouterr().out
