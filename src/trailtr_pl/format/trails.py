"""trails.parquet: the observation table, its construction, type coercion, validation and file I/O.

A trails frame has exactly ``TRAIL_COLUMNS`` in order, dtypes ``TRAIL_DTYPES``, a RangeIndex, and rows
sorted by (trail_id, t). Numeric columns accept any integer or float input (cast to the column's float
type); strings, booleans, dates or objects in a numeric column are rejected, as are numbers in a string
column. Nulls in ``category``/``recording`` read as "" (the format's "unknown"); in ``trail_id``/``kind``
they are errors.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .schema import (
    CATEGORIES,
    NUMERIC_COLUMNS,
    STRING_COLUMNS,
    TRAIL_COLUMNS,
    TRAIL_DTYPES,
    TRAIL_KINDS,
    YAW_TOLERANCE,
    TrailFormatError,
    is_real_number,
)

_ARROW_TYPES = {"str": pa.string(), "float64": pa.float64(), "float32": pa.float32()}
PARQUET_SCHEMA = pa.schema([pa.field(c, _ARROW_TYPES[TRAIL_DTYPES[c]], nullable=False)
                            for c in TRAIL_COLUMNS])
# Fixed writer settings make the bytes a function of the rows alone.
_PARQUET_OPTIONS = dict(compression="zstd", compression_level=3, row_group_size=1 << 20,
                        use_dictionary=True, write_statistics=True, data_page_version="1.0")
_NULLABLE_STRINGS = ("category", "recording")


def make_trails(*, trail_id: Sequence[str] | str, t: Sequence[float], x: Sequence[float],
                y: Sequence[float], width: Sequence[float] | float,
                yaw: Sequence[float] | float = np.nan, speed: Sequence[float] | float = np.nan,
                length: Sequence[float] | float = np.nan, kind: Sequence[str] | str = "object",
                category: Sequence[str] | str = "", recording: Sequence[str] | str = "") -> pd.DataFrame:
    """Build a typed trails frame from (N,) arrays or scalars (broadcast to N), sorted by (trail_id, t).

    Types are checked (TrailFormatError on strings in numeric columns and vice versa); values are not:
    call ``validate_trails`` (``write_dataset`` does) to check finiteness, vocabularies and ordering.
    """
    n = len(np.atleast_1d(np.asarray(t)))
    given = dict(trail_id=trail_id, t=t, x=x, y=y, yaw=yaw, speed=speed, width=width, length=length,
                 kind=kind, category=category, recording=recording)
    columns = {}
    for name, value in given.items():
        array = np.asarray(value, dtype=object if TRAIL_DTYPES[name] == "str" else None)
        if array.ndim == 0:
            array = np.full(n, array.item(), dtype=array.dtype)
        if array.shape != (n,):
            raise TrailFormatError(f"make_trails: column {name!r}: shape {array.shape}, expected ({n},)")
        columns[name] = array
    return sort_trails(coerce_trails(pd.DataFrame(columns), "make_trails"))


def sort_trails(trails: pd.DataFrame) -> pd.DataFrame:
    """Stable sort by (trail_id, t) with a fresh RangeIndex; equal keys keep their input order."""
    codes, _ = pd.factorize(trails["trail_id"], sort=True)
    order = np.lexsort((trails["t"].to_numpy(), codes))
    return trails.iloc[order].reset_index(drop=True)


def coerce_trails(trails: Any, source: str) -> pd.DataFrame:
    """Check column names and types, return a copy with canonical dtypes, column order and RangeIndex."""
    if not isinstance(trails, pd.DataFrame):
        raise TrailFormatError(f"{source}: trails must be a pandas DataFrame, got {type(trails).__name__}")
    names = [str(c) for c in trails.columns]
    duplicated = sorted({c for c in names if names.count(c) > 1})
    if duplicated:
        raise TrailFormatError(f"{source}: duplicated column(s) {duplicated}")
    missing = [c for c in TRAIL_COLUMNS if c not in names]
    if missing:
        raise TrailFormatError(f"{source}: missing required column(s) {missing}")
    unknown = [c for c in names if c not in TRAIL_COLUMNS]
    if unknown:
        raise TrailFormatError(f"{source}: unknown column(s) {unknown}; allowed are {list(TRAIL_COLUMNS)}")
    frame = trails.reset_index(drop=True)
    out = {c: _coerce_numeric(frame[c], c, source) for c in NUMERIC_COLUMNS}
    out.update({c: _coerce_string(frame[c], c, source) for c in STRING_COLUMNS})
    return pd.DataFrame({c: out[c] for c in TRAIL_COLUMNS})


def _coerce_numeric(series: pd.Series, column: str, source: str) -> pd.Series:
    if series.dtype.kind in "iuf":
        return series.astype(TRAIL_DTYPES[column])
    first = _first_row(series.map(lambda v: not is_real_number(v)).to_numpy(dtype=bool))
    row = first if first is not None else 0
    value = series.iloc[row] if len(series) else None
    raise TrailFormatError(f"{source}: column {column!r}: expected numbers ({TRAIL_DTYPES[column]}), got dtype "
                           f"{series.dtype} (row {row}: value {value!r})")


def _coerce_string(series: pd.Series, column: str, source: str) -> pd.Series:
    if isinstance(series.dtype, pd.CategoricalDtype):
        series = series.astype(object)
    null = series.isna().to_numpy()
    if pd.api.types.infer_dtype(series, skipna=True) not in ("string", "empty"):
        bad = series.map(lambda v: not isinstance(v, str)).to_numpy(dtype=bool) & ~null
        row = _first_row(bad)
        row = 0 if row is None else row
        raise TrailFormatError(f"{source}: column {column!r}: expected strings, got dtype {series.dtype} "
                               f"(row {row}: value {series.iloc[row]!r})")
    if null.any():
        if column not in _NULLABLE_STRINGS:
            raise TrailFormatError(f"{source}: column {column!r}: row {_first_row(null)}: missing value (null)")
        series = series.where(~null, "")
    return series.astype("str")


def validate_trails(trails: pd.DataFrame, source: str, *, row_offset: int = 0,
                    after: tuple[str, float] | None = None) -> None:
    """Raise TrailFormatError for the first row breaking the format's value rules.

    ``trails`` must already have canonical columns and dtypes (see ``coerce_trails``). For one chunk of
    a longer table, ``row_offset`` is the file row of its first row (error messages name file rows) and
    ``after`` the (trail_id, t) of the row before it, so ordering is checked across chunks too.
    """
    if len(trails) == 0:
        raise TrailFormatError(f"{source}: the trails table has no rows")

    def check(column: str, bad: np.ndarray, problem: str) -> None:
        row = _first_row(bad)
        if row is not None:
            value = trails[column].iloc[row]
            value = value.item() if isinstance(value, np.generic) else value
            raise TrailFormatError(f"{source}: column {column!r}: row {row + row_offset} (trail_id "
                                   f"{trails['trail_id'].iloc[row]!r}): {problem} (value {value!r})")

    ids = trails["trail_id"].to_numpy(dtype=object)
    check("trail_id", ids == "", "trail_id must be non-empty")
    check("kind", ~trails["kind"].isin(TRAIL_KINDS).to_numpy(), f"kind must be one of {list(TRAIL_KINDS)}")
    check("category", ~trails["category"].isin(CATEGORIES).to_numpy(),
          f"category must be one of {list(CATEGORIES)}")
    values = {c: trails[c].to_numpy(dtype=np.float64) for c in NUMERIC_COLUMNS}
    for column in ("t", "x", "y"):
        check(column, ~np.isfinite(values[column]), "must be finite")
    yaw, speed, length, width = values["yaw"], values["speed"], values["length"], values["width"]
    check("yaw", np.isinf(yaw) | (np.abs(yaw) > np.pi + YAW_TOLERANCE), "must be in (-pi, pi] radians or NaN")
    check("speed", np.isinf(speed) | (speed < 0), "must be finite and >= 0 m/s, or NaN")
    check("width", ~np.isfinite(width) | (width <= 0), "must be finite and > 0 metres")
    check("length", np.isinf(length) | (length <= 0), "must be finite and > 0 metres, or NaN")
    previous_id = np.r_[[after[0]] if after else [ids[0]], ids[:-1]]
    check("trail_id", ids < previous_id, "rows must be sorted by trail_id")
    t = values["t"]
    previous_t = np.r_[[after[1]] if after else [-np.inf], t[:-1]]
    same_trail = (ids == previous_id) & np.r_[after is not None, np.ones(len(ids) - 1, dtype=bool)]
    check("t", same_trail & (t <= previous_t), "t must be strictly increasing within a trail")


def read_trails(path: str | Path) -> pd.DataFrame:
    """Read and validate a trails.parquet file; returns the canonical frame (no derivation)."""
    path = Path(path)
    if not path.is_file():
        raise TrailFormatError(f"{path}: file is missing")
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise TrailFormatError(f"{path}: not a readable parquet file ({err})") from err
    trails = coerce_trails(table.to_pandas(), str(path))
    validate_trails(trails, str(path))
    return trails


def iter_trails(path: str | Path, *, rows_per_chunk: int = 1_000_000) -> Iterator[pd.DataFrame]:
    """Read a trails.parquet file as canonical, validated frames of whole trails, in file order.

    Memory holds one chunk of about ``rows_per_chunk`` rows (plus the one trail that crosses a chunk
    border, carried into the next chunk), whatever the file size. Every chunk is checked like
    ``read_trails`` checks the whole table, with errors naming file rows.
    """
    path = Path(path)
    if not path.is_file():
        raise TrailFormatError(f"{path}: file is missing")
    try:
        batches = pq.ParquetFile(path).iter_batches(batch_size=max(1, int(rows_per_chunk)))
    except (pa.ArrowException, OSError, ValueError) as err:
        raise TrailFormatError(f"{path}: not a readable parquet file ({err})") from err
    carry: pd.DataFrame | None = None
    row_offset, after, rows = 0, None, 0
    try:
        for batch in batches:
            frame = coerce_trails(batch.to_pandas(), str(path))
            rows += len(frame)
            if carry is not None and len(carry):
                frame = pd.concat([carry, frame], ignore_index=True)
            validate_trails(frame, str(path), row_offset=row_offset, after=after)
            # Rows are sorted, so the last trail's rows are the frame's tail; hold them back until the
            # next chunk shows whether the trail continues.
            ids = frame["trail_id"].to_numpy(dtype=object)
            cut = len(ids) - int(np.argmax(ids[::-1] != ids[-1])) if (ids != ids[-1]).any() else 0
            carry = frame.iloc[cut:].reset_index(drop=True)
            if cut:
                complete = frame.iloc[:cut].reset_index(drop=True)
                after = (str(ids[cut - 1]), float(complete["t"].iloc[-1]))
                row_offset += cut
                yield complete
    except (pa.ArrowException, OSError) as err:
        raise TrailFormatError(f"{path}: not a readable parquet file ({err})") from err
    if rows == 0:
        raise TrailFormatError(f"{path}: the trails table has no rows")
    if carry is not None and len(carry):
        yield carry


class TrailsWriter:
    """Write trails.parquet chunk by chunk (one recording at a time), in the fixed schema.

    Each appended frame is coerced, sorted and validated, and must continue the file's order: its
    first trail id may not sort before the last one written (converters give every recording's trail
    ids a recording prefix and append recordings in sorted order). ``close`` refuses an empty table.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.rows = 0
        self._after: tuple[str, float] | None = None
        self._writer = pq.ParquetWriter(self.path, PARQUET_SCHEMA, **{k: v for k, v in _PARQUET_OPTIONS.items()
                                                                      if k != "row_group_size"})

    def append(self, trails: pd.DataFrame, source: str) -> None:
        canonical = sort_trails(coerce_trails(trails, source))
        if len(canonical) == 0:
            return
        validate_trails(canonical, source, row_offset=self.rows, after=self._after)
        self._writer.write_table(_to_table(canonical), row_group_size=_PARQUET_OPTIONS["row_group_size"])
        self.rows += len(canonical)
        self._after = (str(canonical["trail_id"].iloc[-1]), float(canonical["t"].iloc[-1]))

    def close(self) -> None:
        self._writer.close()
        if self.rows == 0:
            raise TrailFormatError(f"{self.path}: the trails table has no rows")

    def __enter__(self) -> TrailsWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        if exc[0] is None:
            self.close()
        else:
            self._writer.close()


def _to_table(trails: pd.DataFrame) -> pa.Table:
    arrays = [pa.array(trails[c].to_numpy(dtype=object if TRAIL_DTYPES[c] == "str" else TRAIL_DTYPES[c]),
                       type=PARQUET_SCHEMA.field(c).type) for c in TRAIL_COLUMNS]
    return pa.Table.from_arrays(arrays, schema=PARQUET_SCHEMA)


def write_trails(trails: pd.DataFrame, path: Path) -> None:
    """Write a canonical, validated frame to ``path`` with the fixed schema and options."""
    pq.write_table(_to_table(trails), path, **_PARQUET_OPTIONS)


def _first_row(bad: np.ndarray) -> int | None:
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else None
