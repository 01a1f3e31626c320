"""Evaluate a checkpoint (or the rule-based baseline) on any dataset preset or trail-format folder.

    python -m trailtr_pl.evaluate ckpt=outputs/train/runs/<run>/checkpoints/last.ckpt dataset=sim_organic
    python -m trailtr_pl.evaluate ckpt=... dataset=folder dataset.path=/data/converted/av2
    python -m trailtr_pl.evaluate model=rule_based dataset=sim_organic

Prints plain, directed and masked Chamfer AP, writes ``metrics.json`` into the run folder and, with
``example_tiles=N``, PNGs of the N best and N worst tiles. The work is done in ``trailtr_pl.evaluation``
(``evaluate_split``, ``report_evaluation``), which ``bench learning`` calls too.
"""

from __future__ import annotations

from omegaconf import DictConfig

from trailtr_pl.evaluation import evaluate_split, report_evaluation


def evaluate(cfg: DictConfig) -> dict[str, float]:
    evaluation = evaluate_split(cfg)
    report_evaluation(cfg, evaluation)
    return evaluation.results


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("evaluate", evaluate)


if __name__ == "__main__":
    _main()
