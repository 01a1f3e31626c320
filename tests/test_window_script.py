"""sweeps/window_19200.sh: the stage chain, its resume rules and the report, with ``python`` replaced by a
stub that records each command and leaves what a finished (or stopped) stage leaves."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "sweeps" / "window_19200.sh"

# A finished train run leaves checkpoints/last.ckpt and metrics.json; one stopped part-way (STOP_IN names
# its folder) only last.ckpt, and fails. prepare leaves the cache folder real_report then reads and names
# it as the real one does.
STUB = r"""#!/usr/bin/env bash
echo "$*" >> "$CALLS"
case "$2" in
  trailtr_pl.train)
    for arg in "$@"; do case "$arg" in hydra.run.dir=*) folder="${arg#hydra.run.dir=}";; esac; done
    mkdir -p "$folder/checkpoints" && touch "$folder/checkpoints/last.ckpt"
    if [[ -n "${STOP_IN:-}" && "$folder" == *"$STOP_IN" ]]; then exit 3; fi
    touch "$folder/metrics.json";;
  trailtr_pl.prepare)  # the first call builds, later ones find the cache (and a newer cache of other settings)
    folder=outputs/cache/sim_organic_short-val-0123456789
    if [[ -d "$folder" ]]; then
      echo "[prepare] sim_organic_short/val: using cache $folder"
      mkdir -p outputs/cache/sim_organic_short-val-fffffffff0
    else
      echo "[prepare] sim_organic_short/val: building trailtr_pl.sim.SimTownSource"
      mkdir -p "$folder" && echo "  built in 1.0 s -> $folder"
    fi;;
esac
"""

pytestmark = pytest.mark.skipif(shutil.which("bash") is None, reason="the script is a bash script")


def _run(
    repo: Path, *args: str, stop_in: str | None = None, stages: str | None = None, experiment: str | None = None,
    with_stdout: bool = False, soup_dataset: str | None = None,
) -> tuple[int, list[str], str]:
    """Run the script with ``args`` (default: seed 0); return its exit code, the python calls and stderr
    (stdout instead with ``with_stdout``)."""
    calls = repo / "calls.txt"
    calls.unlink(missing_ok=True)
    env = {**os.environ, "PATH": f"{repo / 'bin'}{os.pathsep}{os.environ['PATH']}", "CALLS": str(calls)}
    for name in ("WINDOW_STAGE_OVERRIDES", "WINDOW_STAGES", "WINDOW_EXPERIMENT", "WINDOW_SOUP_DATASET"):
        env.pop(name, None)
    if experiment is not None:
        env["WINDOW_EXPERIMENT"] = experiment
    if stop_in:
        env["STOP_IN"] = stop_in
    if soup_dataset is not None:
        env["WINDOW_SOUP_DATASET"] = soup_dataset
    if stages is not None:
        env["WINDOW_STAGES"] = stages
    command = ["bash", str(repo / "sweeps" / SCRIPT.name), *(args or ("0",))]
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    return (done.returncode, calls.read_text().splitlines() if calls.exists() else [],
            done.stdout if with_stdout else done.stderr)


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    (tmp_path / "sweeps").mkdir()
    shutil.copy(SCRIPT, tmp_path / "sweeps" / SCRIPT.name)
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "python").write_text(STUB)
    (tmp_path / "bin" / "python").chmod(0o755)
    (tmp_path / "conf" / "experiment").mkdir(parents=True)  # the script checks that the experiment exists
    for name in ("quickstart_window", "quickstart_coverage"):
        (tmp_path / "conf" / "experiment" / f"{name}.yaml").write_text("# @package _global_\n")
    (tmp_path / "conf" / "dataset").mkdir()  # and that the soup's other training set exists
    for name in ("sim_organic_plus_wide", "sim_organic_plus_wide_scenes"):
        (tmp_path / "conf" / "dataset" / f"{name}.yaml").write_text("name: x\n")
    return tmp_path


def test_stages_chain_resume_and_report(repo: Path) -> None:
    root = "outputs/window_19200/s0"
    length = "trainer.max_epochs=32 trainer.check_val_every_n_epoch=16"
    code, calls, _ = _run(repo, stop_in="stage2")  # the second stage is stopped part-way
    assert code == 3
    assert calls == [
        f"-m trailtr_pl.train experiment=quickstart_window {length} seed=0 hydra.run.dir={root}/stage1",
        f"-m trailtr_pl.train experiment=quickstart_window {length} seed=0 hydra.run.dir={root}/stage2 "
        f"module.lr=5.0e-4 module.warmup_steps=50 init_weights={root}/stage1/checkpoints/last.ckpt",
    ]

    code, calls, _ = _run(repo)  # run again: stage 1 is skipped, stage 2 resumes, stage 3 starts from it
    assert code == 0
    assert calls == [
        f"-m trailtr_pl.train experiment=quickstart_window {length} seed=0 hydra.run.dir={root}/stage2 "
        f"module.lr=5.0e-4 module.warmup_steps=50 ckpt_path=last",
        f"-m trailtr_pl.train experiment=quickstart_window {length} seed=1 hydra.run.dir={root}/stage3 "
        f"module.lr=5.0e-4 module.warmup_steps=50 init_weights={root}/stage2/checkpoints/last.ckpt",
        "-m trailtr_pl.prepare dataset=sim_organic_short",  # built: a second call names the cache
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        # the mean of stages 2 and 3, reported with stage 3 beside it
        f"-m trailtr_pl.average_checkpoints {root}/stage2/checkpoints/last.ckpt "
        f"{root}/stage3/checkpoints/last.ckpt --out {root}/mean_stage2_3.ckpt",
        f"-m trailtr_pl.real_report ckpt={root}/mean_stage2_3.ckpt reference_ckpt={root}/stage3/checkpoints/last.ckpt "
        "datasets=[av2,commonroad,outputs/cache/sim_organic_short-val-0123456789]",
    ]

    code, calls, stdout = _run(repo, with_stdout=True)  # everything finished and cached: lookup, mean, report
    assert code == 0 and calls == [
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        f"-m trailtr_pl.average_checkpoints {root}/stage2/checkpoints/last.ckpt "
        f"{root}/stage3/checkpoints/last.ckpt --out {root}/mean_stage2_3.ckpt",
        f"-m trailtr_pl.real_report ckpt={root}/mean_stage2_3.ckpt reference_ckpt={root}/stage3/checkpoints/last.ckpt "
        "datasets=[av2,commonroad,outputs/cache/sim_organic_short-val-0123456789]",  # not the newer fff... one
    ]
    assert f"the mean of stages 2 and 3: {root}/mean_stage2_3.ckpt" in stdout


def test_dataset_argument_and_last_stage(repo: Path) -> None:
    root = "outputs/window_19200/sim_organic_plus_wide_scenes_s1"
    length = "trainer.max_epochs=32 trainer.check_val_every_n_epoch=16"
    code, calls, _ = _run(repo, "1", "sim_organic_plus_wide_scenes", stages="1")
    assert code == 0
    assert calls == [
        f"-m trailtr_pl.train experiment=quickstart_window dataset=sim_organic_plus_wide_scenes {length} seed=1 "
        f"hydra.run.dir={root}/stage1",
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        f"-m trailtr_pl.real_report ckpt={root}/stage1/checkpoints/last.ckpt "
        "datasets=[av2,commonroad,outputs/cache/sim_organic_short-val-0123456789]",
    ]

    code, calls, _ = _run(repo, "1", "sim_organic_plus_wide_scenes", stages="2")  # the next sitting: one stage on
    assert code == 0
    assert calls == [
        f"-m trailtr_pl.train experiment=quickstart_window dataset=sim_organic_plus_wide_scenes {length} seed=1 "
        f"hydra.run.dir={root}/stage2 module.lr=5.0e-4 module.warmup_steps=50 "
        f"init_weights={root}/stage1/checkpoints/last.ckpt",
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        f"-m trailtr_pl.real_report ckpt={root}/stage2/checkpoints/last.ckpt "
        "datasets=[av2,commonroad,outputs/cache/sim_organic_short-val-0123456789]",
    ]


def test_soup_trains_two_fourth_stages_and_reports_their_mean(repo: Path) -> None:
    root = "outputs/window_19200/s2"
    length = "trainer.max_epochs=32 trainer.check_val_every_n_epoch=16"
    fourth = f"module.lr=5.0e-4 module.warmup_steps=50 init_weights={root}/stage3/checkpoints/last.ckpt"
    assert _run(repo, "2", stages="3")[0] == 0  # the chain, finished in an earlier sitting
    code, calls, stdout = _run(repo, "2", stages="soup", with_stdout=True)
    assert code == 0
    assert calls == [
        f"-m trailtr_pl.train experiment=quickstart_window {length} seed=4 hydra.run.dir={root}/stage4 {fourth}",
        f"-m trailtr_pl.train experiment=quickstart_window dataset=sim_organic_plus_wide_scenes {length} seed=4 "
        f"hydra.run.dir={root}/stage4_sim_organic_plus_wide_scenes {fourth}",
        "-m trailtr_pl.prepare dataset=sim_organic_short",
        f"-m trailtr_pl.average_checkpoints {root}/stage4/checkpoints/last.ckpt "
        f"{root}/stage4_sim_organic_plus_wide_scenes/checkpoints/last.ckpt --out {root}/soup_stage4.ckpt",
        f"-m trailtr_pl.real_report ckpt={root}/soup_stage4.ckpt reference_ckpt={root}/stage3/checkpoints/last.ckpt "
        "datasets=[av2,commonroad,outputs/cache/sim_organic_short-val-0123456789]",
    ]
    assert f"their mean: {root}/soup_stage4.ckpt" in stdout

    # A chain on the scene towns takes the plain towns as its other training set.
    root = "outputs/window_19200/sim_organic_plus_wide_scenes_s2"
    code, calls, _ = _run(repo, "2", "sim_organic_plus_wide_scenes", stages="soup")
    assert code == 0
    assert f"-m trailtr_pl.train experiment=quickstart_window dataset=sim_organic_plus_wide {length} seed=4 " \
        f"hydra.run.dir={root}/stage4_sim_organic_plus_wide " \
        f"module.lr=5.0e-4 module.warmup_steps=50 init_weights={root}/stage3/checkpoints/last.ckpt" in calls


def test_soup_refuses_an_other_training_set_that_does_not_exist(repo: Path) -> None:
    code, calls, stderr = _run(repo, stages="soup", soup_dataset="sim_nowhere")
    assert code == 2 and calls == []
    assert "conf/dataset/sim_nowhere.yaml" in stderr


@pytest.mark.parametrize("stages", ["0", "4", "two"])
def test_refuses_a_stage_count_it_cannot_run(repo: Path, stages: str) -> None:
    code, calls, stderr = _run(repo, stages=stages)
    assert code == 2 and calls == []
    assert "WINDOW_STAGES" in stderr and repr(stages).replace('"', "'") in stderr


def test_fails_when_prepare_names_no_cache(repo: Path) -> None:
    (repo / "bin" / "python").write_text(STUB.replace('echo "[prepare]', 'echo "[other]'))
    code, calls, stderr = _run(repo)
    assert code == 1 and "did not name its val cache folder" in stderr
    assert not any("real_report" in call for call in calls)


def test_experiment_variable_trains_another_recipe_in_its_own_folders(repo: Path) -> None:
    length = "trainer.max_epochs=32 trainer.check_val_every_n_epoch=16"
    code, calls, _ = _run(repo, "1", stages="1", experiment="quickstart_coverage")
    root = "outputs/window_19200/quickstart_coverage_s1"
    assert code == 0
    assert calls[0] == f"-m trailtr_pl.train experiment=quickstart_coverage {length} seed=1 hydra.run.dir={root}/stage1"
    assert calls[-1].startswith(f"-m trailtr_pl.real_report ckpt={root}/stage1/checkpoints/last.ckpt ")

    code, calls, _ = _run(repo, "1", "sim_organic", stages="1", experiment="quickstart_coverage")
    assert code == 0 and calls[0] == (
        f"-m trailtr_pl.train experiment=quickstart_coverage dataset=sim_organic {length} seed=1 "
        "hydra.run.dir=outputs/window_19200/quickstart_coverage_sim_organic_s1/stage1")


def test_refuses_an_experiment_that_does_not_exist(repo: Path) -> None:
    code, calls, stderr = _run(repo, experiment="quickstart_windw")
    assert code == 2 and calls == []
    assert "WINDOW_EXPERIMENT" in stderr and "conf/experiment/quickstart_windw.yaml" in stderr
