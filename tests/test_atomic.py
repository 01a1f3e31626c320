"""atomic_directory: build in a hidden sibling, rename into place, never leave a half-written folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from trailtr_pl.atomic import atomic_directory


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def old_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "a.txt").write_bytes(b"old a")
    (folder / "b.txt").write_bytes(b"old b")
    return folder


@pytest.mark.parametrize("replace", [False, True])
def test_success_creates_target_with_parents(tmp_path: Path, replace: bool) -> None:
    target = tmp_path / "deep" / "er" / "out"
    with atomic_directory(target, replace=replace) as staging:
        assert staging.parent == target.parent
        assert staging.name.startswith(".out.tmp-")
        assert not target.exists()
        (staging / "x.txt").write_text("x")
    assert _contents(target) == {"x.txt": b"x"}
    assert [p.name for p in target.parent.iterdir()] == ["out"]


def test_replace_swaps_in_new_folder_and_drops_old_files(old_folder: Path) -> None:
    with atomic_directory(old_folder, replace=True) as staging:
        (staging / "a.txt").write_bytes(b"new a")
        assert _contents(old_folder) == {"a.txt": b"old a", "b.txt": b"old b"}
    assert _contents(old_folder) == {"a.txt": b"new a"}
    assert [p.name for p in old_folder.parent.iterdir()] == ["out"]


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_failure_mid_write_keeps_old_folder_and_no_temp(old_folder: Path, error: BaseException) -> None:
    before = _contents(old_folder)
    with pytest.raises(type(error)):
        with atomic_directory(old_folder, replace=True) as staging:
            (staging / "a.txt").write_bytes(b"half")
            raise error
    assert _contents(old_folder) == before
    assert [p.name for p in old_folder.parent.iterdir()] == ["out"]


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_failed_first_write_leaves_nothing(tmp_path: Path, error: BaseException) -> None:
    with pytest.raises(type(error)):
        with atomic_directory(tmp_path / "new", replace=False) as staging:
            (staging / "part.txt").write_text("part")
            raise error
    assert list(tmp_path.iterdir()) == []


def test_failed_final_rename_restores_old_folder(old_folder: Path, staging_rename_refused: None) -> None:
    before = _contents(old_folder)
    with pytest.raises(OSError, match="rename refused"):
        with atomic_directory(old_folder, replace=True) as staging:
            (staging / "a.txt").write_bytes(b"new a")
    assert _contents(old_folder) == before
    assert [p.name for p in old_folder.parent.iterdir()] == ["out"]


def test_without_replace_a_non_empty_target_is_not_overwritten(old_folder: Path) -> None:
    before = _contents(old_folder)
    with pytest.raises(OSError):
        with atomic_directory(old_folder, replace=False) as staging:
            (staging / "a.txt").write_bytes(b"new a")
    assert _contents(old_folder) == before
    assert [p.name for p in old_folder.parent.iterdir()] == ["out"]
