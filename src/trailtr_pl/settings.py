"""Up-front checks of the settings an entry point uses, before any data is read or a model is built.

Each check raises ``ConfigError`` whose message names the key, the value given and what is allowed, so a
typo such as ``bins=abc`` or ``split=vall`` is one ``error:`` line instead of a traceback (or, worse, a
run that trains on a silently clamped value). Only entry points call these; they take the composed
config but read only plain values from it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from trailtr_pl.errors import ConfigError


def _raw(cfg: Any, key: str) -> Any:
    """The value at dotted ``key``; an interpolation that fails to resolve is a ConfigError naming it."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        return OmegaConf.select(cfg, key, throw_on_missing=True)
    except OmegaConfBaseException as error:
        raise ConfigError(f"{key}: cannot be read ({type(error).__name__}: {str(error).splitlines()[0]})") from None


def integer(cfg: Any, key: str, *, minimum: int | None = None, allow_none: bool = False) -> int | None:
    value = _raw(cfg, key)
    if value is None and allow_none:
        return None
    bound = f" >= {minimum}" if minimum is not None else ""
    if isinstance(value, bool) or not isinstance(value, int) or (minimum is not None and value < minimum):
        raise ConfigError(f"{key}={value!r}: expected an integer{bound}{' or null' if allow_none else ''}")
    return value


def number(cfg: Any, key: str, *, minimum: float | None = None, strict: bool = False,
           allow_none: bool = False) -> float | None:
    """A finite number; ``minimum`` with ``strict`` means > minimum, else >= minimum."""
    value = _raw(cfg, key)
    if value is None and allow_none:
        return None
    relation = ">" if strict else ">="
    bound = f" {relation} {minimum}" if minimum is not None else ""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if strict else value >= minimum
    if not ok:
        raise ConfigError(f"{key}={value!r}: expected a finite number{bound}{' or null' if allow_none else ''}")
    return float(value)


def fraction(cfg: Any, key: str, *, allow_none: bool = False) -> float | None:
    """A number in [0, 1] (a share)."""
    value = number(cfg, key, minimum=0.0, allow_none=allow_none)
    if value is not None and value > 1.0:
        raise ConfigError(f"{key}={value!r}: expected a share between 0 and 1{' or null' if allow_none else ''}")
    return value


def boolean(cfg: Any, key: str) -> bool:
    value = _raw(cfg, key)
    if not isinstance(value, bool):
        raise ConfigError(f"{key}={value!r}: expected true or false")
    return value


def choice(cfg: Any, key: str, options: Iterable[str]) -> str:
    value, options = _raw(cfg, key), tuple(options)
    if value not in options:
        raise ConfigError(f"{key}={value!r}: expected one of {', '.join(options)}")
    return value


def check_grid(cfg: Any) -> None:
    """The trail grid and tile settings shared by train, evaluate, predict and show_tiles, checked by the
    rules of ``GridSpec.__post_init__`` (the one set of them); the error names the key the user sets
    (``data.resolution_m=0: expected a finite number > 0.0``)."""
    from trailtr_pl.config import grid_config_keys, grid_from_config
    from trailtr_pl.grid import GridSpec

    for key in grid_config_keys().values():
        _raw(cfg, key)  # a value that cannot be read (a broken interpolation) is an error naming its key
    grid_from_config(cfg)
    # The top-level sigma too where the model's own grid_sigma replaces it: a bad value is still an error.
    if _raw(cfg, "sigma") is not None:
        GridSpec.from_mapping({"sigma": _raw(cfg, "sigma")})


def check_loader(cfg: Any) -> None:
    integer(cfg, "data.batch_size", minimum=1)
    integer(cfg, "data.num_workers", minimum=0)
    integer(cfg, "data.tiles_per_epoch", minimum=1)
    number(cfg, "data.val_stride_fraction", minimum=0.0, strict=True)
    integer(cfg, "data.max_paths", minimum=1)


def check_split(cfg: Any, *, key: str = "split", allowed: Iterable[str] = ("train", "val", "test"),
                dataset_key: str = "dataset") -> str:
    """``cfg[key]`` is one of ``allowed`` and the dataset preset at ``dataset_key`` defines that split."""
    split = choice(cfg, key, allowed)
    splits = _raw(cfg, f"{dataset_key}.splits")
    defined = [name for name in splits if splits[name] is not None] if isinstance(splits, Mapping) else []
    if split not in defined:
        raise ConfigError(f"{key}={split}: dataset {_raw(cfg, f'{dataset_key}.name')!r} has no {split} split "
                          f"(it defines {', '.join(defined) or 'none'})")
    return split


def check_train(cfg: Any) -> None:
    check_grid(cfg)
    check_loader(cfg)
    integer(cfg, "seed")


def check_predict(cfg: Any) -> None:
    check_split(cfg)
    number(cfg, "stride_fraction", minimum=0.0, strict=True)
    number(cfg, "score_threshold", minimum=0.0)
    fraction(cfg, "min_support_fraction", allow_none=True)
    number(cfg, "block_m", minimum=0.0, strict=True)
    integer(cfg, "batch_size", minimum=1)
    integer(cfg, "trail_chunk_rows", minimum=1)
    integer(cfg, "devices", minimum=1)
