"""LightningDataModule over trail dataset folders: augmented training tiles, fixed validation/test tiles.

Split folders are lists of paths, each a trail dataset folder or a folder of them (``find_datasets``).
With a ``prepare_fn`` (the ``prepare`` entry point's cache builder, returning ``{"train": [...], "val":
[...], "test": [...]}``) the folders come from it instead: ``prepare_data`` calls it once on the main
process to build the cache; ``setup`` calls it again on every process to look the folders up, so it must
be idempotent (a cache hit after the first build).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path

import lightning as L
import numpy as np
from torch.utils.data import DataLoader, Dataset, Sampler

from trailtr_pl.data.collate import collate_tiles
from trailtr_pl.data.dataset import (
    GridTileDataset,
    PreparedTrails,
    RandomTileDataset,
    TargetSettings,
    prepare_trails,
    sample_seed,
)
from trailtr_pl.data.randomise import KEEP_SCALES, RecordingWindow, TrailRandomisation
from trailtr_pl.grid import GridSpec

_STAGE_SPLITS = {"fit": ("train", "val"), "validate": ("val",), "test": ("test",), "predict": ("test",)}


class EpochSampler(Sampler[int]):
    """Indices of one epoch that encode the epoch itself, so persistent workers need no update.

    ``epoch_offset=True`` (random tiles): ``epoch * size + i`` for i in order. Otherwise ``0 .. size-1``,
    shuffled per epoch with ``seed`` when ``shuffle``. Lightning calls ``set_epoch`` before each epoch.
    """

    def __init__(self, size: int, *, epoch_offset: bool, shuffle: bool = False, seed: int = 0) -> None:
        self.size, self.epoch_offset, self.shuffle, self.seed = size, epoch_offset, shuffle, seed
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return self.size

    def __iter__(self) -> Iterator[int]:
        if self.epoch_offset:
            return iter(range(self.epoch * self.size, (self.epoch + 1) * self.size))
        if self.shuffle:
            order = np.random.default_rng(sample_seed(self.seed, self.epoch)).permutation(self.size)
            return iter(order.tolist())
        return iter(range(self.size))


class TrailDataModule(L.LightningDataModule):
    def __init__(
        self,
        *,
        grid: GridSpec,
        train_dirs: Sequence[str | Path] = (),
        val_dirs: Sequence[str | Path] = (),
        test_dirs: Sequence[str | Path] = (),
        train_weights: Sequence[float] | None = None,
        prepare_fn: Callable[[], dict[str, list[Path]]] | None = None,
        augment: bool = True,
        keep_fraction: Sequence[float] = (0.3, 1.0),
        keep_fraction_scale: str = "uniform",
        trail_randomisation: Mapping[str, object] | TrailRandomisation | None = None,
        recording_window: Mapping[str, object] | RecordingWindow | None = None,
        tiles_per_epoch: int = 2000,
        val_stride_fraction: float = 1.0,
        rotate_eval_tiles: bool = False,
        min_support_fraction: float = 0.5,
        yaw_tolerance_deg: float = 30.0,
        support_min_speed_mps: float = 1.0,
        min_kept_support_fraction: float | None = None,
        max_paths: int = 200,
        batch_size: int = 8,
        num_workers: int = 0,
        persistent_workers: bool = False,
        pin_memory: bool = False,
        seed: int = 0,
    ) -> None:
        """Args (beyond the obvious):
            grid: tile size and resolution, the trail grid and the points per GT line (``GridSpec``).
            train_weights: one per ``train_dirs`` entry; the datasets found under an entry share its
                weight equally. Default: every dataset equally likely.
            augment: random rotated tiles with a random ``keep_fraction`` share of the trails; False
                trains on the fixed grid tiles (shuffled per epoch), as validation sees them.
            keep_fraction_scale: ``uniform`` or ``log`` (log-uniform in ``keep_fraction``: as many tiles
                keep 5-10 % of their trails as keep 50-100 %, for a range [0.05, 1]).
            trail_randomisation: the keys of ``randomise.TrailRandomisation`` (per-trail lateral offset and
                wander, turn cut, position jitter, yaw noise of the kept trails); None or all zero: off. Like
                ``keep_fraction``, it applies to augmented training tiles only, never to validation/test.
            recording_window: the keys of ``randomise.RecordingWindow``: a share of the augmented training
                tiles keeps only the segments of a short time window, as a few seconds of recording would
                give; None or probability 0: off.
            val_stride_fraction: stride of the validation/test tiling as a fraction of the tile size.
            rotate_eval_tiles: validation/test tiles turned by a random angle each (fixed by ``seed``)
                instead of aligned with the map's axes; the fixed training tiles (``augment=False``) stay
                aligned.
            speed_scale_mps: the speed channel is divided by this (1: m/s, the paper's channel).
            min_kept_support_fraction: augmented tiles drop GT lines with less than this share of their
                length in the kept trails' mask (None: the dataset-level support filter only).
        """
        super().__init__()
        self.dirs = {"train": [Path(p) for p in train_dirs], "val": [Path(p) for p in val_dirs],
                     "test": [Path(p) for p in test_dirs]}
        if train_weights is not None and len(train_weights) != len(self.dirs["train"]):
            raise ValueError(f"train_weights needs one weight per train_dirs entry, got {len(train_weights)} "
                             f"for {len(self.dirs['train'])}")
        self.train_weights = None if train_weights is None else [float(w) for w in train_weights]
        self.prepare_fn = prepare_fn
        if not isinstance(grid, GridSpec):
            raise TypeError(f"grid must be a GridSpec, got {type(grid).__name__}")
        self.grid = grid
        self.targets = TargetSettings(max_paths=max_paths,
                                      min_support_fraction=min_support_fraction, yaw_tolerance_deg=yaw_tolerance_deg,
                                      support_min_speed_mps=support_min_speed_mps,
                                      min_kept_support_fraction=min_kept_support_fraction)
        self.augment = augment
        self.keep_fraction = (float(keep_fraction[0]), float(keep_fraction[1]))
        if keep_fraction_scale not in KEEP_SCALES:
            raise ValueError(f"keep_fraction_scale must be one of {', '.join(KEEP_SCALES)}, got {keep_fraction_scale!r}")
        self.keep_fraction_scale = keep_fraction_scale
        self.trail_randomisation = TrailRandomisation.from_mapping(
            dict(trail_randomisation) if isinstance(trail_randomisation, Mapping) else trail_randomisation)
        self.recording_window = RecordingWindow.from_mapping(
            dict(recording_window) if isinstance(recording_window, Mapping) else recording_window)
        self.tiles_per_epoch = tiles_per_epoch
        self.val_stride_fraction = val_stride_fraction
        self.rotate_eval_tiles = bool(rotate_eval_tiles)
        self.loader_args = dict(batch_size=batch_size, num_workers=num_workers, pin_memory=pin_memory,
                                persistent_workers=persistent_workers and num_workers > 0)
        self.seed = seed
        self._prepared: dict[Path, PreparedTrails] = {}
        self.datasets: dict[str, Dataset] = {}

    @property
    def in_channels(self) -> int:
        return self.grid.channels

    def prepare_data(self) -> None:
        if self.prepare_fn is not None:
            self.prepare_fn()

    def setup(self, stage: str | None = None) -> None:
        if self.prepare_fn is not None:
            found = self.prepare_fn()
            self.dirs = {split: [Path(p) for p in found.get(split, [])] for split in ("train", "val", "test")}
        for split in _STAGE_SPLITS.get(stage, ("train", "val", "test")):
            if split not in self.datasets and self.dirs[split]:
                self.datasets[split] = self._build(split)

    def _sources(self, split: str) -> tuple[list[PreparedTrails], list[float]]:
        from trailtr_pl.format import find_datasets, read_dataset

        sources, weights = [], []
        entry_weights = self.train_weights if split == "train" and self.train_weights else [1.0] * len(self.dirs[split])
        for entry, weight in zip(self.dirs[split], entry_weights, strict=True):
            folders = find_datasets(entry)
            if not folders:
                raise FileNotFoundError(f"{split}: no trail dataset (meta.json) under {entry}")
            for folder in folders:
                if folder not in self._prepared:
                    self._prepared[folder] = prepare_trails(read_dataset(folder), min_speed_mps=self.grid.min_speed_mps,
                                                            targets=self.targets,
                                                            trail_interval_s=self.grid.trail_interval_s)
                sources.append(self._prepared[folder])
                weights.append(weight / len(folders) if self.train_weights else 1.0)
        return sources, weights

    def _build(self, split: str) -> Dataset:
        sources, weights = self._sources(split)
        common = dict(grid=self.grid, targets=self.targets)
        if split == "train" and self.augment:
            return RandomTileDataset(sources, tiles_per_epoch=self.tiles_per_epoch, weights=weights,
                                     keep_fraction=self.keep_fraction, keep_scale=self.keep_fraction_scale,
                                     randomise=self.trail_randomisation, window=self.recording_window,
                                     seed=self.seed, **common)
        evaluation = split != "train"
        return GridTileDataset(sources, stride_fraction=self.val_stride_fraction if evaluation else 1.0,
                               rotate=evaluation and self.rotate_eval_tiles, seed=self.seed, **common)

    def _loader(self, split: str, sampler: Sampler[int] | None) -> DataLoader:
        if split not in self.datasets:
            raise RuntimeError(f"no {split} data: give {split}_dirs (or a prepare_fn) and call setup first")
        return DataLoader(self.datasets[split], sampler=sampler, collate_fn=collate_tiles, **self.loader_args)

    def train_dataloader(self) -> DataLoader:
        dataset = self.datasets.get("train")
        size = len(dataset) if dataset is not None else 0
        sampler = EpochSampler(size, epoch_offset=self.augment, shuffle=True, seed=self.seed)
        return self._loader("train", sampler)

    def val_dataloader(self) -> DataLoader | list:
        # No validation folders: an empty list, which Lightning takes as "no validation".
        return self._loader("val", None) if "val" in self.datasets or self.dirs["val"] else []

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", None)
