"""Config errors: one :class:`ConfigError` listing every :class:`Issue`, each naming its dotted key."""

from __future__ import annotations

import difflib
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


# ---------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Issue:
    """One problem in a config: where (dotted key), what kind, and the text."""

    key: str
    kind: str  # unknown key | wrong type | out of range | bad choice | invalid
    message: str

    def __str__(self) -> str:
        return f"{self.key}: {self.kind}: {self.message}" if self.key else f"{self.kind}: {self.message}"


class ConfigError(ValueError):
    """A config that cannot be used.

    ``str(err)`` names every problem with its dotted key path; ``err.issues``
    holds them as :class:`Issue` objects, ``err.key`` / ``err.kind`` are the
    first one's, ``err.source`` the file (or ``--set``) they came from.
    """

    def __init__(self, issues: str | Issue | Sequence[Issue], source: str | None = None):
        if isinstance(issues, str):
            issues = [Issue("", "invalid", issues)]
        elif isinstance(issues, Issue):
            issues = [issues]
        self.issues: list[Issue] = list(issues)
        self.source = source
        super().__init__(self._text())

    @property
    def key(self) -> str:
        return self.issues[0].key if self.issues else ""

    @property
    def kind(self) -> str:
        return self.issues[0].kind if self.issues else ""

    def _text(self) -> str:
        where = f"{self.source}: " if self.source else ""
        if len(self.issues) == 1:
            return f"{where}{self.issues[0]}"
        lines = [f"{where}{len(self.issues)} config errors:"]
        lines += [f"  {i}" for i in self.issues]
        return "\n".join(lines)

    def with_source(self, source: str) -> ConfigError:
        return ConfigError(self.issues, source=source if not self.source else f"{source}: {self.source}")


class _Bad(Exception):
    """Internal: one value failed its spec (kind, message)."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind
        self.message = message


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _typename(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    if isinstance(value, numbers.Integral):
        return "int"
    if isinstance(value, numbers.Real):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, Mapping):
        return "mapping"
    if isinstance(value, (list, tuple)):
        return "list"
    return type(value).__name__


def _fmt_num(x: Any) -> str:
    return repr(x)




def _suggest(key: str, known: Mapping[str, Any] | Sequence[str]) -> str:
    """'; did you mean ...?' from difflib on the full key and on its last part."""
    known = list(known)
    close = difflib.get_close_matches(key, known, n=3, cutoff=0.6)
    leaf = key.rsplit(".", 1)[-1]
    leaves = {k.rsplit(".", 1)[-1]: k for k in known}
    for near in difflib.get_close_matches(leaf, list(leaves), n=3, cutoff=0.75):
        for k in known:
            if k.rsplit(".", 1)[-1] == near and k not in close and k != key:
                close.append(k)
    close = close[:3]
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


