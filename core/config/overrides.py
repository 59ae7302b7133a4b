"""Reading configs: YAML files (1e4 is a float, duplicate keys refused) and ``dotted.key=value`` overrides."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml
from rockcd.core.config.errors import ConfigError, Issue, _typename
from rockcd.core.config.fields import _SWEEP_FIELDS
from rockcd.core.config.inputs import InputFileError, read_input


# ---------------------------------------------------------------------------
# YAML
# ---------------------------------------------------------------------------
class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e4`` as a float (YAML 1.2) and rejects duplicate keys and complex keys."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):   # `? [a, b]`: a list or mapping as a key
                what = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found a {what} as a key ({_node_text(key_node)}); config keys are plain names",
                    key_node.start_mark)
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark, f"found duplicate key {key!r}",
                    key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _node_text(node, limit: int = 40) -> str:
    """A YAML node as the config spells it (from its marks), on one line and shortened: how a key is named."""
    start, end = node.start_mark, node.end_mark
    text = start.buffer[start.index:end.index] if start.buffer is not None and end is not None else ""
    text = " ".join(text.split()) or "?"
    return text if len(text) <= limit else text[: limit - 3] + "..."


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


# the shortcuts of `rockcd run` and of rockcd.run(): name -> the config key it sets
SHORTCUTS = {
    "eta": "sample.eta",
    "theta": "loading.theta",
    "seed": "sample.seed",
    "cells": "sample.n_cells",
    "sample": "sample.file",
    "mode": "loading.mode",
}

MAX_YAML_NODES = 100_000   # a config expanded (aliases followed) beyond this many values is refused
MAX_CONFIG_BYTES = 1 << 20  # a config file larger than this (1 MiB; the shipped ones are under 8 kB) is refused


class _TooLarge(Exception):
    pass


def _expanded_size(node, memo: dict[int, int]) -> int:
    """How many values the node stands for once every alias is expanded (counted without expanding)."""
    got = memo.get(id(node))
    if got is not None:
        return got
    n = 1
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            n += _expanded_size(k, memo) + _expanded_size(v, memo)
            if n > MAX_YAML_NODES:
                raise _TooLarge
    elif isinstance(node, yaml.SequenceNode):
        for v in node.value:
            n += _expanded_size(v, memo)
            if n > MAX_YAML_NODES:
                raise _TooLarge
    memo[id(node)] = n
    return n


def _safe_yaml(text: str) -> Any:
    """yaml.load with _Loader, after checking the expanded size (an alias bomb is refused, not built)."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        try:
            _expanded_size(node, {})
        except _TooLarge:
            raise yaml.YAMLError(f"the document expands (aliases followed) to more than {MAX_YAML_NODES:,} values; "
                                 "a config is never that large (an alias bomb?)") from None
        except RecursionError:
            raise yaml.YAMLError("the document is nested too deeply") from None
        return loader.construct_document(node)
    except RecursionError:
        raise yaml.YAMLError("the document is nested too deeply") from None
    finally:
        loader.dispose()


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; a missing file, bad YAML or a non-mapping -> ConfigError naming the file.

    Only a regular file of at most MAX_CONFIG_BYTES is read (a device or pipe is refused unread).
    """
    path = Path(path)
    try:
        text = read_input(path, MAX_CONFIG_BYTES, what="config").decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(Issue("", "invalid", "config file not found"), source=str(path)) from None
    except InputFileError as exc:
        raise ConfigError(Issue("", "invalid", f"cannot read the config file: {exc}"), source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(Issue("", "invalid", f"cannot read the config file: {exc}"), source=str(path)) from None
    try:
        data = _safe_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(Issue("", "invalid", f"invalid YAML: {problem}"), source=where) from None
    if data is None:
        raise ConfigError(Issue("", "invalid", "the config file is empty (expected a mapping of sections)"),
                          source=str(path))
    if not isinstance(data, dict):
        raise ConfigError(Issue("", "wrong type", f"the config file holds a {_typename(data)}, expected a "
                                "mapping of sections"), source=str(path))
    return data




def _set_dotted(raw: dict[str, Any], key: str, value: Any, sweep: bool) -> None:
    """Put value at a dotted key of a raw nested dict (grid keys keep their dots)."""
    parts = key.split(".")
    if not key or any(p == "" for p in parts):
        raise ConfigError(Issue(key, "invalid", "empty part in the dotted key"))
    node = raw
    for i, part in enumerate(parts[:-1]):
        spec = (_SWEEP_FIELDS if sweep else {}).get(".".join(parts[: i + 1]))
        if spec is not None and spec.kind == "gridmap":
            sub = node.get(part)
            if sub is None:
                sub = node[part] = {}
            if not isinstance(sub, dict):
                raise ConfigError(Issue(".".join(parts[: i + 1]), "wrong type", "is not a mapping"))
            sub[".".join(parts[i + 1:])] = value
            return
        sub = node.get(part)
        if sub is None:
            sub = node[part] = {}
        if not isinstance(sub, dict):
            raise ConfigError(Issue(".".join(parts[: i + 1]), "wrong type",
                                    f"cannot set {key}: {'.'.join(parts[: i + 1])} is a value, not a section"))
        node = sub
    node[parts[-1]] = value


def _yaml_value(text: str) -> Any:
    return _safe_yaml(text)


def parse_overrides(overrides: Sequence[str] | Mapping[str, Any] | None) -> list[tuple[str, Any]]:
    """``["material.mu=0.3", "sample.file=null"]`` -> ``[("material.mu", 0.3), ...]``.

    Values are YAML scalars/lists (``0.3``, ``1e4``, ``true``, ``[1, 2]``,
    ``null``; an empty value is null).  A mapping is passed through as is.
    """
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(k), v) for k, v in overrides.items()]
    if isinstance(overrides, str):
        overrides = [overrides]
    out = []
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise ConfigError(Issue(str(item), "invalid", "an override must look like dotted.key=value"),
                              source="--set")
        key, text = item.split("=", 1)
        key = key.strip()
        try:
            value = _yaml_value(text) if text.strip() else None
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc)   # one line: the problem, not YAML's excerpt
            raise ConfigError(Issue(key, "invalid", f"cannot parse the value {text!r}: {problem}"),
                              source=f"--set {item}") from None
        out.append((key, value))
    return out


def _apply_overrides(raw: dict[str, Any], overrides: Any, sweep: bool) -> dict[str, Any]:
    raw = _deepcopy(raw)
    for key, value in parse_overrides(overrides):
        try:
            _set_dotted(raw, key, value, sweep)
        except ConfigError as err:
            raise err.with_source(f"--set {key}") from None
    return raw


def _deepcopy(d: Any) -> Any:
    if isinstance(d, Mapping):
        return {k: _deepcopy(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_deepcopy(v) for v in d]
    return d


