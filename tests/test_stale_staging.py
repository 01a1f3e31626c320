"""Killed writes leave no staging folders for ever: the next write of the same kind removes them (issue 13, item 6)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from trailtr_pl.atomic import atomic_directory, remove_stale_staging, scratch_directory


@pytest.fixture(scope="module")
def dead_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def test_next_write_removes_stale_staging_of_the_same_target(tmp_path, dead_pid):
    stale = tmp_path / f".out.tmp-{dead_pid}-0123abcd"
    live = tmp_path / f".out.tmp-{os.getppid()}-0123abcd"  # the parent (pytest's launcher) is alive
    other = tmp_path / f".another.tmp-{dead_pid}-0123abcd"  # another target's: not this write's business
    for folder in (stale, live, other):
        (folder / "part").mkdir(parents=True)
    with atomic_directory(tmp_path / "out", replace=True) as staging:
        (staging / "x").write_text("x")
    assert not stale.exists() and live.exists() and other.exists()
    assert (tmp_path / "out" / "x").read_text() == "x"


def test_stale_retired_folder_is_restored_when_the_target_is_gone(tmp_path, dead_pid):
    """Killed between the two renames of a replace: the retired folder is the only copy of the old target."""
    retired = tmp_path / f".out.old-{dead_pid}-0123abcd"
    retired.mkdir()
    (retired / "meta.json").write_text("{}")
    remove_stale_staging(tmp_path / "out")
    assert (tmp_path / "out" / "meta.json").exists() and not retired.exists()


def test_scratch_directory_removes_stale_ones_and_itself(tmp_path, dead_pid):
    stale = tmp_path / f"trailtr-sim-{dead_pid}-0123abcd"
    stale.mkdir()
    with scratch_directory(tmp_path, "trailtr-sim-") as scratch:
        assert scratch.name.startswith(f"trailtr-sim-{os.getpid()}-") and not stale.exists()
    assert not scratch.exists()


def test_sigterm_removes_the_temporary_folder_and_exits_143(tmp_path):
    """An entry point killed with SIGTERM runs its cleanup (it used to die with the folder left behind)."""
    script = textwrap.dedent(f"""
        import os, signal, time
        from trailtr_pl.atomic import scratch_directory
        from trailtr_pl.cli import exit_on_user_errors

        def task():
            with scratch_directory({str(tmp_path)!r}, ".map.segments-") as scratch:
                print(scratch, flush=True)
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(30)

        exit_on_user_errors(task)
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 143, result.stderr[-2000:]
    assert Path(result.stdout.strip()).name.startswith(".map.segments-")
    assert list(tmp_path.iterdir()) == []
    assert "error: interrupted by SIGTERM" in result.stderr and "Traceback" not in result.stderr
