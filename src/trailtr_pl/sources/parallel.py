"""Running a converter over recordings, one at a time per worker, with a progress line."""

from __future__ import annotations

import multiprocessing
import sys
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")


def map_recordings(
    convert: Callable[[Item], Result], items: Sequence[Item], *, workers: int = 1, label: str = "converting"
) -> list[Result]:
    """``convert`` applied to every item, results in input order (``iter_recordings``, collected).

    With ``workers > 1`` the items are spread over a process pool; ``convert`` must then be a picklable
    module-level function. Only one recording's raw data is held per worker at a time, which bounds
    memory; a progress line on stderr counts finished recordings.
    """
    return list(iter_recordings(convert, items, workers=workers, label=label))


def iter_recordings(
    convert: Callable[[Item], Result], items: Sequence[Item], *, workers: int = 1, label: str = "converting",
    mp_context: str | None = None,
) -> Iterator[Result]:
    """``convert`` applied to every item, yielded in input order as soon as each is ready.

    Unlike ``map_recordings`` the results are not collected: the caller writes each one out, and at most
    ``2 * workers`` converted recordings wait in memory, so a whole release streams through.
    ``mp_context="fork"`` lets workers share data the parent loaded before the pool starts.
    """
    total = len(items)

    def report(done: int) -> None:
        end = "\n" if done == total else "\r"
        print(f"{label}: {done}/{total} recordings", end=end, file=sys.stderr, flush=True)

    if workers <= 1 or total <= 1:
        for done, item in enumerate(items, start=1):
            yield convert(item)
            report(done)
        return
    context = multiprocessing.get_context(mp_context) if mp_context else None
    with ProcessPoolExecutor(max_workers=min(workers, total), mp_context=context) as pool:
        pending: deque = deque()
        upcoming = iter(items)
        for item in upcoming:
            pending.append(pool.submit(convert, item))
            if len(pending) >= 2 * workers:
                break
        done = 0
        while pending:
            result = pending.popleft().result()
            for item in upcoming:
                pending.append(pool.submit(convert, item))
                break
            done += 1
            report(done)
            yield result
