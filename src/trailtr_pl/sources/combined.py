"""Several sources as one split (e.g. nuScenes geo train + nuPlan train, paper Table 1)."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol


class Source(Protocol):
    def build(self, out_dir: Path) -> list[dict[str, str]] | None: ...


class CombinedSource:
    """Builds each source into its own subfolder ``out_dir/<name>``; ``find_datasets`` then sees all.

    ``sources`` maps a subfolder name to a source, so that two sources writing the same location name
    (nuScenes and nuPlan both have a Boston) cannot overwrite each other.
    """

    def __init__(self, *, sources: dict[str, Source]) -> None:
        if not sources:
            raise ValueError("CombinedSource needs at least one source")
        self.sources = dict(sources)

    def build(self, out_dir: Path) -> list[dict[str, str]]:
        """Build every source; returns the recordings they skipped (see ``parallel.convert_recordings``)."""
        skipped: list[dict[str, str]] = []
        for name, source in self.sources.items():
            target = Path(out_dir) / name
            target.mkdir(parents=True, exist_ok=True)
            skipped += source.build(target) or []
        return skipped
