"""Write a whole folder atomically: build it in a hidden sibling, then rename it into place.

```python
with atomic_directory(out_dir, replace=True) as staging:
    (staging / "data.bin").write_bytes(...)
# out_dir now holds exactly what was written to staging
```

The folder is built in ``.<name>.tmp-<pid>-<hex>`` next to ``target`` (same file system, so the final
rename is atomic). If the body raises anything (KeyboardInterrupt included), the temporary folder is
deleted and ``target`` is left as it was. Hidden names keep both the temporary folder and a retired
previous one (``.<name>.old-<pid>-<hex>``) out of folder searches that skip dot-folders (see
``find_datasets``), so an interrupted write never leaves a half-written folder that looks complete.

A process killed outright (SIGKILL, power loss) runs no cleanup, so each write first removes the stale
staging folders of the same target: those whose process (the pid in the name) is gone. A stale retired
folder is the only copy of the previous ``target`` if the kill came between the two renames, so it is
renamed back when ``target`` is missing, and removed only when ``target`` exists. ``scratch_directory``
gives other temporary folders (segment stores, SUMO work folders) the same naming and cleanup.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

_STARTED = time.time()  # about when this process started
# A pid-less name (older versions of this code, tempfile's) tells nothing about its writer: it counts as
# stale only when untouched for this long before this process started.
LEGACY_STALE_S = 24 * 3600.0
_OWNER = re.compile(r"^(\d+)-[0-9a-f]+$")


def _owner_alive(suffix: str, path: Path) -> bool:
    """Whether the process that named a staging folder ``<prefix><suffix>`` may still be using it."""
    match = _OWNER.match(suffix)
    if match is None:
        return path.stat().st_mtime >= _STARTED - LEGACY_STALE_S
    pid = int(match.group(1))
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's live process
    proc = Path(f"/proc/{pid}")
    # a live pid that started after the folder was last touched is a reused pid, not the writer
    return not (proc.exists() and proc.stat().st_ctime > path.stat().st_mtime + 1)


def stale_siblings(parent: Path, prefix: str) -> list[Path]:
    """Entries of ``parent`` named ``<prefix><pid>-<hex>`` whose process is gone (or pid-less ones untouched
    for ``LEGACY_STALE_S``)."""
    if not parent.is_dir():
        return []
    stale = []
    for path in sorted(parent.iterdir()):
        if path.name.startswith(prefix):
            try:
                if not _owner_alive(path.name[len(prefix):], path):
                    stale.append(path)
            except FileNotFoundError:  # removed meanwhile by its owner
                continue
    return stale


def remove_stale_staging(target: Path) -> list[Path]:
    """Remove the stale ``.tmp-`` folders of ``target``; restore a stale ``.old-`` one if ``target`` is gone."""
    removed = []
    for path in stale_siblings(target.parent, f".{target.name}.tmp-"):
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    for path in stale_siblings(target.parent, f".{target.name}.old-"):
        if not target.exists():
            path.rename(target)  # the kill came between the two renames: this is the previous target
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def _unique(parent: Path, prefix: str) -> Path:
    return parent / f"{prefix}{os.getpid()}-{secrets.token_hex(4)}"


@contextmanager
def scratch_directory(parent: str | Path, prefix: str) -> Iterator[Path]:
    """A fresh folder ``parent/<prefix><pid>-<hex>``, removed however the block ends.

    Stale folders of the same prefix (their process is gone) are removed first.
    """
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    for path in stale_siblings(parent, prefix):
        shutil.rmtree(path, ignore_errors=True)
    folder = _unique(parent, prefix)
    folder.mkdir()
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@contextmanager
def atomic_directory(target: str | Path, *, replace: bool) -> Iterator[Path]:
    """Yield a fresh temporary sibling of ``target``; on success rename it to ``target``.

    Args:
        target: the folder to create (its parents are created if missing).
        replace: if True, an existing ``target`` is renamed aside first, restored if the final rename
            fails, and deleted only once the new folder is in place. If False, the temporary folder is
            simply renamed onto ``target``, which fails if ``target`` is a file or a non-empty folder
            (callers check for an existing ``target`` before building).

    The temporary folder is removed however the block ends; callers keep their own checks of whether
    ``target`` may be written at all.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(target)
    staging = _unique(target.parent, f".{target.name}.tmp-")
    staging.mkdir()
    try:
        yield staging
        if replace:
            _swap_in(staging, target)
        else:
            staging.rename(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _swap_in(staging: Path, target: Path) -> None:
    """Rename ``staging`` to ``target``; a previous ``target`` is set aside first and restored on failure."""
    if not target.exists():
        staging.rename(target)
        return
    retired = _unique(target.parent, f".{target.name}.old-")
    target.rename(retired)
    try:
        staging.rename(target)
    except BaseException:
        retired.rename(target)
        raise
    shutil.rmtree(retired, ignore_errors=True)
