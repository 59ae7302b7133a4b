"""Benchmarks of rockcd's methods (docs/accuracy.md, docs/benchmarks.md), one module per study:

- :mod:`~rockcd.core.bench.variants`   the grid syntax and the runner the studies share
- :mod:`~rockcd.core.bench.accuracy`   error against cost, the Pareto front
- :mod:`~rockcd.core.bench.stability`  the stability map: where the methods become unreliable
- :mod:`~rockcd.core.bench.throughput` NSGS contact updates per second
- :mod:`~rockcd.core.bench.threads`    the banded sweep on one and two threads

The a-priori reliability flags drawn from the stability map live with the
measurements, in :mod:`rockcd.core.flags`.
"""

from rockcd.core.bench.accuracy import (DEFAULT_ACCURACY_GRID, DEFAULT_REFERENCE, NOISE_ORDERINGS,
                                        accuracy_study, accuracy_variants, pareto_front, plot_accuracy)
from rockcd.core.bench.stability import (CRITERIA, PARTS, STABILITY_BASE, STABILITY_GRID, plot_stability,
                                         stability_boundaries, stability_study)
from rockcd.core.bench.throughput import grid_scene, grid_size_for, machine, measure_rate, solver_rates
from rockcd.core.bench.threads import thread_speedups
from rockcd.core.bench.variants import RATE, parse_grid_option, read_rows, run_variants

__all__ = [
    "DEFAULT_ACCURACY_GRID", "DEFAULT_REFERENCE", "NOISE_ORDERINGS", "accuracy_study", "accuracy_variants",
    "pareto_front", "plot_accuracy", "CRITERIA", "PARTS", "STABILITY_BASE", "STABILITY_GRID", "plot_stability",
    "stability_boundaries", "stability_study", "grid_scene", "grid_size_for", "machine", "measure_rate",
    "solver_rates", "thread_speedups", "RATE", "parse_grid_option", "read_rows", "run_variants",
]
