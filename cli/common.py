"""What every command shares: turning rockcd's errors into clean CLI errors."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path

import click

from rockcd import __version__


@contextlib.contextmanager
def fail_cleanly():
    """Known errors become one-line messages and a non-zero exit, no traceback."""
    # core is imported here, not at the top: `rockcd --help` and the other commands stay light
    from rockcd.core.files import OutputError
    from rockcd.core.case_io import CaseFileError
    from rockcd.core.config import ConfigError
    from rockcd.core.sample.checks import SampleError
    from rockcd.core.sample.io import SampleFileError
    from rockcd.core.sweep.guard import SweepError
    from rockcd.solver_ext.binding import SolverError

    try:
        yield
    except (ConfigError, CaseFileError, SolverError, OutputError, SweepError, SampleFileError, SampleError) as exc:
        raise click.ClickException(str(exc)) from None
    except (ValueError, OSError) as exc:
        raise click.ClickException(f"{type(exc).__name__}: {exc}") from None


def crash_log_dir() -> Path:
    """Where internal-error details go: $ROCKCD_LOG_DIR, else $XDG_STATE_HOME/rockcd
    (~/.local/state/rockcd), else the temporary folder."""
    env = os.environ.get("ROCKCD_LOG_DIR")
    if env:
        return Path(env)
    state = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return Path(state) / "rockcd"


def internal_error(exc: BaseException, ctx: click.Context | None = None) -> click.ClickException:
    """Write exc's traceback to a log file; the one-line ClickException that names it."""
    text = (f"rockcd {__version__}, python {sys.version.split()[0]}, "
            f"{time.strftime('%Y-%m-%dT%H:%M:%S%z')}\ncommand: {' '.join(sys.argv)}\n"
            f"{ctx.command_path if ctx else ''}\n\n"
            + "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))
    where = None
    for d in (crash_log_dir(), Path(tempfile.gettempdir())):
        try:
            d.mkdir(parents=True, exist_ok=True)
            fd, where = tempfile.mkstemp(prefix=f"rockcd-error-{time.strftime('%Y%m%d-%H%M%S')}-", suffix=".log",
                                         dir=d)
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            break
        except OSError:
            where = None
    detail = f"details in {where}" if where else "the details could not be written to a log file"
    return click.ClickException(f"internal error ({type(exc).__name__}: {str(exc)[:200]}); {detail}; "
                                "please report it")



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
    from rockcd.core.config.overrides import SHORTCUTS  # core loads lazily: `rockcd --help` stays light

    return list(overrides) + [f"{SHORTCUTS[k]}={v}" for k, v in shortcuts.items() if v is not None]
