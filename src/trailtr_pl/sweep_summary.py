"""The summary of a Hydra multirun (``write_summary``), behind ``python -m trailtr_pl.summarize`` and the
sweeps' ``summarize_callback``.

Reads the sweep's ``multirun.yaml`` (the command: ``hydra.overrides.task`` and ``hydra.sweeper.params``)
and every job folder's ``metrics.json`` (written by ``trailtr_pl.train``), falling back on the job's
``.hydra/overrides.yaml`` for its settings. Writes a markdown table (one row per job: the settings that
differ between jobs, AP, AP@0.5/1.0/1.5, directed AP in percent, the paper's AP for the analogous row
of ``sweeps/paper_values.yaml``, whether the paper's ordering of its rows holds here, wall time), a bar
plot of AP beside it, and optionally a LaTeX table. Jobs of the sweep grid without a folder, and
folders without metrics, are listed as such.

The sweep's name is its ``experiment`` override, or the sweep folder's name without one; it names the
output files and picks the paper rows whose analogues are jobs of that sweep.

Run-to-run spread: jobs that differ only in ``seed`` are repeats; the pooled standard deviation of
their AP is the sweep's spread (or ``--spread``). In the trend column a difference smaller than twice
the spread counts as no difference; without a spread, every difference at the printed precision counts.

Given an earlier summary (``sweeps/results/<name>.md``) instead of a folder, it re-renders that
summary from the figures it records (nothing is rerun), with the paper and trend columns of today's
``paper_values.yaml``; ``--note`` adds a line saying where the figures come from.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import statistics
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from trailtr_pl.config import PACKAGE_DIR

PROJECT_ROOT = PACKAGE_DIR.parents[1]
DEFAULT_RESULTS_DIR = PROJECT_ROOT / "sweeps" / "results"
DEFAULT_PAPER_VALUES = PROJECT_ROOT / "sweeps" / "paper_values.yaml"
MISSING = "–"
# (metric name without the stage prefix, column title)
METRIC_COLUMNS = (("AP", "AP"), ("AP@0.5", "AP@0.5"), ("AP@1.0", "AP@1.0"), ("AP@1.5", "AP@1.5"),
                  ("AP_directed", "directed AP"))


@dataclass(frozen=True)
class Job:
    """One job of a sweep; ``metrics`` is None when it produced none (failed, running or never started)."""

    number: int
    overrides: dict[str, str]
    status: str  # "done", "failed" (folder without metrics.json) or "missing" (no folder)
    metrics: dict[str, float] | None = None
    wall_seconds: float | None = None
    git_commit: str | None = None
    choices: dict[str, str] = field(default_factory=dict)  # Hydra group choices, e.g. {"model": "trailtr"}
    config: dict[str, Any] = field(default_factory=dict)

    def setting(self, key: str) -> str | None:
        """The job's value of ``key``: its override, else its group choice, else its (dotted) config value."""
        if key in self.overrides:
            return self.overrides[key]
        if key in self.choices:
            return str(self.choices[key])
        node: Any = self.config
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                return None
            node = node[part]
        return None if isinstance(node, dict | list) else str(node)


@dataclass(frozen=True)
class Sweep:
    name: str
    directory: Path
    command: str
    jobs: list[Job]
    notes: list[str] = field(default_factory=list)  # extra "- note:" lines of the summary
    commits: list[str] | None = None  # as recorded by an earlier summary (else from the jobs)


def _key(override_key: str) -> str:
    """``+a.b`` / ``++a.b`` -> ``a.b``: add/force prefixes do not make a different setting."""
    return override_key.lstrip("+~")


def parse_overrides(overrides: Sequence[str]) -> dict[str, str]:
    """["key=value", ...] -> {key: value}; a later override of a key wins, as in Hydra."""
    pairs = (text.split("=", 1) for text in overrides if "=" in text)
    return {_key(k): v for k, v in pairs}


def _read_yaml(path: Path) -> Any:
    return yaml.safe_load(path.read_text()) if path.is_file() else None


def sweep_arguments(multirun: dict[str, Any]) -> list[str]:
    """The sweep's override strings as the basic sweeper sees them: config params first, then the command line."""
    hydra = multirun.get("hydra", {}) or {}
    params = (hydra.get("sweeper", {}) or {}).get("params", {}) or {}
    task = list((hydra.get("overrides", {}) or {}).get("task", []) or [])
    return [f"{k}={v}" for k, v in params.items()] + task


def expected_grid(arguments: Sequence[str]) -> list[dict[str, str]]:
    """The jobs' overrides, in launch order, of a basic-sweeper sweep over ``arguments``."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    choices: dict[str, list[str]] = {}
    for override in OverridesParser.create().parse_overrides(list(arguments)):
        key = _key(override.get_key_element())
        if override.is_sweep_override() and override.is_discrete_sweep():
            choices[key] = list(override.sweep_string_iterator())
        elif override.is_sweep_override():
            raise ValueError(f"{override.input_line!r}: only discrete sweeps (a,b,c / range) are supported")
        else:
            choices[key] = [override.get_value_element_as_str()]
    keys = list(choices)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*choices.values())]


def sweep_name(directory: Path, arguments: Sequence[str]) -> str:
    return parse_overrides(arguments).get("experiment") or directory.name


def read_job(job_dir: Path, number: int, planned: dict[str, str] | None) -> Job:
    """A job from its folder: ``metrics.json`` if there is one, settings from it or ``.hydra/``."""
    record = json.loads((job_dir / "metrics.json").read_text()) if (job_dir / "metrics.json").is_file() else None
    hydra_overrides = _read_yaml(job_dir / ".hydra" / "overrides.yaml")
    hydra_config = _read_yaml(job_dir / ".hydra" / "hydra.yaml") or {}
    choices = ((hydra_config.get("hydra", {}) or {}).get("runtime", {}) or {}).get("choices", {}) or {}
    if record and record.get("overrides"):
        overrides = parse_overrides(record["overrides"])
    elif hydra_overrides is not None:
        overrides = parse_overrides(hydra_overrides)
    else:
        overrides = dict(planned or {})
    if record is None:
        return Job(number, overrides, "failed", choices=choices)
    return Job(number, overrides, "done", metrics={k: float(v) for k, v in record.get("metrics", {}).items()},
               wall_seconds=record.get("wall_seconds"), git_commit=record.get("git_commit"), choices=choices,
               config=record.get("config") or {})


def load_sweep(directory: Path) -> Sweep:
    """All jobs of the sweep in ``directory``: those with folders, and the planned ones without."""
    directory = Path(directory)
    multirun = _read_yaml(directory / "multirun.yaml")
    if multirun is None:
        raise FileNotFoundError(f"{directory} has no multirun.yaml: not a Hydra multirun folder")
    arguments = sweep_arguments(multirun)
    grid = expected_grid(arguments)
    numbers = sorted(int(p.name) for p in directory.iterdir() if p.is_dir() and p.name.isdigit())
    jobs = {n: read_job(directory / str(n), n, grid[n] if n < len(grid) else None) for n in numbers}
    found = [job.overrides for job in jobs.values()]
    for n, planned in enumerate(grid):
        if n not in jobs and planned not in found:
            jobs[n] = Job(n, planned, "missing")
    command = " ".join(["python -m trailtr_pl.train --multirun", *arguments])
    return Sweep(sweep_name(directory, arguments), directory, command, [jobs[n] for n in sorted(jobs)])


def merge_sweeps(primary: Sweep, extras: Sequence[tuple[Sweep, dict[str, str]]]) -> Sweep:
    """``primary`` with the jobs of other sweeps appended as further rows (numbered on from its last job).

    This is how a table shows rows that were run elsewhere: the shared default configuration run with
    several seeds, or the rule-based baseline. A merged job keeps its ``seed`` and those overrides whose
    value differs from what the primary sweep's jobs use (``model=rule_based``); ``experiment`` and
    overrides equal to the primary's setting are dropped, so they do not become columns; ``experiment``
    takes the primary's value. ``labels``
    (per extra sweep) set the merged jobs' value of a primary key that they do not override themselves,
    e.g. ``channels=bins6`` for the default rows of a sweep over ``+channels``; without a label such a
    key shows the job's config value, if it has one.
    """
    reference = next((job for job in primary.jobs if job.status == "done"), primary.jobs[0] if primary.jobs else None)
    primary_keys = list(dict.fromkeys(k for job in primary.jobs for k in job.overrides))
    number = max((job.number for job in primary.jobs), default=-1) + 1
    jobs, notes, commits = list(primary.jobs), list(primary.notes), []
    for sweep, labels in extras:
        first = number
        for job in sweep.jobs:
            overrides: dict[str, str] = {}
            for key in primary_keys:
                if key == "experiment":  # a row of this table now, whichever sweep ran it
                    value = reference.overrides.get(key) if reference is not None else None
                else:
                    value = labels.get(key, job.overrides.get(key, job.setting(key)))
                if value is not None:
                    overrides[key] = str(value)
            for key, value in job.overrides.items():
                if key in overrides or key == "experiment":
                    continue
                if key == "seed" or reference is None or not same_setting(reference.setting(key), value):
                    overrides[key] = value
            jobs.append(Job(number, overrides, job.status, job.metrics, job.wall_seconds, job.git_commit,
                            job.choices, job.config))
            number += 1
        given = "".join(f" {k}={v}" for k, v in labels.items())
        notes.append(f"jobs {first}–{number - 1} come from `{sweep.directory}` ({sweep.command}){given}")
        commits += [job.git_commit for job in sweep.jobs if job.git_commit]
    # Without recorded commits the summary reads them off the jobs, merged ones included.
    merged_commits = None if primary.commits is None else sorted(set(primary.commits) | set(commits))
    return Sweep(primary.name, primary.directory, primary.command, jobs, notes, merged_commits)


def varied_keys(jobs: Sequence[Job]) -> list[str]:
    """Override keys whose value is not the same in every job (a key absent from a job counts as a value)."""
    keys = list(dict.fromkeys(k for job in jobs for k in job.overrides))
    return [k for k in keys if len({job.overrides.get(k) for job in jobs}) > 1]


def metric_stage(jobs: Sequence[Job]) -> str:
    """``test`` when every finished job has test metrics, else ``val``."""
    done = [job for job in jobs if job.metrics is not None]
    return "test" if done and all("test/AP" in job.metrics for job in done) else "val"


# ---------------------------------------------------------------------------------- the paper's figures


@dataclass(frozen=True)
class Analogue:
    """Jobs of ``sweep`` whose settings equal every one of ``match`` play a paper row's part."""

    sweep: str
    match: dict[str, Any]
    real_data: bool = False

    def describe(self) -> str:
        text = ", ".join(f"{k}={v}" for k, v in self.match.items())
        return f"{text} (real data)" if self.real_data else text


@dataclass(frozen=True)
class PaperRow:
    """One figure of one of the paper's tables (``sweeps/paper_values.yaml``) and its analogues here."""

    table: int
    label: str  # the table's LaTeX label
    caption: str
    sweep: str  # the table's analogue sweep
    labels: dict[str, str]  # column title -> the row's label, as printed
    ap: float  # percent
    line: int  # line of the paper's .tex the figure is on
    analogues: tuple[Analogue, ...] = ()
    note: str = ""

    def title(self) -> str:
        return "; ".join(f"{k}: {v}" for k, v in self.labels.items() if v) or MISSING


@dataclass(frozen=True)
class PaperValues:
    rows: list[PaperRow] = field(default_factory=list)
    not_for: dict[str, list[Any]] = field(default_factory=dict)  # settings the paper's figures never apply to
    source: str = ""


def load_paper_values(path: Path) -> PaperValues:
    """The paper's figures from ``paper_values.yaml`` (layout in its header); empty when the file is absent."""
    data = _read_yaml(Path(path)) or {}
    rows = []
    for table in data.get("tables") or []:
        for row in table.get("rows") or []:
            analogues = tuple(Analogue(str(a.get("sweep", table.get("sweep"))), dict(a.get("match") or {}),
                                       bool(a.get("real_data", False))) for a in row.get("analogues") or [])
            rows.append(PaperRow(int(table["table"]), str(table.get("label", "")), str(table.get("caption", "")),
                                 str(table.get("sweep", "")),
                                 {str(k): str(v) for k, v in (row.get("labels") or {}).items()},
                                 float(row["AP"]), int(row["line"]), analogues, str(row.get("note") or "")))
    not_for = {str(k): v if isinstance(v, list) else [v] for k, v in (data.get("not_for") or {}).items()}
    return PaperValues(rows, not_for, str(data.get("source", "")))


def _normal(value: Any) -> Any:
    """A setting as YAML reads it, so that ``true`` / ``True`` and ``2`` / ``2.0`` compare equal."""
    if isinstance(value, str):
        try:
            return yaml.safe_load(value)
        except yaml.YAMLError:
            return value
    return value


def same_setting(value: str | None, wanted: Any) -> bool:
    """Whether a job's setting (a string, None when unknown) is ``wanted``."""
    if value is None:
        return False
    a, b = _normal(value), _normal(wanted)
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return float(a) == float(b)
    return str(a) == str(b)


def paper_row(paper: PaperValues, sweep: str, job: Job) -> PaperRow | None:
    """The first paper row with an analogue in ``sweep`` whose ``match`` settings all equal the job's."""
    if any(same_setting(job.setting(k), v) for k, values in paper.not_for.items() for v in values):
        return None
    for row in paper.rows:
        for analogue in row.analogues:
            if analogue.sweep == sweep and all(same_setting(job.setting(k), v) for k, v in analogue.match.items()):
                return row
    return None


def paper_value(paper: PaperValues, sweep: str, job: Job) -> float | None:
    """The paper's AP (percent) for the job's analogous row, if it has one."""
    row = paper_row(paper, sweep, job)
    return None if row is None else row.ap


def _percent(value: float | None) -> str:
    return MISSING if value is None or not math.isfinite(value) else f"{100 * value:.1f}"


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return MISSING
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


# --------------------------------------------------------------------------- spread and the paper's trend


def repeat_key(job: Job) -> tuple[tuple[str, str], ...]:
    """The job's settings apart from its seed: jobs with the same key are repeats of one configuration."""
    return tuple(sorted((k, v) for k, v in job.overrides.items() if k != "seed"))


def seed_spread(jobs: Sequence[Job], ap: Sequence[float | None]) -> tuple[float, int] | None:
    """Pooled sample standard deviation of AP (percent) over the configurations run with several seeds,
    and the number of runs it comes from; None without repeats."""
    groups: dict[tuple[tuple[str, str], ...], list[float]] = {}
    for job, value in zip(jobs, ap, strict=True):
        if value is not None:
            groups.setdefault(repeat_key(job), []).append(value)
    repeated = [values for values in groups.values() if len(values) >= 2]
    if not repeated:
        return None
    dof = sum(len(values) - 1 for values in repeated)
    pooled = math.sqrt(sum((len(values) - 1) * statistics.variance(values) for values in repeated) / dof)
    return pooled, sum(len(values) for values in repeated)


def _relation(a: float, b: float, tolerance: float | None) -> int:
    """1, 0, -1: ``a`` above, level with, below ``b``; level means a difference under ``tolerance``, or,
    without one, equal at the printed precision (0.1)."""
    difference = a - b if tolerance is not None else round(a, 1) - round(b, 1)
    if abs(difference) < (tolerance if tolerance is not None else 1e-9):
        return 0
    return 1 if difference > 0 else -1


@dataclass(frozen=True)
class Unit:
    """One configuration of the sweep (its seed repeats together) with a paper analogue."""

    label: str
    row: PaperRow
    ap: float  # mean AP here, percent
    jobs: tuple[int, ...]  # indices into the sweep's jobs


@dataclass(frozen=True)
class Trend:
    units: list[Unit]
    pairs: list[tuple[int, int, int, int]]  # (unit a, unit b, paper relation, relation here)
    tolerance: float | None  # twice the spread, or None

    def tally(self, unit: int) -> tuple[int, int]:
        """(pairs in the paper's order, pairs) of the unit against the other units of its paper table."""
        mine = [p for p in self.pairs if unit in p[:2]]
        return sum(p[2] == p[3] for p in mine), len(mine)


def paper_trend(jobs: Sequence[Job], ap: Sequence[float | None], rows: Sequence[PaperRow | None],
                labels: Sequence[str], tolerance: float | None) -> Trend:
    """Every pair of configurations whose analogues are different rows of the same paper table: is it
    ordered here as in the paper (above, level or below)?"""
    grouped: dict[tuple[tuple[str, str], ...], list[int]] = {}
    for index, (job, value, row) in enumerate(zip(jobs, ap, rows, strict=True)):
        if value is not None and row is not None:
            grouped.setdefault(repeat_key(job), []).append(index)
    units = [Unit(labels[idx[0]], rows[idx[0]], statistics.fmean(ap[i] for i in idx), tuple(idx))
             for idx in grouped.values()]
    pairs = [(a, b, _relation(units[a].row.ap, units[b].row.ap, None), _relation(units[a].ap, units[b].ap, tolerance))
             for a, b in itertools.combinations(range(len(units)), 2)
             if units[a].row != units[b].row and units[a].row.table == units[b].row.table]
    return Trend(units, pairs, tolerance)


def _trend_cell(trend: Trend, job_index: int) -> str:
    for number, unit in enumerate(trend.units):
        if job_index in unit.jobs:
            agree, total = trend.tally(number)
            if total == 0:
                return MISSING
            verdict = "yes" if agree == total else "no" if agree == 0 else "partly"
            return f"{verdict} ({agree}/{total})"
    return MISSING


def _ordering(items: Sequence[tuple[str, float]], tolerance: float | None) -> str:
    """``a 44.6 > b 44.1 = c 44.1``: best first, ``=`` between neighbours that are level."""
    ranked = sorted(items, key=lambda item: -item[1])
    text = f"{ranked[0][0]} {ranked[0][1]:.1f}" if ranked else MISSING
    for (_, previous), (label, value) in itertools.pairwise(ranked):
        text += f" {'=' if _relation(previous, value, tolerance) == 0 else '>'} {label} {value:.1f}"
    return text


# ------------------------------------------------------------------------------------------------ table


@dataclass(frozen=True)
class Table:
    header: list[str]
    rows: list[list[str]]
    ap: list[float | None]  # (rows,) AP in percent, for the plot
    paper: list[float | None]
    labels: list[str]  # (rows,) short row labels, for the plot
    status: list[str]  # (rows,) job status, shown on the plot where there is no AP
    paper_rows: list[PaperRow | None] = field(default_factory=list)
    trend: Trend | None = None
    spread: tuple[float, int] | None = None  # (AP std in percent, runs it comes from)
    spread_source: str = ""


def summary_table(sweep: Sweep, paper: PaperValues, spread: float | None = None) -> Table:
    """One row per job: number, varied settings, metrics in percent, paper AP, paper trend, wall time, status.

    ``spread``: run-to-run standard deviation of AP (percent) to use instead of the one from seed repeats.
    """
    keys = varied_keys(sweep.jobs)
    stage = metric_stage(sweep.jobs)
    header = ["job", *(keys or ["overrides"]), *(title for _, title in METRIC_COLUMNS), "paper AP",
              "paper trend holds here?", "wall time", "status"]
    values = [[None if job.metrics is None else job.metrics.get(f"{stage}/{name}") for name, _ in METRIC_COLUMNS]
              for job in sweep.jobs]
    ap = [None if v[0] is None or not math.isfinite(v[0]) else 100 * v[0] for v in values]
    labels = [", ".join(f"{k}={job.overrides.get(k, MISSING)}" for k in keys if k != "seed") if keys
              else f"job {job.number}" for job in sweep.jobs]
    references = [paper_row(paper, sweep.name, job) for job in sweep.jobs]
    measured = seed_spread(sweep.jobs, ap)
    if spread is not None:
        spread_info, source = (float(spread), 0), "given (--spread)"
    elif measured is not None:
        spread_info, source = measured, f"pooled over {measured[1]} runs that differ only in seed"
    else:
        spread_info, source = None, ""
    trend = paper_trend(sweep.jobs, ap, references, labels, None if spread_info is None else 2 * spread_info[0])
    rows = []
    for index, job in enumerate(sweep.jobs):
        settings = [job.overrides.get(k, MISSING) for k in keys] if keys else [
            " ".join(f"{k}={v}" for k, v in job.overrides.items()) or "(defaults)"]
        reference = references[index]
        rows.append([str(job.number), *settings, *map(_percent, values[index]),
                     MISSING if reference is None else f"{reference.ap:.1f}", _trend_cell(trend, index),
                     _duration(job.wall_seconds), job.status])
    return Table(header, rows, ap, [None if r is None else r.ap for r in references], labels,
                 [job.status for job in sweep.jobs], references, trend, spread_info, source)


def _paper_tables(sweep: Sweep, paper: PaperValues) -> list[int]:
    """The paper tables that this sweep stands for, or that have a row with an analogue in it."""
    numbers = [row.table for row in paper.rows
               if row.sweep == sweep.name or any(a.sweep == sweep.name for a in row.analogues)]
    return list(dict.fromkeys(numbers))


def paper_section(sweep: Sweep, table: Table, paper: PaperValues) -> list[str]:
    """Markdown: the paper's rows beside their analogues here, and how the paper's ordering fares."""
    numbers = _paper_tables(sweep, paper)
    if not numbers:
        return ["## Paper", "", "No table of the paper has an analogue in this sweep "
                "(`sweeps/paper_values.yaml`).", ""]
    lines = ["## Paper", "", f"Figures from `{paper.source or 'the paper'}` via `sweeps/paper_values.yaml`; "
             "a job row shows the AP of the paper row it is the analogue of.", "",
             "| paper table | paper row | paper AP | .tex line | analogue here | jobs | note |", "|" + "---|" * 7]
    for row in paper.rows:
        if row.table not in numbers or (row.sweep != sweep.name and not any(a.sweep == sweep.name
                                                                              for a in row.analogues)):
            continue
        mine = [a for a in row.analogues if a.sweep == sweep.name]
        jobs = [str(job.number) for job, ref in zip(sweep.jobs, table.paper_rows, strict=True) if ref == row]
        cells = [f"{row.table} (`{row.label}`)", row.title(), f"{row.ap:.1f}", str(row.line),
                 "; ".join(a.describe() for a in mine) or "none", ", ".join(jobs) or MISSING, row.note]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    lines.append("")
    trend = table.trend
    if trend is None or not trend.pairs:
        lines += ["Paper trend: fewer than two rows of one paper table have a finished analogue here, so there "
                  "is no ordering to compare.", ""]
        return lines
    tolerance = ("differences under twice the spread "
                 f"({trend.tolerance:.1f} AP) count as no difference" if trend.tolerance is not None else
                 "no run-to-run spread measured (one seed per configuration), so every difference of 0.1 AP "
                 "or more counts; small ones may be noise")
    lines += ["Paper trend (is each pair of rows ordered here as in the paper: above, level or below?); "
              f"{tolerance}:"]
    for number in sorted({unit.row.table for unit in trend.units}):
        members = [i for i, unit in enumerate(trend.units) if unit.row.table == number]
        pairs = [p for p in trend.pairs if p[0] in members]
        if not pairs:
            continue
        units = [trend.units[i] for i in members]
        held = [p for p in pairs if p[2] == p[3]]
        lines += [f"- Table {number}, paper: {_ordering([(u.label, u.row.ap) for u in units], None)}",
                  f"- here: {_ordering([(u.label, u.ap) for u in units], trend.tolerance)}",
                  f"- pairs ordered as in the paper: {len(held)} of {len(pairs)}"]
        symbol = {1: ">", 0: "=", -1: "<"}
        for a, b, in_paper, here in pairs:
            if in_paper != here:
                ua, ub = trend.units[a], trend.units[b]
                lines.append(f"  - not: {ua.label} vs {ub.label}: paper {ua.row.ap:.1f} {symbol[in_paper]} "
                             f"{ub.row.ap:.1f}, here {ua.ap:.1f} {symbol[here]} {ub.ap:.1f}")
    return [*lines, ""]


def markdown(sweep: Sweep, table: Table, plot_name: str | None, paper: PaperValues | None = None) -> str:
    commits = sweep.commits if sweep.commits is not None else sorted(
        {job.git_commit for job in sweep.jobs if job.git_commit})
    counts = {s: sum(job.status == s for job in sweep.jobs) for s in ("done", "failed", "missing")}
    stage = metric_stage(sweep.jobs)
    spread = (f"{table.spread[0]:.1f} AP (standard deviation; {table.spread_source})" if table.spread is not None
              else "not measured (no configuration was run with several seeds)")
    lines = [f"# Sweep `{sweep.name}`", "",
             f"- command: `{sweep.command}`",
             f"- git commit: {', '.join(commits) if commits else MISSING}",
             f"- folder: `{sweep.directory}`",
             f"- metrics: {stage} split, AP in percent (Chamfer thresholds 0.5 / 1.0 / 1.5 m); "
             f"paper AP from `sweeps/paper_values.yaml`",
             f"- run-to-run spread: {spread}",
             f"- jobs: {counts['done']} done, {counts['failed']} failed, {counts['missing']} missing",
             *(f"- note: {note}" for note in sweep.notes), ""]
    if plot_name:
        lines += [f"![AP per job]({plot_name})", ""]
    lines += ["| " + " | ".join(table.header) + " |", "|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in table.rows]
    lines.append("")
    if paper is not None:
        lines += paper_section(sweep, table, paper)
    return "\n".join(lines).rstrip("\n") + "\n"


def latex(sweep: Sweep, table: Table) -> str:
    def escape(text: str) -> str:
        for char in "\\&%$#_{}":
            text = text.replace(char, "\\" + char)
        return text.replace("–", "--")

    body = [" & ".join(escape(cell) for cell in row) + r" \\" for row in table.rows]
    return "\n".join([f"% Sweep {sweep.name}: {sweep.command}", r"\begin{tabular}{" + "l" * len(table.header) + "}",
                      r"\toprule", " & ".join(escape(h) for h in table.header) + r" \\", r"\midrule", *body,
                      r"\bottomrule", r"\end{tabular}"]) + "\n"


def plot_ap(table: Table, path: Path, title: str) -> None:
    """Bar per row (AP, percent), the paper's AP as a marker where known; rows without AP left empty."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    positions = range(len(table.labels))
    figure, axes = plt.subplots(figsize=(max(4.0, 0.6 * len(table.labels) + 2), 3.5))
    axes.bar(positions, [value or 0.0 for value in table.ap], color="tab:blue", label="this run")
    for x, value, status in zip(positions, table.ap, table.status, strict=True):
        axes.annotate(status if value is None else f"{value:.1f}", (x, value or 0.0), ha="center", va="bottom",
                      fontsize=8)
    known = [(x, v) for x, v in zip(positions, table.paper, strict=True) if v is not None]
    if known:
        axes.scatter(*zip(*known, strict=True), marker="_", s=400, color="tab:red", zorder=3, label="paper")
    axes.set_xticks(list(positions), table.labels, rotation=30, ha="right", fontsize=8)
    axes.set_ylabel("AP (%)")
    axes.set_title(title)
    axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


# ------------------------------------------------------------------------------- an earlier summary


def _cells(line: str) -> list[str]:
    inner = line.strip()[1:-1] if line.strip().endswith("|") else line.strip()[1:]
    return [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", inner)]


def _seconds(text: str) -> float | None:
    if text == MISSING:
        return None
    hours, minutes, seconds = (int(part) for part in text.split(":"))
    return float(3600 * hours + 60 * minutes + seconds)


def load_summary(path: Path) -> Sweep:
    """A sweep as an earlier summary of this tool records it (its header and job table), to re-render it
    with today's paper columns. Metrics come back at the summary's precision (0.1 AP); nothing is rerun."""
    path = Path(path)
    lines = path.read_text().splitlines()
    title = re.fullmatch(r"# Sweep `(.+)`", lines[0].strip()) if lines else None
    if title is None:
        raise ValueError(f"{path}: not a sweep summary of trailtr_pl.summarize (no '# Sweep `name`' title)")
    fields: dict[str, str] = {}
    notes: list[str] = []
    for line in itertools.takewhile(str.strip, lines[2:]):
        match = re.fullmatch(r"- ([a-z -]+): (.*)", line.strip())
        if match and match[1] == "note":
            notes.append(match[2])
        elif match:
            fields[match[1]] = match[2]
    block = list(itertools.takewhile(lambda line: line.startswith("|"),
                                     itertools.dropwhile(lambda line: not line.startswith("|"), lines)))
    if len(block) < 2:
        raise ValueError(f"{path}: no job table")
    header, rows = _cells(block[0]), [_cells(line) for line in block[2:]]
    keys = header[1:header.index("AP")]
    stage = fields.get("metrics", "val").split()[0]
    jobs = []
    for row in rows:
        cell = dict(zip(header, row, strict=True))
        if keys == ["overrides"]:
            overrides = parse_overrides([] if cell["overrides"] == "(defaults)" else cell["overrides"].split())
        else:
            overrides = {k: cell[k] for k in keys if cell[k] != MISSING}
        metrics = {f"{stage}/{name}": float(cell[title]) / 100 for name, title in METRIC_COLUMNS
                   if cell.get(title, MISSING) != MISSING}
        status = cell.get("status", "done")
        jobs.append(Job(int(cell["job"]), overrides, status, metrics=metrics if status == "done" else None,
                        wall_seconds=_seconds(cell.get("wall time", MISSING))))
    commits = fields.get("git commit", MISSING)
    return Sweep(title[1], Path(fields.get("folder", str(path)).strip("`")), fields.get("command", "").strip("`"),
                 jobs, notes, [] if commits == MISSING else [c.strip() for c in commits.split(",")])


def write_summary(sweep_dir: Path, *, out: Path | None = None, write_latex: bool = False,
                  paper_values: Path = DEFAULT_PAPER_VALUES, notes: Sequence[str] = (),
                  spread: float | None = None, merge: Sequence[tuple[Path, dict[str, str]]] = ()) -> Path:
    """Write ``<name>.md`` and ``<name>.png`` (and ``<name>.tex``) for the sweep; returns the markdown path.

    Args:
        sweep_dir: the multirun folder (holding ``multirun.yaml`` and job folders ``0/``, ``1/``, ...), or
            an earlier summary (``.md``) of this tool to re-render from the figures it records.
        out: markdown path; default ``sweeps/results/<sweep name>.md`` in the project.
        paper_values: YAML of the paper's figures (see ``sweeps/paper_values.yaml``); may be absent.
        notes: lines added to the summary's header (a line already there is not repeated).
        spread: run-to-run standard deviation of AP (percent) to judge the paper's trend with, instead of
            the one measured from seed repeats in the sweep.
        merge: other multirun folders whose jobs become further rows, each with labels for the sweep's
            keys its jobs do not set (``merge_sweeps``).
    """
    sweep_dir = Path(sweep_dir)
    sweep = load_summary(sweep_dir) if sweep_dir.is_file() else load_sweep(sweep_dir)
    if merge:
        sweep = merge_sweeps(sweep, [(load_sweep(Path(d)), dict(labels)) for d, labels in merge])
    extra = [note for note in notes if note not in sweep.notes]
    if extra:
        sweep = Sweep(sweep.name, sweep.directory, sweep.command, sweep.jobs, [*sweep.notes, *extra], sweep.commits)
    out = Path(out) if out is not None else DEFAULT_RESULTS_DIR / f"{sweep.name}.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    paper = load_paper_values(Path(paper_values))
    table = summary_table(sweep, paper, spread)
    plot_path = out.with_suffix(".png")
    plot_ap(table, plot_path, f"{sweep.name}: AP per job")
    out.write_text(markdown(sweep, table, plot_path.name, paper))
    if write_latex:
        out.with_suffix(".tex").write_text(latex(sweep, table))
    return out
