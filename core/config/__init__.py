"""The configuration layer of rockcd: one schema, frozen validated configs.

Every parameter of a case (a single Brazilian test) and of a sweep (a study
over a grid of cases) is declared exactly once, below, as a field of a frozen
dataclass carrying a :class:`FieldSpec` (type, default, allowed range or
choices, unit, one-line doc).  Everything else is derived from that single
declaration: validation and normalisation, defaults, the markdown table of
``docs/config.md``, the commented ``configs/default.yaml``, the ``--set``
overrides and the grid of a sweep.  There is no per-key code.

A config is validated before anything runs: :func:`load_case` and
:func:`load_sweep` return a :class:`CaseConfig` / :class:`SweepConfig`, or
raise one :class:`ConfigError` that lists every problem found, each naming its
dotted key path (``material.mu``), what was wrong and what is allowed.

Regenerate the docs and the default config after changing the schema::

    python -m rockcd.core.config --write

(``tests/test_config.py`` fails while either is out of date.)

One module per job: :mod:`~rockcd.core.config.errors`,
:mod:`~rockcd.core.config.fields` (FieldSpec, the registries),
:mod:`~rockcd.core.config.schema` (the sections), :mod:`~rockcd.core.config.overrides`
(YAML and ``--set``), :mod:`~rockcd.core.config.case`, :mod:`~rockcd.core.config.sweep`,
:mod:`~rockcd.core.config.docs` (the generated files).
"""

from rockcd.core.config.case import CaseConfig, load_case
from rockcd.core.config.docs import default_yaml, docs_markdown, schema_markdown, write_generated
from rockcd.core.config.errors import ConfigError, Issue
from rockcd.core.config.fields import PROVISIONAL_DEFAULTS, FieldSpec, check_value, field_spec, iter_fields
from rockcd.core.config.overrides import load_yaml, parse_overrides
from rockcd.core.config.schema import (CASE_SECTIONS, SWEEP_SECTIONS, ExecutionConfig, GridConfig, LoadingConfig,
                                       MaterialConfig, OutputConfig, SampleConfig, SolverConfig)
from rockcd.core.config.sweep import SweepConfig, load_sweep

__all__ = [
    "PROVISIONAL_DEFAULTS",
    "CASE_SECTIONS",
    "SWEEP_SECTIONS",
    "ConfigError",
    "Issue",
    "FieldSpec",
    "SampleConfig",
    "MaterialConfig",
    "LoadingConfig",
    "SolverConfig",
    "OutputConfig",
    "CaseConfig",
    "GridConfig",
    "ExecutionConfig",
    "SweepConfig",
    "load_case",
    "load_sweep",
    "load_yaml",
    "parse_overrides",
    "iter_fields",
    "field_spec",
    "schema_markdown",
    "docs_markdown",
    "default_yaml",
    "write_generated",
    "check_value",
]
