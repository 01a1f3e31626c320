"""sweeps/paper_values.yaml: the paper's table figures, their sources in the .tex, their analogue jobs,
and the summary's paper and trend columns."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from trailtr_pl.summarize import main
from trailtr_pl.sweep_summary import (
    DEFAULT_PAPER_VALUES,
    PROJECT_ROOT,
    load_paper_values,
    same_setting,
    write_summary,
)

RAW = yaml.safe_load(DEFAULT_PAPER_VALUES.read_text())
PAPER = load_paper_values(DEFAULT_PAPER_VALUES)
TEX = PROJECT_ROOT / RAW["source"]
needs_paper = pytest.mark.skipif(not TEX.is_file(), reason=f"the paper's source {TEX} is not here (../shared)")


def number_in(text: str, value: float) -> bool:
    return re.search(rf"(?<![\d.]){re.escape(f'{value:.1f}')}(?![\d.])", text) is not None


def test_yaml_parses_into_the_five_tables() -> None:
    assert [table["table"] for table in RAW["tables"]] == [1, 2, 3, 4, 5]
    assert [len(table["rows"]) for table in RAW["tables"]] == [10, 4, 5, 6, 2]
    assert len(PAPER.rows) == 27
    for table in RAW["tables"]:
        assert table["label"].startswith("tab:") and table["caption"] and table["metric"]
        for row in table["rows"]:
            assert set(row["labels"]) == set(table["columns"])
            assert isinstance(row["AP"], float) and 0 < row["AP"] < 100
            assert isinstance(row["line"], int) and isinstance(row["analogues"], list)


@needs_paper
def test_every_figure_is_on_its_source_line() -> None:
    lines = TEX.read_text().splitlines()
    for table in RAW["tables"]:
        caption = lines[table["caption_line"] - 1]
        assert "\\caption{" in caption and table["caption"] in caption, table["table"]
        assert any(f"\\label{{{table['label']}}}" in line for line in lines[table["caption_line"]:table["caption_line"] + 3])
        for row in table["rows"]:
            assert number_in(lines[row["line"] - 1], row["AP"]), (table["table"], row)


@needs_paper
def test_no_figure_of_a_table_is_left_out() -> None:
    """Every figure cell (``& 44.6 \\``) inside a table environment is in the yaml, with its line."""
    in_table, found = False, set()
    for number, line in enumerate(TEX.read_text().splitlines(), start=1):
        in_table = (in_table or line.lstrip().startswith("\\begin{table")) and not line.lstrip().startswith(
            "\\end{table")
        if in_table:
            found |= {(number, float(v)) for v in re.findall(r"&\s*(?:\\textbf\{)?(\d+\.\d)\}?\s*\\\\", line)}
    assert found == {(row.line, row.ap) for row in PAPER.rows}


def sweep_params(sweep: str) -> dict[str, list[str]]:
    config = yaml.safe_load((PROJECT_ROOT / "conf" / "experiment" / f"{sweep}.yaml").read_text())
    params = config["hydra"]["sweeper"]["params"]
    return {key.lstrip("+~"): str(values).split(",") for key, values in params.items()}


def test_every_mapped_job_exists_in_the_sweep_configs() -> None:
    for table in RAW["tables"]:
        assert (PROJECT_ROOT / "conf" / "experiment" / f"{table['sweep']}.yaml").is_file()
    analogues = [a for row in PAPER.rows for a in row.analogues]
    assert len(analogues) >= 20
    for analogue in analogues:
        params = sweep_params(analogue.sweep)
        for key, value in analogue.match.items():
            assert key in params, (analogue, sorted(params))
            if analogue.real_data:  # a preset the sweep runs when given, e.g. dataset=nuscenes_geo
                assert (PROJECT_ROOT / "conf" / key / f"{value}.yaml").is_file(), analogue
            else:
                assert any(same_setting(v, value) for v in params[key]), (analogue, params[key])


def test_every_sim_job_of_the_paper_sweeps_has_at_most_one_paper_row() -> None:
    """No two rows claim the same job, so a summary row's paper AP is unambiguous."""
    claimed: dict[tuple[str, tuple], float] = {}
    for row in PAPER.rows:
        for analogue in row.analogues:
            key = (analogue.sweep, tuple(sorted((k, str(v)) for k, v in analogue.match.items())))
            assert key not in claimed, (key, claimed.get(key), row.ap)
            claimed[key] = row.ap


# ------------------------------------------------------------------ the summary of a small fixture sweep

SIGMA_AP = {"0": [7.0], "1": [7.9], "2": [8.0, 8.2, 8.4], "4": [7.2], "8": [6.5]}  # percent, per seed


def fixture_sweep(root: Path, aps: dict[str, list[float]]) -> Path:
    """A table3_sigma multirun: one job per sigma and seed (seeds 0, 1, 2 of sigma = 2)."""
    sweep = root / "multirun"
    sweep.mkdir(parents=True)
    task = ["experiment=table3_sigma", "dataset=sim_organic"]
    params = {"sigma": ",".join(aps)}
    (sweep / "multirun.yaml").write_text(yaml.safe_dump({"hydra": {"overrides": {"task": task},
                                                                   "sweeper": {"params": params}}}))
    number = 0
    for sigma, values in aps.items():
        for seed, ap in enumerate(values):
            overrides = [f"sigma={sigma}", *task, *([f"seed={seed}"] if len(values) > 1 else [])]
            job = sweep / str(number)
            job.mkdir()
            metrics = {f"val/{name}": ap / 100 for name in ("AP", "AP@0.5", "AP@1.0", "AP@1.5", "AP_directed")}
            (job / "metrics.json").write_text(json.dumps({"metrics": metrics, "overrides": overrides,
                                                          "wall_seconds": 60.0, "git_commit": "abc1234"}))
            number += 1
    return sweep


def rows_of(text: str) -> list[dict[str, str]]:
    lines = [line for line in text.split("## Paper")[0].splitlines() if line.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    return [dict(zip(header, (c.strip() for c in line.strip("|").split("|")), strict=True)) for line in lines[2:]]


def test_summary_prints_the_paper_column_and_trend(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = fixture_sweep(tmp_path, SIGMA_AP)
    main([str(sweep), "--out", str(tmp_path / "table3_sigma.md")])
    printed = capsys.readouterr().out
    rows = rows_of(printed)
    paper = {"0": "44.1", "1": "44.1", "2": "44.6", "4": "41.5", "8": "38.9"}
    assert [(r["sigma"], r["paper AP"]) for r in rows] == [(s, paper[s]) for s in SIGMA_AP for _ in SIGMA_AP[s]]
    # Seeds of sigma = 2 give the spread: std(8.0, 8.2, 8.4) = 0.2, so differences under 0.4 are level.
    assert "run-to-run spread: 0.2 AP" in printed
    by_sigma = {r["sigma"]: r["paper trend holds here?"] for r in rows}
    # sigma 1 (7.9) is level with sigma 2 (mean 8.2) here, below it in the paper; and above sigma 0 (7.0)
    # here, level with it in the paper.
    assert by_sigma["1"] == "partly (2/4)" and by_sigma["2"] == "partly (3/4)"
    assert by_sigma["8"] == "yes (4/4)"
    assert "not: sigma=1 vs sigma=2: paper 44.1 < 44.6, here 7.9 = 8.2" in printed
    assert "| 3 (`tab:ablation_studies_smoothing`) | Smoothing Settings: No smoothing | 44.1 | 303 | sigma=0 |" in printed


def test_without_a_spread_every_difference_counts(tmp_path: Path) -> None:
    sweep = fixture_sweep(tmp_path, {"0": [7.0], "1": [7.0], "2": [8.1], "4": [7.2], "8": [6.5]})
    text = write_summary(sweep, out=tmp_path / "s.md").read_text()
    assert "run-to-run spread: not measured" in text
    trend = {r["sigma"]: r["paper trend holds here?"] for r in rows_of(text)}
    assert trend == {"0": "partly (3/4)", "1": "partly (3/4)", "2": "yes (4/4)", "4": "partly (2/4)",
                     "8": "yes (4/4)"}


def test_an_earlier_summary_re_renders_with_the_same_figures(tmp_path: Path) -> None:
    """Re-rendering a summary from its own markdown keeps every measured figure and adds the note."""
    sweep = fixture_sweep(tmp_path, SIGMA_AP)
    first = write_summary(sweep, out=tmp_path / "a" / "table3_sigma.md")
    again = write_summary(first, out=tmp_path / "b" / "table3_sigma.md", notes=["not rerun"])
    text = again.read_text()
    assert rows_of(text) == rows_of(first.read_text())
    assert "- note: not rerun" in text and text.replace("- note: not rerun\n", "") == first.read_text()
    assert write_summary(again, out=tmp_path / "c" / "table3_sigma.md", notes=["not rerun"]).read_text() == text


def test_a_given_spread_makes_small_differences_level(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = fixture_sweep(tmp_path, {"0": [7.0], "1": [7.0], "2": [8.1], "4": [7.2], "8": [6.5]})
    main([str(sweep), "--out", str(tmp_path / "s.md"), "--spread", "0.5", "--note", "old recipe"])
    printed = capsys.readouterr().out
    assert "run-to-run spread: 0.5 AP (standard deviation; given (--spread))" in printed
    assert "- note: old recipe" in printed
    # Twice the spread is 1.0: sigma 4 (7.2) is level with sigma 0 (7.0) here, below it in the paper.
    assert "not: sigma=0 vs sigma=4: paper 44.1 > 41.5, here 7.0 = 7.2" in printed
    # sigma 2 (8.1) is level with sigma 4 (7.2) too, and 1.1 above sigma 0 and 1: 3 of 4 pairs hold.
    assert {r["sigma"]: r["paper trend holds here?"] for r in rows_of(printed)}["2"] == "partly (3/4)"
