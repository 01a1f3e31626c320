"""Hydra callback: summarise a multirun when it ends (``trailtr_pl.sweep_summary.write_summary``).

Wire it into a sweep config::

    hydra:
      callbacks:
        summarize:
          _target_: trailtr_pl.summarize_callback.SummarizeCallback
          latex: true
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from trailtr_pl.sweep_summary import write_summary

log = logging.getLogger(__name__)


class SummarizeCallback(Callback):
    """Writes the sweep's markdown table and AP plot after the last job.

    Args:
        out: markdown path; default ``sweeps/results/<sweep name>.md`` in the project.
        latex: also write the LaTeX table.
    """

    def __init__(self, *, out: str | None = None, latex: bool = False) -> None:
        self.out = Path(out) if out else None
        self.latex = latex

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        try:
            path = write_summary(sweep_dir, out=self.out, write_latex=self.latex)
        except Exception:  # noqa: BLE001 - the jobs' results are on disk; a failed summary must not hide them
            log.exception("could not summarise the sweep in %s (rerun: python -m trailtr_pl.summarize %s)",
                          sweep_dir, sweep_dir)
            return
        log.info("sweep summary written to %s", path)
