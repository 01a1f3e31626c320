"""PNG of a whole map: lanes (blue) and connectors (orange) over the log trail density."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from trailtr_pl.format import Lane


def render_map(lanes: Sequence[Lane], trail_xy: np.ndarray, path: str | Path, *, weights: np.ndarray | None = None,
               cell_m: float = 1.0, max_cells: int = 3000) -> None:
    """Draw ``lanes`` over a histogram of (P, 2) trail points (with optional (P,) weights), save a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xy = np.asarray(trail_xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        xy = np.concatenate([lane.points for lane in lanes]) if lanes else np.zeros((1, 2))
        weights = np.zeros(len(xy))
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    # A city-sized area would need a huge raster at 1 m; coarser cells keep the image bounded.
    cell = max(cell_m, float((hi - lo).max()) / max_cells)
    bins = np.maximum(1, np.ceil((hi - lo) / cell).astype(int))
    density, xe, ye = np.histogram2d(xy[:, 0], xy[:, 1], bins=bins, range=[[lo[0], hi[0]], [lo[1], hi[1]]],
                                         weights=weights)
    aspect = (hi[1] - lo[1] + 1) / (hi[0] - lo[0] + 1)
    fig, ax = plt.subplots(figsize=(12, max(3.0, 12 * aspect)))
    ax.imshow(np.log1p(density.T), origin="lower", extent=(xe[0], xe[-1], ye[0], ye[-1]), cmap="Greys")
    for lane in lanes:
        p = lane.points
        colour = "tab:orange" if lane.kind == "connector" else "tab:blue"
        ax.plot(p[:, 0], p[:, 1], color=colour, linewidth=1.0)
        if len(p) >= 2:
            ax.annotate("", xy=p[-1], xytext=p[-2], arrowprops={"arrowstyle": "->", "color": colour, "lw": 0.8})
    ax.set_aspect("equal")
    ax.set_title(f"{len(lanes)} lanes")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
