"""Entry point of the ``rockcd`` command line.

Each command lives in its own module and is imported lazily, so that
``rockcd --help`` stays fast and a broken optional piece does not take the
whole tool down.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys

import click

from rockcd.cli.common import internal_error

# command name -> (module, attribute)
_COMMANDS = {
    "mesh": ("rockcd.cli.mesh", "mesh"),
    "run": ("rockcd.cli.run", "run"),
    "show": ("rockcd.cli.show", "show"),
    "export": ("rockcd.cli.show", "export"),
    "sweep": ("rockcd.cli.sweep", "sweep"),
    "report": ("rockcd.cli.sweep", "report"),
    "size-effect": ("rockcd.cli.sweep", "size_effect"),
    "compare": ("rockcd.cli.sweep", "compare"),
    "limit": ("rockcd.cli.limit", "limit"),
    "bench": ("rockcd.cli.bench", "bench"),
    "export-fclib": ("rockcd.cli.fclib", "export_fclib"),
    "solve-fclib": ("rockcd.cli.fclib", "solve_fclib"),
    "check": ("rockcd.cli.check", "check"),
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx):
        return sorted(name for name in _COMMANDS if self._available(name))

    @staticmethod
    def _available(name):
        mod, _ = _COMMANDS[name]
        return importlib.util.find_spec(mod) is not None

    def invoke(self, ctx):
        """Run the command; an unexpected exception becomes one line naming the log with its details."""
        try:
            return super().invoke(ctx)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.exceptions.Abort,
                SystemExit, KeyboardInterrupt):
            raise
        except BrokenPipeError:
            # the reader of stdout went away (`rockcd run --json | head -c 100`): not rockcd's error, and
            # nothing is lost (a case file is written before the summary is printed); exit as a
            # SIGPIPE-killed tool does, with nothing more to say on a pipe that is closed
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            raise SystemExit(128 + 13) from None
        except MemoryError:
            raise click.ClickException("out of memory (the case or the input is too large for this machine)") \
                from None
        except Exception as exc:  # noqa: BLE001 - the last line of defence: no traceback for the user
            raise internal_error(exc, ctx) from None

    def get_command(self, ctx, name):
        if name not in _COMMANDS or not self._available(name):
            return None
        mod, attr = _COMMANDS[name]
        return getattr(importlib.import_module(mod), attr)


@click.group(cls=_LazyGroup)
@click.version_option(package_name="rockcd")
def main():
    """rockcd: Brazilian tests of anisotropic bonded-cell rock by contact dynamics."""


if __name__ == "__main__":  # pragma: no cover
    main()
