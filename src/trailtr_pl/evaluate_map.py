"""Whole-map metric: ``python -m trailtr_pl.evaluate_map pred=DIR/lanes.geojson gt=DATASET_DIR``.

Prints a table of geometric and topological precision/recall/F1 (definitions in
``trailtr_pl.mapping.map_metric``) and writes them as json.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from trailtr_pl.mapping.map_score import metric_settings, score_map


def format_table(scores: dict[str, float], *, unmapped_m: float) -> str:
    def cell(value: float) -> str:
        return "  nan" if math.isnan(value) else f"{value:.3f}"

    return "\n".join([f"{'':<10} {'P':>6} {'R':>6} {'F1':>6}",
                      f"{'geometry':<10} {cell(scores['precision']):>6} {cell(scores['recall']):>6} "
                      f"{cell(scores['f1']):>6}",
                      f"{'topology':<10} {cell(scores['topo_precision']):>6} {cell(scores['topo_recall']):>6} "
                      f"{cell(scores['topo_f1']):>6}",
                      f"pred {scores['pred_km']:.3f} km / {int(scores['pred_lanes'])} lanes / "
                      f"{int(scores['pred_links'])} links; gt (recall) {scores['gt_km']:.3f} km / {int(scores['gt_lanes'])} "
                      f"lanes / {int(scores['gt_links'])} links",
                      f"pred beyond the GT map (over {unmapped_m:g} m from every GT lane) "
                      f"{scores['pred_km_unmapped']:.3f} km; precision without it {cell(scores['precision_mapped'])}"])


def run(cfg: Any) -> dict[str, float]:
    """``score_map`` of ``cfg.pred`` against ``cfg.gt``, printed and written as json."""
    scores = score_map(cfg.pred, cfg.gt, settings=metric_settings(cfg), supported_only=bool(cfg.supported_only),
                       min_support_fraction=float(cfg.min_support_fraction))
    print(format_table(scores, unmapped_m=float(cfg.unmapped_m)))
    out = Path(cfg.out) if cfg.out else Path(cfg.paths.output_dir) / "metrics.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({k: (None if math.isnan(v) else v) for k, v in scores.items()}, indent=1))
    print(f"metrics written to {out}")
    return scores


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("evaluate_map", run)


if __name__ == "__main__":
    _main()
