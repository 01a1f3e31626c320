"""Matplotlib drawings of tiles with ground-truth and predicted centerlines (TensorBoard, evaluate, predict)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def draw_lines(ax, lines: np.ndarray, *, color: str, width: float = 1.2, alpha=1.0, arrows: bool = True) -> None:
    """Draw (N, m, 2) polylines in metres with an arrow on each showing the driving direction."""
    alphas = np.broadcast_to(np.asarray(alpha, dtype=float), (len(lines),))
    for line, a in zip(lines, alphas, strict=True):
        ax.plot(line[:, 0], line[:, 1], color=color, lw=width, alpha=a)
        if arrows and len(line) >= 2:
            mid = len(line) // 2
            start, end = line[max(mid - 1, 0)], line[mid]
            if np.linalg.norm(end - start) > 1e-6:
                ax.annotate("", xy=end, xytext=start, arrowprops={"arrowstyle": "->", "color": color, "alpha": a,
                                                                   "lw": width})


def draw_predictions(*, grid: np.ndarray, gt_lines: np.ndarray, pred_lines: np.ndarray,
                     tile_size_m: tuple[float, float], pred_scores: np.ndarray | None = None,
                     score_threshold: float = 0.3, title: str | None = None) -> Figure:
    """Trail density (sum of the direction channels) with GT in red and predictions in blue.

    Args:
        grid: (C, H, W) trail grid; the last channel is taken as speed when C > 1 and is not summed.
        gt_lines: (N, m, 2) tile metres. pred_lines: (Q, m, 2) tile metres. pred_scores: (Q,) or None.
        tile_size_m: (width, height) of the tile in metres (``GridSpec.tile_size_m``).
        score_threshold: predictions below it are not drawn (all are drawn without scores).
    """
    width, height = tile_size_m
    density = grid[:-1].sum(axis=0) if grid.shape[0] > 1 else grid[0]
    fig, ax = plt.subplots(figsize=(8, 4.4), dpi=100)
    ax.imshow(density, origin="lower", cmap="gray_r", extent=(-width / 2, width / 2, -height / 2, height / 2))
    draw_lines(ax, gt_lines, color="red", width=1.6)
    if pred_scores is None:
        keep, alpha = np.ones(len(pred_lines), dtype=bool), 1.0
    else:
        keep = pred_scores >= score_threshold
        alpha = np.clip(pred_scores[keep], 0.3, 1.0)
    draw_lines(ax, pred_lines[keep], color="tab:blue", width=1.0, alpha=alpha)
    ax.set_xlim(-width / 2, width / 2)
    ax.set_ylim(-height / 2, height / 2)
    ax.set_aspect("equal")
    ax.set_title(title or f"GT {len(gt_lines)} (red), predictions {int(keep.sum())} (blue)", fontsize=9)
    fig.tight_layout()
    return fig
