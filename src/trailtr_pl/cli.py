"""The one way entry points start: a Hydra app over ``conf/`` whose user-facing errors are messages.

Missing raw data, a malformed dataset, a bad checkpoint or a failed SUMO run are the user's to fix, so
they print as one clear message (and exit code 2) instead of a stack trace; anything else is a bug and
keeps its traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from trailtr_pl.config import CONF_DIR


def user_errors() -> tuple[type[BaseException], ...]:
    from trailtr_pl.errors import CheckpointError, ConfigError, DatasetConfigError, OutputTargetError
    from trailtr_pl.format import TrailFormatError
    from trailtr_pl.sim.sumo_run import SumoError
    from trailtr_pl.sources.errors import RawDataError, RawDataNotFoundError

    return (RawDataNotFoundError, RawDataError, DatasetConfigError, ConfigError, OutputTargetError, TrailFormatError,
            CheckpointError, SumoError)


def hydra_entry(config_name: str, task: Callable[[Any], Any]) -> None:
    """Run ``task(cfg)`` as the Hydra app of ``conf/<config_name>.yaml``."""
    import hydra

    @hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name=config_name)
    def run(cfg: Any) -> Any:
        return exit_on_user_errors(task, cfg)

    run()


def exit_on_user_errors(task: Callable[..., Any], *args: Any) -> Any:
    """``task(*args)``; a user error (``user_errors``) becomes one ``error:`` line and exit code 2, an
    interruption (SIGTERM, Ctrl+C: ``RunInterrupted``) one ``error: interrupted ...`` line and exit code
    128 + its signal, after the task's own cleanup ran."""
    from trailtr_pl.errors import RunInterrupted
    from trailtr_pl.interrupt import raise_on_signals

    try:
        with raise_on_signals():
            return task(*args)
    except KeyboardInterrupt:
        print("error: interrupted by SIGINT (Ctrl+C); its temporary folders were removed", file=sys.stderr)
        raise SystemExit(130) from None
    except user_errors() as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    except RunInterrupted as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(error.exit_code) from None
