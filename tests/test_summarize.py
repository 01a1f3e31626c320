from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from trailtr_pl.summarize import main
from trailtr_pl.summarize_callback import SummarizeCallback
from trailtr_pl.sweep_summary import expected_grid, load_sweep, varied_keys, write_summary

SIGMAS = ("1", "2", "4")
MODELS = ("trailtr", "rule_based")


def job_metrics(ap: float) -> dict[str, float]:
    return {"val/AP": ap, "val/AP@0.5": ap / 2, "val/AP@1.0": ap, "val/AP@1.5": min(1.0, ap * 1.5),
            "val/AP_directed": ap * 0.9, "val/AP_masked": ap}


def fabricate_sweep(root: Path, *, broken_job: int = 4, absent_job: int = 5,
                    experiment: str = "sigma_sweep") -> tuple[Path, dict[int, float]]:
    """A 2 x 3 sweep (model from the sweeper params, sigma from the command line) on nuscenes_geo.

    Job ``broken_job`` has a folder but no metrics.json; job ``absent_job`` has no folder at all.
    Jobs record their overrides in metrics.json, except job 1, whose only record is .hydra/overrides.yaml.
    """
    sweep = root / "multirun" / "2025-01-01_00-00-00"
    task = [f"experiment={experiment}", "dataset=nuscenes_geo", f"sigma={','.join(SIGMAS)}", "trainer.max_epochs=2"]
    multirun = {"hydra": {"overrides": {"task": task}, "sweeper": {"params": {"model": ",".join(MODELS)}},
                          "sweep": {"dir": str(sweep)}, "job": {"name": "train"}}, "bins": 6}
    sweep.mkdir(parents=True)
    (sweep / "multirun.yaml").write_text(yaml.safe_dump(multirun))
    aps = {}
    for number, (model, sigma) in enumerate((m, s) for m in MODELS for s in SIGMAS):
        if number == absent_job:
            continue
        overrides = [f"model={model}", f"experiment={experiment}", "dataset=nuscenes_geo", f"sigma={sigma}",
                     "trainer.max_epochs=2"]
        job = sweep / str(number)
        (job / ".hydra").mkdir(parents=True)
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        choices = {"dataset": "nuscenes_geo", "model": model, "trainer": "default"}
        (job / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"runtime": {"choices": choices}}}))
        if number == broken_job:
            continue
        aps[number] = 0.1 + 0.05 * number
        record = {"metrics": job_metrics(aps[number]), "wall_seconds": 65.0 + number, "overrides": overrides,
                  "git_commit": "abc1234", "global_step": 10, "config": {"sigma": float(sigma), "bins": 6}}
        if number == 1:
            del record["overrides"]
        (job / "metrics.json").write_text(json.dumps(record))
    return sweep, aps


def table_rows(markdown: str) -> dict[str, dict[str, str]]:
    """The summary's job table -> {job number: {column: cell}}."""
    lines = markdown.split("## Paper")[0].splitlines()
    lines = [line for line in lines if line.startswith("|")]
    header = [cell.strip() for cell in lines[0].strip("|").split("|")]
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in lines[2:]]
    return {row[0]: dict(zip(header, row, strict=True)) for row in rows}


def test_expected_grid_follows_the_basic_sweeper_order() -> None:
    grid = expected_grid(["model=a,b", "sigma=1,2", "bins=6", "+x=y"])
    assert [(g["model"], g["sigma"]) for g in grid] == [("a", "1"), ("a", "2"), ("b", "1"), ("b", "2")]
    assert all(g["bins"] == "6" and g["x"] == "y" for g in grid)


def test_load_sweep_reads_jobs_and_marks_failed_and_missing(tmp_path: Path) -> None:
    sweep_dir, aps = fabricate_sweep(tmp_path)
    sweep = load_sweep(sweep_dir)
    assert sweep.name == "sigma_sweep"
    assert [job.status for job in sweep.jobs] == ["done"] * 4 + ["failed", "missing"]
    assert sweep.jobs[1].overrides["sigma"] == SIGMAS[1]  # from .hydra/overrides.yaml
    assert sweep.jobs[5].overrides == {"model": "rule_based", "experiment": "sigma_sweep",
                                       "dataset": "nuscenes_geo", "sigma": "4", "trainer.max_epochs": "2"}
    assert varied_keys(sweep.jobs) == ["model", "sigma"]
    assert sweep.command.startswith("python -m trailtr_pl.train --multirun model=trailtr,rule_based ")
    assert "sigma=1,2,4" in sweep.command and "experiment=sigma_sweep" in sweep.command
    assert sweep.jobs[0].metrics["val/AP"] == pytest.approx(aps[0])


def test_markdown_table_has_a_row_per_job_with_varied_settings(tmp_path: Path) -> None:
    sweep_dir, aps = fabricate_sweep(tmp_path, experiment="table3_sigma")
    out = write_summary(sweep_dir, out=tmp_path / "results" / "sigma.md", write_latex=True)
    text = out.read_text()
    rows = table_rows(text)

    assert set(rows) == {str(n) for n in range(6)}
    header = list(rows["0"])
    assert header[:3] == ["job", "model", "sigma"]
    assert "dataset" not in header and "trainer.max_epochs" not in header  # the same in every job
    for number, ap in aps.items():
        row = rows[str(number)]
        assert row["AP"] == f"{100 * ap:.1f}"
        assert row["AP@0.5"] == f"{50 * ap:.1f}"
        assert row["directed AP"] == f"{90 * ap:.1f}"
        assert row["status"] == "done"
        assert row["wall time"] == f"0:01:{5 + number:02d}"
    assert rows["4"]["status"] == "failed" and rows["4"]["AP"] == "–"
    assert rows["5"]["status"] == "missing" and rows["5"]["sigma"] == "4"
    # The paper's Table 3 figure of each sigma applies to the learned model's rows only.
    assert [rows[n]["paper AP"] for n in "012"] == ["44.1", "44.6", "41.5"]
    assert {rows[n]["paper AP"] for n in "345"} == {"–"}
    assert {rows[n]["paper trend holds here?"] for n in "345"} == {"–"}
    assert "python -m trailtr_pl.train --multirun" in text and "abc1234" in text
    assert "1 failed, 1 missing" in text
    assert out.with_suffix(".png").stat().st_size > 0
    tex = out.with_suffix(".tex").read_text()
    assert "\\begin{tabular}" in tex and "rule\\_based" in tex and tex.count("\\\\") == 7


def test_a_sweep_without_a_paper_analogue_says_so(tmp_path: Path) -> None:
    sweep_dir, _ = fabricate_sweep(tmp_path)
    text = write_summary(sweep_dir, out=tmp_path / "s.md").read_text()
    assert {row["paper AP"] for row in table_rows(text).values()} == {"–"}
    assert "No table of the paper has an analogue in this sweep" in text


def test_missing_paper_values_file_prints_dashes(tmp_path: Path) -> None:
    sweep_dir, _ = fabricate_sweep(tmp_path)
    out = write_summary(sweep_dir, out=tmp_path / "s.md", paper_values=tmp_path / "absent.yaml")
    assert {row["paper AP"] for row in table_rows(out.read_text()).values()} == {"–"}


def test_cli_writes_the_same_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep_dir, _ = fabricate_sweep(tmp_path)
    reference = write_summary(sweep_dir, out=tmp_path / "direct" / "s.md").read_text()
    main([str(sweep_dir), "--out", str(tmp_path / "cli" / "s.md")])
    assert (tmp_path / "cli" / "s.md").read_text() == reference
    assert "written to" in capsys.readouterr().out


def test_callback_summarises_at_multirun_end(tmp_path: Path) -> None:
    sweep_dir, _ = fabricate_sweep(tmp_path)
    reference = write_summary(sweep_dir, out=tmp_path / "direct" / "s.md").read_text()
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep_dir)}}})
    SummarizeCallback(out=str(tmp_path / "callback" / "s.md")).on_multirun_end(config=config)
    assert (tmp_path / "callback" / "s.md").read_text() == reference
    assert (tmp_path / "callback" / "s.png").is_file()


def test_callback_survives_a_broken_sweep_folder(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(tmp_path / "nothing")}}})
    SummarizeCallback(out=str(tmp_path / "x.md")).on_multirun_end(config=config)
    assert not (tmp_path / "x.md").exists()
    assert "could not summarise" in caplog.text


def fabricate_multirun(directory: Path, task: list[str], jobs: list[tuple[list[str], float]],
                       choices: dict[str, str]) -> Path:
    """A finished multirun folder: one job per (overrides, AP), with its Hydra group ``choices``."""
    directory.mkdir(parents=True)
    (directory / "multirun.yaml").write_text(yaml.safe_dump({"hydra": {"overrides": {"task": task}}}))
    for number, (overrides, ap) in enumerate(jobs):
        job = directory / str(number)
        (job / ".hydra").mkdir(parents=True)
        job_choices = dict(choices) | {k: v for k, v in (o.split("=", 1) for o in overrides) if k == "model"}
        (job / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"runtime": {"choices": job_choices}}}))
        record = {"metrics": job_metrics(ap), "wall_seconds": 300.0, "overrides": overrides, "git_commit": "def5678",
                  "config": {"sigma": 1.0, "bins": 6}}
        (job / "metrics.json").write_text(json.dumps(record))
    return directory


def test_merged_default_seeds_and_baseline_become_rows_of_a_table(tmp_path: Path) -> None:
    choices = {"model": "trailtr_quick", "dataset": "sim_organic"}
    channels = fabricate_multirun(
        tmp_path / "channels", ["experiment=table4_channels", "+channels=bins1,bins4"],
        [(["experiment=table4_channels", "+channels=bins1"], 0.20),
         (["experiment=table4_channels", "+channels=bins4"], 0.30)], choices)
    seeds = fabricate_multirun(
        tmp_path / "seeds", ["experiment=table3_sigma", "sigma=1", "seed=0,1,2"],
        [(["experiment=table3_sigma", "sigma=1", f"seed={s}"], ap) for s, ap in enumerate((0.32, 0.34, 0.36))],
        choices)
    rule = fabricate_multirun(tmp_path / "rule", ["experiment=table1_generalisation", "model=rule_based"],
                              [(["experiment=table1_generalisation", "model=rule_based"], 0.25)], choices)
    out = tmp_path / "t4.md"
    main([str(channels), "--out", str(out), "--with", str(seeds), "channels=bins6", "--with", str(rule)])
    text = out.read_text()
    rows = table_rows(text)

    assert list(rows) == ["0", "1", "2", "3", "4", "5"]
    assert list(rows["0"])[:4] == ["job", "channels", "seed", "model"]  # sigma=1 is the table's own value
    assert [rows[n]["channels"] for n in "0234"] == ["bins1", "bins6", "bins6", "bins6"]
    assert [rows[n]["seed"] for n in "234"] == ["0", "1", "2"]
    assert rows["5"]["model"] == "rule_based" and rows["5"]["AP"] == "25.0"
    # The default rows take the paper's 6-bin figure; the baseline takes none.
    paper = {row["paper AP"] for n, row in rows.items() if n in "234"}
    assert len(paper) == 1 and paper != {"–"} and rows["5"]["paper AP"] == "–"
    # The three seeds give the spread: sample std of 32, 34, 36 is 2.0.
    assert "run-to-run spread: 2.0 AP" in text and "pooled over 3 runs" in text
    assert f"jobs 2–4 come from `{seeds}`" in text and "channels=bins6" in text
    assert f"jobs 5–5 come from `{rule}`" in text


def test_with_needs_key_value_labels(tmp_path: Path) -> None:
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--with", str(tmp_path), "bins6"])
