"""Every entry point turns a user error into one ``error:`` line and exit code 2 (issue 13, item 13)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from trailtr_pl.cli import user_errors
from trailtr_pl.errors import DatasetConfigError


def _run(module: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("case", ["missing", "file", "empty"])
def test_prepare_user_errors_are_one_line(tmp_path, case):
    """``python -m trailtr_pl.prepare``: its own DatasetConfigError is recognised although it runs as __main__."""
    path = tmp_path / "data"
    if case == "file":
        path.write_text("not a folder")
    elif case == "empty":
        path.mkdir()
    result = _run("trailtr_pl.prepare", "dataset=folder", f"dataset.path={path}", f"hydra.run.dir={tmp_path / 'run'}",
                  f"paths.cache_dir={tmp_path / 'cache'}", "logger=none")
    assert result.returncode == 2, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    [line] = [text for text in result.stderr.splitlines() if text.startswith("error:")]
    assert str(path) in line


def test_prepare_error_class_is_the_one_cli_knows():
    """The class lives in a leaf module, so ``__main__`` and ``trailtr_pl.prepare`` share it."""
    from trailtr_pl import prepare

    assert prepare.DatasetConfigError is DatasetConfigError and DatasetConfigError in user_errors()


@pytest.mark.parametrize("case", ["missing", "file", "no_lanes"])
def test_gt_summary_user_errors_are_one_line(tmp_path, capsys, case, tiny_town):
    from trailtr_pl.format import read_dataset, write_dataset
    from trailtr_pl.gt_summary import main

    path = tmp_path / "data"
    if case == "file":
        path.write_text("not a folder")
    elif case == "no_lanes":
        town = read_dataset(Path(tiny_town) / "town0")
        write_dataset(path, town.meta, town.trails)
    with pytest.raises(SystemExit) as exit_info:
        main([str(path)])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.startswith(f"error: {path}")


def test_help_describes_the_entry_point():
    """``--help`` used to open with "cli is powered by Hydra"."""
    result = _run("trailtr_pl.predict", "--help")
    assert result.returncode == 0
    first, second = result.stdout.splitlines()[:2]
    assert first == "== python -m trailtr_pl.predict ==" and "whole-area driving map" in second
    assert "powered by Hydra" not in first
