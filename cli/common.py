"""What every command shares: turning rockcd's errors into clean CLI errors."""

from __future__ import annotations

import contextlib

import click


@contextlib.contextmanager
def fail_cleanly():
    """Known errors become one-line messages and a non-zero exit, no traceback."""
    from rockcd.core.case_io import CaseFileError
    from rockcd.core.config import ConfigError
    from rockcd.solver_ext.binding import SolverError

    try:
        yield
    except (ConfigError, CaseFileError, SolverError) as exc:
        raise click.ClickException(str(exc)) from None
    except (ValueError, OSError) as exc:
        raise click.ClickException(f"{type(exc).__name__}: {exc}") from None


# option name -> the config key it sets
SHORTCUTS = {
    "eta": "sample.eta",
    "theta": "loading.theta",
    "seed": "sample.seed",
    "cells": "sample.n_cells",
    "sample": "sample.file",
    "mode": "loading.mode",
}

_SHORTCUT_OPTIONS = {
    "eta": dict(type=float, help="cell aspect ratio (sample.eta)"),
    "theta": dict(type=float, help="layering angle to the load, degrees (loading.theta)"),
    "seed": dict(type=int, help="sample seed (sample.seed)"),
    "cells": dict(type=int, help="cells of the eta = 1 reference sample (sample.n_cells)"),
    "sample": dict(type=click.Path(dir_okay=False), help="a given sample (.h5 or .json) (sample.file)"),
    "mode": dict(type=click.Choice(["force", "velocity"]), help="loading mode (loading.mode)"),
}


def case_options(*names):
    """Decorator: --config, --set and the named shortcut options of a case command."""

    def deco(f):
        for name in reversed(names):
            f = click.option(f"--{name}", **_SHORTCUT_OPTIONS[name])(f)
        f = click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
                         help="override any config value, e.g. --set material.mu=0.3 (repeatable)")(f)
        return click.option("--config", "config_path", type=click.Path(dir_okay=False),
                            help="case YAML (docs/config.md)")(f)

    return deco


def case_overrides(overrides, shortcuts: dict) -> list[str]:
    """The --set strings followed by those the shortcut options stand for."""
    return list(overrides) + [f"{SHORTCUTS[k]}={v}" for k, v in shortcuts.items() if v is not None]
