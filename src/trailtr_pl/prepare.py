"""Build (or reuse) the trail datasets of a dataset preset: ``python -m trailtr_pl.prepare dataset=NAME``.

The cache itself (keys, atomic builds, split folders) is ``trailtr_pl.dataset_cache``; this module is
its entry point: it prepares every split and prints and writes their summary.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from trailtr_pl.dataset_cache import (  # noqa: F401  (re-exported: the cache's API under its old home)
    CACHE_VERSION,
    SPLITS,
    format_summary,
    prepare_dataset,
    prepare_from_config,
    raw_manifest,
    raw_roots,
    split_cache_dir,
    split_cache_key,
    summarise_split,
)
from trailtr_pl.errors import DatasetConfigError  # noqa: F401  (the one class cli.py knows, also under __main__)


def prepare(cfg: Any) -> dict[str, dict[str, Any]]:
    """Entry point: build or reuse every split, print the summary, write summary.json."""
    folders = prepare_from_config(cfg)
    summaries = {split: summarise_split(dirs) for split, dirs in folders.items()}
    print(format_summary(cfg.dataset.name, summaries))
    out = Path(cfg.paths.output_dir)
    (out / "summary.json").write_text(json.dumps(summaries, indent=2, default=str))
    print(f"summary written to {out / 'summary.json'}")
    sys.stdout.flush()
    return summaries


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("prepare", prepare)


if __name__ == "__main__":
    _main()
