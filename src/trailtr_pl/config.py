"""Where the Hydra configs live, and the few resolvers they use.

Only entry points (``train``, ``prepare``, ``evaluate``, ...) and tests import this module; library code
never sees a DictConfig.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

PACKAGE_DIR = Path(__file__).resolve().parent
# The configs sit at the repository top level (``conf/``), next to ``src/``; the package is installed
# in editable mode, as the README says, so they are found from the source tree.
CONF_DIR = PACKAGE_DIR.parents[1] / "conf"


def project_root() -> str:
    """The repository root when running from a checkout, else the working directory."""
    root = PACKAGE_DIR.parents[1]
    return str(root if (root / "conf").is_dir() else Path.cwd())


def first_not_null(*values: Any) -> Any:
    """The first value that is not None (``data.sigma``: ``model.grid_sigma`` if the model sets one, else ``sigma``)."""
    return next((value for value in values if value is not None), None)


def grid_sigma_note(cfg: Any) -> str | None:
    """A line saying that the model's own ``grid_sigma`` replaces a different top-level ``sigma``, else None."""
    own = cfg.model.get("grid_sigma") if "model" in cfg else None
    if own is None or float(own) == float(cfg.sigma):
        return None
    return (f"grid sigma {own} from model.grid_sigma (the top-level sigma={cfg.sigma} is not used; "
            f"model.grid_sigma=null follows it)")


# The user-facing key of each GridSpec field, for error messages.
GRID_CONFIG_KEYS = {"bins": "bins", "speed_channel": "speed_channel", "sigma": "sigma"}


def grid_config_keys() -> dict[str, str]:
    """The config key a user sets for each GridSpec field (``resolution_m`` -> ``data.resolution_m``)."""
    from trailtr_pl.grid import GRID_FIELDS

    return {f: GRID_CONFIG_KEYS.get(f, f"data.{f}") for f in GRID_FIELDS}


def grid_from_config(cfg: Any) -> Any:
    """The run's ``GridSpec``, built once from the ``grid`` node (older configs without one: from ``data``)."""
    from trailtr_pl.grid import GRID_FIELDS, GridSpec

    node = cfg.get("grid") if "grid" in cfg else None
    values = node if node is not None else cfg.data
    return GridSpec.from_mapping({k: values[k] for k in GRID_FIELDS if k in values}, keys=grid_config_keys())


def instantiate_with_grid(node: Any, grid: Any, **kwargs: Any) -> Any:
    """``hydra.utils.instantiate(node)`` with ``grid=`` the one GridSpec of the run (not a copy Hydra
    would build from the node's ``grid`` entry); GridSpec fields in ``node`` itself (the data node's
    user-facing keys) are left out, as the GridSpec carries them."""
    from hydra.utils import instantiate

    from trailtr_pl.grid import GRID_FIELDS

    plain = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else dict(node)
    plain = {k: v for k, v in plain.items() if k != "grid" and k not in GRID_FIELDS}
    return instantiate(plain, _partial_=True, _convert_="all")(grid=grid, **kwargs)


def build_datamodule(cfg: Any, grid: Any, **kwargs: Any) -> Any:
    """The ``TrailDataModule`` of ``cfg.data`` on ``grid`` (``kwargs``: e.g. ``prepare_fn``)."""
    return instantiate_with_grid(cfg.data, grid, **kwargs)


def run_config(cfg: Any, resolve: bool = True) -> dict[str, Any]:
    """The run's config as plain containers, without Hydra's own node (present when composed in tests)."""
    return {key: OmegaConf.to_container(cfg[key], resolve=resolve) if OmegaConf.is_config(cfg[key]) else cfg[key]
            for key in cfg if key != "hydra"}


def run_name(overrides: str, max_length: int = 96) -> str:
    """A folder-safe run name from Hydra's ``override_dirname``; long ones keep a prefix and a hash."""
    import hashlib

    name = overrides.replace("/", "_")
    if len(name) <= max_length:
        return name
    return f"{name[: max_length - 9]}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"


def register_resolvers() -> None:
    """Idempotent: Hydra entry points and tests may call it more than once."""
    for name, fn in (("trailtr_root", project_root),
                     ("run_name", run_name), ("first_not_null", first_not_null)):
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, fn)


register_resolvers()
