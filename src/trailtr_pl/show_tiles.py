"""Look at tiles: ``python -m trailtr_pl.show_tiles dataset=NAME n=8 [split=train|val|test] [bins=6 ...]``.

Writes one PNG per tile in the style of the paper's figures 3/4: the summed trail density with the
ground-truth paths (arrows point in the driving direction), every direction channel, and the speed
channel. Images use the tile frame (x right, y up, ``origin="lower"``), metres on the axes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from trailtr_pl.data.raster import bin_upper_edges  # noqa: E402
from trailtr_pl.visualise import draw_lines  # noqa: E402


def _bin_label(j: int, bins: int) -> str:
    upper = np.degrees(bin_upper_edges(bins))
    lower = -180.0 if j == 0 else upper[j - 1]
    return f"bin {j}: ({lower:.0f}°, {upper[j]:.0f}°]"


def render_tile(sample: dict[str, Any], *, bins: int, resolution_m: float, speed_channel: bool = True,
                title: str | None = None) -> Figure:
    """Figure of one sample dict (``trailtr_pl.data.dataset``): density + GT, direction channels, speed."""
    grid = np.asarray(sample["grid"], dtype=np.float32)
    height, width = grid.shape[1:]
    extent = (-width * resolution_m / 2, width * resolution_m / 2, -height * resolution_m / 2, height * resolution_m / 2)
    panels = bins + int(speed_channel)
    cols = min(4, panels)
    rows = 2 + int(np.ceil(panels / cols))
    fig = plt.figure(figsize=(3.2 * cols, 1.7 * rows + 0.6), layout="constrained")
    spec = fig.add_gridspec(rows, cols)

    main = fig.add_subplot(spec[:2, :])
    density = grid[:bins].sum(axis=0)
    main.imshow(density, origin="lower", extent=extent, cmap="gray_r", interpolation="nearest")
    gt = np.asarray(sample["gt_points"])
    draw_lines(main, gt, color="tab:red")
    pose = np.asarray(sample["tile_pose"], dtype=np.float64)
    meta = sample.get("meta", {})
    main.set_title(title or f"{meta.get('dataset', '')} tile {meta.get('tile_index', '')}: summed density, "
                            f"{len(gt)} GT paths{' (truncated)' if sample.get('gt_truncated') else ''}; "
                            f"centre ({pose[0]:.1f}, {pose[1]:.1f}) m, theta {np.degrees(pose[2]):.0f}°", fontsize=9)
    main.set_xlabel("tile x [m]")
    main.set_ylabel("tile y [m]")

    vmax = max(float(grid[:bins].max()), 1e-6)
    for j in range(panels):
        ax = fig.add_subplot(spec[2 + j // cols, j % cols])
        is_speed = j == bins
        image = ax.imshow(grid[j], origin="lower", extent=extent, interpolation="nearest",
                          cmap="viridis" if is_speed else "magma", vmin=0, vmax=None if is_speed else vmax)
        ax.set_title("speed [m/s]" if is_speed else _bin_label(j, bins), fontsize=8)
        ax.tick_params(labelsize=6)
        if is_speed:
            fig.colorbar(image, ax=ax, shrink=0.8)
        else:
            # A compass arrow for the bin's middle direction, to check channels against the trails.
            middle = bin_upper_edges(bins)[j] - np.pi / bins
            span = extent[1] * 0.15
            ax.annotate("", xy=(extent[0] + span * (1.2 + np.cos(middle)), extent[3] * 0.6 + span * np.sin(middle)),
                        xytext=(extent[0] + span * 1.2, extent[3] * 0.6),
                        arrowprops=dict(arrowstyle="-|>", color="cyan", lw=1.5))
    return fig


def write_tile_pngs(dataset, indices: list[int], out: Path, *, bins: int, speed_channel: bool,
                    resolution_m: float, prefix: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for i in indices:
        sample = dataset[i]
        fig = render_tile(sample, bins=bins, speed_channel=speed_channel, resolution_m=resolution_m)
        path = out / f"{prefix}_{sample['meta']['dataset']}_{i:04d}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def show_tiles(cfg: Any) -> list[Path]:
    """Entry-point glue: the DataModule of a composed config -> PNGs of ``cfg.n`` tiles of ``cfg.split``."""
    from functools import partial

    from trailtr_pl.config import build_datamodule, grid_from_config
    from trailtr_pl.dataset_cache import prepare_from_config
    from trailtr_pl.settings import check_grid, check_loader, check_split, integer

    check_grid(cfg)
    check_loader(cfg)
    check_split(cfg)
    integer(cfg, "n", minimum=1)
    grid = grid_from_config(cfg)
    datamodule = build_datamodule(cfg, grid, prepare_fn=partial(prepare_from_config, cfg))
    datamodule.prepare_data()
    datamodule.setup("fit" if cfg.split in ("train", "val") else "test")
    dataset = datamodule.datasets[cfg.split]
    if cfg.split == "train" and cfg.data.augment:
        indices = list(range(min(cfg.n, len(dataset))))
    else:  # spread the picks over the whole fixed grid rather than its first corner
        indices = np.linspace(0, len(dataset) - 1, min(cfg.n, len(dataset))).round().astype(int).tolist()
    out = Path(cfg.paths.output_dir) / "tiles"
    written = write_tile_pngs(dataset, indices, out, bins=grid.bins, speed_channel=grid.speed_channel,
                              resolution_m=grid.resolution_m, prefix=cfg.split)
    print(f"[show_tiles] {len(written)} tiles of {cfg.dataset.name}/{cfg.split} written to {out}")
    return written


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("show_tiles", show_tiles)


if __name__ == "__main__":
    _main()
