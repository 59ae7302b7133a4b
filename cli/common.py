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
