"""Running a converter over recordings, one at a time per worker, with a progress line."""

from __future__ import annotations

import multiprocessing
import sys
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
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


@dataclass(frozen=True)
class Skipped:
    """A recording a converter could not use: its raw file or folder, and why."""

    recording: str
    reason: str

    def as_dict(self) -> dict[str, str]:
        return {"recording": self.recording, "reason": self.reason}


def attempt(action: Callable[[], Result], recording: str) -> Result | Skipped:
    """``action()``, or the ``Skipped`` naming ``recording`` when its raw data proves unusable: a
    ``RawDataError`` (it names the raw file at fault), or converted data failing validation."""
    from trailtr_pl.format import TrailFormatError
    from trailtr_pl.sources.errors import RawDataError

    try:
        return action()
    except RawDataError as error:
        return Skipped(recording=recording, reason=str(error))
    except TrailFormatError as error:  # names the staging copy; say which raw recording it came from
        return Skipped(recording=recording, reason=f"its converted trails or lanes are invalid: {error}")


def convert_or_skip(convert: Callable[[Item], Result], source: Callable[[Item], object], item: Item) -> Result | Skipped:
    """``convert(item)``, or the ``Skipped`` named ``source(item)`` (see ``attempt``); picklable with
    ``functools.partial`` when ``convert`` and ``source`` are module-level functions."""
    return attempt(lambda: convert(item), str(source(item)))


def _first(item: object) -> object:
    return item[0] if isinstance(item, tuple) else item


def iter_convert_recordings(convert: Callable[[Item], Result], items: Sequence[Item], skips: list[Skipped], *,
                            workers: int = 1, label: str = "converting", source: Callable[[Item], object] = _first,
                            mp_context: str | None = None) -> Iterator[tuple[Item, Result]]:
    """``(item, convert(item))`` of the items that convert, streamed as ``iter_recordings`` does; each
    item whose raw data is unusable is appended to ``skips`` instead (see ``convert_or_skip``). Call
    ``report_skips`` at the end."""
    outcomes = iter_recordings(partial(convert_or_skip, convert, source), items, workers=workers, label=label,
                               mp_context=mp_context)
    for item, outcome in zip(items, outcomes, strict=True):
        if isinstance(outcome, Skipped):
            skips.append(outcome)
        else:
            yield item, outcome


def report_skips(skips: Sequence[Skipped], *, label: str, strict: bool, total: int, converted: int) -> None:
    """The one skip policy of the converters, once every recording was tried: print every skip; with
    ``strict`` any skip is an error (``RawDataError`` naming the first skipped recording and its reason),
    and so is a build where every one of the ``total`` recordings was skipped."""
    from trailtr_pl.sources.errors import RawDataError

    for skip in skips:
        print(f"[{label}] skipped {skip.recording}: {skip.reason}", file=sys.stderr, flush=True)
    if skips and (strict or not converted):
        why = "strict=true" if strict else "no recording could be converted"
        first = skips[0]
        reason = first.reason.removeprefix(f"{first.recording}: ")
        raise RawDataError(file=first.recording, message=f"{reason} [{len(skips)} of {total} "
                                                         f"recordings unusable; {why}]")
    if skips:
        print(f"[{label}] {converted} recordings converted, {len(skips)} skipped (listed in prepare.json; "
              f"strict=true makes a skip an error)", file=sys.stderr, flush=True)


def convert_recordings(convert: Callable[[Item], Result], items: Sequence[Item], *, workers: int = 1,
                       label: str = "converting", strict: bool = False,
                       source: Callable[[Item], object] = _first,
                       skipped: Sequence[Skipped] = ()) -> tuple[list[Result], list[Skipped]]:
    """The one skip policy of the converters: (results of the recordings that converted, those skipped).

    A recording whose raw data is unusable (``RawDataError``, or converted data failing validation) is
    skipped with its reason, named by ``source(item)`` (its raw file or folder; default: the item's first
    element); ``skipped`` adds recordings found unusable before conversion. Every skip is printed. With
    ``strict`` any skip is an error, and so is a build where every recording was skipped
    (``report_skips``). Streaming converters use ``iter_convert_recordings`` and ``report_skips``.
    """
    skips = list(skipped)
    results = [result for _, result in iter_convert_recordings(convert, items, skips, workers=workers, label=label,
                                                               source=source)]
    report_skips(skips, label=label, strict=strict, total=len(items) + len(skipped), converted=len(results))
    return results, skips
