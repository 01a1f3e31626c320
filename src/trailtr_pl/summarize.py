"""Summarise a Hydra multirun: ``python -m trailtr_pl.summarize outputs/<sweep dir> [--out FILE.md] [--latex]``.

The command line over ``trailtr_pl.sweep_summary.write_summary``; what the summary holds, and how an earlier
summary is re-rendered, is described there.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from trailtr_pl.sweep_summary import DEFAULT_PAPER_VALUES, parse_overrides, write_summary


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.summarize", description=__doc__.splitlines()[0])
    parser.add_argument("sweep_dir", type=Path,
                        help="Hydra multirun folder (with multirun.yaml), or an earlier summary .md to re-render")
    parser.add_argument("--out", type=Path, default=None, help="markdown file (default sweeps/results/<name>.md)")
    parser.add_argument("--latex", action="store_true", help="also write a LaTeX table beside it (.tex)")
    parser.add_argument("--paper-values", type=Path, default=DEFAULT_PAPER_VALUES)
    parser.add_argument("--note", action="append", default=[], help="a line for the summary's header (repeatable)")
    parser.add_argument("--spread", type=float, default=None,
                        help="run-to-run std of AP in percent (default: from seed repeats in the sweep)")
    parser.add_argument("--with", dest="merge", nargs="+", action="append", default=[], metavar="DIR [KEY=VALUE]",
                        help="another multirun folder whose jobs become rows of this table (repeatable), with "
                             "the values of this sweep's keys that its jobs leave at their default, e.g. "
                             "--with outputs/.../default_seeds channels=bins6")
    args = parser.parse_args(argv)
    merge = []
    for directory, *labels in args.merge:
        bad = [label for label in labels if "=" not in label]
        if bad:
            parser.error(f"--with {directory}: labels must be KEY=VALUE, got {' '.join(bad)}")
        merge.append((Path(directory), parse_overrides(labels)))
    path = write_summary(args.sweep_dir, out=args.out, write_latex=args.latex, paper_values=args.paper_values,
                         notes=args.note, spread=args.spread, merge=merge)
    print(path.read_text())
    print(f"[summarize] written to {path}")


if __name__ == "__main__":
    main()
