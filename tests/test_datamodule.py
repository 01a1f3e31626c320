from __future__ import annotations

import lightning as L
import numpy as np
import pytest
import torch

from trailtr_pl.data.datamodule import EpochSampler, TrailDataModule
from trailtr_pl.grid import GridSpec
from trailtr_pl.synthetic import road_grid_dataset

format_module = pytest.importorskip("trailtr_pl.format", reason="trailtr_pl.format is not in yet")

SMALL = dict(grid=GridSpec(tile_width_m=30.0, tile_height_m=15.0, resolution_m=0.5, bins=4, sigma=1.0))


@pytest.fixture(scope="module")
def town_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("towns")
    for k in range(2):
        meta, trails, lanes = road_grid_dataset(np.random.default_rng(k), blocks=2, block_m=60.0, trails=20, dt=0.2,
                                                name=f"town{k}")
        format_module.write_dataset(root / f"town{k}", meta, trails, lanes)
    return root


def seeds(loader) -> list[int]:
    return [m["seed"] for batch in loader for m in batch["meta"]]


def test_one_epoch_with_two_workers_matches_a_single_process(town_root):
    def module(workers: int) -> TrailDataModule:
        dm = TrailDataModule(train_dirs=[town_root], val_dirs=[town_root / "town1"], tiles_per_epoch=10, batch_size=4,
                             num_workers=workers, seed=5, **SMALL)
        dm.setup("fit")
        return dm

    parallel, serial = module(2), module(0)
    batches = list(parallel.train_dataloader())
    reference = list(serial.train_dataloader())
    assert [b["grid"].shape[0] for b in batches] == [4, 4, 2]
    for a, b in zip(batches, reference, strict=True):
        assert a["grid"].shape[1:] == (5, 30, 60) and a["mask"].shape[1:] == (30, 60)
        assert torch.equal(a["grid"], b["grid"]) and torch.equal(a["tile_pose"], b["tile_pose"])
        assert len(a["gt_points"]) == len(a["targets"]) == a["grid"].shape[0]
        assert all(torch.equal(x, y) for x, y in zip(a["gt_points_norm"], b["gt_points_norm"], strict=True))
    assert {m["dataset"] for b in batches for m in b["meta"]} <= {"town0", "town1"}
    val = list(parallel.val_dataloader())
    assert {m["dataset"] for b in val for m in b["meta"]} == {"town1"}
    assert parallel.in_channels == 5


class _RecordSeeds(L.LightningModule):
    def __init__(self) -> None:
        super().__init__()
        self.weight = torch.nn.Parameter(torch.zeros(1))
        self.seen: list[tuple[int, int]] = []

    def training_step(self, batch, batch_idx):
        self.seen += [(self.current_epoch, m["epoch"]) for m in batch["meta"]]
        return (self.weight * batch["grid"].mean()).sum()

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.0)


def test_trainer_advances_the_epoch_of_persistent_workers(town_root):
    dm = TrailDataModule(train_dirs=[town_root], tiles_per_epoch=4, batch_size=2, num_workers=2,
                         persistent_workers=True, **SMALL)
    model = _RecordSeeds()
    trainer = L.Trainer(max_epochs=2, accelerator="cpu", logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, limit_val_batches=0)
    trainer.fit(model, datamodule=dm)
    assert model.seen == [(0, 0)] * 4 + [(1, 1)] * 4


def test_weights_and_prepare_hook(town_root):
    calls = []

    def prepare() -> dict:
        calls.append(1)
        return {"train": [town_root / "town0"], "val": [town_root / "town1"]}

    dm = TrailDataModule(prepare_fn=prepare, tiles_per_epoch=6, **SMALL)
    dm.prepare_data()
    dm.setup("fit")
    assert len(calls) == 2
    assert {m["dataset"] for b in dm.train_dataloader() for m in b["meta"]} == {"town0"}
    with pytest.raises(ValueError):
        TrailDataModule(train_dirs=[town_root], train_weights=[1.0, 2.0], **SMALL)
    weighted = TrailDataModule(train_dirs=[town_root / "town0", town_root / "town1"], train_weights=[0.0, 1.0],
                               tiles_per_epoch=6, **SMALL)
    weighted.setup("fit")
    assert {m["dataset"] for b in weighted.train_dataloader() for m in b["meta"]} == {"town1"}


def test_fixed_tiles_without_augmentation_are_reshuffled_per_epoch(town_root):
    dm = TrailDataModule(train_dirs=[town_root], augment=False, **SMALL)
    dm.setup("fit")
    loader = dm.train_dataloader()
    first = [m["tile_index"] for b in loader for m in b["meta"]]
    loader.sampler.set_epoch(1)
    second = [m["tile_index"] for b in loader for m in b["meta"]]
    assert sorted(first) == sorted(second) == list(range(len(dm.datasets["train"])))
    assert first != second


def test_epoch_sampler_indices():
    sampler = EpochSampler(3, epoch_offset=True)
    sampler.set_epoch(2)
    assert list(sampler) == [6, 7, 8]
    assert sorted(EpochSampler(5, epoch_offset=False, shuffle=True, seed=1)) == [0, 1, 2, 3, 4]


def test_rotated_evaluation_tiles_leave_fixed_training_tiles_aligned(town_root):
    dm = TrailDataModule(train_dirs=[town_root / "town0"], val_dirs=[town_root / "town1"], augment=False,
                         rotate_eval_tiles=True, batch_size=4, **SMALL)
    dm.setup("fit")
    train_poses = torch.cat([b["tile_pose"] for b in dm.train_dataloader()])
    val_poses = torch.cat([b["tile_pose"] for b in dm.val_dataloader()])
    assert torch.all(train_poses[:, 2] == 0.0)
    assert torch.all(val_poses[:, 2] != 0.0)
