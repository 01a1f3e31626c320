"""The learning-curve benchmark's pieces: CPU accounting over loader workers, and its table."""

from __future__ import annotations

import multiprocessing as mp
import time

from trailtr_pl.bench.cpu_time import cpu_seconds
from trailtr_pl.bench.learning import format_table


def _spin(seconds: float) -> None:
    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


def _spin_then_wait(seconds: float, spun, release) -> None:
    _spin(seconds)
    spun.set()
    release.wait(300)


def test_cpu_seconds_count_live_children():
    # A loader worker stays alive for the whole run: its CPU time must count while it lives.
    context = mp.get_context("fork")
    spun, release = context.Event(), context.Event()
    before = cpu_seconds()
    child = context.Process(target=_spin_then_wait, args=(0.2, spun, release))
    child.start()
    try:
        assert spun.wait(300)  # generous: a loaded CI machine may starve the child for a while
        assert cpu_seconds() - before >= 0.18
    finally:
        release.set()
        child.join()


def test_table_has_one_row_per_validation_and_the_baseline():
    rows = [{"step": 400, "wall_s": 200.0, "cpu_s": 390.0, "AP": 10.0, "AP@0.5": 2.0},
            {"step": 800, "wall_s": 400.0, "cpu_s": 780.0, "AP": 20.0, "AP@0.5": 5.0}]
    table = format_table(rows, {"AP": 27.9}).splitlines()
    assert len(table) == 2 + 2 + 1
    assert table[2].startswith("| 400 | 200 | 390 | 10.0 | 2.0 |")
    assert table[-1].startswith("| rule-based |  |  | 27.9 |")


def test_bench_train_without_an_experiment_lets_the_paper_profile_pick_its_model(compose_cfg):
    # `bench train --experiment quickstart profile=paper` once measured TrailTR-small on the paper grid:
    # experiment=quickstart selects its own model, which the profile does not replace.
    from trailtr_pl.bench.train import bench_overrides

    paper = compose_cfg(bench_overrides("none", ["profile=paper", "trainer=cpu"]))
    assert (paper.model.net.backbone, paper.model.net.d_model, paper.model.net.num_layers) == ("resnet50", 256, 6)
    assert paper.data.resolution_m == 0.3
    quick = compose_cfg(bench_overrides("quickstart", []))
    assert quick.model.net.backbone == "resnet18" and quick.model.net.half_turn_ensemble
